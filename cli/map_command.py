"""``visiwalk map list|validate|show|import-grid``: list, check, summarise, draw maps; import a grid."""

from __future__ import annotations

import argparse
import math

from visiwalk.cli.common import add_map_argument, example_maps, load_map_argument
from visiwalk.maps import Map
from visiwalk.output import figure_bytes, write_file


def register(subparsers) -> None:
    """Add the ``map`` subcommand and its ``list``, ``validate``, ``show`` and ``import-grid`` actions."""
    parser = subparsers.add_parser(
        "map",
        help="list, validate, summarise and draw map files",
        description="Validate, summarise and draw map files.",
        epilog="examples:\n  visiwalk map list\n  visiwalk map validate maps/examples/office.yaml\n"
        "  visiwalk map show --example office\n"
        "  visiwalk map show maps/examples/office.yaml --plot office.png\n"
        "  visiwalk map import-grid maps/examples/grids/office.yaml --landmark poster 2 6.5 -o office.yaml",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    actions = parser.add_subparsers(dest="map_action", metavar="ACTION", parser_class=type(parser))
    actions.required = True
    listing = actions.add_parser("list", help="list the shipped example maps (for --example NAME)")
    listing.set_defaults(handler=run_list)
    validate = actions.add_parser("validate", help="check a map file against the schema and its geometry")
    add_map_argument(validate)
    validate.set_defaults(handler=run_validate)
    show = actions.add_parser("show", help="print a summary and optionally draw the map")
    add_map_argument(show)
    show.add_argument("--plot", metavar="FILE", help="write a picture (.png, .svg or .pdf)")
    show.set_defaults(handler=run_show)
    from visiwalk.cli.grid_command import register_action

    register_action(actions)


def run_list(args: argparse.Namespace) -> int:
    """Print each shipped example map with its one-line description."""
    examples = example_maps()
    width = max(map(len, examples), default=0)
    for name, (_, description) in examples.items():
        print(f"{name:<{width}}  {description}")
    return 0


def run_validate(args: argparse.Namespace) -> int:
    """Load the map (schema and geometry checks) and build its free space."""
    world = load_map_argument(args)
    print(f"{args.map}: valid ({len(world.obstacles)} obstacles, {len(world.landmarks)} landmarks, "
          f"{len(world.queries)} queries)")
    return 0


def summary(world: Map) -> str:
    """A human summary of a map: obstacles, landmarks, free area per landmark."""
    xmin, ymin, xmax, ymax = world.bounds
    kinds: dict[str, int] = {}
    for obstacle in world.obstacles:
        kinds[obstacle.kind] = kinds.get(obstacle.kind, 0) + 1
    lines = [
        f"map {world.name!r} ({world.source})",
        f"  bounds      x [{xmin:g}, {xmax:g}] m, y [{ymin:g}, {ymax:g}] m "
        f"({(xmax - xmin) * (ymax - ymin):.2f} m²)",
        f"  robot       radius {world.robot.radius:g} m, sole {world.robot.foot_length:g} x "
        f"{world.robot.foot_width:g} m",
        f"  sensor      FOV half-angle {math.degrees(world.sensor.fov_half_angle):.1f}°",
        f"  obstacles   {len(world.obstacles)}"
        + (" (" + ", ".join(f"{count} {kind}" for kind, count in sorted(kinds.items())) + ")"
           if kinds else "")
        + f", {world.obstacle_geometry.area if world.obstacles else 0.0:.2f} m²",
        f"  landmarks   {len(world.landmarks)}",
    ]
    for index, landmark in enumerate(world.landmarks):
        lines.append(
            f"    {landmark.name:<12} at ({landmark.position[0]:g}, {landmark.position[1]:g}), range "
            f"[{landmark.range_min:g}, {landmark.range_max:g}] m, shadow {world.shadow(index).area:.2f} m², "
            f"free {world.free_area(index):.2f} m²"
        )
    lines.append(f"  queries     {len(world.queries)}")
    for query in world.queries:
        lines.append(
            f"    {query.name:<12} ({query.start.x:g}, {query.start.y:g}, {query.start.yaw:.3g}) -> "
            f"({query.goal.x:g}, {query.goal.y:g}, {query.goal.yaw:.3g})"
            + ("" if query.reachable else "  [built to be unreachable]")
        )
    return "\n".join(lines)


def map_figure(world: Map):
    """The picture of ``visiwalk map show``: obstacles, inflation, shadows, ranges, queries."""
    from visiwalk.cli.map_plot import draw_map, new_figure

    figure, axes = new_figure()
    draw_map(axes, world, free_space=True)
    for query in world.queries:
        for pose, marker in ((query.start, "o"), (query.goal, "X")):
            axes.plot(pose.x, pose.y, marker=marker, color="tab:green", markeredgecolor="black", ls="none")
            axes.arrow(pose.x, pose.y, 0.35 * math.cos(pose.yaw), 0.35 * math.sin(pose.yaw),
                       width=0.02, color="tab:green", length_includes_head=True)
    axes.set_title(f"{world.name}: shadows, inflated obstacles, sensor ranges")
    axes.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7)
    return figure


def run_show(args: argparse.Namespace) -> int:
    """Print the summary and write the picture if asked."""
    world = load_map_argument(args)
    print(summary(world))
    if args.plot:
        write_file(args.plot, figure_bytes(map_figure(world), args.plot))
        print(f"wrote {args.plot}")
    return 0
