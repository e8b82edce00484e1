"""Atomic output files: nothing half-written, ever."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

from visiwalk.maps import io as maps_io
from visiwalk.maps.errors import InputError


def write_atomic(path: str | os.PathLike, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically (temporary file, then rename).

    Raises:
        InputError: The destination folder does not exist or is not writable;
            nothing is left behind.

    """
    path = Path(path)
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise InputError(f"{path}: output folder {folder} does not exist")
    try:
        maps_io.write_atomic(path, data)
    except OSError as error:
        raise InputError(f"{path}: cannot write ({error.strerror or error})") from None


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
    folder = target.parent if str(target.parent) else Path(".")
    if not folder.is_dir():
        raise InputError(f"{path}: output folder {folder} does not exist")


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
