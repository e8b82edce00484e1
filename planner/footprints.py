"""Footprints along a differential-drive path: the baseline of Hayet et al.

The global planner of Garcia et al. (Humanoids 2013, Sec. II, after
reference [6]) plans for a disk-shaped differential-drive robot (DDR) and
turns the DDR path into a footprint sequence coherent with the humanoid's
dimensions. This module is that conversion; the walking MPC later replaces it
by footsteps computed inside the pattern generator.

Model. The DDR reference point is the middle of the feet. Walking along the
sampled path ``[x, y, theta]`` (``theta`` the body heading), every step moves
that point to a later path sample, at most ``step_length_max`` metres of path
and at most ``step_yaw_max`` radians of accumulated heading change further,
and places the swing foot beside it:

    foot = (x, y) + sign · (d / 2) · (−sin θ, cos θ),   yaw = θ,

with ``sign = +1`` for the left foot, ``−1`` for the right foot and ``d`` the
foot separation. Sides alternate; the sequence starts with both feet at the
start pose (right foot index 0, left foot index 1), the right foot swings
first, and it ends with both feet beside the goal pose.

Consequences (the "step length and width limits"): in the support foot's
frame, the swing foot lands at most ``step_length_max + (d/2)·sin(step_yaw_max)``
ahead or behind, on its own side, between ``d·cos(step_yaw_max)`` and ``d``
(to first order) sideways, so the feet never cross. Every sole lies within
``d/2 + ½·√(length² + width²)`` of a path point: if that is at most the
robot radius, footprints are collision-free wherever the disk is.

Timing: one step per ``step_period`` T. Footstep k is in contact with the
ground during ``[t_start, t_end]``: it lands at ``(k − 1)·T`` (k >= 2; the
two initial feet are down at 0) and lifts off when footstep k + 2 starts its
swing, at ``k·T``; the last two footsteps stay down until the end,
``(N − 1)·T`` for N footsteps.
"""

from __future__ import annotations

import math

import numpy as np

from visiwalk.maps.types import Footstep, Pose2D

#: Default largest change of heading per step, rad (turning steps of HRP-2
#: class humanoids stay around 0.3-0.4 rad).
STEP_YAW_MAX = math.radians(20.0)


def footprint_reach(foot_length: float, foot_width: float, foot_separation: float) -> float:
    """Largest distance from the DDR reference point to a sole point, m.

    Args:
        foot_length: Sole length, m.
        foot_width: Sole width, m.
        foot_separation: Distance between the feet centres, m.

    Returns:
        ``d/2 + ½·√(length² + width²)``: soles stay inside a disk of this
        radius around a path point, whatever their yaw.
    """
    return foot_separation / 2.0 + 0.5 * math.hypot(foot_length, foot_width)


def step_centres(
    path: np.ndarray, step_length_max: float, step_yaw_max: float = STEP_YAW_MAX
) -> np.ndarray:
    """Indices of the path samples the feet midpoint visits, one per step.

    Greedy: from the current sample, go to the farthest later sample whose
    travelled distance and accumulated absolute heading change from the
    current one stay within the limits (at least one sample ahead).

    Args:
        path: ``(n, 3)`` rows ``[x, y, theta]`` (theta continuous), m and rad.
        step_length_max: Largest path length per step, m (> 0).
        step_yaw_max: Largest accumulated heading change per step, rad (> 0).

    Returns:
        Increasing sample indices, starting with 0 and ending with ``n − 1``.
    """
    path = np.asarray(path, dtype=float)
    if not (step_length_max > 0.0 and step_yaw_max > 0.0):
        raise ValueError("step limits must be positive")
    if len(path) == 0:
        raise ValueError("empty path")
    travelled = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(path[:, :2], axis=0).T))])
    turned = np.concatenate([[0.0], np.cumsum(np.abs(np.diff(path[:, 2])))])
    indices = [0]
    current = 0
    last = len(path) - 1
    while current < last:
        reach_length = np.searchsorted(travelled, travelled[current] + step_length_max, "right")
        reach_turn = np.searchsorted(turned, turned[current] + step_yaw_max, "right")
        following = max(current + 1, min(reach_length, reach_turn) - 1)
        current = min(following, last)
        indices.append(current)
    return np.array(indices, dtype=np.int64)


def footsteps_along(
    path: np.ndarray,
    foot_separation: float,
    step_length_max: float,
    step_period: float,
    *,
    step_yaw_max: float = STEP_YAW_MAX,
    start_yaw: float | None = None,
) -> tuple[Footstep, ...]:
    """Alternating footprints along a sampled DDR path (see the module docstring).

    Args:
        path: ``(n, 3)`` rows ``[x, y, theta]``, world frame, theta continuous.
            Sample it finer than the step limits (the greedy walk moves by
            whole samples).
        foot_separation: Distance between the feet centres, m.
        step_length_max: Largest path length per step, m.
        step_period: Duration of one step, s.
        step_yaw_max: Largest heading change per step, rad.
        start_yaw: Yaw of the initial feet (default: the first row's heading).

    Returns:
        The footsteps, two initial ones first, two final ones beside the
        last row.
    """
    path = np.asarray(path, dtype=float)
    centres = step_centres(path, step_length_max, step_yaw_max)
    half = foot_separation / 2.0
    initial_yaw = path[0, 2] if start_yaw is None else float(start_yaw)
    placements: list[tuple[str, float, float, float]] = [
        ("right", path[0, 0], path[0, 1], initial_yaw),
        ("left", path[0, 0], path[0, 1], initial_yaw),
    ]
    for index in centres[1:]:
        side = "right" if placements[-1][0] == "left" else "left"
        placements.append((side, path[index, 0], path[index, 1], path[index, 2]))
    # Close with the other foot beside the goal (feet side by side).
    final = path[-1]
    side = "right" if placements[-1][0] == "left" else "left"
    placements.append((side, final[0], final[1], final[2]))
    count = len(placements)
    end_time = (count - 1) * step_period
    steps = []
    for index, (side, x, y, yaw) in enumerate(placements):
        sign = 1.0 if side == "left" else -1.0
        foot_x = x - sign * half * math.sin(yaw)
        foot_y = y + sign * half * math.cos(yaw)
        t_start = max(0, index - 1) * step_period
        t_end = end_time if index >= count - 2 else index * step_period
        steps.append(Footstep(index, side, Pose2D(foot_x, foot_y, yaw), t_start, t_end))
    return tuple(steps)


def footstep_poses(footsteps) -> np.ndarray:
    """``(n, 3)`` array of ``[x, y, yaw]`` of footsteps."""
    return np.array([[step.pose.x, step.pose.y, step.pose.yaw] for step in footsteps]).reshape(
        -1, 3
    )
