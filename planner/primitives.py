"""Motion primitives of a differential-drive robot that keeps a landmark in view.

Three primitives make up every FOV-constrained shortest path (Bhattacharya,
Murrieta-Cid, Hutchinson 2007; see ``docs/synthesis.md``):

* :class:`Line` -- a straight segment travelled forward (``direction=+1``) or
  backward (``direction=-1``) at constant heading.
* :class:`Spiral` -- a logarithmic spiral around the landmark along which the
  bearing of the landmark stays constant (``alpha = +-phi`` on the FOV border).
* :class:`Rotation` -- an in-place rotation (zero length).

Conventions (world frame, SI units):

* A pose is ``(x, y, theta)`` where ``theta`` is the **body heading** (the
  direction the camera looks). Backward motion moves along
  ``-(cos theta, sin theta)``; the velocity direction is always
  ``direction * (cos theta, sin theta)``.
* The bearing of the landmark ``L`` is
  ``alpha = wrap(atan2(L_y - y, L_x - x) - theta)`` (counter-clockwise positive).

Every primitive has ``length`` (m), ``start`` and ``end`` (:class:`Pose2D`),
``at(s)`` returning exact poses at arclengths ``s`` and ``sample(step)``
returning rows ``[x, y, theta]`` that start exactly at ``start`` and end
exactly at ``end``. Headings in samples are continuous (not wrapped), so that
consecutive rows can be differenced; wrap them with
:func:`visiwalk.maps.types.wrap_angles` if needed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from visiwalk.maps.types import Pose2D


def _arclengths(length: float, step: float) -> np.ndarray:
    """Evenly spaced arclengths from 0 to ``length`` with spacing at most ``step``."""
    if not step > 0.0:
        raise ValueError(f"sampling step must be positive, got {step}")
    count = max(1, math.ceil(length / step - 1e-12))
    return np.linspace(0.0, length, count + 1)


@dataclass(frozen=True)
class Line:
    """Straight segment at constant heading.

    Attributes:
        start: Start pose; ``start.yaw`` is the body heading, in rad.
        length: Travelled distance, in m (>= 0).
        direction: +1 forward (along the heading), -1 backward.
        end_xy: Exact end position (x, y), in m, when known (it is the next
            primitive's start); computed from ``start`` otherwise.

    """

    start: Pose2D
    length: float
    direction: int
    end_xy: tuple[float, float] | None = None

    kind = "S"

    @property
    def velocity_heading(self) -> float:
        """Direction of the velocity vector, in rad (heading + pi when backward)."""
        return self.start.yaw if self.direction > 0 else self.start.yaw + math.pi

    @property
    def end(self) -> Pose2D:
        """End pose (same heading as the start)."""
        if self.end_xy is not None:
            return Pose2D(self.end_xy[0], self.end_xy[1], self.start.yaw)
        distance = self.direction * self.length
        return Pose2D(
            self.start.x + distance * math.cos(self.start.yaw),
            self.start.y + distance * math.sin(self.start.yaw),
            self.start.yaw,
        )

    @property
    def curvature(self) -> float:
        """Yaw rate per metre travelled, ``omega / |v|`` (zero), in rad/m."""
        return 0.0

    def at(self, arclength: np.ndarray) -> np.ndarray:
        """Poses at arclengths ``s`` in [0, length].

        Args:
            arclength: Array of distances travelled from the start, in m.

        Returns:
            Array (n, 3) of ``[x, y, theta]``.

        """
        s = np.atleast_1d(np.asarray(arclength, dtype=float))
        cos_h, sin_h = math.cos(self.start.yaw), math.sin(self.start.yaw)
        rows = np.empty((s.size, 3))
        rows[:, 0] = self.start.x + self.direction * s * cos_h
        rows[:, 1] = self.start.y + self.direction * s * sin_h
        rows[:, 2] = self.start.yaw
        return rows

    def sample(self, step: float) -> np.ndarray:
        """Rows ``[x, y, theta]`` every ``step`` metres at most, both ends included."""
        rows = self.at(_arclengths(self.length, step))
        end = self.end
        rows[-1, :2] = (end.x, end.y)
        return rows


@dataclass(frozen=True)
class Spiral:
    r"""Logarithmic spiral around a landmark at constant bearing ``alpha``.

    With ``rho`` the distance to the landmark and ``psi`` the polar angle of
    the robot about it, at unit speed ``|v| = 1``:

    .. math::

        \dot\rho = -v \cos\alpha, \quad
        \dot\psi = v \sin\alpha / \rho, \quad
        \theta = \psi + \pi - \alpha, \quad
        \omega = v \sin\alpha / \rho,

    so ``rho(s) = rho_0 - v s cos(alpha)`` and
    ``psi(s) = psi_0 - tan(alpha) ln(rho(s) / rho_0)``. A forward spiral
    (``v = +1``) approaches the landmark, a backward one moves away.

    Attributes:
        start: Start pose; its heading must satisfy ``theta = psi + pi - alpha``.
        length: Travelled distance, in m (>= 0).
        direction: +1 forward, -1 backward.
        alpha: Constant bearing of the landmark, in rad, ``|alpha| < pi/2``.
        landmark: Landmark position (x, y), in m.
        end_xy: Exact end position when known (see :class:`Line`).

    """

    start: Pose2D
    length: float
    direction: int
    alpha: float
    landmark: tuple[float, float]
    end_xy: tuple[float, float] | None = None

    kind = "T"

    @property
    def start_radius(self) -> float:
        """Distance from the start to the landmark, in m."""
        return math.hypot(self.start.x - self.landmark[0], self.start.y - self.landmark[1])

    @property
    def start_polar_angle(self) -> float:
        """Polar angle of the start about the landmark, in rad."""
        return math.atan2(self.start.y - self.landmark[1], self.start.x - self.landmark[0])

    @property
    def end(self) -> Pose2D:
        """End pose (heading keeps the landmark at bearing ``alpha``)."""
        row = self.at(np.array([self.length]))[0]
        if self.end_xy is not None:
            row[0], row[1] = self.end_xy
        return Pose2D(row[0], row[1], row[2])

    @property
    def curvature(self) -> float:
        """Yaw rate per metre at the start, ``omega / |v| = v sin(alpha) / rho``, in rad/m."""
        return self.direction * math.sin(self.alpha) / self.start_radius

    def at(self, arclength: np.ndarray) -> np.ndarray:
        """Exact poses at arclengths ``s`` in [0, length] (see the class docstring).

        Args:
            arclength: Array of distances travelled from the start, in m.

        Returns:
            Array (n, 3) of ``[x, y, theta]``; theta continuous from ``start.yaw``.

        """
        s = np.atleast_1d(np.asarray(arclength, dtype=float))
        rho0 = self.start_radius
        psi0 = self.start_polar_angle
        rho = rho0 - self.direction * math.cos(self.alpha) * s
        rho = np.maximum(rho, 0.0)
        with np.errstate(divide="ignore"):
            psi = psi0 - math.tan(self.alpha) * np.log(rho / rho0)
        rows = np.empty((s.size, 3))
        rows[:, 0] = self.landmark[0] + rho * np.cos(psi)
        rows[:, 1] = self.landmark[1] + rho * np.sin(psi)
        heading0 = psi0 + math.pi - self.alpha
        offset = self.start.yaw - heading0
        offset -= 2.0 * math.pi * round(offset / (2.0 * math.pi))
        rows[:, 2] = psi + math.pi - self.alpha + offset
        return rows

    def sample(self, step: float) -> np.ndarray:
        """Rows ``[x, y, theta]`` every ``step`` metres at most, both ends included."""
        rows = self.at(_arclengths(self.length, step))
        if self.end_xy is not None:
            rows[-1, :2] = self.end_xy
        return rows


@dataclass(frozen=True)
class Rotation:
    """In-place rotation by ``angle`` (zero length).

    Attributes:
        start: Pose before turning.
        angle: Signed heading change, in rad (counter-clockwise positive).

    """

    start: Pose2D
    angle: float

    kind = "*"
    length = 0.0
    direction = 0

    @property
    def end(self) -> Pose2D:
        """Pose after turning."""
        return Pose2D(self.start.x, self.start.y, self.start.yaw + self.angle)

    @property
    def curvature(self) -> float:
        """Not defined for a rotation in place: ``inf`` with the sign of the turn."""
        return math.copysign(math.inf, self.angle)

    def sample(self, step: float, angle_step: float = math.radians(5.0)) -> np.ndarray:
        """Rows ``[x, y, theta]`` at the same point, heading every ``angle_step`` at most.

        Args:
            step: Ignored (a rotation has no length); kept for a uniform interface.
            angle_step: Largest heading increment between rows, in rad.

        """
        del step
        count = max(1, math.ceil(abs(self.angle) / angle_step - 1e-12))
        rows = np.empty((count + 1, 3))
        rows[:, 0] = self.start.x
        rows[:, 1] = self.start.y
        rows[:, 2] = self.start.yaw + np.linspace(0.0, self.angle, count + 1)
        return rows


Primitive = Line | Spiral | Rotation
