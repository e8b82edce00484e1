"""Shortest paths of a differential-drive robot that keeps a landmark in view.

The synthesis of Bhattacharya, Murrieta-Cid and Hutchinson (T-RO 2007) used
by Garcia et al. (Humanoids 2013, Sec. III-A), derived in ``docs/synthesis.md``.
This module is its vectorised form, :func:`synthesize` (the optimal feedback
at many points); the other pieces are :mod:`visiwalk.planner.canonical` (the
canonical-frame problem and its scalar root finders),
:mod:`visiwalk.planner.optimal_path` (one path with its primitives) and
:mod:`visiwalk.planner.partition` (special points, locus of in-place rotations).

Model: unicycle ``x' = v cos(theta)``, ``y' = v sin(theta)``, ``theta' = omega``, ``|v| <= 1`` (forward and
backward), cost = path length, rotations in place are free, and the landmark
must stay within the field of view ``|alpha| <= phi`` where the **bearing**
``alpha = wrap(atan2(L_y - y, L_x - x) - theta)`` is the angle from the body
heading ``theta`` to the landmark ``L``, counter-clockwise positive.

Conventions every caller relies on:

* ``theta`` is always the **body heading** (where the camera looks). Backward
  motion (``v = -1``) moves along ``-(cos theta, sin theta)``: the velocity
  direction is ``v * (cos theta, sin theta)``.
* ``omega`` is the yaw rate **per metre travelled** (rad/m), i.e. the value
  at unit speed ``|v| = 1``.
* The start has no heading (the robot may turn in place for free before
  moving) and the goal yaw is not part of the synthesis: turning in place at
  the goal costs nothing. ``optimal_path`` accepts a goal ``(x, y, yaw)`` but
  ignores the yaw; :attr:`OptimalPath.goal_heading` is the arrival heading and
  the final turn is left to the orientation stage (it keeps the landmark in
  view if the goal yaw does, i.e. if ``|bearing at the goal yaw| <= phi``).
* Angles are radians; returned headings are wrapped to [-pi, pi) except in
  :meth:`OptimalPath.sample`, whose heading column is continuous.

Words (:data:`WORDS`): ``"S"``, ``"S T"``, ``"S T*T"``, ``"S T*T S"``,
``"T*T"``, ``"T*T S"``, ``"T S"``, ``"T"`` and ``"S(O)S"``. ``S`` is a line,
``T`` a spiral with the landmark on the FOV border, ``*`` a rotation in place.

``"S(O)S"`` (behind the landmark): when the start lies in the wedge behind
the landmark (swept angle ``delta >= Psi_max``), no path avoiding the landmark
is optimal; the infimum ``rho_Q + rho_P`` is the limit "straight into the
landmark, turn, straight out", which is what the returned path samples (it
passes *through* the landmark, where the bearing is undefined). It is not a
path to execute: the global planner must treat the landmark as a keep-out
disk and split such a query into two sub-queries (e.g. through a waypoint
beside the landmark, which brings each half out of the wedge). The feedback
there is "face the landmark and walk forward".

For ``phi >= pi/2`` the straight segment is always optimal (word ``"S"``);
if the foot of the perpendicular from the landmark lies strictly inside it,
the robot walks forward to the foot, turns by pi through "facing the
landmark" and walks backward to the goal (segments Line, Rotation, Line, word
still ``"S"``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from visiwalk.maps.types import FOV, wrap_angles
from visiwalk.planner.canonical import (
    NEWTON_ITERATIONS,
    REGION_BEHIND,
    REGION_S,
    REGION_ST,
    REGION_STTS,
    REGION_STTS_ROT,
    REGION_TS,
    REGION_TT,
    REGION_TTS,
    TOLERANCE,
    UNDEFINED_REGION,
    Constants,
    as_point,
    constants,
)


@dataclass(frozen=True)
class Synthesis:
    """Optimal feedback of the synthesis at many start points, towards one goal.

    All arrays have the shape of the start points without their last axis.

    Attributes:
        length: Optimal path length to the goal, in m.
        region: Index of the optimal word in :data:`WORDS` (int8), or
            :data:`UNDEFINED_REGION` at the landmark and at the goal.
        theta: ``theta_star``, body heading to move with, in rad, wrapped.
        v: ``v_star``: +1 forward, -1 backward, 0 where undefined.
        omega: ``omega_star``, yaw rate per metre, in rad/m.
        side: Turning direction ``sigma`` (+1 counter-clockwise about the
            landmark, -1 clockwise), by the side of the line landmark-goal.
    """

    length: np.ndarray
    region: np.ndarray
    theta: np.ndarray
    v: np.ndarray
    omega: np.ndarray
    side: np.ndarray


def _mixed_roots(k: Constants, radius_s, radius_t, sign: float, delta):
    """Vectorised :func:`_mixed_root`: returns (valid mask, h)."""
    low = radius_t * k.sin
    high = np.minimum(radius_s * k.sin, radius_t / k.sin)
    valid = low <= high * (1.0 + TOLERANCE)
    high = np.maximum(high, low)
    orientation = 1.0 if sign > 0.0 else -1.0

    def decreasing(h, r_s, r_t, target):
        with np.errstate(divide="ignore", invalid="ignore"):
            value = (k.offset + sign * k.tan * np.log(r_t / (h * k.sin))
                     + np.arccos(np.minimum(h / r_s, 1.0)) - target)
        return orientation * value

    g_low = decreasing(low, radius_s, radius_t, delta)
    g_high = decreasing(high, radius_s, radius_t, delta)
    valid &= (g_low >= -1e-11) & (g_high <= 1e-11)
    h = np.full(delta.shape, np.nan)
    index = np.flatnonzero(valid)
    if index.size == 0:
        return valid, h
    lo, hi = low[index], high[index]
    gl, gh = g_low[index], g_high[index]
    r_s, r_t, target = radius_s[index], radius_t[index], delta[index]
    denominator = gl - gh
    with np.errstate(divide="ignore", invalid="ignore"):
        guess = np.where(denominator > 0.0, lo + (hi - lo) * gl / denominator, 0.5 * (lo + hi))
    guess = np.where(gl <= 0.0, lo, np.where(gh >= 0.0, hi, guess))
    active = (gl > 0.0) & (gh < 0.0)
    x = guess
    for _ in range(NEWTON_ITERATIONS):
        where = np.flatnonzero(active)
        if where.size == 0:
            break
        xa = x[where]
        g = decreasing(xa, r_s[where], r_t[where], target[where])
        done = np.abs(g) < 1e-14
        positive = g > 0.0
        lo[where] = np.where(positive, xa, lo[where])
        hi[where] = np.where(positive, hi[where], xa)
        slope = orientation * (-sign * k.tan / xa
                               - 1.0 / np.sqrt(np.maximum(r_s[where] ** 2 - xa * xa, 1e-300)))
        step = xa - g / slope
        inside = (step > lo[where]) & (step < hi[where])
        step = np.where(inside, step, 0.5 * (lo[where] + hi[where]))
        done |= np.abs(step - xa) <= 1e-15 * xa
        x[where] = np.where(done & (np.abs(g) < 1e-14), xa, step)
        active[where[done]] = False
    h[index] = x
    return valid, h


@dataclass(frozen=True)
class _Problem:
    """Polar data of every start point in the frame of the landmark (flat arrays)."""

    shape: tuple
    qx: np.ndarray
    qy: np.ndarray
    px: float
    py: float
    a: np.ndarray  # rho_Q
    b: float  # rho_P
    scale: float
    psi_q: np.ndarray
    sigma: np.ndarray
    delta: np.ndarray
    dx: np.ndarray
    dy: np.ndarray
    distance: np.ndarray
    foot: np.ndarray
    facing: np.ndarray
    forward_heading: np.ndarray
    backward_heading: np.ndarray


def _problem(starts, goal, landmark) -> _Problem:
    """Validate the inputs and express every start in the landmark's polar frame."""
    starts = np.asarray(starts, dtype=float)
    if starts.shape[-1] != 2:
        raise ValueError(f"starts must have shape (..., 2), got {starts.shape}")
    gx, gy = as_point(goal, "goal")
    lx, ly = as_point(landmark, "landmark")
    qx = starts[..., 0].ravel() - lx
    qy = starts[..., 1].ravel() - ly
    px, py = gx - lx, gy - ly
    a = np.hypot(qx, qy)
    b = math.hypot(px, py)
    scale = max(b, abs(lx), abs(ly), 1.0)
    if b <= 1e-12 * scale:
        raise ValueError("goal coincides with the landmark: the bearing is undefined there")
    psi_q = np.arctan2(qy, qx)
    psi_p = math.atan2(py, px)
    swept = wrap_angles(psi_q - psi_p)
    dx, dy = px - qx, py - qy
    distance = np.hypot(dx, dy)
    with np.errstate(divide="ignore", invalid="ignore"):
        foot = -(qx * dx + qy * dy) / (distance * distance)
    forward_heading = np.arctan2(dy, dx)
    return _Problem(
        shape=starts.shape[:-1], qx=qx, qy=qy, px=px, py=py, a=a, b=b, scale=scale, psi_q=psi_q,
        sigma=np.where(swept <= 0.0, 1, -1).astype(np.int8), delta=np.abs(swept), dx=dx, dy=dy,
        distance=distance, foot=foot, facing=wrap_angles(psi_q + np.pi), forward_heading=forward_heading,
        backward_heading=wrap_angles(forward_heading + np.pi),
    )


