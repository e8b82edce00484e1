"""The two QPs of the pattern generator, formulated with CasADi (the only CasADi user).

Both QPs are written symbolically once, over a decision vector ``u`` and a
flat parameter vector ``p``: CasADi extracts the Hessian, gradient and
constraint Jacobian as functions of ``p`` (a compiled ``Function``), and a
``conic`` solver of the chosen plugin is created once for the fixed
sparsity. Each MPC iteration packs ``p`` (numpy), evaluates the QP data
(*build*) and calls the solver with the previous solution as warm start
(*solve*); both times and the solver status are recorded in a
:class:`Solution`.

Position QP (Herdt et al. 2010, paper Eq. 4 and Eq. 6), per axis ``N``
jerks and the two previewed footsteps, ``u = [X⃛, F_x, Y⃛, F_y]``::

    J = s/2 ( α‖e_x‖² + α‖e_y‖² + β‖Z_x − Z_x^ref‖² + β‖Z_y − Z_y^ref‖² + γ‖X⃛‖² + γ‖Y⃛‖² )
    e_x = Ċ_x + a_x C_x + b_x C_y − d_x,   e_y = Ċ_y + a_y C_x + b_y C_y − d_y
    Z^ref = fixed centre (known feet) + U F (footstep slots); β may vary per sample
    −h ≤ R(θ_i)ᵀ (z_i − z_i^ref) ≤ h            (CoP in the shrunk support, 2 rows/sample)
    −h ≤ R(θ_N)ᵀ (ξ_N − z_N^ref) ≤ h            (capture point ξ = c + ċ/ω at the horizon end)
    A_kin R(θ_{j−1})ᵀ (F_j − F_{j−1}) ≤ b_kin     (reachability, 5 rows/step)

The scalars ``a, b`` and vectors ``d`` are the linearised heading field of
Eq. 6 (zero ``a, b`` for a constant reference); they couple the x and y
blocks of the Hessian.

Orientation QP (paper Sec. III-D), trunk yaw jerks and the two footstep
yaws, ``u = [Θ⃛_trunk, Θ_F]``::

    J = s/2 ( β‖C_θ − θ^ref‖² + γ‖F_θ − θ^ref‖² + α‖Θ⃛‖² )
    |Ċ_θ| ≤ ω_max,  hip_low ≤ F̄_θ − C_θ ≤ hip_high,  |Θ_j − Θ_{j−1}| ≤ δ,
    ψ_l − φ' ≤ C_θ,l ≤ ψ_l + φ'                    (landmark kept in the FOV)

``F_θ`` is the support-foot yaw per sample, piecewise constant (a support
foot does not turn), so footstep yaws are the decision variables instead of
the paper's foot-yaw jerks. ``F̄_θ`` is an affine blend of the footstep yaws
(parameters ``hip_fixed`` and ``hip_select``); the generator makes it the
continuous piecewise-linear interpolation of the support yaws through the
landing instants (see :func:`visiwalk.pg.orientation.hip_blend_matrices`) and shrinks
the hip window by ``δ/2``, which implies the support-foot window
``hip_min ≤ F_θ − C_θ ≤ hip_max``. A window on ``F_θ`` itself is a staircase
in time: a trunk held against it (feet lagging the heading) turns in one
jerk per step.
"""

from __future__ import annotations

import contextlib
import ctypes
import functools
import hashlib
import io
import logging
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import casadi as ca
import numpy as np

from visiwalk.errors import InputError
from visiwalk.pg.feet import reachability_halfplanes
from visiwalk.pg.lipm import PredictionMatrices
from visiwalk.pg.parameters import WalkingParameters

#: Solver plugins that solve the pattern generator's QPs reliably, with their
#: default options (the set the CLI offers). Measured in ``benchmarks/mpc.py``
#: (straight, curved and field walks): daqp, qpoases and proxqp agree to
#: < 1e-4 m on the footsteps, highs to ~1e-3 m. HiGHS gets an iteration limit,
#: not a wall-clock one: a time limit made the result depend on machine load.
SOLVER_OPTIONS: dict[str, dict] = {
    "daqp": {},
    "qpoases": {"printLevel": "none", "sparse": False, "enableRegularisation": True},
    "proxqp": {"proxqp": {"eps_abs": 1e-9, "eps_rel": 0.0}},
    "highs": {"highs": {"output_flag": False, "qp_iteration_limit": 20000}},
}

