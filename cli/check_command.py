"""``visiwalk check``: a walk file checked on a whole-body model (pinocchio)."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from visiwalk.cli import exit_codes
from visiwalk.cli.output import check_output_path
from visiwalk.errors import InputError
from visiwalk.output import figure_bytes, json_bytes, write_files

EXAMPLES = """examples:
  visiwalk walk maps/examples/garcia2013.yaml --query paper -o walk.json
  visiwalk check walk.json -o report.json --plot margins.png --plot-camera camera.png
  visiwalk check walk.json --robot talos -o talos.json        # needs visiwalk[robots]
  visiwalk check walk.json --robot my_robot.urdf -o report.json   # my_robot.yaml beside it

exit codes: 0 feasible, 5 infeasible for the robot (first time, joint and excess on one line;
the report is still written), 2 bad input (walk file, robot, option)."""


def register(subparsers) -> None:
    """Add the ``check`` subcommand."""
    parser = subparsers.add_parser(
        "check",
        help="check a walk on a whole-body humanoid model (IK per sample, joint limits, camera)",
        description=(
            "Per sample of the walk: an IK with both soles, the CoM at the planned height and the "
            "base yaw = trunk yaw (pinocchio, damped least squares, warm-started); joint-limit margins, "
            "reach failures, task residuals, and the camera's optical axis against the landmark in 3-D. "
            "The built-in biped is sized from the walk's parameters; see docs/wholebody.md."
        ),
        epilog=EXAMPLES,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("walk", metavar="WALK.json", help="walk file written by visiwalk walk or pg")
    parser.add_argument("--robot", default=None, metavar="NAME|FILE",
                        help="biped (built-in), talos, a profile YAML, or a URDF with a YAML beside it "
                             "(default: the profile of the walk's map, else the biped)")
    parser.add_argument("--map", metavar="FILE", help="the walk's map (default: the map the walk names)")
    parser.add_argument("--example", metavar="NAME",
                        help="a shipped example map as --map (list: visiwalk map list)")
    parser.add_argument("--sample-period", type=float, default=None, metavar="S",
                        help="check samples about S seconds apart (default: every CoM row)")
    parser.add_argument("--lift-height", type=float, default=None, metavar="H",
                        help="swing-foot height at mid-swing in m (default 0.05)")
    parser.add_argument("--landmark-height", type=float, default=None, metavar="Z",
                        help="landmark height in m when the map gives none (default: the camera's height)")
    parser.add_argument("--rows", action="store_true", help="per-sample rows in the report")
    parser.add_argument("-o", "--output", required=True, metavar="FILE", help="report file (.json)")
    parser.add_argument("--plot", metavar="FILE", help="joint margins over time (.png, .svg or .pdf)")
    parser.add_argument("--plot-camera", metavar="FILE", help="the camera's view cone on the walk")
    parser.set_defaults(handler=run)


def _settings(args: argparse.Namespace):
    from visiwalk.wholebody.check import CheckSettings
    from visiwalk.wholebody.motion import LIFT_HEIGHT

    for name in ("sample_period", "lift_height"):
        value = getattr(args, name)
        if value is not None and not (math.isfinite(value) and value > 0):
            raise InputError(f"--{name.replace('_', '-')} must be a positive number, got {value}")
    if args.landmark_height is not None and not math.isfinite(args.landmark_height):
        raise InputError(f"--landmark-height must be a finite number, got {args.landmark_height}")
    return CheckSettings(sample_period=args.sample_period,
                         lift_height=LIFT_HEIGHT if args.lift_height is None else args.lift_height,
                         landmark_height=args.landmark_height, rows=args.rows)


def describe(report) -> str:
    """One line: feasible or the first infeasible sample, margins, camera."""
    if report.feasible:
        text = f"feasible on {report.robot} ({report.samples} samples"
        if report.smallest_margin is not None:
            margin = report.smallest_margin
            text += (f", smallest margin {margin['margin']:.3g} rad on {margin['joint']} "
                     f"at t = {margin['t']:g} s")
        text += ")"
    else:
        text = (f"infeasible on {report.robot}: {report.infeasible_samples} of {report.samples} samples, "
                f"first at {report.first_infeasible.describe()}")
    if report.camera is not None:
        text += (f"; landmark in the camera FOV {100 * report.camera.in_view_fraction:.1f} %, "
                 f"up to {math.degrees(report.camera.max_off_axis):.1f}° off the optical axis")
    return text


def run(args: argparse.Namespace) -> int:
    """Check the walk; write the report and figures; 0 when feasible, 5 when not."""
    check_output_path(args.output, (".json",), "the report file")
    for plot in (args.plot, args.plot_camera):
        if plot:
            check_output_path(plot, (".png", ".svg", ".pdf"), "the figure")
    settings = _settings(args)
    if args.example is not None:
        from visiwalk.cli.common import example_path

        if args.map:
            raise InputError("give either --map FILE or --example NAME, not both")
        args.map = example_path(args.example)
    from visiwalk.wholebody.check import check_walk

    name = Path(args.walk).name
    world = None
    if args.map:
        from visiwalk.maps import load_map

        world = load_map(args.map)
    report = check_walk(args.walk, args.robot, world=world, settings=settings)
    files = [(args.output, json_bytes(report.to_json()))]
    if args.plot or args.plot_camera:
        from visiwalk.cli.check_plot import camera_figure, margins_figure

        if args.plot:
            files.append((args.plot, figure_bytes(margins_figure(report, title=name), args.plot)))
        if args.plot_camera:
            if report.camera is None:
                raise InputError(f"{name}: --plot-camera needs the walk's map "
                                 "(the walk names none; use --map)")
            from visiwalk.walk_file import read_walk_document

            document, _ = read_walk_document(args.walk)  # read again only for this figure
            figure = camera_figure(report, document, title=name)
            files.append((args.plot_camera, figure_bytes(figure, args.plot_camera)))
    write_files(files)
    line = describe(report)
    print(line)
    print(f"wrote {', '.join(path for path, _ in files)}")
    if not report.feasible:
        import sys

        sys.stderr.write(f"visiwalk check: {line.split(';')[0]}\n")
        return exit_codes.MISSED_PROMISE
    return exit_codes.OK
