"""The closed-loop walking pattern generator: one MPC iteration per sample ``T``.

Each iteration (at sample ``k``) freezes footsteps about to land, lays out
the support of the predicted samples (:mod:`visiwalk.pg.horizon`), solves the
orientation QP (trunk and footstep yaws), then the position QP (CoM jerks
and footstep positions), both filled in place (:mod:`visiwalk.pg.packing`),
and applies the first jerks. A failed QP is re-solved once with softened
constraints (reported in the iteration record); if that fails too,
:class:`visiwalk.errors.SolverError` is raised. What each iteration measured
is kept in the generator's :class:`~visiwalk.pg.records.IterationLog`.
"""

from __future__ import annotations

import time

import numpy as np

from visiwalk.errors import SolverError
from visiwalk.maps.types import Pose2D
from visiwalk.pg import formulation
from visiwalk.pg.daqp_qp import DaqpQP
from visiwalk.pg.feet import closing_foot, double_support_region, initial_feet, other_side
from visiwalk.pg.horizon import HorizonSupport
from visiwalk.pg.lipm import PredictionMatrices, transition_matrices
from visiwalk.pg.obstacles import ObstacleAvoidance
from visiwalk.pg.packing import QPPacker
from visiwalk.pg.parameters import WalkingParameters
from visiwalk.pg.qp import DEFAULT_SOLVER, ParametricQP
from visiwalk.pg.records import IterationLog, IterationRecord, SolveRecord
from visiwalk.pg.reference import ReferenceSource
from visiwalk.pg.soft import DaqpSoftenedQP
from visiwalk.pg.support import NO_STEP, SupportTimeline

__all__ = ["IterationRecord", "PatternGenerator", "SolveRecord"]

