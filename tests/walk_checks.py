"""Independent collision checks of a walk JSON against a map document (no visiwalk geometry).

Soles are rebuilt here as shapely rectangles from the footsteps' ``x, y, yaw``
and the sole size; obstacles are rebuilt from the map document's entries
(rectangles, polygons, circles); the CoM clearance is the distance of every
CoM sample to the obstacles minus the robot radius.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely
from random_maps import rectangle_polygon
from shapely.geometry import Point, Polygon

#: HRP-2 sole (the map schema's defaults), m.
DEFAULT_FOOT = (0.2172, 0.138)


def obstacle_polygon(spec: dict):
    """One obstacle entry of a map document as a shapely polygon."""
    kind = spec["type"]
    if kind == "rectangle":
        return rectangle_polygon(spec)
    if kind == "polygon":
        return Polygon(spec["points"], spec.get("holes", []))
    if kind == "circle":
        return Point(spec["center"]).buffer(spec["radius"], quad_segs=64)
    raise ValueError(f"obstacle type {kind!r} not handled by the test oracle")


def sole_polygon(x: float, y: float, yaw: float, length: float, width: float) -> Polygon:
    c, s = math.cos(yaw), math.sin(yaw)
    return Polygon([(x + c * a - s * b, y + s * a + c * b)
                    for a, b in ((length / 2, width / 2), (-length / 2, width / 2),
                                 (-length / 2, -width / 2), (length / 2, -width / 2))])


@dataclass(frozen=True)
class CollisionReport:
    """Soles overlapping obstacles and the CoM clearance of one walk.

    Attributes:
        sole_hits: Indices of footsteps whose sole meets an obstacle.
        sole_overlap_m2: Largest overlap area, m².
        com_clearance_m: Smallest CoM distance to an obstacle minus the robot radius, m.
    """

    sole_hits: tuple[int, ...]
    sole_overlap_m2: float
    com_clearance_m: float


def check_walk(walk: dict, document: dict, obstacles: list | None = None) -> CollisionReport:
    """Collisions of a walk JSON (``visiwalk walk`` output) with the map document's obstacles.

    ``obstacles`` replaces the document's obstacles (shapely polygons), for
    entries this oracle cannot rebuild (meshes, occupancy grids: pass the
    loaded map's polygons).
    """
    robot = document.get("robot", {})
    length = float(robot.get("foot_length", DEFAULT_FOOT[0]))
    width = float(robot.get("foot_width", DEFAULT_FOOT[1]))
    radius = float(robot.get("radius", 0.3))
    if obstacles is None:
        obstacles = [obstacle_polygon(spec) for spec in document.get("obstacles", [])]
    if not obstacles:
        return CollisionReport((), 0.0, math.inf)
    union = shapely.union_all(obstacles)
    hits, overlap = [], 0.0
    for step in walk["footsteps"]:
        sole = sole_polygon(step["x"], step["y"], step["yaw"], length, width)
        if sole.intersects(union):
            hits.append(int(step["index"]))
            overlap = max(overlap, sole.intersection(union).area)
    com = np.asarray(walk["com"], dtype=float)[:, 1:3]
    clearance = float(np.min(shapely.distance(union, shapely.points(com)))) - radius
    return CollisionReport(tuple(hits), overlap, clearance)
