"""PatternGenerator instances are independent: no solver state (warm start, buffers) is shared."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pg_scenes import region_walker

from visiwalk.maps.types import Pose2D
from visiwalk.pg import formulation
from visiwalk.pg.daqp_qp import DaqpQP
from visiwalk.pg.generator import PatternGenerator
from visiwalk.pg.parameters import WalkingParameters
from visiwalk.pg.qp import ParametricQP
from visiwalk.pg.reference import ConstantReference, linearized_heading, linearized_velocity_reference
from visiwalk.pg.soft import DaqpSoftenedQP

PARAMETERS = WalkingParameters()


class CurvedReference:
    """An Eq. 6 reference with a heading gradient (couples x and y)."""

    mode = "nonholonomic"

    def orientation(self, predicted_xy, trunk_yaw):
        return linearized_heading(0.4, (0.3, -0.2), (0.0, 0.0), predicted_xy, trunk_yaw)

    def velocity(self, trunk_prediction):
        return linearized_velocity_reference(0.4, (0.3, -0.2), 0.2, (0.0, 0.0), PARAMETERS.horizon)


def make_walkers(solver="daqp"):
    curved = PatternGenerator(PARAMETERS, Pose2D(0.0, 0.0, 0.3), solver, landmark=(3.0, 1.0),
                              fov_half_angle=math.radians(45.0))
    turning = PatternGenerator(PARAMETERS, Pose2D(1.0, -2.0, -1.0), solver, first_support="right")
    return [(curved, CurvedReference()), (turning, ConstantReference(0.1, 0.05, 0.3, PARAMETERS))]


def trace(walker):
    return np.concatenate([walker.com_x, walker.com_y, walker.trunk,
                           np.ravel([walker.known[step] for step in sorted(walker.known)])])


def run_alone(index: int, iterations: int, solver: str) -> list[np.ndarray]:
    walker, reference = make_walkers(solver)[index]
    states = []
    for _ in range(iterations):
        walker.step(reference)
        states.append(trace(walker))
    return states


def run_interleaved(iterations: int, solver: str) -> list[list[np.ndarray]]:
    walkers = make_walkers(solver)
    states = [[], []]
    for _ in range(iterations):
        for index, (walker, reference) in enumerate(walkers):
            walker.step(reference)
            states[index].append(trace(walker))
    return states


def assert_same_walks(solver: str, iterations: int = 40) -> None:
    together = run_interleaved(iterations, solver)
    for index in range(2):
        alone = run_alone(index, iterations, solver)
        for k, (expected, actual) in enumerate(zip(alone, together[index], strict=True)):
            assert expected.shape == actual.shape and np.array_equal(expected, actual), \
                f"generator {index} differs at iteration {k}"


# qpOASES keeps a hot start inside its solver object: the case that catches sharing.
@pytest.mark.parametrize("solver", ["daqp", "qpoases"])
def test_interleaved_generators_equal_each_run_alone(solver):
    assert_same_walks(solver)


def test_each_generator_owns_its_qps():
    first, second = (walker for walker, _ in make_walkers())
    assert first.position_qp is not second.position_qp
    assert first.orientation_qp is not second.orientation_qp
    assert first.position_qp.parameters is not second.position_qp.parameters
    # the compiled, pure part is shared
    assert first.position_qp.compiled_qp is second.position_qp.compiled_qp


def test_a_shared_solver_state_would_be_detected(monkeypatch):
    """The oracle can fail: sharing one stateful QP between generators changes the walks (qpOASES)."""
    shared = {}

    def cached(build):
        def build_once(*args):
            return shared.setdefault((build, args), build(*args))
        return build_once

    monkeypatch.setattr(formulation, "position_qp", cached(formulation.position_qp))
    monkeypatch.setattr(formulation, "orientation_qp", cached(formulation.orientation_qp))
    with pytest.raises(AssertionError):
        assert_same_walks("qpoases")


def test_the_generator_clock_counts_sampling_periods_from_zero():
    walker = PatternGenerator(PARAMETERS, Pose2D(0.0, 0.0, 0.0), "daqp")
    assert walker.iteration == 0 and walker.time == 0.0
    reference = ConstantReference(0.1, 0.0, 0.0, PARAMETERS)
    for count in range(1, 4):
        walker.step(reference)
        assert walker.iteration == count
        assert walker.time == pytest.approx(count * PARAMETERS.sampling_period, abs=1e-12)


def _plan_fields(plan):
    from dataclasses import fields
    return {field.name: getattr(plan, field.name) for field in fields(plan)}


def _same(a, b) -> bool:
    if isinstance(a, np.ndarray):
        return a.shape == np.shape(b) and np.array_equal(a, b)
    if isinstance(a, tuple) and isinstance(b, tuple):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
    return a == b


@pytest.mark.parametrize(("stop_at", "first_support", "shifts"), [(2, "left", 1), (23, "right", 3),
                                                                  (40, "left", 4)])
def test_the_cached_horizon_plan_equals_the_unshifted_one(stop_at, first_support, shifts):
    """HorizonSupport reuses a plan per structure, built with shifted step indices.

    Oracle: the plan built on the generator's own timeline, iteration and
    steps (no shift, nothing cached), and horizon_layout itself, at every
    iteration of a turning walk that stops (in the initial double support or
    while walking), so the slots, the closing step and both feet's sides go
    through every phase.
    """
    from visiwalk.pg.horizon import build_plan
    from visiwalk.pg.support import horizon_layout

    walker = PatternGenerator(PARAMETERS, Pose2D(0.2, -0.1, 0.3), "daqp", first_support=first_support)
    reference = ConstantReference(0.15, 0.02, 0.3, PARAMETERS)
    checked = set()
    while not walker.finished and walker.iteration < 200:
        if walker.iteration == stop_at:
            walker.request_stop()
        walker.step(reference)
        support = walker.support
        iteration = walker.iteration - 1
        first_free = walker._first_free
        unshifted = build_plan(PARAMETERS, walker.timeline, iteration, first_free, PARAMETERS.horizon)
        cached, expected = _plan_fields(support.plan), _plan_fields(unshifted)
        for name, value in expected.items():
            if name == "slot_step":
                assert cached[name] + support.shift == value, (iteration, name)
            elif name in ("single", "double", "blend_values"):
                shifted = tuple(tuple(item + support.shift if index in
                                      ((2,) if name == "single" else (2, 3) if name == "double" else (1,))
                                      else item for index, item in enumerate(entry))
                                for entry in cached[name])
                assert _same(shifted, value), (iteration, name)
            else:
                assert _same(cached[name], value), (iteration, name)
        layout = horizon_layout(walker.timeline, iteration, PARAMETERS.horizon, walker.known)
        assert np.array_equal(support.plan.slot_select, layout.slot_select)
        assert support.slot_steps == (int(layout.slot_step[0]), int(layout.slot_step[1]))
        checked.add(support.shift)
    assert walker.finished and len(checked) >= shifts


@pytest.mark.parametrize("solver", ["daqp", "qpoases", "proxqp", "highs"])
def test_these_solvers_ignore_the_warm_start_inputs(solver, monkeypatch):
    """Why ParametricQP does not copy their solution into x0/lam (qp.WARM_START_IGNORED).

    Random warm starts before every solve leave a 40-iteration turning walk
    (both QPs) bit-identical; should a CasADi upgrade make a plugin read them,
    this fails and the plugin must leave the set.
    """
    from visiwalk.pg import qp as qp_module

    assert solver in qp_module.WARM_START_IGNORED
    expected = run_alone(1, 40, solver)
    original = qp_module.ParametricQP.run
    rng = np.random.default_rng(5)

    def run_with_garbage(self):
        for array in self._warm:
            array[:] = rng.normal(0.0, 5.0, array.shape)
        return original(self)

    monkeypatch.setattr(qp_module.ParametricQP, "run", run_with_garbage)
    actual = run_alone(1, 40, solver)
    assert all(np.array_equal(a, b) for a, b in zip(expected, actual, strict=True))


def test_each_axis_integrates_its_own_first_jerk_over_one_period():
    """Oracle: the triple integrator x' = A x + B j written out by hand, per axis, with that axis' jerk."""
    T = PARAMETERS.sampling_period
    A = np.array([[1.0, T, T * T / 2.0], [0.0, 1.0, T], [0.0, 0.0, 1.0]])
    B = np.array([T**3 / 6.0, T * T / 2.0, T])
    walker, reference = make_walkers()[0]
    distinct = 0
    for _ in range(30):
        before = (walker.com_x.copy(), walker.com_y.copy(), walker.trunk.copy())
        walker.step(reference)
        jerk_x, jerk_y, jerk_yaw = walker.last_jerk
        np.testing.assert_allclose(walker.com_x, A @ before[0] + B * jerk_x, rtol=0, atol=1e-12)
        np.testing.assert_allclose(walker.com_y, A @ before[1] + B * jerk_y, rtol=0, atol=1e-12)
        np.testing.assert_allclose(walker.trunk, A @ before[2] + B * jerk_yaw, rtol=0, atol=1e-12)
        distinct += abs(jerk_x - jerk_y) > 1e-3 and abs(jerk_x - jerk_yaw) > 1e-3
    assert distinct > 10  # the walk makes the three jerks differ, so a swapped axis shows


def test_a_straight_walk_along_x_keeps_the_com_between_the_feet():
    """Walking forward along x from yaw 0: y only sways about the start line, x advances at the speed."""
    walker = PatternGenerator(PARAMETERS, Pose2D(0.0, 0.0, 0.0), "daqp")
    reference = ConstantReference(0.2, 0.0, 0.0, PARAMETERS)
    ys = []
    for _ in range(60):
        walker.step(reference)
        ys.append(walker.com_y[0])
    ys = np.array(ys)
    assert walker.com_x[0] > 0.2 * 60 * PARAMETERS.sampling_period * 0.3
    assert np.max(np.abs(ys)) < PARAMETERS.foot_separation / 2.0
    assert abs(walker.trunk[0]) < 1e-6


def test_a_short_curved_walk_keeps_every_independent_constraint():
    """pg_oracles (shapely soles, the reachable polygon written out, the HRP-2 feet-yaw numbers, a
    step-by-step LIPM): CoP in the support, feet reachable, feet yaw and hip limits, and the CoM
    is the integral of the applied jerks."""
    from pg_oracles import (
        assert_cop_in_support,
        assert_feet_yaw_within_limit,
        assert_hip_window_at_contact,
        assert_reachable,
        integrate_jerks,
    )

    from visiwalk.pg.walk import simulate_constant

    result = simulate_constant((0.15, 0.05, 0.25), 4.0, start=Pose2D(0.5, -0.5, 0.4))
    assert len(result.footsteps) >= 8
    assert_cop_in_support(result)
    assert_reachable(result)
    assert_feet_yaw_within_limit(result)
    assert_hip_window_at_contact(result)
    integrated = integrate_jerks(result)
    np.testing.assert_allclose(integrated[:, :, 0], result.com[:, 1:], atol=1e-9)


def test_displace_moves_the_com_trunk_and_the_feet_from_a_step_on():
    walker, reference = make_walkers()[1]
    for _ in range(25):
        walker.step(reference)
    before = (walker.com_x.copy(), walker.com_y.copy(), walker.trunk.copy(), dict(walker.known))
    from_step = max(walker.known)
    walker.displace(0.03, -0.02, 0.1, from_step=from_step)
    np.testing.assert_allclose(walker.com_x, before[0] + [0.03, 0.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(walker.com_y, before[1] + [-0.02, 0.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(walker.trunk, before[2] + [0.1, 0.0, 0.0], atol=1e-15)
    for step, (x, y, yaw) in before[3].items():
        moved = step >= from_step
        assert walker.known[step] == pytest.approx((x + 0.03 * moved, y - 0.02 * moved, yaw + 0.1 * moved))
    pushed = dict(walker.known)
    walker.displace(-0.01, 0.01)  # a push: the feet stay
    assert walker.known == pushed


def _cop_regions(walker):
    """Per horizon sample: the CoP rectangle's centre (fixed part + selected slots of the last
    solution), yaw and half extents, read from the position QP's parameters."""
    n = PARAMETERS.horizon
    views = formulation.position_layout(n).views(walker.position_qp.parameters)
    solution = walker.position_qp.solve().x
    u = formulation.position_variables(n).views(solution)
    select = np.column_stack([views["select"][:n], views["select"][n:]])
    centre = np.column_stack([views["fixed_x"] + select @ u["foot_x"],
                              views["fixed_y"] + select @ u["foot_y"]])
    yaw = np.arctan2(views["sin"], views["cos"])
    return centre, yaw, views["half_length"].copy(), views["half_width"].copy(), u


