"""Atomic output files: nothing half-written, ever."""

from __future__ import annotations

import io
import json
import os
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from visiwalk.errors import InputError
from visiwalk.maps import io as maps_io


def write_atomic(path: str | os.PathLike, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically (temporary file, then rename).

    Raises:
        InputError: The destination folder does not exist or is not writable;
            nothing is left behind.
    """
    write_all_atomic([(path, data)])


def _folder(path: Path) -> Path:
    return path.parent if str(path.parent) else Path(".")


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
    folder = _folder(target)
    if not folder.is_dir():
        raise InputError(f"{path}: output folder {folder} does not exist")


#: Figure formats, by lower-case suffix without the dot.
FIGURE_FORMATS = ("png", "svg", "pdf")


def figure_bytes(figure, path: str | os.PathLike) -> bytes:
    """Render a matplotlib figure to bytes in the format of ``path``'s suffix.

    Args:
        figure: A ``matplotlib.figure.Figure``.
        path: The file it is meant for (``.png``, ``.svg`` or ``.pdf``); not written.

    Raises:
        InputError: Another suffix.

    """
    path = Path(path)
    suffix = path.suffix.lower().lstrip(".")
    if suffix not in FIGURE_FORMATS:
        raise InputError(f"{path}: plot format must be .png, .svg or .pdf")
    buffer = io.BytesIO()
    figure.savefig(buffer, format=suffix, dpi=130, bbox_inches="tight")
    return buffer.getvalue()


def json_bytes(document: Any) -> bytes:
    """``document`` as indented JSON text (no NaN), ready for :func:`write_all_atomic`."""
    return (json.dumps(document, indent=1, allow_nan=False) + "\n").encode()


def write_all_atomic(files: Iterable[tuple[str | os.PathLike, bytes]]) -> None:
    """Write several files, all or none: each to a temporary in its folder, then rename all.

    Every temporary is written first; only when all were written are they
    renamed onto their destinations (each rename atomic). If any folder is
    missing or any temporary cannot be written, every temporary is removed
    and no destination is touched. (A rename failing after others succeeded,
    which the written temporaries in the same folders make very unlikely,
    leaves the earlier destinations replaced.)

    Args:
        files: ``(path, data)`` pairs; render figures with :func:`figure_bytes`
            and JSON with :func:`json_bytes` first.

    Raises:
        InputError: A folder is missing or a file cannot be written (one line,
            naming the file); nothing is left behind.

    """
    files = [(Path(path), bytes(data)) for path, data in files]
    for path, _ in files:
        if not _folder(path).is_dir():
            raise InputError(f"{path}: output folder {_folder(path)} does not exist")
    temporaries: list[tuple[str, Path]] = []
    current = files[0][0] if files else Path(".")
    try:
        for current, data in files:
            temporaries.append((maps_io.write_temporary(current, data), current))
        while temporaries:
            temporary, current = temporaries[0]
            os.replace(temporary, current)
            temporaries.pop(0)
    except OSError as error:
        raise InputError(f"{current}: cannot write ({error.strerror or error})") from None
    finally:
        for temporary, _ in temporaries:
            Path(temporary).unlink(missing_ok=True)


def save_figure_atomic(figure, path: str | os.PathLike) -> None:
    """Save a matplotlib figure atomically; the format follows the suffix (png, svg, pdf)."""
    write_atomic(path, figure_bytes(figure, path))
