"""The regular QPs solved by the daqp package directly (pg/daqp_qp.py), against independent oracles.

Oracles: quadprog on the same dense matrices (random strictly convex QPs, fixed
and parametric), a fresh cold workspace for every warm-started solve, and
CasADi's own daqp (``conic``, the sparse layout) on the pattern generator's
position QP with obstacle regions.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pg_scenes import quadprog_minimiser, region_walker

from visiwalk.pg import formulation
from visiwalk.pg.daqp_qp import DaqpQP, regular_qp
from visiwalk.pg.parameters import WalkingParameters
from visiwalk.pg.qp import INFINITY, ConstraintBlock, ParametricQP, SymbolicQP, compile_qp

PARAMETERS = WalkingParameters()


def _random_qp(seed: int, n: int, m: int):
    """A strictly convex QP with rows feasible at a random point (some rows one-sided)."""
    rng = np.random.default_rng(seed)
    factor = rng.normal(size=(n, n))
    H = factor @ factor.T + 0.1 * np.eye(n)
    g = rng.normal(size=n)
    A = rng.normal(size=(m, n))
    point = rng.normal(size=n)
    values = A @ point
    lower = values - rng.uniform(0.0, 1.0, m)
    upper = values + rng.uniform(0.0, 1.0, m)
    lower[rng.random(m) < 0.3] = -INFINITY
    return H, g, A, lower, upper


def _parametric_problem(H, A, lower, upper) -> SymbolicQP:
    """``min ½uᵀHu + pᵀu`` s.t. ``lower ≤ A u ≤ upper``: the gradient is the parameter vector."""
    n = H.shape[0]
    u = ca.SX.sym("u", n)
    p = ca.SX.sym("p", n)
    objective = 0.5 * ca.mtimes([u.T, ca.DM(H), u]) + ca.dot(p, u)
    block = ConstraintBlock("rows", ca.mtimes(ca.DM(A), u), ca.DM(lower), ca.DM(upper))
    return SymbolicQP("random", u, p, objective, (block,))


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 10_000), st.integers(1, 8), st.integers(1, 20))
def test_the_solution_is_quadprogs_on_random_strictly_convex_qps(seed, n, m):
    H, g, A, lower, upper = _random_qp(seed, n, m)
    qp = DaqpQP(compile_qp(_parametric_problem(H, A, lower, upper), compiled=False, dense=True))
    solution = qp.solve(g)
    assert solution.found and solution.status == "SOLVER_RET_SUCCESS"
    expected = quadprog_minimiser(H, g, A, lower, upper)
    # daqp's primal tolerance is 1e-6 (scaled in the minimiser by the Hessian's conditioning)
    np.testing.assert_allclose(solution.x, expected, atol=1e-5 * (1.0 + np.abs(expected).max()))
    assert solution.objective == pytest.approx(0.5 * expected @ H @ expected + g @ expected, abs=1e-5)


@settings(max_examples=15, deadline=None)
@given(st.integers(0, 10_000))
def test_warm_started_solves_equal_cold_ones_along_a_parametric_sequence(seed):
    """One workspace through 30 gradients (each solve starts from the previous working set)
    gives the minimiser a new cold workspace and quadprog give for each gradient."""
    n, m = 6, 14
    H, g, A, lower, upper = _random_qp(seed, n, m)
    problem = compile_qp(_parametric_problem(H, A, lower, upper), compiled=False, dense=True)
    warm = DaqpQP(problem)
    rng = np.random.default_rng(seed + 1)
    gradients = g + np.cumsum(rng.normal(scale=0.3, size=(30, n)), axis=0)
    for gradient in gradients:
        found_warm = warm.solve(gradient)
        cold = DaqpQP(problem).solve(gradient)
        assert found_warm.found and cold.found
        np.testing.assert_allclose(found_warm.x, cold.x, atol=1e-8)
        # daqp accepts rows violated by its primal tolerance (1e-6); the Hessian's condition
        # number (up to ~300 here) scales that in the minimiser
        np.testing.assert_allclose(found_warm.x, quadprog_minimiser(H, gradient, A, lower, upper), atol=1e-5)
    assert not warm._cold  # the sequence did run warm-started


def test_an_infeasible_qp_is_a_failure_and_the_next_solve_starts_cold():
    H = np.eye(2)
    A = np.array([[1.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
    lower = np.array([1.0, -INFINITY, -1.0])
    upper = np.array([INFINITY, 0.0, 1.0])  # x0 >= 1 and x0 <= 0: no solution
    qp = DaqpQP(compile_qp(_parametric_problem(H, A, lower, upper), compiled=False, dense=True))
    solution = qp.solve(np.array([0.3, -0.2]))
    assert not solution.found and "infeasible" in solution.status
    assert not np.any(solution.x) and np.isnan(solution.objective)
    assert qp._cold  # a failure never seeds the next QP's working set


def test_the_failure_reset_leaves_a_feasible_sequence_exact():
    """Feasible, then infeasible (shifted rows), then feasible again: the third solve is quadprog's."""
    H, g, A, lower, upper = _random_qp(7, 4, 9)
    n = 4
    u = ca.SX.sym("u", n)
    p = ca.SX.sym("p", 1)
    rows = ca.mtimes(ca.DM(A), u)
    # p = 0: the random feasible rows; p = 1: rows 0 and 1 become x·a0 ≥ 5 + ... and contradict
    block = ConstraintBlock("rows", ca.vertcat(rows, u[0], u[0]), ca.vertcat(ca.DM(lower), -INFINITY, 10 * p),
                            ca.vertcat(ca.DM(upper), 10.0 - 20.0 * p, INFINITY))
    objective = 0.5 * ca.mtimes([u.T, ca.DM(H), u]) + ca.dot(ca.DM(g), u)
    qp = DaqpQP(compile_qp(SymbolicQP("switch", u, p, objective, (block,)), compiled=False, dense=True))
    first = qp.solve(np.array([0.0]))
    assert first.found
    assert not qp.solve(np.array([1.0])).found
    third = qp.solve(np.array([0.0]))
    assert third.found
    np.testing.assert_array_equal(third.x, first.x)  # a cold start again: the very same path


