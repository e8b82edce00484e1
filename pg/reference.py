"""Velocity and orientation references of the MPC, pure numpy.

The position QP tracks, at each predicted sample ``l``, a velocity error
that is affine in the predicted CoM (paper Eq. 6)::

    e_x,l = ẋ_l + a_x x_l + b_x y_l − d_x,l
    e_y,l = ẏ_l + a_y x_l + b_y y_l − d_y,l

- constant reference (Herdt): ``a = b = 0`` and ``d_l = R(θ_l) (v_x, v_y)``
  with ``θ_l`` the trunk yaw predicted by the orientation stage;
- heading field: the motion direction ``θ_d(x, y)`` is linearised at the
  grid node ``(x0, y0)`` nearest the CoM,
  ``θ_d ≈ θ_d0 + ∂xθ_d (x − x0) + ∂yθ_d (y − y0)``, and with signed speed ``v``
  ``ẋ_ref ≈ v cos θ_d0 − v sin θ_d0 Δθ``, ``ẏ_ref ≈ v sin θ_d0 + v cos θ_d0 Δθ``,
  so ``a_x = v sin θ_d0 ∂xθ_d``, ``b_x = v sin θ_d0 ∂yθ_d``,
  ``a_y = −v cos θ_d0 ∂xθ_d``, ``b_y = −v cos θ_d0 ∂yθ_d`` and
  ``d_x = v cos θ_d0 + a_x x0 + b_x y0``, ``d_y = v sin θ_d0 + a_y x0 + b_y y0``.

In the non-holonomic mode ``θ_d = θ*`` and ``v = v* · speed`` (``v* = ±1``);
in the lateral mode (paper Sec. IV) ``θ_d = ψ + ε π/2`` where ``ψ`` is the
polar angle of the CoM about the landmark, which gives the sideways
velocity ``ε (−sin ψ, cos ψ)``, and the heading target is ``ψ + π`` (facing
the landmark; the polar angle and its gradient come from
:func:`visiwalk.planner.field.lateral_polar_angle`, the one lateral
linearisation of the project). The orientation target is linearised the
same way.

Reference sources (what one MPC iteration asks for, :class:`ReferenceSource`):
:class:`ConstantReference` (Herdt's ``(v_x, v_y, ω)``), :class:`FieldReference`
(Eq. 6 from a heading field), :class:`ApproachReference` (the final
approach), :class:`GoalTurnReference` (the turn on the spot to the goal yaw)
and :class:`StopReference` (closing the stance). :func:`turning_guidance`
slows the field's velocity down to a turn on the spot when the heading error
is large, so that the robot performs the plan's in-place rotations.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple, Protocol, runtime_checkable

import numpy as np

from visiwalk.maps.types import Pose2D, bearing, wrap_angle
from visiwalk.pg.feet import rotation
from visiwalk.pg.parameters import WalkingParameters
from visiwalk.planner.field import lateral_polar_angle

#: Largest correction (rad) the linearised heading may add to its node value.
MAX_LINEAR_CORRECTION = math.pi / 4.0


@dataclass(frozen=True)
class VelocityReference:
    """Affine velocity-error data of the position QP (see module docstring).

    Attributes:
        linearization: ``[a_x, b_x, a_y, b_y]`` in 1/s.
        reference_x: ``d_x`` per predicted sample (N,), in m/s.
        reference_y: ``d_y`` per predicted sample (N,), in m/s.
    """

    linearization: np.ndarray
    reference_x: np.ndarray
    reference_y: np.ndarray


def constant_velocity_reference(velocity_x: float, velocity_y: float,
                                trunk_yaw: np.ndarray) -> VelocityReference:
    """Robot-frame velocity ``(v_x, v_y)`` (m/s) rotated by the predicted trunk yaw (N,)."""
    cosine, sine = np.cos(trunk_yaw), np.sin(trunk_yaw)
    return VelocityReference(np.zeros(4), velocity_x * cosine - velocity_y * sine,
                             velocity_x * sine + velocity_y * cosine)


def linearized_velocity(direction: float, gradient, speed: float, node_xy) -> tuple[float, ...]:
    """Eq. 6 as six numbers ``(a_x, b_x, a_y, b_y, d_x, d_y)`` (see :func:`linearized_velocity_reference`)."""
    cosine, sine = math.cos(direction), math.sin(direction)
    gradient_x, gradient_y = float(gradient[0]), float(gradient[1])
    a_x, b_x = speed * sine * gradient_x, speed * sine * gradient_y
    a_y, b_y = -speed * cosine * gradient_x, -speed * cosine * gradient_y
    x0, y0 = float(node_xy[0]), float(node_xy[1])
    d_x = speed * cosine + a_x * x0 + b_x * y0
    d_y = speed * sine + a_y * x0 + b_y * y0
    return a_x, b_x, a_y, b_y, d_x, d_y


def linearized_velocity_reference(direction: float, gradient, speed: float, node_xy,
                                  horizon: int) -> VelocityReference:
    """Eq. 6: velocity ``speed · (cos θ_d, sin θ_d)`` with θ_d linearised at ``node_xy``.

    Args:
        direction: ``θ_d0`` at the node, in rad.
        gradient: ``(∂θ_d/∂x, ∂θ_d/∂y)`` in rad/m.
        speed: Signed speed ``v`` in m/s.
        node_xy: Linearisation node ``(x0, y0)`` in m (in the frame of the MPC state).
        horizon: ``N``.
    """
    a_x, b_x, a_y, b_y, d_x, d_y = linearized_velocity(direction, gradient, speed, node_xy)
    return VelocityReference(np.array([a_x, b_x, a_y, b_y]), np.full(horizon, d_x),
                             np.full(horizon, d_y))


def write_velocity(values: tuple[float, ...], linearization: np.ndarray, reference_x: np.ndarray,
                   reference_y: np.ndarray) -> None:
    """Write ``(a_x, b_x, a_y, b_y, d_x, d_y)`` into the position QP's blocks, in place."""
    linearization[0], linearization[1], linearization[2], linearization[3] = values[:4]
    reference_x.fill(values[4])
    reference_y.fill(values[5])