_ZERO_OFFSET = np.zeros(3)
_ZERO_OFFSET.flags.writeable = False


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
        self._softened: dict[tuple[str, object], ParametricQP | DaqpSoftenedQP] = {}
        self._hard_rows: ParametricQP | DaqpQP | None = None  # built on the first "regions" re-solve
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
        self._time_sample, self._time_value = 0, 0.0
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
        self.log = IterationLog()
        self.packer = QPPacker(parameters, self.orientation_qp, self.position_qp, self.regions is not None,
                               self.predicted_xy, compiled)
        self.support: HorizonSupport = self.packer.support
        self._heading_block = self.packer.orientation["reference"]
        #: softened variants tried after a failed position solve (see _solve)
        self._position_stages = ("regions", True) if self.regions is not None else (True,)
        self._yaw_jerk = np.zeros(n)  # the last orientation solution's trunk jerks (view)
        self._first_free = 1  # no step below it is unknown (known steps are only ever added)
        self._freeze_threshold = max(parameters.freeze_samples, 1)
        self._predicted_x = np.zeros(n)
        self._jerk_part = np.zeros(n)
        self._state_part = np.zeros(3)
        self._control = tuple(self.control_vector.tolist())
        self._pps, self._ppu = self.prediction.Pps, self.prediction.Ppu
        self._predicted_tail, self._jerk_tail = self._predicted_x[1:], self._jerk_part[1:]
        self._predicted_columns = (self.predicted_xy[:-1, 0], self.predicted_xy[:-1, 1])

    # ------------------------------------------------------------------ state

    @property
    def time(self) -> float:
        """Current time ``k T`` in s, rounded to 1 ns (kept for the sample: read twice per iteration)."""
        if self._time_sample != self.iteration:
            self._time_sample = self.iteration
            self._time_value = round(self.iteration * self.parameters.sampling_period, 9)
        return self._time_value

    @property
    def com_xy(self) -> np.ndarray:
        """Current CoM position (m)."""
        return np.array([self.com_x[0], self.com_y[0]])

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

    def _first_unknown(self) -> int:
        """The first step ``>= 1`` whose pose is not known yet."""
        step = self._first_free
        known = self.known
        while step in known:
            step += 1
        self._first_free = step
        return step

    def _freeze(self) -> None:
        """Footsteps landing in fewer than ``freeze_samples`` become known."""
        threshold = self._freeze_threshold
        timeline = self.timeline
        closing = timeline.closing_step
        known = self.known
        step = self._first_unknown()
        while timeline.landing_sample(step) - self.iteration < threshold:
            if closing is not None and step >= closing:
                break
            previous = known[step - 1]
            fallback = closing_foot(self.parameters, previous[:2], previous[2], timeline.side(step))
            known[step] = self.last_slots.get(step, (float(fallback[0]), float(fallback[1]), previous[2]))
            step += 1
        self._pin_closing_step()

    def _apply(self, position: np.ndarray, yaw_jerk: float, slot_yaw: np.ndarray) -> None:
        """Keep the footstep slots, predict the CoM, integrate the first jerks over ``T``."""
        n = self.horizon
        support = self.support
        jerk_x, jerk_y = position.item(0), position.item(n + 2)
        used = support.plan.slots_used
        last_slots = self.last_slots
        for slot, step_index in enumerate(support.slot_steps):
            if used[slot] or step_index not in last_slots:
                last_slots[step_index] = (position.item(n + slot), position.item(2 * n + 2 + slot),
                                          slot_yaw.item(slot))
        self._predict(position)
        self._integrate(self.com_x, jerk_x)
        self._integrate(self.com_y, jerk_y)
        self._integrate(self.trunk, yaw_jerk)
        last = self.last_jerk
        last[0], last[1], last[2] = jerk_x, jerk_y, yaw_jerk

    def _predict(self, position: np.ndarray) -> None:
        """:attr:`predicted_xy` row ``l``: the CoM ``Pps ĉ + Ppu c⃛`` at sample ``l + 1`` (the last repeated).

        Two matrix-vector products per axis (numpy's, as ever: the same bits),
        their sum written straight into the column of ``predicted_xy``.
        """
        n = self.horizon
        pps, ppu = self._pps, self._ppu
        along, jerk_part = self._predicted_x, self._jerk_part
        along_tail, jerk_tail = self._predicted_tail, self._jerk_tail
        pps.dot(self.com_x, along)
        ppu.dot(position[:n], jerk_part)
        np.add(along_tail, jerk_tail, out=self._predicted_columns[0])
        pps.dot(self.com_y, along)
        ppu.dot(position[n + 2:2 * n + 2], jerk_part)
        np.add(along_tail, jerk_tail, out=self._predicted_columns[1])
        predicted = self.predicted_xy
        predicted[-1] = predicted[-2]

    def _integrate(self, state: np.ndarray, jerk: float) -> None:
        """``state ← A state + B jerk`` in place (``A state`` numpy's product, the sum per element)."""
        part = self._state_part
        self.state_matrix.dot(state, part)
        first, second, third = part.tolist()
        b0, b1, b2 = self._control
        state[0] = first + b0 * jerk
        state[1] = second + b1 * jerk
        state[2] = third + b2 * jerk

    def advance(self, reference: ReferenceSource, estimate_offset=_ZERO_OFFSET,
                preparation_time: float = 0.0) -> None:
        """Run one MPC iteration and advance the state by ``T`` (the record goes to :attr:`log`).

        Orientation QP first (trunk and footstep yaws), then the position QP
        given the predicted trunk yaw, then the first jerks are applied.

        Args:
            reference: The reference of this iteration.
            estimate_offset: Localisation error (estimated − true) of x, y (m)
                and yaw (rad); it shifts the FOV bounds like the references.
            preparation_time: Time (s) the caller spent building ``reference``
                (e.g. the field lookup); added to the reference and total times.

        Raises:
            SolverError: A QP failed even with softened constraints.
        """
        clock = time.perf_counter
        started = clock()
        n = self.horizon
        support = self.support
        packer = self.packer
        self._freeze()
        support.update(self.timeline, self.iteration, self.known, self._first_unknown())
        packer.fill_orientation(support, self.trunk, self.predicted_xy, reference, self.last_slots,
                                self.landmark, self.fov_half_angle, estimate_offset)
        reference_time = clock() - started
        orientation, orientation_failed = self._solve(self.orientation_qp, "orientation", ("fov", True))
        yaw_solution = orientation.x
        yaw_jerk = yaw_solution[:n]
        slot_yaw = yaw_solution[n:n + 2]
        reference_started = clock()
        self._yaw_jerk = yaw_jerk
        packer.fill_position(support, self.com_x, self.com_y, reference, slot_yaw, self._trunk_prediction,
                             self.last_slots)
        if self.regions is not None:
            packer.fill_regions(self.regions, support, self.com_xy, slot_yaw, estimate_offset)
        reference_time += clock() - reference_started
        position, position_failed = self._solve(self.position_qp, "position", self._position_stages)
        heading_reference = self._heading_block.item(0)
        self._apply(position.x, yaw_jerk.item(0), slot_yaw)
        self.log.rows.append((
            self.iteration, self.time, reference.mode,
            *_solve_row(orientation, orientation_failed), *_solve_row(position, position_failed),
            reference_time + preparation_time, clock() - started + preparation_time, heading_reference))
        self.iteration += 1

    def _trunk_prediction(self) -> np.ndarray:
        """The trunk yaw predicted by this iteration's orientation solution (N,), rad."""
        return self.prediction.Pps @ self.trunk + self.prediction.Ppu @ self._yaw_jerk

    def step(self, reference: ReferenceSource, estimate_offset=_ZERO_OFFSET,
             preparation_time: float = 0.0) -> IterationRecord:
        """:meth:`advance`, returning the iteration's record.

        Raises:
            SolverError: A QP failed even with softened constraints.
        """
        self.advance(reference, estimate_offset, preparation_time)
        return self.log.record()

    def _softened_qp(self, label: str, stage) -> ParametricQP | DaqpSoftenedQP:
        """This generator's softened variant ``stage`` of the ``label`` QP (built on first use).

        The position QP's variants are solved with daqp's soft rows when the
        solver is daqp (:func:`visiwalk.pg.formulation.softened_position_qp`),
        the orientation QP's with slack variables (small: 18 variables and 16
        field-of-view rows, already about a regular solve).
        """
        key = (label, stage)
        if key not in self._softened:
            if label == "position":
                self._softened[key] = formulation.softened_position_qp(
                    self.parameters, self.solver, self.compiled, stage, regions=self.regions is not None)
            else:
                self._softened[key] = formulation.orientation_qp(self.parameters, self.solver, self.compiled,
                                                                 stage)
        return self._softened[key]

    def _hard_rows_feasible(self, qp: ParametricQP | DaqpQP) -> bool:
        """Whether the position QP's rows other than the region rows have a solution (``qp``'s parameters).

        The ``"regions"`` stage softens only the region rows (free slacks), so
        it has a solution exactly when these rows do
        (:func:`visiwalk.pg.formulation.compiled_position_hard_rows_qp`): a
        solve of this QP (no slacks: about a regular solve) instead of the
        softened one (a slack per region row). When it fails, the softened
        solve is skipped and its warm start forgotten, as that failed solve
        would have done (:meth:`visiwalk.pg.qp.ParametricQP.run`).
        """
        if self._hard_rows is None:
            self._hard_rows = formulation.position_hard_rows_qp(self.parameters, self.solver, self.compiled)
        self._hard_rows.parameters[:] = qp.parameters
        return self._hard_rows.run()

    def _solve(self, qp: ParametricQP | DaqpQP, label: str, stages: tuple):
        """Solve ``qp`` (the ``label`` QP); on failure re-solve with softened constraints, stage by stage.

        ``stages`` are the ``softened`` variants tried in order (e.g. the
        field-of-view rows only, then every row).

        Returns:
            ``(solved, failed)``: the QP holding the solution (``qp`` itself or
            a softened variant) and, after a re-solve, ``(build, solve, status)``
            of the failed first solve (else None).
        """
        if qp.run():
            return qp, None
        failed = (qp.build_time, qp.solve_time, qp.status)
        soft = qp
        for stage in stages:
            if stage == "regions" and label == "position" and not self._hard_rows_feasible(qp):
                if (label, stage) in self._softened:  # proved infeasible: do what its failure does
                    self._softened[label, stage].reset_warm_start()
                continue
            soft = self._softened_qp(label, stage)
            soft.parameters[:] = qp.parameters
            if soft.run():  # found implies a finite x (ParametricQP.run)
                return soft, failed
        raise SolverError(f"{label} QP failed, also with softened constraints",
                          iteration=self.iteration, status=f"{qp.status} / {soft.status}",
                          state=(f"t={self.time:.2f}s com=({self.com_x[0]:.3f}, {self.com_y[0]:.3f}) "
                                 f"trunk_yaw={self.trunk[0]:.3f} "
                                 f"support={self.timeline.phase(self.iteration)[0]}"))


def _solve_row(qp: ParametricQP, failed) -> tuple:
    """``(build, solve, status, found, softened)`` of one QP solve of an iteration (see records)."""
    if failed is None:
        return qp.build_time, qp.solve_time, qp.status, qp.found, qp.softened
    build, solve, status = failed
    return (qp.build_time + build, qp.solve_time + solve, f"softened after {status}: {qp.status}", qp.found,
            qp.softened)
