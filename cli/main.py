"""Entry point of the ``visiwalk`` command.

Subcommands are listed in :data:`COMMANDS` (name, module, one-line help) and
imported lazily: ``visiwalk --help`` imports none of them (no numpy, scipy,
shapely, OMPL, CasADi or matplotlib), ``visiwalk plan ...`` imports only
``plan``'s. Each module exposes ``register(subparsers)``, which adds its parser
and sets ``handler`` to a function ``handler(args) -> int``.

Errors derived from :class:`visiwalk.errors.VisiwalkError` become one line on
stderr and their exit code (:mod:`visiwalk.cli.exit_codes`); argparse errors
become one line and exit code 2; Ctrl-C and SIGTERM become one line and exit
code 130 or 143 (:mod:`visiwalk.cli.interrupts`); library warnings become one
log line each, never a raw ``RuntimeWarning``.
"""

from __future__ import annotations

import argparse
import logging
import os
import sys
import time
from collections.abc import Sequence
from typing import NamedTuple

from visiwalk.cli import interrupts


class Command(NamedTuple):
    """One subcommand: the module that registers it and its line in ``visiwalk --help``."""

    module: str
    help: str


#: Subcommands, in the order ``--help`` lists them.
COMMANDS: dict[str, Command] = {
    "map": Command("visiwalk.cli.map_command", "list, validate, summarise and draw map files"),
    "demo": Command("visiwalk.cli.demo_command",
                    "walk the paper scene (Garcia et al. 2013) end to end and write its outputs"),
    "plan": Command("visiwalk.cli.plan_command",
                    "plan a path that keeps a landmark in view, with footprints"),
    "field": Command("visiwalk.cli.field_command",
                     "precompute the optimal heading field towards a goal (npz, optional plot)"),
    "pg": Command("visiwalk.cli.pg_command",
                  "run the walking pattern generator with a constant velocity reference"),
    "walk": Command("visiwalk.cli.walk_command",
                    "plan and walk to a goal keeping a landmark in view (footsteps, CoM, CoP)"),
    "campaign": Command("visiwalk.cli.campaign_command",
                        "run a campaign of walks (maps x queries x noise x seeds x settings) on Dask"),
    "paper": Command("visiwalk.cli.paper_command",
                     "reproduce the three experiments of Garcia et al. 2013, Section V"),
    "check": Command("visiwalk.cli.check_command",
                     "check a walk on a whole-body humanoid model (IK per sample, joint limits, camera)"),
    "export": Command("visiwalk.cli.export_command",
                      "write a walk as a ROS 2 bag (MCAP) or as StepTarget / IHMC footstep lists"),
    "view": Command("visiwalk.cli.view_command",
                    "write a self-contained HTML page that plays a walk over its map"),
}

EPILOG = """exit codes:
  0    success (also `visiwalk --help`, `--version`)
  1    internal error (a bug: please report it)
  2    bad input: a map file, a value, a pose outside the map or in an obstacle,
       an existing non-empty output folder without --force; also `visiwalk`
       without a command (prints this help)
  3    no path between start and goal (the reason on one line)
  4    solver failure: a QP failed even with softened constraints
  5    the walk ran but missed its promise (goal not reached, collision, landmark
       lost, infeasible for the robot); its outputs are still written
  130  interrupted by Ctrl-C (SIGINT); an output folder the command created is removed
  143  terminated by SIGTERM; the same clean-up

`-v` logs each stage with its wall time, `-vv` adds per-iteration detail.
`visiwalk COMMAND --help` shows a command's options and examples."""


class OneLineArgumentParser(argparse.ArgumentParser):
    """An ``ArgumentParser`` whose usage errors are one line on stderr, exit 2."""

    def error(self, message: str) -> None:  # noqa: D102
        sys.stderr.write(f"{self.prog}: error: {message}\n")
        raise SystemExit(2)


class _VersionAction(argparse.Action):
    """``--version``: the installed distribution's version, looked up only when asked."""

    def __init__(self, option_strings, dest=argparse.SUPPRESS, default=argparse.SUPPRESS, help=None):
        super().__init__(option_strings, dest=dest, default=default, nargs=0, help=help)

    def __call__(self, parser, namespace, values, option_string=None):
        print(f"visiwalk {version()}")
        raise SystemExit(0)


def version() -> str:
    """The package version, :data:`visiwalk.__version__`."""
    import visiwalk

    return visiwalk.__version__


def requested_command(argv: Sequence[str]) -> str | None:
    """The subcommand named on the command line, if any (the first argument not an option)."""
    for argument in argv:
        if argument == "--":
            return None
        if not argument.startswith("-"):
            return argument if argument in COMMANDS else None
    return None


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """Build the top-level parser; only ``command``'s module is imported and registered.

    Args:
        command: The subcommand to register fully (its options, its
            sub-actions); every other one gets a placeholder parser that only
            carries its help line. None imports nothing (``visiwalk --help``).
            ``"*"`` registers every subcommand (tests, documentation).

    """
    import importlib

    parser = OneLineArgumentParser(
        prog="visiwalk",
        description="Vision-aware reactive walking for humanoid robots.",
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--version", action=_VersionAction, help="print the version and exit")
    _add_global_options(parser)
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=OneLineArgumentParser)
    registered = []
    for name, entry in COMMANDS.items():
        if command in (name, "*"):
            before = set(subparsers.choices)
            importlib.import_module(entry.module).register(subparsers)
            registered.extend(subparsers.choices[key] for key in subparsers.choices if key not in before)
        else:
            subparsers.add_parser(name, help=entry.help, add_help=False)
    for subparser in _leaf_parsers(registered):
        _add_global_options(subparser, default=argparse.SUPPRESS)
    return parser