def linearized_heading(heading: float, gradient, node_xy, positions_xy: np.ndarray,
                       reference_yaw: float) -> np.ndarray:
    """Heading target θ0 + ∇θ·(c_l − node) at predicted positions (n, 2), in rad.

    Unwrapped near ``reference_yaw``; the correction is clipped to ±π/4.
    """
    out = np.empty(len(positions_xy))
    heading_into(out, np.empty(len(positions_xy)), heading, gradient, node_xy, positions_xy, reference_yaw)
    return out


def heading_into(out: np.ndarray, scratch: np.ndarray, heading: float, gradient, node_xy,
                 positions_xy: np.ndarray, reference_yaw: float) -> None:
    """:func:`linearized_heading` written into ``out`` (``scratch``: a second buffer of its size)."""
    np.subtract(positions_xy[:, 0], node_xy[0], out=scratch)
    scratch *= gradient[0]
    np.subtract(positions_xy[:, 1], node_xy[1], out=out)
    out *= gradient[1]
    np.add(scratch, out, out=out)
    np.maximum(out, -MAX_LINEAR_CORRECTION, out=out)
    np.minimum(out, MAX_LINEAR_CORRECTION, out=out)
    base = reference_yaw + wrap_angle(heading - reference_yaw)
    np.add(base, out, out=out)


