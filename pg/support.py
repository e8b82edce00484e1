"""Support phases: timing of the steps and the support of every predicted sample.

Timeline (sample indices, one sample every ``T``):

- ``[0, D)``: initial double support on steps ``−1`` and ``0`` (the two
  initial feet; step 0 is the first support foot);
- ``[D + S j, D + S (j + 1))``: single support on step ``j >= 0``; step
  ``j >= 1`` lands at sample ``D + S j`` and the foot of step ``j − 1``
  lifts off at that instant (no double support while walking, as in Herdt);
- after a stop request, a *closing* step ``c`` is placed beside step
  ``c − 1`` and double support on ``(c − 1, c)`` lasts from its landing on.

Sides alternate: step 0 has the first support side, step ``−1`` the other.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from visiwalk.pg.feet import other_side

#: Marker of "no step" in step-index arrays.
NO_STEP = -2


@dataclass(frozen=True)
class SupportTimeline:
    """Fixed-period step timing.

    Attributes:
        double_support_samples: ``D``, samples of initial double support.
        step_samples: ``S``, samples per single support.
        first_support: Side of step 0, the first single-support foot.
        closing_step: Index of the closing step once a stop is requested, else None.
    """

    double_support_samples: int
    step_samples: int
    first_support: str = "left"
    closing_step: int | None = None

    def side(self, step: int) -> str:
        """Side ("left"/"right") of step ``step >= −1``."""
        return self.first_support if step % 2 == 0 else other_side(self.first_support)

    def landing_sample(self, step: int) -> int:
        """Sample at which step ``step`` starts supporting (0 for the initial feet)."""
        return 0 if step <= 0 else self.double_support_samples + self.step_samples * step

    def liftoff_sample(self, step: int) -> int | None:
        """Sample at which the foot of ``step`` lifts off, None if it never does."""
        if self.closing_step is not None and step >= self.closing_step - 1:
            return None
        if step == -1:
            return self.double_support_samples
        return self.landing_sample(step + 1)

    def with_closing_step(self, step: int) -> SupportTimeline:
        """Return the timeline that closes the stance with ``step``."""
        return replace(self, closing_step=int(step))

    def phase(self, sample: int) -> tuple[tuple[int, int], int | None]:
        """Support of one sample.

        Returns:
            ``((first, second), end)``: the supporting steps (``second`` is
            :data:`NO_STEP` in single support) and the first sample after the
            phase (None when the phase never ends).
        """
        start = self.double_support_samples
        if sample < start:
            if self.closing_step == 0:
                return (-1, 0), None
            return (-1, 0), start
        step = (sample - start) // self.step_samples
        if self.closing_step is not None and step >= self.closing_step:
            closing = self.closing_step
            return (closing - 1, closing), None
        return (step, NO_STEP), start + self.step_samples * (step + 1)

    def segments(self, first_sample: int, count: int) -> list[tuple[int, int, tuple[int, int]]]:
        """Split samples ``first_sample .. first_sample + count − 1`` into phases.

        Returns:
            ``(offset_begin, offset_end, steps)`` per phase, offsets relative
            to ``first_sample`` (end exclusive).
        """
        result = []
        offset = 0
        while offset < count:
            steps, end = self.phase(first_sample + offset)
            stop = count if end is None else min(count, end - first_sample)
            result.append((offset, stop, steps))
            offset = stop
        return result


@dataclass(frozen=True)
class HorizonLayout:
    """Support of the predicted samples ``k+1 .. k+N`` and the free footsteps.

    The QPs have two footstep *slots*; slot ``s`` holds step ``slot_step[s]``.
    Samples supported by known feet only are *fixed*.

    Attributes:
        slot_select: (N, 2) one-hot rows: sample on the foot of slot 0 or 1.
        fixed_mask: (N,) 1 where the support is known.
        slot_step: (2,) step index of each slot.
        slot_used: (2,) whether the slot supports at least one predicted sample.
        segments: ``(begin, end, steps)`` runs of samples with the same support
            (offsets in the horizon, end exclusive; ``steps`` the supporting step
            indices, the second :data:`NO_STEP` in single support).
    """

    slot_select: np.ndarray
    fixed_mask: np.ndarray
    slot_step: np.ndarray
    slot_used: np.ndarray
    segments: tuple[tuple[int, int, tuple[int, int]], ...] = ()


def horizon_layout(timeline: SupportTimeline, iteration: int, horizon: int,
                   known_steps) -> HorizonLayout:
    """Support of every predicted sample at MPC iteration ``iteration``.

    Args:
        timeline: The step timing.
        iteration: Current sample ``k``; the horizon is ``k+1 .. k+N``.
        horizon: ``N``.
        known_steps: Container of step indices whose pose is known (landed,
            frozen or pinned).

    Returns:
        The layout; the slots are the first two steps ``>= 1`` not known.
    """
    first_free = 1
    while first_free in known_steps:
        first_free += 1
    slot_step = np.array([first_free, first_free + 1])
    slot_select = np.zeros((horizon, 2))
    fixed_mask = np.zeros(horizon)
    segments = []
    used = [False, False]
    for begin, end, steps in timeline.segments(iteration + 1, horizon):
        if steps[0] in known_steps and (steps[1] == NO_STEP or steps[1] in known_steps):
            fixed_mask[begin:end] = 1.0
        elif steps[0] - first_free in (0, 1) and (steps[1] == NO_STEP or steps[1] not in known_steps):
            # Single support on a free footstep, or the final double support
            # whose closing step is not pinned yet: the closing foot lands
            # beside the free one, so the hull moves with the free footstep
            # (the generator adds the lateral offset of the hull centre).
            slot_select[begin:end, steps[0] - first_free] = 1.0
            used[steps[0] - first_free] = True
        else:
            raise ValueError(f"sample support {steps} is neither known nor a footstep slot")
        segments.append((begin, end, steps))
    return HorizonLayout(slot_select, fixed_mask, slot_step, np.array(used), tuple(segments))
