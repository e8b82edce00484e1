"""Progress bars (rich) for long runs; silent with ``--quiet`` or off a terminal."""

from __future__ import annotations

import contextlib
import sys
from collections.abc import Iterator


class _SilentProgress:
    """The no-op stand-in used when progress bars are off."""

    def add_task(self, description: str, total: float | None = None) -> int:
        return 0

    def advance(self, task: int, advance: float = 1.0) -> None:
        return None

    def update(self, task: int, **fields) -> None:
        return None


@contextlib.contextmanager
def progress_bar(enabled: bool = True) -> Iterator:
    """A rich progress display on stderr, or a silent stand-in.

    Args:
        enabled: False for ``--quiet``; bars are also off when stderr is not a
            terminal, so logs and CI output stay clean.

    Yields:
        An object with ``add_task(description, total)``, ``advance(task)`` and
        ``update(task, **fields)``.
    """
    if not enabled or not sys.stderr.isatty():
        yield _SilentProgress()
        return
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    columns = (TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn())
    with Progress(*columns, console=Console(stderr=True), transient=True) as progress:
        yield progress
