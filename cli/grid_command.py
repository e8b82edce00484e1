"""``visiwalk map import-grid``: a visiwalk map whose obstacles come from a ROS map_server grid."""

from __future__ import annotations

import argparse
import math
import os
from pathlib import Path

import yaml

from visiwalk.cli.output import check_output_path
from visiwalk.errors import InputError
from visiwalk.output import write_file

EXAMPLES = """examples:
  visiwalk map import-grid maps/examples/grids/office.yaml --landmark poster 2 6.5 \\
      --landmark door_sign 10 1.5 --query diagonal 3 4.5 0 10.5 7 -1.66 -o office_from_grid.yaml
  visiwalk map import-grid lab.yaml --landmark tag 1 2 --unknown free --tolerance 0.02 -o lab_map.yaml"""


def register_action(actions) -> None:
    """Add the ``import-grid`` action to the ``map`` subcommand's actions."""
    parser = actions.add_parser(
        "import-grid",
        help="write a map whose obstacles are a ROS map_server occupancy grid (YAML + PGM/PNG)",
        description=(
            "Write a visiwalk map file that takes its obstacles from a ROS map_server / nav2 occupancy "
            "grid (all three modes, negate, thresholds, origin with yaw). Occupied cells, and unknown "
            "ones unless --unknown free, become polygons that cover every such cell. Landmarks, "
            "queries, robot and sensor are given here."
        ),
        epilog=EXAMPLES,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("grid", metavar="MAP_SERVER_YAML", help="map_server YAML (image, resolution, ...)")
    parser.add_argument("--landmark", nargs=3, action="append", required=True, metavar=("NAME", "X", "Y"),
                        help="a landmark (name, m, m); repeat for more")
    parser.add_argument("--query", nargs=7, action="append", default=[],
                        metavar=("NAME", "SX", "SY", "SYAW", "GX", "GY", "GYAW"),
                        help="a named start/goal pair (m, m, rad); repeat for more")
    parser.add_argument("--unknown", choices=("obstacle", "free"), default="obstacle",
                        help="what unknown cells are (default obstacle)")
    parser.add_argument("--tolerance", type=float, default=None, metavar="M",
                        help="simplification tolerance in m (default half a cell; obstacles grow by "
                             "at most twice it)")
    parser.add_argument("--fov", type=float, default=45.0, metavar="DEG", help="FOV half-angle (default 45)")
    parser.add_argument("--robot-radius", type=float, default=None, metavar="R", help="robot radius, m")
    parser.add_argument("--name", default=None, help="map name (default: the grid file's stem)")
    parser.add_argument("-o", "--output", required=True, metavar="FILE", help="map file (.yaml or .json)")
    parser.set_defaults(handler=run)


def _finite(values, option: str) -> list[float]:
    try:
        numbers = [float(value) for value in values]
    except ValueError:
        raise InputError(f"{option} needs numbers, got {' '.join(values)}") from None
    if not all(math.isfinite(number) for number in numbers):
        raise InputError(f"{option} values must be finite numbers, got {' '.join(values)}")
    return numbers


def run(args: argparse.Namespace) -> int:
    """Build the document, check that it loads, write it atomically."""
    from visiwalk.maps import io as maps_io
    from visiwalk.maps.grid import grid_map_document

    check_output_path(args.output, (".yaml", ".yml", ".json"), "the map file")
    landmarks = [(name, *_finite(xy, "--landmark")) for name, *xy in args.landmark]
    queries = []
    for name, *numbers in args.query:
        values = _finite(numbers, "--query")
        queries.append((name, values[:3], values[3:]))
    if args.robot_radius is not None and not (math.isfinite(args.robot_radius) and args.robot_radius > 0):
        raise InputError(f"--robot-radius must be a positive number of m, got {args.robot_radius}")
    if not (math.isfinite(args.fov) and 0 < args.fov < 180):
        raise InputError(f"--fov must be in (0, 180) degrees, got {args.fov}")
    output = Path(args.output)
    folder = output.parent if str(output.parent) else Path(".")
    document = grid_map_document(
        args.grid, landmarks, queries, name=args.name, unknown=args.unknown, tolerance=args.tolerance,
        robot={"radius": args.robot_radius} if args.robot_radius else None,
        sensor={"fov_half_angle_deg": args.fov}, relative_to=folder,
    )
    world = maps_io.map_from_document(document, source=str(output), base_dir=folder)
    if output.suffix.lower() == ".json":
        text = maps_io.json.dumps(document, indent=1) + "\n"
    else:
        text = yaml.safe_dump(document, sort_keys=False, default_flow_style=None)
    write_file(output, text.encode())
    polygons = world.obstacles[0].polygon
    parts = len(getattr(polygons, "geoms", [polygons]))
    print(f"{os.fspath(output)}: {parts} obstacle polygons, {polygons.area:.2f} m² from {args.grid}")
    return 0
