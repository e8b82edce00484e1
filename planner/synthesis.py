"""Shortest paths of a differential-drive robot that keeps a landmark in view.

The synthesis of Bhattacharya, Murrieta-Cid and Hutchinson (T-RO 2007) used
by Garcia et al. (Humanoids 2013, Sec. III-A), written down in
``shared/docs/synthesis.md``. Model: unicycle ``x' = v cos(theta)``,
``y' = v sin(theta)``, ``theta' = omega``, ``|v| <= 1`` (forward and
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
from dataclasses import dataclass, field

import numpy as np

from visiwalk.maps.types import FOV, Pose2D, wrap_angle, wrap_angles
from visiwalk.planner.primitives import Line, Primitive, Rotation, Spiral

#: Words of optimal paths; the index is the region code used by the field.
WORDS: tuple[str, ...] = ("S", "S T", "S T*T", "S T*T S", "T*T", "T*T S", "T S", "T", "S(O)S")
#: Region code of points where the synthesis is undefined (landmark, goal).
UNDEFINED_REGION = -1

_S, _ST, _STTS_ROT, _STTS, _TT, _TTS, _TS, _T, _BEHIND = range(9)
_S_IN, _T_IN, _T_OUT, _S_OUT = range(4)
_TOLERANCE = 1e-12
_NEWTON_ITERATIONS = 60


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


# ----------------------------------------------------------------------------
# Scalar solver in the canonical frame: landmark at O, goal P = (b, 0), start
# Q = a (cos delta, -sin delta), 0 <= delta <= pi, path sweeping
# counter-clockwise (sigma = +1).
# ----------------------------------------------------------------------------


@dataclass(frozen=True)
class _Constants:
    phi: float
    sin: float
    cos: float
    tan: float
    cot: float
    tau: float
    psi_max: float
    offset: float  # tau - pi/2 + phi


_CONSTANTS_CACHE: dict[float, _Constants] = {}


def _constants(phi: float) -> _Constants:
    cached = _CONSTANTS_CACHE.get(phi)
    if cached is None:
        sin, cos, tan = math.sin(phi), math.cos(phi), math.tan(phi)
        tau = -2.0 * tan * math.log(sin)
        cached = _Constants(phi, sin, cos, tan, 1.0 / tan, tau, 2 * phi + 2 * tau,
                            tau - math.pi / 2 + phi)
        if len(_CONSTANTS_CACHE) > 64:
            _CONSTANTS_CACHE.clear()
        _CONSTANTS_CACHE[phi] = cached
    return cached


def _mixed_root(k: _Constants, radius_s: float, radius_t: float, sign: float, delta: float):
    """Solve ``offset + sign tan(phi) ln(R_T/(h sin phi)) + acos(h/R_S) = delta`` for h.

    ``R_S`` is the radius of the path end on a line arm, ``R_T`` the one on a
    spiral arm; ``sign = -1`` is the increasing equation (``S T`` / ``T S``),
    ``+1`` the decreasing one (``S T*T`` / ``T*T S``). Returns h or None.
    """
    low = radius_t * k.sin
    high = min(radius_s * k.sin, radius_t / k.sin)
    if low > high * (1.0 + _TOLERANCE):
        return None
    high = max(high, low)

    def residual(h: float) -> float:
        ratio = min(h / radius_s, 1.0)
        return k.offset + sign * k.tan * math.log(radius_t / (h * k.sin)) + math.acos(ratio) - delta

    f_low, f_high = residual(low), residual(high)
    # Monotone: increasing if sign < 0, decreasing if sign > 0.
    if sign < 0.0:
        f_low, f_high = -f_low, -f_high  # make it decreasing
    if f_low < -1e-11 or f_high > 1e-11:
        return None
    if f_low <= 0.0:
        return low
    if f_high >= 0.0:
        return high
    # Regula falsi start, then safeguarded Newton on the decreasing g.
    h = low + (high - low) * f_low / (f_low - f_high)
    for _ in range(_NEWTON_ITERATIONS):
        value = residual(h)
        g = -value if sign < 0.0 else value
        if abs(g) < 1e-14:
            break
        if g > 0.0:
            low = h
        else:
            high = h
        slope = -sign * k.tan / h - 1.0 / math.sqrt(max(radius_s * radius_s - h * h, 1e-300))
        if sign < 0.0:
            slope = -slope
        candidate = h - g / slope
        if not low < candidate < high:
            candidate = 0.5 * (low + high)
        if abs(candidate - h) <= 1e-15 * h:
            h = candidate
            break
        h = candidate
    return h


def _solve_canonical(k: _Constants, a: float, b: float, delta: float):
    """Best sub-arc of the canonical curve: ``(length, arm_q, arm_p, h)`` or None."""
    best = None
    # T*T: closed form.
    cusp = math.sqrt(a * b) * math.exp(-0.5 * delta * k.cot)
    if cusp <= min(a, b) * (1 + _TOLERANCE) and max(a, b) * k.sin * k.sin <= cusp * (1 + _TOLERANCE):
        best = ((a + b - 2.0 * cusp) / k.cos, _T_IN, _T_OUT, cusp / k.sin)
    # S T*T S: closed form (law of cosines on the unfolded lines).
    angle = delta + math.pi - k.psi_max
    if 0.0 < angle < math.pi:
        length = math.sqrt(max(a * a + b * b - 2.0 * a * b * math.cos(angle), 0.0))
        if length > 0.0:
            h = a * b * math.sin(angle) / length
            if h <= min(a, b) * k.sin * (1 + _TOLERANCE):
                split = math.acos(min(h / a, 1.0)) + math.acos(min(h / b, 1.0))
                if abs(split - angle) < 1e-9 and (best is None or length < best[0]):
                    best = (length, _S_IN, _S_OUT, h)
    # Mixed line/spiral words: one monotone equation each.
    for radius_s, radius_t, sign, arm_q, arm_p in (
        (a, b, -1.0, _S_IN, _T_IN),
        (a, b, 1.0, _S_IN, _T_OUT),
        (b, a, 1.0, _T_IN, _S_OUT),
        (b, a, -1.0, _T_OUT, _S_OUT),
    ):
        h = _mixed_root(k, radius_s, radius_t, sign, delta)
        if h is None:
            continue
        line = math.sqrt(max(radius_s * radius_s - h * h, 0.0))
        length = line + sign * (radius_t - h * k.sin) / k.cos
        if best is None or length < best[0]:
            best = (length, arm_q, arm_p, h)
    return best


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


def _as_point(value, name: str) -> tuple[float, float]:
    if isinstance(value, Pose2D):
        return (value.x, value.y)
    values = tuple(float(item) for item in value)
    if len(values) not in (2, 3):
        raise ValueError(f"{name} must be (x, y) or (x, y, yaw), got {len(values)} numbers")
    if not all(math.isfinite(item) for item in values):
        raise ValueError(f"{name} must be finite, got {values}")
    return values[0], values[1]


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
    qx, qy = _as_point(start, "start")
    gx, gy = _as_point(goal, "goal")
    lx, ly = _as_point(landmark, "landmark")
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
    k = _constants(phi)
    best = None
    if delta < k.psi_max:
        best = _solve_canonical(k, a, b, delta)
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


def _build_canonical_path(common, k: _Constants, sigma: int, psi_p: float, a: float, b: float,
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
        if arm == _S_IN:
            points.append(world(junction_radius, -k.tau))
            radii.append(junction_radius)
        elif arm == _T_IN:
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
        if arm == _T_OUT and index > 0:
            # Rotation at the cusp from bearing +phi to -phi (canonical).
            if segments:
                arrival = wrap_angle(angle0 + math.pi - sigma * phi)
                segments.append(Rotation(Pose2D(x0, y0, arrival), sigma * 2.0 * phi))
        if arm in (_S_IN, _S_OUT):
            extent = abs(math.sqrt(max(rho0 * rho0 - h * h, 0.0))
                         - math.sqrt(max(rho1 * rho1 - h * h, 0.0)))
            direction = 1 if arm == _S_IN else -1
            ratio = min(h / rho0, 1.0)
            alpha = sigma * direction * math.asin(ratio)
        else:
            extent = abs(rho0 - rho1) / k.cos
            direction = 1 if arm == _T_IN else -1
            alpha = sigma * direction * phi
        heading = wrap_angle(angle0 + math.pi - alpha)
        if extent <= scale:
            continue
        pose = Pose2D(x0, y0, heading)
        if arm in (_S_IN, _S_OUT):
            segments.append(Line(pose, extent, direction, (x1, y1)))
        else:
            segments.append(Spiral(pose, extent, direction, alpha, landmark_xy, (x1, y1)))
    while segments and isinstance(segments[-1], Rotation):
        segments.pop()
    total = sum(segment.length for segment in segments)
    return OptimalPath(_word(segments), tuple(segments), total, start_xy, goal_xy, landmark_xy,
                       fov, sigma, cusp_radius, _initial_control(segments[0]))


def _arm_angle(k: _Constants, arm: int, rho: float, h: float) -> float:
    """Polar angle on arm ``arm`` at radius ``rho``, relative to the cusp (table of synthesis.md)."""
    if arm in (_T_IN, _T_OUT):
        value = k.tan * math.log(rho / (h * k.sin))
        return -value if arm == _T_IN else value
    value = k.tau + math.acos(min(h / rho, 1.0)) - (math.pi / 2 - k.phi)
    return -value if arm == _S_IN else value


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


def _mixed_roots(k: _Constants, radius_s, radius_t, sign: float, delta):
    """Vectorised :func:`_mixed_root`: returns (valid mask, h)."""
    low = radius_t * k.sin
    high = np.minimum(radius_s * k.sin, radius_t / k.sin)
    valid = low <= high * (1.0 + _TOLERANCE)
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
    for _ in range(_NEWTON_ITERATIONS):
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


def synthesize(starts, goal, fov: FOV, landmark=(0.0, 0.0)) -> Synthesis:
    """Optimal feedback ``(theta*, v*, omega*)`` and length from many start points.

    The same synthesis as :func:`optimal_path`, vectorised with numpy (no
    path objects): the heading field evaluates it on a whole grid.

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
    starts = np.asarray(starts, dtype=float)
    if starts.shape[-1] != 2:
        raise ValueError(f"starts must have shape (..., 2), got {starts.shape}")
    shape = starts.shape[:-1]
    gx, gy = _as_point(goal, "goal")
    lx, ly = _as_point(landmark, "landmark")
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
    sigma = np.where(swept <= 0.0, 1, -1).astype(np.int8)
    delta = np.abs(swept)
    dx, dy = px - qx, py - qy
    distance = np.hypot(dx, dy)
    phi = fov.half_angle
    count = a.size
    with np.errstate(divide="ignore", invalid="ignore"):
        foot = -(qx * dx + qy * dy) / (distance * distance)
    at_landmark = a <= 1e-12 * scale
    at_goal = distance <= 1e-12 * scale
    facing = wrap_angles(psi_q + np.pi)
    omega = np.zeros(count)
    region = np.full(count, _S, dtype=np.int8)
    forward_heading = np.arctan2(dy, dx)
    backward_heading = wrap_angles(forward_heading + np.pi)

    if phi >= math.pi / 2:
        length = distance.copy()
        forward = foot > 1e-12
        theta = np.where(forward, forward_heading, backward_heading)
        v = np.where(forward, 1.0, -1.0)
        behind = (delta >= math.pi - 1e-12) & (foot > 1e-12) & (foot < 1.0 - 1e-12)
        region[behind] = _BEHIND
        theta[behind] = facing[behind]
        v[behind] = 1.0
        length[behind] = (a + b)[behind]
    else:
        k = _constants(phi)
        candidates = np.full((8, count), np.inf)
        heights = np.full((8, count), np.nan)
        # 0: direct line (forward into the wedge, backward out of the lens).
        with np.errstate(divide="ignore", invalid="ignore"):
            cos_at_goal = -(px * dx + py * dy) / (distance * b)
            cos_at_start = (qx * dx + qy * dy) / (distance * a)
        line_forward = (foot >= 1.0 - 1e-12) & (cos_at_goal >= k.cos - 1e-12)
        line_backward = (foot <= 1e-12) & (cos_at_start >= k.cos - 1e-12)
        direct = line_forward | line_backward
        candidates[0, direct] = distance[direct] * (1.0 - 1e-12)
        reachable = delta < k.psi_max
        # 1: T*T, closed form.
        cusp = np.sqrt(a * b) * np.exp(-0.5 * delta * k.cot)
        ok = (reachable & (cusp <= np.minimum(a, b) * (1 + _TOLERANCE))
              & (np.maximum(a, b) * k.sin * k.sin <= cusp * (1 + _TOLERANCE)))
        candidates[1, ok] = ((a + b - 2.0 * cusp) / k.cos)[ok]
        heights[1] = cusp / k.sin
        # 2: S T*T S, closed form.
        angle = delta + math.pi - k.psi_max
        chord = np.sqrt(np.maximum(a * a + b * b - 2.0 * a * b * np.cos(angle), 0.0))
        with np.errstate(divide="ignore", invalid="ignore"):
            h = a * b * np.sin(angle) / chord
            split = np.arccos(np.minimum(h / a, 1.0)) + np.arccos(np.minimum(h / b, 1.0))
        ok = (reachable & (angle > 0.0) & (angle < math.pi) & (chord > 0.0)
              & (h <= np.minimum(a, b) * k.sin * (1 + _TOLERANCE)) & (np.abs(split - angle) < 1e-9))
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
        best = np.argmin(candidates, axis=0)
        length = candidates[best, np.arange(count)]
        length[best == 0] = distance[best == 0]
        h = heights[best, np.arange(count)]
        region_of_row = np.array([_S, _TT, _STTS, _ST, _STTS_ROT, _TTS, _TS, _BEHIND], dtype=np.int8)
        region = region_of_row[best]
        # First arm -> feedback (table "Optimal feedback at a point" of synthesis.md).
        theta = np.where(line_forward, forward_heading, backward_heading)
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
        theta = np.where(behind, facing, theta)
        v = np.where(behind, 1.0, v)

    undefined = at_landmark | at_goal
    region = np.where(undefined, UNDEFINED_REGION, region).astype(np.int8)
    theta = np.where(at_goal, facing, np.where(at_landmark, 0.0, theta))
    v = np.where(undefined, 0.0, v)
    omega = np.where(undefined, 0.0, omega)
    length = np.where(at_goal, 0.0, np.where(at_landmark, b, length))
    return Synthesis(
        length.reshape(shape), region.reshape(shape), wrap_angles(theta).reshape(shape),
        v.reshape(shape), omega.reshape(shape), sigma.reshape(shape),
    )