def _wide_fov_feedback(problem: _Problem):
    """``phi >= pi/2``: the straight segment (forward, then backward past the foot), or S(O)S behind."""
    p = problem
    omega = np.zeros(p.a.size)
    region = np.full(p.a.size, REGION_S, dtype=np.int8)
    length = p.distance.copy()
    forward = p.foot > 1e-12
    theta = np.where(forward, p.forward_heading, p.backward_heading)
    v = np.where(forward, 1.0, -1.0)
    behind = (p.delta >= math.pi - 1e-12) & (p.foot > 1e-12) & (p.foot < 1.0 - 1e-12)
    region[behind] = REGION_BEHIND
    theta[behind] = p.facing[behind]
    v[behind] = 1.0
    length[behind] = (p.a + p.b)[behind]
    return length, region, theta, v, omega


#: Region of each candidate row of :func:`_candidates`.
_REGION_OF_ROW = (REGION_S, REGION_TT, REGION_STTS, REGION_ST, REGION_STTS_ROT, REGION_TTS, REGION_TS,
                  REGION_BEHIND)


def _candidates(problem: _Problem, k: Constants):
    """Length (inf where inadmissible) and height h of the 8 candidate words at every start.

    Rows: 0 direct line, 1 T*T, 2 S T*T S, 3 S T, 4 S T*T, 5 T*T S, 6 T S,
    7 behind the landmark. Also returns the mask of forward direct lines.
    """
    p = problem
    a, b, delta, distance, count = p.a, p.b, p.delta, p.distance, p.a.size
    candidates = np.full((8, count), np.inf)
    heights = np.full((8, count), np.nan)
    # 0: direct line (forward into the wedge, backward out of the lens).
    with np.errstate(divide="ignore", invalid="ignore"):
        cos_at_goal = -(p.px * p.dx + p.py * p.dy) / (distance * b)
        cos_at_start = (p.qx * p.dx + p.qy * p.dy) / (distance * a)
    line_forward = (p.foot >= 1.0 - 1e-12) & (cos_at_goal >= k.cos - 1e-12)
    line_backward = (p.foot <= 1e-12) & (cos_at_start >= k.cos - 1e-12)
    direct = line_forward | line_backward
    candidates[0, direct] = distance[direct] * (1.0 - 1e-12)
    reachable = delta < k.psi_max
    # 1: T*T, closed form.
    cusp = np.sqrt(a * b) * np.exp(-0.5 * delta * k.cot)
    ok = (reachable & (cusp <= np.minimum(a, b) * (1 + TOLERANCE))
          & (np.maximum(a, b) * k.sin * k.sin <= cusp * (1 + TOLERANCE)))
    candidates[1, ok] = ((a + b - 2.0 * cusp) / k.cos)[ok]
    heights[1] = cusp / k.sin
    # 2: S T*T S, closed form.
    angle = delta + math.pi - k.psi_max
    chord = np.sqrt(np.maximum(a * a + b * b - 2.0 * a * b * np.cos(angle), 0.0))
    with np.errstate(divide="ignore", invalid="ignore"):
        h = a * b * np.sin(angle) / chord
        split = np.arccos(np.minimum(h / a, 1.0)) + np.arccos(np.minimum(h / b, 1.0))
    ok = (reachable & (angle > 0.0) & (angle < math.pi) & (chord > 0.0)
          & (h <= np.minimum(a, b) * k.sin * (1 + TOLERANCE)) & (np.abs(split - angle) < 1e-9))
    candidates[2, ok] = chord[ok]
    heights[2] = h
    # 3..6: S T, S T*T, T*T S, T S (one monotone equation each).
    for row, (radius_s, radius_t, sign) in zip(
        (3, 4, 5, 6), ((a, b, -1.0), (a, b, 1.0), (b, a, 1.0), (b, a, -1.0)), strict=True
    ):
        radius_s_array = np.broadcast_to(radius_s, (count,)).astype(float)
        radius_t_array = np.broadcast_to(radius_t, (count,)).astype(float)
        ok, h = _mixed_roots(k, radius_s_array, radius_t_array, sign, delta)
        ok &= reachable
        line = np.sqrt(np.maximum(radius_s_array**2 - h * h, 0.0))
        value = line + sign * (radius_t_array - h * k.sin) / k.cos
        candidates[row, ok] = value[ok]
        heights[row] = h
    # 7: behind the landmark.
    candidates[7, ~reachable] = (a + b)[~reachable]
    return candidates, heights, line_forward


