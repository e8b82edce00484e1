"""A generic parametric QP: formulated once with CasADi, solved many times for new parameters.

A :class:`SymbolicQP` is a quadratic objective and affine constraint blocks
over a decision vector ``u`` and a flat parameter vector ``p`` (SX
expressions). :func:`compile_qp` extracts, as functions of ``p``, the
Hessian, gradient, constraint Jacobian and bounds (one CasADi ``Function``,
compiled to machine code by :mod:`visiwalk.pg.codegen`) and creates a
``conic`` solver settings for the fixed sparsity: a :class:`CompiledQP`,
pure and shareable. A :class:`ParametricQP` is one *user* of a compiled
QP: it owns its ``conic`` solver (solver plugins keep state between calls),
the parameter buffer, the evaluation buffers and the warm start, so it must
never be shared between two pattern generators. Each solve evaluates the
QP data (*build*) and calls the solver warm-started from the previous
solution (*solve*); both times and the solver status are recorded in a
:class:`Solution`.

Softened variant: a free slack per softened row, penalised by
``w/2 ‖ξ‖²``, so that ``lower ≤ rows − ξ ≤ upper`` always has a solution.
The pattern generator's position QP solves the same problem without slack
variables when its solver is daqp (:mod:`visiwalk.pg.soft`).
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from visiwalk.errors import InputError
from visiwalk.pg.codegen import Compilation, compile_function, quiet_stdout

logger = logging.getLogger(__name__)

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

#: Experimental plugins: accepted by :func:`compile_qp` (for benchmarks) but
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

#: Plugins whose results do not depend on the ``x0``, ``lam_x0``, ``lam_a0``
#: inputs (CasADi 3.8: measured, ``tests/test_pg_generator.py`` fails when this
#: stops being true): the previous solution is not copied into them.
WARM_START_IGNORED = frozenset({"daqp", "qpoases", "proxqp", "highs"})

#: Default solver: the fastest accurate one in ``benchmarks/mpc.py``.
DEFAULT_SOLVER = "daqp"

#: Status of a successful solve (CasADi's unified return status).
SUCCESS_STATUS = "SOLVER_RET_SUCCESS"

#: Value standing for "no bound" in constraint bounds.
INFINITY = 1e20

_sum = np.add.reduce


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
    """

    x: np.ndarray
    found: bool
    status: str
    objective: float
    build_time: float
    solve_time: float
    softened: bool = False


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


class BlockLayout:
    """Named blocks of a flat vector (parameters or decision variables); packing is numpy slicing."""

    def __init__(self, blocks: list[tuple[str, int]]):
        self.slices: dict[str, slice] = {}
        offset = 0
        for name, size in blocks:
            self.slices[name] = slice(offset, offset + size)
            offset += size
        self.size = offset

    def symbols(self, name: str = "p") -> tuple[ca.SX, dict[str, ca.SX]]:
        """The symbolic vector and a view of each block."""
        vector = ca.SX.sym(name, self.size)
        return vector, {block: vector[part] for block, part in self.slices.items()}

    def views(self, vector: np.ndarray) -> dict[str, np.ndarray]:
        """Writable numpy views of each block of ``vector`` (size :attr:`size`)."""
        return {name: vector[part] for name, part in self.slices.items()}


@dataclass(frozen=True)
class ConstraintBlock:
    """Rows ``lower ≤ rows ≤ upper`` of a QP (SX columns of one length), named."""

    name: str
    rows: ca.SX
    lower: ca.SX
    upper: ca.SX


@dataclass(frozen=True, eq=False)
class SymbolicQP:
    """A QP over ``variables`` with parameters ``parameters``, as CasADi SX expressions.

    Attributes:
        name: Name of the CasADi functions.
        variables: Decision vector ``u`` (SX column).
        parameters: Parameter vector ``p`` (SX column).
        objective: Scalar SX, quadratic in ``u``.
        blocks: Constraint blocks, affine in ``u``, stacked in this order.
    """

    name: str
    variables: ca.SX
    parameters: ca.SX
    objective: ca.SX
    blocks: tuple[ConstraintBlock, ...]

    @property
    def constraints(self) -> ca.SX:
        """All constraint rows, stacked."""
        return ca.vertcat(*(block.rows for block in self.blocks))

    @property
    def lower(self) -> ca.SX:
        """Lower bounds of :attr:`constraints`."""
        return ca.vertcat(*(block.lower for block in self.blocks))

    @property
    def upper(self) -> ca.SX:
        """Upper bounds of :attr:`constraints`."""
        return ca.vertcat(*(block.upper for block in self.blocks))

    def row_range(self, name: str) -> range:
        """Indices of the rows of the block ``name`` in :attr:`constraints`."""
        offset = 0
        for block in self.blocks:
            count = int(block.rows.numel())
            if block.name == name:
                return range(offset, offset + count)
            offset += count
        raise KeyError(f"{self.name} QP has no constraint block {name!r}")


