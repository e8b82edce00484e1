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


#: Tolerance of :meth:`FOV.contains`, rad.
FOV_TOLERANCE = 1e-12


@dataclass(frozen=True)
class FOV:
    """Symmetric field of view of the camera (the one FOV type of the project).

    Attributes:
        half_angle: Half aperture ``phi``, in rad, ``0 < phi < pi``. The
            landmark is visible iff its bearing (:func:`bearing`) satisfies
            ``|alpha| <= phi``.

    """

    half_angle: float

    def __post_init__(self) -> None:
        half_angle = float(self.half_angle)
        if not 0.0 < half_angle < math.pi:
            raise ValueError(f"FOV half angle must be in (0, pi) rad, got {half_angle!r}")
        object.__setattr__(self, "half_angle", half_angle)

    @classmethod
    def symmetric(cls, half_angle: float) -> FOV:
        """FOV with limits ``[-half_angle, +half_angle]`` (radians)."""
        return cls(half_angle)

    @classmethod
    def from_limits(cls, lower: float, upper: float) -> FOV:
        """FOV from the sensor limits ``phi- <= alpha <= phi+`` of the paper's Eq. (1).

        Raises:
            ValueError: The limits are not symmetric (not supported yet).

        """
        if not math.isclose(-lower, upper, rel_tol=1e-12, abs_tol=1e-12):
            raise ValueError(
                f"asymmetric FOV [{lower}, {upper}] rad is not supported: limits must be -phi, +phi"
            )
        return cls(upper)

    @property
    def spiral_sweep(self) -> float:
        """``tau = -2 tan(phi) ln(sin(phi))``: polar angle swept by one spiral arm, in rad."""
        if self.half_angle >= math.pi / 2:
            return 0.0
        return -2.0 * math.tan(self.half_angle) * math.log(math.sin(self.half_angle))

    @property
    def max_sweep(self) -> float:
        """``Psi_max = 2 phi + 2 tau``: largest polar angle an optimal path sweeps, in rad."""
        if self.half_angle >= math.pi / 2:
            return math.pi
        return 2.0 * self.half_angle + 2.0 * self.spiral_sweep

    def contains(self, bearing: float) -> bool:
        """Whether a bearing (rad) is inside the FOV (:data:`FOV_TOLERANCE` rad tolerance)."""
        return abs(wrap_angle(bearing)) <= self.half_angle + FOV_TOLERANCE


@dataclass(frozen=True)
class Footstep:
    """One foot placement, world frame (the one footstep type of plan and walk).

    Attributes:
        index: Order of placement (0 and 1 are the initial feet).
        side: ``"left"`` or ``"right"``.
        pose: Sole centre and yaw (m, rad).
        t_start: Time the foot starts supporting (landing), s.
        t_end: Time it lifts off (or the end of the plan or walk), s.

    Raises:
        ValueError: ``side`` is neither ``"left"`` nor ``"right"``.

    """

    index: int
    side: str
    pose: Pose2D
    t_start: float
    t_end: float

    def __post_init__(self) -> None:
        if self.side not in ("left", "right"):
            raise ValueError(f"footstep side must be 'left' or 'right', got {self.side!r}")


def sole_corners(pose, foot_length: float, foot_width: float) -> np.ndarray:
    """World corners of sole rectangles: the one sole-rectangle formula of the project.

    Counter-clockwise from the front-left corner, for a sole centred at
    ``p = (x, y)`` with yaw ``theta``::

        corner = p + R(theta) (±foot_length / 2, ±foot_width / 2)

    Args:
        pose: A :class:`Pose2D`, or poses ``(3,)`` / ``(n, 3)`` rows ``[x, y, yaw]`` (m, rad).
        foot_length: Sole length along the yaw direction, m.
        foot_width: Sole width across it, m.

    Returns:
        ``(4, 2)`` corners for one pose, ``(n, 4, 2)`` for ``(n, 3)`` poses, in m.

    """
    if isinstance(pose, Pose2D):
        pose = pose.as_array()
    poses = np.asarray(pose, dtype=float)
    rows = np.atleast_2d(poses)
    half_length, half_width = foot_length / 2.0, foot_width / 2.0
    local = np.array([[half_length, half_width], [-half_length, half_width],
                      [-half_length, -half_width], [half_length, -half_width]])
    cosines, sines = np.cos(rows[:, 2]), np.sin(rows[:, 2])
    corners_x = rows[:, None, 0] + cosines[:, None] * local[:, 0] - sines[:, None] * local[:, 1]
    corners_y = rows[:, None, 1] + sines[:, None] * local[:, 0] + cosines[:, None] * local[:, 1]
    corners = np.stack([corners_x, corners_y], axis=-1)
    return corners[0] if poses.ndim == 1 else corners
