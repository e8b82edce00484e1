"""Argument helpers shared by the subcommands (maps, poses, queries)."""

from __future__ import annotations

import argparse

from visiwalk.maps import Map, Pose2D
from visiwalk.maps.errors import InputError


def add_pose_arguments(parser: argparse.ArgumentParser) -> None:
    """Add ``--start X Y YAW``, ``--goal X Y YAW`` and ``--query NAME``."""
    parser.add_argument("--start", nargs=3, type=float, metavar=("X", "Y", "YAW"),
                        help="start pose (m, m, rad)")
    parser.add_argument("--goal", nargs=3, type=float, metavar=("X", "Y", "YAW"),
                        help="goal pose (m, m, rad)")
    parser.add_argument("--query", metavar="NAME", help="use a start/goal pair shipped in the map")


def resolve_poses(args: argparse.Namespace, world: Map) -> tuple[Pose2D, Pose2D]:
    """Start and goal from ``--query`` or ``--start``/``--goal``.

    Raises:
        InputError: Both or neither forms given, or an unknown query.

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
    return Pose2D(*args.start), Pose2D(*args.goal)

