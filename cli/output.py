"""Atomic output files: nothing half-written, ever."""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path
from typing import Any

from visiwalk.maps.errors import InputError


def write_atomic(path: str | os.PathLike, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file and an atomic rename.

    Args:
        path: Destination file.
        data: Bytes to write.

    Raises:
        InputError: The destination folder does not exist or is not writable.
    """
    path = Path(path)
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise InputError(f"{path}: output folder {folder} does not exist")
    try:
        handle, temporary = tempfile.mkstemp(dir=folder, prefix=f".{path.name}.", suffix=".tmp")
    except OSError as error:
        raise InputError(f"{path}: cannot write ({error.strerror})") from None
    try:
        with os.fdopen(handle, "wb") as stream:
            stream.write(data)
        os.replace(temporary, path)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise


def write_json_atomic(path: str | os.PathLike, document: Any) -> None:
    """Serialise ``document`` as indented JSON and write it atomically."""
    write_atomic(path, (json.dumps(document, indent=1, allow_nan=False) + "\n").encode())


def save_figure_atomic(figure, path: str | os.PathLike) -> None:
    """Save a matplotlib figure atomically; the format follows the suffix (png, svg, pdf)."""
    import io

    path = Path(path)
    suffix = path.suffix.lower().lstrip(".")
    if suffix not in ("png", "svg", "pdf"):
        raise InputError(f"{path}: plot format must be .png, .svg or .pdf")
    buffer = io.BytesIO()
    figure.savefig(buffer, format=suffix, dpi=130, bbox_inches="tight")
    write_atomic(path, buffer.getvalue())
