"""The Herdt QPs (pg.formulation, pg.qp) against an independent dense solve (quadprog) of their matrices."""

from __future__ import annotations

import math

import numpy as np
import pytest
import quadprog

from visiwalk.maps.types import Pose2D
from visiwalk.pg import codegen, formulation
from visiwalk.pg import qp as qp_module
from visiwalk.pg.generator import PatternGenerator
from visiwalk.pg.parameters import WalkingParameters
from visiwalk.pg.reference import VelocityReference, linearized_heading, linearized_velocity_reference

PARAMETERS = WalkingParameters()


def test_orientation_feet_yaw_rows_are_each_slot_against_the_foot_before_it():
    """Evaluated rows of the "feet_yaw" block: slot 0 − previous foot, slot 1 − slot 0."""
    import casadi as ca

    from visiwalk.pg.formulation import orientation_problem

    problem = orientation_problem(WalkingParameters())
    block = next(item for item in problem.qp.blocks if item.name == "feet_yaw")
    rows = ca.Function("rows", [problem.qp.variables, problem.qp.parameters], [block.rows])
    u = np.zeros(problem.variables.size)
    u[problem.variables.slices["foot_yaw"]] = [0.3, 0.7]
    p = np.zeros(problem.parameters.size)
    p[problem.parameters.slices["previous_yaw"]] = 0.1
    assert np.allclose(np.asarray(rows(u, p)).ravel(), [0.3 - 0.1, 0.7 - 0.3])
    rate = next(item for item in problem.qp.blocks if item.name == "yaw_rate")
    bounds = ca.Function("bounds", [problem.qp.parameters], [rate.lower, rate.upper])
    lower, upper = (np.asarray(value).ravel() for value in bounds(p))
    assert np.allclose(-lower, upper) and np.allclose(upper, WalkingParameters().trunk_yaw_rate_max)


class CurvedReference:
    """An Eq. 6 reference with a non-zero heading gradient (couples x and y)."""

    mode = "nonholonomic"

    def __init__(self, horizon):
        self.horizon = horizon

    def orientation(self, predicted_xy, trunk_yaw):
        return linearized_heading(0.4, (0.3, -0.2), (0.0, 0.0), predicted_xy, trunk_yaw)

    def velocity(self, trunk_prediction) -> VelocityReference:
        return linearized_velocity_reference(0.4, (0.3, -0.2), 0.2, (0.0, 0.0), self.horizon)


def quadprog_solve(matrices: qp_module.QPMatrices) -> np.ndarray:
    """Dense QP by Goldfarb-Idnani: rows lba <= A u <= uba as two one-sided sets."""
    upper = matrices.uba < 1e19
    lower = matrices.lba > -1e19
    constraint = np.vstack([-matrices.A[upper], matrices.A[lower]])
    bound = np.concatenate([-matrices.uba[upper], matrices.lba[lower]])
    hessian = (matrices.H + matrices.H.T) / 2
    solution, *_ = quadprog.solve_qp(hessian, -matrices.g, constraint.T, bound, 0)
    return solution


@pytest.fixture(scope="module")
def generator():
    walker = PatternGenerator(PARAMETERS, Pose2D(0.0, 0.0, 0.3), landmark=(3.0, 1.0),
                              fov_half_angle=math.radians(45.0))
    reference = CurvedReference(PARAMETERS.horizon)
    for _ in range(30):
        walker.step(reference)
    return walker


def scaled_error(x, expected):
    return np.max(np.abs(x - expected))


def test_position_qp_matches_quadprog(generator):
    qp = generator.position_qp
    matrices = qp.matrices(qp.parameters)
    solution = qp.solve()
    assert solution.found
    expected = quadprog_solve(matrices)
    assert scaled_error(solution.x, expected) <= 1e-6
    n = PARAMETERS.horizon
    # Eq. 6 couples the x and y blocks of the Hessian
    assert np.max(np.abs(matrices.H[:n, n + 2:2 * n + 2])) > 1e-3
    assert np.all(matrices.lba <= matrices.A @ solution.x + 1e-6)
    assert np.all(matrices.A @ solution.x <= matrices.uba + 1e-6)


