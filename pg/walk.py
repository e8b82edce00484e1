"""Closed-loop walking simulations: constant references and heading fields.

:func:`simulate` walks through a list of sub-segment heading fields (paper
Sec. III-C, IV): at every sample the field is linearised at the grid node
nearest the (estimated) CoM, the orientation QP keeps the landmark in the
field of view, the position QP places the footsteps; the next sub-segment
starts when its sub-goal is reached within a tolerance, and the walk stops
in double support at the final goal. :func:`simulate_constant` is the
generator alone with a constant robot-frame reference ``(v_x, v_y, ω)``.
Both take a :class:`SimulationSettings` and return a
:class:`~visiwalk.pg.result.WalkResult`.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from visiwalk.errors import InputError
from visiwalk.maps.types import Pose2D, bearing, wrap_angle
from visiwalk.pg.generator import PatternGenerator
from visiwalk.pg.noise import LocalizationNoise, NoiseModel, NoiseProcess
from visiwalk.pg.obstacles import ObstacleAvoidance
from visiwalk.pg.parameters import WalkingParameters
from visiwalk.pg.qp import DEFAULT_SOLVER
from visiwalk.pg.recorder import WalkRecorder
from visiwalk.pg.reference import (
    ApproachReference,
    ConstantReference,
    FieldGuidance,
    FieldLookup,
    FieldReference,
    GoalTurnReference,
    GuidanceField,
    StopReference,
    turning_guidance,
)
from visiwalk.pg.result import WalkResult

Progress = Callable[[float], None]

logger = logging.getLogger(__name__)

_NO_OFFSET = np.zeros(3)
_NO_OFFSET.flags.writeable = False


@dataclass(frozen=True)
class SimulationSettings:
    """How a walk is simulated.

    Attributes:
        parameters: Walking parameters (HRP-2 defaults).
        solver: QP solver plugin (see :data:`visiwalk.pg.qp.SOLVER_OPTIONS`).
        compiled: Compile the QP data functions (cached on disk; needs a C compiler).
        speed: Walking speed (m/s) for ``|v*| = 1`` (field walks).
        goal_tolerance: Distance (m) to the final goal that triggers the stop.
        subgoal_tolerance: Distance (m) to an intermediate sub-goal that switches
            to the next field.
        approach_radius: Within this distance (m) of the final goal the field is
            replaced by the approach reference ``(speed / approach_radius) (goal − c)``
            (see :class:`~visiwalk.pg.reference.ApproachReference`); 0 disables it.
        noise: Noise of the loop (:mod:`visiwalk.pg.noise`): measurement noise
            on the estimate used by the references, the FOV bounds and the
            sub-goal tests, and process noise that moves the true robot while
            it walks (not once the stop is requested); a
            :class:`~visiwalk.pg.noise.LocalizationNoise` is the ``tick`` model; None: none.
        max_duration: Give up (stop where the robot is) after this time, in s.
        obstacles: Obstacles the footsteps and the CoM keep away from
            (:class:`~visiwalk.pg.obstacles.ObstacleAvoidance`, e.g. ``for_map``);
            None: the MPC knows no obstacle.
        goal_yaw_tolerance: At the goal the robot turns on the spot until its
            trunk and its last two footsteps are within this yaw (rad) of the goal
            yaw (estimated frame), then closes the stance with the feet parallel
            at that yaw.
        full_speed_error: Heading error (rad, field heading − estimated trunk
            yaw) up to which the field's speed is followed in full.
        turn_in_place_error: Heading error (rad) from which the robot stops
            translating and turns on the spot (linear slow-down in between; see
            :func:`~visiwalk.pg.reference.speed_factor`).
        monitor: Reactive recovery hook (field walks), called before every
            walking iteration with ``(t, estimated pose, active sub-segment index
            in the current chain)``; it returns None to go on, or a fresh chain of
            heading fields (the first one containing the estimate) that replaces
            the remaining ones from this sample on. Recorded sub-segment indices
            count every chain's fields in order (the first chain's, then the
            second's, ...). Not called during the final turn at the goal.
    """

    parameters: WalkingParameters = field(default_factory=WalkingParameters)
    solver: str = DEFAULT_SOLVER
    compiled: bool = True
    speed: float = 0.2
    goal_tolerance: float = 0.05
    subgoal_tolerance: float = 0.2
    approach_radius: float = 0.5
    noise: NoiseModel | LocalizationNoise | None = None
    max_duration: float = 120.0
    obstacles: ObstacleAvoidance | None = None
    goal_yaw_tolerance: float = 0.05
    full_speed_error: float = 0.25
    turn_in_place_error: float = 0.6
    monitor: Callable[[float, Pose2D, int], Sequence[GuidanceField] | None] | None = None

    def __post_init__(self) -> None:
        if not (math.isfinite(self.speed) and self.speed > 0.0):
            raise InputError(f"speed must be > 0 m/s, got {self.speed}")
        for name in ("goal_tolerance", "subgoal_tolerance", "approach_radius"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise InputError(f"{name} must be a finite number >= 0 m, got {value}")
        if not (math.isfinite(self.max_duration) and self.max_duration > 0.0):
            raise InputError(f"max_duration must be a finite number > 0 s, got {self.max_duration}")
        if not (math.isfinite(self.goal_yaw_tolerance) and self.goal_yaw_tolerance > 0.0):
            raise InputError(f"goal_yaw_tolerance must be > 0 rad, got {self.goal_yaw_tolerance}")
        if not 0.0 <= self.full_speed_error < self.turn_in_place_error:
            raise InputError("0 <= full_speed_error < turn_in_place_error is required, got "
                             f"{self.full_speed_error} and {self.turn_in_place_error}")


def _first_support(lateral: float, turn: float) -> str:
    """The foot that does not move first: step away from the motion side."""
    if abs(lateral) > 1e-6:
        return "right" if lateral > 0.0 else "left"
    if abs(turn) > 1e-6:
        return "right" if turn > 0.0 else "left"
    return "left"


def _report(progress: Progress | None, generator: PatternGenerator, total: int) -> None:
    if progress is not None:
        progress(min(generator.iteration / total, 1.0))


def simulate_constant(velocity: tuple[float, float, float], duration: float, *,
                      start: Pose2D | None = None, settings: SimulationSettings | None = None,
                      stop: bool = True, progress: Progress | None = None) -> WalkResult:
    """Walk with a constant robot-frame reference (Herdt's ``HerdtOnline vx vy ω``).

    Args:
        velocity: ``(v_x, v_y, ω)`` in m/s, m/s, rad/s, in the trunk frame.
        duration: Walking time in s before the stop request.
        start: Initial pose (CoM between the feet), default the origin facing x.
        settings: Parameters, solver, compilation and obstacles (the field-walk settings are unused).
        stop: After ``duration``, close the stance and stand in double support.
        progress: Called with the fraction done after each iteration.

    Returns:
        The walk (``stats.reached`` None: a constant walk has no goal).

    Raises:
        InputError: A duration that is not > 0.
        SolverError: A QP failed even with softened constraints.
    """
    settings = settings or SimulationSettings()
    parameters = settings.parameters
    start = start if start is not None else Pose2D(0.0, 0.0, 0.0)
    if not duration > 0.0:
        raise InputError(f"duration must be > 0 s, got {duration}")
    vx, vy, wz = (float(v) for v in velocity)
    generator = PatternGenerator(parameters, start, settings.solver, _first_support(vy, wz),
                                 compiled=settings.compiled, obstacles=settings.obstacles)
    reference = ConstantReference(vx, vy, wz, parameters)
    recorder = WalkRecorder(generator)
    samples = round(duration / parameters.sampling_period)
    total = samples + (parameters.step_samples * 2 + parameters.final_double_support_samples if stop else 0)
    while generator.iteration < samples:
        generator.advance(reference)
        recorder.add(0)
        _report(progress, generator, total)
    if stop:
        generator.request_stop()
        hold = StopReference(generator.support_yaw(), parameters)
        while not generator.finished:
            stance = None if hold.settled else generator.final_stance()
            if stance is not None:
                hold.settle_inside(stance)
            generator.advance(hold)
            recorder.add(0)
            _report(progress, generator, total)
    return recorder.result(settings.solver)


class _FieldWalk:
    """The closed loop of :func:`simulate`: which field, which reference, when to stop."""

    def __init__(self, fields: list[GuidanceField], start: Pose2D, settings: SimulationSettings):
        self.settings = settings
        self.parameters = settings.parameters
        self._set_chain(fields)
        noise = settings.noise.model() if isinstance(settings.noise, LocalizationNoise) else settings.noise
        self.process: NoiseProcess | None = None if noise is None else noise.start(
            self.parameters.sampling_period)
        self.offset = self._estimate(False)
        first = self.guidance(0, start.as_array()[:2] + self.offset[:2])
        heading_error = wrap_angle(first.heading - start.yaw)
        lateral = first.speed * math.sin(first.direction - start.yaw)
        self.generator = PatternGenerator(self.parameters, start, settings.solver,
                                          _first_support(lateral, heading_error),
                                          landmark=self.landmarks[0], fov_half_angle=self.half_angles[0],
                                          compiled=settings.compiled, obstacles=settings.obstacles)
        self.recorder = WalkRecorder(self.generator)
        self.active = 0
        self.segment_offset = 0  # fields of the earlier chains (reactive recovery)
        self.all_landmarks = list(self.landmarks)
        self.outside = 0
        self.reached = False
        self.approach_heading: float | None = None
        self.turning = False
        self.turn_start: float | None = None
        self.turn_target: tuple[float, float, float] | None = None
        self.turn_offset_sum: np.ndarray | None = None  # running sum of the goal turn's estimate errors
        self.turn_samples = 0
        self.hold: StopReference | None = None

    def _set_chain(self, fields: list[GuidanceField]) -> None:
        """Take ``fields`` as the chain to follow: their goals, landmarks, FOV half angles, lookups."""
        self.fields = fields
        self.goals = [item.goal for item in fields]
        self.landmarks = [(float(item.landmark[0]), float(item.landmark[1])) for item in fields]
        self.half_angles = [float(item.fov.half_angle) for item in fields]
        self.lookups = [FieldLookup(item) for item in fields]

    def guidance(self, index: int, estimate_xy) -> FieldGuidance:
        """The field ``index`` near an estimated position."""
        return self.lookups[index].guidance(float(estimate_xy[0]), float(estimate_xy[1]), self.settings.speed)

    def run(self, progress: Progress | None) -> WalkResult:
        """Walk until standing in the final stance (at the goal or after ``max_duration``)."""
        generator = self.generator
        max_samples = round(self.settings.max_duration / self.parameters.sampling_period)
        while not generator.finished:
            if generator.iteration >= max_samples and not generator.stopping:
                generator.request_stop()
            if generator.stopping:
                self._stop_iteration()
            elif not self._walk_iteration():
                continue  # the stop was just requested at the goal: same estimate, stop iteration
            _report(progress, generator, max_samples)
            if logger.isEnabledFor(logging.DEBUG):
                self._log_iteration()
            landed, moved = self._perturb_truth()
            if moved:
                self.recorder.refresh()
            self.offset = self._estimate(landed)
        return self.recorder.result(self.settings.solver, reached=self.reached,
                                    subsegments_completed=self.active + int(self.reached),
                                    samples_outside_field=self.outside, landmarks=self.all_landmarks,
                                    goal_turn_start_s=self.turn_start)

    def _aligned_with_goal(self) -> bool:
        """Whether the trunk and the last two footsteps are within the yaw tolerance of the goal yaw.

        Before the turn the goal yaw is the estimate's; during the turn, the
        target averaged over the turn (true frame, see :meth:`_goal_turn`), so
        that one noisy estimate cannot make the test pass.
        """
        generator = self.generator
        held = self.turn_target
        goal_yaw = held[2] if held is not None else self.goals[-1].yaw - self.offset[2]
        landed = [step for step in generator.known
                  if generator.timeline.landing_sample(step) <= generator.iteration]
        yaws = [generator.known[step][2] for step in sorted(landed)[-2:]] + [float(generator.trunk[0])]
        return all(abs(wrap_angle(goal_yaw - yaw)) <= self.settings.goal_yaw_tolerance for yaw in yaws)

    def _goal_turn(self) -> GoalTurnReference:
        """The turn on the spot at the goal (the landmark is released if the goal yaw cannot see it)."""
        goal = self.goals[-1]
        if not self.turning:
            self.turning = True
            self.turn_start = self.generator.time
            landmark, half_angle = self.landmarks[-1], self.half_angles[-1]
            visible = abs(bearing(goal.xy, goal.yaw, landmark)) <= half_angle - self.parameters.fov_margin
            if not visible:
                self.generator.set_landmark(None, None)
            self.turn_offset_sum = None
            self.turn_samples = 0
        # Standing at the goal, the robot averages its localisation: the goal in
        # the true frame is the goal minus the mean estimate error of the turn so far
        # (a running sum, added in the order np.mean adds the rows of axis 0).
        if self.turn_offset_sum is None:
            self.turn_offset_sum = np.array(self.offset, dtype=float)
        else:
            self.turn_offset_sum += self.offset
        self.turn_samples += 1
        mean = self.turn_offset_sum / self.turn_samples
        self.turn_target = (goal.x - mean[0], goal.y - mean[1], goal.yaw - mean[2])
        gain = self.settings.speed / max(self.settings.approach_radius, self.settings.goal_tolerance, 1e-3)
        x, y, yaw = self.turn_target
        return GoalTurnReference(Pose2D(x, y, yaw), gain, np.zeros(3), self.parameters.horizon)

    def _log_iteration(self) -> None:
        """``-vv`` detail of the last MPC iteration: time, mode, CoM, solve times and status."""
        if not self.generator.log.rows:
            return
        record = self.generator.log.record()
        logger.debug(
            "MPC %d t=%.2f s %s sub-segment %d CoM (%.3f, %.3f) m, QP orientation %.2f ms %s, "
            "position %.2f ms %s%s, iteration %.2f ms",
            record.iteration, record.time, record.mode, self.active, self.generator.com_x[0],
            self.generator.com_y[0], 1e3 * record.orientation.solve_time, record.orientation.status,
            1e3 * record.position.solve_time, record.position.status,
            " (softened)" if record.position.softened or record.orientation.softened else "",
            1e3 * record.total_time,
        )

    def _estimate(self, landed: bool) -> np.ndarray:
        """Localisation error (estimated − true) for the coming iteration (read only without noise)."""
        return _NO_OFFSET if self.process is None else self.process.estimate(landed)

    def _perturb_truth(self) -> tuple[bool, bool]:
        """Apply this tick's process noise while walking (none once the stop is requested).

        Returns:
            ``(landed, moved)``: whether a foot touched down at this sample and
            whether the true robot was moved.
        """
        if self.process is None:
            return False, False
        generator = self.generator
        landed = generator.landed_step()
        if generator.stopping:
            return landed is not None, False
        move = self.process.perturb_truth(landed is not None)
        if move is not None:
            generator.displace(move.dx, move.dy, move.dyaw, landed if move.feet else None)
        return landed is not None, move is not None

    def _stop_iteration(self) -> None:
        generator = self.generator
        if self.hold is None:
            goal = self.goals[-1]
            if self.turn_target is not None:  # true frame, averaged over the goal turn
                goal_x, goal_y, goal_yaw = self.turn_target
            else:
                goal_x, goal_y, goal_yaw = (goal.x - self.offset[0], goal.y - self.offset[1],
                                            goal.yaw - self.offset[2])
            target = np.array([goal_x, goal_y]) if self.reached else None
            # At the goal the trunk turns to the goal yaw as far as the hip and
            # FOV limits allow (the feet stay parallel in the final stance).
            yaw = generator.support_yaw()
            if self.reached:
                yaw += wrap_angle(goal_yaw - yaw)
            self.hold = StopReference(yaw, self.parameters, target)
        stance = None if self.hold.settled else generator.final_stance()
        if stance is not None:
            self.hold.settle_inside(stance)
        generator.advance(self.hold, self.offset)
        self.recorder.add(self.segment_offset + self.active)

    def _walk_iteration(self) -> bool:
        """One iteration on the active field; False (nothing run) when the goal is reached.

        The estimate is kept as two floats (``true + offset``, the sums numpy
        would form): distances, field tests and lookups read them directly.
        """
        generator = self.generator
        settings = self.settings
        prepared = time.perf_counter()
        offset_x, offset_y, offset_yaw = self.offset.tolist()
        estimate = (generator.com_x.item(0) + offset_x, generator.com_y.item(0) + offset_y)
        if settings.monitor is not None and not self.turning:
            pose = Pose2D(estimate[0], estimate[1], generator.trunk.item(0) + offset_yaw)
            fresh = settings.monitor(generator.time, pose, self.active)
            if fresh:
                self._follow(list(fresh))
        goals = self.goals
        while self.active < len(goals) - 1 and math.dist(estimate, goals[self.active].xy) <= \
                settings.subgoal_tolerance:
            self.active += 1
            generator.set_landmark(self.landmarks[self.active], self.half_angles[self.active])
            logger.info("walk: sub-goal %d reached at t = %.2f s, next sub-segment %d", self.active - 1,
                        generator.iteration * self.parameters.sampling_period, self.active)
        active = self.active
        distance = math.dist(estimate, goals[active].xy)
        final = active == len(goals) - 1
        if final and (self.turning or distance <= settings.goal_tolerance):
            if self._aligned_with_goal():
                self.reached = True
                generator.request_stop()
                return False
            reference = self._goal_turn()
        elif final and distance <= settings.approach_radius:
            reference = ApproachReference(goals[active].xy, np.array(estimate),
                                          settings.speed / settings.approach_radius,
                                          self.landmarks[active], self.offset, self.parameters.horizon,
                                          self.approach_heading)
            self.approach_heading = reference.heading
        else:
            if not self.fields[active].contains(*estimate):
                self.outside += 1
            guidance = self.lookups[active].guidance(estimate[0], estimate[1], settings.speed)
            error = wrap_angle(guidance.heading - (generator.trunk.item(0) + offset_yaw))
            guidance = turning_guidance(guidance, error, settings.full_speed_error,
                                        settings.turn_in_place_error)
            reference = FieldReference(guidance, self.offset, self.parameters.horizon)
        generator.advance(reference, self.offset, time.perf_counter() - prepared)
        self.recorder.add(self.segment_offset + active)
        return True

    def _follow(self, fields: list[GuidanceField]) -> None:
        """Replace the remaining chain of fields by a fresh one (the monitor replanned)."""
        self.segment_offset += len(self.fields)
        self._set_chain(fields)
        self.all_landmarks += self.landmarks
        self.active = 0
        self.approach_heading = None
        self.generator.set_landmark(self.landmarks[0], self.half_angles[0])
        logger.info("walk: replanned at t = %.2f s, %d new sub-segment(s)", self.generator.time, len(fields))


def simulate(fields: Sequence[GuidanceField], start: Pose2D, settings: SimulationSettings | None = None, *,
             progress: Progress | None = None) -> WalkResult:
    """Walk through sub-segment heading fields to the last sub-goal (paper Sec. III-C, IV, V).

    Each field's ``landmark`` is kept within ±(φ − margin) of the trunk
    heading, φ its ``fov.half_angle``, while the field is active.

    Args:
        fields: One heading field per sub-segment (:class:`~visiwalk.pg.reference.GuidanceField`,
            e.g. ``visiwalk.planner.field.HeadingField``), in order; each one's
            ``goal`` is its sub-goal.
        start: Initial pose (CoM between the parallel feet).
        settings: Parameters, solver, speed, tolerances, noise, time limit.
        progress: Called with the fraction of ``max_duration`` done.

    Returns:
        The walk; ``stats`` has ``reached``, ``subsegments_completed``,
        ``samples_outside_field`` and ``max_abs_bearing_rad``.

    Raises:
        InputError: No fields, an object that is not a heading field, a start
            outside the first field or a bad FOV.
        SolverError: A QP failed even with softened constraints.
    """
    settings = settings or SimulationSettings()
    fields = list(fields)
    if not fields:
        raise InputError("simulate needs at least one heading field")
    for index, item in enumerate(fields):
        if not isinstance(item, GuidanceField):
            raise InputError(f"fields[{index}] is not a heading field "
                             "(see visiwalk.pg.reference.GuidanceField)")
        if not 0.0 < float(item.fov.half_angle) < math.pi:
            raise InputError(f"FOV half-angle must lie in (0, pi) rad, got {item.fov.half_angle}")
    if not fields[0].contains(start.x, start.y):
        raise InputError(f"start ({start.x:g}, {start.y:g}) lies outside the first heading field")
    return _FieldWalk(fields, start, settings).run(progress)
