"""A regular (unsoftened) parametric QP solved by the daqp package directly, warm-started.

:class:`~visiwalk.pg.qp.ParametricQP` calls daqp through CasADi's ``conic``
interface: each solve converts the sparse QP data to daqp's dense layout and
starts from an empty working set. A :class:`DaqpQP` evaluates the QP data
compiled in daqp's own dense layout (:func:`visiwalk.pg.qp.compile_qp` with
``dense=True``: every entry of ``H``, ``g``, ``Aᵀ`` and the bounds, so that
the output buffers are row-major ``H`` and ``A`` as daqp reads them, with no
copy) and keeps one ``daqp.Model`` workspace per user:

* the first solve sets the workspace up (``setup``); every later solve
  replaces all the data (``update`` of ``H``, ``f``, ``A`` and both bounds,
  which refactorises) and starts from the working set of the previous
  solution: the *warm start*. In the MPC, consecutive QPs differ by one
  sample of the horizon, so most of the previous active rows stay active and
  daqp needs about half the iterations (measured in ``docs/mpc.md``);
* after a failed solve, or :meth:`DaqpQP.reset_warm_start`, the next solve
  starts cold (``update`` with every ``sense`` flag cleared), so a failure
  never seeds the next QP;
* the QP is strictly convex (``H ≻ 0``), so its minimiser is unique and the
  working set only changes the path to it, not the point: cold, warm and
  CasADi's daqp agree to rounding (``tests/test_pg_daqp_qp.py`` checks it
  against quadprog).

Failure (daqp's exit flag ``< 0``, a non-finite solution) is reported as
:meth:`visiwalk.pg.qp.ParametricQP.run` does: ``found`` False, ``x`` zero,
the status naming daqp's exit flag.

Each :class:`DaqpQP` is stateful: one per pattern generator (the compiled
data function is shared, as for :class:`~visiwalk.pg.qp.ParametricQP`).
"""

from __future__ import annotations

import math
import time
from ctypes import c_int

import daqp
import numpy as np

from visiwalk.pg.qp import SUCCESS_STATUS, CompiledQP, ParametricQP, QPDataUser, Solution

__all__ = ["DAQP_EXIT_FLAGS", "DAQP_INFINITY", "DaqpQP", "DaqpWorkspaceUser", "DenseLayoutData",
           "daqp_status", "regular_qp"]

#: daqp's "no bound" magnitude (:class:`~visiwalk.pg.soft.DaqpSoftenedQP` maps the bounds at
#: :data:`visiwalk.pg.qp.INFINITY` to it; :class:`DaqpQP` passes them as they are).
DAQP_INFINITY = 1e30

#: daqp's exit flags, for the status of a solve.
DAQP_EXIT_FLAGS: dict[int, str] = {
    2: "soft optimal", 1: "optimal", -1: "infeasible", -2: "cycling", -3: "unbounded",
    -4: "iteration limit", -5: "nonconvex", -6: "initial working set overdetermined",
    -7: "time limit", -8: "unsupported problem",
}


def daqp_status(exitflag: int) -> str:
    """The status text of a failed daqp solve, e.g. ``"daqp exit flag -1 (infeasible)"``."""
    return f"daqp exit flag {exitflag} ({DAQP_EXIT_FLAGS.get(exitflag, 'unknown')})"


class DenseLayoutData:
    """Numpy views of the outputs of a QP data function in daqp's dense layout.

    The function (:func:`visiwalk.pg.qp.compile_qp` with ``dense=True``)
    writes every entry of ``H``, ``g``, ``Aᵀ`` (column-major, i.e. ``A``
    row-major) and the bounds into :attr:`outputs`; :attr:`hessian`,
    :attr:`gradient`, :attr:`jacobian`, :attr:`lower`, :attr:`upper` are views
    of them, read by daqp as they are.
    """

    def __init__(self, compiled_qp: CompiledQP):
        if compiled_qp.layout != "dense":
            raise ValueError(f"QP {compiled_qp.name} has the {compiled_qp.layout} layout, not daqp's")
        size, rows = compiled_qp.size, compiled_qp.rows
        self.outputs = [np.zeros(count) for count in (size * size, size, rows * size, rows, rows)]
        self.hessian = self.outputs[0].reshape(size, size)
        self.gradient = self.outputs[1]
        self.jacobian = self.outputs[2].reshape(rows, size)
        self.lower, self.upper = self.outputs[3], self.outputs[4]


