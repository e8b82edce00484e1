"""Argument helpers shared by the subcommands (maps, poses, queries)."""

from __future__ import annotations

import argparse
import math
from collections.abc import Sequence
from pathlib import Path

from visiwalk.errors import InputError
from visiwalk.maps import Map, Pose2D
from visiwalk.maps.io import MAX_MAGNITUDE
from visiwalk.planner.limits import DEFAULT_ROADMAP_SIZE, ROADMAP_SIZE_MAX


def add_pose_arguments(parser: argparse.ArgumentParser) -> None:
    """Add ``--start X Y YAW``, ``--goal X Y YAW`` and ``--query NAME``."""
    parser.add_argument("--start", nargs=3, type=float, metavar=("X", "Y", "YAW"),
                        help="start pose (m, m, rad)")
    parser.add_argument("--goal", nargs=3, type=float, metavar=("X", "Y", "YAW"),
                        help="goal pose (m, m, rad)")
    parser.add_argument("--query", metavar="NAME", help="use a start/goal pair shipped in the map")


def add_map_argument(parser: argparse.ArgumentParser) -> None:
    """Add ``MAP`` (a file) and ``--example NAME`` (a shipped map), one of the two required."""
    parser.add_argument("map", metavar="MAP", nargs="?", help="map file (.yaml, .yml or .json)")
    parser.add_argument("--example", metavar="NAME",
                        help="a shipped example map instead of MAP (list: visiwalk map list)")


def example_maps() -> dict[str, tuple[Path, str]]:
    """The shipped example maps: name -> (file, one-line description), sorted by name."""
    from importlib import resources

    import yaml

    folder = Path(str(resources.files("visiwalk.maps").joinpath("examples")))
    found = {}
    for path in sorted(folder.glob("*.yaml")):
        document = yaml.safe_load(path.read_text())
        description = document.get("description", "") if isinstance(document, dict) else ""
        found[path.stem] = (path, " ".join(str(description).split()))
    return found


def example_path(name: str) -> str:
    """The file of the shipped example map ``name``.

    Raises:
        InputError: No shipped map has that name (the message lists them).
    """
    examples = example_maps()
    if name not in examples:
        raise InputError(f"--example: no shipped map {name!r} (choose from {', '.join(examples)}; "
                         "see visiwalk map list)")
    return str(examples[name][0])


def resolve_map_argument(args: argparse.Namespace) -> str:
    """The map file named by ``MAP`` or ``--example NAME``; also stored back in ``args.map``.

    Raises:
        InputError: Both or neither given, or an unknown example name.
    """
    if args.example is not None:
        if args.map is not None:
            raise InputError("give either MAP or --example NAME, not both")
        args.map = example_path(args.example)
    elif args.map is None:
        raise InputError("give a map file MAP or --example NAME (see visiwalk map list)")
    return args.map


def load_map_argument(args: argparse.Namespace) -> Map:
    """Load the map of ``MAP`` / ``--example`` (schema and geometry checks, free space built)."""
    from visiwalk.maps import load_map

    return load_map(resolve_map_argument(args)).build_geometry()


