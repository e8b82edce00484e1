"""``visiwalk demo``: the paper scene end to end, into ``./visiwalk-demo/``.

Loads the shipped scene of Garcia et al. 2013 (landmark (0, 0), start
(0.5, 2.5), goal (-3, 0)), plans, builds the heading field and walks with
the MPC (lateral motion near the rotation locus), then writes ``map.png``,
``walk.json``, ``walk.png`` and ``walk-velocities.png``. Like ``visiwalk
walk``, a walk whose independent check (:mod:`visiwalk.verification`) is not
``reached`` still writes every output, prints the reasons and exits 5.
"""

from __future__ import annotations

import argparse
import sys

from visiwalk.cli import exit_codes
from visiwalk.cli.folders import add_force_argument, prepare_output_folder
from visiwalk.cli.map_command import map_figure, summary
from visiwalk.cli.progress import progress_bar
from visiwalk.experiments import paper_map_path
from visiwalk.maps import load_map
from visiwalk.output import figure_bytes, json_bytes, write_files
from visiwalk.pipeline import WalkSettings, walk


def register(subparsers) -> None:
    """Add the ``demo`` subcommand."""
    parser = subparsers.add_parser(
        "demo",
        help="walk the paper scene (Garcia et al. 2013) end to end and write its outputs",
        description="Plan and walk the shipped paper scene; write the map, the walk JSON and figures.",
        epilog="example:\n  visiwalk demo -o visiwalk-demo\n\n"
               "exit codes: 0 reached (independently verified), 5 the walk missed its promise "
               "(collided, missed, lost_view; see visiwalk walk --help): the reasons on one line, "
               "the outputs are written.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("-o", "--output", default="visiwalk-demo", metavar="DIR",
                        help="output folder (default: ./visiwalk-demo)")
    add_force_argument(parser)
    parser.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Walk the paper scene and write the demo outputs."""
    from visiwalk.cli.walk_plot import velocity_figure, walk_figure

    output = prepare_output_folder(args.output, force=args.force)
    world = load_map(paper_map_path()).build_geometry()
    print(summary(world))
    query = world.query("paper")
    settings = WalkSettings()
    with progress_bar(not args.quiet) as bars:
        task = bars.add_task("walking", total=1.0)
        walked = walk(world, query.start, query.goal, settings,
                      progress=lambda stage, fraction: bars.update(task, description=stage,
                                                                   completed=fraction))
    title = "Garcia et al. 2013 scene: lateral field, no noise"
    figures = {"map.png": map_figure(world), "walk.png": walk_figure(world, walked, title=title),
               "walk-velocities.png": velocity_figure(walked, title=title)}
    files = [(output / "walk.json", json_bytes(walked.to_json()))]
    files += [(output / name, figure_bytes(figure, output / name)) for name, figure in figures.items()]
    write_files(files)
    print(f"walk: {walked.summary()}")
    print(f"wrote {output}/map.png, walk.json, walk.png, walk-velocities.png")
    if walked.outcome != "reached":
        sys.stderr.write(f"visiwalk demo: {walked.outcome}: {'; '.join(walked.outcome_reasons)}\n")
        return exit_codes.MISSED_PROMISE
    return 0