class FieldGuidance(NamedTuple):
    """What the heading field asks for near the current (estimated) CoM.

    An immutable named tuple rather than a frozen dataclass: one is built at
    every MPC iteration, about three times faster.

    Attributes:
        mode: "nonholonomic", "lateral" or "rotation" (v* = 0: turn in place).
        node: Linearisation node ``(x0, y0)`` in m.
        direction: Motion direction θ_d at the node, in rad.
        direction_gradient: ``(∂θ_d/∂x, ∂θ_d/∂y)`` in rad/m.
        speed: Signed speed along ``direction``, in m/s.
        heading: Orientation target at the node, in rad.
        heading_gradient: Its gradient, in rad/m.
    """

    mode: str
    node: tuple[float, float]
    direction: float
    direction_gradient: tuple[float, float]
    speed: float
    heading: float
    heading_gradient: tuple[float, float]


def _finite(value: float) -> float:
    value = float(value)
    return value if math.isfinite(value) else 0.0


def guidance_at_node(x0: float, y0: float, theta0: float, dtheta_dx: float, dtheta_dy: float,
                     v: float, lateral: bool, lateral_sign: float, landmark_xy,
                     speed: float) -> FieldGuidance:
    """MPC guidance from the field values at one grid node.

    Args:
        x0: Node x in m.
        y0: Node y in m.
        theta0: θ* at the node, in rad.
        dtheta_dx: ∂θ*/∂x in rad/m (0 where invalid).
        dtheta_dy: ∂θ*/∂y in rad/m.
        v: v* (+1, −1 or 0).
        lateral: Whether the node lies in the lateral band.
        lateral_sign: ε of the band (±1).
        landmark_xy: Landmark (m) the lateral motion turns around.
        speed: Walking speed (m/s, > 0) for ``|v*| = 1``.
    """
    if lateral:
        polar, gradient = lateral_polar_angle(x0, y0, landmark_xy)
        sign = 1.0 if lateral_sign >= 0.0 else -1.0
        return FieldGuidance("lateral", (x0, y0), polar + sign * math.pi / 2.0, gradient, speed,
                             polar + math.pi, gradient)
    theta = _finite(theta0)
    gradient = (_finite(dtheta_dx), _finite(dtheta_dy))
    velocity = _finite(v)
    label = "nonholonomic" if abs(velocity) > 1e-9 else "rotation"
    signed = speed * (1.0 if velocity > 0.0 else -1.0 if velocity < 0.0 else 0.0)
    return FieldGuidance(label, (x0, y0), theta, gradient, signed, theta, gradient)


def field_guidance(linearization, landmark_xy, speed: float) -> FieldGuidance:
    """Turn a ``HeadingField.linearization(x, y)`` result into MPC guidance.

    Args:
        linearization: Object with ``x0, y0, theta0, dtheta_dx, dtheta_dy, v``,
            ``mode`` ("nonholonomic" | "lateral") and ``lateral_sign`` (ε).
        landmark_xy: Landmark position (m) the lateral mode turns around.
        speed: Walking speed (m/s, > 0) for ``|v*| = 1``.
    """
    return guidance_at_node(float(linearization.x0), float(linearization.y0),
                            float(linearization.theta0), float(linearization.dtheta_dx),
                            float(linearization.dtheta_dy), float(linearization.v),
                            str(linearization.mode) == "lateral", float(linearization.lateral_sign),
                            landmark_xy, speed)


