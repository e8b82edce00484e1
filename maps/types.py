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
    """Vectorised :func:`wrap_angle` (radians in, radians in [-pi, pi) out).

    ``(a + pi) mod 2 pi - pi`` can round up to exactly ``+pi`` for inputs just
    below ``-pi`` (and other near-odd multiples of pi); those are mapped to
    ``-pi`` so every output lies in [-pi, pi). Non-finite inputs give NaN.
    """
    wrapped = (np.asarray(angles, dtype=float) + np.pi) % (2.0 * np.pi) - np.pi
    return wrapped - 2.0 * np.pi * (wrapped >= np.pi)


def bearing(points_xy, heading, landmark_xy) -> np.ndarray:
    """Bearing of a landmark seen from oriented points, in rad.

    The angle from the heading direction to the direction of the landmark,
    counter-clockwise positive:

        alpha = wrap(atan2(l_y - p_y, l_x - p_x) - theta),  alpha in [-pi, pi),

    with ``p`` the point, ``theta`` its heading and ``l`` the landmark,
    so ``alpha = 0`` when the heading points at the landmark and ``alpha > 0``
    when the landmark is to the left. Undefined (0 by ``atan2`` convention)
    at the landmark itself.

    Args:
        points_xy: Positions, array (..., 2), in m (world frame).
        heading: Headings, array broadcastable to (...), in rad.
        landmark_xy: Landmark position (x, y), in m, or one per point as an
            array broadcastable to (..., 2) (e.g. the active landmark of each
            sample of a walk).

    Returns:
        Array of bearings (the broadcast shape without the last axis), in
        rad, in [-pi, pi).

    """
    delta = np.asarray(landmark_xy, dtype=float) - np.asarray(points_xy, dtype=float)
    direction = np.arctan2(delta[..., 1], delta[..., 0])
    return wrap_angles(direction - np.asarray(heading, dtype=float))


@dataclass(frozen=True)
class Pose2D:
    """A planar pose in the world frame.

    Attributes:
        x: Position along the world x axis, in m.
        y: Position along the world y axis, in m.
        yaw: Heading, in rad, wrapped to [-pi, pi) at construction.

    Raises:
        ValueError: A coordinate is NaN or infinite.

    """

    x: float
    y: float
    yaw: float = 0.0

    def __post_init__(self) -> None:
        for name in ("x", "y", "yaw"):
            value = float(getattr(self, name))
            if not math.isfinite(value):
                raise ValueError(f"Pose2D.{name} must be a finite number, got {value}")
            object.__setattr__(self, name, value)
        object.__setattr__(self, "yaw", wrap_angle(self.yaw))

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
