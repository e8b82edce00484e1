"""Limits and references of the orientation stage (paper Sec. III-D), pure numpy.

The orientation QP itself is formulated in :mod:`visiwalk.pg.mpc`; this
module computes its per-sample bounds:

- hip yaw: for a left support foot ``hip_min ≤ θ_foot − θ_trunk ≤ hip_max``,
  mirrored for a right foot; double support takes the intersection;
- field of view: the bearing of the landmark from the trunk stays within
  ``±(φ − margin)``, i.e. ``ψ_l − φ' ≤ θ_trunk,l ≤ ψ_l + φ'`` with ``ψ_l`` the
  direction from the predicted CoM to the landmark.

All angles are unwrapped near a given reference angle so the QP sees
continuous values.
"""

from __future__ import annotations

import numpy as np

from visiwalk.maps.types import bearing as bearing  # re-exported for visiwalk.pg.walk


def hip_bounds(side: str | None, hip_min: float, hip_max: float) -> tuple[float, float]:
    """Bounds of ``θ_foot − θ_trunk`` (rad) for a support side (None: double support).

    Args:
        side: "left", "right" or None for double support.
        hip_min: Smallest left-foot yaw relative to the trunk (rad, < 0).
        hip_max: Largest left-foot yaw relative to the trunk (rad, > 0).
    """
    if side == "left":
        return hip_min, hip_max
    if side == "right":
        return -hip_max, -hip_min
    return max(hip_min, -hip_max), min(hip_max, -hip_min)


def landmark_directions(positions_xy: np.ndarray, landmark_xy, reference: float) -> np.ndarray:
    """Direction ψ (rad) from each position (n, 2) to the landmark, each within π of ``reference``."""
    return reference + bearing(positions_xy, reference, landmark_xy)


def fov_bounds(positions_xy: np.ndarray, landmark_xy, half_angle: float, margin: float,
               reference: float) -> tuple[np.ndarray, np.ndarray]:
    """Trunk-yaw bounds (rad) keeping the landmark within the FOV shrunk by ``margin``.

    Args:
        positions_xy: Predicted CoM positions (n, 2), in m.
        landmark_xy: Landmark position, in m.
        half_angle: FOV half-angle φ, in rad.
        margin: Safety margin subtracted from φ, in rad.
        reference: Current (unwrapped) trunk yaw, in rad.

    Returns:
        ``(low, high)``, each (n,).
    """
    directions = landmark_directions(positions_xy, landmark_xy, reference)
    width = max(half_angle - margin, 0.0)
    return directions - width, directions + width
