"""Foot-versus-obstacle collision with python-fcl solid convex prisms.

fcl ``BVHModel`` meshes are hollow (a foot entirely inside one counts as
free), so each obstacle is split into triangles (constrained Delaunay, holes
respected) and every triangle becomes a solid ``fcl.Convex`` prism of height
:data:`PRISM_HEIGHT`; feet are ``fcl.Box`` of the sole size. This backend
agrees with the exact shapely test (``Map.feet_collide(backend="shapely")``)
and is the one to extend when obstacles get heights.
"""

from __future__ import annotations

import weakref

import fcl
import numpy as np
import shapely

#: Height of obstacle prisms and of foot boxes, in m (planar problem: both
#: span the same z range).
PRISM_HEIGHT = 1.0

_CACHE: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


class FootCollisionChecker:
    """Obstacles of one map as fcl prisms, ready for many foot queries."""

    def __init__(self, obstacle_geometry, foot_length: float, foot_width: float) -> None:
        """Build the prisms.

        Args:
            obstacle_geometry: Shapely (multi)polygon of all obstacles.
            foot_length: Sole length, in m.
            foot_width: Sole width, in m.

        """
        self.manager = fcl.DynamicAABBTreeCollisionManager()
        self._objects = []
        for polygon in shapely.get_parts(obstacle_geometry):
            for triangle in shapely.get_parts(shapely.constrained_delaunay_triangles(polygon)):
                self._objects.append(fcl.CollisionObject(_prism(triangle), fcl.Transform()))
        self.manager.registerObjects(self._objects)
        self.manager.setup()
        self.foot_shape = fcl.Box(foot_length, foot_width, PRISM_HEIGHT)

    @classmethod
    def for_map(cls, world) -> FootCollisionChecker:
        """The checker of a map, built once per map and cached."""
        checker = _CACHE.get(world)
        if checker is None:
            checker = cls(world.obstacle_geometry, world.robot.foot_length, world.robot.foot_width)
            _CACHE[world] = checker
        return checker

    def collide(self, poses) -> np.ndarray:
        """Whether feet at poses ``(n, 3)`` (x, y, yaw) touch an obstacle prism."""
        poses = np.atleast_2d(np.asarray(poses, dtype=float))
        result = np.zeros(len(poses), dtype=bool)
        for index, (x, y, yaw) in enumerate(poses):
            rotation = np.array(
                [[np.cos(yaw), -np.sin(yaw), 0.0], [np.sin(yaw), np.cos(yaw), 0.0], [0.0, 0.0, 1.0]]
            )
            foot = fcl.CollisionObject(
                self.foot_shape, fcl.Transform(rotation, np.array([x, y, PRISM_HEIGHT / 2.0]))
            )
            data = fcl.CollisionData(request=fcl.CollisionRequest())
            self.manager.collide(foot, data, fcl.defaultCollisionCallback)
            result[index] = data.result.is_collision
        return result


def _prism(triangle) -> fcl.Convex:
    corners = np.asarray(triangle.exterior.coords)[:3]
    first, second = corners[1] - corners[0], corners[2] - corners[0]
    if first[0] * second[1] - first[1] * second[0] < 0:
        corners = corners[::-1]
    bottom = np.column_stack([corners, np.zeros(3)])
    top = np.column_stack([corners, np.full(3, PRISM_HEIGHT)])
    vertices = np.vstack([bottom, top])
    faces = [
        [3, 0, 2, 1],
        [3, 3, 4, 5],
        [4, 0, 1, 4, 3],
        [4, 1, 2, 5, 4],
        [4, 2, 0, 3, 5],
    ]
    return fcl.Convex(vertices, len(faces), np.concatenate(faces).astype(np.int32))
