"""Value types shared by every stage of the pipeline (SI units, world frame)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


def wrap_angle(angle: float) -> float:
    """Wrap an angle to [-pi, pi).

    Args:
        angle: Angle in radians.

    Returns:
        The same direction, in [-pi, pi).

    """
    wrapped = (angle + math.pi) % (2.0 * math.pi) - math.pi
    return wrapped if wrapped < math.pi else -math.pi


def wrap_angles(angles: np.ndarray) -> np.ndarray:
    """Vectorised :func:`wrap_angle` (radians in, radians in [-pi, pi) out)."""
    return (np.asarray(angles, dtype=float) + np.pi) % (2.0 * np.pi) - np.pi


@dataclass(frozen=True)
class Pose2D:
    """A planar pose in the world frame.

    Attributes:
        x: Position along the world x axis, in m.
        y: Position along the world y axis, in m.
        yaw: Heading, in rad, wrapped to [-pi, pi) at construction.

    """

    x: float
    y: float
    yaw: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "x", float(self.x))
        object.__setattr__(self, "y", float(self.y))
        object.__setattr__(self, "yaw", wrap_angle(float(self.yaw)))

    @property
    def xy(self) -> tuple[float, float]:
        """Position (x, y) in m."""
        return (self.x, self.y)

    def as_array(self) -> np.ndarray:
        """Return ``[x, y, yaw]`` as a float array."""
        return np.array([self.x, self.y, self.yaw])

    @classmethod
    def from_sequence(cls, values) -> Pose2D:
        """Build from ``[x, y]`` or ``[x, y, yaw]``."""
        values = list(values)
        if len(values) not in (2, 3):
            raise ValueError(f"a pose has 2 or 3 numbers, got {len(values)}")
        return cls(*values)
