"""``visiwalk demo``: the paper scene, end to end, into ``./visiwalk-demo/``."""

from __future__ import annotations

import argparse
from importlib import resources
from pathlib import Path

from visiwalk.cli.map_command import map_figure, summary
from visiwalk.cli.output import save_figure_atomic
from visiwalk.maps import load_map


def paper_map_path() -> Path:
    """Path of the shipped paper scene ``garcia2013.yaml``."""
    return Path(str(resources.files("visiwalk.maps").joinpath("examples/garcia2013.yaml")))


def register(subparsers) -> None:
    """Add the ``demo`` subcommand."""
    parser = subparsers.add_parser(
        "demo",
        help="run the paper scene (Garcia et al. 2013) and write its outputs",
        description="Load the shipped paper scene, summarise it and write its outputs.",
        epilog="example:\n  visiwalk demo -o visiwalk-demo",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("-o", "--output", default="visiwalk-demo", metavar="DIR",
                        help="output folder (default: ./visiwalk-demo)")
    parser.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Write the demo outputs."""
    world = load_map(paper_map_path()).build_geometry()
    output = Path(args.output)
    output.mkdir(parents=True, exist_ok=True)
    print(summary(world))
    picture = output / "map.png"
    save_figure_atomic(map_figure(world), picture)
    print(f"wrote {picture}")
    return 0