#: Experimental plugins: accepted by :class:`ParametricQP` (for benchmarks) but
#: not offered by the CLI, because they fail on these QPs. osqp reaches its
#: iteration limit at the first iteration of ``HerdtOnline 0.2 0 0`` (also with
#: ``eps 1e-9``, ``max_iter 200000``, adaptive rho and polishing); qrqp fails to
#: find a search direction after a few iterations.
EXPERIMENTAL_SOLVER_OPTIONS: dict[str, dict] = {
    "osqp": {"osqp": {"verbose": False, "eps_abs": 1e-7, "eps_rel": 1e-7, "polish": False,
                      "max_iter": 20000}},
    "qrqp": {"print_iter": False, "print_header": False, "print_info": False,
             "print_problem": False},
}

#: Plugins whose constructor prints to the C stdout whatever the options
#: (qpOASES prints its copyright banner before CasADi can pass ``printLevel``).
_NOISY_CONSTRUCTORS = frozenset({"qpoases"})

#: Default solver: the fastest accurate one in ``benchmarks/mpc.py``.
DEFAULT_SOLVER = "daqp"

logger = logging.getLogger(__name__)

#: Status of a successful solve (CasADi's unified return status).
SUCCESS_STATUS = "SOLVER_RET_SUCCESS"

#: Value standing for "no bound" in constraint bounds.
INFINITY = 1e20


@dataclass(frozen=True)
class Solution:
    """Result of one QP solve (after qpsolvers' ``Solution``).

    Attributes:
        x: Primal solution (zeros when not found).
        found: Whether the solver reported success.
        status: The solver's return status, as text.
        objective: Objective value at ``x`` (scaled objective, constant term dropped).
        build_time: Time to pack the parameters and evaluate the QP data, in s.
        solve_time: Time of the solver call, in s.
        softened: Whether this is the re-solve with softened constraints.
        constraint_duals: Multipliers of the linear constraints.
        bound_duals: Multipliers of the variable bounds.
    """

    x: np.ndarray
    found: bool
    status: str
    objective: float
    build_time: float
    solve_time: float
    softened: bool = False
    constraint_duals: np.ndarray = field(default_factory=lambda: np.zeros(0))
    bound_duals: np.ndarray = field(default_factory=lambda: np.zeros(0))


@dataclass(frozen=True)
class QPMatrices:
    """Numeric data of one QP: ``min ½ uᵀHu + gᵀu`` s.t. ``lba ≤ A u ≤ uba``, ``lbx ≤ u ≤ ubx``."""

    H: np.ndarray
    g: np.ndarray
    A: np.ndarray
    lba: np.ndarray
    uba: np.ndarray
    lbx: np.ndarray
    ubx: np.ndarray


class ParameterLayout:
    """Named blocks of a flat parameter vector (packing is numpy slicing)."""

    def __init__(self, blocks: list[tuple[str, int]]):
        self.slices: dict[str, slice] = {}
        offset = 0
        for name, size in blocks:
            self.slices[name] = slice(offset, offset + size)
            offset += size
        self.size = offset

    def symbols(self) -> tuple[ca.SX, dict[str, ca.SX]]:
        """The symbolic vector and a view of each block."""
        vector = ca.SX.sym("p", self.size)
        return vector, {name: vector[part] for name, part in self.slices.items()}


def compiler() -> str | None:
    """The C compiler used to compile QP data functions (``$CC``, gcc or cc), or None."""
    for candidate in (os.environ.get("CC"), "gcc", "cc"):
        if candidate and shutil.which(candidate):
            return shutil.which(candidate)
    return None


def cache_directory() -> Path:
    """Where compiled QP data functions are kept (``$VISIWALK_CACHE_DIR`` or the user cache)."""
    configured = os.environ.get("VISIWALK_CACHE_DIR")
    if configured:
        return Path(configured)
    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return base / "visiwalk" / f"casadi-{ca.__version__}"


