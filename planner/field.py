"""Precomputed heading field: the synthesis on a grid, with its derivatives.

Garcia et al. (Humanoids 2013, Sec. III-C) feed the walking MPC with the
optimal heading ``theta*(x, y)`` towards the sub-goal and its partial
derivatives at the grid node nearest to the current CoM position; Sec. IV
replaces the field by lateral motion in a band around the locus of in-place
rotations.

Grid layout: every grid array is indexed ``[iy, ix]`` (rows along y, columns
along x), with node coordinates ``x[ix]``, ``y[iy]`` (:attr:`HeadingField.x`,
:attr:`HeadingField.y`, in m, increasing).

Conventions (see :mod:`visiwalk.planner.synthesis`): ``theta`` is the body
heading, the velocity direction is ``v * (cos theta, sin theta)`` with
``v = -1`` for backward motion, ``omega`` is in rad per metre travelled.

Derivatives: central differences of the unwrapped heading where both
neighbours belong to the same smooth piece (same word *and* same ``v``,
which separates the region borders, the locus of in-place rotations and the
goal), one-sided (second order when possible) next to a border, and marked
invalid (:attr:`HeadingField.derivative_valid` False, value 0) where no
neighbour on an axis is in the same piece, at the goal, at the landmark and
in the two cells around the landmark where ``theta*`` is singular. Note that
``theta*`` is continuous but has a square-root profile (infinite slope) on
some borders, e.g. ``S T`` | ``T*T`` where the line of ``S T`` shrinks to
zero: derivatives within a few cells of such a border are one-sided and only
indicative (about 3 % accurate from three cells away at 0.05 m).

Lateral band (Sec. IV): cells of the regions touching the locus (``T S``,
``T*T``, ``T*T S``) whose distance to the locus is at most half the
configured ``lateral_width`` (so the band is ``lateral_width`` wide). There,
the robot faces the landmark (heading ``psi + pi``, ``psi`` the polar angle
about it) and walks sideways with velocity ``eps (-sin psi, cos psi)``; the
sign ``eps = lateral_sign`` is the turning direction of the optimal paths
(+1 counter-clockwise about the landmark), i.e. it moves towards the goal
side. ``eps = +1`` is a step to the robot's right.

The goal yaw is stored but does not enter the field (turning in place at the
goal is free); the orientation stage aligns the robot with it at the end.
"""

from __future__ import annotations

import io
import logging
import math
import os
import time
import zipfile
from dataclasses import dataclass

import numpy as np

from visiwalk.errors import InputError
from visiwalk.maps.types import FOV, Pose2D, wrap_angles
from visiwalk.output import write_file
from visiwalk.planner.canonical import UNDEFINED_REGION, WORDS
from visiwalk.planner.partition import locus_distance as _locus_distance
from visiwalk.planner.synthesis import synthesize

#: Regions in contact with the locus of in-place rotations (Sec. IV).
LOCUS_REGIONS: tuple[int, ...] = (WORDS.index("T S"), WORDS.index("T*T"), WORDS.index("T*T S"))
#: Largest heading change between neighbours still differenced, in rad.
MAX_HEADING_JUMP = math.pi / 3
#: Largest number of grid nodes :meth:`HeadingField.compute` accepts.
MAX_NODES = 25_000_000

logger = logging.getLogger(__name__)
_FORMAT_VERSION = 1
#: Grid nodes evaluated at once (bounds the temporaries of the synthesis and derivatives).
_BLOCK_NODES = 16_384
#: First bytes of a ``.npz`` file (a zip archive).
_NPZ_MAGIC = b"PK\x03\x04"


#: Smallest squared distance (m²) to the landmark used by the lateral
#: linearisation (the polar angle is singular at the landmark).
LATERAL_RADIUS_SQUARED_MIN = 1e-6


def node_count(lower: float, upper: float, resolution: float) -> int:
    """Grid nodes from ``lower`` to ``upper`` (m) at step ``resolution`` (m), both ends included.

    ``upper`` counts as reached within 1e-9 steps, so a float extent that is a
    whole number of steps (e.g. 6.3 m at 0.02 m) keeps its last node.
    """
    return math.floor((upper - lower) / resolution + 1e-9) + 1


