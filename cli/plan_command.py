"""``visiwalk plan``: global plan with visibility constraints, as JSON (and a figure)."""

from __future__ import annotations

import argparse

from visiwalk.cli.common import (
    add_planning_arguments,
    check_planning_arguments,
    load_map_argument,
    resolve_poses,
)
from visiwalk.cli.output import check_output_path
from visiwalk.output import figure_bytes, json_bytes, write_files
from visiwalk.planner.global_planner import build_map_roadmap, plan

EXAMPLES = """examples:
  visiwalk plan --example garcia2013 --query paper -o plan.json --plot plan.png
  visiwalk plan maps/examples/office.yaml --start 1.5 4 0 --goal 11 4 0 -o office.json
  visiwalk plan maps/examples/office.yaml --query diagonal --seed 3 --roadmap-size 3000 \\
      -o diagonal.json --plot diagonal.svg --plot-roadmap

exit codes: 0 plan found, 3 no path (the reason on one line), 2 bad input."""


def register(subparsers) -> None:
    """Add the ``plan`` subcommand."""
    parser = subparsers.add_parser(
        "plan",
        help="plan a path that keeps a landmark in view, with footprints",
        description=(
            "Plan a path for a disk-shaped differential-drive robot that keeps a landmark in its "
            "field of view among obstacles (Garcia et al. 2013, Sec. II): optimal FOV-constrained "
            "primitives between sub-goals found on an OMPL roadmap, and baseline footprints."
        ),
        epilog=EXAMPLES,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    add_planning_arguments(parser, seed_help="roadmap seed (default 0)")
    parser.add_argument("--switch", choices=("rotate", "fov"), default="rotate",
                        help="landmark changes: 'rotate' anywhere both are usable (turning in place), "
                             "'fov' only where one heading sees both (default rotate)")
    parser.add_argument("--strict-headings", action="store_true",
                        help="the start and goal yaws must keep a landmark in view")
    parser.add_argument("-o", "--output", required=True, metavar="FILE", help="plan file (.json)")
    parser.add_argument("--plot", metavar="FILE", help="write a figure (.png, .svg or .pdf)")
    parser.add_argument("--plot-roadmap", action="store_true", help="draw the roadmap on the figure")
    parser.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Plan, write the JSON (and the figure); exit code 0, or raise."""
    check_output_path(args.output, (".json",), "the plan file")
    if args.plot:
        check_output_path(args.plot, (".png", ".svg", ".pdf"), "the figure")
    check_planning_arguments(args)
    world = load_map_argument(args)
    start, goal = resolve_poses(args, world)
    result = plan(world, start, goal, seed=args.seed, roadmap_size=args.roadmap_size,
                  strict_headings=args.strict_headings, landmark_switch=args.switch)
    files = [(args.output, json_bytes(result.to_json()))]
    if args.plot:
        from visiwalk.cli.plan_plot import plan_figure

        roadmap = None
        if args.plot_roadmap:
            roadmap = result.roadmap or build_map_roadmap(world, args.roadmap_size, seed=args.seed)
        files.append((args.plot, figure_bytes(plan_figure(world, result, roadmap=roadmap), args.plot)))
    write_files(files)
    print(
        f"{world.name}: {len(result.subsegments)} sub-segments "
        f"({', '.join(segment.word for segment in result.subsegments[:5])}"
        f"{', ...' if len(result.subsegments) > 5 else ''}), {result.length:.3f} m, "
        f"{len(result.footprints)} footsteps, roadmap {result.stats.roadmap_size} vertices, "
        f"depth {result.stats.recursion_depth}, {result.stats.planning_time * 1e3:.0f} ms"
    )
    print(f"wrote {args.output}")
    if args.plot:
        print(f"wrote {args.plot}")
    return 0