def compile_function(function: ca.Function) -> ca.Function:
    """Compile an SX function to a shared library (cached by content hash) and load it.

    The C code comes from CasADi's code generator; the library name holds a
    hash of the serialised function, so a change in the formulation or the
    parameters builds a new one. Falls back to ``function`` itself (CasADi's
    virtual machine) when no compiler is available or compilation fails.
    """
    cc = compiler()
    if cc is None:
        return function
    digest = hashlib.sha256(function.serialize().encode()).hexdigest()[:20]
    name = f"{function.name()}_{digest}"
    try:
        directory = cache_directory()
        directory.mkdir(parents=True, exist_ok=True)
        library = directory / f"{name}.so"
        if not library.exists():
            with tempfile.TemporaryDirectory(dir=directory) as scratch:
                generator = ca.CodeGenerator(f"{name}.c", {"with_header": False})
                generator.add(function)
                generator.generate(f"{scratch}{os.sep}")
                built = Path(scratch) / f"{name}.so"
                subprocess.run([cc, "-O1", "-fPIC", "-shared", str(Path(scratch) / f"{name}.c"),
                                "-o", str(built)], check=True, capture_output=True)
                os.replace(built, library)
        return ca.external(function.name(), str(library))
    except (OSError, subprocess.CalledProcessError, RuntimeError) as error:
        logger.warning("cannot compile %s (%s); using CasADi's virtual machine", function.name(), error)
        return function


@contextlib.contextmanager
def _quiet_stdout(active: bool = True):
    """Discard what C code prints to stdout inside the block.

    For plugins that print on construction regardless of their options (the
    qpOASES banner). CasADi routes its C++ output through Python's
    ``sys.stdout``, other C code writes to file descriptor 1: both are
    diverted, after flushing, so no earlier output is lost or reordered.
    """
    if not active:
        yield
        return
    if sys.stdout is not None:
        sys.stdout.flush()
    try:
        flush_c = ctypes.CDLL(None).fflush
    except (OSError, TypeError, AttributeError):  # no C library handle (Windows)
        def flush_c(_stream):
            return 0
    flush_c(None)
    saved = os.dup(1)
    try:
        with open(os.devnull, "wb") as null:
            os.dup2(null.fileno(), 1)
        with contextlib.redirect_stdout(io.StringIO()):
            yield
    finally:
        flush_c(None)
        os.dup2(saved, 1)
        os.close(saved)


def _failure_status(buffer, error: Exception) -> str:
    """The solver's own return status after a failed solve, else the error's last line."""
    try:
        if "process failed" not in str(error):
            raise RuntimeError("the solver did not run")
        stats = buffer.stats()
        status = stats.get("return_status")
        unified = stats.get("unified_return_status", "")
        if status is not None and not stats.get("success", False):
            return f"{status} ({unified})" if unified else str(status)
    except RuntimeError:
        pass
    lines = str(error).strip().splitlines()
    return lines[-1] if lines else type(error).__name__