def _add_global_options(parser: argparse.ArgumentParser, default=None) -> None:
    """``-v`` and ``--quiet``, accepted before and after the subcommand."""
    parser.add_argument("-v", "--verbose", action="count",
                        default=0 if default is None else default,
                        help="log each stage with its time (-v), and each iteration (-vv)")
    parser.add_argument("--quiet", action="store_true",
                        default=False if default is None else default, help="no progress bars")


def _leaf_parsers(parsers) -> list[argparse.ArgumentParser]:
    found = []
    for subparser in parsers:
        nested = [item for item in subparser._actions if isinstance(item, argparse._SubParsersAction)]
        if nested:
            found.extend(_leaf_parsers(nested[0].choices.values()))
        else:
            found.append(subparser)
    return found


def configure_logging(verbosity: int) -> None:
    """Logs on stderr through rich's handler; warnings become one log line each.

    Args:
        verbosity: 0 warnings only, 1 (``-v``) stages with their times, 2
            (``-vv``) per-iteration detail.

    """
    import warnings

    from rich.console import Console
    from rich.logging import RichHandler

    level = (logging.WARNING, logging.INFO, logging.DEBUG)[min(max(verbosity, 0), 2)]
    console = Console(stderr=True, width=None if sys.stderr.isatty() else 200)
    handler = RichHandler(console=console, show_path=verbosity >= 2, rich_tracebacks=False,
                          markup=False, log_time_format="[%X]")
    handler.setFormatter(logging.Formatter("%(name)s: %(message)s"))
    root = logging.getLogger()
    for existing in list(root.handlers):
        root.removeHandler(existing)
    root.addHandler(handler)
    root.setLevel(logging.WARNING)
    logging.getLogger("visiwalk").setLevel(level)
    logging.getLogger("py.warnings").setLevel(logging.WARNING if verbosity else logging.ERROR)
    warnings.showwarning = _warning_to_log
    warnings.simplefilter("default")


def _warning_to_log(message, category, filename, lineno, file=None, line=None) -> None:
    """``warnings.showwarning`` replacement: one log line, never the raw warning.

    Inputs are validated before any work, so a library warning (numpy,
    shapely, ...) left is detail for the curious: logged on ``py.warnings`` at
    WARNING, which :func:`configure_logging` shows from ``-v`` on. visiwalk's
    own messages use its loggers, not warnings.
    """
    text = " ".join(str(message).split())
    logging.getLogger("py.warnings").warning("%s: %s (%s:%d)", category.__name__, text,
                                             os.path.basename(filename), lineno)


def main(argv: list[str] | None = None) -> int:
    """Run the CLI.

    Args:
        argv: Arguments without the program name (``sys.argv[1:]`` when None).

    Returns:
        The process exit code (the table in :data:`EPILOG`).

    """
    argv = list(sys.argv[1:] if argv is None else argv)
    command = requested_command(argv)
    parser = build_parser(command)
    try:
        args = parser.parse_args(argv)
    except SystemExit as exit_request:
        return int(exit_request.code or 0)
    if args.command is None:
        parser.print_help(sys.stderr)
        return 2
    configure_logging(args.verbose)
    from visiwalk.cli import exit_codes
    from visiwalk.cli.folders import keep_created_folders, remove_created_folders
    from visiwalk.errors import VisiwalkError

    log = logging.getLogger("visiwalk.cli")
    started = time.perf_counter()
    try:
        code = int(args.handler(args) or 0)
        keep_created_folders()
        sys.stdout.flush()
        log.info("%s done in %.2f s (exit %d)", args.command, time.perf_counter() - started, code)
        return code
    except VisiwalkError as error:
        remove_created_folders()
        sys.stderr.write(f"visiwalk {args.command}: {_one_line(str(error))}\n")
        return exit_codes.exit_code(error)
    except BrokenPipeError:
        _silence_stdout()
        return exit_codes.INTERNAL_ERROR
    except interrupts.Interrupted:
        raise
    except BaseException:
        remove_created_folders()
        raise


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
    """Console-script wrapper around :func:`main`: signal handling first, then the command."""
    interrupts.install()
    try:
        code = main()
    except interrupts.Interrupted as interruption:
        interrupts.finish(interruption)
    swallowed = interrupts.received()  # its exception was lost on the way (see interrupts._received)
    if swallowed is not None:
        interrupts.finish(swallowed)
    raise SystemExit(code)


if __name__ == "__main__":
    run()
