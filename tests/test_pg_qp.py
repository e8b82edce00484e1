"""pg/qp: the generic parametric QP on a two-variable problem solved by hand.

The problem (Lagrange by hand): ``min ½(a − p₀)² + (b − p₁)²`` subject to the
blocks "box" (``−1 ≤ a − b + ½ ≤ 1``, ``−1 ≤ b ≤ 1``), "sum" (``a + b + 1 ≤ p₂``)
and "pos" (``−5 ≤ a ≤ 5``). For ``p = (2, 1, 2)`` only "sum" binds:
``a + b = 1``, ``a = 2 − λ``, ``b = 1 − λ/2``, so ``λ = 4/3``, ``(a, b) = (2/3, 1/3)``
and the objective without its constant term (``½a² − 2a + b² − 2b``) is ``−5/3``.
For ``p₂ = −10`` no point meets "sum" and "box" together (infeasible).
"""

from __future__ import annotations

import dataclasses

import casadi as ca
import numpy as np
import pytest

from visiwalk.pg import qp as qp_module
from visiwalk.pg.qp import INFINITY, BlockLayout, ConstraintBlock, ParametricQP, SymbolicQP, compile_qp

FEASIBLE = np.array([2.0, 1.0, 2.0])
INFEASIBLE = np.array([2.0, 1.0, -10.0])
UNCONSTRAINED = np.array([0.5, 0.2, 100.0])  # the unconstrained minimum (0.5, 0.2) meets every row


def tiny_problem(shift: float = 0.0) -> SymbolicQP:
    """The module docstring's QP (``shift`` moves the target of ``a``: same sparsity)."""
    u, p = ca.SX.sym("u", 2), ca.SX.sym("p", 3)
    a, b = u[0], u[1]
    objective = 0.5 * (a - p[0] - shift) ** 2 + (b - p[1]) ** 2
    blocks = (ConstraintBlock("box", ca.vertcat(a - b + 0.5, b), ca.DM([-1.0, -1.0]), ca.DM([1.0, 1.0])),
              ConstraintBlock("sum", a + b + 1.0, ca.DM(-INFINITY), p[2]),
              ConstraintBlock("pos", a, ca.DM(-5.0), ca.DM(5.0)))
    return SymbolicQP("tiny", u, p, objective, blocks)


@pytest.fixture(scope="module")
def compiled():
    return compile_qp(tiny_problem(), "daqp", compiled=False)


def test_block_layout_slices_follow_the_blocks_in_order():
    layout = BlockLayout([("a", 2), ("b", 3), ("c", 1)])
    assert layout.size == 6
    assert layout.slices == {"a": slice(0, 2), "b": slice(2, 5), "c": slice(5, 6)}
    vector = np.arange(6.0)
    views = layout.views(vector)
    assert views["b"].tolist() == [2.0, 3.0, 4.0]
    views["c"][:] = -1.0  # views, not copies
    assert vector[5] == -1.0
    symbol, blocks = layout.symbols("q")
    assert symbol.numel() == 6 and blocks["b"].numel() == 3


def test_row_ranges_are_the_blocks_rows_in_stacking_order():
    problem = tiny_problem()
    assert problem.row_range("box") == range(0, 2)
    assert problem.row_range("sum") == range(2, 3)
    assert problem.row_range("pos") == range(3, 4)
    with pytest.raises(KeyError):
        problem.row_range("fov")


def test_the_numeric_data_are_the_hand_derived_matrices(compiled):
    matrices = compiled.matrices(FEASIBLE)
    np.testing.assert_array_equal(matrices.H, [[1.0, 0.0], [0.0, 2.0]])
    np.testing.assert_array_equal(matrices.g, [-2.0, -2.0])
    np.testing.assert_array_equal(matrices.A, [[1.0, -1.0], [0.0, 1.0], [1.0, 1.0], [1.0, 0.0]])
    # the rows' constant parts (0.5 and 1) moved into the bounds
    np.testing.assert_array_equal(matrices.lba, [-1.5, -1.0, -INFINITY - 1.0, -5.0])
    np.testing.assert_array_equal(matrices.uba, [0.5, 1.0, 2.0 - 1.0, 5.0])
    np.testing.assert_array_equal(matrices.lbx, [-INFINITY, -INFINITY])
    np.testing.assert_array_equal(matrices.ubx, [INFINITY, INFINITY])
    assert (compiled.size, compiled.variable_count, compiled.rows, compiled.parameter_count) == (2, 2, 4, 3)