def test_a_daqp_qp_needs_the_dense_layout_and_the_dense_layout_no_conic():
    H, g, A, lower, upper = _random_qp(3, 3, 4)
    problem = _parametric_problem(H, A, lower, upper)
    sparse, dense = compile_qp(problem, compiled=False), compile_qp(problem, compiled=False, dense=True)
    with pytest.raises(ValueError, match="dense layout"):
        DaqpQP(sparse)
    with pytest.raises(ValueError, match="DaqpQP"):
        dense.new_solver()
    assert isinstance(regular_qp(dense), DaqpQP) and isinstance(regular_qp(sparse), ParametricQP)
    softened = compile_qp(problem, compiled=False, soften_weight=10.0)
    assert isinstance(regular_qp(softened), ParametricQP)


def test_both_layouts_give_the_same_matrices():
    H, g, A, lower, upper = _random_qp(5, 5, 7)
    problem = _parametric_problem(H, A, lower, upper)
    sparse, dense = compile_qp(problem, compiled=False), compile_qp(problem, compiled=False, dense=True)
    one, other = sparse.matrices(g), dense.matrices(g)
    for name in ("H", "g", "A", "lba", "uba", "lbx", "ubx"):
        np.testing.assert_array_equal(getattr(one, name), getattr(other, name), err_msg=name)
    np.testing.assert_allclose(dense.matrices(g).A, A, atol=1e-15)


def test_the_generators_position_qp_matches_casadis_daqp_with_regions():
    """A few iterations of the paper-scene region walker; at each, CasADi's daqp (conic, the sparse
    layout) on the same parameters gives the same minimiser as the direct solve."""
    walker, reference = region_walker(PARAMETERS)
    assert isinstance(walker.position_qp, DaqpQP)
    oracle = ParametricQP(compile_qp(formulation.position_problem(PARAMETERS, True).qp, "daqp",
                                     compiled=False))
    compared = 0
    for _ in range(12):
        walker.step(reference)
        direct = walker.position_qp
        if not direct.found:
            continue
        expected = oracle.solve(direct.parameters.copy())
        assert expected.found
        np.testing.assert_allclose(direct.x, expected.x, atol=1e-6)
        assert direct.objective == pytest.approx(expected.objective, rel=1e-7, abs=1e-9)
        compared += 1
    assert compared > 0  # the comparison did run