@dataclass(frozen=True, eq=False)
class CompiledQP:
    """The pure, shareable part of a parametric QP: its data function and solver settings.

    The solver itself is not part of it: a CasADi ``conic`` function keeps
    solver state between calls (qpOASES' hot start survives in the memory it
    hands to the next user), so each :class:`ParametricQP` creates its own.

    Attributes:
        name: Name of the QP.
        solver_name: CasADi conic plugin.
        plugin_options: Options of the plugin.
        data: ``p ↦ (H, g, A, lba, uba)`` (compiled when possible), pure.
        size: Number of decision variables (with the slacks of a softened QP).
        variable_count: Number of decision variables of the original QP.
        rows: Number of constraint rows.
        parameter_count: Size of ``p``.
        softened: Whether this is the softened variant.
        build_seconds: Time to build it, in s.
        compilation: The background compile of ``data`` (None: ``data`` is final);
            users switch to its result when :meth:`Compilation.poll` gives one.
        layout: ``"sparse"``: ``data`` gives the nonzeros of ``H`` and ``A`` (CasADi's
            ``conic`` input); ``"dense"``: every entry, ``H`` and ``Aᵀ`` column-major,
            i.e. ``H`` and ``A`` row-major, as daqp reads them
            (:class:`visiwalk.pg.daqp_qp.DaqpQP`; no ``conic`` solver).
    """

    name: str
    solver_name: str
    plugin_options: dict
    data: ca.Function
    size: int
    variable_count: int
    rows: int
    parameter_count: int
    softened: bool
    build_seconds: float
    compilation: Compilation | None = None
    layout: str = "sparse"

    def current_data(self) -> ca.Function:
        """The best data function now: the compiled one once the background compile is done."""
        if self.compilation is None:
            return self.data
        return self.compilation.poll() or self.data

    def new_solver(self) -> ca.Function:
        """A new CasADi ``conic`` solver for the QP's fixed sparsity (with its own state).

        Raises:
            ValueError: A ``"dense"`` layout (its data is not ``conic``'s input).
        """
        if self.layout != "sparse":
            raise ValueError(f"QP {self.name} has the {self.layout} layout: solve it with DaqpQP")
        sparsity = {"h": self.data.sparsity_out(0), "a": self.data.sparsity_out(2)}
        with quiet_stdout(self.solver_name in _NOISY_CONSTRUCTORS):
            return ca.conic(self.name, self.solver_name, sparsity, self.plugin_options)

    def matrices(self, parameters: np.ndarray) -> QPMatrices:
        """Numeric QP data for ``parameters`` (dense numpy, for oracles and benchmarks)."""
        hessian, gradient, jacobian, lower, upper = self.data(ca.DM(parameters))
        jacobian = np.array(ca.densify(jacobian))
        return QPMatrices(np.array(ca.densify(hessian)), np.array(gradient).ravel(),
                          jacobian.T.copy() if self.layout == "dense" else jacobian,  # dense: Aᵀ
                          np.array(lower).ravel(),
                          np.array(upper).ravel(), np.full(self.size, -INFINITY),
                          np.full(self.size, INFINITY))


def check_solver(solver: str) -> None:
    """Refuse an unknown plugin (InputError); warn about an experimental one."""
    if solver in EXPERIMENTAL_SOLVER_OPTIONS:
        logger.warning("QP solver %s is experimental: it fails on the pattern generator's QPs", solver)
    elif solver not in SOLVER_OPTIONS:
        raise InputError(f"unknown QP solver {solver!r}; choose one of {', '.join(SOLVER_OPTIONS)} "
                         f"(experimental, known to fail: {', '.join(EXPERIMENTAL_SOLVER_OPTIONS)})")


