"""pg/horizon.HorizonSupport: the hip blend's known values against hand-computed clips."""

from __future__ import annotations

import math

import numpy as np
import pytest

from visiwalk.pg.horizon import HorizonSupport
from visiwalk.pg.parameters import WalkingParameters
from visiwalk.pg.support import SupportTimeline

PARAMETERS = WalkingParameters()


def known_steps(yaw_of, count: int = 10) -> dict:
    return {step: (0.1 * step, 0.1 * (-1) ** step, yaw_of(step)) for step in range(-1, count)}


@pytest.mark.parametrize("iteration", [3, 6, 9, 12, 15])
def test_known_neighbour_yaws_are_clipped_to_the_step_limit(iteration):
    # every footstep known, yaws alternating +-2 rad: each neighbour is 4 rad off the support, far
    # beyond feet_yaw_step_max, so each single-support triplet is (y, -sign(y) L, -sign(y) L)
    limit = PARAMETERS.feet_yaw_step_max
    support = HorizonSupport(PARAMETERS, PARAMETERS.horizon)
    support.update(SupportTimeline(2, 8, "left"), iteration, known_steps(lambda s: 2.0 * (-1) ** s), 10)
    triplets = np.asarray(support.blend_q).reshape(-1, 3)
    single = triplets[np.any(triplets[:, 1:] != 0.0, axis=1)]
    assert len(single) >= 2
    assert np.all(np.abs(triplets[:, 0]) == 2.0)
    for yaw, previous, following in single:
        assert previous == pytest.approx(-np.sign(yaw) * limit, abs=1e-12)
        assert following == pytest.approx(-np.sign(yaw) * limit, abs=1e-12)


@pytest.mark.parametrize("iteration", [3, 9, 15])
def test_known_neighbour_yaws_within_the_limit_pass_unchanged(iteration):
    support = HorizonSupport(PARAMETERS, PARAMETERS.horizon)
    yaw_of = lambda step: 0.1 * step  # noqa: E731  (each neighbour 0.1 rad away)
    support.update(SupportTimeline(2, 8, "left"), iteration, known_steps(yaw_of), 10)
    triplets = np.asarray(support.blend_q).reshape(-1, 3)
    single = triplets[np.any(triplets[:, 1:] != 0.0, axis=1)]
    assert len(single) >= 2
    for _, previous, following in single:
        assert previous == pytest.approx(-0.1, abs=1e-12) and following == pytest.approx(0.1, abs=1e-12)


# ---------------------------------------------------------------------------
# The whole plan against a re-derivation from the timing rules (pg/support.py's docstring),
# the hip-blend formula (pg/orientation.py) and the side conventions, written out here.
# ---------------------------------------------------------------------------

SMALL = WalkingParameters(step_period=0.4, initial_double_support=0.2, horizon=8, freeze_samples=1)


def _side(first_support: str, step: int) -> str:
    other = "right" if first_support == "left" else "left"
    return first_support if step % 2 == 0 else other


def _sign(side: str) -> float:
    return 1.0 if side == "left" else -1.0


def _support(D, S, closing, sample):
    """(first, second or None) supporting ``sample``."""
    if sample < D:
        return -1, 0
    step = (sample - D) // S
    if closing is not None and step >= closing:
        return closing - 1, closing
    return step, None


def _first_free(D, S, closing, iteration, threshold):
    """The first step not known: landings closer than ``threshold`` are frozen, the closing step is
    pinned once the step before it is known (as the generator does)."""
    step = 1
    while D + S * step - iteration < threshold and (closing is None or step < closing):
        step += 1
    if closing is not None and step == closing:
        step += 1
    return step


def _walk_cases(parameters, closing, rng):
    """(iteration, first_free, known) along a walk, with random feet and yaws (steps up to 0.5 rad
    apart: some neighbours within feet_yaw_step_max, some beyond)."""
    D, S = parameters.initial_double_support_samples, parameters.step_samples
    last = D + S * (closing + 2 if closing is not None else 6)
    poses, yaw = {}, 0.0
    for step in range(-1, 12):
        yaw += rng.uniform(-0.5, 0.5)
        poses[step] = (rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0), yaw)
    for iteration in range(0, last):
        first_free = _first_free(D, S, closing, iteration, max(parameters.freeze_samples, 1))
        yield iteration, first_free, {step: poses[step] for step in range(-1, first_free)}


