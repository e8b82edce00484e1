"""JSON documents of walks and plans, and their JSON Schemas (``visiwalk/schemas/``).

Walk (``schemas/walk.schema.json``, written by ``visiwalk pg`` and ``visiwalk
walk``, :meth:`visiwalk.pipeline.Walk.to_json`): ``schema_version``, ``frame``
("world"), ``units``, ``solver``, ``parameters``, ``footsteps`` (index, side,
x, y, yaw, t_start, t_end), ``com``, ``cop`` and ``com_velocity`` as rows
``[t, x, y]`` at every sample ``T``, ``trunk_yaw`` rows ``[t, yaw]``,
``timings`` (one object per MPC iteration) and ``metrics``
(:mod:`visiwalk.metrics`). A pipeline walk adds ``map``, ``settings``,
``start``, ``goal``, ``subgoals``, ``segments``, ``velocities``,
``com_segment`` and ``stage_times``.

Plan (``schemas/plan.schema.json``, ``visiwalk plan``,
:meth:`visiwalk.planner.plan_result.GlobalPlan.to_json`): ``schema_version``,
``frame`` ("world"), ``units``, ``map``, ``parameters``, ``start``, ``goal``,
``subgoals``, ``segments`` (landmark, word, length, start, goal and the
primitives), ``length``, ``path`` (rows ``[x, y, yaw]`` of the sampled DDR
path, ``segment`` the sub-segment of each row), ``footsteps`` (same layout as
the walk's) and ``stats``. Poses are absolute, in the world frame, yaws
wrapped to [-pi, pi).

To convert footsteps to the relative-offset style of ROS
``humanoid_nav_msgs/StepTarget`` (each step relative to the previous foot,
``leg`` RIGHT=0 / LEFT=1)::

    for previous, step in zip(steps, steps[1:]):
        dx, dy = step["x"] - previous["x"], step["y"] - previous["y"]
        c, s = cos(previous["yaw"]), sin(previous["yaw"])
        target = (c * dx + s * dy, -s * dx + c * dy,
                  wrap(step["yaw"] - previous["yaw"]), 1 if step["side"] == "left" else 0)
"""

from __future__ import annotations

import dataclasses
import json
import math
from importlib import resources

import numpy as np

from visiwalk.claim_metrics import swing_cap
from visiwalk.maps.types import wrap_angles
from visiwalk.metrics import heading_reference_rows

#: Version of the walk layout; bump on incompatible changes.
SCHEMA_VERSION = 1
#: Version of the plan layout; bump on incompatible changes.
PLAN_SCHEMA_VERSION = 1

UNITS = {"length": "m", "angle": "rad", "time": "s", "velocity": "m/s"}
PLAN_UNITS = {"length": "m", "angle": "rad", "time": "s"}

_DIGITS = 9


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


def walk_result_to_json(result, metrics: dict | None = None, extra: dict | None = None) -> dict:
    """The JSON document of a walk.

    Args:
        result: A :class:`visiwalk.pg.result.WalkResult`.
        metrics: Its metrics (default :func:`visiwalk.metrics.walk_metrics` of
            the result alone: no goal, landmark or map).
        extra: More top-level members (e.g. ``"map"``, ``"command"``).

    Returns:
        A dict of plain JSON types (no NaN).
    """
    if metrics is None:
        from visiwalk.metrics import walk_metrics

        metrics = walk_metrics(result)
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
        "metrics": {key: _number(value) for key, value in metrics.items()},
    }
    if extra:
        document.update(extra)
    return document


def walk_document(walk) -> dict:
    """The JSON document of a pipeline walk (what ``visiwalk walk`` writes).

    Args:
        walk: A :class:`visiwalk.pipeline.Walk`.

    Returns:
        A dict of plain JSON types (no NaN), valid against :func:`walk_schema`.
    """
    from visiwalk.pipeline import locus_distance_rows

    result, settings = walk.result, walk.settings
    yaw = np.unwrap(result.trunk_yaw[:, 1])
    yaw_rate = np.gradient(yaw, result.trunk_yaw[:, 0]) if len(yaw) > 1 else np.zeros_like(yaw)
    velocities = np.column_stack([result.com_velocity, yaw_rate])
    extra = {
        "command": "walk",
        "map": {"name": walk.map.name, "source": walk.map.source},
        "settings": {**settings.describe(),
                     "field_resolution": [field.resolution for field in walk.fields]},
        "noise": noise_document(settings),
        "heading_reference": _rows(heading_reference_rows(result)),
        "locus_distance": _rows(locus_distance_rows(result.com, walk.fields, walk.active_segment)),
        "claim_settings": {"trunk_yaw_rate_max": result.parameters.trunk_yaw_rate_max,
                           "swing_cap_rad": swing_cap(result.parameters)},
        "start": pose_document(walk.plan.start),
        "goal": pose_document(walk.plan.goal),
        "subgoals": [pose_document(subgoal) for subgoal in walk.plan.subgoals],
        "segments": [
            {"landmark": segment.landmark, "word": segment.word, "length": segment.length,
             "start": pose_document(segment.start), "goal": pose_document(segment.goal)}
            for segment in walk.subsegments()
        ],
        "replans": [replanned.as_dict() for replanned in walk.replans],
        "velocities": np.round(velocities, _DIGITS).tolist(),
        "com_segment": walk.active_segment.tolist(),
        "stage_times": dict(walk.stage_times),
    }
    if walk.wholebody is not None:
        extra["wholebody"] = walk.wholebody.summary()
    extra["outcome"] = walk.outcome
    extra["outcome_reasons"] = list(walk.outcome_reasons)
    if walk.verification is not None:
        extra["verification"] = {key: _number(value) if not isinstance(value, list) else value
                                 for key, value in walk.verification.as_dict().items()}
    return walk_result_to_json(result, walk.metrics, extra)


