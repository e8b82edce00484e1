"""Output folders of the commands that write several files (``demo``, ``paper``)."""

from __future__ import annotations

from pathlib import Path

from visiwalk.errors import InputError


def prepare_output_folder(folder: str) -> Path:
    """Create (or reuse) an output folder before any work, or fail with one line.

    Args:
        folder: The folder; parents are created.

    Returns:
        The folder as a path.

    Raises:
        InputError: It is a file, or cannot be created or written.
    """
    path = Path(folder)
    if path.exists() and not path.is_dir():
        raise InputError(f"{path}: exists and is not a folder")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise InputError(f"{path}: cannot create the output folder ({error.strerror or error})") from None
    probe = path / ".visiwalk-write-test"
    try:
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as error:
        raise InputError(f"{path}: output folder is not writable ({error.strerror or error})") from None
    return path
