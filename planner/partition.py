"""Geometry of the partition of the synthesis: special points and the locus of in-place rotations.

Closed forms of ``docs/synthesis.md`` in the canonical frame (landmark O, goal
on the positive real axis), mapped to the world on both sides of the line
landmark-goal. The heading field (:mod:`visiwalk.planner.field`) measures its
lateral band from the exact distance to the locus, :func:`locus_distance`.
"""

from __future__ import annotations

import math

import numpy as np

from visiwalk.maps.types import FOV, Pose2D
from visiwalk.planner.canonical import as_point, constants

#: Cap on the monotone Newton steps of the spiral distance (about 10 are used).
LOCUS_NEWTON_ITERATIONS = 60


def _to_world(goal, landmark, side: int, radius, angle) -> np.ndarray:
    """Canonical polar (radius, angle) on side ``sigma`` -> world points (n, 2)."""
    gx, gy = as_point(goal, "goal")
    lx, ly = as_point(landmark, "landmark")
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
    k = constants(phi)
    gx, gy = as_point(goal, "goal")
    lx, ly = as_point(landmark, "landmark")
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
    gx, gy = as_point(goal, "goal")
    lx, ly = as_point(landmark, "landmark")
    b = math.hypot(gx - lx, gy - ly)
    phi = fov.half_angle
    if phi >= math.pi / 2:
        count = max(8, math.ceil(0.5 * math.pi * b / spacing))
        beta = np.linspace(0.0, 0.5 * math.pi, count + 1)
        radius, angle = b * np.sin(beta), beta - 0.5 * math.pi
    else:
        k = constants(phi)
        arc_count = max(8, math.ceil(b * k.sin * phi / spacing))
        spiral_count = max(8, math.ceil(b * k.cos / spacing))
        beta = np.linspace(0.0, phi, arc_count + 1)
        # The spiral's arc length grows linearly with its radius (ds = drho / cos(phi)), so equal
        # radius steps are equal arc-length steps b cos(phi) / spiral_count <= spacing.
        spiral_angle = k.tan * np.log(np.linspace(k.sin**2, 1.0, spiral_count + 1)[1:])
        radius = np.concatenate([b * k.sin * np.sin(beta), b * np.exp(spiral_angle * k.cot)])
        angle = np.concatenate([beta - k.tau - phi, spiral_angle])
    return tuple(_to_world(goal, landmark, side, radius, angle) for side in (1, -1))


def locus_distance(x: np.ndarray, y: np.ndarray, goal: Pose2D, fov: FOV, landmark) -> np.ndarray:
    """Exact distance of points to the locus of in-place rotations, in m (linear time).

    The locus (:func:`visiwalk.planner.partition.rotation_locus`) is symmetric
    about the line landmark-goal, so every point is folded onto the side
    ``sigma = +1`` first. There each side is a circle arc (closed form) and,
    for ``phi < pi/2``, a logarithmic spiral, whose one possible interior
    nearest point is the root of a concave function found by monotone Newton
    steps. Derivation: ``docs/locus-distance.md``.

    Args:
        x: Point x coordinates (any shape), in m.
        y: Point y coordinates (same shape), in m.
        goal: Goal pose (its yaw is ignored).
        fov: Field of view.
        landmark: Landmark (x, y), in m.

    Returns:
        Distances, same shape as ``x``.
    """
    lx, ly = float(landmark[0]), float(landmark[1])
    gx, gy = goal.x - lx, goal.y - ly
    b = math.hypot(gx, gy)
    cos_p, sin_p = gx / b, gy / b
    dx, dy = np.asarray(x, dtype=float) - lx, np.asarray(y, dtype=float) - ly
    u = dx * cos_p + dy * sin_p
    w = -np.abs(dy * cos_p - dx * sin_p)
    del dx, dy
    phi = fov.half_angle
    if phi >= math.pi / 2:
        # Lower half of the circle of diameter landmark-goal: every folded point faces it.
        return np.abs(np.hypot(u - 0.5 * b, w) - 0.5 * b)
    sin_phi, cos_phi = math.sin(phi), math.cos(phi)
    cot = cos_phi / sin_phi
    tau = fov.spiral_sweep
    # Arc: centre R e^{i(pi/2 - tau - phi)}, radius R, angles [a0, a0 + 2 phi] about the centre.
    radius = 0.5 * b * sin_phi
    centre_angle = 0.5 * math.pi - tau - phi
    cu, cw = radius * math.cos(centre_angle), radius * math.sin(centre_angle)
    a0 = -0.5 * math.pi - tau - phi
    relative = np.remainder(np.arctan2(w - cw, u - cu) - a0, 2.0 * math.pi)
    cusp_u, cusp_w = b * sin_phi**2 * math.cos(tau), -b * sin_phi**2 * math.sin(tau)
    to_cusp = np.hypot(u - cusp_u, w - cusp_w)
    to_goal = np.hypot(u - b, w)
    distance = np.where(relative <= 2.0 * phi, np.abs(np.hypot(u - cu, w - cw) - radius),
                        np.minimum(np.hypot(u, w), to_cusp))
    del relative
    np.minimum(distance, to_cusp, out=distance)
    np.minimum(distance, to_goal, out=distance)
    del to_cusp, to_goal
    # Spiral b e^{(cot + i) s}, s in [-tau, 0]. With the point at r e^{i theta},
    # d/ds |point - spiral|^2 has the sign of -g(s), g = r cos(theta - s - phi) - b cos(phi) e^{cot s}:
    # g is concave where the cosine is positive (one interval J), so the nearest interior point is
    # the decreasing root of g in J, reached monotonically by Newton steps from J's right end.
    r = np.hypot(u, w)
    theta = np.arctan2(w, u)
    centre = theta - phi
    centre = centre + 2.0 * math.pi * np.rint((-0.5 * tau - centre) / (2.0 * math.pi))
    low = np.maximum(-tau, centre - 0.5 * math.pi)
    s = np.minimum(0.0, centre + 0.5 * math.pi)
    del centre
    scale = b * cos_phi
    index = np.flatnonzero(low < s)
    r, theta, low, s = r.ravel()[index], theta.ravel()[index], low.ravel()[index], s.ravel()[index]
    for _ in range(LOCUS_NEWTON_ITERATIONS):
        angle = theta - s - phi
        exponential = scale * np.exp(cot * s)
        g = r * np.cos(angle) - exponential
        slope = r * np.sin(angle) - cot * exponential
        # slope >= 0 or s < low: no root in J. g >= 0: converged (or, at the first step, the
        # spiral end s = 0 is nearest; adding it again is harmless).
        keep = (slope < 0.0) & (s >= low)
        step = np.where(keep & (g < 0.0), g / np.where(keep, slope, -1.0), 0.0)
        converged = keep & (np.abs(step) <= 1e-12 * (1.0 + np.abs(s)))
        finished = converged | ~keep
        if finished.any():
            done = index[converged]
            point = b * np.exp((cot + 1j) * s[converged])
            flat = distance.reshape(-1)
            flat[done] = np.minimum(flat[done], np.hypot(u.ravel()[done] - point.real,
                                                         w.ravel()[done] - point.imag))
            alive = ~finished
            index, r, theta, low, s, step = (
                index[alive], r[alive], theta[alive], low[alive], s[alive], step[alive])
        if index.size == 0:
            break
        s = s - step
    if index.size:
        point = b * np.exp((cot + 1j) * s)
        flat = distance.reshape(-1)
        flat[index] = np.minimum(flat[index], np.hypot(u.ravel()[index] - point.real,
                                                       w.ravel()[index] - point.imag))
    return distance
