"""The closed-loop walking pattern generator: one MPC iteration per sample ``T``.

Each iteration (at sample ``k``) freezes footsteps about to land, lays out
the support of the predicted samples, solves the orientation QP (trunk and
footstep yaws), then the position QP (CoM jerks and footstep positions),
and applies the first jerks. A failed QP is re-solved once with softened
constraints (reported in the iteration record); if that fails too,
:class:`visiwalk.errors.SolverError` is raised.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from visiwalk.errors import SolverError
from visiwalk.maps.types import Pose2D
from visiwalk.pg import formulation
from visiwalk.pg.feet import closing_foot, double_support_region, initial_feet, other_side, side_sign
from visiwalk.pg.lipm import PredictionMatrices, center_of_pressure, transition_matrices
from visiwalk.pg.obstacles import ObstacleAvoidance, closing_offset
from visiwalk.pg.orientation import hip_blend_matrices, hip_bounds
from visiwalk.pg.parameters import WalkingParameters
from visiwalk.pg.qp import DEFAULT_SOLVER, INFINITY, ParametricQP, Solution
from visiwalk.pg.reference import ReferenceSource, VelocityReference
from visiwalk.pg.support import NO_STEP, HorizonLayout, SupportTimeline, horizon_layout


@dataclass(frozen=True)
class SolveRecord:
    """Summary of one QP solve kept per iteration (times in s)."""

    build_time: float
    solve_time: float
    status: str
    found: bool
    softened: bool


@dataclass(frozen=True)
class IterationRecord:
    """Everything measured in one MPC iteration.

    Attributes:
        iteration: Sample index ``k``.
        time: ``k T`` in s.
        mode: Reference mode ("constant", "nonholonomic", "lateral", "rotation", "stop").
        orientation: The orientation QP solve.
        position: The position QP solve.
        reference_time: Time spent computing references and layouts, in s.
        total_time: Wall time of the whole iteration, in s.
        heading_reference: Trunk yaw target of the first predicted sample, rad
            (true frame, unwrapped near the trunk yaw).
    """

    iteration: int
    time: float
    mode: str
    orientation: SolveRecord
    position: SolveRecord
    reference_time: float
    total_time: float
    heading_reference: float = math.nan


def _record(solution: Solution, previous: Solution | None) -> SolveRecord:
    build, solve = solution.build_time, solution.solve_time
    status = solution.status
    if previous is not None:
        build += previous.build_time
        solve += previous.solve_time
        status = f"softened after {previous.status}: {solution.status}"
    return SolveRecord(build, solve, status, solution.found, solution.softened)


@dataclass(frozen=True)
class _HorizonSupport:
    """Support of the predicted samples at one iteration, as the QPs need it.

    Attributes:
        layout: Supports and footstep slots of the horizon.
        center: (N, 2) CoP centre of the known supports (m).
        fixed_yaw: (N,) yaw of the known supports, 0 on slot samples (rad).
        half_width: (N,) half width of the CoP region (m).
        hip_low: (N,) lower hip bound before the blend shrink (rad).
        hip_high: (N,) upper hip bound (rad).
        closing: ``(begin, end, slot, lateral)`` final-stance runs around a free slot.
        slot_steps: Step index of each footstep slot.
        previous: ``(x, y, yaw)`` of the known step before slot 0.
    """

    layout: HorizonLayout
    center: np.ndarray
    fixed_yaw: np.ndarray
    half_width: np.ndarray
    hip_low: np.ndarray
    hip_high: np.ndarray
    closing: tuple
    slot_steps: tuple[int, int]
    previous: tuple[float, float, float]


class PatternGenerator:
    """Herdt MPC with automatic footstep placement and a decoupled orientation stage.

    Args:
        parameters: Walking parameters.
        start: Initial pose: CoM above the middle of the feet, feet parallel.
        solver: CasADi conic plugin (see :data:`visiwalk.pg.qp.SOLVER_OPTIONS`).
        first_support: Side of the first single-support foot.
        landmark: Landmark to keep in the field of view (m), or None.
        fov_half_angle: FOV half-angle φ (rad) for ``landmark``.
        compiled: Compile the QP data functions (C code generation, cached on disk).
        obstacles: Obstacles to keep the footsteps and the CoM away from
            (:mod:`visiwalk.pg.obstacles`); None: the position QP has no region rows.
    """

    def __init__(self, parameters: WalkingParameters, start: Pose2D,
                 solver: str = DEFAULT_SOLVER, first_support: str = "left",
                 landmark=None, fov_half_angle: float | None = None, compiled: bool = True,
                 obstacles: ObstacleAvoidance | None = None):
        if first_support not in ("left", "right"):
            raise ValueError(f"first_support must be 'left' or 'right', got {first_support!r}")
        self.parameters = parameters
        self.solver = solver
        self.compiled = compiled
        n = parameters.horizon
        self.horizon = n
        # One stateful QP per generator (buffers, warm start) over shared compiled functions.
        self.regions = None if obstacles is None else obstacles.start()
        regions = {} if self.regions is None else {"regions": True}  # no keyword without regions
        self.position_qp = formulation.position_qp(parameters, solver, compiled, **regions)
        self.orientation_qp = formulation.orientation_qp(parameters, solver, compiled)
        self._softened: dict[tuple[str, object], ParametricQP] = {}
        self.prediction = PredictionMatrices.build(parameters.sampling_period, n,
                                                   parameters.com_height, parameters.gravity)
        self.state_matrix, self.control_vector = transition_matrices(parameters.sampling_period)
        self.landmark = None if landmark is None else np.asarray(landmark, dtype=float)
        self.fov_half_angle = fov_half_angle
        if self.landmark is not None and fov_half_angle is None:
            raise ValueError("a landmark needs fov_half_angle")
        self.timeline = SupportTimeline(parameters.initial_double_support_samples,
                                        parameters.step_samples, first_support)
        self.iteration = 0
        self.com_x = np.array([start.x, 0.0, 0.0])
        self.com_y = np.array([start.y, 0.0, 0.0])
        self.trunk = np.array([start.yaw, 0.0, 0.0])
        feet = initial_feet(parameters, start.xy, start.yaw)
        self.known: dict[int, tuple[float, float, float]] = {
            0: (*feet[first_support], start.yaw), -1: (*feet[other_side(first_support)], start.yaw)}
        self.last_slots: dict[int, tuple[float, float, float]] = {}
        self.predicted_xy = np.tile([start.x, start.y], (n, 1))
        self.stop_sample: int | None = None
        self.last_jerk = np.zeros(3)
        self._half_width = np.full(n, parameters.cop_half_width)
        both = hip_bounds(None, parameters.hip_yaw_min, parameters.hip_yaw_max)
        self._hip_both = (np.full(n, both[0]), np.full(n, both[1]))
        self._fov_points = np.zeros((n, 2))
        self._fov_angle = np.zeros(n)
        self._position_views = formulation.position_layout(n, self.regions is not None).views(
            self.position_qp.parameters)
        self._orientation_views = formulation.orientation_layout(n).views(self.orientation_qp.parameters)
        # constant over the walk: written once into the (in-place updated) parameter buffer
        self._position_views["half_length"][:] = parameters.cop_half_length

    # ------------------------------------------------------------------ state

    @property
    def time(self) -> float:
        """Current time ``k T`` in s."""
        return round(self.iteration * self.parameters.sampling_period, 9)

    @property
    def com_xy(self) -> np.ndarray:
        """Current CoM position (m)."""
        return np.array([self.com_x[0], self.com_y[0]])

    @property
    def cop_xy(self) -> np.ndarray:
        """Current CoP ``c − (h/g) c̈`` (m)."""
        p = self.parameters
        return np.array([center_of_pressure(self.com_x[0], self.com_x[2], p.com_height, p.gravity),
                         center_of_pressure(self.com_y[0], self.com_y[2], p.com_height, p.gravity)])

    @property
    def stopping(self) -> bool:
        """Whether a stop was requested."""
        return self.timeline.closing_step is not None

    @property
    def finished(self) -> bool:
        """Whether the robot stands in the final double support long enough."""
        return self.stop_sample is not None and self.iteration >= self.stop_sample

    def request_stop(self) -> None:
        """Close the stance: one more free footstep, then the closing step beside it.

        The free footstep is placed by the QP to stop the CoM; double support
        follows the closing step. During the initial double support the robot simply stays in it.
        """
        if self.stopping:
            return
        if self.iteration < self.timeline.double_support_samples:
            closing = 0
            settle_from = self.iteration
        else:
            # The last free step must still be optimised after the request: skip
            # the steps that are known or about to be frozen.
            threshold = max(self.parameters.freeze_samples, 1)
            free = 1
            while free in self.known or self.timeline.landing_sample(free) - self.iteration < threshold:
                free += 1
            closing = free + 1
            settle_from = self.timeline.landing_sample(closing)
        self.timeline = self.timeline.with_closing_step(closing)
        self.stop_sample = max(settle_from, self.iteration) + self.parameters.final_double_support_samples
        self._pin_closing_step()

    def _pin_closing_step(self) -> None:
        closing = self.timeline.closing_step
        if closing is None or closing in self.known or closing - 1 not in self.known:
            return
        previous = self.known[closing - 1]
        xy = closing_foot(self.parameters, previous[:2], previous[2], self.timeline.side(closing))
        self.known[closing] = (float(xy[0]), float(xy[1]), previous[2])

    def final_stance(self):
        """The CoP region of the final double support once the closing step is pinned, else None."""
        closing = self.timeline.closing_step
        if closing is None or closing not in self.known:
            return None
        a, b = self.known[closing - 1], self.known[closing]
        left, right = (a, b) if self.timeline.side(closing - 1) == "left" else (b, a)
        return double_support_region(self.parameters, left[:2], right[:2], a[2])

    def set_landmark(self, landmark, fov_half_angle: float | None) -> None:
        """Change the landmark kept in view (None: no FOV constraint)."""
        if landmark is not None and fov_half_angle is None:
            raise ValueError("a landmark needs fov_half_angle")
        self.landmark = None if landmark is None else np.asarray(landmark, dtype=float)
        self.fov_half_angle = fov_half_angle

    def support_yaw(self) -> float:
        """Yaw (rad, unwrapped) of the current support foot (the closing one when stopping)."""
        steps, _ = self.timeline.phase(self.iteration)
        return self.known[steps[1] if steps[1] != NO_STEP else steps[0]][2]

    # ------------------------------------------------------------------ process noise

    def landed_step(self) -> int | None:
        """The step that touched down at the current sample, None if none did."""
        steps, _ = self.timeline.phase(self.iteration)
        step = steps[1] if steps[1] != NO_STEP else steps[0]
        if step >= 1 and self.timeline.landing_sample(step) == self.iteration:
            return step
        return None

    def displace(self, dx: float, dy: float, dyaw: float = 0.0, from_step: int | None = None) -> None:
        """Move the true robot (process noise): the CoM by ``(dx, dy)`` m, the trunk by ``dyaw`` rad.

        With ``from_step``, footstep ``from_step`` and every known or planned
        footstep after it move too (translated, and turned by ``dyaw`` about
        their own centres): the robot slid on the floor as a whole. Velocities
        and accelerations are kept.
        """
        self.com_x[0] += dx
        self.com_y[0] += dy
        self.trunk[0] += dyaw
        self.predicted_xy += (dx, dy)
        if from_step is None:
            return
        for steps in (self.known, self.last_slots):
            for step, (x, y, yaw) in list(steps.items()):
                if step >= from_step:
                    steps[step] = (x + dx, y + dy, yaw + dyaw)

    # ------------------------------------------------------------------ iteration

    def _freeze(self) -> None:
        """Footsteps landing in fewer than ``freeze_samples`` become known."""
        threshold = max(self.parameters.freeze_samples, 1)
        closing = self.timeline.closing_step
        step = 1
        while step in self.known:
            step += 1
        while self.timeline.landing_sample(step) - self.iteration < threshold:
            if closing is not None and step >= closing:
                break
            previous = self.known[step - 1]
            fallback = closing_foot(self.parameters, previous[:2], previous[2], self.timeline.side(step))
            self.known[step] = self.last_slots.get(step, (float(fallback[0]), float(fallback[1]),
                                                          previous[2]))
            step += 1
        self._pin_closing_step()

    def _support_geometry(self, layout):
        """Per-sample known CoP centre, yaw and half width, hip bounds, closing segments.

        The half length is the same at every sample (written once in ``__init__``).
        """
        p = self.parameters
        n = self.horizon
        center = np.zeros((n, 2))
        yaw = np.zeros(n)
        half_width = self._half_width.copy()
        # double support (and both legs' limits): the intersection of the two windows
        hip_low = self._hip_both[0].copy()
        hip_high = self._hip_both[1].copy()
        closing = []
        for begin, end, (first, second) in layout.segments:
            if second != NO_STEP and second not in self.known:
                # final stance around a free footstep: hull centre offset by half the
                # feet distance towards the closing foot, set once the slot yaw is known
                half_width[begin:end] = p.cop_half_width + p.foot_separation / 2.0
                slot = first - int(layout.slot_step[0])
                lateral = side_sign(self.timeline.side(second)) * p.foot_separation / 2.0
                closing.append((begin, end, slot, lateral))
            elif second == NO_STEP:
                if not p.hip_limits_both_legs:
                    hip_low[begin:end], hip_high[begin:end] = hip_bounds(
                        self.timeline.side(first), p.hip_yaw_min, p.hip_yaw_max)
                if first in self.known:
                    foot = self.known[first]
                    center[begin:end] = foot[:2]
                    yaw[begin:end] = foot[2]
            else:
                a, b = self.known[first], self.known[second]
                center[begin:end] = ((a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0)
                yaw[begin:end] = a[2]
                half_width[begin:end] = p.cop_half_width + math.hypot(a[0] - b[0], a[1] - b[1]) / 2.0
        return center, yaw, half_width, hip_low, hip_high, closing

    def _hip_blend(self, layout):
        """Blend of the footstep yaws the hip window is centred on (see :func:`hip_blend_matrices`).

        Returns:
            ``(coefficients, q, select, shrink)``: the blend is ``coefficients q
            + select Θ_F`` (``select`` flattened column-wise, as the QP's
            ``select``); ``shrink`` (rad) is what the window loses at each sample.
        """
        limit = self.parameters.feet_yaw_step_max
        timeline = self.timeline
        first_slot = int(layout.slot_step[0])
        closing = timeline.closing_step
        known = self.known
        no_slot = (0.0, 0.0)
        slot_select = ((1.0, 0.0), (0.0, 1.0))
        structure = []
        values = []
        for begin, end, (first, second) in layout.segments:
            # the support is a known step or a used slot (see horizon_layout)
            if first in known:
                support, support_select = known[first][2], no_slot
            else:
                support, support_select = 0.0, slot_select[first - first_slot]
            if second != NO_STEP:
                structure.append((begin, end, None, support_select, no_slot, no_slot))
                values += (support, 0.0, 0.0)
                continue
            if first - 1 in known:  # previous minus support, clipped when both are known
                previous = known[first - 1][2] - support
                if support_select is no_slot:
                    previous = min(max(previous, -limit), limit)
                previous_select = (-support_select[0], -support_select[1])
            else:
                previous = -support
                other = slot_select[first - 1 - first_slot]
                previous_select = (other[0] - support_select[0], other[1] - support_select[1])
            following_slot = first + 1 - first_slot
            if closing is not None and first + 1 >= closing:
                following, following_select = 0.0, no_slot  # the closing foot lands parallel
            elif first + 1 in known:
                following = min(max(known[first + 1][2] - support, -limit), limit)
                following_select = no_slot
            elif following_slot in (0, 1) and layout.slot_used[following_slot]:
                other = slot_select[following_slot]
                following = -support
                following_select = (other[0] - support_select[0], other[1] - support_select[1])
            else:  # beyond the previewed steps: keep turning as from y_{j-1} to y_j
                following = -previous
                following_select = (-previous_select[0], -previous_select[1])
            start = timeline.double_support_samples + timeline.step_samples * first
            structure.append((begin, end, self.iteration + 1 + begin - start, support_select,
                              previous_select, following_select))
            values += (support, previous, following)
        coefficients, select, shrink = hip_blend_matrices(tuple(structure), self.horizon,
                                                          timeline.step_samples, limit)
        return coefficients, np.array(values), select, shrink

    def _horizon_support(self) -> _HorizonSupport:
        """Freeze footsteps about to land and lay out the support of the predicted samples."""
        self._freeze()
        layout = horizon_layout(self.timeline, self.iteration, self.horizon, self.known)
        center, fixed_yaw, half_width, hip_low, hip_high, closing = self._support_geometry(layout)
        first_slot = int(layout.slot_step[0])
        fixed_yaw *= layout.fixed_mask
        return _HorizonSupport(layout, center, fixed_yaw, half_width, hip_low, hip_high, tuple(closing),
                               (first_slot, first_slot + 1), self.known[first_slot - 1])

    def _fill_orientation(self, support: _HorizonSupport, reference: ReferenceSource,
                          estimate_offset) -> None:
        """Write the orientation QP's parameters: yaw target, hip window, feet-yaw slots, FOV."""
        p = self.parameters
        layout = support.layout
        used = layout.slot_used
        previous = support.previous
        trunk_yaw = float(self.trunk[0])
        o = self._orientation_views
        o["state"][:] = self.trunk
        o["reference"][:] = reference.orientation(self.predicted_xy, trunk_yaw)
        o["select"][:] = layout.slot_select.T.ravel()
        o["fixed_yaw"][:] = support.fixed_yaw
        coefficients, values, hip_select, shrink = self._hip_blend(layout)
        np.dot(coefficients, values, out=o["hip_fixed"])
        o["hip_select"][:] = hip_select
        np.add(support.hip_low, shrink, out=o["hip_low"])
        np.subtract(support.hip_high, shrink, out=o["hip_high"])
        o["previous_yaw"][0] = previous[2]
        for slot, step in enumerate(support.slot_steps):
            low, high = p.feet_yaw_bounds(self.timeline.side(step)) if used[slot] else (-INFINITY, INFINITY)
            o["feet_low"][slot], o["feet_high"][slot] = low, high
        o["slot_weight"][:] = ~used
        last_slots = self.last_slots
        o["slot_nominal"][:] = (last_slots.get(support.slot_steps[0], previous)[2],
                                last_slots.get(support.slot_steps[1], previous)[2])
        if self.landmark is not None:
            self._fov_window(estimate_offset, trunk_yaw + estimate_offset[2])
        else:
            o["fov_low"][:] = -INFINITY
            o["fov_high"][:] = INFINITY

    def _fov_window(self, estimate_offset, reference_yaw: float) -> None:
        """The FOV rows' bounds, in place: :func:`visiwalk.pg.orientation.fov_bounds` of the estimate.

        The same operations in the same order as ``fov_bounds`` (bit-identical),
        into preallocated arrays: the landmark direction from each predicted
        (estimated) CoM, unwrapped near the estimated trunk yaw, ``± (φ − margin)``,
        shifted back into the true frame.
        """
        o = self._orientation_views
        points, angle = self._fov_points, self._fov_angle
        np.add(self.predicted_xy, estimate_offset[:2], out=points)
        np.subtract(self.landmark, points, out=points)
        np.arctan2(points[:, 1], points[:, 0], out=angle)
        angle -= reference_yaw
        angle += np.pi
        np.remainder(angle, 2.0 * np.pi, out=angle)
        angle -= np.pi
        angle -= 2.0 * np.pi * (angle >= np.pi)  # wrap_angles: [-pi, pi)
        np.add(reference_yaw, angle, out=angle)
        width = max(self.fov_half_angle - self.parameters.fov_margin, 0.0)
        np.subtract(angle, width, out=o["fov_low"])
        o["fov_low"] -= estimate_offset[2]
        np.add(angle, width, out=o["fov_high"])
        o["fov_high"] -= estimate_offset[2]

    def _fill_position(self, support: _HorizonSupport, velocity: VelocityReference,
                       slot_yaw: np.ndarray) -> None:
        """Write the position QP's parameters: CoM state, Eq. 6 reference, supports, reachability."""
        p = self.parameters
        layout = support.layout
        timeline = self.timeline
        mask = layout.fixed_mask
        used = layout.slot_used
        previous = support.previous
        slot_steps = support.slot_steps
        support_yaw = support.fixed_yaw + layout.slot_select @ slot_yaw
        v = self._position_views
        v["com_x"][:] = self.com_x
        v["com_y"][:] = self.com_y
        v["linearization"][:] = velocity.linearization
        v["reference_x"][:] = velocity.reference_x
        v["reference_y"][:] = velocity.reference_y
        v["select"][:] = self._orientation_views["select"]
        v["fixed_x"][:] = support.center[:, 0] * mask
        v["fixed_y"][:] = support.center[:, 1] * mask
        for begin, end, slot, lateral in support.closing:
            v["fixed_x"][begin:end] = -math.sin(slot_yaw[slot]) * lateral
            v["fixed_y"][begin:end] = math.cos(slot_yaw[slot]) * lateral
        np.cos(support_yaw, out=v["cos"])
        np.sin(support_yaw, out=v["sin"])
        v["half_width"][:] = support.half_width
        v["previous_xy"][:] = previous[:2]
        kin_yaw = (previous[2], float(slot_yaw[0]))
        v["kin_cos"][:] = (math.cos(kin_yaw[0]), math.cos(kin_yaw[1]))
        v["kin_sin"][:] = (math.sin(kin_yaw[0]), math.sin(kin_yaw[1]))
        sides = (timeline.side(slot_steps[0]), timeline.side(slot_steps[1]))
        v["kin_mirror"][:] = (-side_sign(sides[0]), -side_sign(sides[1]))
        v["kin_enable"][:] = used
        v["slot_weight"][:] = ~used
        cop_weight = v["cop_weight"]
        cop_weight[:] = p.cop_weight
        if timeline.closing_step is not None:
            closing_step = timeline.closing_step
            for begin, end, (_, second) in layout.segments:
                if second == closing_step:
                    cop_weight[begin:end] = p.stance_cop_weight
        last_slots = self.last_slots
        anchor = previous
        for slot, step_index in enumerate(slot_steps):
            guess = last_slots.get(step_index)
            if guess is None:
                lateral = side_sign(sides[slot]) * p.foot_separation
                guess = (anchor[0] - math.sin(anchor[2]) * lateral, anchor[1] + math.cos(anchor[2]) * lateral)
            v["slot_nominal_x"][slot] = guess[0]
            v["slot_nominal_y"][slot] = guess[1]
            anchor = last_slots.get(step_index, previous)

    def _fill_regions(self, support: _HorizonSupport, slot_yaw: np.ndarray, estimate_offset) -> None:
        """Write the obstacle-region rows (:mod:`visiwalk.pg.obstacles`), regions from the estimate."""
        offset = np.asarray(estimate_offset, dtype=float)[:2]
        first_slot = support.slot_steps[0]
        self.regions.update(first_slot, np.asarray(support.previous[:2]) + offset, self.com_xy + offset)
        closing = self.timeline.closing_step
        offsets = [None, None]
        for slot, step_index in enumerate(support.slot_steps):
            if closing is not None and closing == step_index + 1:
                offsets[slot] = closing_offset(self.parameters, float(slot_yaw[slot]),
                                               self.timeline.side(closing))
        self.regions.fill(self._position_views, offset, support.layout.slot_used, offsets)

    def _apply(self, support: _HorizonSupport, position: np.ndarray, yaw_jerk: float,
               slot_yaw: np.ndarray) -> None:
        """Keep the footstep slots, predict the CoM, integrate the first jerks over ``T``."""
        n = self.horizon
        jerk_x, jerk_y = float(position[0]), float(position[n + 2])
        used = support.layout.slot_used
        last_slots = self.last_slots
        for slot, step_index in enumerate(support.slot_steps):
            if used[slot] or step_index not in last_slots:
                last_slots[step_index] = (float(position[n + slot]), float(position[2 * n + 2 + slot]),
                                          float(slot_yaw[slot]))
        prediction = self.prediction
        predicted = self.predicted_xy
        predicted[:-1, 0] = (prediction.Pps @ self.com_x + prediction.Ppu @ position[:n])[1:]
        predicted[:-1, 1] = (prediction.Pps @ self.com_y + prediction.Ppu @ position[n + 2:2 * n + 2])[1:]
        predicted[-1] = predicted[-2]
        self.com_x = self.state_matrix @ self.com_x + self.control_vector * jerk_x
        self.com_y = self.state_matrix @ self.com_y + self.control_vector * jerk_y
        self.trunk = self.state_matrix @ self.trunk + self.control_vector * yaw_jerk
        self.last_jerk = np.array([jerk_x, jerk_y, yaw_jerk])

    def step(self, reference: ReferenceSource, estimate_offset=(0.0, 0.0, 0.0),
             preparation_time: float = 0.0) -> IterationRecord:
        """Run one MPC iteration and advance the state by ``T``.

        Orientation QP first (trunk and footstep yaws), then the position QP
        given the predicted trunk yaw, then the first jerks are applied.

        Args:
            reference: The reference of this iteration.
            estimate_offset: Localisation error (estimated − true) of x, y (m)
                and yaw (rad); it shifts the FOV bounds like the references.
            preparation_time: Time (s) the caller spent building ``reference``
                (e.g. the field lookup); added to the reference and total times.

        Returns:
            The iteration record.

        Raises:
            SolverError: A QP failed even with softened constraints.
        """
        started = time.perf_counter()
        n = self.horizon
        support = self._horizon_support()
        self._fill_orientation(support, reference, estimate_offset)
        reference_time = time.perf_counter() - started
        orientation = self._solve("orientation", ("fov", True))
        yaw_solution = orientation[0].x
        yaw_jerk = yaw_solution[:n]
        slot_yaw = yaw_solution[n:n + 2]
        trunk_prediction = self.prediction.Pps @ self.trunk + self.prediction.Ppu @ yaw_jerk
        reference_started = time.perf_counter()
        self._fill_position(support, reference.velocity(trunk_prediction), slot_yaw)
        if self.regions is not None:
            self._fill_regions(support, slot_yaw, estimate_offset)
        reference_time += time.perf_counter() - reference_started
        position = self._solve("position", ("regions", True) if self.regions is not None else (True,))
        self._apply(support, position[0].x, float(yaw_jerk[0]), slot_yaw)
        record = IterationRecord(self.iteration, self.time, reference.mode,
                                 _record(*orientation), _record(*position),
                                 reference_time + preparation_time,
                                 time.perf_counter() - started + preparation_time,
                                 float(self._orientation_views["reference"][0]))
        self.iteration += 1
        return record

    def _softened_qp(self, label: str, stage) -> ParametricQP:
        """This generator's softened variant ``stage`` of the ``label`` QP (built on first use)."""
        key = (label, stage)
        if key not in self._softened:
            if label == "position" and self.regions is not None:
                self._softened[key] = formulation.position_qp(
                    self.parameters, self.solver, self.compiled, stage, regions=True)
            else:
                build = formulation.position_qp if label == "position" else formulation.orientation_qp
                self._softened[key] = build(self.parameters, self.solver, self.compiled, stage)
        return self._softened[key]

    def _solve(self, label: str, stages: tuple):
        """Solve the ``label`` QP; on failure re-solve with softened constraints, stage by stage.

        ``stages`` are the ``softened`` variants tried in order (e.g. the
        field-of-view rows only, then every row).
        """
        qp = self.position_qp if label == "position" else self.orientation_qp
        solution = qp.solve()
        if solution.found:
            return solution, None
        for stage in stages:
            soft = self._softened_qp(label, stage)
            soft.parameters[:] = qp.parameters
            recovered = soft.solve()
            if recovered.found:  # found implies a finite x (ParametricQP.solve)
                return recovered, solution
        raise SolverError(f"{label} QP failed, also with softened constraints",
                          iteration=self.iteration, status=f"{solution.status} / {recovered.status}",
                          state=(f"t={self.time:.2f}s com=({self.com_x[0]:.3f}, {self.com_y[0]:.3f}) "
                                 f"trunk_yaw={self.trunk[0]:.3f} "
                                 f"support={self.timeline.phase(self.iteration)[0]}"))
