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


# ---------------------------------------------------------------------------
# The QPs' matrices against an independent numpy model of the Herdt problems
# (tests/herdt_model.py: step-by-step LIPM, formulas written out, shapely polygon).
# ---------------------------------------------------------------------------


def _random_decisions(rng, variables, count, around=(0.0, 0.0)):
    size = variables.size
    draws = []
    for _ in range(count):
        u = rng.normal(0.0, 1.0, size)
        views = {name: u[part] for name, part in variables.slices.items()}
        for axis, name in enumerate(("foot_x", "foot_y")):
            if name in views:
                views[name][:] = around[axis] + rng.uniform(-0.5, 0.5, 2)
        draws.append(u)
    return draws


def _herdt_case(which):
    """(problem, independent model, parameter layout, decision layout) of the position or orientation QP."""
    import herdt_model

    n = PARAMETERS.horizon
    if which == "position":
        return (formulation.position_problem(PARAMETERS), herdt_model.position_model,
                formulation.position_layout(n), formulation.position_variables(n))
    return (formulation.orientation_problem(PARAMETERS), herdt_model.orientation_model,
            formulation.orientation_layout(n), formulation.orientation_variables(n))


def _assert_bounds_match_model(problem, matrices, base_rows):
    """The rows' constant parts (at u = 0) are moved into the bounds: lba <= A u <= uba."""
    for name, (constant, lower, upper) in base_rows.items():
        index = list(problem.qp.row_range(name))
        assert len(index) == len(constant), name
        for bound, wanted in ((matrices.lba[index], lower), (matrices.uba[index], upper)):
            finite = np.abs(wanted) < 1e19
            np.testing.assert_allclose(bound[finite], (wanted - constant)[finite], rtol=1e-9, atol=1e-9,
                                       err_msg=name)
            assert np.all(bound[~finite] * np.sign(wanted[~finite]) >= 1e19), name  # same infinite side


def _assert_matches_model(model, layout, variables, problem, matrices, p, u, base, base_rows):
    """At decision ``u``: the QP objective and rows equal the model's, less their values at u = 0."""
    objective, rows = model(PARAMETERS, layout, variables, p, u)
    quadratic = 0.5 * u @ matrices.H @ u + matrices.g @ u
    assert quadratic == pytest.approx(objective - base, rel=1e-9, abs=1e-9)
    for name, (values, _, _) in rows.items():
        index = list(problem.qp.row_range(name))
        np.testing.assert_allclose(matrices.A[index] @ u, values - base_rows[name][0], rtol=1e-9,
                                   atol=1e-9, err_msg=name)


@pytest.mark.parametrize("which", ["position", "orientation"])
def test_qp_objective_and_rows_match_the_independent_model(generator, which):
    problem, model, layout, variables = _herdt_case(which)
    qp = generator.position_qp if which == "position" else generator.orientation_qp
    p = np.array(qp.parameters, dtype=float)
    matrices = qp.matrices(p)
    rng = np.random.default_rng(31)
    zero = np.zeros(variables.size)
    base, base_rows = model(PARAMETERS, layout, variables, p, zero)
    _assert_bounds_match_model(problem, matrices, base_rows)
    support = generator.known[max(generator.known)][:2]
    for u in _random_decisions(rng, variables, 6, around=support):
        _assert_matches_model(model, layout, variables, problem, matrices, p, u, base, base_rows)


def test_reachability_rows_hold_exactly_where_the_slot_is_in_the_reachable_polygon(generator):
    import herdt_model

    n = PARAMETERS.horizon
    qp = generator.position_qp
    layout, variables = formulation.position_layout(n), formulation.position_variables(n)
    p = np.array(qp.parameters, dtype=float)
    matrices = qp.matrices(p)
    index = list(formulation.position_problem(PARAMETERS).qp.row_range("reachability"))
    assert len(index) == 10
    views = layout.views(p)
    rng = np.random.default_rng(5)
    seen = {True: 0, False: 0}
    for u in _random_decisions(rng, variables, 400, around=views["previous_xy"]):
        values = matrices.A[index] @ u
        verdicts = herdt_model.reachable_slots(layout, variables, p, u)
        for slot, (enabled, inside) in enumerate(verdicts):
            rows = slice(5 * slot, 5 * slot + 5)
            holds = bool(np.all(values[rows] <= matrices.uba[index][rows] + 1e-12))
            if not enabled:
                assert holds
                continue
            if abs(np.max(values[rows] - matrices.uba[index][rows])) < 1e-9:
                continue  # on the polygon's border
            assert holds == inside, (slot, u)
            seen[inside] += 1
    assert min(seen.values()) > 20, seen


