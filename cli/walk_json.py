"""JSON form of a :class:`visiwalk.pg.result.WalkResult` (shared by ``visiwalk pg`` and ``visiwalk walk``).

Layout (``cli/schemas/walk.schema.json``): ``schema_version``, ``frame``
("world"), ``units``, ``solver``, ``parameters``, ``footsteps`` (index, side,
x, y, yaw, t_start, t_end), ``com``, ``cop`` and ``com_velocity`` as rows
``[t, x, y]`` at every sample ``T``, ``trunk_yaw`` rows ``[t, yaw]``,
``timings`` (one object per MPC iteration) and ``metrics``.
"""

from __future__ import annotations

import dataclasses
import json
import math
from importlib import resources

import numpy as np

from visiwalk.maps.types import wrap_angles

#: Version of the layout; bump on incompatible changes.
SCHEMA_VERSION = 1

UNITS = {"length": "m", "angle": "rad", "time": "s", "velocity": "m/s"}


def json_yaws(yaws, digits: int = 9):
    """Yaws rounded for JSON, guaranteed in [-pi, pi) after rounding, in rad.

    Rounding ``-pi`` to 9 digits gives ``-3.141592654 < -pi``, outside the
    schemas' bounds; so the yaws are wrapped, rounded, and any value that
    rounding pushed out of [-pi, pi) is replaced by ``-pi`` (the same
    direction, within ``10**-digits`` rad).

    Args:
        yaws: A yaw or an array of yaws, in rad.
        digits: Decimal digits kept.

    Returns:
        A float for a scalar input, else a numpy array of the input's shape.

    """
    rounded = np.round(wrap_angles(yaws), digits)
    rounded = np.where((rounded < -np.pi) | (rounded >= np.pi), -np.pi, rounded)
    return float(rounded) if rounded.ndim == 0 else rounded


def pose_document(pose, digits: int = 9) -> dict:
    """A world-frame pose as ``{"x", "y", "yaw"}`` (m, rad; yaw within the schemas' bounds)."""
    return {"x": round(pose.x, digits), "y": round(pose.y, digits), "yaw": json_yaws(pose.yaw, digits)}


def footstep_document(step, digits: int = 9) -> dict:
    """A footstep as written by ``plan``, ``pg`` and ``walk``: index, side, pose and times."""
    return {"index": step.index, "side": step.side, **pose_document(step.pose, digits),
            "t_start": round(step.t_start, digits), "t_end": round(step.t_end, digits)}


def _rows(array: np.ndarray, digits: int = 9) -> list[list[float]]:
    return np.round(np.asarray(array, dtype=float), digits).tolist()


def _number(value):
    if isinstance(value, bool | np.bool_):
        return bool(value)
    if isinstance(value, int | np.integer):
        return int(value)
    if isinstance(value, float | np.floating):
        value = float(value)
        return value if math.isfinite(value) else None
    if isinstance(value, list | tuple | np.ndarray):
        return [_number(item) for item in value]
    return value


def walk_result_to_json(result, extra: dict | None = None) -> dict:
    """The JSON document of a walk.

    Args:
        result: A :class:`visiwalk.pg.result.WalkResult`.
        extra: More top-level members (e.g. ``"map"``, ``"plan"`` for ``visiwalk walk``).

    Returns:
        A dict of plain JSON types (no NaN).
    """
    footsteps = [footstep_document(step) for step in result.footsteps]
    timings = [
        {"iteration": record.iteration, "t": round(record.time, 9), "mode": record.mode,
         "orientation": {"build": record.orientation.build_time, "solve": record.orientation.solve_time,
                         "status": record.orientation.status, "softened": record.orientation.softened},
         "position": {"build": record.position.build_time, "solve": record.position.solve_time,
                      "status": record.position.status, "softened": record.position.softened},
         "reference": record.reference_time, "total": record.total_time}
        for record in result.iterations
    ]
    parameters = {name: _number(value) for name, value in dataclasses.asdict(result.parameters).items()}
    document = {
        "schema_version": SCHEMA_VERSION,
        "frame": "world",
        "units": dict(UNITS),
        "solver": result.solver,
        "parameters": parameters,
        "footsteps": footsteps,
        "com": _rows(result.com),
        "cop": _rows(result.cop),
        "com_velocity": _rows(result.com_velocity),
        "trunk_yaw": _rows(result.trunk_yaw),
        "timings": timings,
        "metrics": {key: _number(value) for key, value in result.stats.as_dict().items()},
    }
    if extra:
        document.update(extra)
    return document


def walk_schema() -> dict:
    """The JSON Schema of :func:`walk_result_to_json` documents."""
    text = resources.files("visiwalk.cli").joinpath("schemas/walk.schema.json").read_text()
    return json.loads(text)
