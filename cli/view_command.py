"""``visiwalk view``: a walk JSON as one self-contained HTML page that plays it in a browser."""

from __future__ import annotations

import argparse

from visiwalk.cli.output import check_output_path
from visiwalk.output import write_file

EXAMPLES = """examples:
  visiwalk walk maps/examples/office.yaml --query diagonal -o walk.json
  visiwalk view walk.json -o walk.html          # open walk.html in any browser, offline

The page holds its data, script and style inline and loads nothing: obstacles, landmark shadows,
soles appearing as they land (left red, right blue), CoM (solid) and CoP (dashed) traces, the FOV
cone and the active landmark (green in view, red out), a time slider with play/pause, the metrics."""


def register(subparsers) -> None:
    """Add the ``view`` subcommand."""
    parser = subparsers.add_parser(
        "view",
        help="write a self-contained HTML page that plays a walk over its map",
        description="Write one HTML file (no network, no CDN) that plays a walk JSON over its map.",
        epilog=EXAMPLES,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("walk", metavar="WALK", help="walk file (.json) written by visiwalk walk or pg")
    parser.add_argument("--map", metavar="MAP", help="the walk's map (default: the one the walk names)")
    parser.add_argument("-o", "--output", required=True, metavar="FILE", help="page to write (.html)")
    parser.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Read the walk, write the page atomically."""
    from visiwalk.cli.viewer_html import viewer_html
    from visiwalk.cli.walk_source import read_walk

    check_output_path(args.output, (".html", ".htm"), "the page")
    walk = read_walk(args.walk, map_path=args.map)
    page = viewer_html(walk).encode()
    write_file(args.output, page)
    print(f"wrote {args.output} ({len(page) / 1e6:.2f} MB, {walk.duration:.1f} s walk"
          f"{'' if walk.world is not None else ', no map'})")
    return 0
