"""Reading a walk JSON (``visiwalk walk`` / ``pg`` output) for the downstream tools (export, view).

The document is read by key: ``footsteps``, ``com``, ``cop`` and ``trunk_yaw``
are required; ``map``, ``segments``, ``com_segment``, ``metrics``,
``plan_path`` and the rest are optional, and a missing one only removes what
depends on it; the document and those arrays are read and checked by
:mod:`visiwalk.walk_file`, the one walk reader. The map named in ``map.source`` is loaded when it can be found
(as written, then relative to the walk file's folder), unless given.
"""

from __future__ import annotations

import logging
import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from visiwalk.errors import InputError
from visiwalk.maps import Map, load_map
from visiwalk.maps.model import RobotSpec
from visiwalk.maps.types import bearing
from visiwalk.walk_file import read_walk_document, walk_footsteps, walk_rows

LOG = logging.getLogger(__name__)


@dataclass(frozen=True, eq=False)
class WalkData:
    """The arrays of a walk document (world frame, SI units).

    Attributes:
        document: The parsed JSON.
        footsteps: ``{index, side, x, y, yaw, t_start, t_end}`` dicts, by index.
        com: ``(n, 3)`` rows ``[t, x, y]``.
        cop: ``(m, 3)`` rows ``[t, x, y]``.
        trunk_yaw: ``(n, 2)`` rows ``[t, yaw]``, resampled on ``com``'s times.
        world: The walk's map, or None when it is unknown or not found.
        landmark: ``(n, 2)`` position of the active landmark per ``com`` row
            (NaN when unknown).
        in_view: ``(n,)`` the active landmark's bearing is within the FOV
            (the definition of the ``landmark_in_fov_fraction`` metric).
    """

    document: dict
    footsteps: list[dict]
    com: np.ndarray
    cop: np.ndarray
    trunk_yaw: np.ndarray
    world: Map | None
    landmark: np.ndarray
    in_view: np.ndarray

    @property
    def duration(self) -> float:
        """Time of the last CoM sample, s."""
        return float(self.com[-1, 0])


def read_walk(path: str | os.PathLike, map_path: str | os.PathLike | None = None) -> WalkData:
    """Read a walk JSON and, if possible, its map.

    Args:
        path: The walk file.
        map_path: The map to use instead of the one the walk names.

    Raises:
        InputError: Unreadable file, not JSON, or a required key missing or
            malformed (one line naming the file and the key).
        MapError: ``map_path`` given but bad.

    """
    path = Path(path)
    document, name = read_walk_document(path, required=())
    com = walk_rows(document, "com", 3, name)
    cop = walk_rows(document, "cop", 3, name)
    trunk = walk_rows(document, "trunk_yaw", 2, name)
    footsteps = sorted(walk_footsteps(document, name), key=lambda step: step["index"])
    yaw = np.interp(com[:, 0], trunk[:, 0], np.unwrap(trunk[:, 1]))
    trunk_yaw = np.column_stack([com[:, 0], yaw])
    world = _walk_map(document, path, map_path)
    landmark = _active_landmarks(document, world, len(com))
    fov = world.sensor.fov_half_angle if world is not None else math.radians(45.0)
    alpha = bearing(com[:, 1:], yaw, np.nan_to_num(landmark))
    in_view = (np.abs(alpha) <= fov + 1e-9) & np.isfinite(landmark[:, 0])
    return WalkData(document, footsteps, com, cop, trunk_yaw, world, landmark, in_view)


def foot_size(document: dict, world: Map | None = None) -> tuple[float, float]:
    """Sole ``(foot_length, foot_width)`` in m for drawing a walk's footsteps.

    The map's robot block when a map is known, else the walk's ``parameters``
    (``foot_length``/``foot_width``, older files ``sole_length``/``sole_width``), else
    the :class:`visiwalk.maps.model.RobotSpec` defaults.
    """
    if world is not None and world.robot is not None:
        return world.robot.foot_length, world.robot.foot_width
    parameters = document.get("parameters") or {}
    length = parameters.get("foot_length", parameters.get("sole_length", RobotSpec.foot_length))
    width = parameters.get("foot_width", parameters.get("sole_width", RobotSpec.foot_width))
    return float(length), float(width)


def _walk_map(document: dict, path: Path, map_path) -> Map | None:
    if map_path is not None:
        return load_map(map_path)
    source = (document.get("map") or {}).get("source")
    if not source:
        return None
    for candidate in (Path(source), path.parent / source):
        if candidate.is_file():
            try:
                return load_map(candidate)
            except InputError as error:
                LOG.warning("%s: cannot load the walk's map: %s", path, error)
                return None
    LOG.warning("%s: the walk's map %s was not found (give --map); drawing no map", path, source)
    return None


def _active_landmarks(document: dict, world: Map | None, count: int) -> np.ndarray:
    landmark = np.full((count, 2), np.nan)
    segments = document.get("segments") or []
    if world is None or not segments:
        return landmark
    names = {item.name: item.position for item in world.landmarks}
    positions = np.array([names.get(segment.get("landmark"), (np.nan, np.nan)) for segment in segments],
                         dtype=float)
    active = np.asarray(document.get("com_segment") or np.zeros(count, dtype=int), dtype=int)
    if len(active) != count:
        return landmark
    return positions[np.clip(active, 0, len(positions) - 1)]


def planned_path(walk: WalkData, step: float = 0.02) -> np.ndarray | None:
    """The planned DDR path ``(n, 3)`` rows ``[x, y, heading]`` of a walk, or None.

    A ``plan_path`` member of the walk file is used as it is. Otherwise the
    path is rebuilt from the walk's ``segments``: each is the optimal
    FOV-constrained path (``visiwalk.planner.optimal_path.optimal_path``) from its
    start to its goal around its landmark, which is how the global planner
    made it; this needs the map (landmark positions, FOV). In-place rotations
    at the sub-goals are not repeated.

    Args:
        walk: The walk.
        step: Sampling step along the path, m.

    """
    rows = walk.document.get("plan_path")
    if rows:
        rows = np.asarray(rows, dtype=float)
        return np.column_stack([rows[:, :2], rows[:, 2] if rows.shape[1] > 2 else np.zeros(len(rows))])
    segments = walk.document.get("segments") or []
    if walk.world is None or not segments:
        return None
    from visiwalk.maps.types import FOV
    from visiwalk.planner.optimal_path import optimal_path

    names = {item.name: item.position for item in walk.world.landmarks}
    fov = FOV(walk.world.sensor.fov_half_angle)
    pieces = []
    for segment in segments:
        if segment.get("landmark") not in names:
            return None
        start, goal = segment["start"], segment["goal"]
        try:
            path = optimal_path((start["x"], start["y"]), (goal["x"], goal["y"]), fov,
                                names[segment["landmark"]])
        except ValueError as error:
            LOG.warning("cannot rebuild the planned path of segment %s: %s", segment, error)
            return None
        pieces.append(path.sample(step)[(1 if pieces else 0):])
    return np.vstack(pieces)


def map_grids(world: Map | None) -> list:
    """The occupancy grids the map's obstacles come from (``visiwalk.maps.grid.OccupancyGrid``)."""
    if world is None:
        return []
    from visiwalk.maps.grid import load_occupancy_grid

    folder = Path(world.source).parent if world.source != "<memory>" else Path(".")
    return [load_occupancy_grid(folder / obstacle.spec["file"]) for obstacle in world.obstacles
            if obstacle.kind == "occupancy_grid"]