@pytest.mark.parametrize("which", ["position", "orientation"])
@pytest.mark.parametrize("seed", [3, 8])
def test_qp_objective_and_rows_match_the_model_for_any_parameter_vector(which, seed):
    """The same comparison on random parameter vectors: every block (slot weights and nominals
    of both slots, both linearisation couplings, per-sample CoP weights, asymmetric x/y) takes
    values a generator's state may leave at zero or equal."""
    problem, model, layout, variables = _herdt_case(which)
    qp = (formulation.position_qp if which == "position" else formulation.orientation_qp)(PARAMETERS)
    rng = np.random.default_rng(seed)
    p = rng.normal(0.0, 1.0, layout.size)
    views = layout.views(p)
    for name in ("slot_weight", "cop_weight", "half_length", "half_width"):
        if name in views:
            views[name][:] = rng.uniform(0.2, 2.0, views[name].shape)
    matrices = qp.matrices(p)
    zero = np.zeros(variables.size)
    base, base_rows = model(PARAMETERS, layout, variables, p, zero)
    _assert_bounds_match_model(problem, matrices, base_rows)
    for u in _random_decisions(rng, variables, 4):
        _assert_matches_model(model, layout, variables, problem, matrices, p, u, base, base_rows)


def test_reachability_rows_of_an_asymmetric_polygon_against_shapely():
    """A reachable polygon that reaches further forward than back (the default one is symmetric in
    x, which hides a mirror of the wrong axis): for random previous yaws, both mirrors and both
    slots, the rows hold exactly where the slot lies in the polygon (shapely, right foot as given,
    left foot mirrored in y), in the frame of the foot before it."""
    from shapely.geometry import Point, Polygon

    xs, ys = (-0.1, -0.05, 0.1, 0.3, 0.35), (-0.2, -0.3, -0.4, -0.3, -0.2)
    parameters = WalkingParameters(reachability_x=xs, reachability_y=ys)
    polygon = Polygon(list(zip(xs, ys, strict=True)))
    n = parameters.horizon
    qp = formulation.position_qp(parameters, compiled=False)
    layout, variables = formulation.position_layout(n), formulation.position_variables(n)
    index = list(formulation.position_problem(parameters).qp.row_range("reachability"))
    rng = np.random.default_rng(12)
    seen = {(slot, inside): 0 for slot in range(2) for inside in (True, False)}
    for _ in range(25):
        p = np.zeros(layout.size)
        views = layout.views(p)
        views["previous_xy"][:] = rng.uniform(-1.0, 1.0, 2)
        yaws = rng.uniform(-math.pi, math.pi, 2)
        views["kin_cos"][:], views["kin_sin"][:] = np.cos(yaws), np.sin(yaws)
        views["kin_mirror"][:] = rng.choice([-1.0, 1.0], 2)
        views["kin_enable"][:] = 1.0
        matrices = qp.matrices(p)
        rows, bound = matrices.A[index], matrices.uba[index]
        for _ in range(20):
            u = np.zeros(variables.size)
            x = variables.views(u)
            x["foot_x"][:] = views["previous_xy"][0] + rng.uniform(-0.6, 0.6, 2)
            x["foot_y"][:] = views["previous_xy"][1] + rng.uniform(-0.6, 0.6, 2)
            previous = (views["previous_xy"], np.array([x["foot_x"][0], x["foot_y"][0]]))
            values = rows @ u
            for slot in range(2):
                delta = np.array([x["foot_x"][slot], x["foot_y"][slot]]) - previous[slot]
                c, s = math.cos(yaws[slot]), math.sin(yaws[slot])
                mirror = views["kin_mirror"][slot]
                local = (c * delta[0] + s * delta[1], mirror * (-s * delta[0] + c * delta[1]))
                part = slice(5 * slot, 5 * slot + 5)
                if abs(np.max(values[part] - bound[part])) < 1e-9:
                    continue  # on the border
                inside = polygon.covers(Point(*local))
                assert bool(np.all(values[part] <= bound[part])) == inside, (slot, local)
                seen[slot, inside] += 1
    assert min(seen.values()) >= 5, seen