def lateral_polar_angle(x0: float, y0: float, landmark_xy) -> tuple[float, tuple[float, float]]:
    """Polar angle ``psi`` of a node about the landmark and its gradient (Sec. IV lateral motion).

    The one lateral linearisation of the project: in the band the heading is
    ``psi + pi`` (facing the landmark), the sideways motion direction
    ``psi + eps pi/2``, and both change with the position as
    ``grad psi = (-(y0 - ly), x0 - lx) / rho^2``, with ``rho^2`` at least
    ``LATERAL_RADIUS_SQUARED_MIN``.

    Args:
        x0: Node x, in m.
        y0: Node y, in m.
        landmark_xy: Landmark ``(lx, ly)``, in m.

    Returns:
        ``(psi, (dpsi_dx, dpsi_dy))`` in rad and rad/m.
    """
    relative_x, relative_y = x0 - float(landmark_xy[0]), y0 - float(landmark_xy[1])
    radius_squared = max(relative_x**2 + relative_y**2, LATERAL_RADIUS_SQUARED_MIN)
    polar = math.atan2(relative_y, relative_x)
    return polar, (-relative_y / radius_squared, relative_x / radius_squared)


@dataclass(frozen=True)
class Linearization:
    """Linearisation of the reference heading at the grid node nearest to a point.

    The MPC uses ``theta(x, y) ~ theta0 + dtheta_dx (x - x0) + dtheta_dy (y - y0)``.

    Attributes:
        x0: Node x, in m.
        y0: Node y, in m.
        theta0: Reference body heading at the node, in rad (wrapped).
        dtheta_dx: Partial derivative of the heading along x, in rad/m.
        dtheta_dy: Partial derivative of the heading along y, in rad/m.
        v: ``v_star`` (+1 forward, -1 backward) in ``"nonholonomic"`` mode;
            0 in ``"lateral"`` mode (no motion along the heading).
        omega: Yaw rate per metre travelled, in rad/m.
        mode: ``"nonholonomic"`` or ``"lateral"``.
        lateral_sign: ``eps`` (+1/-1) in lateral mode, 0 otherwise.
        velocity_direction: Unit reference velocity direction (x, y):
            ``v (cos theta0, sin theta0)`` (nonholonomic) or
            ``eps (-sin psi0, cos psi0)`` (lateral); (0, 0) at the goal.
        derivative_valid: False if the node's derivatives could not be
            computed (they are then 0).
        index: Node indices ``(iy, ix)``.
        inside: Whether the queried point lies within the grid's node range
            (:meth:`HeadingField.contains`); False means the nearest border
            node was used for a point outside the field.
    """

    x0: float
    y0: float
    theta0: float
    dtheta_dx: float
    dtheta_dy: float
    v: float
    omega: float
    mode: str
    lateral_sign: int
    velocity_direction: tuple[float, float]
    derivative_valid: bool
    index: tuple[int, int]
    inside: bool = True