def compile_qp(problem: SymbolicQP, solver: str = DEFAULT_SOLVER, options: dict | None = None,
               compiled: bool = True, soften_weight: float | None = None,
               soft_rows: tuple[int, ...] | None = None, dense: bool = False) -> CompiledQP:
    """Extract the QP data of ``problem`` as a function of ``p`` (the solver is made per user).

    Args:
        problem: The symbolic QP.
        solver: CasADi conic plugin name.
        options: Extra plugin options (merged over :data:`SOLVER_OPTIONS`).
        compiled: Compile the QP data function to machine code (C code
            generation, cached on disk, see :func:`visiwalk.pg.codegen.compile_function`).
        soften_weight: If set, build the softened QP: a free slack per
            softened row, penalised by ``soften_weight/2 ‖ξ‖²``, so that
            ``lower ≤ constraints − ξ ≤ upper`` holds on those rows.
        soft_rows: Indices of the rows that get a slack (all rows when None);
            the other rows stay hard.
        dense: Give the data in daqp's dense layout (:attr:`CompiledQP.layout`
            ``"dense"``): every entry of ``H``, ``g``, ``Aᵀ`` and the bounds, so
            that the output buffers are daqp's row-major input as they are.

    Raises:
        InputError: Unknown solver plugin.
    """
    check_solver(solver)
    started = time.perf_counter()
    variables, objective = problem.variables, problem.objective
    constraints, lower, upper = problem.constraints, problem.lower, problem.upper
    variable_count = int(variables.numel())
    softened = soften_weight is not None
    if softened:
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
    outputs = [hessian, gradient0, jacobian, lower - offset, upper - offset]
    if dense:
        outputs = [ca.densify(output) for output in (hessian, gradient0, jacobian.T, *outputs[3:])]
    data = ca.Function(f"{problem.name}_{'dense_' if dense else ''}data", [problem.parameters], outputs)
    compilation = None
    if compiled:
        data = compile_function(data)
        if isinstance(data, Compilation):  # not in the cache: interpreter until it is built
            compilation, data = data, data.function
    plugin_options = dict({**SOLVER_OPTIONS, **EXPERIMENTAL_SOLVER_OPTIONS}[solver])
    plugin_options.update(options or {})
    # A failed solve raises inside CasADi: success needs no stats lookup, and
    # the solver's own status is read from the stats only on failure.
    plugin_options["error_on_fail"] = True
    return CompiledQP(problem.name, solver, plugin_options, data, int(variables.numel()), variable_count,
                      int(constraints.numel()), int(problem.parameters.numel()), softened,
                      time.perf_counter() - started, compilation, "dense" if dense else "sparse")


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


class QPDataUser:
    """The QP-data half of a QP user: evaluates a compiled QP's data into its own numpy buffers.

    Shared by :class:`ParametricQP` and :class:`visiwalk.pg.soft.DaqpSoftenedQP`,
    which set ``compiled_qp``, ``parameters`` (the parameter buffer),
    ``_data_out`` (the output buffers) and ``_pending`` (the background compile,
    or None) before calling :meth:`_bind_data`.
    """

    compiled_qp: CompiledQP

    def _bind_data(self, data: ca.Function) -> None:
        """Evaluate the QP data with ``data``, reading and writing the same numpy buffers."""
        self._data_buffer, self._data_eval = data.buffer()
        self._data_buffer.set_arg(0, memoryview(self.parameters))
        for index, array in enumerate(self._data_out):
            self._data_buffer.set_res(index, memoryview(array))

    def _switch_when_compiled(self) -> None:
        """Bind the compiled data function once the background compile has finished."""
        data = self._pending.poll()
        if data is not None:
            self._pending = None
            if data is not self.compiled_qp.data:
                self._bind_data(data)

    def matrices(self, parameters: np.ndarray) -> QPMatrices:
        """Numeric data of the QP (without slacks) for ``parameters`` (dense numpy, for oracles)."""
        return self.compiled_qp.matrices(parameters)


