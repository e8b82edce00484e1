"""The support of the predicted samples at one MPC iteration, as both QPs need it.

Per iteration (:meth:`HorizonSupport.update`): the layout of the horizon
(:func:`visiwalk.pg.support.horizon_layout`: which samples stand on known feet,
which on the two footstep slots), the CoP centre, yaw and half width of the
known supports, the hip window of each sample, the final-stance runs around
a free slot and the continuous hip blend of the footstep yaws
(:func:`visiwalk.pg.orientation.hip_blend_matrices`). One instance per
generator; its arrays are rewritten in place every iteration.
"""

from __future__ import annotations

import math

import numpy as np

from visiwalk.pg.feet import side_sign
from visiwalk.pg.orientation import hip_blend_matrices, hip_bounds
from visiwalk.pg.parameters import WalkingParameters
from visiwalk.pg.support import NO_STEP, HorizonLayout, SupportTimeline, horizon_layout

_NO_SLOT = (0.0, 0.0)
_SLOT_SELECT = ((1.0, 0.0), (0.0, 1.0))


class HorizonSupport:
    """Support of the predicted samples of one generator (buffers reused every iteration).

    Attributes (valid after :meth:`update`):
        layout: Supports and footstep slots of the horizon.
        center: (N, 2) CoP centre of the known supports (m), 0 elsewhere.
        fixed_yaw: (N,) yaw of the known supports, 0 on slot samples (rad).
        half_width: (N,) half width of the CoP region (m).
        hip_low: (N,) lower hip bound before the blend shrink (rad).
        hip_high: (N,) upper hip bound (rad).
        closing: ``(begin, end, slot, lateral)`` final-stance runs around a free slot.
        slot_steps: Step index of each footstep slot.
        previous: ``(x, y, yaw)`` of the known step before slot 0.
        blend: ``(coefficients, q, select, shrink)`` of the hip blend (see :meth:`hip_blend`).

    Args:
        parameters: Walking parameters.
        horizon: ``N``.
    """

    def __init__(self, parameters: WalkingParameters, horizon: int):
        p = parameters
        self.parameters = p
        self.horizon = horizon
        self.center = np.zeros((horizon, 2))
        self.fixed_yaw = np.zeros(horizon)
        self.half_width = np.zeros(horizon)
        self.hip_low = np.zeros(horizon)
        self.hip_high = np.zeros(horizon)
        self.layout: HorizonLayout | None = None
        self.closing: list[tuple[int, int, int, float]] = []
        self.slot_steps = (1, 2)
        self.previous = (0.0, 0.0, 0.0)
        self.blend = None
        # constants of the walk
        self._cop_half_width = p.cop_half_width
        self._stance_half_width = p.cop_half_width + p.foot_separation / 2.0
        self._half_separation = p.foot_separation / 2.0
        both = hip_bounds(None, p.hip_yaw_min, p.hip_yaw_max)
        self._hip_both = both
        self._hip_side = {side: hip_bounds(side, p.hip_yaw_min, p.hip_yaw_max) for side in ("left", "right")}
        self._step_limit = p.feet_yaw_step_max

    def update(self, timeline: SupportTimeline, iteration: int, known: dict) -> None:
        """Lay out the support of samples ``iteration + 1 ..`` given the known steps."""
        layout = horizon_layout(timeline, iteration, self.horizon, known)
        self.layout = layout
        first_slot = int(layout.slot_step[0])
        self.slot_steps = (first_slot, first_slot + 1)
        self.previous = known[first_slot - 1]
        self._geometry(timeline, layout, known, first_slot)
        self.blend = self._hip_blend(timeline, layout, known, first_slot, iteration)

    def _geometry(self, timeline: SupportTimeline, layout: HorizonLayout, known: dict,
                  first_slot: int) -> None:
        """Per-sample known CoP centre, yaw and half width, hip bounds, closing segments.

        The half length is the same at every sample (written once by the generator).
        """
        center, yaw, half_width = self.center, self.fixed_yaw, self.half_width
        hip_low, hip_high = self.hip_low, self.hip_high
        center.fill(0.0)
        yaw.fill(0.0)
        half_width.fill(self._cop_half_width)
        # double support (and both legs' limits): the intersection of the two windows
        hip_low.fill(self._hip_both[0])
        hip_high.fill(self._hip_both[1])
        closing = self.closing
        closing.clear()
        both_legs = self.parameters.hip_limits_both_legs
        for begin, end, (first, second) in layout.segments:
            if second != NO_STEP and second not in known:
                # final stance around a free footstep: hull centre offset by half the
                # feet distance towards the closing foot, set once the slot yaw is known
                half_width[begin:end] = self._stance_half_width
                lateral = side_sign(timeline.side(second)) * self._half_separation
                closing.append((begin, end, first - first_slot, lateral))
            elif second == NO_STEP:
                if not both_legs:
                    hip_low[begin:end], hip_high[begin:end] = self._hip_side[timeline.side(first)]
                if first in known:
                    foot = known[first]
                    center[begin:end] = foot[:2]
                    yaw[begin:end] = foot[2]
            else:
                a, b = known[first], known[second]
                center[begin:end] = ((a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0)
                yaw[begin:end] = a[2]
                half_width[begin:end] = self._cop_half_width + math.hypot(a[0] - b[0], a[1] - b[1]) / 2.0
        yaw *= layout.fixed_mask

    def _hip_blend(self, timeline: SupportTimeline, layout: HorizonLayout, known: dict, first_slot: int,
                   iteration: int):
        """Blend of the footstep yaws the hip window is centred on (see :func:`hip_blend_matrices`).

        Returns:
            ``(coefficients, q, select, shrink)``: the blend is ``coefficients q
            + select Θ_F`` (``select`` flattened column-wise, as the QP's
            ``select``); ``shrink`` (rad) is what the window loses at each sample.
        """
        limit = self._step_limit
        closing = timeline.closing_step
        no_slot = _NO_SLOT
        slot_select = _SLOT_SELECT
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
            structure.append((begin, end, iteration + 1 + begin - start, support_select,
                              previous_select, following_select))
            values += (support, previous, following)
        coefficients, select, shrink = hip_blend_matrices(tuple(structure), self.horizon,
                                                          timeline.step_samples, limit)
        return coefficients, np.array(values), select, shrink