@dataclass(frozen=True)
class HeadingField:
    """The synthesis of optimal paths to one goal, sampled on a grid.

    Grids are numpy arrays indexed ``[iy, ix]`` (see the module docstring).

    Attributes:
        x: Node x coordinates (nx,), in m.
        y: Node y coordinates (ny,), in m.
        goal: Goal pose; its yaw is stored, not used by the field.
        landmark: Landmark (x, y), in m.
        fov: Field of view.
        resolution: Grid step, in m.
        lateral_width: Full width of the lateral band, in m.
        theta: ``theta*``, body heading, rad, wrapped to [-pi, pi).
        dtheta_dx: Partial derivative of ``theta*`` along x, rad/m.
        dtheta_dy: Partial derivative along y, rad/m.
        derivative_valid: Where both derivatives were computed (bool).
        v: ``v*`` (+1 forward, -1 backward, 0 undefined).
        omega: ``omega*``, rad/m.
        length: Optimal path length to the goal, m.
        region: Word index in :data:`visiwalk.planner.canonical.WORDS`
            (int8; -1 at the landmark and the goal).
        side: Turning direction ``sigma`` of the optimal path (int8).
        locus_distance: Exact distance to the locus of in-place rotations, m
            (closed form, see ``docs/locus-distance.md``).
        lateral: Cells of the lateral band (bool).
        lateral_sign: ``eps`` in the band, 0 elsewhere (int8).
    """

    x: np.ndarray
    y: np.ndarray
    goal: Pose2D
    landmark: tuple[float, float]
    fov: FOV
    resolution: float
    lateral_width: float
    theta: np.ndarray
    dtheta_dx: np.ndarray
    dtheta_dy: np.ndarray
    derivative_valid: np.ndarray
    v: np.ndarray
    omega: np.ndarray
    length: np.ndarray
    region: np.ndarray
    side: np.ndarray
    locus_distance: np.ndarray
    lateral: np.ndarray
    lateral_sign: np.ndarray

    @classmethod
    def compute(
        cls,
        goal,
        fov: FOV,
        landmark=(0.0, 0.0),
        extent: tuple[float, float, float, float] = (-5.0, 5.0, -5.0, 5.0),
        resolution: float = 0.02,
        lateral_width: float = 0.3,
    ) -> HeadingField:
        """Evaluate the synthesis on a grid.

        Args:
            goal: Goal ``(x, y)``, ``(x, y, yaw)`` or :class:`Pose2D`, in m / rad.
            fov: Field of view.
            landmark: Landmark (x, y), in m.
            extent: ``(xmin, xmax, ymin, ymax)``, in m; nodes are
                ``xmin + i * resolution`` up to ``xmax`` (same for y).
            resolution: Grid step, in m (> 0).
            lateral_width: Full width of the lateral band around the locus
                of in-place rotations, in m (>= 0; 0 disables the band).

        Returns:
            The :class:`HeadingField`.

        Raises:
            ValueError: Bad extent, resolution, width, or goal at the landmark.
        """
        goal_pose = goal if isinstance(goal, Pose2D) else Pose2D.from_sequence(goal)
        landmark = (float(landmark[0]), float(landmark[1]))
        xmin, xmax, ymin, ymax = (float(value) for value in extent)
        resolution = float(resolution)
        lateral_width = float(lateral_width)
        if not all(math.isfinite(value) for value in (xmin, xmax, ymin, ymax)):
            raise ValueError(f"extent must be finite, got {extent}")
        if not (xmin < xmax and ymin < ymax):
            raise ValueError(f"extent must satisfy xmin < xmax and ymin < ymax, got {extent}")
        if not (math.isfinite(resolution) and resolution > 0.0):
            raise ValueError(f"resolution must be a positive number of metres, got {resolution}")
        if not (math.isfinite(lateral_width) and lateral_width >= 0.0):
            raise ValueError(f"lateral width must be >= 0 m, got {lateral_width}")
        count_x, count_y = node_count(xmin, xmax, resolution), node_count(ymin, ymax, resolution)
        if count_x * count_y > MAX_NODES:
            raise ValueError(
                f"grid of {count_x} x {count_y} nodes is too large (max {MAX_NODES}): "
                "raise the resolution or shrink the extent"
            )
        started = time.perf_counter()
        x = xmin + resolution * np.arange(count_x)
        y = ymin + resolution * np.arange(count_y)
        shape = (count_y, count_x)
        theta, v, omega, length = (np.empty(shape) for _ in range(4))
        region, side = np.empty(shape, dtype=np.int8), np.empty(shape, dtype=np.int8)
        locus_distance = np.empty(shape)
        label = np.empty(shape, dtype=np.int16)
        rows = max(1, _BLOCK_NODES // count_x)
        for start in range(0, count_y, rows):
            block = slice(start, min(start + rows, count_y))
            grid_x, grid_y = np.meshgrid(x, y[block])
            synthesis = synthesize(np.stack([grid_x, grid_y], axis=-1), goal_pose.xy, fov, landmark)
            theta[block], v[block], omega[block] = synthesis.theta, synthesis.v, synthesis.omega
            length[block], region[block], side[block] = synthesis.length, synthesis.region, synthesis.side
            singular = np.hypot(grid_x - landmark[0], grid_y - landmark[1]) < 2.0 * resolution
            label[block] = np.where(
                (synthesis.region >= 0) & ~singular,
                synthesis.region.astype(np.int16) * 3 + (synthesis.v.astype(np.int16) + 1),
                -1,
            )
            locus_distance[block] = _locus_distance(grid_x, grid_y, goal_pose, fov, landmark)
            del grid_x, grid_y, synthesis, singular
        dtheta_dx, valid = _blocked_derivative(theta, label, resolution, axis=1)
        dtheta_dy, valid_y = _blocked_derivative(theta, label, resolution, axis=0)
        valid &= valid_y
        del label, valid_y
        dtheta_dx[~valid] = 0.0
        dtheta_dy[~valid] = 0.0
        if fov.half_angle >= math.pi / 2:
            near_regions = region == WORDS.index("S")
        else:
            near_regions = np.isin(region, LOCUS_REGIONS)
        lateral = near_regions & (locus_distance <= 0.5 * lateral_width) & (lateral_width > 0.0)
        del near_regions
        lateral_sign = np.where(lateral, side, 0).astype(np.int8)
        logger.info("heading field: goal (%.3f, %.3f), %d x %d nodes at %.3f m, lateral band %d nodes, "
                    "%.2f s", goal_pose.x, goal_pose.y, count_x, count_y, resolution,
                    int(np.count_nonzero(lateral)), time.perf_counter() - started)
        return cls(
            x=x,
            y=y,
            goal=goal_pose,
            landmark=landmark,
            fov=fov,
            resolution=resolution,
            lateral_width=lateral_width,
            theta=theta,
            dtheta_dx=dtheta_dx,
            dtheta_dy=dtheta_dy,
            derivative_valid=valid,
            v=v,
            omega=omega,
            length=length,
            region=region,
            side=side,
            locus_distance=locus_distance,
            lateral=lateral,
            lateral_sign=lateral_sign,
        )

    @property
    def extent(self) -> tuple[float, float, float, float]:
        """Node range ``(x[0], x[-1], y[0], y[-1])``, in m."""
        return (float(self.x[0]), float(self.x[-1]), float(self.y[0]), float(self.y[-1]))

    @property
    def shape(self) -> tuple[int, int]:
        """Grid shape ``(ny, nx)``."""
        return self.theta.shape

    def contains(self, x, y):
        """Whether points lie within the node range (each is within half a step of a node).

        Args:
            x: Scalar or array of x, in m.
            y: Scalar or array of y, in m.

        Returns:
            ``bool`` for scalars, a boolean array otherwise.
        """
        if isinstance(x, int | float) and isinstance(y, int | float):  # one point (the walk): no arrays
            return bool(self.x[0] <= x <= self.x[-1] and self.y[0] <= y <= self.y[-1])
        inside = (
            (np.asarray(x) >= self.x[0]) & (np.asarray(x) <= self.x[-1])
            & (np.asarray(y) >= self.y[0]) & (np.asarray(y) <= self.y[-1])
        )
        return bool(inside) if np.ndim(inside) == 0 else inside

    def nearest_index(self, x, y) -> tuple[np.ndarray, np.ndarray]:
        """Indices ``(iy, ix)`` of the nearest nodes (clipped to the grid)."""
        ix = np.clip(np.rint((np.asarray(x, dtype=float) - self.x[0]) / self.resolution),
                     0, self.x.size - 1).astype(np.intp)
        iy = np.clip(np.rint((np.asarray(y, dtype=float) - self.y[0]) / self.resolution),
                     0, self.y.size - 1).astype(np.intp)
        return iy, ix

    def theta_at(self, x, y):
        """``theta*`` at the nearest nodes of arbitrary points (rad; scalar or array)."""
        iy, ix = self.nearest_index(x, y)
        value = self.theta[iy, ix]
        return float(value) if np.ndim(value) == 0 else value

    def linearization(self, x: float, y: float) -> Linearization:
        """Linearisation of the reference heading at the node nearest to (x, y).

        In the lateral band the mode is ``"lateral"``: ``theta0 = psi0 + pi``
        (face the landmark) with the derivatives of that heading
        ``(-(y0 - ly), x0 - lx) / rho0^2``, ``v = 0``, ``omega = eps / rho0``
        and velocity direction ``eps (-sin psi0, cos psi0)``. Elsewhere the
        mode is ``"nonholonomic"`` with the grid values.

        Args:
            x: Position x, in m (points outside the grid use the nearest
                border node and get ``inside=False``).
            y: Position y, in m.

        Returns:
            :class:`Linearization`.

        Raises:
            ValueError: ``x`` or ``y`` is not a finite number.
        """
        if not (math.isfinite(x) and math.isfinite(y)):
            raise ValueError(f"heading field linearisation needs a finite point, got ({x}, {y})")
        inside = self.contains(x, y)
        iy, ix = (int(value) for value in self.nearest_index(x, y))
        x0, y0 = float(self.x[ix]), float(self.y[iy])
        if self.lateral[iy, ix]:
            sign = int(self.lateral_sign[iy, ix])
            psi, (dpsi_dx, dpsi_dy) = lateral_polar_angle(x0, y0, self.landmark)
            theta0 = float(wrap_angles(psi + math.pi))
            rx, ry = x0 - self.landmark[0], y0 - self.landmark[1]
            rho2 = max(rx * rx + ry * ry, LATERAL_RADIUS_SQUARED_MIN)
            return Linearization(
                x0, y0, theta0, dpsi_dx, dpsi_dy, 0.0, sign / math.sqrt(rho2), "lateral",
                sign, (-sign * math.sin(psi), sign * math.cos(psi)), True, (iy, ix), inside,
            )
        theta0 = float(self.theta[iy, ix])
        v = float(self.v[iy, ix])
        return Linearization(
            x0, y0, theta0, float(self.dtheta_dx[iy, ix]), float(self.dtheta_dy[iy, ix]), v,
            float(self.omega[iy, ix]), "nonholonomic", 0,
            (v * math.cos(theta0), v * math.sin(theta0)),
            bool(self.derivative_valid[iy, ix]), (iy, ix), inside,
        )

    def to_npz_bytes(self) -> bytes:
        """The compressed ``.npz`` content :meth:`save` writes (grids and metadata)."""
        buffer = io.BytesIO()
        np.savez_compressed(buffer, **self._arrays())
        return buffer.getvalue()

    def save(self, path: str | os.PathLike) -> None:
        """Write the field to a ``.npz`` file atomically (:func:`visiwalk.output.write_file`).

        Raises:
            InputError: The folder is missing or the file cannot be written.
        """
        write_file(path, self.to_npz_bytes())

    @classmethod
    def load(cls, path: str | os.PathLike) -> HeadingField:
        """Read a field written by :meth:`save`.

        Raises:
            InputError: The file is missing, unreadable or not a heading field.
        """
        try:
            with open(path, "rb") as handle:
                magic = handle.read(len(_NPZ_MAGIC))
        except OSError as error:
            raise InputError(f"{path}: cannot read heading field ({error.strerror or error})") from None
        if magic != _NPZ_MAGIC:
            raise InputError(f"{path}: not a visiwalk field file (expected a .npz archive "
                             "written by 'visiwalk field' or HeadingField.save)")
        try:
            with np.load(path, allow_pickle=False) as data:
                arrays = {name: data[name] for name in data.files}
        except (OSError, ValueError, zipfile.BadZipFile) as error:
            raise InputError(f"{path}: cannot read heading field ({error})") from None
        missing = sorted(set(_GRID_NAMES + _META_NAMES) - set(arrays))
        if missing:
            raise InputError(f"{path}: not a visiwalk field file (missing {', '.join(missing)})")
        if int(arrays["format_version"]) != _FORMAT_VERSION:
            raise InputError(f"{path}: heading field format {int(arrays['format_version'])} "
                             f"is not supported (expected {_FORMAT_VERSION})")
        shape = (arrays["y"].size, arrays["x"].size)
        for name in _GRID_NAMES:
            if arrays[name].shape != shape:
                raise InputError(f"{path}: grid {name} has shape {arrays[name].shape}, "
                                 f"expected {shape}")
        goal = arrays["goal"]
        landmark = arrays["landmark"]
        return cls(
            x=arrays["x"],
            y=arrays["y"],
            goal=Pose2D(*goal.tolist()),
            landmark=(float(landmark[0]), float(landmark[1])),
            fov=FOV(float(arrays["half_angle"])),
            resolution=float(arrays["resolution"]),
            lateral_width=float(arrays["lateral_width"]),
            **{name: arrays[name] for name in _GRID_NAMES},
        )

    def _arrays(self) -> dict[str, np.ndarray]:
        arrays = {name: getattr(self, name) for name in _GRID_NAMES}
        arrays.update(
            x=self.x,
            y=self.y,
            goal=self.goal.as_array(),
            landmark=np.array(self.landmark),
            half_angle=np.array(self.fov.half_angle),
            resolution=np.array(self.resolution),
            lateral_width=np.array(self.lateral_width),
            format_version=np.array(_FORMAT_VERSION),
        )
        return arrays


_GRID_NAMES = (
    "theta", "dtheta_dx", "dtheta_dy", "derivative_valid", "v", "omega", "length", "region",
    "side", "locus_distance", "lateral", "lateral_sign",
)
_META_NAMES = ("x", "y", "goal", "landmark", "half_angle", "resolution", "lateral_width",
               "format_version")


def _blocked_derivative(theta: np.ndarray, label: np.ndarray, step: float, axis: int):
    """:func:`_derivative` along ``axis`` over blocks of the other axis (bounded temporaries)."""
    derivative = np.empty(theta.shape)
    valid = np.empty(theta.shape, dtype=bool)
    lines = theta.shape[1 - axis]
    width = max(1, _BLOCK_NODES // theta.shape[axis])
    for start in range(0, lines, width):
        block = (slice(None), slice(start, start + width)) if axis == 0 else slice(start, start + width)
        derivative[block], valid[block] = _derivative(theta[block], label[block], step, axis)
    return derivative, valid


def _derivative(theta: np.ndarray, label: np.ndarray, step: float, axis: int):
    """Derivative of an angle grid along ``axis`` within pieces of equal ``label``.

    Central where both neighbours share the label, second-order one-sided
    where two cells on one side do, first-order one-sided where one does.
    Differences are wrapped (angle unwrapping) and never taken across a
    label change or a jump larger than :data:`MAX_HEADING_JUMP`.

    Returns:
        ``(derivative, valid)`` arrays of the grid shape.
    """
    theta = np.moveaxis(theta, axis, -1)
    label = np.moveaxis(label, axis, -1)
    difference = wrap_angles(theta[..., 1:] - theta[..., :-1])
    linked = (label[..., 1:] == label[..., :-1]) & (label[..., 1:] >= 0)
    linked &= np.abs(difference) <= MAX_HEADING_JUMP
    shape = theta.shape
    # forward[i]: link i -> i+1 ; backward[i]: link i-1 -> i.
    forward = np.zeros(shape, dtype=bool)
    backward = np.zeros(shape, dtype=bool)
    forward[..., :-1] = linked
    backward[..., 1:] = linked
    d_forward = np.zeros(shape)
    d_backward = np.zeros(shape)
    d_forward[..., :-1] = difference
    d_backward[..., 1:] = difference
    forward2 = np.zeros(shape, dtype=bool)
    backward2 = np.zeros(shape, dtype=bool)
    forward2[..., :-1] = forward[..., 1:]
    backward2[..., 1:] = backward[..., :-1]
    d_forward2 = np.zeros(shape)
    d_backward2 = np.zeros(shape)
    d_forward2[..., :-1] = d_forward[..., 1:]
    d_backward2[..., 1:] = d_backward[..., :-1]

    central = forward & backward
    one_sided_forward2 = ~central & forward & forward2
    one_sided_backward2 = ~central & ~one_sided_forward2 & backward & backward2
    one_sided_forward = ~central & ~one_sided_forward2 & ~one_sided_backward2 & forward
    one_sided_backward = (~central & ~one_sided_forward2 & ~one_sided_backward2
                          & ~one_sided_forward & backward)
    derivative = np.zeros(shape)
    derivative = np.where(central, 0.5 * (d_forward + d_backward) / step, derivative)
    derivative = np.where(one_sided_forward2, (1.5 * d_forward - 0.5 * d_forward2) / step,
                          derivative)
    derivative = np.where(one_sided_backward2, (1.5 * d_backward - 0.5 * d_backward2) / step,
                          derivative)
    derivative = np.where(one_sided_forward, d_forward / step, derivative)
    derivative = np.where(one_sided_backward, d_backward / step, derivative)
    valid = central | one_sided_forward2 | one_sided_backward2 | one_sided_forward
    valid |= one_sided_backward
    valid &= label >= 0
    return np.moveaxis(derivative, -1, axis), np.moveaxis(valid, -1, axis)


__all__ = ["HeadingField", "Linearization", "LOCUS_REGIONS", "UNDEFINED_REGION"]
