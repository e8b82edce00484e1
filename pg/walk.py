"""Closed-loop walking simulations: constant references and heading fields.

:func:`simulate` walks through a list of sub-segment heading fields (paper
Sec. III-C, IV): at every sample the field is linearised at the grid node
nearest the (estimated) CoM, the orientation QP keeps the landmark in the
field of view, the position QP places the footsteps; the next sub-segment
starts when its sub-goal is reached within a tolerance, and the walk stops
in double support at the final goal. :func:`simulate_constant` is the
generator alone with a constant robot-frame reference ``(v_x, v_y, ω)``.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from visiwalk.errors import InputError
from visiwalk.maps.types import Footstep, Pose2D, bearing, wrap_angle, wrap_angles
from visiwalk.pg import mpc
from visiwalk.pg.feet import rotation
from visiwalk.pg.generator import IterationRecord, PatternGenerator
from visiwalk.pg.lipm import integrate
from visiwalk.pg.noise import NoiseModel, NoiseProcess
from visiwalk.pg.parameters import WalkingParameters
from visiwalk.pg.reference import (
    FieldGuidance,
    FieldLookup,
    VelocityReference,
    constant_velocity_reference,
    field_guidance,
    linearized_heading,
    linearized_velocity_reference,
)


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

    def model(self) -> NoiseModel:
        """The same noise as a :class:`visiwalk.pg.noise.NoiseModel` (the ``tick`` model)."""
        return NoiseModel.tick(self.sigma_xy, self.sigma_yaw, self.seed)


@dataclass(frozen=True)
class WalkResult:
    """A simulated walk, world frame, SI units.

    Attributes:
        footsteps: Every foot placement in order (initial feet first).
        com: (n, 3) rows ``[t, x, y]`` at every sample ``T``.
        cop: (n, 3) rows ``[t, x, y]`` of ``c − (h/g) c̈`` at every sample.
        com_velocity: (n, 3) rows ``[t, ẋ, ẏ]``.
        com_acceleration: (n, 3) rows ``[t, ẍ, ÿ]``.
        com_jerk: (n − 1, 3) rows ``[t, x⃛, y⃛]``, jerk applied on ``[t, t + T)``.
        trunk_yaw: (n, 2) rows ``[t, yaw]``, yaw wrapped to [−π, π).
        com_fine: CoM rows ``[t, x, y]`` every control period (5 ms).
        cop_fine: CoP rows ``[t, x, y]`` every control period.
        iterations: Per-iteration record (timings, statuses, reference mode).
        subsegment: (n − 1,) index of the sub-segment active at each iteration.
        parameters: The walking parameters used.
        solver: The QP solver plugin used.
        metrics: The generator's status (``reached``, ``subsegments_completed``,
            ``samples_outside_field`` for field walks); every metric of a walk is
            computed by :func:`visiwalk.metrics.walk_metrics`.
    """

    footsteps: tuple[Footstep, ...]
    com: np.ndarray
    cop: np.ndarray
    com_velocity: np.ndarray
    com_acceleration: np.ndarray
    com_jerk: np.ndarray
    trunk_yaw: np.ndarray
    com_fine: np.ndarray
    cop_fine: np.ndarray
    iterations: tuple[IterationRecord, ...]
    subsegment: np.ndarray
    parameters: WalkingParameters
    solver: str
    metrics: dict = field(default_factory=dict)


# ---------------------------------------------------------------------- references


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

        The core is ``region`` scaled by ``core`` about its centre: the CoM
        comes to rest away from the hull border, where it would diverge.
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

    def orientation(self, predicted_xy: np.ndarray, trunk_yaw: float) -> np.ndarray:
        """Hold ``yaw``."""
        return self._zeros + self.yaw

    def velocity(self, trunk_prediction: np.ndarray) -> VelocityReference:
        """Stand still, then settle."""
        return self._velocity


class FieldReference:
    """Eq. 6 reference from one linearisation of a heading field.

    Args:
        guidance: The field near the estimated CoM.
        offset: Localisation error (estimated − true) ``(dx, dy, dyaw)``.
        horizon: ``N``.
    """

    def __init__(self, guidance: FieldGuidance, offset, horizon: int):
        self.guidance = guidance
        self.mode = guidance.mode
        self.offset = np.asarray(offset, dtype=float)
        self.node_true = np.asarray(guidance.node) - self.offset[:2]
        self.horizon = horizon

    def orientation(self, predicted_xy: np.ndarray, trunk_yaw: float) -> np.ndarray:
        """Heading target linearised at the predicted positions (true frame)."""
        g = self.guidance
        return linearized_heading(g.heading, g.heading_gradient, self.node_true, predicted_xy,
                                  trunk_yaw + self.offset[2]) - self.offset[2]

    def velocity(self, trunk_prediction: np.ndarray) -> VelocityReference:
        """Eq. 6 with the node shifted into the true frame."""
        g = self.guidance
        return linearized_velocity_reference(g.direction, g.direction_gradient, g.speed,
                                             self.node_true, self.horizon)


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

    def orientation(self, predicted_xy: np.ndarray, trunk_yaw: float) -> np.ndarray:
        """Constant heading target, unwrapped near the trunk yaw."""
        estimated_yaw = trunk_yaw + self.offset[2]
        target = estimated_yaw + wrap_angle(self.heading - estimated_yaw)
        return np.full(self.horizon, target - self.offset[2])

    def velocity(self, trunk_prediction: np.ndarray) -> VelocityReference:
        """``e = ċ + k c − k goal``: ``a_x = b_y = k``, ``d = k goal``."""
        k = self.gain
        return VelocityReference(np.array([k, 0.0, 0.0, k]), np.full(self.horizon, k * self.goal_true[0]),
                                 np.full(self.horizon, k * self.goal_true[1]))


# ---------------------------------------------------------------------- helpers


def _first_support(lateral: float, turn: float) -> str:
    """The foot that does not move first: step away from the motion side."""
    if abs(lateral) > 1e-6:
        return "right" if lateral > 0.0 else "left"
    if abs(turn) > 1e-6:
        return "right" if turn > 0.0 else "left"
    return "left"


def _fov_half_angle(fov) -> float | None:
    if fov is None:
        return None
    if isinstance(fov, int | float):
        value = float(fov)
    else:
        value = float(getattr(fov, "half_angle", getattr(fov, "phi", math.nan)))
    if not 0.0 < value < math.pi:
        raise InputError(f"FOV half-angle must lie in (0, pi) rad, got {value}")
    return value


def _lookup(subsegment_field, center) -> FieldLookup | None:
    """A :class:`FieldLookup` for grid fields, None for other objects with ``linearization``."""
    try:
        return FieldLookup(subsegment_field, center)
    except (AttributeError, TypeError, ValueError):
        return None


def _inside(subsegment_field, x: float, y: float) -> bool:
    contains = getattr(subsegment_field, "contains", None)
    return True if contains is None else bool(contains(float(x), float(y)))


def _landmark_of(value):
    if value is None:
        return None
    point = np.asarray(value, dtype=float).reshape(-1)
    if point.shape != (2,) or not np.all(np.isfinite(point)):
        raise InputError(f"a landmark is a finite (x, y) pair in m, got {value!r}")
    return (float(point[0]), float(point[1]))


def _per_field(value, fields, attribute: str, convert) -> list:
    """One value per field: each field's own (None), one list entry per field, or one for all.

    A list counts as "one entry per field" when it has one item per field and
    its items are themselves sequences, FOV objects or None (so a single
    landmark ``(x, y)`` is never mistaken for two entries).
    """
    if value is None:
        return [convert(getattr(f, attribute, None)) for f in fields]
    nested = (list, tuple, np.ndarray)
    per_field = (isinstance(value, list | tuple) and len(value) == len(fields)
                 and all(item is None or hasattr(item, "half_angle") or isinstance(item, nested)
                         for item in value))
    if per_field:
        return [convert(item) for item in value]
    return [convert(value)] * len(fields)


def _goal_of(subsegment_field) -> Pose2D:
    goal = getattr(subsegment_field, "goal", None)
    if goal is None:
        raise InputError("a heading field without a goal cannot drive the walk")
    if isinstance(goal, Pose2D):
        return goal
    return Pose2D.from_sequence(goal)


def _perturb_truth(generator: PatternGenerator, process: NoiseProcess | None) -> tuple[bool, bool]:
    """Apply this tick's process noise while walking (none once the stop is requested).

    Returns:
        ``(landed, moved)``: whether a foot touched down at this sample and
        whether the true robot was moved.
    """
    if process is None:
        return False, False
    landed = generator.landed_step()
    if generator.stopping:
        return landed is not None, False
    move = process.perturb_truth(landed is not None)
    if move is not None:
        generator.displace(move.dx, move.dy, move.dyaw, landed if move.feet else None)
    return landed is not None, move is not None


class _Recorder:
    """Accumulates the samples of a walk and builds the :class:`WalkResult`."""

    def __init__(self, generator: PatternGenerator):
        self.generator = generator
        self.states = [self._state()]
        self.jerks: list[np.ndarray] = []
        self.records: list[IterationRecord] = []
        self.subsegments: list[int] = []

    def _state(self) -> np.ndarray:
        g = self.generator
        return np.concatenate([[g.time], g.com_x, g.com_y, g.trunk])

    def add(self, record: IterationRecord, subsegment: int) -> None:
        self.jerks.append(self.generator.last_jerk.copy())
        self.states.append(self._state())
        self.records.append(record)
        self.subsegments.append(subsegment)

    def refresh(self) -> None:
        """Re-record the current sample (the true state was moved by process noise)."""
        self.states[-1] = self._state()

    def result(self, solver: str, status: dict) -> WalkResult:
        g = self.generator
        p = g.parameters
        states = np.asarray(self.states)
        jerks = np.asarray(self.jerks).reshape(-1, 3)
        t = states[:, 0]
        ratio = p.com_height / p.gravity
        com = np.stack([t, states[:, 1], states[:, 4]], axis=1)
        velocity = np.stack([t, states[:, 2], states[:, 5]], axis=1)
        acceleration = np.stack([t, states[:, 3], states[:, 6]], axis=1)
        cop = np.stack([t, states[:, 1] - ratio * states[:, 3], states[:, 4] - ratio * states[:, 6]], axis=1)
        trunk = np.stack([t, wrap_angles(states[:, 7])], axis=1)
        com_jerk = np.stack([t[:-1], jerks[:, 0], jerks[:, 1]], axis=1)
        com_fine, cop_fine = _interpolate(states, jerks, p)
        footsteps = _footsteps(g, float(t[-1]))
        result = WalkResult(
            footsteps=footsteps, com=com, cop=cop, com_velocity=velocity,
            com_acceleration=acceleration, com_jerk=com_jerk, trunk_yaw=trunk,
            com_fine=com_fine, cop_fine=cop_fine, iterations=tuple(self.records),
            subsegment=np.asarray(self.subsegments, dtype=int), parameters=p, solver=solver,
            metrics=dict(status))
        for name in ("com", "cop", "com_velocity", "com_acceleration", "com_jerk", "trunk_yaw",
                     "com_fine", "cop_fine"):
            if not np.all(np.isfinite(getattr(result, name))):
                raise ValueError(f"internal error: non-finite values in WalkResult.{name}")
        return result


def _interpolate(states: np.ndarray, jerks: np.ndarray, parameters: WalkingParameters):
    """CoM and CoP every control period by exact integration of the constant jerks."""
    steps = parameters.interpolation_steps
    local = np.arange(steps) * parameters.control_period
    ratio = parameters.com_height / parameters.gravity
    rows_com, rows_cop = [], []
    for index in range(len(jerks)):
        t0 = states[index, 0]
        x = integrate(states[index, 1:4], jerks[index, 0], local)
        y = integrate(states[index, 4:7], jerks[index, 1], local)
        rows_com.append(np.stack([t0 + local, x[:, 0], y[:, 0]], axis=1))
        rows_cop.append(np.stack([t0 + local, x[:, 0] - ratio * x[:, 2], y[:, 0] - ratio * y[:, 2]], axis=1))
    last = states[-1]
    rows_com.append(np.array([[last[0], last[1], last[4]]]))
    rows_cop.append(np.array([[last[0], last[1] - ratio * last[3], last[4] - ratio * last[6]]]))
    return np.vstack(rows_com), np.vstack(rows_cop)


def _footsteps(generator: PatternGenerator, end_time: float) -> tuple[Footstep, ...]:
    timeline = generator.timeline
    period = generator.parameters.sampling_period
    steps = []
    for step in sorted(generator.known):
        landing = round(timeline.landing_sample(step) * period, 9)
        if landing > end_time + 1e-9:
            continue
        liftoff = timeline.liftoff_sample(step)
        t_end = end_time if liftoff is None else min(round(liftoff * period, 9), end_time)
        x, y, yaw = generator.known[step]
        steps.append(Footstep(step + 1, timeline.side(step), Pose2D(x, y, yaw), landing, t_end))
    return tuple(steps)


# ---------------------------------------------------------------------- simulations


def simulate_constant(velocity: tuple[float, float, float], duration: float, *,
                      start: Pose2D | None = None,
                      parameters: WalkingParameters | None = None,
                      solver: str = mpc.DEFAULT_SOLVER, stop: bool = True, compiled: bool = True,
                      progress: Callable[[float], None] | None = None) -> WalkResult:
    """Walk with a constant robot-frame reference (Herdt's ``HerdtOnline vx vy ω``).

    Args:
        velocity: ``(v_x, v_y, ω)`` in m/s, m/s, rad/s, in the trunk frame.
        duration: Walking time in s before the stop request.
        start: Initial pose (CoM between the feet), default the origin facing x.
        parameters: Walking parameters (HRP-2 defaults).
        solver: QP solver plugin.
        stop: After ``duration``, close the stance and stand in double support.
        compiled: Compile the QP data functions (cached on disk; needs a C compiler).
        progress: Called with the fraction done after each iteration.

    Returns:
        The walk.

    Raises:
        SolverError: A QP failed even with softened constraints.
    """
    parameters = parameters or WalkingParameters()
    start = start if start is not None else Pose2D(0.0, 0.0, 0.0)
    if not duration > 0.0:
        raise InputError(f"duration must be > 0 s, got {duration}")
    vx, vy, wz = (float(v) for v in velocity)
    generator = PatternGenerator(parameters, start, solver, _first_support(vy, wz), compiled=compiled)
    reference = ConstantReference(vx, vy, wz, parameters)
    recorder = _Recorder(generator)
    samples = round(duration / parameters.sampling_period)
    total = samples + (parameters.step_samples * 2 + parameters.final_double_support_samples if stop else 0)
    while generator.iteration < samples:
        recorder.add(generator.step(reference), 0)
        if progress is not None:
            progress(min(generator.iteration / total, 1.0))
    if stop:
        generator.request_stop()
        hold = StopReference(generator.support_yaw(), parameters)
        while not generator.finished:
            stance = generator.final_stance()
            if stance is not None:
                hold.settle_inside(stance)
            recorder.add(generator.step(hold), 0)
            if progress is not None:
                progress(min(generator.iteration / total, 1.0))
    return recorder.result(solver, {})


def simulate(fields: Sequence, start: Pose2D, *, landmark=None, fov=None, speed: float = 0.2,
             parameters: WalkingParameters | None = None, solver: str = mpc.DEFAULT_SOLVER,
             goal_tolerance: float = 0.05, subgoal_tolerance: float = 0.2,
             approach_radius: float = 0.5,
             noise: NoiseModel | LocalizationNoise | None = None, max_duration: float = 120.0,
             compiled: bool = True, progress: Callable[[float], None] | None = None) -> WalkResult:
    """Walk through sub-segment heading fields to the last sub-goal (paper Sec. III-C, IV, V).

    Args:
        fields: One ``visiwalk.planner.field.HeadingField`` per sub-segment, in
            order; each one's ``goal`` is its sub-goal.
        start: Initial pose (CoM between the parallel feet).
        landmark: Landmark ``(x, y)`` (m) kept in the FOV, for every sub-segment,
            or a list with one per field; default: each field's ``landmark``.
        fov: FOV (an object with ``half_angle`` or a half-angle in rad), or a
            list with one per field; default: each field's ``fov``. With a
            landmark, the orientation stage keeps it within ±(φ − margin) of
            the trunk heading.
        speed: Walking speed (m/s) for ``|v*| = 1``.
        parameters: Walking parameters (HRP-2 defaults).
        solver: QP solver plugin.
        goal_tolerance: Distance (m) to the final goal that triggers the stop.
        subgoal_tolerance: Distance (m) to an intermediate sub-goal that switches
            to the next field.
        approach_radius: Within this distance (m) of the final goal the field is
            replaced by the approach reference ``(speed / approach_radius) (goal − c)``
            (see :class:`ApproachReference`); 0 disables it.
        noise: Noise of the loop (:mod:`visiwalk.pg.noise`): measurement noise
            on the estimate used by the references, the FOV bounds and the
            sub-goal tests, and process noise that moves the true robot while
            it walks (not once the stop is requested); a
            :class:`LocalizationNoise` is the ``tick`` model; None: none.
        max_duration: Give up (stop where the robot is) after this time, in s.
        compiled: Compile the QP data functions (cached on disk; needs a C compiler).
        progress: Called with the fraction of ``max_duration`` done.

    Returns:
        The walk; ``metrics`` holds the status ``reached`` (bool),
        ``subsegments_completed`` and ``samples_outside_field``.

    Raises:
        InputError: No fields, or a field without goal, or a bad FOV.
        SolverError: A QP failed even with softened constraints.
    """
    fields = list(fields)
    if not fields:
        raise InputError("simulate needs at least one heading field")
    parameters = parameters or WalkingParameters()
    if not speed > 0.0:
        raise InputError(f"speed must be > 0 m/s, got {speed}")
    goals = [_goal_of(f) for f in fields]
    landmarks = _per_field(landmark, fields, "landmark", _landmark_of)
    half_angles = _per_field(fov, fields, "fov", _fov_half_angle)
    if not _inside(fields[0], start.x, start.y):
        raise InputError(f"start ({start.x:g}, {start.y:g}) lies outside the first heading field")
    if isinstance(noise, LocalizationNoise):
        noise = noise.model()
    process = None if noise is None else noise.start(parameters.sampling_period)

    def estimate_offset(landed: bool = False) -> np.ndarray:
        return np.zeros(3) if process is None else process.estimate(landed)

    centers = []
    for index, subsegment_field in enumerate(fields):
        center = getattr(subsegment_field, "landmark", None)
        if center is None:
            center = landmarks[index] if landmarks[index] is not None else (0.0, 0.0)
        centers.append(center)
    lookups = [_lookup(item, center) for item, center in zip(fields, centers, strict=True)]

    def guidance(index: int, estimate_xy) -> FieldGuidance:
        x, y = float(estimate_xy[0]), float(estimate_xy[1])
        if lookups[index] is not None:
            return lookups[index].guidance(x, y, speed)
        return field_guidance(fields[index].linearization(x, y), centers[index], speed)

    offset = estimate_offset()
    first = guidance(0, start.as_array()[:2] + offset[:2])
    heading_error = wrap_angle(first.heading - start.yaw)
    lateral = first.speed * math.sin(first.direction - start.yaw)
    generator = PatternGenerator(parameters, start, solver, _first_support(lateral, heading_error),
                                 landmark=landmarks[0], fov_half_angle=half_angles[0],
                                 compiled=compiled)
    recorder = _Recorder(generator)
    max_samples = round(max_duration / parameters.sampling_period)
    active = 0
    outside = 0
    approach_heading: float | None = None
    reached = False
    hold: StopReference | None = None
    while not generator.finished:
        if generator.iteration >= max_samples and not generator.stopping:
            generator.request_stop()
        if generator.stopping:
            if hold is None:
                target = np.asarray(goals[-1].xy) - offset[:2] if reached else None
                # At the goal the trunk turns to the goal yaw as far as the hip and
                # FOV limits allow (the feet stay parallel in the final stance).
                yaw = generator.support_yaw()
                if reached:
                    yaw += wrap_angle(goals[-1].yaw - offset[2] - yaw)
                hold = StopReference(yaw, parameters, target)
            stance = generator.final_stance()
            if stance is not None:
                hold.settle_inside(stance)
            recorder.add(generator.step(hold, offset), active)
        else:
            prepared = time.perf_counter()
            estimate = generator.com_xy + offset[:2]
            while active < len(goals) - 1 and math.dist(estimate, goals[active].xy) <= subgoal_tolerance:
                active += 1
                generator.set_landmark(landmarks[active], half_angles[active])
            distance = math.dist(estimate, goals[active].xy)
            final = active == len(goals) - 1
            if final and distance <= goal_tolerance:
                reached = True
                generator.request_stop()
                continue
            if final and distance <= approach_radius:
                reference = ApproachReference(goals[active].xy, estimate, speed / approach_radius,
                                              landmarks[active], offset, parameters.horizon,
                                              approach_heading)
                approach_heading = reference.heading
            else:
                if not _inside(fields[active], *estimate):
                    outside += 1
                reference = FieldReference(guidance(active, estimate), offset, parameters.horizon)
            recorder.add(generator.step(reference, offset, time.perf_counter() - prepared), active)
        if progress is not None:
            progress(min(generator.iteration / max_samples, 1.0))
        landed, moved = _perturb_truth(generator, process)
        if moved:
            recorder.refresh()
        offset = estimate_offset(landed)
    result = recorder.result(solver, {"reached": reached, "subsegments_completed": active + int(reached),
                                      "samples_outside_field": outside})
    return result
