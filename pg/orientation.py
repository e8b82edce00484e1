"""Limits and references of the orientation stage (paper Sec. III-D), pure numpy.

The orientation QP itself is formulated in :mod:`visiwalk.pg.formulation`; this
module computes its per-sample bounds:

- hip yaw: for a left support foot ``hip_min ≤ θ_foot − θ_trunk ≤ hip_max``,
  mirrored for a right foot; double support takes the intersection;
- hip window, continuous form: the support yaw is a staircase in time (a
  support foot does not turn), so a trunk held against a window around it
  turns in one jerk per step; the QP bounds the trunk against the continuous
  blend ``F̄`` of the footstep yaws of :func:`hip_blend_matrices` instead,
  with the window shrunk by ``δ/2`` (``δ`` = largest yaw between consecutive
  footsteps) so that it still implies the support-foot window;
- field of view: the bearing of the landmark from the trunk stays within
  ``±(φ − margin)``, i.e. ``ψ_l − φ' ≤ θ_trunk,l ≤ ψ_l + φ'`` with ``ψ_l`` the
  direction from the predicted CoM to the landmark.

All angles are unwrapped near a given reference angle so the QP sees
continuous values.
"""

from __future__ import annotations

import functools

import numpy as np

from visiwalk.maps.types import bearing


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


@functools.lru_cache(maxsize=512)
def hip_blend_matrices(segments: tuple, horizon: int, step_samples: int, feet_yaw_step_max: float):
    """Continuous blend ``F̄`` (rad) of the footstep yaws at the predicted samples, as matrices.

    In the single support of step ``j`` at phase ``s = i/S`` (``i`` samples
    after its landing, ``S`` samples per step) the blend is the linear
    interpolation of the footstep yaws through the landing instants,

        F̄ = y_j + max(½ − s, 0) (y_{j−1} − y_j) + max(s − ½, 0) (y_{j+1} − y_j),

    equal to ``(y_{j−1} + y_j)/2`` at the landing of ``j`` and to
    ``(y_j + y_{j+1})/2`` at the next landing, so it is continuous in time;
    double-support samples keep ``F̄ = y_j``. When consecutive footstep yaws
    differ by at most ``δ``, ``|F̄ − y_j| ≤ δ/2``: a window shrunk by ``δ/2``
    around ``F̄`` lies inside the one around ``y_j``.

    Each of ``y_j``, ``d_p = y_{j−1} − y_j`` and ``d_n = y_{j+1} − y_j`` is
    affine in the two footstep-slot yaws ``Θ_F``: a known part (``q``, given
    per iteration) plus slot coefficients (part of ``segments``, so that the
    matrices are cached per structure).

    Args:
        segments: Per run of samples with one support, ``(begin, end, offset,
            support, previous, next)``: horizon offsets (end exclusive), the
            samples elapsed since the landing at ``begin`` (None: double
            support, no blending) and the 2-tuples of slot coefficients of
            ``y_j``, ``d_p`` and ``d_n``.
        horizon: ``N``.
        step_samples: ``S``.
        feet_yaw_step_max: ``δ``, largest |yaw change| between consecutive footsteps, in rad.

    Returns:
        ``(coefficients, select, shrink)``: ``F̄ = coefficients q + select Θ_F``
        with ``q = (y_j, d_p, d_n)`` known parts per segment, shape (N, 3 ×
        segments); ``select`` (2N,) flattened column by column (slot 0 then
        slot 1); ``shrink`` (N,) is ``δ/2`` on single-support samples, 0 elsewhere.
    """
    coefficients = np.zeros((horizon, 3 * len(segments)))
    select = np.zeros((horizon, 2))
    single = np.zeros(horizon, dtype=bool)
    for index, (begin, end, offset, support, previous, following) in enumerate(segments):
        if offset is None:
            weight_previous = weight_next = np.zeros(end - begin)
        else:
            phase = (offset + np.arange(end - begin)) / step_samples
            weight_previous = np.maximum(0.5 - phase, 0.0)
            weight_next = np.maximum(phase - 0.5, 0.0)
            single[begin:end] = True
        coefficients[begin:end, 3 * index] = 1.0
        coefficients[begin:end, 3 * index + 1] = weight_previous
        coefficients[begin:end, 3 * index + 2] = weight_next
        select[begin:end] = (np.asarray(support) + weight_previous[:, None] * np.asarray(previous)
                             + weight_next[:, None] * np.asarray(following))
    select = np.ascontiguousarray(select.T).ravel()
    shrink = 0.5 * feet_yaw_step_max * single
    for array in (coefficients, select, shrink):
        array.flags.writeable = False
    return coefficients, select, shrink