def _feedback_of_first_arm(problem: _Problem, k: Constants, best, h, line_forward):
    """``(theta*, v*, omega*)`` from the first arm of the best word (docs/synthesis.md, feedback table)."""
    p = problem
    phi, sigma, a, psi_q = k.phi, p.sigma, p.a, p.psi_q
    theta = np.where(line_forward, p.forward_heading, p.backward_heading)
    v = np.where(line_forward, 1.0, -1.0)
    first_line = (best == 2) | (best == 3) | (best == 4)
    with np.errstate(invalid="ignore"):
        gamma = np.arcsin(np.minimum(h / a, 1.0))
    theta = np.where(first_line, psi_q + np.pi - sigma * gamma, theta)
    first_spiral_in = (best == 1) | (best == 5)
    theta = np.where(first_spiral_in, psi_q + np.pi - sigma * phi, theta)
    first_spiral_out = best == 6
    theta = np.where(first_spiral_out, psi_q + np.pi + sigma * phi, theta)
    v = np.where(first_line | first_spiral_in, 1.0, np.where(first_spiral_out, -1.0, v))
    with np.errstate(divide="ignore"):
        spiral_rate = sigma * k.sin / a
    omega = np.where(first_spiral_in | first_spiral_out, spiral_rate, 0.0)
    behind = best == 7
    theta = np.where(behind, p.facing, theta)
    v = np.where(behind, 1.0, v)
    return theta, v, omega


