"""Ctrl-C and SIGTERM on the command line: one line, exit 130 or 143, nothing left behind.

:func:`install` (called first by the console script) turns SIGINT and SIGTERM
into :class:`Interrupted`, a ``KeyboardInterrupt`` that carries the signal.
It unwinds the Python stack like any exception, so ``finally`` blocks and
context managers run (the atomic writer removes its temporary files,
``tempfile`` folders vanish, a ``subprocess`` child is killed). The console
script then calls :func:`finish`: it ignores further signals, removes the
output folders the command created (:func:`visiwalk.cli.folders.remove_created_folders`),
kills a background C compiler (:func:`visiwalk.pg.codegen.abandon_compilations`),
writes one line and leaves with ``os._exit(128 + signal)``, skipping the
interpreter's finalisation so native extensions (OMPL's nanobind bindings)
print no "leaked instances" report.

Code that runs Python callbacks from C++ (OMPL's roadmap growth) must not see
an exception raised inside a callback: it would cross C++ frames and abort the
process. :func:`visiwalk.signals.deferred_signals` holds the signal
back around those calls and re-raises it when they return.
"""

from __future__ import annotations

import os
import signal
import sys

#: Exit code of each handled signal: 128 + its number (the shell's convention).
EXIT_CODES = {signal.SIGINT: 130, signal.SIGTERM: 143}

_NAMES = {signal.SIGINT: "interrupted (Ctrl-C)", signal.SIGTERM: "terminated (SIGTERM)"}


class Interrupted(KeyboardInterrupt):
    """SIGINT or SIGTERM received.

    Attributes:
        signum: The signal number.

    """

    def __init__(self, signum: int) -> None:
        super().__init__(signum)
        self.signum = int(signum)

    @property
    def exit_code(self) -> int:
        """128 + the signal number (130 for SIGINT, 143 for SIGTERM)."""
        return 128 + self.signum


#: Signals received so far: the exception a handler raises can be swallowed
#: (raised inside a finaliser or a ``finally`` of logging's lock release, it
#: becomes "Exception ignored"), so the command's end checks this as well.
_received: list[int] = []


def _raise(signum: int, frame) -> None:
    _received.append(int(signum))
    raise Interrupted(signum)


def received() -> Interrupted | None:
    """The first signal received, as :class:`Interrupted`, or ``None`` (a swallowed one counts)."""
    return Interrupted(_received[0]) if _received else None


def install() -> None:
    """Handle SIGINT and SIGTERM by raising :class:`Interrupted` (main thread only)."""
    for signum in EXIT_CODES:
        signal.signal(signum, _raise)


def finish(interruption: Interrupted) -> None:
    """Clean up after an interruption and leave the process at once.

    Further signals are ignored from here on; created output folders are
    removed; a rich progress display's hidden cursor is shown again; one line
    goes to stderr; the process exits with ``os._exit`` and the signal's code.
    """
    for signum in EXIT_CODES:
        signal.signal(signum, signal.SIG_IGN)
    try:
        from visiwalk.cli.folders import remove_created_folders

        removed = remove_created_folders()
    except Exception:  # noqa: BLE001 - best effort: the exit below must happen
        removed = []
    codegen = sys.modules.get("visiwalk.pg.codegen")  # os._exit skips atexit: end compiles here
    if codegen is not None:
        try:
            codegen.abandon_compilations()
        except Exception:  # noqa: BLE001 - best effort: the exit below must happen
            pass
    try:
        sys.stdout.flush()
    except (OSError, ValueError):
        pass
    message = f"visiwalk: {_NAMES.get(interruption.signum, f'signal {interruption.signum}')}"
    if removed:
        message += "; removed " + ", ".join(str(path) for path in removed)
    try:
        if sys.stderr.isatty():
            sys.stderr.write("\x1b[?25h")
        sys.stderr.write("\n" + message + "\n" if sys.stderr.isatty() else message + "\n")
        sys.stderr.flush()
    except (OSError, ValueError):
        pass
    os._exit(interruption.exit_code)
