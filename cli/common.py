"""Argument helpers shared by the subcommands (maps, poses, queries)."""

from __future__ import annotations

import argparse
import math
from collections.abc import Sequence

from visiwalk.errors import InputError
from visiwalk.maps import Map, Pose2D
from visiwalk.planner.global_planner import DEFAULT_ROADMAP_SIZE, ROADMAP_SIZE_MAX


def add_pose_arguments(parser: argparse.ArgumentParser) -> None:
    """Add ``--start X Y YAW``, ``--goal X Y YAW`` and ``--query NAME``."""
    parser.add_argument("--start", nargs=3, type=float, metavar=("X", "Y", "YAW"),
                        help="start pose (m, m, rad)")
    parser.add_argument("--goal", nargs=3, type=float, metavar=("X", "Y", "YAW"),
                        help="goal pose (m, m, rad)")
    parser.add_argument("--query", metavar="NAME", help="use a start/goal pair shipped in the map")


def add_planning_arguments(parser: argparse.ArgumentParser, seed_help: str) -> None:
    """Add ``MAP``, the pose options, ``--seed`` and ``--roadmap-size`` (``plan``, ``walk``)."""
    parser.add_argument("map", metavar="MAP", help="map file (.yaml, .yml or .json)")
    add_pose_arguments(parser)
    parser.add_argument("--seed", type=int, default=0, help=seed_help)
    parser.add_argument("--roadmap-size", type=int, default=DEFAULT_ROADMAP_SIZE, metavar="N",
                        help=f"roadmap milestones (default {DEFAULT_ROADMAP_SIZE})")


def check_planning_arguments(args: argparse.Namespace) -> None:
    """Refuse a negative ``--seed`` or a ``--roadmap-size`` outside [1, ROADMAP_SIZE_MAX].

    Raises:
        InputError: One line naming the option.
    """
    if not 1 <= args.roadmap_size <= ROADMAP_SIZE_MAX:
        raise InputError(f"--roadmap-size must be in [1, {ROADMAP_SIZE_MAX}], got {args.roadmap_size}")
    if args.seed < 0:
        raise InputError(f"--seed must be >= 0, got {args.seed}")


def pose_from_option(values: Sequence[float], option: str) -> Pose2D:
    """A pose from an ``X Y YAW`` option, refusing NaN and infinities.

    Args:
        values: The option's numbers (m, m, rad).
        option: The option's name for the message, e.g. ``"--start"``.

    Raises:
        InputError: One line naming the option when a number is not finite.

    """
    if not all(math.isfinite(value) for value in values):
        shown = " ".join(f"{value:g}" for value in values)
        raise InputError(f"{option} values must be finite numbers, got {shown}")
    return Pose2D(*values)


def resolve_poses(args: argparse.Namespace, world: Map) -> tuple[Pose2D, Pose2D]:
    """Start and goal from ``--query`` or ``--start``/``--goal``.

    Raises:
        InputError: Both or neither forms given, an unknown query, or a
            non-finite number in ``--start``/``--goal``.

    """
    if args.query is not None:
        if args.start is not None or args.goal is not None:
            raise InputError("give either --query or --start/--goal, not both")
        try:
            query = world.query(args.query)
        except KeyError as error:
            raise InputError(str(error.args[0])) from None
        return query.start, query.goal
    if args.start is None or args.goal is None:
        raise InputError("give --query NAME or both --start X Y YAW and --goal X Y YAW")
    return pose_from_option(args.start, "--start"), pose_from_option(args.goal, "--goal")