class FieldLookup:
    """Nearest-node reads of a heading field with little per-call overhead.

    Same node choice as ``HeadingField.nearest_index`` (round half to even,
    clipped to the grid) and the same values as ``HeadingField.linearization``,
    read as Python floats straight from the field's arrays (no per-field copy:
    building one costs more than a walk's reads).

    Args:
        field: A :class:`GuidanceField` (e.g. ``visiwalk.planner.field.HeadingField``).
        landmark_xy: Landmark (m) of the lateral mode; default ``field.landmark``.
    """

    def __init__(self, field: GuidanceField, landmark_xy=None):
        self.x_first = float(field.x[0])
        self.y_first = float(field.y[0])
        self.resolution = float(field.resolution)
        self.x_nodes = np.asarray(field.x, dtype=float)
        self.y_nodes = np.asarray(field.y, dtype=float)
        self.last_x = self.x_nodes.size - 1
        self.last_y = self.y_nodes.size - 1
        self._x_list = self.x_nodes.tolist()
        self._y_list = self.y_nodes.tolist()
        self._theta, self._gradient_x, self._gradient_y, self._v, self._lateral, self._sign = (
            np.asarray(values) for values in (field.theta, field.dtheta_dx, field.dtheta_dy, field.v,
                                              field.lateral, field.lateral_sign))
        self.landmark = tuple(field.landmark) if landmark_xy is None else tuple(landmark_xy)

    def guidance(self, x: float, y: float, speed: float) -> FieldGuidance:
        """Guidance at the node nearest to ``(x, y)`` (m) for ``speed`` (m/s)."""
        x, y = float(x), float(y)  # Python floats: the same values, cheaper arithmetic
        ix = min(max(round((x - self.x_first) / self.resolution), 0), self.last_x)
        iy = min(max(round((y - self.y_first) / self.resolution), 0), self.last_y)
        x0, y0 = self._x_list[ix], self._y_list[iy]
        if self._lateral.item(iy, ix) > 0.5:  # the lateral mode reads only the band's sign
            return guidance_at_node(x0, y0, 0.0, 0.0, 0.0, 0.0, True, float(self._sign.item(iy, ix)),
                                    self.landmark, speed)
        return guidance_at_node(x0, y0, float(self._theta.item(iy, ix)), float(self._gradient_x.item(iy, ix)),
                                float(self._gradient_y.item(iy, ix)), float(self._v.item(iy, ix)), False, 0.0,
                                self.landmark, speed)


@runtime_checkable
class GuidanceField(Protocol):
    """What a heading field must offer to drive the walk (``visiwalk.planner.field.HeadingField`` does).

    Attributes:
        goal: Sub-goal of the field (world frame).
        landmark: Landmark ``(x, y)`` kept in view, in m.
        fov: Field of view (``half_angle`` in rad).
        x: Node x coordinates (nx,), in m, increasing by ``resolution``.
        y: Node y coordinates (ny,), in m.
        resolution: Grid step, in m.
        theta: θ* per node ``[iy, ix]``, in rad.
        dtheta_dx: ∂θ*/∂x, in rad/m.
        dtheta_dy: ∂θ*/∂y, in rad/m.
        v: v* (+1, −1, 0) per node.
        lateral: Whether the node lies in the lateral band (bool).
        lateral_sign: ε of the band (±1, 0 outside).
    """

    goal: Pose2D
    landmark: tuple[float, float]
    fov: object
    x: np.ndarray
    y: np.ndarray
    resolution: float
    theta: np.ndarray
    dtheta_dx: np.ndarray
    dtheta_dy: np.ndarray
    v: np.ndarray
    lateral: np.ndarray
    lateral_sign: np.ndarray

    def contains(self, x, y):
        """Whether a point (m) lies within the field's node range."""
        ...


class ReferenceSource(Protocol):
    """What one MPC iteration asks of a reference (constant, field, approach, stop)."""

    mode: str

    def orientation(self, predicted_xy: np.ndarray, trunk_yaw: float) -> np.ndarray:
        """Trunk/feet yaw target (N,) in rad, given predicted CoM positions (N, 2)."""
        ...

    def velocity(self, trunk_prediction: np.ndarray) -> VelocityReference:
        """Velocity-error data given the predicted trunk yaw (N,)."""
        ...


