"""Validity of an optimal FOV-constrained path against a landmark's free space.

A path synthesised for landmark l (:mod:`visiwalk.planner.optimal_path`) is
*valid* when every point of it lies in ``F_l`` (collision-free for the robot
disk, in line of sight and in range of l, outside its keep-out disk;
:mod:`visiwalk.maps.model`) and every sample keeps ``|bearing| <= phi``. The
global planner (:mod:`visiwalk.planner.global_planner`) accepts a sub-segment
only when this check passes.

What is exact. Straight primitives (S) are checked exactly: the segment is
tested against the polygon ``F_l`` with one ``covers`` predicate. Spirals (T)
are checked along an inscribed polyline with vertices on the spiral every
``s`` metres of arc and verified exactly the same way; the arc leaves that
polyline by at most ``ε = κ_max s² / 8`` with ``κ_max = sin(phi) / rho_min``
the largest curvature on the arc, and the polyline must keep at least ε away
from the boundary of ``F_l`` (``s`` is chosen so that ε <= 1e-4 m). In-place
rotations are checked at their position. Every sample is also checked for
``|bearing| <= phi`` (on a line at constant heading the bearing is monotone,
so checking its two ends is exact; spirals hold ``|alpha| = phi`` by
construction, rotations are sampled every 5°). ``F_l`` itself is conservative (polygonised disks err on
the safe side, see :mod:`visiwalk.maps.model`). Words ``"S(O)S"`` (through
the landmark) are never valid.
"""

from __future__ import annotations

import math

import numpy as np
import shapely

from visiwalk.maps.types import bearing
from visiwalk.planner.optimal_path import OptimalPath

#: Largest distance between the spiral sample points that are checked, m.
CHECK_STEP = 0.05

#: Bound on the distance between a spiral and its checked polyline, m.
CHORD_TOLERANCE = 1e-4

#: Tolerance on ``|bearing| <= phi`` for samples, rad.
BEARING_TOLERANCE = 1e-9


def path_is_valid(world, landmark: int, path: OptimalPath) -> bool:
    """Whether an optimal path lies in ``F_l`` and keeps the landmark in view.

    See the module docstring for what is exact.

    Args:
        world: The map.
        landmark: Landmark index l.
        path: A path from :func:`visiwalk.planner.optimal_path.optimal_path` for
            that landmark.

    Returns:
        True if every point of the path is in ``F_l`` and every sample keeps
        ``|bearing| <= phi``.
    """
    return PathChecker(world).valid(landmark, path)


class PathChecker:
    """Validity of optimal paths against a map's free spaces (cached geometry)."""

    def __init__(self, world) -> None:
        self.world = world
        self.free_spaces = [world.free_space(index) for index in range(len(world.landmarks))]
        self.phi = world.sensor.fov_half_angle
        self._boundaries: dict[int, object] = {}

    def boundary(self, landmark: int):
        """The prepared boundary of ``F_l`` (computed once per landmark)."""
        if landmark not in self._boundaries:
            boundary = self.free_spaces[landmark].boundary
            shapely.prepare(boundary)
            self._boundaries[landmark] = boundary
        return self._boundaries[landmark]

    def valid(self, landmark: int, path: OptimalPath) -> bool:
        """Whether ``path`` lies in ``F_l`` and keeps landmark l in view (:func:`path_is_valid`)."""
        if "(O)" in path.word:
            return False
        free = self.free_spaces[landmark]
        position = self.world.landmarks[landmark].position
        if not path.segments:
            return bool(free.covers(shapely.Point(path.goal)))
        rows = []
        spirals = []
        for segment in path.segments:
            kind = segment.kind
            if kind == "S":
                end = segment.end
                piece = np.array([[segment.start.x, segment.start.y, segment.start.yaw],
                                  [end.x, end.y, end.yaw]])
            elif kind == "T":
                radius_min = min(segment.start_radius, _distance(segment.end.xy, position))
                if radius_min <= 0.0:
                    return False
                curvature = math.sin(abs(segment.alpha)) / radius_min
                step = min(CHECK_STEP, math.sqrt(8.0 * CHORD_TOLERANCE / curvature))
                piece = segment.sample(step)
                spirals.append(piece[:, :2])
            else:
                piece = segment.sample(1.0, math.radians(5.0))
            rows.append(piece)
        samples = np.concatenate(rows)
        bearings = bearing(samples[:, :2], samples[:, 2], position)
        if np.any(np.abs(bearings) > self.phi + BEARING_TOLERANCE):
            return False
        polyline = _dedupe(samples[:, :2])
        if len(polyline) == 1:
            if not free.covers(shapely.Point(polyline[0])):
                return False
        elif not free.covers(shapely.linestrings(polyline)):
            return False
        for spiral in spirals:
            spiral = _dedupe(spiral)
            if len(spiral) > 1 and shapely.dwithin(
                self.boundary(landmark), shapely.linestrings(spiral), CHORD_TOLERANCE
            ):
                return False
        return True


def _dedupe(points: np.ndarray) -> np.ndarray:
    keep = np.concatenate([[True], np.any(np.diff(points, axis=0) != 0.0, axis=1)])
    return points[keep]


def _distance(a, b) -> float:
    return math.hypot(a[0] - b[0], a[1] - b[1])
