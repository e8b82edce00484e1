"""``visiwalk walk``: map and two poses in, footsteps, CoM and CoP (JSON) and figures out."""

from __future__ import annotations

import argparse
import sys

from visiwalk.cli import exit_codes
from visiwalk.cli.common import (
    add_planning_arguments,
    add_setting_arguments,
    check_planning_arguments,
    load_map_argument,
    resolve_poses,
    settings_from_arguments,
)
from visiwalk.cli.output import check_output_path
from visiwalk.cli.progress import progress_bar
from visiwalk.output import figure_bytes, json_bytes, write_files
from visiwalk.pipeline import FIELD_RESOLUTION, WalkSettings, walk

EXAMPLES = """examples:
  visiwalk walk --example garcia2013 --query paper -o walk.json --plot walk.png
  visiwalk walk maps/examples/garcia2013.yaml --query paper --noise-xy 0.2 --noise-yaw 10 \\
      --seed 3 -o noisy.json --plot noisy.png --plot-velocities noisy-velocities.png
  visiwalk walk maps/examples/office.yaml --start 3 4.5 -0.4 --goal 10.5 7 -1.66 -o office.json
  visiwalk walk --example garcia2013 --query paper --robot talos --wholebody -o talos.json

exit codes: 0 reached (independently verified), 3 no path (the reason on one line), 2 bad input,
4 solver failure, 5 the walk missed its promise: collided (sole on an obstacle, CoM inside the
robot radius), missed (goal not reached, final position or yaw error beyond the tolerance),
lost_view (landmark in view < 98 % of the time where the plan keeps it in view; the start
alignment, the plan's blind turns and a blind goal yaw excluded) or infeasible for the robot with
--wholebody; the reasons on one line, the JSON and figures are written."""


def register(subparsers) -> None:
    """Add the ``walk`` subcommand."""
    parser = subparsers.add_parser(
        "walk",
        help="plan and walk to a goal keeping a landmark in view (footsteps, CoM, CoP)",
        description=(
            "Global plan with visibility constraints, one heading field per sub-segment, and the "
            "closed-loop walking MPC driven by the fields (Garcia et al. 2013). Writes footsteps, "
            "CoM and CoP trajectories, sub-goals, velocities and metrics as JSON."
        ),
        epilog=EXAMPLES,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    add_planning_arguments(parser, seed_help="seed of the roadmap and the noise (default 0)")
    parser.add_argument("--no-lateral", action="store_true",
                        help="purely non-holonomic: no lateral motion near the rotation locus")
    add_setting_arguments(parser, WalkSettings(), "tick, i.e. with --noise-xy/--noise-yaw the 0.1 noise")
    parser.add_argument("--resolution", type=float, default=FIELD_RESOLUTION, metavar="R",
                        help=f"heading-field grid step in m (default {FIELD_RESOLUTION})")
    parser.add_argument("--solver", default=None, help="QP solver (default: the measured fastest)")
    parser.add_argument("--max-duration", type=float, default=WalkSettings.max_duration, metavar="S",
                        help=f"give up after S s of walking (default {WalkSettings.max_duration:g}; "
                             "the walk is then 'missed', exit 5)")
    parser.add_argument("--robot", default=None, metavar="NAME|FILE",
                        help="robot profile (biped, talos, a profile YAML) replacing the map's "
                             "robot.profile: its sole, feet separation, CoM height and hip-yaw window "
                             "drive the MPC")
    parser.add_argument("--wholebody", action="store_true",
                        help="check the walk on the robot's whole-body model (see visiwalk check); "
                             "infeasible: exit 5")
    parser.add_argument("-o", "--output", required=True, metavar="FILE", help="walk file (.json)")
    parser.add_argument("--plot", metavar="FILE", help="top-view figure (.png, .svg or .pdf)")
    parser.add_argument("--plot-velocities", metavar="FILE", help="velocity profiles figure")
    parser.set_defaults(handler=run)


def walk_settings_from_arguments(args: argparse.Namespace) -> WalkSettings:
    """The :class:`WalkSettings` of the command line (degrees converted to radians).

    Raises:
        InputError: A bad value; the library's message ``walk setting NAME ...``
            is given the option's name ``--NAME`` instead.
    """
    check_planning_arguments(args)
    base = WalkSettings(seed=args.seed, roadmap_size=args.roadmap_size, lateral=not args.no_lateral,
                        resolution=args.resolution, solver=args.solver, robot=args.robot,
                        wholebody=args.wholebody, max_duration=args.max_duration)
    return settings_from_arguments(args, base)


def run(args: argparse.Namespace) -> int:
    """Plan and walk; write the JSON and figures; exit code 0, or raise."""
    check_output_path(args.output, (".json",), "the walk file")
    for plot in (args.plot, args.plot_velocities):
        if plot:
            check_output_path(plot, (".png", ".svg", ".pdf"), "the figure")
    settings = walk_settings_from_arguments(args)
    world = load_map_argument(args)
    start, goal = resolve_poses(args, world)
    with progress_bar(not args.quiet) as bars:
        task = bars.add_task("walking", total=1.0)

        def report(stage: str, fraction: float) -> None:
            bars.update(task, description=stage, completed=fraction)

        walked = walk(world, start, goal, settings, progress=report)
    figures = []
    if args.plot or args.plot_velocities:
        from visiwalk.cli.walk_plot import velocity_figure, walk_figure

        title = walked.title()
        if args.plot:
            figures.append((walk_figure(world, walked, title=title, lateral=settings.lateral), args.plot))
        if args.plot_velocities:
            figures.append((velocity_figure(walked, title=title), args.plot_velocities))
    files = [(args.output, json_bytes(walked.to_json()))]
    files += [(path, figure_bytes(figure, path)) for figure, path in figures]
    write_files(files)
    print(f"{world.name}: {walked.summary()}")
    if walked.wholebody is not None:
        from visiwalk.cli.check_command import describe

        print(f"whole body: {describe(walked.wholebody)}")
    print(f"wrote {', '.join([args.output] + [path for _, path in figures])}")
    if walked.outcome != "reached":
        sys.stderr.write(f"visiwalk walk: {walked.outcome}: {'; '.join(walked.outcome_reasons)}\n")
        return exit_codes.MISSED_PROMISE
    return 0