def noise_document(settings) -> dict:
    """The ``noise`` member of a walk document: model kinds, levels and seed (``model`` None: no noise)."""
    model = settings.noise_model()
    return {"label": settings.noise_label(), "model": None if model is None else model.describe()}


def walk_schema() -> dict:
    """The JSON Schema of walk documents (:func:`walk_result_to_json`, :func:`walk_document`)."""
    return _schema("walk.schema.json")


def plan_schema() -> dict:
    """The JSON Schema of plan documents (:func:`plan_document`)."""
    return _schema("plan.schema.json")


def _schema(name: str) -> dict:
    return json.loads(resources.files("visiwalk").joinpath(f"schemas/{name}").read_text())


def _primitive(segment) -> dict:
    item = {
        "kind": segment.kind,
        "length": round(float(segment.length), _DIGITS),
        "direction": int(segment.direction),
        "start": pose_document(segment.start),
        "end": pose_document(segment.end),
    }
    if segment.kind == "T":
        item["alpha"] = round(float(segment.alpha), _DIGITS)
    if segment.kind == "*":
        item["angle"] = round(float(segment.angle), _DIGITS)
    return item


def plan_document(result) -> dict:
    """The JSON document of a plan (what ``visiwalk plan`` writes).

    Args:
        result: A :class:`visiwalk.planner.plan_result.GlobalPlan`; its
            ``map`` and ``parameters`` (seed, roadmap size, landmark switch,
            strict headings) are recorded.

    Returns:
        A dict of plain JSON types (no NaN), valid against :func:`plan_schema`.

    Raises:
        ValueError: The plan does not know its map (built by hand without one).

    """
    world = result.map
    if world is None:
        raise ValueError("this GlobalPlan has no map: plan it with visiwalk.plan(map, ...)")
    segments = [
        {
            "index": index,
            "landmark": segment.landmark,
            "word": segment.word,
            "length": round(segment.length, _DIGITS),
            "start": pose_document(segment.start),
            "goal": pose_document(segment.goal),
            "primitives": [_primitive(primitive) for primitive in segment.path.segments],
        }
        for index, segment in enumerate(result.subsegments)
    ]
    path = np.column_stack([np.round(result.path[:, :2], _DIGITS),
                            json_yaws(result.path[:, 2], _DIGITS)])
    stats = result.stats
    document = {
        "schema_version": PLAN_SCHEMA_VERSION,
        "frame": "world",
        "units": dict(PLAN_UNITS),
        "map": {"name": world.name, "source": str(world.source)},
        "parameters": dict(result.parameters),
        "fov_half_angle": round(world.sensor.fov_half_angle, _DIGITS),
        "start": pose_document(result.start),
        "goal": pose_document(result.goal),
        "subgoals": [pose_document(pose) for pose in result.subgoals],
        "segments": segments,
        "length": round(result.length, _DIGITS),
        "path": {
            "columns": ["x", "y", "yaw"],
            "rows": path.tolist(),
            "segment": result.path_segment.astype(int).tolist(),
        },
        "footsteps": [footstep_document(step, _DIGITS) for step in result.footprints],
        "stats": {
            "planning_time": stats.planning_time,
            "roadmap_time": stats.roadmap_time,
            "roadmap_size": stats.roadmap_size,
            "roadmap_edges": stats.roadmap_edges,
            "roadmap_path_length": round(stats.roadmap_path_length, _DIGITS),
            "recursion_depth": stats.recursion_depth,
            "subproblems": stats.subproblems,
            "optimal_paths": stats.optimal_paths,
            "seed": stats.seed,
            "blind_switches": stats.blind_switches,
            "start_heading_sees_landmark": stats.start_heading_sees_landmark,
            "goal_heading_sees_landmark": stats.goal_heading_sees_landmark,
        },
    }
    _reject_non_finite(document)
    return document


def _reject_non_finite(node, path: str = "$") -> None:
    if isinstance(node, float) and not math.isfinite(node):
        raise ValueError(f"non-finite number at {path}")
    if isinstance(node, dict):
        for key, value in node.items():
            _reject_non_finite(value, f"{path}.{key}")
    elif isinstance(node, list):
        for index, value in enumerate(node):
            _reject_non_finite(value, f"{path}[{index}]")