class ConstantReference:
    """Herdt's constant robot-frame reference ``(v_x, v_y, ω)`` (m/s, m/s, rad/s)."""

    mode = "constant"

    def __init__(self, velocity_x: float, velocity_y: float, yaw_rate: float, parameters: WalkingParameters):
        self.velocity_x, self.velocity_y = float(velocity_x), float(velocity_y)
        self.yaw_rate = float(yaw_rate)
        self._steps = np.arange(1, parameters.horizon + 1) * parameters.sampling_period

    def orientation(self, predicted_xy: np.ndarray, trunk_yaw: float) -> np.ndarray:
        """Yaw target ``θ_k + ω l T``."""
        return trunk_yaw + self.yaw_rate * self._steps

    def velocity(self, trunk_prediction: np.ndarray) -> VelocityReference:
        """World velocity ``R(θ_l)(v_x, v_y)``."""
        return constant_velocity_reference(self.velocity_x, self.velocity_y, trunk_prediction)


class StopReference:
    """Closing the stance: yaw held, zero velocity, then settling in the final stance.

    Until the closing footstep is pinned the velocity reference is zero;
    then :meth:`settle_inside` switches to ``k (target − c)`` with the target
    inside the final double support (a standing CoM must lie above it).

    Args:
        yaw: Heading target in rad.
        parameters: Walking parameters.
        settle_target: Preferred resting point of the CoM (true frame, m);
            None means the middle of the final stance.
        gain: ``k`` in 1/s.
    """

    mode = "stop"

    def __init__(self, yaw: float, parameters: WalkingParameters, settle_target=None, gain: float = 1.0):
        self.yaw = float(yaw)
        self._zeros = np.zeros(parameters.horizon)
        self._settle_target = None if settle_target is None else np.asarray(settle_target, dtype=float)
        self._gain = float(gain)
        self._settled = False
        self._velocity = VelocityReference(np.zeros(4), self._zeros, self._zeros)

    def settle_inside(self, region, core: float = 0.5) -> None:
        """Rest the CoM at the point of the stance core nearest to the settle target.

        The core is ``region`` (a :class:`visiwalk.pg.feet.SupportRegion`)
        scaled by ``core`` about its centre: the CoM comes to rest away from
        the hull border, where it would diverge.
        """
        if self._settled:
            return
        self._settled = True
        center = np.asarray(region.center, dtype=float)
        wanted = center if self._settle_target is None else self._settle_target
        extent = np.array([region.half_length, region.half_width]) * core
        local = np.clip(rotation(region.yaw).T @ (wanted - center), -extent, extent)
        target = center + rotation(region.yaw) @ local
        k = self._gain
        self._velocity = VelocityReference(np.array([k, 0.0, 0.0, k]), self._zeros + k * target[0],
                                           self._zeros + k * target[1])

    @property
    def settled(self) -> bool:
        """Whether :meth:`settle_inside` has fixed the resting point (later calls change nothing)."""
        return self._settled

    def orientation(self, predicted_xy: np.ndarray, trunk_yaw: float) -> np.ndarray:
        """Hold ``yaw``."""
        return self._zeros + self.yaw

    def write_orientation(self, out: np.ndarray, predicted_xy: np.ndarray, trunk_yaw: float,
                          scratch: np.ndarray) -> None:
        """:meth:`orientation` written into ``out`` (``0 + yaw``, as the sum with zeros)."""
        out.fill(0.0 + self.yaw)

    def velocity(self, trunk_prediction: np.ndarray) -> VelocityReference:
        """Stand still, then settle."""
        return self._velocity

    def write_velocity(self, linearization: np.ndarray, reference_x: np.ndarray,
                       reference_y: np.ndarray) -> None:
        """:meth:`velocity` written into the position QP's blocks (no trunk prediction needed)."""
        velocity = self._velocity
        linearization[...] = velocity.linearization
        reference_x[...] = velocity.reference_x
        reference_y[...] = velocity.reference_y


