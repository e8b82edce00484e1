"""One shortest FOV-constrained path of a differential-drive robot: :func:`optimal_path`.

The scalar solver of the synthesis (conventions in :mod:`visiwalk.planner.synthesis`,
derivation in ``docs/synthesis.md``): the straight segment when it is
admissible, else the best sub-arc of the canonical curve
(:func:`visiwalk.planner.canonical.solve_canonical`) mapped back to the world
as :mod:`visiwalk.planner.primitives` (lines, spirals, rotations in place).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from visiwalk.maps.types import FOV, Pose2D, wrap_angle
from visiwalk.planner.canonical import (
    ARM_S_IN,
    ARM_S_OUT,
    ARM_T_IN,
    ARM_T_OUT,
    Constants,
    as_point,
    constants,
    solve_canonical,
)
from visiwalk.planner.primitives import Line, Primitive, Rotation, Spiral


@dataclass(frozen=True)
class OptimalPath:
    """A shortest FOV-constrained path from ``start`` to ``goal``.

    Attributes:
        word: One of :data:`WORDS`.
        segments: Primitives in order (:class:`Line`, :class:`Spiral`,
            :class:`Rotation`); empty when start equals goal.
        length: Path length, in m (sum of the segment lengths).
        start: Start position (x, y) in the world frame, in m.
        goal: Goal position (x, y) in the world frame, in m.
        landmark: Landmark position (x, y), in m.
        fov: Field of view used.
        side: Turning direction ``sigma``: +1 if the path sweeps
            counter-clockwise about the landmark, -1 clockwise, 0 if it does
            not turn about it (start, goal and landmark aligned).
        cusp_radius: Distance to the landmark of the in-place rotation of the
            canonical curve ``h sin(phi)`` (``nan`` for words without ``T``).

    """

    word: str
    segments: tuple[Primitive, ...]
    length: float
    start: tuple[float, float]
    goal: tuple[float, float]
    landmark: tuple[float, float]
    fov: FOV
    side: int = 0
    cusp_radius: float = math.nan
    _initial: tuple[float, float, float] = field(default=(0.0, 0.0, 0.0), repr=False)

    @property
    def initial_control(self) -> tuple[float, float, float]:
        """Optimal feedback at the start ``(theta_star, v_star, omega_star)``.

        ``theta_star`` is the body heading (rad, wrapped) to start moving
        with, ``v_star`` is +1 (forward) or -1 (backward), so the velocity
        direction is ``v_star * (cos theta_star, sin theta_star)``, and
        ``omega_star`` is the yaw rate per metre (rad/m, ``+-sin(phi)/rho`` on
        spirals, 0 on lines). At the goal it is ``(facing the landmark, 0, 0)``.
        """
        return self._initial

    @property
    def start_heading(self) -> float:
        """Body heading when leaving the start, in rad."""
        return self._initial[0]

    @property
    def goal_heading(self) -> float:
        """Body heading when arriving at the goal, in rad (wrapped)."""
        if not self.segments:
            return self._initial[0]
        return self.segments[-1].end.yaw

    def sample(self, step: float, angle_step: float = math.radians(5.0)) -> np.ndarray:
        """Sample the path exactly.

        Args:
            step: Largest distance between consecutive rows, in m.
            angle_step: Largest heading change between rows during rotations
                in place, in rad.

        Returns:
            Array (n, 3) of rows ``[x, y, theta]`` (world frame, theta the
            body heading, continuous along the path). The first row is the
            start and the last row the goal, exactly; consecutive rows of a
            rotation share their position. Except at the landmark itself
            (``"S(O)S"`` only), every row keeps ``|bearing| <= phi``.

        """
        if not step > 0.0:
            raise ValueError(f"sampling step must be positive, got {step}")
        if not self.segments:
            heading = self._initial[0]
            return np.array([[*self.start, heading], [*self.goal, heading]])
        pieces = []
        for index, segment in enumerate(self.segments):
            if isinstance(segment, Rotation):
                rows = segment.sample(step, angle_step)
            else:
                rows = segment.sample(step)
            pieces.append(rows if index == 0 else rows[1:])
        rows = np.concatenate(pieces)
        rows[:, 2] = np.unwrap(rows[:, 2])
        rows[0, :2] = self.start
        rows[-1, :2] = self.goal
        return rows


def _direct_line(start, goal, landmark, phi: float):
    """Admissible straight segment start -> goal: ``(direction, heading)`` or None."""
    dx, dy = goal[0] - start[0], goal[1] - start[1]
    qx, qy = start[0] - landmark[0], start[1] - landmark[1]
    px, py = goal[0] - landmark[0], goal[1] - landmark[1]
    squared = dx * dx + dy * dy
    foot = -(qx * dx + qy * dy) / squared
    if foot >= 1.0 - 1e-12:
        # Approaching the landmark: forward, bearing largest at the goal.
        cos_bearing = -(px * dx + py * dy) / (math.sqrt(squared) * math.hypot(px, py))
        if cos_bearing >= math.cos(phi) - 1e-12:
            return 1, math.atan2(dy, dx)
    elif foot <= 1e-12:
        # Moving away: backward, bearing largest at the start.
        cos_bearing = (qx * dx + qy * dy) / (math.sqrt(squared) * math.hypot(qx, qy))
        if cos_bearing >= math.cos(phi) - 1e-12:
            return -1, math.atan2(-dy, -dx)
    return None


def _word(segments) -> str:
    word = ""
    for segment in segments:
        if segment.kind == "*":
            word += "*"
        else:
            if word and not word.endswith("*"):
                word += " "
            word += segment.kind
    return word


def _initial_control(segment) -> tuple[float, float, float]:
    if isinstance(segment, Spiral):
        return (segment.start.yaw, float(segment.direction), segment.curvature)
    return (segment.start.yaw, float(segment.direction), 0.0)


def optimal_path(start, goal, fov: FOV, landmark=(0.0, 0.0)) -> OptimalPath:
    """Shortest path from ``start`` to ``goal`` keeping ``landmark`` within ``fov``.

    Args:
        start: Start position (x, y) in m (a yaw, if given, is ignored: turning
            in place is free).
        goal: Goal position (x, y) in m, or (x, y, yaw) / :class:`Pose2D`
            whose yaw is ignored (see the module docstring).
        fov: Field of view (:class:`FOV`).
        landmark: Landmark position (x, y), in m.

    Returns:
        The :class:`OptimalPath`.

    Raises:
        ValueError: The start or the goal is at the landmark, or inputs are
            not finite.

    """
    qx, qy = as_point(start, "start")
    gx, gy = as_point(goal, "goal")
    lx, ly = as_point(landmark, "landmark")
    start_xy, goal_xy, landmark_xy = (qx, qy), (gx, gy), (lx, ly)
    a = math.hypot(qx - lx, qy - ly)
    b = math.hypot(gx - lx, gy - ly)
    scale = max(a, b, abs(lx), abs(ly), 1.0)
    if b <= 1e-12 * scale:
        raise ValueError("goal coincides with the landmark: the bearing is undefined there")
    if a <= 1e-12 * scale:
        raise ValueError("start coincides with the landmark: the bearing is undefined there")
    psi_q = math.atan2(qy - ly, qx - lx)
    psi_p = math.atan2(gy - ly, gx - lx)
    common = (start_xy, goal_xy, landmark_xy, fov)
    # Same threshold as the arcs dropped in _build_canonical_path: closer than
    # that, every arc would vanish and the path is the empty one.
    if math.hypot(gx - qx, gy - qy) <= 1e-10 * (1.0 + a + b):
        return OptimalPath("S", (), 0.0, *common, 0, math.nan, (wrap_angle(psi_p + math.pi), 0.0, 0.0))
    phi = fov.half_angle
    swept = wrap_angle(psi_q - psi_p)
    sigma, delta = (1, -swept) if swept <= 0.0 else (-1, swept)

    if phi >= math.pi / 2:
        return _wide_fov_path(common, psi_q, psi_p, a, b, delta)

    direct = _direct_line(start_xy, goal_xy, landmark_xy, phi)
    k = constants(phi)
    best = None
    if delta < k.psi_max:
        best = solve_canonical(k, a, b, delta)
    if direct is not None:
        length = math.hypot(gx - qx, gy - qy)
        if best is None or length <= best[0] * (1 + 1e-12):
            line = Line(Pose2D(qx, qy, direct[1]), length, direct[0], goal_xy)
            side = 0 if delta <= 1e-12 else sigma
            return OptimalPath("S", (line,), length, *common, side, math.nan,
                               _initial_control(line))
    if best is None:
        return _behind_path(common, psi_q, psi_p, a, b)
    return _build_canonical_path(common, k, sigma, psi_p, a, b, best)


def _build_canonical_path(common, k: Constants, sigma: int, psi_p: float, a: float, b: float,
                          best) -> OptimalPath:
    """Segments of the sub-arc ``best = (length, arm_q, arm_p, h)`` in the world frame."""
    start_xy, goal_xy, landmark_xy, fov = common
    length, arm_q, arm_p, h = best
    lx, ly = landmark_xy
    phi = k.phi
    junction_radius = h / k.sin
    cusp_radius = h * k.sin
    # Polar angle of the cusp in the canonical frame (the goal is at angle 0).
    cusp_angle = -_arm_angle(k, arm_p, b, h)
    scale = 1e-10 * (1.0 + a + b)

    def world(radius: float, relative: float) -> tuple[float, float, float]:
        angle = psi_p + sigma * (cusp_angle + relative)
        return lx + radius * math.cos(angle), ly + radius * math.sin(angle), angle

    # Waypoints: (x, y, polar angle) in the world frame, and the arms between them.
    points = [(start_xy[0], start_xy[1], math.atan2(start_xy[1] - ly, start_xy[0] - lx))]
    radii = [a]
    arms = []
    arm = arm_q
    while True:
        arms.append(arm)
        if arm == arm_p:
            break
        if arm == ARM_S_IN:
            points.append(world(junction_radius, -k.tau))
            radii.append(junction_radius)
        elif arm == ARM_T_IN:
            points.append(world(cusp_radius, 0.0))
            radii.append(cusp_radius)
        else:
            points.append(world(junction_radius, k.tau))
            radii.append(junction_radius)
        arm += 1
    points.append((goal_xy[0], goal_xy[1], math.atan2(goal_xy[1] - ly, goal_xy[0] - lx)))
    radii.append(b)

    segments: list[Primitive] = []
    for index, arm in enumerate(arms):
        x0, y0, angle0 = points[index]
        x1, y1, _ = points[index + 1]
        rho0, rho1 = radii[index], radii[index + 1]
        if arm == ARM_T_OUT and index > 0:
            # Rotation at the cusp from bearing +phi to -phi (canonical).
            if segments:
                arrival = wrap_angle(angle0 + math.pi - sigma * phi)
                segments.append(Rotation(Pose2D(x0, y0, arrival), sigma * 2.0 * phi))
        if arm in (ARM_S_IN, ARM_S_OUT):
            extent = abs(math.sqrt(max(rho0 * rho0 - h * h, 0.0))
                         - math.sqrt(max(rho1 * rho1 - h * h, 0.0)))
            direction = 1 if arm == ARM_S_IN else -1
            ratio = min(h / rho0, 1.0)
            alpha = sigma * direction * math.asin(ratio)
        else:
            extent = abs(rho0 - rho1) / k.cos
            direction = 1 if arm == ARM_T_IN else -1
            alpha = sigma * direction * phi
        heading = wrap_angle(angle0 + math.pi - alpha)
        if extent <= scale:
            continue
        pose = Pose2D(x0, y0, heading)
        if arm in (ARM_S_IN, ARM_S_OUT):
            segments.append(Line(pose, extent, direction, (x1, y1)))
        else:
            segments.append(Spiral(pose, extent, direction, alpha, landmark_xy, (x1, y1)))
    while segments and isinstance(segments[-1], Rotation):
        segments.pop()
    total = sum(segment.length for segment in segments)
    return OptimalPath(_word(segments), tuple(segments), total, start_xy, goal_xy, landmark_xy,
                       fov, sigma, cusp_radius, _initial_control(segments[0]))


def _arm_angle(k: Constants, arm: int, rho: float, h: float) -> float:
    """Polar angle on arm ``arm`` at radius ``rho``, relative to the cusp (table of synthesis.md)."""
    if arm in (ARM_T_IN, ARM_T_OUT):
        value = k.tan * math.log(rho / (h * k.sin))
        return -value if arm == ARM_T_IN else value
    value = k.tau + math.acos(min(h / rho, 1.0)) - (math.pi / 2 - k.phi)
    return -value if arm == ARM_S_IN else value


def _behind_path(common, psi_q: float, psi_p: float, a: float, b: float) -> OptimalPath:
    """The ``S(O)S`` limit: straight into the landmark, turn, straight out backward."""
    start_xy, goal_xy, landmark_xy, fov = common
    heading_in = wrap_angle(psi_q + math.pi)
    heading_out = wrap_angle(psi_p + math.pi)
    inbound = Line(Pose2D(*start_xy, heading_in), a, 1, landmark_xy)
    turn = Rotation(Pose2D(*landmark_xy, heading_in), wrap_angle(heading_out - heading_in))
    outbound = Line(Pose2D(*landmark_xy, heading_out), b, -1, goal_xy)
    return OptimalPath("S(O)S", (inbound, turn, outbound), a + b, *common, 0, 0.0,
                       (heading_in, 1.0, 0.0))


def _wide_fov_path(common, psi_q: float, psi_p: float, a: float, b: float,
                   delta: float) -> OptimalPath:
    """``phi >= pi/2``: the straight segment, with a half turn at the perpendicular foot."""
    start_xy, goal_xy, landmark_xy, _ = common
    lx, ly = landmark_xy
    dx, dy = goal_xy[0] - start_xy[0], goal_xy[1] - start_xy[1]
    length = math.hypot(dx, dy)
    foot = -((start_xy[0] - lx) * dx + (start_xy[1] - ly) * dy) / (length * length)
    forward = math.atan2(dy, dx)
    if foot >= 1.0 - 1e-12:
        line = Line(Pose2D(*start_xy, forward), length, 1, goal_xy)
        return OptimalPath("S", (line,), length, *common, 0, math.nan, (forward, 1.0, 0.0))
    if foot <= 1e-12:
        backward = wrap_angle(forward + math.pi)
        line = Line(Pose2D(*start_xy, backward), length, -1, goal_xy)
        return OptimalPath("S", (line,), length, *common, 0, math.nan, (backward, -1.0, 0.0))
    if delta >= math.pi - 1e-12:
        return _behind_path(common, psi_q, psi_p, a, b)
    foot_xy = (start_xy[0] + foot * dx, start_xy[1] + foot * dy)
    # Bearing at the foot with the forward heading is +-pi/2; turn through "facing".
    cross = dx * (ly - start_xy[1]) - dy * (lx - start_xy[0])
    turn = math.pi if cross > 0.0 else -math.pi
    inbound = Line(Pose2D(*start_xy, forward), foot * length, 1, foot_xy)
    rotation = Rotation(Pose2D(*foot_xy, forward), turn)
    outbound = Line(Pose2D(*foot_xy, forward + turn), (1.0 - foot) * length, -1, goal_xy)
    side = 1 if cross > 0.0 else -1
    return OptimalPath("S", (inbound, rotation, outbound), length, *common, side, math.nan,
                       (forward, 1.0, 0.0))


# ----------------------------------------------------------------------------
# Vectorised synthesis over many start points (same maths, numpy arrays).
# ----------------------------------------------------------------------------