def test_the_initial_double_support_region_is_the_hull_of_both_soles():
    """Hand values: feet 0.2 m apart about the start, so the region is centred on the start, turned
    by its yaw, and cop_half_width + 0.1 m wide (half)."""
    start = Pose2D(1.0, 2.0, 0.3)
    walker = PatternGenerator(PARAMETERS, start, "daqp")
    walker.step(ConstantReference(0.1, 0.0, 0.0, PARAMETERS))
    assert PARAMETERS.foot_separation == 0.2
    centre, yaw, half_length, half_width, _ = _cop_regions(walker)
    double = PARAMETERS.initial_double_support_samples - 1  # samples 1 .. D - 1 after the first
    assert double >= 2
    np.testing.assert_allclose(centre[:double], np.tile([1.0, 2.0], (double, 1)), atol=1e-12)
    np.testing.assert_allclose(yaw[:double], 0.3, atol=1e-12)
    np.testing.assert_allclose(half_width[:double], PARAMETERS.cop_half_width + 0.1, atol=1e-12)
    np.testing.assert_allclose(half_length, PARAMETERS.cop_half_length, atol=1e-12)
    assert np.all(half_width[double:] <= PARAMETERS.cop_half_width + 0.1 + 1e-12)


def test_the_final_stance_region_lies_between_the_free_foot_and_its_closing_partner():
    """After a stop request the last free footstep is a slot and the closing foot lands one
    separation beside it, on its own side: the region is centred halfway, across the slot's yaw."""
    from visiwalk.pg.feet import side_sign

    walker = PatternGenerator(PARAMETERS, Pose2D(0.0, 0.0, 0.2), "daqp")
    reference = ConstantReference(0.15, 0.0, 0.1, PARAMETERS)
    for _ in range(20):
        walker.step(reference)
    walker.request_stop()
    checked = 0
    for _ in range(6):
        walker.step(reference)
        closing = walker.timeline.closing_step
        if closing in walker.known:
            break
        centre, yaw, _, half_width, u = _cop_regions(walker)
        wide = np.flatnonzero(np.abs(half_width - (PARAMETERS.cop_half_width + 0.1)) < 1e-12)
        wide = wide[wide > 0]
        if not wide.size:
            continue
        slot = int(np.argmax(np.abs(formulation.position_layout(PARAMETERS.horizon).views(
            walker.position_qp.parameters)["select"].reshape(2, -1)[:, wide[-1]])))
        foot = np.array([u["foot_x"][slot], u["foot_y"][slot]])
        lateral = side_sign(walker.timeline.side(closing)) * 0.1
        expected = foot + lateral * np.array([-np.sin(yaw[wide[-1]]), np.cos(yaw[wide[-1]])])
        np.testing.assert_allclose(centre[wide[-1]], expected, atol=1e-9)
        checked += 1
    assert checked >= 1


