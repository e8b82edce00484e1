"""Writing one MPC iteration's parameters into the two QPs' flat parameter vectors, in place.

:class:`QPPacker` holds, for one generator, numpy views of the named blocks
of the orientation and position QPs' parameter vectors
(:func:`visiwalk.pg.formulation.orientation_layout`,
:func:`~visiwalk.pg.formulation.position_layout`), the constants of the walk
and scratch buffers, so that an iteration writes its numbers where the
compiled QP data functions read them, without building intermediate arrays.
The operations and their order are those of the formulas they implement
(bit-identical walks).
"""

from __future__ import annotations

import functools
import math

import casadi as ca
import numpy as np

from visiwalk.pg import formulation
from visiwalk.pg.codegen import Compilation, compile_function
from visiwalk.pg.horizon import HorizonPlan, HorizonSupport
from visiwalk.pg.obstacles import closing_offset
from visiwalk.pg.parameters import WalkingParameters
from visiwalk.pg.qp import INFINITY, ParametricQP

_TWO_PI = 2.0 * np.pi


@functools.lru_cache(maxsize=8)
def angle_functions(horizon: int, compiled: bool = True, wait: bool = False) -> tuple:
    """Compiled element operations of the orientation QP's heading target and FOV window (pure).

    Each is a CasADi function, or, while its library is compiled in the
    background (:func:`visiwalk.pg.codegen.compile_function`, ``wait`` False), a
    :class:`~visiwalk.pg.codegen.Compilation` (:func:`current` gives the function
    to use now: the interpreter until the library is ready, same bits).

    ``heading(P, s)``: the linearised heading target of
    :func:`visiwalk.pg.reference.heading_into` minus the estimate's yaw error, at
    the predicted positions ``P`` (N × 2, row-major), ``s = (x0, y0, ∂x, ∂y,
    base, δyaw)``. ``window(ψ, s)``: the FOV rows' bounds from the landmark
    directions ``ψ`` (numpy's ``arctan2``, which this machine vectorises: its
    bits differ from the C library's), ``s = (reference yaw, width, δyaw)``,
    wrapped as ``wrap_angles`` does; ``[low; high]``. Only additions,
    multiplications, ``fmod``, ``fmax``/``fmin`` and comparisons, in the order
    of the numpy formulas, so the results are bit-identical to them (numpy's
    ``remainder`` by 2π > 0 is ``fmod`` plus 2π when negative, +0 for ±0).
    """
    n = horizon
    positions = ca.SX.sym("P", 2 * n)
    terms = ca.SX.sym("s", 6)
    x0, y0, gradient_x, gradient_y, base, offset_yaw = (terms[i] for i in range(6))
    from visiwalk.pg.reference import MAX_LINEAR_CORRECTION

    correction = (positions[0::2] - x0) * gradient_x + (positions[1::2] - y0) * gradient_y
    correction = ca.fmin(ca.fmax(correction, -MAX_LINEAR_CORRECTION), MAX_LINEAR_CORRECTION)
    heading = ca.Function("visiwalk_heading_target", [positions, terms], [(base + correction) - offset_yaw])
    direction = ca.SX.sym("psi", n)
    window_terms = ca.SX.sym("w", 3)
    reference_yaw, width, window_offset = (window_terms[i] for i in range(3))
    angle = (direction - reference_yaw) + math.pi
    angle = ca.fmod(angle, _TWO_PI)
    angle = angle + _TWO_PI * (angle < 0.0)
    angle = angle - math.pi
    angle = angle - _TWO_PI * (angle >= math.pi)
    angle = reference_yaw + angle
    window = ca.Function("visiwalk_fov_window", [direction, window_terms],
                         [ca.vertcat((angle + (-width)) - window_offset, (angle + width) - window_offset)])
    if compiled:
        heading, window = compile_function(heading, wait), compile_function(window, wait)
    return heading, window


