"""The optimal-path problem in its canonical frame, shared by the scalar and vectorised solvers.

Notation of ``docs/synthesis.md``: the landmark is at the origin O, the goal
at ``P = (rho_P, 0)`` and the start at ``Q = rho_Q (cos delta, -sin delta)``,
``0 <= delta <= pi`` the polar angle the path sweeps (counter-clockwise,
``sigma = +1``; the other side is mirrored). Optimal paths are sub-arcs of the
canonical curve ``line - spiral - rotation - spiral - line`` whose spirals keep
the landmark on the FOV border; :func:`solve_canonical` picks the shortest
admissible sub-arc for one ``(rho_Q, rho_P, delta)``, :func:`mixed_root`
solves the one monotone equation of each mixed line/spiral word.

Used by :mod:`visiwalk.planner.optimal_path` (one path, with its primitives),
:mod:`visiwalk.planner.synthesis` (the feedback on a grid) and
:mod:`visiwalk.planner.partition` (the partition's geometry).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from visiwalk.maps.types import Pose2D

#: Words of optimal paths; the index is the region code used by the field.
WORDS: tuple[str, ...] = ("S", "S T", "S T*T", "S T*T S", "T*T", "T*T S", "T S", "T", "S(O)S")
#: Region code of points where the synthesis is undefined (landmark, goal).
UNDEFINED_REGION = -1

#: Region codes: the index in :data:`WORDS` of each optimal word.
(REGION_S, REGION_ST, REGION_STTS_ROT, REGION_STTS, REGION_TT, REGION_TTS, REGION_TS, REGION_T,
 REGION_BEHIND) = range(9)
#: Arms of the canonical curve: incoming line, incoming spiral, outgoing spiral, outgoing line.
ARM_S_IN, ARM_T_IN, ARM_T_OUT, ARM_S_OUT = range(4)
#: Relative tolerance of the admissibility tests.
TOLERANCE = 1e-12
#: Newton iterations of the mixed-word equations (they converge in far fewer).
NEWTON_ITERATIONS = 60


@dataclass(frozen=True)
class Constants:
    """Trigonometric constants of one half-angle ``phi``.

    ``tau`` is the polar angle one spiral arm sweeps, ``psi_max = 2 phi + 2 tau``
    the largest one an optimal path sweeps, ``offset = tau - pi/2 + phi``.
    """

    phi: float
    sin: float
    cos: float
    tan: float
    cot: float
    tau: float
    psi_max: float
    offset: float  # tau - pi/2 + phi


_CONSTANTS_CACHE: dict[float, Constants] = {}


def constants(phi: float) -> Constants:
    """The :class:`Constants` of ``phi`` (rad, ``0 < phi < pi/2``), cached."""
    cached = _CONSTANTS_CACHE.get(phi)
    if cached is None:
        sin, cos, tan = math.sin(phi), math.cos(phi), math.tan(phi)
        tau = -2.0 * tan * math.log(sin)
        cached = Constants(phi, sin, cos, tan, 1.0 / tan, tau, 2 * phi + 2 * tau,
                            tau - math.pi / 2 + phi)
        if len(_CONSTANTS_CACHE) > 64:
            _CONSTANTS_CACHE.clear()
        _CONSTANTS_CACHE[phi] = cached
    return cached


def mixed_root(k: Constants, radius_s: float, radius_t: float, sign: float, delta: float):
    """Solve ``offset + sign tan(phi) ln(R_T/(h sin phi)) + acos(h/R_S) = delta`` for h.

    ``R_S`` is the radius of the path end on a line arm, ``R_T`` the one on a
    spiral arm; ``sign = -1`` is the increasing equation (``S T`` / ``T S``),
    ``+1`` the decreasing one (``S T*T`` / ``T*T S``). Returns h or None.
    """
    low = radius_t * k.sin
    high = min(radius_s * k.sin, radius_t / k.sin)
    if low > high * (1.0 + TOLERANCE):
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
    for _ in range(NEWTON_ITERATIONS):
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


def solve_canonical(k: Constants, a: float, b: float, delta: float):
    """Best sub-arc of the canonical curve: ``(length, arm_q, arm_p, h)`` or None."""
    best = None
    # T*T: closed form.
    cusp = math.sqrt(a * b) * math.exp(-0.5 * delta * k.cot)
    if cusp <= min(a, b) * (1 + TOLERANCE) and max(a, b) * k.sin * k.sin <= cusp * (1 + TOLERANCE):
        best = ((a + b - 2.0 * cusp) / k.cos, ARM_T_IN, ARM_T_OUT, cusp / k.sin)
    # S T*T S: closed form (law of cosines on the unfolded lines).
    angle = delta + math.pi - k.psi_max
    if 0.0 < angle < math.pi:
        length = math.sqrt(max(a * a + b * b - 2.0 * a * b * math.cos(angle), 0.0))
        if length > 0.0:
            h = a * b * math.sin(angle) / length
            if h <= min(a, b) * k.sin * (1 + TOLERANCE):
                split = math.acos(min(h / a, 1.0)) + math.acos(min(h / b, 1.0))
                if abs(split - angle) < 1e-9 and (best is None or length < best[0]):
                    best = (length, ARM_S_IN, ARM_S_OUT, h)
    # Mixed line/spiral words: one monotone equation each.
    for radius_s, radius_t, sign, arm_q, arm_p in (
        (a, b, -1.0, ARM_S_IN, ARM_T_IN),
        (a, b, 1.0, ARM_S_IN, ARM_T_OUT),
        (b, a, 1.0, ARM_T_IN, ARM_S_OUT),
        (b, a, -1.0, ARM_T_OUT, ARM_S_OUT),
    ):
        h = mixed_root(k, radius_s, radius_t, sign, delta)
        if h is None:
            continue
        line = math.sqrt(max(radius_s * radius_s - h * h, 0.0))
        length = line + sign * (radius_t - h * k.sin) / k.cos
        if best is None or length < best[0]:
            best = (length, arm_q, arm_p, h)
    return best


def as_point(value, name: str) -> tuple[float, float]:
    """``(x, y)`` of a :class:`Pose2D`, ``(x, y)`` or ``(x, y, yaw)``.

    Raises:
        ValueError: Another length or a non-finite number (the message names ``name``).
    """
    if isinstance(value, Pose2D):
        return (value.x, value.y)
    values = tuple(float(item) for item in value)
    if len(values) not in (2, 3):
        raise ValueError(f"{name} must be (x, y) or (x, y, yaw), got {len(values)} numbers")
    if not all(math.isfinite(item) for item in values):
        raise ValueError(f"{name} must be finite, got {values}")
    return values[0], values[1]