# ----------------------------------------------------------------------------
# Geometry of the partition: special points and locus of in-place rotations.
# ----------------------------------------------------------------------------


def _to_world(goal, landmark, side: int, radius, angle) -> np.ndarray:
    """Canonical polar (radius, angle) on side ``sigma`` -> world points (n, 2)."""
    gx, gy = _as_point(goal, "goal")
    lx, ly = _as_point(landmark, "landmark")
    psi_p = math.atan2(gy - ly, gx - lx)
    world_angle = psi_p + side * np.asarray(angle, dtype=float)
    radius = np.asarray(radius, dtype=float)
    return np.stack([lx + radius * np.cos(world_angle), ly + radius * np.sin(world_angle)], axis=-1)


def special_points(goal, fov: FOV, landmark=(0.0, 0.0)) -> dict[str, np.ndarray]:
    """Corners of the partition of synthesis.md, on both sides of the line landmark-goal.

    ``C*`` (where ``T*T``, ``T*T S`` and ``T S`` meet, end of the rotation
    arc), ``P2`` (``T*T``, ``T*T S``, ``S T*T``, ``S T*T S``) and ``P3``
    (``T*T``, ``S T``, ``S T*T``), in complex notation with the goal at
    ``rho_P`` on the real axis: ``C* = rho_P sin^2(phi) e^{-i tau}``,
    ``P2 = rho_P e^{-2 i tau}``, ``P3 = rho_P / sin^2(phi) e^{-i tau}``.

    Args:
        goal: Goal (x, y), in m.
        fov: Field of view with ``phi < pi/2``.
        landmark: Landmark (x, y), in m.

    Returns:
        ``{"C*": array (2, 2), "P2": ..., "P3": ...}``: row 0 is the side
        ``sigma = +1`` (start clockwise of the goal), row 1 ``sigma = -1``.

    """
    phi = fov.half_angle
    if phi >= math.pi / 2:
        raise ValueError("the partition has no special points for phi >= pi/2")
    k = _constants(phi)
    gx, gy = _as_point(goal, "goal")
    lx, ly = _as_point(landmark, "landmark")
    b = math.hypot(gx - lx, gy - ly)
    polar = {
        "C*": (b * k.sin**2, -k.tau),
        "P2": (b, -2.0 * k.tau),
        "P3": (b / k.sin**2, -k.tau),
    }
    return {
        name: np.stack([_to_world(goal, landmark, side, radius, angle) for side in (1, -1)])
        for name, (radius, angle) in polar.items()
    }