@functools.lru_cache(maxsize=8)
def support_function(horizon: int, compiled: bool = True, wait: bool = False):
    """Compiled ``(fixed_yaw, [select; mask], slot_yaw, center) ↦ [fixed_x; fixed_y; cos; sin]`` (pure).

    The support yaw of each predicted sample is its known yaw plus the yaw of
    its footstep slot (``select`` one-hot rows, column by column as the QPs'
    ``select``: exact whatever the order of the sum), its cosine and sine (the C
    library's, which numpy's equal here) and the known CoP centre masked to the
    known samples, as the position QP's adjacent blocks ``fixed_x, fixed_y, cos,
    sin``. A function or a :class:`~visiwalk.pg.codegen.Compilation`, as in
    :func:`angle_functions`.
    """
    n = horizon
    fixed_yaw = ca.SX.sym("fixed_yaw", n)
    structure = ca.SX.sym("select_mask", 3 * n)
    slot_yaw = ca.SX.sym("slot_yaw", 2)
    center = ca.SX.sym("center", 2 * n)
    select0, select1, mask = structure[:n], structure[n:2 * n], structure[2 * n:]
    support_yaw = fixed_yaw + (select0 * slot_yaw[0] + select1 * slot_yaw[1])
    function = ca.Function("visiwalk_support_trig", [fixed_yaw, structure, slot_yaw, center],
                           [ca.vertcat(center[0::2] * mask, center[1::2] * mask, ca.cos(support_yaw),
                                       ca.sin(support_yaw))])
    return compile_function(function, wait) if compiled else function


@functools.lru_cache(maxsize=8)
def direction_function(horizon: int, compiled: bool = True, wait: bool = False):
    """Compiled ``(P, s) ↦ [d_x; d_y]``, the landmark seen from each estimated predicted CoM (pure).

    ``d = l − (c + o)`` per predicted position ``c`` (``P``, N × 2 row-major),
    ``s = (l_x, l_y, o_x, o_y)``: the landmark and the estimate's position
    error; the arguments of the FOV rows' ``arctan2`` (numpy's, see
    :func:`angle_functions`), as contiguous x and y runs. One addition and one
    subtraction per element, as numpy does them: the same bits. A function or a
    :class:`~visiwalk.pg.codegen.Compilation`, as in :func:`angle_functions`.
    """
    positions = ca.SX.sym("P", 2 * horizon)
    terms = ca.SX.sym("s", 4)
    function = ca.Function("visiwalk_fov_direction", [positions, terms],
                           [ca.vertcat(terms[0] - (positions[0::2] + terms[2]),
                                       terms[1] - (positions[1::2] + terms[3]))])
    return compile_function(function, wait) if compiled else function


@functools.lru_cache(maxsize=1024)
def plan_runs(plan: HorizonPlan) -> tuple[np.ndarray, ...]:
    """The values a plan gives the QPs' runs of adjacent plan-only blocks (kept for the process).

    ``(hip_select, hip_low + shrink, hip_high − shrink)``, ``(feet_low,
    feet_high, slot_weight)``, ``(kin_mirror, kin_enable, slot_weight)`` and
    the support trigonometry's ``(select, mask)`` argument. A plan hashes by
    identity (:func:`visiwalk.pg.horizon.cached_plan` keeps each one).
    """
    _, hip_select, shrink = plan.blend
    hip_low, hip_high = np.add(plan.hip_low, shrink), np.subtract(plan.hip_high, shrink)
    runs = (np.concatenate([hip_select, hip_low, hip_high]),
            np.concatenate([plan.feet_low, plan.feet_high, plan.slot_weight]),
            np.concatenate([plan.kin_mirror, plan.slot_used, plan.slot_weight]),
            np.concatenate([plan.select_flat, plan.fixed_mask]))
    for run in runs:
        run.flags.writeable = False
    return runs


def current(function) -> ca.Function:
    """The function to evaluate now for an entry of :func:`angle_functions`."""
    if isinstance(function, Compilation):
        return function.poll() or function.function
    return function


def _bind(function: ca.Function, arguments: tuple[np.ndarray, ...], result: np.ndarray):
    """``(buffer, evaluate)``: ``function`` on memory bound once.

    ``evaluate()`` reads ``arguments`` and writes ``result``; keep ``buffer``
    alive as long as ``evaluate`` is used.
    """
    buffer, evaluate = function.buffer()
    for index, argument in enumerate(arguments):
        buffer.set_arg(index, memoryview(argument))
    buffer.set_res(0, memoryview(result))
    return buffer, evaluate