def _narrow_fov_feedback(problem: _Problem, phi: float):
    """``phi < pi/2``: the shortest of the candidate words and the feedback of its first arm."""
    k = constants(phi)
    count = problem.a.size
    candidates, heights, line_forward = _candidates(problem, k)
    best = np.argmin(candidates, axis=0)
    length = candidates[best, np.arange(count)]
    length[best == 0] = problem.distance[best == 0]
    h = heights[best, np.arange(count)]
    region = np.array(_REGION_OF_ROW, dtype=np.int8)[best]
    theta, v, omega = _feedback_of_first_arm(problem, k, best, h, line_forward)
    return length, region, theta, v, omega


def synthesize(starts, goal, fov: FOV, landmark=(0.0, 0.0)) -> Synthesis:
    """Optimal feedback ``(theta*, v*, omega*)`` and length from many start points.

    The same synthesis as :func:`visiwalk.planner.optimal_path.optimal_path`,
    vectorised with numpy (no path objects): the heading field evaluates it on
    a whole grid.

    Args:
        starts: Array (..., 2) of start positions (x, y), in m.
        goal: Goal position (x, y) (a yaw is ignored), in m.
        fov: Field of view.
        landmark: Landmark position (x, y), in m.

    Returns:
        :class:`Synthesis` with arrays of shape ``starts.shape[:-1]``.

    Raises:
        ValueError: The goal is at the landmark.
    """
    p = _problem(starts, goal, landmark)
    if fov.half_angle >= math.pi / 2:
        length, region, theta, v, omega = _wide_fov_feedback(p)
    else:
        length, region, theta, v, omega = _narrow_fov_feedback(p, fov.half_angle)
    at_landmark = p.a <= 1e-12 * p.scale
    at_goal = p.distance <= 1e-12 * p.scale
    undefined = at_landmark | at_goal
    region = np.where(undefined, UNDEFINED_REGION, region).astype(np.int8)
    theta = np.where(at_goal, p.facing, np.where(at_landmark, 0.0, theta))
    v = np.where(undefined, 0.0, v)
    omega = np.where(undefined, 0.0, omega)
    length = np.where(at_goal, 0.0, np.where(at_landmark, p.b, length))
    shape = p.shape
    return Synthesis(
        length.reshape(shape), region.reshape(shape), wrap_angles(theta).reshape(shape),
        v.reshape(shape), omega.reshape(shape), p.sigma.reshape(shape),
    )
