"""``visiwalk field``: precompute the heading field of one sub-goal (paper Sec. III-C)."""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

import numpy as np

from visiwalk.cli.output import check_output_path
from visiwalk.errors import InputError
from visiwalk.maps.io import MAX_MAGNITUDE
from visiwalk.maps.types import FOV
from visiwalk.output import figure_bytes, write_files
from visiwalk.planner.canonical import WORDS
from visiwalk.planner.field import HeadingField

#: Default grid step, m.
DEFAULT_RESOLUTION = 0.02
#: Default full width of the lateral band, m.
DEFAULT_LATERAL_WIDTH = 0.3


def register(subparsers) -> None:
    """Add the ``field`` subcommand."""
    parser = subparsers.add_parser(
        "field",
        help="precompute the optimal heading field towards a goal (npz, optional plot)",
        description=(
            "Evaluate the synthesis of shortest FOV-constrained paths towards GOAL on a grid: "
            "optimal heading theta*, its derivatives (never across a region border or the "
            "locus of in-place rotations), v*, omega*, path length, region, and the lateral "
            "band around the locus of in-place rotations (paper Sec. IV). Grids are indexed "
            "[iy, ix]; see visiwalk.planner.field."
        ),
        epilog=(
            "examples:\n"
            "  visiwalk field --goal -3 0 0 --landmark 0 0 --fov 30 -o field.npz --plot field.png\n"
            "  visiwalk field --goal 1 2 1.57 --landmark 3 3 --fov 45 --extent -2 6 -1 6 \\\n"
            "      --resolution 0.05 --lateral-width 0.4 -o field.npz --plot field.png --lateral"
        ),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--goal", nargs=3, type=float, required=True, metavar=("X", "Y", "YAW"),
                        help="sub-goal pose (m, m, rad); the yaw is stored, not used by the field")
    parser.add_argument("--landmark", nargs=2, type=float, required=True, metavar=("LX", "LY"),
                        help="landmark position (m)")
    parser.add_argument("--fov", type=float, required=True, metavar="DEG",
                        help="FOV half angle phi in degrees, 0 < phi < 180")
    parser.add_argument("--extent", nargs=4, type=float, metavar=("XMIN", "XMAX", "YMIN", "YMAX"),
                        help="grid extent in m (default: the box around goal and landmark, "
                        "padded by their distance)")
    parser.add_argument("--resolution", type=float, default=DEFAULT_RESOLUTION, metavar="R",
                        help=f"grid step in m (default {DEFAULT_RESOLUTION})")
    parser.add_argument("--lateral-width", type=float, default=DEFAULT_LATERAL_WIDTH, metavar="W",
                        help="full width in m of the lateral band around the locus of in-place "
                        f"rotations (default {DEFAULT_LATERAL_WIDTH}; 0 disables it)")
    parser.add_argument("-o", "--output", required=True, metavar="FILE",
                        help="output field file (.npz)")
    parser.add_argument("--plot", metavar="FILE", help="also draw the field (.png, .svg or .pdf)")
    parser.add_argument("--lateral", action="store_true",
                        help="plot the lateral-motion arrows in the band (paper Fig. 3(b))")
    parser.set_defaults(handler=run)


def default_extent(goal: tuple[float, float], landmark: tuple[float, float]):
    """Box around goal and landmark, padded on every side by their distance, in m."""
    distance = math.hypot(goal[0] - landmark[0], goal[1] - landmark[1])
    return (
        min(goal[0], landmark[0]) - distance,
        max(goal[0], landmark[0]) + distance,
        min(goal[1], landmark[1]) - distance,
        max(goal[1], landmark[1]) + distance,
    )


def validated_inputs(args: argparse.Namespace):
    """Check the arguments; return ``(goal, landmark, fov, extent)``.

    Raises:
        InputError: One clear line for the first bad value.

    """
    values = [*args.goal, *args.landmark, args.fov, args.resolution, args.lateral_width]
    if args.extent is not None:
        values.extend(args.extent)
    if not all(math.isfinite(value) for value in values):
        raise InputError("all numbers must be finite")
    if any(abs(value) > MAX_MAGNITUDE for value in values):
        raise InputError(f"all numbers must be at most {MAX_MAGNITUDE:g} in magnitude (m, degrees)")
    if not 0.0 < args.fov < 180.0:
        raise InputError(f"--fov must be a half angle in (0, 180) degrees, got {args.fov:g}")
    if not args.resolution > 0.0:
        raise InputError(f"--resolution must be > 0 m, got {args.resolution:g}")
    if args.lateral_width < 0.0:
        raise InputError(f"--lateral-width must be >= 0 m, got {args.lateral_width:g}")
    goal = tuple(args.goal)
    landmark = tuple(args.landmark)
    distance = math.hypot(goal[0] - landmark[0], goal[1] - landmark[1])
    if distance <= 1e-9 * max(1.0, *map(abs, goal[:2]), *map(abs, landmark)):
        raise InputError("--goal is at the landmark: the bearing is undefined there")
    extent = tuple(args.extent) if args.extent is not None else default_extent(goal, landmark)
    if not (extent[0] < extent[1] and extent[2] < extent[3]):
        raise InputError(f"--extent must satisfy XMIN < XMAX and YMIN < YMAX, got {extent}")
    return goal, landmark, FOV.symmetric(math.radians(args.fov)), extent


def run(args: argparse.Namespace) -> int:
    """Compute the field, write the npz (and the plot), print a summary."""
    goal, landmark, fov, extent = validated_inputs(args)
    check_output_path(args.output, (".npz",), "the field file")
    output = Path(args.output)
    plot = None
    if args.plot:
        check_output_path(args.plot, (".png", ".svg", ".pdf"), "the plot")
        plot = Path(args.plot)
    started = time.perf_counter()
    try:
        field = HeadingField.compute(goal=goal, fov=fov, landmark=landmark, extent=extent,
                                     resolution=args.resolution, lateral_width=args.lateral_width)
    except ValueError as error:
        raise InputError(str(error)) from None
    elapsed = time.perf_counter() - started
    files = [(output, field.to_npz_bytes())]
    if plot is not None:
        from visiwalk.cli.field_plot import field_figure

        files.append((plot, figure_bytes(field_figure(field, lateral=args.lateral), plot)))
    write_files(files)
    print(summary(field, elapsed))
    print(f"wrote {output}" + (f" and {plot}" if plot is not None else ""))
    return 0


def summary(field: HeadingField, elapsed: float) -> str:
    """A few lines describing a computed field."""
    ny, nx = field.shape
    xmin, xmax, ymin, ymax = field.extent
    total = field.region.size
    parts = []
    for code, word in enumerate(WORDS):
        count = int(np.count_nonzero(field.region == code))
        if count:
            parts.append(f"{word} {100.0 * count / total:.1f}%")
    return "\n".join([
        f"heading field {nx} x {ny} nodes, x [{xmin:g}, {xmax:g}] m, y [{ymin:g}, {ymax:g}] m, "
        f"step {field.resolution:g} m, computed in {elapsed:.2f} s",
        f"  goal ({field.goal.x:g}, {field.goal.y:g}, yaw {field.goal.yaw:.3g}), landmark "
        f"({field.landmark[0]:g}, {field.landmark[1]:g}), FOV half angle "
        f"{math.degrees(field.fov.half_angle):g} deg",
        "  regions " + ", ".join(parts),
        f"  derivatives valid on {100.0 * np.count_nonzero(field.derivative_valid) / total:.1f}% "
        f"of the nodes; lateral band {int(np.count_nonzero(field.lateral))} nodes "
        f"(width {field.lateral_width:g} m)",
    ])
