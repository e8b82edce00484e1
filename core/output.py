"""The one atomic writer of visiwalk: every output file, all of them or none.

Each file is first written to a temporary beside its destination (same
folder, so the rename cannot cross file systems); only when every temporary
is written are they renamed onto their destinations, each rename atomic. If a
folder is missing or a temporary cannot be written, every temporary is removed
and no destination is touched. (A rename failing after others succeeded,
which the temporaries already written in the same folders make very unlikely,
leaves the earlier destinations replaced.) SIGINT and SIGTERM are held
back while the renames run (:func:`visiwalk.signals.deferred_signals`), so
Ctrl-C cannot land between two of them; it is delivered after the last one. Files get the usual
mode (``0o666`` minus the umask), not ``mkstemp``'s ``0o600``.

Maps (:func:`visiwalk.maps.io.save_map`), heading fields
(:meth:`visiwalk.planner.field.HeadingField.save`), walk and plan results and
every command of the CLI write through :func:`write_files`.
"""

from __future__ import annotations

import io
import json
import os
import tempfile
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from visiwalk.errors import InputError
from visiwalk.signals import deferred_signals

#: Figure formats, by lower-case suffix without the dot.
FIGURE_FORMATS = ("png", "svg", "pdf")


def output_folder(path: str | os.PathLike) -> Path:
    """The folder a file is written into (``.`` for a bare file name)."""
    path = Path(path)
    return path.parent if str(path.parent) else Path(".")


def write_files(files: Iterable[tuple[str | os.PathLike, bytes]]) -> None:
    """Write several files, all or none (see the module docstring).

    Args:
        files: ``(path, data)`` pairs; render JSON with :func:`json_bytes` and
            figures with :func:`figure_bytes` first.

    Raises:
        InputError: A folder is missing or a file cannot be written (one line,
            naming the file); nothing is left behind.

    """
    files = [(Path(path), bytes(data)) for path, data in files]
    for path, _ in files:
        if not output_folder(path).is_dir():
            raise InputError(f"{path}: output folder {output_folder(path)} does not exist")
    temporaries: list[tuple[str, Path]] = []
    current = files[0][0] if files else Path(".")
    try:
        for current, data in files:
            temporaries.append((_write_temporary(current, data), current))
        with deferred_signals():
            while temporaries:
                temporary, current = temporaries[0]
                os.replace(temporary, current)
                temporaries.pop(0)
    except OSError as error:
        raise InputError(f"{current}: cannot write ({error.strerror or error})") from None
    finally:
        for temporary, _ in temporaries:
            Path(temporary).unlink(missing_ok=True)


def write_file(path: str | os.PathLike, data: bytes) -> None:
    """Write one file atomically (:func:`write_files` with one pair).

    Raises:
        InputError: The folder is missing or the file cannot be written.

    """
    write_files([(path, data)])


def json_bytes(document: Any) -> bytes:
    """``document`` as indented JSON text (no NaN), ready for :func:`write_files`."""
    return (json.dumps(document, indent=1, allow_nan=False) + "\n").encode()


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


def _write_temporary(path: Path, data: bytes) -> str:
    """Write ``data`` to a new temporary beside ``path``; return its name."""
    handle, temporary = tempfile.mkstemp(dir=output_folder(path), prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(handle, "wb") as stream:
            stream.write(data)
        os.chmod(temporary, 0o666 & ~_umask())
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise
    return temporary


def _umask() -> int:
    """The process umask (``mkstemp`` creates files 0600; outputs get the usual mode)."""
    mask = os.umask(0)
    os.umask(mask)
    return mask
