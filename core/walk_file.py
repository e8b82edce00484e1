"""The one reader of walk JSON documents (``visiwalk walk`` / ``visiwalk pg`` output).

Every tool downstream of a walk (``export``, ``view``, the whole-body
``check``) reads the document through :func:`read_walk_document` and its
arrays through :func:`walk_rows` and :func:`walk_footsteps`, so a broken file
gets the same :class:`visiwalk.errors.InputError` and the same one-line
message whichever tool meets it: ``<file>: <what>``, keys named by their JSON
path (``$.com``, ``$.footsteps[3].side``).

The document is read by key (``schemas/walk.schema.json``): each tool asks
for the keys it needs (``required``); every other key is optional. Like
:mod:`visiwalk.errors` and :mod:`visiwalk.output`, this module imports
nothing of visiwalk but the errors, so every layer may use it.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import numpy as np

from visiwalk.errors import InputError

#: The keys of every footstep, in the order messages name them.
FOOTSTEP_KEYS = ("index", "side", "x", "y", "yaw", "t_start", "t_end")

#: Column names of the row arrays, by row width.
_COLUMNS = {2: "t, yaw", 3: "t, x, y"}


def read_walk_document(walk: dict | str | os.PathLike, required=("footsteps", "com", "trunk_yaw")
                       ) -> tuple[dict, str]:
    """A walk document from a dict or a JSON file, and its name for messages.

    Args:
        walk: The parsed document (named ``<walk>``) or the path of the file.
        required: Keys that must be present (their content is checked by
            :func:`walk_rows` and :func:`walk_footsteps`).

    Returns:
        The document and its name (the path as given).

    Raises:
        InputError: The file is missing or unreadable, not JSON, not an
            object, or a required key is missing.
    """
    if isinstance(walk, dict):
        document, name = walk, "<walk>"
    else:
        name = str(walk)
        try:
            document = json.loads(Path(walk).read_text(encoding="utf-8"))
        except FileNotFoundError:
            raise InputError(f"{name}: walk file not found") from None
        except (OSError, UnicodeDecodeError) as error:
            reason = getattr(error, "strerror", None) or error
            raise InputError(f"{name}: cannot read the walk file ({reason})") from None
        except json.JSONDecodeError as error:
            raise InputError(f"{name}: not JSON (line {error.lineno}: {error.msg})") from None
    if not isinstance(document, dict):
        raise InputError(f"{name}: a walk document is a JSON object (footsteps, com, cop, trunk_yaw, ...)")
    for key in required:
        if key not in document:
            raise InputError(f"{name}: $.{key}: required key missing (is this a visiwalk walk file?)")
    return document, name


def walk_rows(document: dict, key: str, width: int, name: str) -> np.ndarray:
    """The ``(n, width)`` rows ``[t, ...]`` of ``document[key]`` (``com``, ``cop``, ``trunk_yaw``).

    Args:
        document: The walk document.
        key: The member.
        width: Columns kept (3 for ``[t, x, y]``, 2 for ``[t, yaw]``); wider
            rows are cut to it.
        name: The document's name for messages.

    Raises:
        InputError: The key is missing, or not a non-empty list of rows of at
            least ``width`` finite numbers with increasing times.
    """
    if key not in document:
        raise InputError(f"{name}: $.{key}: required key missing (is this a visiwalk walk file?)")
    expected = f"a non-empty list of [{_COLUMNS.get(width, 't, ...')}] rows of finite numbers"
    try:
        rows = np.asarray(document[key], dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{name}: $.{key}: must be {expected}") from None
    if rows.ndim != 2 or rows.shape[1] < width or len(rows) == 0 or not np.isfinite(rows[:, :width]).all():
        raise InputError(f"{name}: $.{key}: must be {expected}")
    if np.any(np.diff(rows[:, 0]) <= 0):
        raise InputError(f"{name}: $.{key}: times must increase")
    return rows[:, :width]


def walk_footsteps(document: dict, name: str) -> list[dict]:
    """The footsteps of a walk document, checked, in document order (the dicts as they are).

    Args:
        document: The walk document.
        name: The document's name for messages.

    Raises:
        InputError: ``footsteps`` is missing or not a list, or a footstep
            lacks one of :data:`FOOTSTEP_KEYS`, has a side other than
            ``left``/``right``, a non-finite number or ``t_end < t_start``.
    """
    if "footsteps" not in document:
        raise InputError(f"{name}: $.footsteps: required key missing (is this a visiwalk walk file?)")
    footsteps = document["footsteps"]
    if not isinstance(footsteps, list):
        raise InputError(f"{name}: $.footsteps: must be a list of {{{', '.join(FOOTSTEP_KEYS)}}}")
    for position, step in enumerate(footsteps):
        where = f"{name}: $.footsteps[{position}]"
        if not isinstance(step, dict) or not all(key in step for key in FOOTSTEP_KEYS):
            raise InputError(f"{where}: needs {', '.join(FOOTSTEP_KEYS)}")
        if step["side"] not in ("left", "right"):
            raise InputError(f"{where}.side: 'left' or 'right', got {step['side']!r}")
        try:
            numbers = [float(step[key]) for key in FOOTSTEP_KEYS[2:]]
        except (TypeError, ValueError) as error:
            raise InputError(f"{where}: x, y, yaw, t_start, t_end must be numbers ({error})") from None
        if not all(math.isfinite(value) for value in numbers):
            raise InputError(f"{where}: non-finite number")
        if numbers[4] < numbers[3]:
            raise InputError(f"{where}: t_end < t_start")
    return footsteps
