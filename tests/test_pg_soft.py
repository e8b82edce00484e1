"""The softened re-solve with daqp soft rows (pg/soft.py) against independent oracles.

Oracles: quadprog on the explicit slack formulation (slacks as decision variables,
hard rows as plain constraints) for random small QPs, and, on the pattern
generator's position QP, the exact minimiser of the penalised problem from its
optimality condition (a linear system on the violated rows, checked for
consistency), plus the slack QP of :func:`visiwalk.pg.qp.compile_qp` solved by
CasADi (the formulation the soft rows replace).
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pg_scenes import quadprog_minimiser, region_walker
from scipy.optimize import linprog

from visiwalk.pg import daqp_qp, formulation, soft
from visiwalk.pg.parameters import WalkingParameters
from visiwalk.pg.qp import INFINITY, ConstraintBlock, ParametricQP, SymbolicQP, compile_qp
from visiwalk.pg.soft import DaqpSoftenedQP, hard_row_violation

PARAMETERS = WalkingParameters()


def _problem(H, g, A, lower, upper) -> SymbolicQP:
    """A fixed QP as a SymbolicQP (one dummy parameter)."""
    u = ca.SX.sym("u", len(g))
    p = ca.SX.sym("p", 1)
    objective = 0.5 * ca.mtimes([u.T, ca.DM(H), u]) + ca.dot(ca.DM(g), u) + 0.0 * p
    block = ConstraintBlock("rows", ca.mtimes(ca.DM(A), u), ca.DM(lower), ca.DM(upper))
    return SymbolicQP("random", u, p, objective, (block,))


def _slack_oracle(H, g, A, lower, upper, soft_mask, weight):
    """quadprog on ``min ½uᵀHu + gᵀu + w/2‖ξ‖²``, ``l ≤ a_i u − ξ_i ≤ r`` (soft), ``l ≤ a_i u ≤ r`` (hard).

    Returns ``(u, ξ)`` or None when quadprog finds the constraints inconsistent.
    """
    n, m = len(g), len(lower)
    soft_rows = np.flatnonzero(soft_mask)
    k = len(soft_rows)
    G = np.zeros((n + k, n + k))
    G[:n, :n] = H
    G[n:, n:] = weight * np.eye(k)
    rows = np.zeros((m, n + k))  # a_i u − ξ_i
    rows[:, :n] = A
    rows[soft_rows, n + np.arange(k)] = -1.0
    try:
        z = quadprog_minimiser(G, np.concatenate([g, np.zeros(k)]), rows, lower, upper)
    except ValueError:  # "constraints are inconsistent, no solution"
        return None
    slack = np.zeros(m)
    slack[soft_rows] = z[n:]
    return z[:n], slack


def _hard_rows_feasible(A, lower, upper, hard) -> bool:
    """Whether ``l ≤ A u ≤ r`` on the hard rows has a point (scipy's LP, margin 1e-9)."""
    if not hard.any():
        return True
    finite_upper, finite_lower = hard & (upper < INFINITY), hard & (lower > -INFINITY)
    A_ub = np.vstack([A[finite_upper], -A[finite_lower]])
    b_ub = np.concatenate([upper[finite_upper], -lower[finite_lower]])
    if len(b_ub) == 0:
        return True
    result = linprog(np.zeros(A.shape[1]), A_ub=A_ub, b_ub=b_ub + 1e-9, bounds=[(None, None)] * A.shape[1],
                     method="highs")
    return result.status == 0


@st.composite
def random_qps(draw):
    """A small strictly convex QP with random (often conflicting) rows, a random soft subset and weight."""
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    n, m = draw(st.integers(1, 5)), draw(st.integers(1, 8))
    Q = rng.normal(size=(n, n))
    H = Q @ Q.T + 0.5 * np.eye(n)
    g = rng.normal(size=n) * 3.0
    A = rng.normal(size=(m, n))
    centre = rng.normal(size=m) * 2.0
    half = np.abs(rng.normal(size=m)) * 0.5
    lower, upper = centre - half, centre + half
    one_sided = rng.random(m)
    lower[one_sided < 0.25] = -INFINITY
    upper[(one_sided >= 0.25) & (one_sided < 0.5)] = INFINITY
    soft_mask = rng.random(m) < draw(st.sampled_from([0.3, 0.7, 1.0]))
    weight = float(10.0 ** draw(st.integers(0, 4)))
    return H, g, A, lower, upper, soft_mask, weight


@given(random_qps())
def test_soft_rows_give_the_slack_formulations_minimiser(qp):
    """Same minimiser and slacks as quadprog on the explicit slack QP; hard rows kept; an
    infeasible set of hard rows is reported as a failure, never as a solution."""
    H, g, A, lower, upper, soft_mask, weight = qp
    solver = DaqpSoftenedQP(compile_qp(_problem(H, g, A, lower, upper), compiled=False, dense=True),
                            tuple(np.flatnonzero(soft_mask)), weight)
    found = solver.run()
    oracle = _slack_oracle(H, g, A, lower, upper, soft_mask, weight)
    if not _hard_rows_feasible(A, lower, upper, ~soft_mask):
        assert not found and "infeasible" in solver.status
        assert np.all(solver.x == 0.0)
        return
    assert oracle is not None
    assert found, solver.status
    u, slack = oracle
    scale = 1.0 + np.max(np.abs(u))
    np.testing.assert_allclose(solver.x, u, atol=1e-6 * scale)
    np.testing.assert_allclose(solver.slack, slack, atol=1e-6 * scale)
    assert hard_row_violation(A @ solver.x, lower, upper, ~soft_mask) <= soft.HARD_ROW_TOLERANCE
    assert np.max(np.abs(solver.slack[~soft_mask]), initial=0.0) <= soft.HARD_ROW_TOLERANCE


def test_a_single_global_soft_weight_is_a_different_problem():
    """Why the weight is set per row: daqp's ``rho_soft`` setting alone (the same 1/w for all rows)
    does not give the slack QP's minimiser on rows of different norms; the per-row weights do."""
    H = np.eye(2)
    g = np.zeros(2)
    A = np.array([[1.0, 0.0], [0.0, 10.0]])
    lower, upper = np.array([1.0, 1.0]), np.array([INFINITY, INFINITY])  # u₁ ≥ 1, 10 u₂ ≥ 1
    weight = 1.0
    problem = compile_qp(_problem(H, g, A, lower, upper), compiled=False, dense=True)
    per_row = DaqpSoftenedQP(problem, None, weight)
    assert per_row.run()
    u, _ = _slack_oracle(H, g, A, lower, upper, np.ones(2, dtype=bool), weight)
    np.testing.assert_allclose(per_row.x, u, atol=1e-9)  # u₁ = w/(1+w), u₂ = 10w/(1+100w)
    np.testing.assert_allclose(u, [0.5, 10.0 / 101.0], atol=1e-9)
    import daqp  # the global setting instead: a row-dependent weight

    model = daqp.Model()
    model.settings = {"rho_soft": 1.0 / weight}
    model.setup(H, g, A, np.full(2, 1e30), lower, np.full(2, soft.DAQP_SOFT, dtype=np.intc))
    x, _, flag, _ = model.solve()
    assert flag > 0 and np.max(np.abs(x - u)) > 1e-2


def _exact_penalised_minimiser(H, g, A, lower, upper, weight, start):
    """The minimiser of ``½uᵀHu + gᵀu + w/2 Σ dist(a_i u, [l_i, r_i])²`` (every row softened).

    The penalised function is convex and continuously differentiable; at its
    minimiser ``(H + w A_Vᵀ A_V) u = −g + w A_Vᵀ b_V`` with ``V`` the violated
    rows and ``b_V`` the bound each violates. Starting from the violated set of
    ``start``, solve that system and repeat until the set is consistent.
    """
    u = start
    for _ in range(20):
        rows = A @ u
        above, below = rows > upper, rows < lower
        M = H + weight * (A[above].T @ A[above] + A[below].T @ A[below])
        rhs = -g + weight * (A[above].T @ upper[above] + A[below].T @ lower[below])
        new = np.linalg.solve(M, rhs)
        new += np.linalg.solve(M, rhs - M @ new)  # one step of iterative refinement
        rows = A @ new
        if np.array_equal(rows > upper, above) and np.array_equal(rows < lower, below):
            return new
        u = new
    raise AssertionError("the violated set did not settle")


def _pushed_walker():
    """A generator on the paper's scene (obstacle regions), pushed 1 m: its position QP is infeasible."""
    walker, reference = region_walker(PARAMETERS)
    walker.displace(1.0, 0.0)
    walker.step(reference)
    assert walker.log.record().position.softened
    return walker


def test_position_qp_soft_rows_match_the_exact_minimiser_and_the_slack_qp():
    """On the generator's own infeasible position QP (every row softened, w = 10⁹): the soft-row
    solution is the penalised problem's exact minimiser, and the slack QP (CasADi daqp) agrees."""
    walker = _pushed_walker()
    every_row = walker._softened["position", True]
    assert isinstance(every_row, DaqpSoftenedQP)
    parameters = every_row.parameters.copy()
    data = walker.position_qp.matrices(parameters)
    weight = PARAMETERS.softening_weight * PARAMETERS.objective_scale
    assert every_row.weight == weight
    exact = _exact_penalised_minimiser(data.H, data.g, data.A, data.lba, data.uba, weight, every_row.x.copy())
    scale = np.max(np.abs(exact))
    assert np.max(np.abs(every_row.x - exact)) <= 1e-6 * scale
    slack_qp = formulation.softened_position_qp(PARAMETERS, "daqp", True, True, regions=True, native=False)
    assert isinstance(slack_qp, ParametricQP) and slack_qp.size > slack_qp.variable_count
    slack_qp.parameters[:] = parameters
    assert slack_qp.run()
    assert np.max(np.abs(slack_qp.x - exact)) <= 1e-4 * scale
    rows = data.A @ exact
    violated = np.maximum(rows - data.uba, data.lba - rows)
    assert violated.max() > 0.05  # the oracle can fail: the state does violate rows, by centimetres
    np.testing.assert_allclose(every_row.slack, rows - np.clip(rows, data.lba, data.uba), atol=1e-6)


def test_other_plugins_keep_the_slack_formulation():
    qp = formulation.softened_position_qp(PARAMETERS, "qpoases", False, True)
    assert isinstance(qp, ParametricQP) and qp.softened and qp.size > qp.variable_count
    with pytest.raises(ValueError):
        formulation.softened_position_qp(PARAMETERS, "daqp", False, False)
    with pytest.raises(ValueError):
        DaqpSoftenedQP(formulation.compiled_position_qp(PARAMETERS, "daqp", False), None, 0.0)


class _FakeModel:
    """A daqp.Model stand-in returning a fixed answer (to test what the wrapper accepts)."""

    answer: tuple = ()

    def setup(self, *args):
        self.rows = len(args[3])
        return 0, 0.0

    def update(self, *data):
        return 0

    def soft_weights(self, **weights):
        pass

    def solve(self):
        return type(self).answer


def _infeasible_hard_rows_qp(stage_rows):
    """``u ≥ 1`` and ``u ≤ −1`` (rows 0, 1) and a third row ``u ≤ 5``; ``stage_rows`` softened."""
    problem = _problem(np.eye(1), np.zeros(1), np.array([[1.0], [1.0], [1.0]]),
                       np.array([1.0, -INFINITY, -INFINITY]), np.array([INFINITY, -1.0, 5.0]))
    return DaqpSoftenedQP(compile_qp(problem, compiled=False, dense=True), stage_rows, 1e4)


def test_infeasible_hard_rows_are_a_reported_failure():
    qp = _infeasible_hard_rows_qp((2,))
    assert not qp.run() and qp.status == "daqp exit flag -1 (infeasible)" and qp.exitflag == -1
    assert np.all(qp.x == 0.0) and not qp.found
    softened = _infeasible_hard_rows_qp((0, 2))  # soften one of the conflicting rows: a solution
    assert softened.run() and softened.found
    np.testing.assert_allclose(softened.x, [-1.0], atol=1e-9)
    np.testing.assert_allclose(softened.slack, [-2.0, 0.0, 0.0], atol=1e-9)


@pytest.mark.parametrize(("answer", "status"), [
    ((np.array([0.0]), 0.0, 1, {"iterations": 1}), "hard rows violated by 1"),  # a "solution" breaking u ≥ 1
    ((np.array([np.nan]), 0.0, 2, {"iterations": 1}), "non-finite solution"),
])
def test_a_daqp_success_that_breaks_its_promise_is_a_failure(monkeypatch, answer, status):
    """The hard rows are re-checked: daqp reporting success is not enough."""
    monkeypatch.setattr(daqp_qp.daqp, "Model", _FakeModel)
    monkeypatch.setattr(_FakeModel, "answer", answer)
    qp = _infeasible_hard_rows_qp((1, 2))  # row 0 (u ≥ 1) hard
    assert not qp.run() and status in qp.status and not qp.found
    assert np.all(qp.x == 0.0)
    accepted = (np.array([1.0]), 0.0, 2, {"iterations": 1})  # keeps u ≥ 1: accepted
    monkeypatch.setattr(_FakeModel, "answer", accepted)
    assert qp.run() and qp.found and qp.x[0] == 1.0


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 10_000))
def test_a_reused_workspace_gives_each_qps_own_minimiser(seed):
    """One DaqpSoftenedQP through a sequence of shifted QPs (each solve warm-started from the
    previous working set, cold after a failure) gives what a new one gives for each QP."""
    rng = np.random.default_rng(seed)
    n, m = 4, 8
    factor = rng.normal(size=(n, n))
    H = factor @ factor.T + 0.1 * np.eye(n)
    A = rng.normal(size=(m, n))
    lower = rng.normal(size=m) - 0.5
    upper = lower + rng.uniform(0.0, 1.0, m)
    u = ca.SX.sym("u", n)
    p = ca.SX.sym("p", n + m)
    objective = 0.5 * ca.mtimes([u.T, ca.DM(H), u]) + ca.dot(p[:n], u)
    block = ConstraintBlock("rows", ca.mtimes(ca.DM(A), u), ca.DM(lower) + p[n:], ca.DM(upper) + p[n:])
    problem = compile_qp(SymbolicQP("shifted", u, p, objective, (block,)), compiled=False, dense=True)
    soft_rows = tuple(int(row) for row in np.flatnonzero(rng.random(m) < 0.5))
    reused = DaqpSoftenedQP(problem, soft_rows, 1e4)
    for _ in range(12):
        values = np.concatenate([rng.normal(size=n), rng.normal(scale=0.3, size=m)])
        reused.parameters[:] = values
        fresh = DaqpSoftenedQP(problem, soft_rows, 1e4)
        fresh.parameters[:] = values
        assert reused.run() == fresh.run()
        # both are daqp's minimiser to its tolerances (1e-6 on the rows), scaled by the
        # penalised problem's conditioning (slack weight 1e4)
        np.testing.assert_allclose(reused.x, fresh.x, rtol=1e-6, atol=1e-6)


def test_the_softened_qp_needs_daqps_dense_layout():
    H, g, A = np.eye(1), np.zeros(1), np.ones((1, 1))
    with pytest.raises(ValueError, match="layout"):
        DaqpSoftenedQP(compile_qp(_problem(H, g, A, np.zeros(1), np.ones(1)), compiled=False), None, 1e4)
