"""Output-path checks of the commands; the writing itself is :mod:`visiwalk.output`."""

from __future__ import annotations

import os
from pathlib import Path

from visiwalk.errors import InputError
from visiwalk.output import output_folder


def check_output_path(path: str | os.PathLike, suffixes: tuple[str, ...], what: str) -> None:
    """Refuse an output path with the wrong suffix or a missing folder, before any work.

    Args:
        path: The output file.
        suffixes: Accepted lower-case suffixes, e.g. ``(".png", ".svg", ".pdf")``.
        what: What the file is, for the message ("the plan file").

    Raises:
        InputError: With one line naming the file and the problem.
    """
    target = Path(path)
    if target.suffix.lower() not in suffixes:
        raise InputError(f"{path}: {what} must end with " + " or ".join(suffixes))
    folder = output_folder(target)
    if not folder.is_dir():
        raise InputError(f"{path}: output folder {folder} does not exist")