def _expected(parameters, first_support, closing, iteration, first_free, known, slot_yaw):
    """Per sample: blend F̄, shrink, hip window, CoP centre, yaw, half width, mask, weight; per slot."""
    p = parameters
    D, S, n, limit = p.initial_double_support_samples, p.step_samples, p.horizon, p.feet_yaw_step_max
    both = (max(p.hip_yaw_min, -p.hip_yaw_max), min(p.hip_yaw_max, -p.hip_yaw_min))

    def yaw_of(step):
        return known[step][2] if step in known else slot_yaw[step - first_free]

    def clip(value):
        return min(max(value, -limit), limit)

    supports = [_support(D, S, closing, iteration + 1 + i) for i in range(n)]
    used = [any(first == first_free + slot for first, _ in supports) for slot in range(2)]
    rows = {key: np.zeros(n) for key in ("blend", "shrink", "low", "high", "x", "y", "yaw", "width",
                                         "mask", "weight")}
    closing_runs = []
    for i, (first, second) in enumerate(supports):
        sample = iteration + 1 + i
        rows["weight"][i] = p.stance_cop_weight if second is not None and second == closing else p.cop_weight
        rows["width"][i] = p.cop_half_width
        if second is not None:
            rows["blend"][i] = yaw_of(first)
            rows["low"][i], rows["high"][i] = both
            if second in known:
                a, b = known[first], known[second]
                rows["mask"][i] = 1.0
                rows["x"][i], rows["y"][i], rows["yaw"][i] = (a[0] + b[0]) / 2, (a[1] + b[1]) / 2, a[2]
                rows["width"][i] = p.cop_half_width + math.hypot(a[0] - b[0], a[1] - b[1]) / 2
            else:  # final stance around the free footstep ``first``
                rows["width"][i] = p.cop_half_width + p.foot_separation / 2
                closing_runs.append((i, first - first_free, _sign(_side(first_support, second))
                                     * p.foot_separation / 2))
            continue
        phase = (sample - D - S * first) / S
        support = yaw_of(first)
        previous = yaw_of(first - 1) - support
        if first - 1 in known and first in known:
            previous = clip(previous)
        if closing is not None and first + 1 >= closing:
            following = 0.0
        elif first + 1 in known:
            following = clip(yaw_of(first + 1) - support)
        elif first + 1 - first_free in (0, 1) and used[first + 1 - first_free]:
            following = yaw_of(first + 1) - support
        else:
            following = -previous
        rows["blend"][i] = support + max(0.5 - phase, 0.0) * previous + max(phase - 0.5, 0.0) * following
        rows["shrink"][i] = limit / 2
        window = both if p.hip_limits_both_legs else \
            ((p.hip_yaw_min, p.hip_yaw_max) if _side(first_support, first) == "left"
             else (-p.hip_yaw_max, -p.hip_yaw_min))
        rows["low"][i], rows["high"][i] = window
        if first in known:
            rows["mask"][i] = 1.0
            rows["x"][i], rows["y"][i], rows["yaw"][i] = known[first]
    sides = [_side(first_support, first_free + slot) for slot in range(2)]
    slots = {
        "used": used, "sides": tuple(sides),
        "feet_low": [p.feet_yaw_bounds(side)[0] if used[slot] else -1e20 for slot, side in enumerate(sides)],
        "feet_high": [p.feet_yaw_bounds(side)[1] if used[slot] else 1e20 for slot, side in enumerate(sides)],
        "kin_mirror": [-_sign(side) for side in sides],
        "nominal_lateral": [_sign(side) * p.foot_separation for side in sides],
        "closing_slots": tuple(_side(first_support, closing) if closing == first_free + slot + 1 else None
                               for slot in range(2)),
        "previous": known[first_free - 1],
    }
    return rows, closing_runs, slots


def _runs(closing_runs):
    """Sample-wise closing entries merged into (begin, end, slot, lateral) runs."""
    merged = []
    for i, slot, lateral in closing_runs:
        if merged and merged[-1][1] == i and merged[-1][2:] == (slot, lateral):
            merged[-1] = (merged[-1][0], i + 1, slot, lateral)
        else:
            merged.append((i, i + 1, slot, lateral))
    return merged