def test_a_walk_cut_by_its_duration_reports_times_within_it_and_wrapped_trunk_yaws():
    """Without a stop the last feet are still swinging at the end: every footstep lies within
    [0, end] (t_start <= t_end <= end); a turn across pi is reported wrapped to [-pi, pi) and
    unwraps back to the same turn."""
    from visiwalk.pg.walk import simulate_constant

    result = simulate_constant((0.05, 0.0, 0.5), 10.0, start=Pose2D(0.0, 0.0, 2.5), stop=False)
    end = result.com[-1, 0]
    assert all(0.0 <= step.t_start <= step.t_end <= end + 1e-9 for step in result.footsteps)
    assert result.footsteps[-1].t_end == pytest.approx(end)
    yaw = result.trunk_yaw[:, 1]
    assert np.all((yaw >= -np.pi) & (yaw < np.pi))
    turned = np.unwrap(yaw)[-1] - yaw[0]
    assert yaw[0] + turned > np.pi + 1.0  # the trunk did cross the wrap-around
    np.testing.assert_allclose(np.cos(yaw), np.cos(np.unwrap(yaw)), atol=1e-12)


# --- the position QP's softened stages with obstacle regions (pg/generator.py _solve) -----------

def _watch_solves(walker, monkeypatch):
    """Record every QP solve as (qp, found), and the QP each position ``_solve`` accepted."""
    solves, accepted = [], []

    def watching(run):
        def watched(self):
            found = run(self)
            solves.append((self, found))
            return found
        return watched

    solve = walker._solve

    def watched_solve(qp, label, stages):
        result = solve(qp, label, stages)
        if label == "position":
            accepted.append(result[0])
        return result

    # the position QP's softened stages are daqp soft-row solves (pg/soft.py), the regular QPs
    # direct daqp solves (pg/daqp_qp.py), the orientation QP's softened stages ParametricQPs
    monkeypatch.setattr(ParametricQP, "run", watching(ParametricQP.run))
    monkeypatch.setattr(DaqpQP, "run", watching(DaqpQP.run))
    monkeypatch.setattr(DaqpSoftenedQP, "run", watching(DaqpSoftenedQP.run))
    monkeypatch.setattr(walker, "_solve", watched_solve)
    return solves, accepted