class ParametricQP(QPDataUser):
    """One user of a :class:`CompiledQP`: its own solver, parameter and evaluation buffers, warm start.

    Stateful: create one per pattern generator (construction takes about a
    millisecond, the compiled data function is shared).

    Args:
        compiled_qp: The shared data function and solver.
    """

    def __init__(self, compiled_qp: CompiledQP):
        self.compiled_qp = compiled_qp
        self.name = compiled_qp.name
        self.solver_name = compiled_qp.solver_name
        self.softened = compiled_qp.softened
        self.variable_count = compiled_qp.variable_count
        self.size = compiled_qp.size
        self.rows = compiled_qp.rows
        data = compiled_qp.current_data()
        # Zero-copy evaluation: numpy arrays bound once to CasADi function buffers.
        self.parameters = np.zeros(compiled_qp.parameter_count)
        self._data_out = [np.zeros(data.sparsity_out(i).nnz()) for i in range(5)]
        self._bind_data(data)
        # A background compile still running: switch to its result when it is ready.
        self._pending = compiled_qp.compilation if data is compiled_qp.data else None
        self._bounds = (np.full(self.size, -INFINITY), np.full(self.size, INFINITY))
        self._warm = (np.zeros(self.size), np.zeros(self.size), np.zeros(self.rows))
        self._copy_warm_start = self.solver_name not in WARM_START_IGNORED
        solver_in = [*self._data_out, *self._bounds, *self._warm]
        self.solver = compiled_qp.new_solver()
        with quiet_stdout(self.solver_name in _NOISY_CONSTRUCTORS):
            self._solver_buffer, self._solver_eval = self.solver.buffer()
        for index, array in enumerate(solver_in):
            self._solver_buffer.set_arg(index, memoryview(array))
        self._solution = (np.zeros(self.size), np.zeros(1), np.zeros(self.rows), np.zeros(self.size))
        for index, array in enumerate(self._solution):
            self._solver_buffer.set_res(index, memoryview(array))
        #: Primal solution of the last solve (view of the output buffer; the
        #: slacks of a softened QP left out).
        self.x = self._solution[0][: self.variable_count]
        self.build_time = 0.0
        self.solve_time = 0.0
        self.status = "not solved"
        self.found = False

    def reset_warm_start(self) -> None:
        """Forget the previous solution."""
        for array in self._warm:
            array[:] = 0.0

    def run(self) -> bool:
        """Solve for the parameters already in :attr:`parameters`, in place (the generator's path).

        Nothing is allocated: the primal solution is :attr:`x` (a view of the
        solver's output buffer, valid until the next solve of this QP), the
        build and solve times (s) are :attr:`build_time` and :attr:`solve_time`,
        the status :attr:`status`. On success the warm start is the solution
        (for plugins that read it, see :data:`WARM_START_IGNORED`);
        on failure it is forgotten and :attr:`x` is zero.

        Returns:
            Whether the solver reported success with a finite solution.
        """
        clock = time.perf_counter
        started = clock()
        built = started
        if self._pending is not None:
            self._switch_when_compiled()
        try:
            self._data_eval()
            built = clock()
            self._solver_eval()
        except RuntimeError as error:
            return self._fail(_failure_status(self._solver_buffer, error), started, built)
        solved = clock()
        solution = self._solution
        if not math.isfinite(_sum(solution[0])):  # any inf or nan makes the sum non-finite
            return self._fail("non-finite solution", started, built)
        if self._copy_warm_start:
            warm_x, warm_bound_duals, warm_duals = self._warm
            warm_x[:] = solution[0]
            warm_bound_duals[:] = solution[3]
            warm_duals[:] = solution[2]
        self.build_time = built - started
        self.solve_time = solved - built
        self.status = SUCCESS_STATUS
        self.found = True
        return True

    def _fail(self, status: str, started: float, built: float) -> bool:
        """Record a failed solve (zeros, warm start forgotten)."""
        solved = time.perf_counter()
        self.reset_warm_start()
        self._solution[0][:] = 0.0
        self.build_time = built - started
        self.solve_time = solved - built
        self.status = status
        self.found = False
        return False

    def solve(self, parameters: np.ndarray | None = None) -> Solution:
        """Solve for one parameter vector, warm-started from the previous solve.

        Args:
            parameters: Flat parameter vector; None means "already written
                into :attr:`parameters`" (no copy).

        Returns:
            The solution (a copy); ``found`` False on any solver failure (never
            raises for a failed solve; the caller decides how to recover).
        """
        if parameters is not None:
            self.parameters[:] = parameters
        found = self.run()
        return Solution(self.x.copy(), found, self.status,
                        float(self._solution[1][0]) if found else math.nan, self.build_time,
                        self.solve_time, self.softened)
