"""The support of the predicted samples at one MPC iteration, as both QPs need it.

Per iteration (:meth:`HorizonSupport.update`): the layout of the horizon
(:func:`visiwalk.pg.support.horizon_layout`: which samples stand on known feet,
which on the two footstep slots), the CoP centre, yaw and half width of the
known supports, the hip window of each sample, the final-stance runs around
a free slot and the continuous hip blend of the footstep yaws
(:func:`visiwalk.pg.orientation.hip_blend_matrices`).

Everything that depends only on the *structure* of the horizon (which
samples stand on which step, which steps are known) repeats from step to
step: it is a :class:`HorizonPlan`, computed once per structure and kept by
the generator's :class:`HorizonSupport`. A plan is written relative to a
shift ``m`` of the step indices (sample ``k`` of step ``j`` and sample
``k − S m`` of step ``j − m`` have the same layout; the side of a step
alternates, so the side of step ``m`` is part of the structure). The
per-iteration work is then the known footsteps' numbers only, written in
place into arrays reused every iteration.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from visiwalk.pg.feet import other_side, side_sign
from visiwalk.pg.orientation import hip_blend_matrices, hip_bounds
from visiwalk.pg.parameters import WalkingParameters
from visiwalk.pg.qp import INFINITY
from visiwalk.pg.support import NO_STEP, SupportTimeline, horizon_layout

_NO_SLOT = (0.0, 0.0)
_SLOT_SELECT = ((1.0, 0.0), (0.0, 1.0))

# how a segment's hip-blend values q = (y_j, d_p, d_n) come from the known yaws
_PREVIOUS_CLIPPED, _PREVIOUS_KNOWN, _PREVIOUS_SLOT = 0, 1, 2
_FOLLOWING_ZERO, _FOLLOWING_KNOWN, _FOLLOWING_SLOT, _FOLLOWING_AS_PREVIOUS = 0, 1, 2, 3


def _read_only(*arrays: np.ndarray) -> None:
    for array in arrays:
        array.flags.writeable = False


@dataclass(frozen=True, eq=False)
class HorizonPlan:
    """What one horizon structure fixes (step indices relative to the shift ``m``).

    Attributes:
        slot_select: (N, 2) one-hot rows: sample on the foot of slot 0 or 1.
        select_flat: ``slot_select`` flattened column by column (the QPs' ``select``).
        fixed_mask: (N,) 1 where the support is known.
        slot_used: (2,) whether each slot supports a predicted sample.
        slots_used: ``slot_used`` as two Python bools (cheaper to test in the loop).
        slot_weight: (2,) 1.0 for an unused slot (held at its nominal), else 0.0.
        slot_step: Relative step index of slot 0.
        half_width: (N,) CoP half width where it does not depend on the feet (m).
        hip_low: (N,) lower hip bound before the blend shrink (rad).
        hip_high: (N,) upper hip bound (rad).
        closing: ``(begin, end, slot, lateral)`` final-stance runs around a free slot.
        single: ``(begin, end, step)`` runs on one known foot.
        double: ``(begin, end, first, second)`` runs on two known feet.
        blend: ``(coefficients, select, shrink)`` of :func:`hip_blend_matrices`.
        blend_values: Per segment ``(kind, first, previous kind, following kind)``
            of the blend's known values (``kind`` 0: double support).
        sides: Side of each slot's step.
        feet_low: (2,) feet-yaw lower bound of each slot (rad, −INFINITY if unused).
        feet_high: (2,) upper bound.
        kin_mirror: (2,) mirror of the reachability polygon of each slot.
        nominal_lateral: (2,) lateral offset (m) of the default guess of each slot.
        cop_weight: (N,) CoP weight of each sample.
        closing_slots: Per slot, the side of the closing foot if the closing step
            follows the slot's step, else None.
    """

    slot_select: np.ndarray
    select_flat: np.ndarray
    fixed_mask: np.ndarray
    slot_used: np.ndarray
    slots_used: tuple[bool, bool]
    slot_weight: np.ndarray
    slot_step: int
    half_width: np.ndarray
    hip_low: np.ndarray
    hip_high: np.ndarray
    closing: tuple
    single: tuple
    double: tuple
    blend: tuple
    blend_values: tuple
    sides: tuple[str, str]
    feet_low: np.ndarray
    feet_high: np.ndarray
    kin_mirror: np.ndarray
    nominal_lateral: tuple[float, float]
    cop_weight: np.ndarray
    closing_slots: tuple


def build_plan(parameters: WalkingParameters, timeline: SupportTimeline, iteration: int,
               first_free: int, horizon: int) -> HorizonPlan:
    """The plan of the horizon after sample ``iteration`` when steps ``−1 .. first_free − 1`` are known.

    Step indices in the plan are those of ``timeline`` (the caller passes the
    shifted timeline and iteration).
    """
    p = parameters
    n = horizon
    known = frozenset(range(-1, first_free))
    layout = horizon_layout(timeline, iteration, n, known)
    first_slot = int(layout.slot_step[0])
    slot_used = layout.slot_used.copy()
    cop_half_width = p.cop_half_width
    half_width = np.full(n, cop_half_width)
    both = hip_bounds(None, p.hip_yaw_min, p.hip_yaw_max)
    hip_low, hip_high = np.full(n, both[0]), np.full(n, both[1])
    closing_runs, single, double = [], [], []
    limit = p.feet_yaw_step_max
    closing_step = timeline.closing_step
    structure, blend_values = [], []
    cop_weight = np.full(n, p.cop_weight)
    for begin, end, (first, second) in layout.segments:
        if closing_step is not None and second == closing_step:
            cop_weight[begin:end] = p.stance_cop_weight
        # geometry of the known supports
        if second != NO_STEP and second not in known:
            # final stance around a free footstep: hull centre offset by half the
            # feet distance towards the closing foot, set once the slot yaw is known
            half_width[begin:end] = cop_half_width + p.foot_separation / 2.0
            lateral = side_sign(timeline.side(second)) * p.foot_separation / 2.0
            closing_runs.append((begin, end, first - first_slot, lateral))
        elif second == NO_STEP:
            if not p.hip_limits_both_legs:
                hip_low[begin:end], hip_high[begin:end] = hip_bounds(timeline.side(first), p.hip_yaw_min,
                                                                     p.hip_yaw_max)
            if first in known:
                single.append((begin, end, first))
        else:
            double.append((begin, end, first, second))
        # hip blend: slot coefficients (structure) and how the known values are read
        support_known = first in known
        support_select = _NO_SLOT if support_known else _SLOT_SELECT[first - first_slot]
        if second != NO_STEP:
            structure.append((begin, end, None, support_select, _NO_SLOT, _NO_SLOT))
            blend_values.append((0, first, support_known, None, None))
            continue
        if first - 1 in known:  # previous minus support, clipped when both are known
            previous_kind = _PREVIOUS_CLIPPED if support_known else _PREVIOUS_KNOWN
            previous_select = (-support_select[0], -support_select[1])
        else:
            previous_kind = _PREVIOUS_SLOT
            other = _SLOT_SELECT[first - 1 - first_slot]
            previous_select = (other[0] - support_select[0], other[1] - support_select[1])
        following_slot = first + 1 - first_slot
        if closing_step is not None and first + 1 >= closing_step:
            following_kind, following_select = _FOLLOWING_ZERO, _NO_SLOT  # the closing foot lands parallel
        elif first + 1 in known:
            following_kind, following_select = _FOLLOWING_KNOWN, _NO_SLOT
        elif following_slot in (0, 1) and layout.slot_used[following_slot]:
            other = _SLOT_SELECT[following_slot]
            following_kind = _FOLLOWING_SLOT
            following_select = (other[0] - support_select[0], other[1] - support_select[1])
        else:  # beyond the previewed steps: keep turning as from y_{j-1} to y_j
            following_kind = _FOLLOWING_AS_PREVIOUS
            following_select = (-previous_select[0], -previous_select[1])
        start = timeline.double_support_samples + timeline.step_samples * first
        structure.append((begin, end, iteration + 1 + begin - start, support_select,
                          previous_select, following_select))
        blend_values.append((1, first, support_known, previous_kind, following_kind))
    blend = hip_blend_matrices(tuple(structure), n, timeline.step_samples, limit)
    sides = (timeline.side(first_slot), timeline.side(first_slot + 1))
    bounds = [p.feet_yaw_bounds(side) if slot_used[slot] else (-INFINITY, INFINITY)
              for slot, side in enumerate(sides)]
    closing_slots = tuple(timeline.side(closing_step)
                          if closing_step is not None and closing_step == first_slot + slot + 1 else None
                          for slot in (0, 1))
    select_flat = layout.slot_select.T.ravel().copy()
    plan = HorizonPlan(
        layout.slot_select, select_flat, layout.fixed_mask, slot_used,
        (bool(slot_used[0]), bool(slot_used[1])), (~slot_used).astype(float), first_slot, half_width, hip_low,
        hip_high, tuple(closing_runs), tuple(single), tuple(double), blend, tuple(blend_values), sides,
        np.array([low for low, _ in bounds]), np.array([high for _, high in bounds]),
        np.array([-side_sign(side) for side in sides]),
        (side_sign(sides[0]) * p.foot_separation, side_sign(sides[1]) * p.foot_separation),
        cop_weight, closing_slots)
    _read_only(plan.slot_select, plan.select_flat, plan.fixed_mask, plan.slot_used, plan.slot_weight,
               plan.half_width,
               plan.hip_low, plan.hip_high, plan.feet_low, plan.feet_high, plan.kin_mirror, plan.cop_weight)
    return plan


#: A plan, the views of a support's buffers over its known runs and its ``q`` buffer.
_PlanEntry = tuple[HorizonPlan, tuple, tuple, np.ndarray]


@functools.lru_cache(maxsize=1024)
def cached_plan(parameters: WalkingParameters, timeline: SupportTimeline, iteration: int, first_free: int,
                horizon: int) -> HorizonPlan:
    """:func:`build_plan`, kept for the process: a plan is an immutable value of its arguments.

    The generators of one process (``visiwalk paper``'s seeds, a campaign
    worker's walks) meet the same few dozen structures; each is built once,
    its arrays made read-only (a generator that wrote into one would raise).
    """
    plan = build_plan(parameters, timeline, iteration, first_free, horizon)
    for value in vars(plan).values():  # shared by every generator of the process: read-only
        if isinstance(value, np.ndarray):
            value.flags.writeable = False
    return plan


class HorizonSupport:
    """Support of the predicted samples of one generator (buffers reused every iteration).

    Attributes (valid after :meth:`update`):
        plan: The :class:`HorizonPlan` of this iteration's structure.
        shift: ``m``, added to the plan's step indices.
        center: (N, 2) CoP centre of the known supports (m), 0 elsewhere.
        fixed_yaw: (N,) yaw of the known supports, 0 on slot samples (rad).
        half_width: (N,) half width of the CoP region (m).
        slot_steps: Step index of each footstep slot.
        previous: ``(x, y, yaw)`` of the known step before slot 0.
        blend_q: The hip blend's known values ``q`` (see :func:`hip_blend_matrices`).

    Args:
        parameters: Walking parameters.
        horizon: ``N``.
        fixed_yaw: (N,) buffer to write the known yaws into (e.g. the
            orientation QP's parameter block), default a new one.
        half_width: (N,) buffer for the half widths (e.g. the position QP's block).
    """

    def __init__(self, parameters: WalkingParameters, horizon: int, fixed_yaw: np.ndarray | None = None,
                 half_width: np.ndarray | None = None):
        self.parameters = parameters
        self.horizon = horizon
        self.center = np.zeros((horizon, 2))
        self.fixed_yaw = np.zeros(horizon) if fixed_yaw is None else fixed_yaw
        self.half_width = np.zeros(horizon) if half_width is None else half_width
        self.plan: HorizonPlan | None = None
        self.shift = 0
        self.slot_steps = (1, 2)
        self.previous = (0.0, 0.0, 0.0)
        self.blend_q: np.ndarray | None = None
        #: per structure key: the plan and the views of the buffers over its known runs
        self._plans: dict[tuple, _PlanEntry] = {}
        self._cop_half_width = parameters.cop_half_width
        self._step_limit = parameters.feet_yaw_step_max

    def update(self, timeline: SupportTimeline, iteration: int, known: dict, first_free: int) -> None:
        """Lay out the support of samples ``iteration + 1 ..``.

        Args:
            timeline: The step timing.
            iteration: Current sample ``k``.
            known: Known footsteps ``step → (x, y, yaw)``: steps ``−1 .. first_free − 1``.
            first_free: The first step ``>= 1`` not known.
        """
        first_sample = iteration + 1
        start = timeline.double_support_samples
        step_samples = timeline.step_samples
        shift = 0
        if first_sample >= start:
            shift = min((first_sample - start) // step_samples, first_free - 1)
        closing = timeline.closing_step
        # the side of step m is fixed by the first support and the parity of m
        key = (timeline.first_support, shift % 2, iteration - step_samples * shift, first_free - shift,
               None if closing is None else closing - shift)
        entry = self._plans.get(key)
        if entry is None:
            entry = self._plans[key] = self._new_plan(timeline, key)
        plan, single, double, blend_q = entry
        self.plan = plan
        self.shift = shift
        first_slot = plan.slot_step + shift
        self.slot_steps = (first_slot, first_slot + 1)
        self.previous = known[first_slot - 1]
        self._geometry(plan, single, double, known, shift)
        self.blend_q = self._blend_values(plan, known, shift, blend_q)

    def _new_plan(self, timeline: SupportTimeline, key: tuple) -> _PlanEntry:
        """The plan of a structure key, the views of the buffers over its known runs, its ``q`` buffer.

        ``single``: ``(centre x, centre y, yaw, step)`` per run on one known
        foot; ``double``: ``(centre x, centre y, yaw, half width, first,
        second)`` per run on two.
        """
        first_support, parity, iteration, first_free, closing = key
        side = first_support if parity == 0 else other_side(first_support)
        shifted = SupportTimeline(timeline.double_support_samples, timeline.step_samples, side, closing)
        plan = cached_plan(self.parameters, shifted, iteration, first_free, self.horizon)
        center_x, center_y = self.center[:, 0], self.center[:, 1]
        yaw, half_width = self.fixed_yaw, self.half_width
        single = tuple((center_x[begin:end], center_y[begin:end], yaw[begin:end], step)
                       for begin, end, step in plan.single)
        double = tuple((center_x[begin:end], center_y[begin:end], yaw[begin:end], half_width[begin:end],
                        first, second) for begin, end, first, second in plan.double)
        return plan, single, double, np.zeros(3 * len(plan.blend_values))

    def _geometry(self, plan: HorizonPlan, single: tuple, double: tuple, known: dict, shift: int) -> None:
        """Per-sample known CoP centre, yaw and half width (the plan has the rest).

        A run on one known foot has its centre and yaw; on two, the middle of
        their centres, the first one's yaw and the half width widened by half
        their distance. Zero elsewhere (the runs cover the known samples).
        """
        self.center.fill(0.0)
        self.fixed_yaw.fill(0.0)
        self.half_width[:] = plan.half_width
        for center_x, center_y, yaw, step in single:
            x, y, foot_yaw = known[step + shift]
            center_x.fill(x)
            center_y.fill(y)
            yaw.fill(foot_yaw)
        for center_x, center_y, yaw, half_width, first, second in double:
            a, b = known[first + shift], known[second + shift]
            center_x.fill((a[0] + b[0]) / 2.0)
            center_y.fill((a[1] + b[1]) / 2.0)
            yaw.fill(a[2])
            half_width.fill(self._cop_half_width + math.hypot(a[0] - b[0], a[1] - b[1]) / 2.0)

    def _blend_values(self, plan: HorizonPlan, known: dict, shift: int, values: np.ndarray) -> np.ndarray:
        """The known values ``q = (y_j, d_p, d_n)`` per segment of the hip blend, written into ``values``.

        Neighbour differences of two known yaws are clipped to ±``feet_yaw_step_max``.
        """
        limit = self._step_limit
        low = -limit
        q = []
        for single, first, support_known, previous_kind, following_kind in plan.blend_values:
            step = first + shift
            support = known[step][2] if support_known else 0.0
            if not single:
                q += (support, 0.0, 0.0)
                continue
            if previous_kind == _PREVIOUS_SLOT:
                previous = -support
            else:
                previous = known[step - 1][2] - support
                if previous_kind == _PREVIOUS_CLIPPED:
                    previous = low if previous < low else limit if previous > limit else previous
            if following_kind == _FOLLOWING_ZERO:
                following = 0.0
            elif following_kind == _FOLLOWING_KNOWN:
                following = known[step + 1][2] - support
                following = low if following < low else limit if following > limit else following
            elif following_kind == _FOLLOWING_SLOT:
                following = -support
            else:
                following = -previous
            q += (support, previous, following)
        values[:] = q
        return values
