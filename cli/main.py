"""Entry point of the ``visiwalk`` command.

Each subcommand lives in its own module of this package, exposing
``register(subparsers)`` which adds its parser and sets ``handler`` to a
function ``handler(args) -> int``. Errors derived from
:class:`visiwalk.errors.VisiwalkError` become one line on stderr and their
exit code; argparse errors become one line and exit code 2.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import os
import sys

from visiwalk.cli import exit_codes
from visiwalk.errors import VisiwalkError

#: Subcommand modules, in the order ``--help`` lists them.
COMMAND_MODULES: tuple[str, ...] = (
    "visiwalk.cli.map_command",
    "visiwalk.cli.demo_command",
    "visiwalk.cli.plan_command",
    "visiwalk.cli.field_command",
    "visiwalk.cli.pg_command",
    "visiwalk.cli.walk_command",
    "visiwalk.cli.paper_command",
    "visiwalk.cli.check_command",
)


class OneLineArgumentParser(argparse.ArgumentParser):
    """An ``ArgumentParser`` whose usage errors are one line on stderr, exit 2."""

    def error(self, message: str) -> None:  # noqa: D102
        sys.stderr.write(f"{self.prog}: error: {message}\n")
        raise SystemExit(2)


def build_parser() -> argparse.ArgumentParser:
    """Build the top-level parser with every registered subcommand."""
    parser = OneLineArgumentParser(
        prog="visiwalk",
        description="Vision-aware reactive walking for humanoid robots.",
    )
    _add_global_options(parser)
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=OneLineArgumentParser)
    subparsers.required = True
    for module_name in COMMAND_MODULES:
        importlib.import_module(module_name).register(subparsers)
    for subparser in _all_subparsers(subparsers):
        _add_global_options(subparser, default=argparse.SUPPRESS)
    return parser


def _add_global_options(parser: argparse.ArgumentParser, default=None) -> None:
    """``-v`` and ``--quiet``, accepted before and after the subcommand."""
    parser.add_argument("-v", "--verbose", action="count",
                        default=0 if default is None else default, help="more logs (-v, -vv)")
    parser.add_argument("--quiet", action="store_true",
                        default=False if default is None else default, help="no progress bars")


def _all_subparsers(action) -> list[argparse.ArgumentParser]:
    found = []
    for subparser in action.choices.values():
        nested = [item for item in subparser._actions if isinstance(item, argparse._SubParsersAction)]
        if nested:
            found.extend(_all_subparsers(nested[0]))
        else:
            found.append(subparser)
    return found


def main(argv: list[str] | None = None) -> int:
    """Run the CLI.

    Args:
        argv: Arguments without the program name (``sys.argv[1:]`` when None).

    Returns:
        The process exit code (the table is in :mod:`visiwalk.cli.exit_codes`).

    """
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exit_request:
        return int(exit_request.code or 0)
    level = logging.WARNING - 10 * min(args.verbose, 2)
    logging.basicConfig(level=level, format="%(levelname)s %(name)s: %(message)s")
    try:
        code = int(args.handler(args) or 0)
        sys.stdout.flush()
        return code
    except VisiwalkError as error:
        sys.stderr.write(f"visiwalk {args.command}: {_one_line(str(error))}\n")
        return exit_codes.exit_code(error)
    except KeyboardInterrupt:
        sys.stderr.write("visiwalk: interrupted\n")
        return exit_codes.INTERRUPTED
    except BrokenPipeError:
        _silence_stdout()
        return exit_codes.INTERNAL_ERROR


def _silence_stdout() -> None:
    """After a closed pipe (``visiwalk ... | head -1``): no traceback at exit.

    Python flushes ``sys.stdout`` again at shutdown, which would raise a second
    ``BrokenPipeError``; pointing the descriptor at ``/dev/null`` prevents it
    (Python docs, "Note on SIGPIPE").
    """
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):
        pass


def _one_line(text: str) -> str:
    return " ".join(text.split())


def run() -> None:
    """Console-script wrapper around :func:`main`."""
    raise SystemExit(main())


if __name__ == "__main__":
    run()
