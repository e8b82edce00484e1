"""Localisation noise on the pose estimate used by the references (paper Sec. V)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from visiwalk.maps.errors import InputError


@dataclass(frozen=True)
class LocalizationNoise:
    """Gaussian localisation error on the estimated CoM x, y and yaw.

    Attributes:
        sigma_xy: Standard deviation of x and y, in m (the paper uses 0.2).
        sigma_yaw: Standard deviation of the yaw, in rad (the paper uses 10°).
        seed: Seed of the random generator.
    """

    sigma_xy: float = 0.2
    sigma_yaw: float = math.radians(10.0)
    seed: int = 0

    def __post_init__(self) -> None:
        if not (self.sigma_xy >= 0.0 and self.sigma_yaw >= 0.0):
            raise InputError("localisation noise standard deviations must be >= 0")


class EstimateErrors:
    """Draws of the localisation error (estimated − true) ``(dx, dy, dyaw)``, one per sample.

    Args:
        noise: The noise model; None gives zero errors (perfect localisation).
    """

    def __init__(self, noise: LocalizationNoise | None):
        self.noise = noise
        self._rng = np.random.default_rng(noise.seed if noise is not None else 0)

    def draw(self) -> np.ndarray:
        """The next error, in m, m, rad."""
        if self.noise is None:
            return np.zeros(3)
        rng, noise = self._rng, self.noise
        return np.array([rng.normal(0.0, noise.sigma_xy), rng.normal(0.0, noise.sigma_xy),
                         rng.normal(0.0, noise.sigma_yaw)])