class ParametricQP:
    """A QP built once with CasADi and solved many times for new parameters.

    Args:
        name: Name of the CasADi functions.
        variables: Decision vector ``u`` (SX column).
        parameters: Parameter vector ``p`` (SX column).
        objective: Scalar SX, quadratic in ``u``.
        constraints: SX column, affine in ``u``.
        lower: SX column, lower bounds of ``constraints`` (function of ``p``).
        upper: SX column, upper bounds of ``constraints``.
        solver: CasADi conic plugin name.
        options: Extra plugin options (merged over :data:`SOLVER_OPTIONS`).
        compiled: Compile the QP data function to machine code (C code
            generation, cached on disk, see :func:`compile_function`).
        soften_weight: If set, build the softened QP instead: a free slack
            per softened constraint row, penalised by ``soften_weight/2 ‖ξ‖²``,
            so that ``lower ≤ constraints − ξ ≤ upper`` holds on those rows.
        soft_rows: Indices of the rows that get a slack (all rows when None);
            the other rows stay hard.
    """

    def __init__(self, name: str, variables: ca.SX, parameters: ca.SX, objective: ca.SX,
                 constraints: ca.SX, lower: ca.SX, upper: ca.SX, solver: str = DEFAULT_SOLVER,
                 options: dict | None = None, compiled: bool = True,
                 soften_weight: float | None = None, soft_rows: tuple[int, ...] | None = None):
        if solver in EXPERIMENTAL_SOLVER_OPTIONS:
            logger.warning("QP solver %s is experimental: it fails on the pattern generator's QPs",
                           solver)
        elif solver not in SOLVER_OPTIONS:
            raise InputError(f"unknown QP solver {solver!r}; choose one of {', '.join(SOLVER_OPTIONS)} "
                             f"(experimental, known to fail: {', '.join(EXPERIMENTAL_SOLVER_OPTIONS)})")
        started = time.perf_counter()
        self.name = name
        self.solver_name = solver
        self.softened = soften_weight is not None
        self.variable_count = int(variables.numel())
        if self.softened:
            rows = range(constraints.numel()) if soft_rows is None else soft_rows
            slack = ca.SX.sym("slack", len(rows))
            selection = ca.DM.zeros(constraints.numel(), len(rows))
            for column, row in enumerate(rows):
                selection[row, column] = 1.0
            objective = objective + 0.5 * soften_weight * ca.sumsqr(slack)
            constraints = constraints - ca.mtimes(selection, slack)
            variables = ca.vertcat(variables, slack)
        hessian, gradient = ca.hessian(objective, variables)
        zero = ca.DM.zeros(variables.numel())
        gradient0 = ca.substitute(gradient, variables, zero)
        jacobian = ca.jacobian(constraints, variables)
        offset = ca.substitute(constraints, variables, zero)
        hessian = ca.densify(hessian) if hessian.nnz() == hessian.numel() else hessian
        self.data = ca.Function(f"{name}_data", [parameters],
                                [hessian, gradient0, jacobian, lower - offset, upper - offset])
        if compiled:
            self.data = compile_function(self.data)
        plugin_options = dict({**SOLVER_OPTIONS, **EXPERIMENTAL_SOLVER_OPTIONS}[solver])
        plugin_options.update(options or {})
        # A failed solve raises inside CasADi: success needs no stats lookup, and
        # the solver's own status is read from the stats only on failure.
        plugin_options["error_on_fail"] = True
        with _quiet_stdout(solver in _NOISY_CONSTRUCTORS):
            self.solver = ca.conic(name, solver, {"h": hessian.sparsity(), "a": jacobian.sparsity()},
                                   plugin_options)
        self.size = int(variables.numel())
        self.rows = int(constraints.numel())
        # Zero-copy evaluation: numpy arrays bound once to CasADi function buffers.
        self.parameters = np.zeros(int(parameters.numel()))
        self._data_out = [np.zeros(self.data.sparsity_out(i).nnz()) for i in range(5)]
        self._data_buffer, self._data_eval = self.data.buffer()
        self._data_buffer.set_arg(0, memoryview(self.parameters))
        for index, array in enumerate(self._data_out):
            self._data_buffer.set_res(index, memoryview(array))
        self._bounds = (np.full(self.size, -INFINITY), np.full(self.size, INFINITY))
        self._warm = (np.zeros(self.size), np.zeros(self.size), np.zeros(self.rows))
        solver_in = [*self._data_out, *self._bounds, *self._warm]
        with _quiet_stdout(solver in _NOISY_CONSTRUCTORS):
            self._solver_buffer, self._solver_eval = self.solver.buffer()
        for index, array in enumerate(solver_in):
            self._solver_buffer.set_arg(index, memoryview(array))
        self._solution = (np.zeros(self.size), np.zeros(1), np.zeros(self.rows), np.zeros(self.size))
        for index, array in enumerate(self._solution):
            self._solver_buffer.set_res(index, memoryview(array))
        self.build_seconds = time.perf_counter() - started

    def matrices(self, parameters: np.ndarray) -> QPMatrices:
        """Numeric QP data for ``parameters`` (dense numpy, for oracles and benchmarks)."""
        hessian, gradient, jacobian, lower, upper = self.data(ca.DM(parameters))
        return QPMatrices(np.array(ca.densify(hessian)), np.array(gradient).ravel(),
                          np.array(ca.densify(jacobian)), np.array(lower).ravel(),
                          np.array(upper).ravel(), np.full(self.size, -INFINITY),
                          np.full(self.size, INFINITY))

    def reset_warm_start(self) -> None:
        """Forget the previous solution."""
        for array in self._warm:
            array[:] = 0.0

    def solve(self, parameters: np.ndarray | None = None) -> Solution:
        """Solve for one parameter vector, warm-started from the previous solve.

        Args:
            parameters: Flat vector of the QP's :class:`ParameterLayout`; None
                means "already written into :attr:`parameters`" (no copy).

        Returns:
            The solution; ``found`` False on any solver failure (never raises
            for a failed solve; the caller decides how to recover).
        """
        started = time.perf_counter()
        if parameters is not None:
            self.parameters[:] = parameters
        status = SUCCESS_STATUS
        try:
            self._data_eval()
            built = time.perf_counter()
            self._solver_eval()
            found = True
        except RuntimeError as error:
            built = locals().get("built", started)
            found = False
            status = _failure_status(self._solver_buffer, error)
        solved = time.perf_counter()
        x_solution, cost, lam_a, lam_x = self._solution
        if found and not np.isfinite(x_solution).all():
            found, status = False, "non-finite solution"
        if found:
            x = x_solution.copy()
            self._warm[0][:] = x_solution
            self._warm[1][:] = lam_x
            self._warm[2][:] = lam_a
        else:
            self.reset_warm_start()
            x = np.zeros(self.size)
        return Solution(x=x[: self.variable_count] if self.softened else x, found=found,
                        status=status,
                        objective=float(cost[0]) if found else math.nan,
                        build_time=built - started, solve_time=solved - built,
                        softened=self.softened, constraint_duals=lam_a.copy(),
                        bound_duals=lam_x.copy())