@pytest.mark.parametrize("solver", sorted(qp_module.SOLVER_OPTIONS))
def test_every_solver_finds_the_hand_solution_and_its_objective(solver):
    qp = ParametricQP(compile_qp(tiny_problem(), solver, compiled=False))
    solution = qp.solve(FEASIBLE)
    assert solution.found and solution.status == qp_module.SUCCESS_STATUS
    # proxqp stops at its tolerance: 4e-5 off here (daqp's exactness is pinned below)
    np.testing.assert_allclose(solution.x, [2.0 / 3.0, 1.0 / 3.0], atol=1e-3)
    assert solution.objective == pytest.approx(-5.0 / 3.0, abs=1e-3)
    assert not solution.softened


def test_a_solution_is_a_copy_and_the_parameters_stay_written(compiled):
    qp = ParametricQP(compiled)
    first = qp.solve(FEASIBLE)
    np.testing.assert_array_equal(qp.parameters, FEASIBLE)
    second = qp.solve(UNCONSTRAINED)
    np.testing.assert_allclose(first.x, [2.0 / 3.0, 1.0 / 3.0], atol=1e-9)
    np.testing.assert_allclose(second.x, [0.5, 0.2], atol=1e-9)
    assert second.objective == pytest.approx(-0.5 * 0.25 - 0.04, abs=1e-12)
    # None: solve for the parameters already in the buffer
    qp.parameters[:] = FEASIBLE
    np.testing.assert_allclose(qp.solve().x, [2.0 / 3.0, 1.0 / 3.0], atol=1e-9)


def test_an_infeasible_solve_is_reported_with_zeros_and_recovers(compiled):
    qp = ParametricQP(compiled)
    assert qp.solve(FEASIBLE).found
    failed = qp.solve(INFEASIBLE)
    assert not failed.found and not qp.found
    assert failed.status != qp_module.SUCCESS_STATUS and "SOLVER_RET" in failed.status
    np.testing.assert_array_equal(failed.x, [0.0, 0.0])
    np.testing.assert_array_equal(qp.x, [0.0, 0.0])
    assert np.isnan(failed.objective)
    again = qp.solve(FEASIBLE)
    assert again.found and again.status == qp_module.SUCCESS_STATUS
    np.testing.assert_allclose(again.x, [2.0 / 3.0, 1.0 / 3.0], atol=1e-9)


@pytest.mark.parametrize("bad", [np.inf, -np.inf, np.nan])
def test_a_non_finite_solution_is_a_failure(compiled, bad):
    qp = ParametricQP(compiled)
    solve = qp._solver_eval

    def corrupted():
        solve()
        qp._solution[0][1] = bad

    qp._solver_eval = corrupted
    assert not qp.run()
    assert qp.status == "non-finite solution" and not qp.found
    np.testing.assert_array_equal(qp.x, [0.0, 0.0])


def test_build_and_solve_times_are_read_around_the_solver_call(compiled, monkeypatch):
    """A fake clock: start 1, after the data evaluation 3, after the solver 7 (s)."""
    qp = ParametricQP(compiled)
    qp.parameters[:] = FEASIBLE
    for parameters, found in ((FEASIBLE, True), (INFEASIBLE, False)):
        ticks = iter([1.0, 3.0, 7.0])
        monkeypatch.setattr(qp_module.time, "perf_counter", lambda ticks=ticks: next(ticks))
        solution = qp.solve(parameters)
        monkeypatch.undo()
        assert solution.found is found
        assert (solution.build_time, solution.solve_time) == (2.0, 4.0)
        assert (qp.build_time, qp.solve_time) == (2.0, 4.0)