class DaqpWorkspaceUser(QPDataUser):
    """What the daqp-package QP users share: the dense data, one warm-started workspace, the result state.

    :attr:`x` holds the last solution (zero after a failure), :attr:`exitflag`
    daqp's exit flag (0: not solved) and :attr:`iterations` its iteration
    count; the next solve starts cold after a failure or
    :meth:`reset_warm_start`. A user sets :attr:`_cold_sense` (daqp's
    ``sense`` flags of a cold start) and may override :meth:`_bounds`,
    :meth:`_before_solve` and :meth:`_refusal`.
    """

    def _init_daqp_user(self, compiled_qp: CompiledQP, settings: dict | None) -> None:
        """Bind the QP data (daqp's dense layout) to this user's buffers; no workspace, no solution yet.

        Raises:
            ValueError: A compiled QP in the sparse layout.
        """
        self.compiled_qp = compiled_qp
        self.name = compiled_qp.name
        self.solver_name = "daqp"
        self.variable_count = compiled_qp.variable_count
        self.size = compiled_qp.size
        self.rows = compiled_qp.rows
        self.settings = dict(settings or {})
        data = compiled_qp.current_data()
        self.parameters = np.zeros(compiled_qp.parameter_count)
        self._dense = DenseLayoutData(compiled_qp)
        self._data_out = self._dense.outputs
        self._bind_data(data)
        self._pending = compiled_qp.compilation if data is compiled_qp.data else None
        self._model: daqp.Model | None = None
        self._cold = True
        self._x = np.zeros(self.size)
        #: Primal solution of the last solve (zero after a failure).
        self.x = self._x
        self.exitflag = 0
        self.iterations = 0
        self.build_time = 0.0
        self.solve_time = 0.0
        self.status = "not solved"
        self.found = False

    def _evaluate(self) -> None:
        """Evaluate the QP data for :attr:`parameters` into the dense views."""
        if self._pending is not None:
            self._switch_when_compiled()
        self._data_eval()

    def _new_model(self) -> daqp.Model:
        """This user's daqp workspace, with its settings (set up by the caller)."""
        model = self._model = daqp.Model()
        if self.settings:
            model.settings = self.settings
        return model

    def reset_warm_start(self) -> None:
        """Start the next solve from an empty working set."""
        self._cold = True

    def run(self) -> bool:
        """Solve for the parameters already in :attr:`parameters` (the generator's path).

        Evaluate the data (*build*: with :meth:`_bounds`), solve in the
        workspace (*solve*), then accept the solution if daqp found one, it is
        finite and :meth:`_refusal` has nothing against it.

        Returns:
            Whether the solution was accepted (:attr:`found`).
        """
        clock = time.perf_counter
        started = clock()
        try:
            self._evaluate()
        except RuntimeError as error:
            self.build_time, self.solve_time = clock() - started, 0.0
            return self._fail(f"QP data evaluation failed: {error}")
        upper, lower = self._bounds()
        built = clock()
        exitflag, x, objective, self.iterations = self._solve_workspace(upper, lower)
        self.solve_time = clock() - built
        self.build_time = built - started
        self.exitflag = exitflag
        if exitflag < 0:
            return self._fail(daqp_status(exitflag))
        if not math.isfinite(np.add.reduce(x)):  # any inf or nan makes the sum non-finite
            return self._fail("non-finite solution")
        refused = self._refusal(x, objective)
        if refused is not None:
            return self._fail(refused)
        self._x[:] = x
        self._cold = False
        self.status = SUCCESS_STATUS
        self.found = True
        return True

    def _bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """``(upper, lower)`` as daqp gets them: the evaluated bounds, as they are."""
        return self._dense.upper, self._dense.lower

    def _solve_workspace(self, upper: np.ndarray, lower: np.ndarray):
        """Set up or update the workspace and solve: ``(exitflag, x, objective, iterations)``.

        The first solve sets the workspace up; later ones update all the data
        (``update`` by position, ``H, f, A, bupper, blower, sense``: a keyword
        call costs ~1.5 µs more in a micro-benchmark) and start from the
        previous solution's working set, or from :attr:`_cold_sense` (the
        sense flags without any active bit) after a failure.
        """
        data, model = self._dense, self._model
        hessian, gradient, jacobian = data.hessian, data.gradient, data.jacobian
        if model is None:
            model = self._new_model()
            flag, _ = model.setup(hessian, gradient, jacobian, upper, lower, self._cold_sense)
        elif self._cold:
            flag = model.update(hessian, gradient, jacobian, upper, lower, self._cold_sense)
        else:  # no sense: daqp keeps the previous working set
            flag = model.update(hessian, gradient, jacobian, upper, lower)
        if flag < 0:
            return int(flag), None, math.nan, 0
        self._before_solve(model)
        x, objective, exitflag, info = model.solve()
        return exitflag, x, objective, info["iterations"]

    def _before_solve(self, model: daqp.Model) -> None:
        """What the workspace needs after each setup or update (nothing here)."""

    def _refusal(self, x: np.ndarray, objective: float) -> str | None:
        """Why a finite solution daqp found is not accepted (None: accepted; keeps what it needs)."""
        return None

    def _fail(self, status: str) -> bool:
        """Record a failed solve: ``x`` zero, the next solve cold."""
        self._x[:] = 0.0
        self._cold = True
        self.status = status
        self.found = False
        return False


