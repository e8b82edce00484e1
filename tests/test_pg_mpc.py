"""The CasADi QPs against an independent dense solve (quadprog) of the same matrices."""

from __future__ import annotations

import math

import numpy as np
import pytest
import quadprog

from visiwalk.maps.types import Pose2D
from visiwalk.pg import mpc
from visiwalk.pg.generator import PatternGenerator
from visiwalk.pg.parameters import WalkingParameters
from visiwalk.pg.reference import VelocityReference, linearized_heading, linearized_velocity_reference

PARAMETERS = WalkingParameters()


class CurvedReference:
    """An Eq. 6 reference with a non-zero heading gradient (couples x and y)."""

    mode = "nonholonomic"

    def __init__(self, horizon):
        self.horizon = horizon

    def orientation(self, predicted_xy, trunk_yaw):
        return linearized_heading(0.4, (0.3, -0.2), (0.0, 0.0), predicted_xy, trunk_yaw)

    def velocity(self, trunk_prediction) -> VelocityReference:
        return linearized_velocity_reference(0.4, (0.3, -0.2), 0.2, (0.0, 0.0), self.horizon)


def quadprog_solve(matrices: mpc.QPMatrices) -> np.ndarray:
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
    from visiwalk.pg.walk import ConstantReference

    walker.step(ConstantReference(0.2, 0.0, 0.0, PARAMETERS))
    matrices = walker.position_qp.matrices(walker.position_qp.parameters)
    n = PARAMETERS.horizon
    assert np.max(np.abs(matrices.H[:n, n + 2:2 * n + 2])) == 0.0


@pytest.mark.parametrize("solver", ["qpoases", "proxqp", "highs"])
def test_other_solvers_agree(solver, generator):
    qp, _ = mpc.build_position_qp(PARAMETERS, solver)
    qp.parameters[:] = generator.position_qp.parameters
    solution = qp.solve()
    assert solution.found, solution.status
    expected = quadprog_solve(qp.matrices(qp.parameters))
    assert scaled_error(solution.x, expected) <= 1e-4
    assert solution.build_time > 0 and solution.solve_time > 0


def test_unknown_solver_is_input_error():
    from visiwalk.maps.errors import InputError

    with pytest.raises(InputError):
        mpc.build_position_qp(PARAMETERS, "gurobi-nope")
