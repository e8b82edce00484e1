"""Output folders of the commands that write several files (``demo``, ``paper``).

A folder the command creates is remembered; when the command fails or is
interrupted, :func:`remove_created_folders` (called by :mod:`visiwalk.cli.main`
and :mod:`visiwalk.cli.interrupts`) removes it again, so nothing is left
behind. An existing folder is never removed, and writing into one that is not
empty needs ``--force``.
"""

from __future__ import annotations

import shutil
from pathlib import Path

from visiwalk.errors import InputError

#: Folders created by this process, outermost created ancestor first.
_created: list[Path] = []


def prepare_output_folder(folder: str, force: bool = False) -> Path:
    """Create (or reuse) an output folder before any work, or fail with one line.

    Args:
        folder: The folder; missing parents are created too.
        force: Accept an existing folder that is not empty (its files with
            the command's names are replaced, the others kept).

    Returns:
        The folder as a path.

    Raises:
        InputError: It is a file, is not empty and ``force`` is false, or
            cannot be created or written.
    """
    path = Path(folder)
    if path.exists() and not path.is_dir():
        raise InputError(f"{path}: exists and is not a folder")
    if path.is_dir() and not force and any(path.iterdir()):
        raise InputError(f"{path}: output folder exists and is not empty (add --force to write into it)")
    outermost = _outermost_missing(path)
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise InputError(f"{path}: cannot create the output folder ({error.strerror or error})") from None
    if outermost is not None:
        _created.append(outermost)
    probe = path / ".visiwalk-write-test"
    try:
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as error:
        remove_created_folders()
        raise InputError(f"{path}: output folder is not writable ({error.strerror or error})") from None
    return path


def _outermost_missing(path: Path) -> Path | None:
    """The outermost ancestor of ``path`` (or ``path`` itself) that does not exist yet."""
    missing = None
    for candidate in (path, *path.parents):
        if candidate.exists():
            break
        missing = candidate
    return missing


def add_force_argument(parser) -> None:
    """Add ``--force``: write into an existing output folder that is not empty."""
    parser.add_argument("--force", action="store_true",
                        help="write into the output folder even if it exists and is not empty")


def remove_created_folders() -> list[Path]:
    """Remove every output folder this process created (and what is in it).

    Returns:
        The outermost folders removed, in the order they were created.
    """
    removed = []
    while _created:
        folder = _created.pop()
        shutil.rmtree(folder, ignore_errors=True)
        removed.append(folder)
    # Report the outermost ones only (a folder created inside another went with it).
    return [folder for folder in reversed(removed)
            if not any(other != folder and other in folder.parents for other in removed)]


def keep_created_folders() -> None:
    """Forget the created folders: the command succeeded, they hold its outputs."""
    _created.clear()