class DaqpQP(DaqpWorkspaceUser):
    """A user of an unsoftened compiled QP, solved by the daqp package (see the module docstring).

    It has the interface of :class:`~visiwalk.pg.qp.ParametricQP` that the
    pattern generator uses: :attr:`parameters`, :meth:`run`, :attr:`x`,
    :attr:`status`, :attr:`found`, the build and solve times, :meth:`solve`
    and :meth:`reset_warm_start`.

    Args:
        compiled_qp: The QP, compiled in daqp's dense layout, without slack variables.
        settings: Extra daqp settings (e.g. ``{"primal_tol": 1e-8}``).

    Raises:
        ValueError: A softened compiled QP or one in the sparse layout.
    """

    softened = False

    def __init__(self, compiled_qp: CompiledQP, settings: dict | None = None):
        if compiled_qp.softened or compiled_qp.layout != "dense":
            raise ValueError(f"DaqpQP needs an unsoftened QP in daqp's dense layout, got {compiled_qp.name} "
                             f"({compiled_qp.layout} layout, softened={compiled_qp.softened})")
        self._init_daqp_user(compiled_qp, settings)
        #: The bounds at ±:data:`visiwalk.pg.qp.INFINITY` reach daqp as they are: finite
        #: for daqp (its "no bound" is ±:data:`DAQP_INFINITY`), never active.
        self._cold_sense = np.zeros(self.rows, dtype=c_int)
        #: Objective ``½ xᵀHx + gᵀx`` of the last solution (NaN after a failure).
        self.objective = math.nan

    def _refusal(self, x: np.ndarray, objective: float) -> str | None:
        """Nothing to refuse; keeps the objective."""
        self.objective = objective
        return None

    def _fail(self, status: str) -> bool:
        """Record a failed solve: zeros, no objective, the next solve cold."""
        self.objective = math.nan
        return super()._fail(status)

    def solve(self, parameters: np.ndarray | None = None) -> Solution:
        """Solve for one parameter vector (warm-started from the previous solution).

        Args:
            parameters: Flat parameter vector; None means "already written into :attr:`parameters`".

        Returns:
            The solution (a copy); ``found`` False on a failed solve (never raises for it).
        """
        if parameters is not None:
            self.parameters[:] = parameters
        found = self.run()
        return Solution(self.x.copy(), found, self.status, self.objective, self.build_time, self.solve_time,
                        False)


def regular_qp(compiled_qp: CompiledQP):
    """The user of a compiled QP: a :class:`DaqpQP` in daqp's dense layout, else a ParametricQP."""
    if compiled_qp.layout == "dense" and not compiled_qp.softened:
        return DaqpQP(compiled_qp)
    return ParametricQP(compiled_qp)
