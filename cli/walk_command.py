"""``visiwalk walk``: map and two poses in, footsteps, CoM and CoP (JSON) and figures out."""

from __future__ import annotations

import argparse
import math

import numpy as np

from visiwalk.cli.common import (
    add_planning_arguments,
    check_planning_arguments,
    load_map_argument,
    resolve_poses,
)
from visiwalk.cli.output import check_output_path, figure_bytes, json_bytes, write_all_atomic
from visiwalk.cli.pipeline import FIELD_RESOLUTION, LATERAL_WIDTH, WalkSettings, run_walk
from visiwalk.cli.progress import progress_bar

EXAMPLES = """examples:
  visiwalk walk --example garcia2013 --query paper -o walk.json --plot walk.png
  visiwalk walk maps/examples/garcia2013.yaml --query paper --noise-xy 0.2 --noise-yaw 10 \\
      --seed 3 -o noisy.json --plot noisy.png --plot-velocities noisy-velocities.png
  visiwalk walk maps/examples/office.yaml --start 3 4.5 -0.4 --goal 10.5 7 -1.66 -o office.json

exit codes: 0 walked, 3 no path (the reason on one line), 2 bad input, 4 solver failure."""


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
    parser.add_argument("--noise-xy", type=float, default=0.0, metavar="S",
                        help="localisation noise, standard deviation on x and y in m (paper: 0.2)")
    parser.add_argument("--noise-yaw", type=float, default=0.0, metavar="DEG",
                        help="localisation noise, standard deviation on the yaw in degrees (paper: 10)")
    parser.add_argument("--no-lateral", action="store_true",
                        help="purely non-holonomic: no lateral motion near the rotation locus")
    parser.add_argument("--lateral-width", type=float, default=LATERAL_WIDTH, metavar="W",
                        help=f"full width of the lateral band in m (default {LATERAL_WIDTH})")
    parser.add_argument("--speed", type=float, default=0.2, metavar="V",
                        help="walking speed in m/s (default 0.2)")
    parser.add_argument("--resolution", type=float, default=FIELD_RESOLUTION, metavar="R",
                        help=f"heading-field grid step in m (default {FIELD_RESOLUTION})")
    parser.add_argument("--solver", default=None, help="QP solver (default: the measured fastest)")
    parser.add_argument("-o", "--output", required=True, metavar="FILE", help="walk file (.json)")
    parser.add_argument("--plot", metavar="FILE", help="top-view figure (.png, .svg or .pdf)")
    parser.add_argument("--plot-velocities", metavar="FILE", help="velocity profiles figure")
    parser.set_defaults(handler=run)


def settings_from_arguments(args: argparse.Namespace) -> WalkSettings:
    """The :class:`WalkSettings` of the command line (degrees converted to radians)."""
    check_planning_arguments(args)
    return WalkSettings(
        seed=args.seed,
        roadmap_size=args.roadmap_size,
        noise_xy=args.noise_xy,
        noise_yaw=math.radians(args.noise_yaw),
        lateral=not args.no_lateral,
        lateral_width=args.lateral_width,
        speed=args.speed,
        resolution=args.resolution,
        solver=args.solver,
    )


def walk_document(world, outcome, settings: WalkSettings) -> dict:
    """The JSON document of ``visiwalk walk`` (layout of ``cli/schemas/walk.schema.json``)."""
    from visiwalk.cli.walk_json import pose_document, walk_result_to_json

    result = outcome.result
    yaw = np.unwrap(result.trunk_yaw[:, 1])
    yaw_rate = np.gradient(yaw, result.trunk_yaw[:, 0]) if len(yaw) > 1 else np.zeros_like(yaw)
    velocities = np.column_stack([result.com_velocity, yaw_rate])

    extra = {
        "command": "walk",
        "map": {"name": world.name, "source": world.source},
        "settings": {
            "seed": settings.seed, "roadmap_size": settings.roadmap_size, "noise_xy": settings.noise_xy,
            "noise_yaw": settings.noise_yaw, "lateral": settings.lateral,
            "lateral_width": settings.lateral_width, "speed": settings.speed,
            "field_resolution": [field.resolution for field in outcome.fields],
        },
        "start": pose_document(outcome.plan.start),
        "goal": pose_document(outcome.plan.goal),
        "subgoals": [pose_document(subgoal) for subgoal in outcome.plan.subgoals],
        "segments": [
            {"landmark": segment.landmark, "word": segment.word, "length": segment.length,
             "start": pose_document(segment.start), "goal": pose_document(segment.goal)}
            for segment in outcome.plan.subsegments
        ],
        "velocities": np.round(velocities, 9).tolist(),
        "com_segment": outcome.active_segment.tolist(),
        "stage_times": dict(outcome.stage_times),
        "metrics": dict(outcome.metrics),
    }
    return walk_result_to_json(result, extra)


def describe(outcome) -> str:
    """One-line summary of a walk."""
    metrics = outcome.metrics
    return (
        f"{metrics['steps']} steps, {metrics['walking_time_s']:.1f} s, CoM path "
        f"{metrics['path_length_m']:.2f} m (plan {outcome.plan.length:.2f} m, "
        f"{len(outcome.plan.subsegments)} sub-segments), final error "
        f"{metrics['final_position_error_m']:.3f} m, landmark in FOV "
        f"{100 * metrics['landmark_in_fov_fraction']:.1f} %, in-place rotations "
        f"{metrics['in_place_rotations']}, peak foot yaw rate "
        f"{math.degrees(metrics['peak_foot_yaw_rate_rad_s']):.1f} °/s"
    )


def run(args: argparse.Namespace) -> int:
    """Plan and walk; write the JSON and figures; exit code 0, or raise."""
    check_output_path(args.output, (".json",), "the walk file")
    for plot in (args.plot, args.plot_velocities):
        if plot:
            check_output_path(plot, (".png", ".svg", ".pdf"), "the figure")
    settings = settings_from_arguments(args)
    world = load_map_argument(args)
    start, goal = resolve_poses(args, world)
    with progress_bar(not args.quiet) as bars:
        task = bars.add_task("walking", total=1.0)

        def report(stage: str, fraction: float) -> None:
            bars.update(task, description=stage, completed=fraction)

        outcome = run_walk(world, start, goal, settings, progress=report)
    document = walk_document(world, outcome, settings)
    figures = []
    if args.plot or args.plot_velocities:
        from visiwalk.cli.walk_plot import velocity_figure, walk_figure

        title = f"{world.name}: {'lateral' if settings.lateral else 'non-holonomic'} field"
        if settings.noise_xy or settings.noise_yaw:
            title += f", noise {settings.noise_xy:g} m / {math.degrees(settings.noise_yaw):g}°"
        if args.plot:
            figures.append((walk_figure(world, outcome, title=title, lateral=settings.lateral), args.plot))
        if args.plot_velocities:
            figures.append((velocity_figure(outcome, title=title), args.plot_velocities))
    files = [(args.output, json_bytes(document))]
    files += [(path, figure_bytes(figure, path)) for figure, path in figures]
    write_all_atomic(files)
    print(f"{world.name}: {describe(outcome)}")
    print(f"wrote {', '.join([args.output] + [path for _, path in figures])}")
    return 0
