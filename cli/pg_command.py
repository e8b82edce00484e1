"""``visiwalk pg``: the walking pattern generator alone, constant reference, flat ground."""

from __future__ import annotations

import argparse
import math

from visiwalk.cli.common import pose_from_option
from visiwalk.cli.output import check_output_path
from visiwalk.errors import InputError
from visiwalk.output import figure_bytes, json_bytes, write_files


def register(subparsers) -> None:
    """Add the ``pg`` subcommand."""
    from visiwalk.pg.qp import DEFAULT_SOLVER, SOLVER_OPTIONS

    parser = subparsers.add_parser(
        "pg",
        help="run the walking pattern generator with a constant velocity reference",
        description="Run the Herdt walking MPC (CasADi, automatic footsteps) with a constant "
        "robot-frame reference (vx, vy, wz), like jrl-walkgen's 'HerdtOnline 0.2 0 0'. "
        "Starts and stops in double support.",
        epilog="examples:\n  visiwalk pg --vref 0.2 0 0 --duration 10 -o pg.json --plot pg.png\n"
        "  visiwalk pg --vref 0.15 0 0.1 --duration 8 --solver qpoases -o turn.json",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--vref", nargs=3, type=float, required=True, metavar=("VX", "VY", "WZ"),
                        help="reference velocity in the trunk frame (m/s, m/s, rad/s)")
    parser.add_argument("--duration", type=float, required=True, metavar="S",
                        help="walking time before the stop, in s")
    parser.add_argument("--solver", default=DEFAULT_SOLVER, choices=sorted(SOLVER_OPTIONS),
                        help=f"QP solver (CasADi conic plugin, default {DEFAULT_SOLVER})")
    parser.add_argument("--start", nargs=3, type=float, default=(0.0, 0.0, 0.0),
                        metavar=("X", "Y", "YAW"), help="initial pose (m, m, rad), default 0 0 0")
    parser.add_argument("--no-stop", action="store_true",
                        help="end after DURATION without closing the stance")
    parser.add_argument("-o", "--output", required=True, metavar="FILE", help="JSON result file")
    parser.add_argument("--plot", metavar="FILE", help="also draw the walk (.png, .svg or .pdf)")
    parser.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Simulate, write the JSON (and the plot), print a summary line."""
    from visiwalk.metrics import walk_metrics
    from visiwalk.pg.walk import SimulationSettings, simulate_constant
    from visiwalk.results import walk_result_to_json

    if not all(math.isfinite(value) for value in args.vref):
        raise InputError("--vref values must be finite numbers")
    if not (math.isfinite(args.duration) and 0.0 < args.duration <= 3600.0):
        raise InputError(f"--duration must lie in (0, 3600] s, got {args.duration}")
    start = pose_from_option(args.start, "--start")
    check_output_path(args.output, (".json",), "the result file")
    if args.plot is not None:
        check_output_path(args.plot, (".png", ".svg", ".pdf"), "the plot")
    result = simulate_constant(tuple(args.vref), args.duration, start=start,
                               settings=SimulationSettings(solver=args.solver), stop=not args.no_stop)
    metrics = walk_metrics(result)
    document = walk_result_to_json(result, metrics, {"command": "pg", "reference": list(args.vref),
                                                     "duration": args.duration})
    files = [(args.output, json_bytes(document))]
    if args.plot is not None:
        from visiwalk.cli.pg_plot import walk_figure

        vx, vy, wz = args.vref
        figure = walk_figure(result, title=f"visiwalk pg --vref {vx:g} {vy:g} {wz:g} "
                                           f"({args.solver})")
        files.append((args.plot, figure_bytes(figure, args.plot)))
    write_files(files)
    print(f"{len(result.footsteps)} footsteps over {metrics['walking_time_s']:.1f} s, "
          f"CoM path {metrics['path_length_m']:.2f} m, iteration median "
          f"{metrics['iteration_median_s'] * 1e6:.0f} us ({args.solver}), "
          f"{metrics['softened_solves']} softened solves -> {args.output}")
    return 0
