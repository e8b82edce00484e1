"""Independent numerical oracle for FOV-constrained shortest paths.

Dijkstra on a lattice in log-polar coordinates ``(r, psi) = (ln rho, psi)``
about the landmark. There the metric is conformal, ``ds = e^r sqrt(dr^2 +
dpsi^2)``, and the FOV constraint ``|alpha| <= phi`` becomes the fixed cone
``|dpsi/dr| <= tan(phi)`` (forward motion when r decreases, backward when it
increases; rotations in place are free). Lattice steps are ``dr`` in r and
``tan(phi) dr / q`` in psi, so the moves ``(1, +-q)`` are exactly the
FOV-border spirals. Every edge ``(m, n)`` (``|n| <= q m``) is a straight
log-polar segment of slope ``k = n tan(phi) / (q m)``, i.e. a logarithmic spiral at constant bearing
``|alpha| = atan(k) <= phi``, of exact length ``sqrt(1 + k^2) |e^{r_2} -
e^{r_1}|``. Any lattice path is therefore an admissible path and its length
an upper bound of the true optimum, converging from above as the lattice
refines. This module shares no code with ``visiwalk.planner``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra


@dataclass(frozen=True)
class LatticeDistances:
    """Lattice shortest distances to the goal.

    Attributes:
        log_radii: Lattice r values (ln of the distance to the landmark).
        polar_angles: Lattice psi values, in rad (absolute, not wrapped).
        distances: Array [i_r, j_psi] of shortest lattice path lengths, in m.
    """

    log_radii: np.ndarray
    polar_angles: np.ndarray
    distances: np.ndarray

    def points(self) -> np.ndarray:
        """World positions (landmark at the origin), array [i_r, j_psi, 2]."""
        rho = np.exp(self.log_radii)[:, None]
        return np.stack(
            [rho * np.cos(self.polar_angles)[None, :], rho * np.sin(self.polar_angles)[None, :]],
            axis=-1,
        )


def _moves(max_step: int, subdivision: int) -> list[tuple[int, int]]:
    moves = [(1, 0)]
    for m in range(1, max_step + 1):
        for n in range(1, subdivision * m + 1):
            if math.gcd(m, n) == 1:
                moves.append((m, n))
                moves.append((m, -n))
    return moves


def lattice_distances(
    goal_radius: float,
    goal_angle: float,
    half_angle: float,
    step: float,
    radius_range: tuple[float, float],
    angle_range: tuple[float, float],
    max_step: int = 6,
    subdivision: int = 1,
) -> LatticeDistances:
    """Shortest admissible lattice paths from every node to the goal node.

    Args:
        goal_radius: Distance from the landmark to the goal, in m (a node).
        goal_angle: Polar angle of the goal, in rad (a node).
        half_angle: FOV half angle phi, in rad, 0 < phi < pi/2.
        step: Lattice step dr in log-radius (psi step is tan(phi) dr).
        radius_range: (rho_min, rho_max) covered by the lattice, in m.
        angle_range: (psi_min, psi_max) relative to ``goal_angle``, in rad.
        max_step: Largest |m| of the moves (m, n); more moves, finer directions.
        subdivision: q, psi step ``tan(phi) dr / q``; moves ``|n| <= q m`` (the
            border spirals are the moves ``(1, +-q)``). Finer directions for wide FOVs.

    Returns:
        :class:`LatticeDistances`.
    """
    angle_step = math.tan(half_angle) * step / subdivision
    r_goal = math.log(goal_radius)
    i_low = math.floor((math.log(radius_range[0]) - r_goal) / step)
    i_high = math.ceil((math.log(radius_range[1]) - r_goal) / step)
    j_low = math.floor(angle_range[0] / angle_step)
    j_high = math.ceil(angle_range[1] / angle_step)
    log_radii = r_goal + step * np.arange(i_low, i_high + 1)
    polar_angles = goal_angle + angle_step * np.arange(j_low, j_high + 1)
    count_r, count_psi = log_radii.size, polar_angles.size
    rho = np.exp(log_radii)
    index = np.arange(count_r * count_psi).reshape(count_r, count_psi)
    sources, targets, weights = [], [], []
    for m, n in _moves(max_step, subdivision):
        slope_factor = math.sqrt(1.0 + (n * math.tan(half_angle) / (subdivision * m)) ** 2)
        rows = slice(0, count_r - m)
        if n >= 0:
            columns_from, columns_to = slice(0, count_psi - n), slice(n, count_psi)
        else:
            columns_from, columns_to = slice(-n, count_psi), slice(0, count_psi + n)
        source = index[rows, columns_from]
        target = index[m:, columns_to]
        weight = slope_factor * (rho[m:] - rho[:-m])
        sources.append(source.ravel())
        targets.append(target.ravel())
        weights.append(np.broadcast_to(weight[:, None], source.shape).ravel())
    graph = coo_matrix(
        (np.concatenate(weights), (np.concatenate(sources), np.concatenate(targets))),
        shape=(index.size, index.size),
    ).tocsr()
    goal_index = index[-i_low, -j_low]
    distances = dijkstra(graph, directed=False, indices=goal_index)
    return LatticeDistances(log_radii, polar_angles, distances.reshape(count_r, count_psi))