# --------------------------------------------------------------------------- layouts


def position_layout(horizon: int) -> ParameterLayout:
    """Parameters of the position QP (see :func:`build_position_qp`)."""
    n = horizon
    return ParameterLayout([
        ("com_x", 3), ("com_y", 3), ("linearization", 4), ("reference_x", n), ("reference_y", n),
        ("select", 2 * n), ("fixed_x", n), ("fixed_y", n), ("cos", n), ("sin", n),
        ("half_length", n), ("half_width", n), ("previous_xy", 2), ("kin_cos", 2),
        ("kin_sin", 2), ("kin_mirror", 2), ("kin_enable", 2), ("slot_weight", 2),
        ("slot_nominal_x", 2), ("slot_nominal_y", 2), ("cop_weight", n),
    ])


def orientation_layout(horizon: int) -> ParameterLayout:
    """Parameters of the orientation QP (see :func:`build_orientation_qp`)."""
    n = horizon
    return ParameterLayout([
        ("state", 3), ("reference", n), ("select", 2 * n), ("fixed_yaw", n), ("hip_fixed", n),
        ("hip_select", 2 * n), ("hip_low", n), ("hip_high", n), ("previous_yaw", 1),
        ("slot_enable", 2), ("slot_weight", 2), ("slot_nominal", 2), ("fov_low", n), ("fov_high", n),
    ])


def _enable(flag: ca.SX, value: ca.SX, disabled: float) -> ca.SX:
    return ca.if_else(flag > 0.5, value, disabled)


def position_problem(parameters: WalkingParameters):
    """Symbolic position QP: ``(u, p, objective, rows, lower, upper, layout)``.

    ``u = [X⃛ (N), F_x (2), Y⃛ (N), F_y (2)]``.
    """
    n = parameters.horizon
    prediction = PredictionMatrices.build(parameters.sampling_period, n, parameters.com_height,
                                          parameters.gravity)
    layout = position_layout(n)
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
    cosine, sine = block["cos"], block["sin"]
    along = cosine * offset_x + sine * offset_y
    across = -sine * offset_x + cosine * offset_y
    rows = [along, across]
    lower = [-block["half_length"], -block["half_width"]]
    upper = [block["half_length"], block["half_width"]]
    # Capturability at the end of the horizon: the capture point ξ = c + ċ/ω of
    # the last predicted sample lies in that sample's support region, so that
    # the plan can always be stopped (no terminal divergence of the CoM).
    omega = math.sqrt(parameters.gravity / parameters.com_height)
    last = n - 1
    capture_x = (position_x[last] + velocity_x[last] / omega - block["fixed_x"][last]
                 - ca.mtimes(select[last, :], foot_x))
    capture_y = (position_y[last] + velocity_y[last] / omega - block["fixed_y"][last]
                 - ca.mtimes(select[last, :], foot_y))
    rows.append(ca.vertcat(cosine[last] * capture_x + sine[last] * capture_y,
                           -sine[last] * capture_x + cosine[last] * capture_y))
    lower.append(ca.vertcat(-block["half_length"][last], -block["half_width"][last]))
    upper.append(ca.vertcat(block["half_length"][last], block["half_width"][last]))
    kin_a, kin_b = reachability_halfplanes(parameters, "right")
    previous_x = ca.vertcat(block["previous_xy"][0], foot_x[0])
    previous_y = ca.vertcat(block["previous_xy"][1], foot_y[0])
    for slot in range(2):
        delta_x = foot_x[slot] - previous_x[slot]
        delta_y = foot_y[slot] - previous_y[slot]
        local_x = block["kin_cos"][slot] * delta_x + block["kin_sin"][slot] * delta_y
        local_y = block["kin_mirror"][slot] * (-block["kin_sin"][slot] * delta_x
                                               + block["kin_cos"][slot] * delta_y)
        rows.append(ca.DM(kin_a[:, 0]) * local_x + ca.DM(kin_a[:, 1]) * local_y)
        lower.append(ca.DM.zeros(len(kin_b)) - INFINITY)
        upper.append(_enable(block["kin_enable"][slot], ca.DM(kin_b), INFINITY))
    return u, p, objective, ca.vertcat(*rows), ca.vertcat(*lower), ca.vertcat(*upper), layout