def test_orientation_qp_matches_quadprog(generator):
    qp = generator.orientation_qp
    matrices = qp.matrices(qp.parameters)
    solution = qp.solve()
    assert solution.found
    assert scaled_error(solution.x, quadprog_solve(matrices)) <= 1e-6


def test_constant_reference_keeps_axes_decoupled():
    walker = PatternGenerator(PARAMETERS, Pose2D(0.0, 0.0, 0.0))
    from visiwalk.pg.reference import ConstantReference

    walker.step(ConstantReference(0.2, 0.0, 0.0, PARAMETERS))
    matrices = walker.position_qp.matrices(walker.position_qp.parameters)
    n = PARAMETERS.horizon
    assert np.max(np.abs(matrices.H[:n, n + 2:2 * n + 2])) == 0.0


@pytest.mark.parametrize("solver", sorted(set(qp_module.SOLVER_OPTIONS) - {qp_module.DEFAULT_SOLVER}))
def test_other_solvers_agree(solver, generator):
    qp = formulation.position_qp(PARAMETERS, solver)
    qp.parameters[:] = generator.position_qp.parameters
    solution = qp.solve()
    assert solution.found, solution.status
    expected = quadprog_solve(qp.matrices(qp.parameters))
    assert scaled_error(solution.x, expected) <= 1e-4
    assert solution.build_time > 0 and solution.solve_time > 0


def test_unknown_solver_is_input_error():
    from visiwalk.errors import InputError

    with pytest.raises(InputError):
        formulation.position_qp(PARAMETERS, "gurobi-nope")


def test_selectable_solvers_exclude_experimental_ones():
    assert {"daqp", "qpoases", "proxqp", "highs"} <= set(qp_module.SOLVER_OPTIONS)
    assert {"osqp", "qrqp"} <= set(qp_module.EXPERIMENTAL_SOLVER_OPTIONS)
    assert not set(qp_module.SOLVER_OPTIONS) & set(qp_module.EXPERIMENTAL_SOLVER_OPTIONS)


def test_highs_has_a_deterministic_limit():
    options = qp_module.SOLVER_OPTIONS["highs"]["highs"]
    assert "time_limit" not in options
    assert options["qp_iteration_limit"] > 0


def test_unknown_solver_message_names_the_choices():
    from visiwalk.errors import InputError

    with pytest.raises(InputError) as caught:
        formulation.position_qp(PARAMETERS, "gurobi-nope")
    message = str(caught.value)
    assert "daqp" in message and "experimental" in message and "osqp" in message


def test_qpoases_prints_nothing_on_stdout(capfd, generator):
    print("before")
    # a fresh build, not the cached one: the banner prints on construction
    qp = qp_module.ParametricQP(qp_module.compile_qp(formulation.position_problem(PARAMETERS).qp, "qpoases"))
    qp.parameters[:] = generator.position_qp.parameters
    solution = qp.solve()
    assert solution.found, solution.status
    print("after")
    assert capfd.readouterr().out == "before\nafter\n"


def test_experimental_solver_is_accepted_with_a_warning(caplog):
    with caplog.at_level("WARNING", logger="visiwalk.pg.qp"):
        qp = qp_module.compile_qp(formulation.position_problem(PARAMETERS).qp, "qrqp")
    assert qp.solver_name == "qrqp"
    assert any("experimental" in record.getMessage() for record in caplog.records)


def test_cache_directory_honours_the_environment(monkeypatch, tmp_path):
    from pathlib import Path

    monkeypatch.setenv("VISIWALK_CACHE_DIR", str(tmp_path / "cache"))
    assert codegen.cache_directory() == tmp_path / "cache"
    monkeypatch.delenv("VISIWALK_CACHE_DIR")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert codegen.cache_directory().parent == tmp_path / "xdg" / "visiwalk"
    assert Path.home() not in codegen.cache_directory().parents


def test_tests_do_not_compile_into_the_home_cache():
    import os
    from pathlib import Path

    configured = Path(os.environ["VISIWALK_CACHE_DIR"])
    assert codegen.cache_directory() == configured
    assert Path.home() / ".cache" not in configured.parents