def _hard_row_violation(walker, solution: ParametricQP) -> float:
    """Largest violation (m) of the position QP's non-region rows by ``solution.x``, from the
    unsoftened QP's own matrices (no slack columns): the rows the "regions" stage keeps hard."""
    problem = formulation.position_problem(PARAMETERS, True)
    data = walker.position_qp.matrices(solution.parameters)
    regions = set(problem.qp.row_range("regions"))
    hard = np.array([row not in regions for row in range(data.A.shape[0])])
    assert hard.sum() > 0 and len(regions) > 0
    rows = data.A[hard] @ solution.x[: walker.position_qp.variable_count]
    return float(np.max(np.maximum(rows - data.uba[hard], data.lba[hard] - rows)))


def test_infeasible_hard_rows_skip_the_regions_stage(monkeypatch):
    """A CoM 1 m beside its feet: no CoP/capture/reachability solution, so the "regions" stage
    (region rows softened only) cannot have one either; it is neither built nor solved, and the
    walk takes the every-row softened solution."""
    walker, reference = region_walker(PARAMETERS)
    walker.displace(1.0, 0.0)  # a push: the feet stay, the CoM is far outside their capture
    solves, accepted = _watch_solves(walker, monkeypatch)
    walker.step(reference)
    position = [(qp, found) for qp, found in solves if qp.name.startswith("position")]
    assert position[0] == (walker.position_qp, False)
    assert position[1][0].name == "position_hard_rows" and not position[1][1]
    assert ("position", "regions") not in walker._softened
    every_row = walker._softened["position", True]
    assert position[2:] == [(every_row, True)]
    assert accepted == [every_row] and walker.log.record().position.softened
    # the oracle can fail: the same state violates the hard rows by far more than the push's tolerance
    assert _hard_row_violation(walker, every_row) > 0.1


def test_feasible_hard_rows_keep_the_regions_stage(monkeypatch):
    """Region rows no step can meet (the CoM region's offsets lowered by 10 m: empty), the other rows
    feasible: the "regions" stage is solved and its solution taken, as before the check, and
    it keeps its hard rows (independent check on the unsoftened QP's matrices)."""
    walker, reference = region_walker(PARAMETERS)
    fill = walker.regions.fill

    def shrunk(views, *args):
        fill(views, *args)
        views["com_region_b"][:] -= 10.0

    walker.regions.fill = shrunk
    solves, accepted = _watch_solves(walker, monkeypatch)
    walker.step(reference)
    position = [(qp, found) for qp, found in solves if qp.name.startswith("position")]
    assert position[0] == (walker.position_qp, False)
    assert position[1][0].name == "position_hard_rows" and position[1][1]
    regions_stage = walker._softened["position", "regions"]
    assert position[2:] == [(regions_stage, True)]
    assert ("position", True) not in walker._softened
    assert accepted == [regions_stage] and walker.log.record().position.softened
    assert _hard_row_violation(walker, regions_stage) <= 1e-6