class FieldReference:
    """Eq. 6 reference from one linearisation of a heading field.

    Besides the :class:`ReferenceSource` methods it writes its data straight
    into the QP parameter blocks (:meth:`write_orientation`, :meth:`write_velocity`).

    Args:
        guidance: The field near the estimated CoM.
        offset: Localisation error (estimated − true) ``(dx, dy, dyaw)``.
        horizon: ``N``.
    """

    def __init__(self, guidance: FieldGuidance, offset, horizon: int):
        self.guidance = guidance
        self.mode = guidance.mode
        self.offset = np.asarray(offset, dtype=float)
        offset_x, offset_y, self._offset_yaw = self.offset.tolist()  # floats: the same values, cheaper
        node = guidance.node
        #: The linearisation node in the true frame (m).
        self.node_true = (node[0] - offset_x, node[1] - offset_y)
        self.horizon = horizon

    def orientation(self, predicted_xy: np.ndarray, trunk_yaw: float) -> np.ndarray:
        """Heading target linearised at the predicted positions (true frame)."""
        out = np.empty(self.horizon)
        self.write_orientation(out, predicted_xy, trunk_yaw, np.empty(self.horizon))
        return out

    def heading_terms(self, trunk_yaw: float) -> tuple[float, ...]:
        """``(x0, y0, ∂x, ∂y, base, δyaw)`` of :meth:`orientation` (see :func:`heading_into`).

        The target is ``base + clip(∂x (x − x0) + ∂y (y − y0)) − δyaw`` at each
        predicted position, ``base`` the node heading unwrapped near the
        estimated trunk yaw, ``δyaw`` the estimate's yaw error.
        """
        g = self.guidance
        offset_yaw = self._offset_yaw
        reference_yaw = trunk_yaw + offset_yaw
        gradient = g.heading_gradient
        node_x, node_y = self.node_true
        base = reference_yaw + wrap_angle(g.heading - reference_yaw)
        return node_x, node_y, gradient[0], gradient[1], base, offset_yaw

    def write_orientation(self, out: np.ndarray, predicted_xy: np.ndarray, trunk_yaw: float,
                          scratch: np.ndarray) -> None:
        """:meth:`orientation` written into ``out`` (``scratch``: a buffer of the same size)."""
        g = self.guidance
        offset_yaw = self.offset[2]
        heading_into(out, scratch, g.heading, g.heading_gradient, self.node_true, predicted_xy,
                     trunk_yaw + offset_yaw)
        out -= offset_yaw

    def velocity(self, trunk_prediction: np.ndarray | None = None) -> VelocityReference:
        """Eq. 6 with the node shifted into the true frame."""
        g = self.guidance
        return linearized_velocity_reference(g.direction, g.direction_gradient, g.speed,
                                             self.node_true, self.horizon)

    def write_velocity(self, linearization: np.ndarray, reference_x: np.ndarray,
                       reference_y: np.ndarray) -> None:
        """:meth:`velocity` written into the position QP's blocks."""
        g = self.guidance
        write_velocity(linearized_velocity(g.direction, g.direction_gradient, g.speed, self.node_true),
                       linearization, reference_x, reference_y)


