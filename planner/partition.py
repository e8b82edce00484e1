"""Geometry of the partition of the synthesis: special points and the locus of in-place rotations.

Closed forms of ``docs/synthesis.md`` in the canonical frame (landmark O, goal
on the positive real axis), mapped to the world on both sides of the line
landmark-goal. The heading field (:mod:`visiwalk.planner.field`) measures its
lateral band from :func:`rotation_locus`.
"""

from __future__ import annotations

import math

import numpy as np

from visiwalk.maps.types import FOV
from visiwalk.planner.canonical import as_point, constants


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
        spiral_angle = np.linspace(-k.tau, 0.0, spiral_count + 1)[1:]
        radius = np.concatenate([b * k.sin * np.sin(beta), b * np.exp(spiral_angle * k.cot)])
        angle = np.concatenate([beta - k.tau - phi, spiral_angle])
    return tuple(_to_world(goal, landmark, side, radius, angle) for side in (1, -1))