def test_the_warm_start_is_the_solution_only_for_plugins_that_read_it():
    """qrqp (experimental) reads x0 and the multipliers: they are copied after a success and
    forgotten after a failure or a reset; daqp ignores them (WARM_START_IGNORED): never copied."""
    reader = ParametricQP(compile_qp(tiny_problem(), "qrqp", compiled=False))
    assert reader.solve(FEASIBLE).found
    warm_x, warm_bound_duals, warm_duals = reader._warm
    np.testing.assert_allclose(warm_x, [2.0 / 3.0, 1.0 / 3.0], atol=1e-9)
    np.testing.assert_allclose(warm_duals, [0.0, 0.0, 4.0 / 3.0, 0.0], atol=1e-9)  # lambda of "sum"
    np.testing.assert_allclose(warm_bound_duals, [0.0, 0.0], atol=1e-12)
    assert not reader.solve(INFEASIBLE).found
    assert all(not np.any(array) for array in reader._warm)
    assert reader.solve(FEASIBLE).found and np.any(reader._warm[2])
    reader.reset_warm_start()
    assert all(not np.any(array) for array in reader._warm)
    ignoring = ParametricQP(compile_qp(tiny_problem(), "daqp", compiled=False))
    assert ignoring.solve(FEASIBLE).found
    assert all(not np.any(array) for array in ignoring._warm)


def test_caller_options_are_merged_over_a_copy_of_the_defaults():
    defaults = {name: dict(options) for name, options in qp_module.SOLVER_OPTIONS.items()}
    compiled = compile_qp(tiny_problem(), "qpoases", {"printLevel": "low"}, compiled=False)
    assert compiled.plugin_options == {**defaults["qpoases"], "printLevel": "low", "error_on_fail": True}
    other = compile_qp(tiny_problem(), "daqp", compiled=False)
    assert other.plugin_options == {"error_on_fail": True}
    assert qp_module.SOLVER_OPTIONS == defaults  # the module's defaults are not modified


class FakeCompilation:
    """Stands for a background compile: ``poll`` gives None ``pending`` times, then ``function``."""

    def __init__(self, function, pending: int):
        self.function, self.pending, self.polls = function, pending, 0

    def poll(self):
        self.polls += 1
        return None if self.polls <= self.pending else self.function


@pytest.mark.parametrize("pending", [0, 1])
def test_a_user_switches_to_the_finished_compile(compiled, pending):
    """The 'compiled' function here is the data of the QP whose target of ``a`` is 1 lower (same
    sparsity): once the compilation gives it, solves use it (still unconstrained: a = 0.5 − 1)."""
    shifted = compile_qp(tiny_problem(shift=-1.0), "daqp", compiled=False).data
    probe = dataclasses.replace(compiled, compilation=FakeCompilation(shifted, pending))
    assert (probe.current_data() is compiled.data) is (pending == 1)
    # pending 1: the user starts on the interpreter and switches at its first solve
    compilation = FakeCompilation(shifted, pending)
    qp = ParametricQP(dataclasses.replace(compiled, compilation=compilation))
    assert compilation.polls == 1
    solution = qp.solve(UNCONSTRAINED)
    np.testing.assert_allclose(solution.x, [-0.5, 0.2], atol=1e-9)
    assert compilation.polls == 1 + pending  # polled again only while it was not ready
    qp.solve(UNCONSTRAINED)
    assert compilation.polls == 1 + pending  # and never after the switch
    assert dataclasses.replace(compiled, compilation=FakeCompilation(shifted, 0)).current_data() is shifted
    assert dataclasses.replace(compiled, compilation=None).current_data() is compiled.data


def test_failure_status_without_a_solver_run_is_the_errors_last_line():
    class NoStats:
        def stats(self):
            raise AssertionError("stats must not be read when the solver did not run")

    error = RuntimeError("Error in Function::call\n  evaluation failed\nfinal reason")
    assert qp_module._failure_status(NoStats(), error) == "final reason"
    assert qp_module._failure_status(NoStats(), RuntimeError("")) == "RuntimeError"

    class Stats:
        def __init__(self, stats):
            self._stats = stats

        def stats(self):
            return self._stats

    solver_error = RuntimeError("conic: process failed\nlast")
    assert qp_module._failure_status(Stats({"return_status": "INFEASIBLE", "success": False,
                                            "unified_return_status": "SOLVER_RET_INFEASIBLE"}),
                                     solver_error) == "INFEASIBLE (SOLVER_RET_INFEASIBLE)"
    assert qp_module._failure_status(Stats({"return_status": 7, "success": False}), solver_error) == "7"
    assert qp_module._failure_status(Stats({"return_status": "odd", "success": True}), solver_error) == "last"