@pytest.mark.parametrize("parameters", [SMALL, SMALL.with_changes(hip_limits_both_legs=False), PARAMETERS],
                         ids=["small", "small-one-leg", "default"])
@pytest.mark.parametrize(("first_support", "closing"), [("left", None), ("right", None), ("left", 0),
                                                        ("right", 3), ("left", 4)])
def test_every_plan_of_a_walk_matches_the_rederived_support(parameters, first_support, closing):
    """At every iteration of a walk (with or without a stop, either first foot): the hip blend
    ``F̄ = coefficients q + select Θ`` for random slot yaws, its shrink and window, the known CoP
    centre / yaw / half width, the mask and CoP weights, the final-stance runs and the per-slot
    bounds, mirrors, nominal offsets and closing sides, against _expected."""
    rng = np.random.default_rng(7 if closing is None else 11 + closing)
    D, S = parameters.initial_double_support_samples, parameters.step_samples
    timeline = SupportTimeline(D, S, first_support, closing)
    support = HorizonSupport(parameters, parameters.horizon)
    checked = {"as_previous": 0, "closing": 0, "shift": 0}
    for iteration, first_free, known in _walk_cases(parameters, closing, rng):
        slot_yaw = rng.uniform(-1.0, 1.0, 2)
        support.update(timeline, iteration, known, first_free)
        plan = support.plan
        rows, closing_runs, slots = _expected(parameters, first_support, closing, iteration, first_free,
                                              known, slot_yaw)
        coefficients, select, shrink = plan.blend
        n = parameters.horizon
        blend = coefficients @ support.blend_q + select.reshape(2, n).T @ slot_yaw
        where = f"iteration {iteration}, first free {first_free}"
        np.testing.assert_allclose(blend, rows["blend"], atol=1e-12, err_msg=where)
        np.testing.assert_allclose(shrink, rows["shrink"], atol=1e-15, err_msg=where)
        np.testing.assert_allclose(plan.hip_low, rows["low"], atol=1e-15, err_msg=where)
        np.testing.assert_allclose(plan.hip_high, rows["high"], atol=1e-15, err_msg=where)
        np.testing.assert_allclose(support.center, np.column_stack([rows["x"], rows["y"]]), atol=1e-15,
                                   err_msg=where)
        np.testing.assert_allclose(support.fixed_yaw, rows["yaw"], atol=1e-15, err_msg=where)
        np.testing.assert_allclose(support.half_width, rows["width"], atol=1e-15, err_msg=where)
        np.testing.assert_array_equal(plan.fixed_mask, rows["mask"], err_msg=where)
        np.testing.assert_array_equal(plan.cop_weight, rows["weight"], err_msg=where)
        expected_runs = _runs(closing_runs)
        # pytest >= 9.2 refuses approx() of nested tuples: the indices exactly, the offsets approximately
        assert [run[:3] for run in plan.closing] == [run[:3] for run in expected_runs], where
        assert [run[3] for run in plan.closing] == pytest.approx([run[3] for run in expected_runs]), where
        assert support.slot_steps == (first_free, first_free + 1), where
        assert support.previous == slots["previous"], where
        assert plan.slot_used.tolist() == slots["used"], where
        np.testing.assert_array_equal(plan.slot_weight, [0.0 if used else 1.0 for used in slots["used"]])
        assert plan.sides == slots["sides"], where
        np.testing.assert_allclose(plan.feet_low, slots["feet_low"], err_msg=where)
        np.testing.assert_allclose(plan.feet_high, slots["feet_high"], err_msg=where)
        np.testing.assert_array_equal(plan.kin_mirror, slots["kin_mirror"], err_msg=where)
        assert plan.nominal_lateral == pytest.approx(tuple(slots["nominal_lateral"])), where
        assert plan.closing_slots == slots["closing_slots"], where
        checked["closing"] += bool(closing_runs)
        checked["shift"] += support.shift > 0
    if closing != 0:  # a stop in the initial double support never shifts
        assert checked["shift"] > 0
    if closing not in (None, 0):
        assert checked["closing"] > 0