class ApproachReference:
    """Final approach: velocity ``k (goal − c)``, heading along or against the motion.

    The velocity is affine in the predicted CoM, like Eq. 6; the heading is
    the one of the two that keeps the landmark closer to the optical axis
    (the FOV bounds clip it). Near the goal the direction to it swings with
    the CoM sway, so the caller passes the heading chosen when the approach
    began (``heading``) to hold it.

    Args:
        goal_xy: Goal position (m), estimated frame.
        estimate_xy: Estimated CoM position (m).
        gain: ``k`` in 1/s.
        landmark_xy: Landmark (m) or None.
        offset: Localisation error (estimated − true) ``(dx, dy, dyaw)``.
        horizon: ``N``.
        heading: Heading target (rad) to hold; None chooses it from the motion.
    """

    mode = "approach"

    def __init__(self, goal_xy, estimate_xy, gain: float, landmark_xy, offset, horizon: int,
                 heading: float | None = None):
        self.offset = np.asarray(offset, dtype=float)
        self.goal_true = np.asarray(goal_xy, dtype=float) - self.offset[:2]
        self.gain = float(gain)
        self.horizon = horizon
        if heading is not None:
            self.heading = float(heading)
            return
        delta = np.asarray(goal_xy, dtype=float) - np.asarray(estimate_xy, dtype=float)
        direction = math.atan2(delta[1], delta[0])
        self.heading = direction
        if landmark_xy is not None and abs(bearing(estimate_xy, direction, landmark_xy)) > math.pi / 2:
            self.heading = direction + math.pi

    def _target(self, trunk_yaw: float) -> float:
        estimated_yaw = trunk_yaw + self.offset[2]
        target = estimated_yaw + wrap_angle(self.heading - estimated_yaw)
        return target - self.offset[2]

    def orientation(self, predicted_xy: np.ndarray, trunk_yaw: float) -> np.ndarray:
        """Constant heading target, unwrapped near the trunk yaw."""
        return np.full(self.horizon, self._target(trunk_yaw))

    def write_orientation(self, out: np.ndarray, predicted_xy: np.ndarray, trunk_yaw: float,
                          scratch: np.ndarray) -> None:
        """:meth:`orientation` written into ``out``."""
        out.fill(self._target(trunk_yaw))

    def velocity(self, trunk_prediction: np.ndarray | None = None) -> VelocityReference:
        """``e = ċ + k c − k goal``: ``a_x = b_y = k``, ``d = k goal``."""
        k = self.gain
        return VelocityReference(np.array([k, 0.0, 0.0, k]), np.full(self.horizon, k * self.goal_true[0]),
                                 np.full(self.horizon, k * self.goal_true[1]))

    def write_velocity(self, linearization: np.ndarray, reference_x: np.ndarray,
                       reference_y: np.ndarray) -> None:
        """:meth:`velocity` written into the position QP's blocks."""
        k = self.gain
        write_velocity((k, 0.0, 0.0, k, k * self.goal_true[0], k * self.goal_true[1]), linearization,
                       reference_x, reference_y)


class GoalTurnReference(ApproachReference):
    """At the goal: hold the CoM on the goal position and turn on the spot to the goal yaw.

    The velocity is the approach's ``k (goal − c)``, the heading the goal yaw;
    the generator keeps stepping (in place) while the feet turn.

    Args:
        goal: Goal pose, estimated frame.
        gain: ``k`` in 1/s.
        offset: Localisation error (estimated − true) ``(dx, dy, dyaw)``.
        horizon: ``N``.
    """

    mode = "turn"

    def __init__(self, goal: Pose2D, gain: float, offset, horizon: int):
        super().__init__(goal.xy, goal.xy, gain, None, offset, horizon, heading=goal.yaw)


def speed_factor(heading_error: float, full_speed_error: float, turn_in_place_error: float) -> float:
    """Share of the walking speed kept for a heading error (rad): turn on the spot when it is large.

    1 up to ``full_speed_error``, 0 from ``turn_in_place_error`` on, linear in
    between (both in rad, ``0 ≤ full_speed_error < turn_in_place_error``).
    """
    error = abs(heading_error)
    if error <= full_speed_error:
        return 1.0
    if error >= turn_in_place_error:
        return 0.0
    return (turn_in_place_error - error) / (turn_in_place_error - full_speed_error)


def turning_guidance(guidance: FieldGuidance, heading_error: float, full_speed_error: float,
                     turn_in_place_error: float) -> FieldGuidance:
    """``guidance`` with its speed scaled by :func:`speed_factor`; mode "rotation" when it stops."""
    factor = speed_factor(heading_error, full_speed_error, turn_in_place_error)
    if factor == 1.0:
        return guidance
    mode = "rotation" if factor == 0.0 else guidance.mode
    return guidance._replace(speed=guidance.speed * factor, mode=mode)
