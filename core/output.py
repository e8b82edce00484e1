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
import math
import os
import tempfile
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import orjson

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
            figures with :func:`figure_bytes` first. Each temporary is written
            as its pair comes, so an iterator whose last pairs take time (e.g.
            figures drawn elsewhere) overlaps that time with writing the
            first ones; nothing is renamed before the last pair is written.

    Raises:
        InputError: A folder is missing or a file cannot be written (one line,
            naming the file); nothing is left behind.

    """
    temporaries: list[tuple[str, Path]] = []
    current = Path(".")
    try:
        for path, data in files:
            current = Path(path)
            if not output_folder(current).is_dir():
                raise InputError(f"{current}: output folder {output_folder(current)} does not exist")
            temporaries.append((_write_temporary(current, bytes(data)), current))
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


#: orjson options of :func:`json_bytes`: subclasses, dataclasses and dates go to :func:`json.dumps`.
_ORJSON_OPTIONS = (orjson.OPT_INDENT_2 | orjson.OPT_APPEND_NEWLINE | orjson.OPT_PASSTHROUGH_SUBCLASS
                   | orjson.OPT_PASSTHROUGH_DATACLASS | orjson.OPT_PASSTHROUGH_DATETIME)


def json_bytes(document: Any) -> bytes:
    """``document`` as JSON text indented by 2 spaces (no NaN), ready for :func:`write_files`.

    Rendered by orjson (a walk document about 25x faster than by the standard
    library's indented encoder, which is pure Python); a document holding
    anything else than plain ``dict``, ``list``, ``tuple``, ``str``, ``int``,
    ``float``, ``bool`` and None (numpy scalars, subclasses, non-string keys,
    integers beyond 64 bits) is rendered by :func:`json.dumps` in the same
    layout. Numbers are the shortest text that reads back as the same float
    (orjson writes ``1e-6`` where :func:`json.dumps` writes ``1e-06``): the
    parsed document is the same either way.

    Raises:
        ValueError: A NaN or infinite number (JSON has none), named by its path
            (``$.com[4][1]``).
        TypeError: A value JSON cannot hold.
    """
    try:
        data = orjson.dumps(document, option=_ORJSON_OPTIONS)
    except TypeError:  # not plain JSON types: the standard library (which refuses NaN itself)
        return (json.dumps(document, indent=2, allow_nan=False) + "\n").encode()
    # orjson writes NaN and infinities as null; without a null there is none
    if b"null" in data and not _all_finite(document):
        raise ValueError(f"JSON has no NaN or infinity: non-finite number at {_non_finite_path(document)}")
    return data


def _all_finite(document: Any) -> bool:
    """No NaN or infinite float anywhere in ``document`` (plain JSON types only, as orjson took it)."""
    stack = [document]
    pop, extend = stack.pop, stack.extend
    while stack:
        node = pop()
        kind = type(node)
        if kind is float:
            if node - node != 0.0:  # NaN or infinity
                return False
        elif kind is dict:
            extend(node.values())
        elif kind is list or kind is tuple:
            try:
                total = sum(node)  # finite only if every term is: NaN and infinities propagate
            except TypeError:  # not only numbers: each on its own
                extend(node)
                continue
            if total - total != 0 and _non_finite_path(node) is not None:  # (or the sum overflowed)
                return False
    return True


def _non_finite_path(node: Any, path: str = "$") -> str | None:
    """The path of the first NaN or infinite float in ``node``, or None."""
    if isinstance(node, float):
        return None if math.isfinite(node) else path
    if isinstance(node, dict):
        items = ((f"{path}.{key}", value) for key, value in node.items())
    elif isinstance(node, list | tuple):
        items = ((f"{path}[{index}]", value) for index, value in enumerate(node))
    else:
        return None
    for where, value in items:
        found = _non_finite_path(value, where)
        if found is not None:
            return found
    return None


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
