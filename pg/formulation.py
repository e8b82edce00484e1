"""The Herdt et al. (2010) formulation: the position and orientation QPs of the pattern generator.

Both QPs are written symbolically once per :class:`~visiwalk.pg.parameters.WalkingParameters`
(:class:`PositionProblem`, :class:`OrientationProblem`) over a decision
vector ``u`` and a flat parameter vector ``p`` whose named blocks are given
by a :class:`~visiwalk.pg.qp.BlockLayout`; :mod:`visiwalk.pg.qp` turns them
into compiled, shareable functions (cached here per parameters, solver and
variant) and :class:`~visiwalk.pg.qp.ParametricQP` instances (one per
generator, never cached: they hold the parameter buffer and the warm
start). The derivation is in ``docs/mpc.md``.

Position QP (paper Eq. 4 and Eq. 6), per axis ``N`` jerks and the two
previewed footsteps, ``u = [X⃛, F_x, Y⃛, F_y]``::

    J = s/2 ( α‖e_x‖² + α‖e_y‖² + β‖Z_x − Z_x^ref‖² + β‖Z_y − Z_y^ref‖² + γ‖X⃛‖² + γ‖Y⃛‖² )
    e_x = Ċ_x + a_x C_x + b_x C_y − d_x,   e_y = Ċ_y + a_y C_x + b_y C_y − d_y
    Z^ref = fixed centre (known feet) + U F (footstep slots); β may vary per sample
    −h ≤ R(θ_i)ᵀ (z_i − z_i^ref) ≤ h            (block "cop": CoP in the shrunk support, 2 rows/sample)
    −h ≤ R(θ_N)ᵀ (ξ_N − z_N^ref) ≤ h            (block "capture": ξ = c + ċ/ω at the horizon end)
    A_kin R(θ_{j−1})ᵀ (F_j − F_{j−1}) ≤ b_kin     (block "reachability", 5 rows/step)

The scalars ``a, b`` and vectors ``d`` are the linearised heading field of
Eq. 6 (zero ``a, b`` for a constant reference); they couple the x and y
blocks of the Hessian.

Adding constraints to the position QP (e.g. K half-plane rows per previewed
footstep and per CoM sample): add their parameter blocks to
:func:`position_layout` and a row builder ``(terms, parameters) →
ConstraintBlock`` to :data:`POSITION_ROW_BUILDERS`; :class:`PositionTerms`
gives the predicted CoM, CoP and footstep expressions. The generator fills
the new parameter blocks by name (:attr:`ParametricQP.parameters` views).

Orientation QP (paper Sec. III-D), trunk yaw jerks and the two footstep
yaws, ``u = [Θ⃛_trunk, Θ_F]``::

    J = s/2 ( β‖C_θ − θ^ref‖² + γ‖F_θ − θ^ref‖² + α‖Θ⃛‖² )
    |Ċ_θ| ≤ ω_max,  hip_low ≤ F̄_θ − C_θ ≤ hip_high,  low_j ≤ Θ_j − Θ_{j−1} ≤ high_j,
    ψ_l − φ' ≤ C_θ,l ≤ ψ_l + φ'                    (block "fov": landmark kept in the FOV)

``F_θ`` is the support-foot yaw per sample, piecewise constant (a support
foot does not turn), so footstep yaws are the decision variables instead of
the paper's foot-yaw jerks. ``F̄_θ`` is an affine blend of the footstep yaws
(parameters ``hip_fixed`` and ``hip_select``); the generator makes it the
continuous piecewise-linear interpolation of the support yaws through the
landing instants (see :func:`visiwalk.pg.orientation.hip_blend_matrices`) and shrinks
the hip window by ``δ/2``, which implies the support-foot window
``hip_min ≤ F_θ − C_θ ≤ hip_max``. A window on ``F_θ`` itself is a staircase
in time: a trunk held against it (feet lagging the heading) turns in one
jerk per step. The footstep yaw bounds ``low_j, high_j`` depend on the side
(:meth:`~visiwalk.pg.parameters.WalkingParameters.feet_yaw_bounds`): a small
crossing (toe-in) angle, a larger opening bounded by the hip's speed and range;
``δ`` is the larger of the two.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import dataclass

import casadi as ca

from visiwalk.pg import obstacles
from visiwalk.pg.daqp_qp import DaqpQP, regular_qp
from visiwalk.pg.feet import reachability_halfplanes
from visiwalk.pg.lipm import PredictionMatrices
from visiwalk.pg.parameters import WalkingParameters
from visiwalk.pg.qp import (
    DEFAULT_SOLVER,
    INFINITY,
    BlockLayout,
    CompiledQP,
    ConstraintBlock,
    ParametricQP,
    SymbolicQP,
    compile_qp,
)
from visiwalk.pg.soft import DaqpSoftenedQP


def position_layout(horizon: int, regions: bool = False) -> BlockLayout:
    """Parameters of the position QP (see :func:`position_problem`).

    ``regions`` appends the blocks of the obstacle-region rows
    (:func:`visiwalk.pg.obstacles.region_blocks`).
    """
    n = horizon
    return BlockLayout([
        ("com_x", 3), ("com_y", 3), ("linearization", 4), ("reference_x", n), ("reference_y", n),
        ("select", 2 * n), ("fixed_x", n), ("fixed_y", n), ("cos", n), ("sin", n),
        ("half_length", n), ("half_width", n), ("previous_xy", 2), ("kin_cos", 2),
        ("kin_sin", 2), ("kin_mirror", 2), ("kin_enable", 2), ("slot_weight", 2),
        ("slot_nominal_x", 2), ("slot_nominal_y", 2), ("cop_weight", n),
    ] + (obstacles.region_blocks(n) if regions else []))


def orientation_layout(horizon: int) -> BlockLayout:
    """Parameters of the orientation QP (see :func:`orientation_problem`)."""
    n = horizon
    return BlockLayout([
        ("state", 3), ("reference", n), ("select", 2 * n), ("fixed_yaw", n), ("hip_fixed", n),
        ("hip_select", 2 * n), ("hip_low", n), ("hip_high", n), ("previous_yaw", 1),
        ("feet_low", 2), ("feet_high", 2), ("slot_weight", 2), ("slot_nominal", 2), ("fov_low", n),
        ("fov_high", n),
    ])


def position_variables(horizon: int) -> BlockLayout:
    """Decision vector of the position QP: ``[X⃛ (N), F_x (2), Y⃛ (N), F_y (2)]``."""
    return BlockLayout([("jerk_x", horizon), ("foot_x", 2), ("jerk_y", horizon), ("foot_y", 2)])


def orientation_variables(horizon: int) -> BlockLayout:
    """Decision vector of the orientation QP: ``[Θ⃛_trunk (N), Θ_F (2)]``."""
    return BlockLayout([("yaw_jerk", horizon), ("foot_yaw", 2)])


@dataclass(frozen=True, eq=False)
class HerdtProblem:
    """A symbolic QP of the pattern generator and the layouts of its vectors.

    Attributes:
        qp: Objective and named constraint blocks.
        parameters: Blocks of ``p``.
        variables: Blocks of ``u``.
    """

    qp: SymbolicQP
    parameters: BlockLayout
    variables: BlockLayout


@dataclass(frozen=True, eq=False)
class PositionProblem(HerdtProblem):
    """The position QP.

    Constraint blocks "cop", "capture", "reachability" (:data:`POSITION_ROW_BUILDERS`);
    ``p`` as :func:`position_layout`, ``u`` as :func:`position_variables`.
    """


@dataclass(frozen=True, eq=False)
class OrientationProblem(HerdtProblem):
    """The orientation QP.

    Constraint blocks "yaw_rate", "yaw_acceleration", "hip", "feet_yaw", "fov";
    ``p`` as :func:`orientation_layout`, ``u`` as :func:`orientation_variables`.
    """


@dataclass(frozen=True, eq=False)
class PositionTerms:
    """SX expressions of the position QP that constraint rows are written in.

    Attributes:
        block: Views of the parameter blocks, by name.
        foot_x: Footstep-slot x (2,).
        foot_y: Footstep-slot y (2,).
        position_x: Predicted CoM x at samples ``k+1 .. k+N``.
        position_y: Predicted CoM y.
        velocity_x: Predicted CoM ẋ.
        velocity_y: Predicted CoM ẏ.
        offset_x: Predicted CoP x minus the support centre (known feet or slots).
        offset_y: Predicted CoP y minus the support centre.
        select: (N, 2) slot selection of each sample.
    """

    block: dict[str, ca.SX]
    foot_x: ca.SX
    foot_y: ca.SX
    position_x: ca.SX
    position_y: ca.SX
    velocity_x: ca.SX
    velocity_y: ca.SX
    offset_x: ca.SX
    offset_y: ca.SX
    select: ca.SX


def _enable(flag: ca.SX, value: ca.SX, disabled: float) -> ca.SX:
    return ca.if_else(flag > 0.5, value, disabled)


def cop_rows(terms: PositionTerms, parameters: WalkingParameters) -> ConstraintBlock:
    """CoP of every predicted sample in its shrunk support rectangle (2 rows per sample)."""
    block = terms.block
    cosine, sine = block["cos"], block["sin"]
    along = cosine * terms.offset_x + sine * terms.offset_y
    across = -sine * terms.offset_x + cosine * terms.offset_y
    return ConstraintBlock("cop", ca.vertcat(along, across),
                           ca.vertcat(-block["half_length"], -block["half_width"]),
                           ca.vertcat(block["half_length"], block["half_width"]))


def capture_rows(terms: PositionTerms, parameters: WalkingParameters) -> ConstraintBlock:
    """Capturability at the end of the horizon (2 rows).

    The capture point ξ = c + ċ/ω of the last predicted sample lies in that
    sample's support region, so that the plan can always be stopped (no
    terminal divergence of the CoM).
    """
    block = terms.block
    cosine, sine = block["cos"], block["sin"]
    omega = math.sqrt(parameters.gravity / parameters.com_height)
    last = parameters.horizon - 1
    capture_x = (terms.position_x[last] + terms.velocity_x[last] / omega - block["fixed_x"][last]
                 - ca.mtimes(terms.select[last, :], terms.foot_x))
    capture_y = (terms.position_y[last] + terms.velocity_y[last] / omega - block["fixed_y"][last]
                 - ca.mtimes(terms.select[last, :], terms.foot_y))
    return ConstraintBlock(
        "capture",
        ca.vertcat(cosine[last] * capture_x + sine[last] * capture_y,
                   -sine[last] * capture_x + cosine[last] * capture_y),
        ca.vertcat(-block["half_length"][last], -block["half_width"][last]),
        ca.vertcat(block["half_length"][last], block["half_width"][last]))


def reachability_rows(terms: PositionTerms, parameters: WalkingParameters) -> ConstraintBlock:
    """Each footstep slot in the reachable polygon of the foot before it (5 rows per slot)."""
    block = terms.block
    kin_a, kin_b = reachability_halfplanes(parameters, "right")
    previous_x = ca.vertcat(block["previous_xy"][0], terms.foot_x[0])
    previous_y = ca.vertcat(block["previous_xy"][1], terms.foot_y[0])
    rows, lower, upper = [], [], []
    for slot in range(2):
        delta_x = terms.foot_x[slot] - previous_x[slot]
        delta_y = terms.foot_y[slot] - previous_y[slot]
        local_x = block["kin_cos"][slot] * delta_x + block["kin_sin"][slot] * delta_y
        local_y = block["kin_mirror"][slot] * (-block["kin_sin"][slot] * delta_x
                                               + block["kin_cos"][slot] * delta_y)
        rows.append(ca.DM(kin_a[:, 0]) * local_x + ca.DM(kin_a[:, 1]) * local_y)
        lower.append(ca.DM.zeros(len(kin_b)) - INFINITY)
        upper.append(_enable(block["kin_enable"][slot], ca.DM(kin_b), INFINITY))
    return ConstraintBlock("reachability", ca.vertcat(*rows), ca.vertcat(*lower), ca.vertcat(*upper))


#: Constraint blocks of the position QP, in row order.
POSITION_ROW_BUILDERS: tuple[Callable[[PositionTerms, WalkingParameters], ConstraintBlock], ...] = (
    cop_rows, capture_rows, reachability_rows)


def _prediction(parameters: WalkingParameters) -> PredictionMatrices:
    return PredictionMatrices.build(parameters.sampling_period, parameters.horizon,
                                    parameters.com_height, parameters.gravity)


@functools.lru_cache(maxsize=16)
def position_problem(parameters: WalkingParameters, regions: bool = False) -> PositionProblem:
    """The symbolic position QP (pure SX expressions, cached per parameters).

    ``regions`` adds the block "regions" of :func:`visiwalk.pg.obstacles.region_rows`
    (footsteps and CoM in convex free regions).
    """
    n = parameters.horizon
    prediction = _prediction(parameters)
    layout = position_layout(n, regions)
    p, block = layout.symbols()
    jerk_x, foot_x = ca.SX.sym("jerk_x", n), ca.SX.sym("foot_x", 2)
    jerk_y, foot_y = ca.SX.sym("jerk_y", n), ca.SX.sym("foot_y", 2)
    u = ca.vertcat(jerk_x, foot_x, jerk_y, foot_y)
    Pps, Ppu, Pvs, Pvu = (ca.DM(m) for m in (prediction.Pps, prediction.Ppu, prediction.Pvs,
                                               prediction.Pvu))
    Pzs, Pzu = ca.DM(prediction.Pzs), ca.DM(prediction.Pzu)
    position_x = ca.mtimes(Pps, block["com_x"]) + ca.mtimes(Ppu, jerk_x)
    position_y = ca.mtimes(Pps, block["com_y"]) + ca.mtimes(Ppu, jerk_y)
    velocity_x = ca.mtimes(Pvs, block["com_x"]) + ca.mtimes(Pvu, jerk_x)
    velocity_y = ca.mtimes(Pvs, block["com_y"]) + ca.mtimes(Pvu, jerk_y)
    a_x, b_x, a_y, b_y = (block["linearization"][i] for i in range(4))
    error_x = velocity_x + a_x * position_x + b_x * position_y - block["reference_x"]
    error_y = velocity_y + a_y * position_x + b_y * position_y - block["reference_y"]
    select = ca.reshape(block["select"], n, 2)
    cop_x = ca.mtimes(Pzs, block["com_x"]) + ca.mtimes(Pzu, jerk_x)
    cop_y = ca.mtimes(Pzs, block["com_y"]) + ca.mtimes(Pzu, jerk_y)
    offset_x = cop_x - block["fixed_x"] - ca.mtimes(select, foot_x)
    offset_y = cop_y - block["fixed_y"] - ca.mtimes(select, foot_y)
    weight = block["slot_weight"]
    regularisation = ca.sum1(weight * ((foot_x - block["slot_nominal_x"]) ** 2
                                       + (foot_y - block["slot_nominal_y"]) ** 2))
    mean_error_x, mean_error_y = ca.sum1(error_x) / n, ca.sum1(error_y) / n
    objective = 0.5 * parameters.objective_scale * (
        parameters.velocity_weight * (ca.sumsqr(error_x) + ca.sumsqr(error_y))
        + parameters.average_velocity_weight * n * (mean_error_x**2 + mean_error_y**2)
        + ca.dot(block["cop_weight"], offset_x**2 + offset_y**2)
        + parameters.jerk_weight * (ca.sumsqr(jerk_x) + ca.sumsqr(jerk_y))
        + regularisation)
    terms = PositionTerms(block, foot_x, foot_y, position_x, position_y, velocity_x, velocity_y,
                          offset_x, offset_y, select)
    builders = POSITION_ROW_BUILDERS + ((obstacles.region_rows,) if regions else ())
    blocks = tuple(builder(terms, parameters) for builder in builders)
    return PositionProblem(SymbolicQP("position", u, p, objective, blocks), layout,
                           position_variables(n))


@functools.lru_cache(maxsize=16)
def orientation_problem(parameters: WalkingParameters) -> OrientationProblem:
    """The symbolic orientation QP (pure SX expressions, cached per parameters)."""
    n = parameters.horizon
    prediction = _prediction(parameters)
    layout = orientation_layout(n)
    p, block = layout.symbols()
    jerk, foot = ca.SX.sym("yaw_jerk", n), ca.SX.sym("foot_yaw", 2)
    u = ca.vertcat(jerk, foot)
    trunk = ca.mtimes(ca.DM(prediction.Pps), block["state"]) + ca.mtimes(ca.DM(prediction.Ppu), jerk)
    rate = ca.mtimes(ca.DM(prediction.Pvs), block["state"]) + ca.mtimes(ca.DM(prediction.Pvu), jerk)
    acceleration = ca.mtimes(ca.DM(prediction.Pas), block["state"]) + ca.mtimes(ca.DM(prediction.Pau), jerk)
    select = ca.reshape(block["select"], n, 2)
    support = block["fixed_yaw"] + ca.mtimes(select, foot)
    reference = block["reference"]
    objective = 0.5 * parameters.orientation_objective_scale * (
        parameters.trunk_yaw_weight * ca.sumsqr(trunk - reference)
        + parameters.feet_yaw_weight * ca.sumsqr(support - reference)
        + parameters.yaw_jerk_weight * ca.sumsqr(jerk)
        + ca.sum1(block["slot_weight"] * (foot - block["slot_nominal"]) ** 2))
    # Hip window around a continuous blend of the footstep yaws (the generator
    # fills the blend and shrinks the window so that it implies the support-foot one).
    blend = block["hip_fixed"] + ca.mtimes(ca.reshape(block["hip_select"], n, 2), foot)
    rate_max = parameters.trunk_yaw_rate_max
    acceleration_max = parameters.trunk_yaw_acceleration_max
    blocks = (
        ConstraintBlock("yaw_rate", rate, ca.DM.zeros(n) - rate_max, ca.DM.zeros(n) + rate_max),
        ConstraintBlock("yaw_acceleration", acceleration, ca.DM.zeros(n) - acceleration_max,
                        ca.DM.zeros(n) + acceleration_max),
        ConstraintBlock("hip", blend - trunk, block["hip_low"], block["hip_high"]),
        # crossing / opening of each footstep slot relative to the foot before it
        # (side-dependent bounds, ±INFINITY for an unused slot)
        ConstraintBlock("feet_yaw", ca.vertcat(foot[0] - block["previous_yaw"], foot[1] - foot[0]),
                        block["feet_low"], block["feet_high"]),
        ConstraintBlock("fov", trunk, block["fov_low"], block["fov_high"]),
    )
    return OrientationProblem(SymbolicQP("orientation", u, p, objective, blocks), layout,
                              orientation_variables(n))


def _daqp_layout(solver: str, softened: bool | str) -> bool:
    """Whether a QP's data is compiled in daqp's dense layout: regular daqp QPs (solved by DaqpQP)."""
    return solver == "daqp" and not softened


@functools.lru_cache(maxsize=32)
def compiled_position_qp(parameters: WalkingParameters, solver: str = DEFAULT_SOLVER,
                         compiled: bool = True, softened: bool | str = False,
                         regions: bool = False) -> CompiledQP:
    """The position QP's data function and solver (pure; cached per arguments).

    ``softened`` puts a slack on every row (``"regions"``: on the obstacle-region
    rows only), penalised by ``softening_weight × objective_scale``; it is
    compiled too (on first use: a failure), so the re-solve costs no more
    than a regular one.
    """
    problem = position_problem(parameters, regions)
    # softened="regions": a slack on the obstacle-region rows only (the rows a
    # noisy estimate can make infeasible; the CoP and reachability rows stay hard)
    soft_rows = tuple(problem.qp.row_range("regions")) if softened == "regions" else None
    weight = parameters.softening_weight * parameters.objective_scale if softened else None
    return compile_qp(problem.qp, solver, compiled=compiled, soften_weight=weight, soft_rows=soft_rows,
                      dense=_daqp_layout(solver, softened))


@functools.lru_cache(maxsize=32)
def compiled_orientation_qp(parameters: WalkingParameters, solver: str = DEFAULT_SOLVER,
                            compiled: bool = True, softened: bool | str = False) -> CompiledQP:
    """The orientation QP's data function and solver (pure; cached per arguments).

    ``softened="fov"`` puts a slack on the field-of-view rows only (the rows a
    noisy localisation can make infeasible; the yaw-rate, hip and feet-yaw
    limits stay hard); ``softened=True`` on every row. Slacks are penalised
    by ``softening_weight × orientation_objective_scale``.
    """
    problem = orientation_problem(parameters)
    soft_rows = tuple(problem.qp.row_range("fov")) if softened == "fov" else None
    weight = (parameters.softening_weight * parameters.orientation_objective_scale
              if softened else None)
    return compile_qp(problem.qp, solver, compiled=compiled, soften_weight=weight, soft_rows=soft_rows,
                      dense=_daqp_layout(solver, softened))


@functools.lru_cache(maxsize=32)
def compiled_position_hard_rows_qp(parameters: WalkingParameters, solver: str = DEFAULT_SOLVER,
                                   compiled: bool = True) -> CompiledQP:
    """The position QP with obstacle regions, without its region rows (same parameter layout).

    Its feasible set is the projection onto ``u`` of the feasible set of the
    ``softened="regions"`` variant (whose region rows have free slacks), so
    when it is infeasible that variant is infeasible too: the generator's
    proof that the ``"regions"`` stage cannot succeed. It has the CoP,
    capture and reachability rows only, so it costs about a regular solve.
    """
    problem = position_problem(parameters, True)
    hard = SymbolicQP("position_hard_rows", problem.qp.variables, problem.qp.parameters, problem.qp.objective,
                      tuple(block for block in problem.qp.blocks if block.name != "regions"))
    return compile_qp(hard, solver, compiled=compiled, dense=_daqp_layout(solver, False))


def position_hard_rows_qp(parameters: WalkingParameters, solver: str = DEFAULT_SOLVER,
                          compiled: bool = True) -> ParametricQP | DaqpQP:
    """A new (stateful) :func:`compiled_position_hard_rows_qp` user (:func:`.daqp_qp.regular_qp`)."""
    return regular_qp(compiled_position_hard_rows_qp(parameters, solver, compiled))


def position_qp(parameters: WalkingParameters, solver: str = DEFAULT_SOLVER, compiled: bool = True,
                softened: bool | str = False, regions: bool = False) -> ParametricQP | DaqpQP:
    """A new (stateful) position QP (:func:`.daqp_qp.regular_qp`)."""
    return regular_qp(compiled_position_qp(parameters, solver, compiled, softened, regions))


def orientation_qp(parameters: WalkingParameters, solver: str = DEFAULT_SOLVER, compiled: bool = True,
                   softened: bool | str = False) -> ParametricQP | DaqpQP:
    """A new (stateful) orientation QP (:func:`.daqp_qp.regular_qp`)."""
    return regular_qp(compiled_orientation_qp(parameters, solver, compiled, softened))


def softened_position_qp(parameters: WalkingParameters, solver: str = DEFAULT_SOLVER, compiled: bool = True,
                         softened: bool | str = True, regions: bool = False,
                         native: bool = True) -> ParametricQP | DaqpSoftenedQP:
    """A new (stateful) softened position QP: the re-solve after a failure.

    ``softened`` as :func:`compiled_position_qp` (``True``: every row,
    ``"regions"``: the obstacle-region rows only), the slack penalty
    ``softening_weight × objective_scale`` in both forms. With the daqp
    solver and ``native`` (the default) the softened rows are daqp soft rows
    over the QP without slacks (:class:`visiwalk.pg.soft.DaqpSoftenedQP`, the
    same minimiser at a fraction of the cost, ``docs/mpc.md``); otherwise
    (another plugin, or ``native=False``) the slacks are decision variables
    of a compiled QP (:func:`compiled_position_qp`).
    """
    if not softened:
        raise ValueError("softened_position_qp needs softened=True or 'regions'")
    if solver != "daqp" or not native:
        return position_qp(parameters, solver, compiled, softened, regions)
    problem = position_problem(parameters, regions)
    soft_rows = tuple(problem.qp.row_range("regions")) if softened == "regions" else None
    weight = parameters.softening_weight * parameters.objective_scale
    unsoftened = compiled_position_qp(parameters, solver, compiled, False, regions)
    return DaqpSoftenedQP(unsoftened, soft_rows, weight)