def rotation_locus(goal, fov: FOV, landmark=(0.0, 0.0), spacing: float = 0.01) -> tuple:
    """Locus of the in-place rotations of the optimal paths to ``goal`` (the "eye").

    Per side: the arc of the circle through the landmark O and ``C*`` (cusps
    of the ``T*T S`` paths, ``h s e^{i(beta - tau - phi)}`` with
    ``h = rho_P sin(beta)``, ``beta`` in [0, phi]), then the spiral
    ``rho = rho_P e^{psi cot(phi)}``, ``psi`` in [-tau, 0], from ``C*`` to the
    goal (cusps of the ``T*T`` paths). For ``phi >= pi/2`` the rotations (half
    turns at the perpendicular foot) lie on the circle of diameter O-goal.

    Args:
        goal: Goal (x, y), in m.
        fov: Field of view.
        landmark: Landmark (x, y), in m.
        spacing: Largest distance between consecutive points, in m.

    Returns:
        ``(side_plus, side_minus)``: arrays (n, 2) of world points from the
        landmark to the goal, for ``sigma = +1`` and ``sigma = -1``.

    """
    gx, gy = _as_point(goal, "goal")
    lx, ly = _as_point(landmark, "landmark")
    b = math.hypot(gx - lx, gy - ly)
    phi = fov.half_angle
    if phi >= math.pi / 2:
        count = max(8, math.ceil(0.5 * math.pi * b / spacing))
        beta = np.linspace(0.0, 0.5 * math.pi, count + 1)
        radius, angle = b * np.sin(beta), beta - 0.5 * math.pi
    else:
        k = _constants(phi)
        arc_count = max(8, math.ceil(b * k.sin * phi / spacing))
        spiral_count = max(8, math.ceil(b * k.cos / spacing))
        beta = np.linspace(0.0, phi, arc_count + 1)
        spiral_angle = np.linspace(-k.tau, 0.0, spiral_count + 1)[1:]
        radius = np.concatenate([b * k.sin * np.sin(beta), b * np.exp(spiral_angle * k.cot)])
        angle = np.concatenate([beta - k.tau - phi, spiral_angle])
    return tuple(_to_world(goal, landmark, side, radius, angle) for side in (1, -1))


__all__ = [
    "OptimalPath", "Synthesis", "UNDEFINED_REGION", "WORDS", "optimal_path",
    "rotation_locus", "special_points", "synthesize",
]