def orientation_problem(parameters: WalkingParameters):
    """Symbolic orientation QP: ``(u, p, objective, rows, lower, upper, layout)``.

    ``u = [Θ⃛_trunk (N), Θ_F (2)]``.
    """
    n = parameters.horizon
    prediction = PredictionMatrices.build(parameters.sampling_period, n, parameters.com_height,
                                          parameters.gravity)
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
    limit = parameters.feet_yaw_max
    rows = ca.vertcat(rate, acceleration, blend - trunk, foot[0] - block["previous_yaw"],
                      foot[1] - foot[0], trunk)
    enable = block["slot_enable"]
    acceleration_max = parameters.trunk_yaw_acceleration_max
    lower = ca.vertcat(ca.DM.zeros(n) - parameters.trunk_yaw_rate_max, ca.DM.zeros(n) - acceleration_max,
                       block["hip_low"],
                       _enable(enable[0], -limit, -INFINITY), _enable(enable[1], -limit, -INFINITY),
                       block["fov_low"])
    upper = ca.vertcat(ca.DM.zeros(n) + parameters.trunk_yaw_rate_max, ca.DM.zeros(n) + acceleration_max,
                       block["hip_high"],
                       _enable(enable[0], limit, INFINITY), _enable(enable[1], limit, INFINITY),
                       block["fov_high"])
    return u, p, objective, rows, lower, upper, layout


@functools.lru_cache(maxsize=16)
def build_position_qp(
    parameters: WalkingParameters, solver: str = DEFAULT_SOLVER, compiled: bool = True,
    softened: bool = False,
) -> tuple[ParametricQP, ParameterLayout]:
    """Build (once per arguments, cached) the position QP and its parameter layout.

    The softened variant (a slack per row) is never compiled: it only runs
    after a failure.
    """
    return _parametric_qp("position", position_problem(parameters), parameters.objective_scale,
                          parameters, solver, compiled, softened)


@functools.lru_cache(maxsize=16)
def build_orientation_qp(
    parameters: WalkingParameters, solver: str = DEFAULT_SOLVER, compiled: bool = True,
    softened: bool | str = False,
) -> tuple[ParametricQP, ParameterLayout]:
    """Build (once per arguments, cached) the orientation QP and its parameter layout.

    ``softened="fov"`` puts a slack on the field-of-view rows only (the rows a
    noisy localisation can make infeasible; the yaw-rate, hip and feet-yaw
    limits stay hard); ``softened=True`` on every row.
    """
    problem = orientation_problem(parameters)
    soft_rows = None
    if softened == "fov":  # the field-of-view rows are the last N
        total = int(problem[3].numel())  # problem[3]: the constraint rows
        soft_rows = tuple(range(total - parameters.horizon, total))
    return _parametric_qp("orientation", problem, parameters.orientation_objective_scale,
                          parameters, solver, compiled, softened, soft_rows)


def _parametric_qp(name: str, problem, objective_scale: float, parameters: WalkingParameters,
                   solver: str, compiled: bool, softened: bool | str,
                   soft_rows: tuple[int, ...] | None = None) -> tuple[ParametricQP, ParameterLayout]:
    """The :class:`ParametricQP` of a symbolic ``problem`` and its layout.

    The softened variant penalises its slacks by ``softening_weight ×
    objective_scale`` and is never compiled: it only runs after a failure.
    """
    u, p, objective, rows, lower, upper, layout = problem
    weight = parameters.softening_weight * objective_scale if softened else None
    qp = ParametricQP(name, u, p, objective, rows, lower, upper, solver,
                      compiled=compiled and not softened, soften_weight=weight, soft_rows=soft_rows)
    return qp, layout