def _run(vector: np.ndarray, slices: dict, names: tuple[str, ...]) -> np.ndarray:
    """The view of ``vector`` over the adjacent blocks ``names`` (in this order)."""
    for before, after in zip(names, names[1:], strict=False):
        if slices[before].stop != slices[after].start:
            raise ValueError(f"parameter blocks {before} and {after} must be adjacent")
    return vector[slices[names[0]].start:slices[names[-1]].stop]


class QPPacker:
    """The parameter blocks of one generator's two QPs and how an iteration fills them.

    Args:
        parameters: Walking parameters.
        orientation_qp: The generator's orientation QP.
        position_qp: The generator's position QP.
        regions: Whether the position QP has the obstacle-region blocks.
        predicted_xy: The generator's (N, 2) predicted CoM positions (updated in place).
        compiled: Compile the heading-target and FOV functions (:func:`angle_functions`).

    Attributes:
        support: The generator's horizon support; it writes its known yaws and
            half widths straight into the QPs' ``fixed_yaw`` and ``half_width`` blocks.
    """

    def __init__(self, parameters: WalkingParameters, orientation_qp: ParametricQP,
                 position_qp: ParametricQP, regions: bool, predicted_xy: np.ndarray, compiled: bool = True):
        p = parameters
        n = p.horizon
        self.parameters = p
        self.horizon = n
        orientation_slices = formulation.orientation_layout(n).slices
        position_slices = formulation.position_layout(n, regions).slices
        orientation_vector, position_vector = orientation_qp.parameters, position_qp.parameters
        self.orientation = formulation.orientation_layout(n).views(orientation_vector)
        self.position = formulation.position_layout(n, regions).views(position_vector)
        self._fixed_yaw_block = self.orientation["fixed_yaw"]
        self._half_width_block = self.position["half_width"]
        self.support = HorizonSupport(p, n, self._fixed_yaw_block, self._half_width_block)
        #: (2, N) view of the FOV bounds: row 0 ``fov_low``, row 1 ``fov_high``.
        self._fov = _run(orientation_vector, orientation_slices, ("fov_low", "fov_high")).reshape(2, n)
        # blocks that only depend on the horizon plan, adjacent in the layouts: one copy per run
        self._hip_run = _run(orientation_vector, orientation_slices, ("hip_select", "hip_low", "hip_high"))
        self._feet_run = _run(orientation_vector, orientation_slices,
                              ("feet_low", "feet_high", "slot_weight"))
        self._kin_run = _run(position_vector, position_slices, ("kin_mirror", "kin_enable", "slot_weight"))
        # heading target, FOV window and directions, support trigonometry: compiled
        # functions on buffers bound once
        self._angle_functions = (*angle_functions(n, compiled), support_function(n, compiled),
                                 direction_function(n, compiled))
        self._trig_run = _run(position_vector, position_slices, ("fixed_x", "fixed_y", "cos", "sin"))
        self._heading_terms = np.zeros(6)
        self._window_terms = np.zeros(3)
        self._direction_terms = np.zeros(4)
        self._directions = np.zeros(2 * n)
        self._direction_x, self._direction_y = self._directions[:n], self._directions[n:]
        self._fov_angle = np.zeros(n)
        self._structure = np.zeros(3 * n)
        self._slot_yaw = np.zeros(2)
        self._predicted_flat = predicted_xy.reshape(-1)
        self._bind_angle_functions()
        self._predicted_xy = predicted_xy
        # constant over the walk: written once into the (in-place updated) parameter buffer
        self.position["half_length"][:] = p.cop_half_length
        self._fov_margin = p.fov_margin
        self._fov_points = np.zeros((n, 2))
        self._heading_part = np.zeros(n)

    def _bind_angle_functions(self) -> None:
        """Bind the element functions (compiled, or the interpreter until they are) to the buffers."""
        heading, window, trig, direction = (current(function) for function in self._angle_functions)
        self._angles_pending = any(isinstance(function, Compilation) and not function.done
                                   for function in self._angle_functions)
        self._heading_buffer, self._heading_eval = _bind(heading, (self._predicted_flat, self._heading_terms),
                                                         self.orientation["reference"])
        self._window_buffer, self._window_eval = _bind(window, (self._fov_angle, self._window_terms),
                                                       self._fov.reshape(-1))
        support = self.support
        trig_arguments = (support.fixed_yaw, self._structure, self._slot_yaw, support.center.reshape(-1))
        self._trig_buffer, self._trig_eval = _bind(trig, trig_arguments, self._trig_run)
        self._direction_buffer, self._direction_eval = _bind(
            direction, (self._predicted_flat, self._direction_terms), self._directions)

    # ------------------------------------------------------------------ orientation QP

    def fill_orientation(self, support: HorizonSupport, trunk: np.ndarray, predicted_xy: np.ndarray,
                         reference, last_slots: dict, landmark, fov_half_angle, estimate_offset) -> None:
        """Write the orientation QP's parameters: yaw target, hip window, feet-yaw slots, FOV."""
        plan = support.plan
        previous = support.previous
        trunk_yaw = float(trunk[0])
        o = self.orientation
        if self._angles_pending:  # one poll per evaluation of each (see Compilation.poll)
            waiting = [function.poll() is None for function in self._angle_functions
                       if isinstance(function, Compilation)]
            if not any(waiting):
                self._bind_angle_functions()  # the background compiles finished: switch to the libraries
        o["state"][...] = trunk
        heading_terms = getattr(reference, "heading_terms", None)
        if heading_terms is not None and predicted_xy is self._predicted_xy:
            self._heading_terms[...] = heading_terms(trunk_yaw)
            self._heading_eval()
        else:
            write = getattr(reference, "write_orientation", None)
            if write is not None:
                write(o["reference"], predicted_xy, trunk_yaw, self._heading_part)
            else:
                o["reference"][...] = reference.orientation(predicted_xy, trunk_yaw)
        o["select"][...] = plan.select_flat
        if support.fixed_yaw is not self._fixed_yaw_block:  # another support than the packer's own
            o["fixed_yaw"][...] = support.fixed_yaw
        plan.blend[0].dot(support.blend_q, o["hip_fixed"])
        runs = plan_runs(plan)
        # the plan's own blocks: hip_select, hip_low, hip_high | feet_low, feet_high, slot_weight
        self._hip_run[...] = runs[0]
        self._feet_run[...] = runs[1]
        o["previous_yaw"][0] = previous[2]
        slot_steps = support.slot_steps
        nominal = o["slot_nominal"]
        nominal[0] = last_slots.get(slot_steps[0], previous)[2]
        nominal[1] = last_slots.get(slot_steps[1], previous)[2]
        if landmark is not None:
            self._fov_window(predicted_xy, landmark, fov_half_angle, estimate_offset,
                             trunk_yaw + estimate_offset[2])
        else:
            self._fov[0].fill(-INFINITY)
            self._fov[1].fill(INFINITY)

    def _fov_window(self, predicted_xy, landmark, fov_half_angle: float, estimate_offset,
                    reference_yaw: float) -> None:
        """The FOV rows' bounds, in place: :func:`visiwalk.pg.orientation.fov_bounds` of the estimate.

        The same operations in the same order as ``fov_bounds`` (bit-identical),
        into preallocated arrays: the landmark direction from each predicted
        (estimated) CoM (:func:`direction_function`), unwrapped near the
        estimated trunk yaw, ``± (φ − margin)``, shifted back into the true frame.
        """
        angle = self._fov_angle
        if predicted_xy is self._predicted_xy:
            terms = self._direction_terms
            terms[0] = landmark[0]
            terms[1] = landmark[1]
            terms[2] = estimate_offset[0]
            terms[3] = estimate_offset[1]
            self._direction_eval()
            np.arctan2(self._direction_y, self._direction_x, out=angle)
        else:
            points = self._fov_points
            np.add(predicted_xy, estimate_offset[:2], out=points)
            np.subtract(landmark, points, out=points)
            np.arctan2(points[:, 1], points[:, 0], out=angle)
        terms = self._window_terms
        terms[0] = reference_yaw
        terms[1] = max(fov_half_angle - self._fov_margin, 0.0)
        terms[2] = estimate_offset[2]
        self._window_eval()

    # ------------------------------------------------------------------ position QP

    def fill_position(self, support: HorizonSupport, com_x, com_y, reference, slot_yaw,
                      trunk_prediction, last_slots: dict) -> None:
        """Write the position QP's parameters: CoM state, Eq. 6 reference, supports, reachability.

        ``trunk_prediction`` is called (no argument) for the predicted trunk yaw
        when the reference needs it.
        """
        plan = support.plan
        previous = support.previous
        v = self.position
        v["com_x"][...] = com_x
        v["com_y"][...] = com_y
        write = getattr(reference, "write_velocity", None)
        if write is not None:
            write(v["linearization"], v["reference_x"], v["reference_y"])
        else:
            velocity = reference.velocity(trunk_prediction())
            v["linearization"][...] = velocity.linearization
            v["reference_x"][...] = velocity.reference_x
            v["reference_y"][...] = velocity.reference_y
        v["select"][...] = plan.select_flat
        runs = plan_runs(plan)
        # fixed_x, fixed_y (known centres on known samples), cos, sin of the support yaw
        self._structure[...] = runs[3]
        self._slot_yaw[...] = slot_yaw
        self._trig_eval()
        if plan.closing:
            self._closing_centres(plan, slot_yaw)
        if support.half_width is not self._half_width_block:
            v["half_width"][...] = support.half_width
        previous_xy = v["previous_xy"]
        previous_xy[0], previous_xy[1] = previous[0], previous[1]
        yaw0, yaw1 = previous[2], float(slot_yaw[0])
        kin_cos, kin_sin = v["kin_cos"], v["kin_sin"]
        kin_cos[0], kin_cos[1] = math.cos(yaw0), math.cos(yaw1)
        kin_sin[0], kin_sin[1] = math.sin(yaw0), math.sin(yaw1)
        self._kin_run[...] = runs[2]  # kin_mirror, kin_enable, slot_weight
        v["cop_weight"][...] = plan.cop_weight
        self._slot_guesses(plan, support.slot_steps, previous, last_slots)

    def _closing_centres(self, plan, slot_yaw) -> None:
        """The final stance around a free slot: hull centre offset ``R(yaw) (0, lateral)`` from the slot."""
        fixed_x, fixed_y = self.position["fixed_x"], self.position["fixed_y"]
        for begin, end, slot, lateral in plan.closing:
            fixed_x[begin:end] = -math.sin(slot_yaw[slot]) * lateral
            fixed_y[begin:end] = math.cos(slot_yaw[slot]) * lateral

    def _slot_guesses(self, plan, slot_steps, previous, last_slots: dict) -> None:
        """Each slot's nominal position: its last solution, else beside the step before it."""
        nominal_x, nominal_y = self.position["slot_nominal_x"], self.position["slot_nominal_y"]
        anchor = previous
        for slot in (0, 1):
            step_index = slot_steps[slot]
            guess = last_slots.get(step_index)
            if guess is None:
                lateral = plan.nominal_lateral[slot]
                guess = (anchor[0] - math.sin(anchor[2]) * lateral, anchor[1] + math.cos(anchor[2]) * lateral)
            nominal_x[slot] = guess[0]
            nominal_y[slot] = guess[1]
            anchor = last_slots.get(step_index, previous)

    def fill_regions(self, regions, support: HorizonSupport, com_xy, slot_yaw, estimate_offset) -> None:
        """Write the obstacle-region rows (:mod:`visiwalk.pg.obstacles`), regions from the estimate."""
        offset = np.asarray(estimate_offset, dtype=float)[:2]
        regions.update(support.slot_steps[0], np.asarray(support.previous[:2]) + offset, com_xy + offset)
        offsets = [None if side is None else closing_offset(self.parameters, float(slot_yaw[slot]), side)
                   for slot, side in enumerate(support.plan.closing_slots)]
        regions.fill(self.position, offset, support.plan.slot_used, offsets)
