"""``visiwalk paper``: the three experiments of Garcia et al. 2013, Section V.

The experiments, their metrics and the claim check are :mod:`visiwalk.experiments`;
this command runs them with a progress bar and writes one top-view and one
velocity figure per experiment (seed 0 for the noisy ones), ``metrics.json``
(every walk and the summaries) and ``metrics.md``.
"""

from __future__ import annotations

import argparse

from visiwalk.cli.folders import add_force_argument, prepare_output_folder
from visiwalk.cli.progress import progress_bar
from visiwalk.errors import InputError
from visiwalk.experiments import PaperResults, experiments, run_paper
from visiwalk.output import figure_bytes, json_bytes, write_files


def register(subparsers) -> None:
    """Add the ``paper`` subcommand."""
    parser = subparsers.add_parser(
        "paper",
        help="reproduce the three experiments of Garcia et al. 2013, Section V",
        description=(
            "Run the paper's experiments on the shipped scene (start (0.5, 2.5), landmark (0, 0), "
            "goal (-3, 0)): (1) no noise, (2) noise 0.2 m / 10° non-holonomic, (3) the same noise "
            "with lateral motion. Writes figures, metrics.json and metrics.md."
        ),
        epilog="example:\n  visiwalk paper -o paper --seeds 20",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("-o", "--output", default="visiwalk-paper", metavar="DIR",
                        help="output folder (default ./visiwalk-paper)")
    add_force_argument(parser)
    parser.add_argument("--seeds", type=int, default=20, metavar="N",
                        help="noise seeds for experiments 2 and 3 (default 20)")
    parser.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Run the experiments and write figures and tables."""
    if not 1 <= args.seeds <= 1000:
        raise InputError(f"--seeds must be in [1, 1000], got {args.seeds}")
    output = prepare_output_folder(args.output, force=args.force)
    with progress_bar(not args.quiet) as bars:
        task = bars.add_task("paper experiments", total=1 + 2 * args.seeds)
        results = run_paper(seeds=args.seeds, progress=lambda: bars.advance(task))
    figures = _figures(results)
    table = results.table()
    files = [(output / "metrics.json", json_bytes(results.to_json())),
             (output / "metrics.md", table.encode())]
    files += [(output / name, figure_bytes(figure, output / name)) for figure, name in figures]
    write_files(files)
    print(table)
    print(f"wrote {output / 'metrics.json'}, {output / 'metrics.md'} and {len(figures)} figures")
    return 0


def _figures(results: PaperResults) -> list:
    from visiwalk.cli.walk_plot import velocity_figure, walk_figure

    figures = []
    for experiment in experiments():
        seed, walked = results.walks[experiment.key][0]
        title = experiment.title + (f", seed {seed}" if experiment.noisy else "")
        figures.append((walk_figure(results.map, walked, title=title, lateral=experiment.settings.lateral),
                        f"{experiment.key}.png"))
        figures.append((velocity_figure(walked, title=title), f"{experiment.key}-velocities.png"))
    return figures
