"""Signals held back around code that must not be interrupted halfway (``visiwalk.signals``).

Python runs signal handlers in the main thread between bytecodes; a
``KeyboardInterrupt`` raised there can land inside a Python callback called
from C++ (OMPL: the exception crosses C++ frames and aborts the process) or
between two steps that belong together (the renames of the atomic writer).
:func:`deferred_signals` holds SIGINT and SIGTERM back for such a block and
delivers them when it ends. This module imports nothing of visiwalk.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Callable, Iterator, Sequence


@contextlib.contextmanager
def deferred_signals(
    signals: Sequence[int] = (signal.SIGINT, signal.SIGTERM),
) -> Iterator[Callable[[], bool]]:
    """Hold SIGINT/SIGTERM back inside the block; deliver them when it ends.

    Inside the block a signal only sets a flag (the yielded function returns
    True from then on, for termination conditions); on leaving it, the
    previous handlers are restored and each held signal is raised again, so
    it reaches them (``KeyboardInterrupt``, the CLI's handler, or the default
    action) at a point where Python code may raise. Outside the main thread
    (where Python cannot set handlers) it does nothing.

    Yields:
        A function telling whether a signal arrived.
    """
    if threading.current_thread() is not threading.main_thread():
        yield lambda: False
        return
    held: list[int] = []

    def hold(signum, frame) -> None:
        held.append(signum)

    previous = {}
    try:
        for signum in signals:
            current = signal.getsignal(signum)
            if current is not None:  # None: a handler set outside Python, left alone
                previous[signum] = current
                signal.signal(signum, hold)
        yield lambda: bool(held)
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)
        for signum in dict.fromkeys(held):
            signal.raise_signal(signum)
