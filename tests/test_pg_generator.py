"""PatternGenerator instances are independent: no solver state (warm start, buffers) is shared."""

from __future__ import annotations

import math

import numpy as np
import pytest

from visiwalk.maps.types import Pose2D
from visiwalk.pg import formulation
from visiwalk.pg.generator import PatternGenerator
from visiwalk.pg.parameters import WalkingParameters
from visiwalk.pg.reference import ConstantReference, linearized_heading, linearized_velocity_reference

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
