"""JSON form of a :class:`visiwalk.planner.global_planner.GlobalPlan`.

Layout (``cli/schemas/plan.schema.json``): ``schema_version``, ``frame``
("world"), ``units``, ``map``, ``parameters``, ``start``, ``goal``,
``subgoals``, ``segments`` (landmark, word, length, start, goal and the
primitives), ``length``, ``path`` (rows ``[x, y, yaw]`` of the sampled DDR
path, ``segment`` the sub-segment of each row), ``footsteps`` (index, side,
x, y, yaw, t_start, t_end; same layout as the walk output) and ``stats``.
Poses are absolute, in the world frame, yaws wrapped to [-pi, pi).

To convert the footsteps to the relative-offset style of ROS
``humanoid_nav_msgs/StepTarget`` (each step relative to the previous foot,
``leg`` RIGHT=0 / LEFT=1)::

    for previous, step in zip(steps, steps[1:]):
        dx, dy = step["x"] - previous["x"], step["y"] - previous["y"]
        c, s = cos(previous["yaw"]), sin(previous["yaw"])
        target = (c * dx + s * dy, -s * dx + c * dy,
                  wrap(step["yaw"] - previous["yaw"]), 1 if step["side"] == "left" else 0)
"""

from __future__ import annotations

import json
import math
from importlib import resources

import numpy as np

from visiwalk.cli.walk_json import footstep_document, json_yaws, pose_document

#: Version of the layout; bump on incompatible changes.
SCHEMA_VERSION = 1

UNITS = {"length": "m", "angle": "rad", "time": "s"}

_DIGITS = 9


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


def plan_to_json(result, world, parameters: dict | None = None) -> dict:
    """The JSON document of a plan.

    Args:
        result: A :class:`visiwalk.planner.global_planner.GlobalPlan`.
        world: The :class:`visiwalk.maps.Map` it was planned on.
        parameters: Planner parameters to record (seed, roadmap size, ...).

    Returns:
        A dict of plain JSON types (no NaN).

    """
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
        "schema_version": SCHEMA_VERSION,
        "frame": "world",
        "units": dict(UNITS),
        "map": {"name": world.name, "source": str(world.source)},
        "parameters": {key: value for key, value in (parameters or {}).items()},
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


def plan_schema() -> dict:
    """The JSON Schema of :func:`plan_to_json` documents."""
    text = resources.files("visiwalk.cli").joinpath("schemas/plan.schema.json").read_text()
    return json.loads(text)


def _reject_non_finite(node, path: str = "$") -> None:
    if isinstance(node, float) and not math.isfinite(node):
        raise ValueError(f"non-finite number at {path}")
    if isinstance(node, dict):
        for key, value in node.items():
            _reject_non_finite(value, f"{path}.{key}")
    elif isinstance(node, list):
        for index, value in enumerate(node):
            _reject_non_finite(value, f"{path}[{index}]")
