"""Foot geometry: soles, CoP support regions and kinematic reachability polygons.

All polygons are convex and described by half-planes ``A q <= b`` in the
frame of a foot (x forward, y to the left), so that a world point ``p`` lies
in the polygon of a foot at ``(f, θ)`` iff ``A R(θ)ᵀ (p − f) <= b``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from visiwalk.maps.types import sole_corners
from visiwalk.pg.parameters import WalkingParameters

SIDES = ("left", "right")


def other_side(side: str) -> str:
    """Return ``"right"`` for ``"left"`` and conversely."""
    if side not in SIDES:
        raise ValueError(f"side must be 'left' or 'right', got {side!r}")
    return "right" if side == "left" else "left"


def side_sign(side: str) -> float:
    """``+1`` for the left foot, ``−1`` for the right foot (lateral direction)."""
    return 1.0 if side == "left" else -1.0


def rotation(yaw: float) -> np.ndarray:
    """2x2 rotation matrix ``R(yaw)`` (rad)."""
    cosine, sine = np.cos(yaw), np.sin(yaw)
    return np.array([[cosine, -sine], [sine, cosine]])


def halfplanes(vertices: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Half-planes ``A q <= b`` of a convex polygon.

    Args:
        vertices: (n, 2) vertices in counter-clockwise order, in m.

    Returns:
        ``A`` (n, 2) with unit outward normals and ``b`` (n,), in m.

    Raises:
        ValueError: The polygon is not convex counter-clockwise.
    """
    points = np.asarray(vertices, dtype=float)
    edges = np.roll(points, -1, axis=0) - points
    cross = edges[:, 0] * np.roll(edges, -1, axis=0)[:, 1] - edges[:, 1] * np.roll(edges, -1, axis=0)[:, 0]
    if np.any(cross <= 0.0):
        raise ValueError("polygon vertices must be convex and counter-clockwise")
    normals = np.stack([edges[:, 1], -edges[:, 0]], axis=1)
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    return normals, np.einsum("ij,ij->i", normals, points)


def reachability_vertices(parameters: WalkingParameters, side: str) -> np.ndarray:
    """Vertices (m, counter-clockwise) of the landing region of a foot of ``side``.

    The region is expressed in the frame of the previous (opposite) foot.
    """
    vertices = np.stack([parameters.reachability_x, parameters.reachability_y], axis=1).astype(float)
    if side == "left":
        vertices = vertices * np.array([1.0, -1.0])
    centroid = vertices.mean(axis=0)
    angles = np.arctan2(vertices[:, 1] - centroid[1], vertices[:, 0] - centroid[0])
    return vertices[np.argsort(angles)]


def reachability_halfplanes(parameters: WalkingParameters, side: str) -> tuple[np.ndarray, np.ndarray]:
    """``A_kin, b_kin`` for a foot of ``side`` relative to the previous foot's frame."""
    return halfplanes(reachability_vertices(parameters, side))


@dataclass(frozen=True)
class SupportRegion:
    """A rectangular CoP region: centre (m), yaw (rad) and half extents (m).

    A single support is the sole shrunk by the margins; a double support of
    two parallel feet side by side is their convex hull, again a rectangle.
    """

    center: tuple[float, float]
    yaw: float
    half_length: float
    half_width: float

    def contains(self, point: np.ndarray, tolerance: float = 0.0) -> bool:
        """Whether ``point`` (m) lies in the region enlarged by ``tolerance`` (m)."""
        local = rotation(self.yaw).T @ (np.asarray(point, dtype=float) - np.asarray(self.center))
        return bool(abs(local[0]) <= self.half_length + tolerance
                    and abs(local[1]) <= self.half_width + tolerance)

    def corners(self) -> np.ndarray:
        """World corners (4, 2), counter-clockwise."""
        return sole_corners((*self.center, self.yaw), 2.0 * self.half_length, 2.0 * self.half_width)


def single_support_region(parameters: WalkingParameters, foot_xy, foot_yaw: float) -> SupportRegion:
    """The sole of a foot at ``foot_xy`` (m), ``foot_yaw`` (rad), shrunk by the margins."""
    return SupportRegion((float(foot_xy[0]), float(foot_xy[1])), float(foot_yaw),
                         parameters.cop_half_length, parameters.cop_half_width)


def double_support_region(parameters: WalkingParameters, left_xy, right_xy, yaw: float) -> SupportRegion:
    """Convex hull of two parallel shrunk soles side by side (same yaw, rad).

    Raises:
        ValueError: The feet are not side by side (their offset is not along
            the lateral axis within 1e-9 m).
    """
    left = np.asarray(left_xy, dtype=float)
    right = np.asarray(right_xy, dtype=float)
    offset = rotation(yaw).T @ (left - right)
    if abs(offset[0]) > 1e-9:
        raise ValueError("double support needs two parallel feet side by side")
    center = (left + right) / 2.0
    return SupportRegion((float(center[0]), float(center[1])), float(yaw), parameters.cop_half_length,
                         parameters.cop_half_width + abs(offset[1]) / 2.0)


def initial_feet(parameters: WalkingParameters, com_xy, yaw: float) -> dict[str, np.ndarray]:
    """Left and right foot positions (m) of the initial stance, centred on ``com_xy``."""
    lateral = rotation(yaw) @ np.array([0.0, parameters.foot_separation / 2.0])
    center = np.asarray(com_xy, dtype=float)
    return {"left": center + lateral, "right": center - lateral}


def closing_foot(parameters: WalkingParameters, support_xy, support_yaw: float, side: str) -> np.ndarray:
    """Where a foot of ``side`` lands to close the stance beside the support foot (m)."""
    return np.asarray(support_xy, dtype=float) + rotation(support_yaw) @ np.array(
        [0.0, side_sign(side) * parameters.foot_separation])
