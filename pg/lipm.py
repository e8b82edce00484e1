r"""Cart-table (linear inverted pendulum) model with piecewise-constant CoM jerk.

One horizontal axis at a time, state ``ĉ = (c, ċ, c̈)`` (m, m/s, m/s²), input
the CoM jerk ``c⃛`` (m/s³), constant over each sampling period ``T``:

.. math::

    ĉ_{k+1} = A ĉ_k + B c⃛_k, \qquad
    A = \begin{bmatrix} 1 & T & T^2/2 \\ 0 & 1 & T \\ 0 & 0 & 1 \end{bmatrix}, \qquad
    B = \begin{bmatrix} T^3/6 \\ T^2/2 \\ T \end{bmatrix}

and the centre of pressure (CoP) of a CoM at constant height ``h`` is
``z = c − (h/g) c̈``. Stacking ``N`` steps gives the prediction matrices of
Herdt et al. (2010), e.g. ``C_{k+1..k+N} = Pps ĉ_k + Ppu C⃛_k``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def transition_matrices(sampling_period: float) -> tuple[np.ndarray, np.ndarray]:
    """Return the one-step state matrix ``A`` (3x3) and input vector ``B`` (3,).

    Args:
        sampling_period: ``T`` in s.
    """
    period = float(sampling_period)
    state = np.array([[1.0, period, period**2 / 2.0], [0.0, 1.0, period], [0.0, 0.0, 1.0]])
    control = np.array([period**3 / 6.0, period**2 / 2.0, period])
    return state, control


@dataclass(frozen=True)
class PredictionMatrices:
    """Stacked predictions over a horizon ``i = 1..N`` for one axis.

    Every ``P*s`` is ``N x 3`` (maps the state ``ĉ_k``), every ``P*u`` is
    ``N x N`` lower triangular (maps the jerks ``c⃛_k..c⃛_{k+N-1}``):

    - position: ``Pps(i) = [1, iT, i²T²/2]``, ``Ppu(i, j) = (1 + 3d + 3d²) T³/6``
    - velocity: ``Pvs(i) = [0, 1, iT]``, ``Pvu(i, j) = (1 + 2d) T²/2``
    - acceleration: ``Pas(i) = [0, 0, 1]``, ``Pau(i, j) = T``
    - CoP: ``Pzs(i) = [1, iT, i²T²/2 − h/g]``, ``Pzu(i, j) = Ppu(i, j) − T h/g``

    with ``d = i − j ≥ 0`` (zero above the diagonal, 1-based indices).

    Attributes:
        sampling_period: ``T`` in s.
        horizon: ``N`` samples.
        com_height: ``h`` in m.
        gravity: ``g`` in m/s².
    """

    sampling_period: float
    horizon: int
    com_height: float
    gravity: float
    Pps: np.ndarray
    Ppu: np.ndarray
    Pvs: np.ndarray
    Pvu: np.ndarray
    Pas: np.ndarray
    Pau: np.ndarray
    Pzs: np.ndarray
    Pzu: np.ndarray

    @classmethod
    def build(
        cls, sampling_period: float, horizon: int, com_height: float, gravity: float = 9.81
    ) -> PredictionMatrices:
        """Compute the matrices in closed form.

        Args:
            sampling_period: ``T`` in s.
            horizon: ``N`` (number of predicted samples).
            com_height: ``h`` in m.
            gravity: ``g`` in m/s².
        """
        period = float(sampling_period)
        count = int(horizon)
        if count < 1 or period <= 0.0:
            raise ValueError("horizon must be >= 1 and sampling_period > 0")
        ratio = float(com_height) / float(gravity)
        rows = np.arange(1, count + 1, dtype=float)
        lag = rows[:, None] - rows[None, :]
        lower = lag >= 0.0
        Pps = np.stack([np.ones(count), rows * period, (rows * period) ** 2 / 2.0], axis=1)
        Pvs = np.stack([np.zeros(count), np.ones(count), rows * period], axis=1)
        Pas = np.tile([0.0, 0.0, 1.0], (count, 1))
        Pzs = Pps - ratio * Pas
        Ppu = np.where(lower, (1.0 + 3.0 * lag + 3.0 * lag**2) * period**3 / 6.0, 0.0)
        Pvu = np.where(lower, (1.0 + 2.0 * lag) * period**2 / 2.0, 0.0)
        Pau = np.where(lower, period, 0.0)
        Pzu = Ppu - ratio * Pau
        return cls(period, count, float(com_height), float(gravity),
                   Pps, Ppu, Pvs, Pvu, Pas, Pau, Pzs, Pzu)


def integrate(state: np.ndarray, jerk: float, duration: float) -> np.ndarray:
    """Integrate one axis exactly under a constant jerk.

    Args:
        state: ``(c, ċ, c̈)`` in m, m/s, m/s².
        jerk: ``c⃛`` in m/s³.
        duration: Time in s (may be an array of times, shape (n,)).

    Returns:
        The state after ``duration``: shape (3,) or (n, 3).
    """
    position, velocity, acceleration = np.asarray(state, dtype=float)
    time = np.asarray(duration, dtype=float)
    result = np.stack([
        position + velocity * time + acceleration * time**2 / 2.0 + jerk * time**3 / 6.0,
        velocity + acceleration * time + jerk * time**2 / 2.0,
        acceleration + jerk * time,
    ], axis=-1)
    return result


def center_of_pressure(position: np.ndarray, acceleration: np.ndarray,
                       com_height: float, gravity: float) -> np.ndarray:
    """Cart-table CoP ``z = c − (h/g) c̈`` (m), elementwise."""
    return np.asarray(position) - (com_height / gravity) * np.asarray(acceleration)