def add_planning_arguments(parser: argparse.ArgumentParser, seed_help: str) -> None:
    """Add ``MAP``/``--example``, the pose options, ``--seed`` and ``--roadmap-size`` (``plan``, ``walk``)."""
    add_map_argument(parser)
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
        InputError: One line naming the option when a number is not finite
            or beyond :data:`visiwalk.maps.io.MAX_MAGNITUDE`.

    """
    shown = " ".join(f"{value:g}" for value in values)
    if not all(math.isfinite(value) for value in values):
        raise InputError(f"{option} values must be finite numbers, got {shown}")
    if any(abs(value) > MAX_MAGNITUDE for value in values):
        raise InputError(f"{option} values must be at most {MAX_MAGNITUDE:g} in magnitude, got {shown}")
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



#: Experiment-setting options: (flag, WalkSettings attribute, metavar, degrees?, help).
SETTING_OPTIONS = (
    ("--noise-xy", "noise_xy", "M", False, "measurement noise, standard deviation on x and y in m"),
    ("--noise-yaw", "noise_yaw", "DEG", True, "measurement noise, standard deviation on the yaw in degrees"),
    ("--noise-tau", "noise_time_constant", "S", False, "correlation time of the ar1 noise in s"),
    ("--slip-xy", "slip_xy", "M", False, "slip at every landing, standard deviation in m"),
    ("--slip-yaw", "slip_yaw", "DEG", True, "turn of the slip at every landing, standard deviation in °"),
    ("--drift-xy", "drift_xy", "M", False, "push of the true CoM at every tick, standard deviation in m"),
    ("--drift-yaw", "drift_yaw", "DEG", True, "push of the trunk yaw at every tick, standard deviation in °"),
    ("--lateral-width", "lateral_width", "M", False,
     "full width of the lateral band in m (default: 4 x --noise-xy, at least 0.3)"),
    ("--speed", "speed", "V", False, "walking speed in m/s"),
    ("--approach-radius", "approach_radius", "M", False,
     "distance to the goal in m below which the approach reference replaces the field (0: off)"),
    ("--fov", "fov_half_angle", "DEG", True, "FOV half-angle in degrees (default: the map's sensor)"),
)

#: Generator limits with their own option: (flag, WalkingParameters field, metavar, degrees?, help).
LIMIT_OPTIONS = (
    ("--feet-crossing-max", "feet_crossing_max", "DEG", True,
     "largest crossing (toe-in) yaw of a footstep relative to the other foot"),
    ("--hip-yaw-rate-max", "hip_yaw_rate_max", "RAD_S", False,
     "hip-yaw speed of a swing in rad/s (opening the feet: at most this times the step period)"),
    ("--trunk-yaw-rate-max", "trunk_yaw_rate_max", "RAD_S", False, "largest trunk yaw rate in rad/s"),
)


def add_setting_arguments(parser: argparse.ArgumentParser, defaults, noise_default: str) -> None:
    """Add the experiment settings (noise model and levels, band, limits, approach, FOV, speed).

    Args:
        parser: The subcommand's parser.
        defaults: The :class:`visiwalk.pipeline.WalkSettings` an option left out keeps.
        noise_default: How the help names the default noise.
    """
    group = parser.add_argument_group("experiment settings (every one is recorded in the walk JSON)")
    group.add_argument("--noise", metavar="KINDS", default=None,
                       help="noise kinds, comma-separated: tick (white estimate error every 0.1 s), step "
                            "(redrawn at each landing), ar1 (correlated, --noise-tau), slip (the robot "
                            "slides at each landing), drift (the true CoM is pushed every tick), or none "
                            f"(default: {noise_default})")
    for flag, name, metavar, degrees, text in SETTING_OPTIONS:
        value = getattr(defaults, name)
        if value is not None and degrees:
            value = round(math.degrees(value), 6)
        shown = "" if value is None else f" (default {value:g})"
        group.add_argument(flag, type=float, default=None, metavar=metavar, help=text + shown)
    for flag, _, metavar, degrees, text in LIMIT_OPTIONS:
        group.add_argument(flag, type=float, default=None, metavar=metavar,
                           help=text + (" in degrees" if degrees else ""))
    group.add_argument("--walking", action="append", default=[], metavar="NAME=VALUE",
                       help="override any pattern-generator parameter (SI units), e.g. "
                            "--walking hip_yaw_rate_max=1.5; repeatable")


def settings_from_arguments(args: argparse.Namespace, base):
    """``base`` with the experiment-setting options given on the command line.

    Raises:
        InputError: A bad value, named by its option.
    """
    from dataclasses import replace

    changes: dict = {}
    if args.noise is not None:
        kinds = tuple(kind.strip() for kind in args.noise.split(",") if kind.strip())
        changes["noise"] = () if kinds in ((), ("none",)) else kinds
    for flag, name, _, degrees, _ in SETTING_OPTIONS:
        value = getattr(args, flag[2:].replace("-", "_"))
        if value is not None:
            if not math.isfinite(value):
                raise InputError(f"{flag} must be a finite number, got {value}")
            changes[name] = math.radians(value) if degrees else value
    walking = dict(base.walking)
    for flag, name, _, degrees, _ in LIMIT_OPTIONS:
        value = getattr(args, flag[2:].replace("-", "_"))
        if value is not None:
            walking[name] = math.radians(value) if degrees else value
    for item in args.walking:
        name, separator, text = item.partition("=")
        try:
            walking[name.strip()] = float(text)
        except ValueError:
            raise InputError(f"--walking expects NAME=VALUE with a number, got {item!r}") from None
        if not separator:
            raise InputError(f"--walking expects NAME=VALUE, got {item!r}")
    if walking:
        changes["walking"] = tuple(sorted(walking.items()))
    try:
        return replace(base, **changes)
    except InputError as error:
        message = str(error)
        for flag, name, *_ in SETTING_OPTIONS:
            prefix = f"walk setting {name} "
            if message.startswith(prefix):
                message = f"{flag} " + message[len(prefix):]
        raise InputError(message) from None
