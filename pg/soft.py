"""The softened re-solve of a failed QP with daqp's own soft constraints (no slack variables).

A QP ``min ½ uᵀHu + gᵀu`` s.t. ``l ≤ A u ≤ r`` that has no solution is
re-solved with a subset ``S`` of its rows softened: a free slack ``ξᵢ`` per
softened row, penalised by ``w/2 ‖ξ‖²``::

    min_{u, ξ}  ½ uᵀHu + gᵀu + w/2 Σ_{i∈S} ξᵢ²
    s.t.        lᵢ ≤ aᵢu − ξᵢ ≤ rᵢ  (i ∈ S),      lᵢ ≤ aᵢu ≤ rᵢ  (i ∉ S).

:func:`visiwalk.pg.qp.compile_qp` (``soften_weight``) writes exactly this
problem with the slacks as extra decision variables: on the position QP 36
variables become 228, the Hessian gets a ``w = 10⁹`` diagonal block and the
dense solve costs about forty regular ones. Here the slacks never become
variables: the rows of ``S`` are handed to daqp flagged *soft*, with the
per-row reciprocal weight ``ρᵢ = 1/w`` on both bounds, and daqp solves the
same problem in the 36 original variables. Why it is the same problem (the
dual of the slack problem is the dual of the hard one with ``ρ I`` added on
the softened rows), and why daqp's single global ``rho_soft`` setting is not
(it weighs each row by its own normalisation), is derived in ``docs/mpc.md``.

What a :class:`DaqpSoftenedQP` promises:

* the rows outside ``S`` stay hard: a solution daqp reports is accepted only
  when its violation of those rows, recomputed here from ``A`` and the
  bounds, is at most :data:`HARD_ROW_TOLERANCE`;
* a failure (daqp's exit flag ``< 0``, a non-finite solution, a hard row
  violated) is reported with a status naming it, ``found`` False and ``x``
  zero, as :meth:`visiwalk.pg.qp.ParametricQP.run` does.

It has the interface of a :class:`~visiwalk.pg.qp.ParametricQP` the pattern
generator uses (``parameters``, :meth:`run`, ``x``, ``status``, ``found``,
``softened``, times). One daqp workspace per user: each solve starts from the
working set of the previous solution (after a failure: cold, only the soft
flags). The softened problem is strictly convex (``H ≻ 0``), so the working
set changes daqp's path, not its minimiser (``tests/test_pg_soft.py``).
"""

from __future__ import annotations

import math
from ctypes import c_int

import numpy as np

from visiwalk.pg.daqp_qp import DAQP_EXIT_FLAGS, DAQP_INFINITY, DaqpWorkspaceUser
from visiwalk.pg.qp import INFINITY, CompiledQP

__all__ = ["DAQP_EXIT_FLAGS", "DAQP_SOFT", "HARD_ROW_TOLERANCE", "DaqpSoftenedQP", "hard_row_violation"]

#: daqp's ``sense`` bit of a soft constraint.
DAQP_SOFT = 8

#: Largest violation of a hard row (in the row's own unit, m for the position
#: QP) accepted in a solution daqp reports as found.
HARD_ROW_TOLERANCE = 1e-6


def hard_row_violation(rows: np.ndarray, lower: np.ndarray, upper: np.ndarray,
                       hard: np.ndarray) -> float:
    """Largest violation ``max(aᵢu − rᵢ, lᵢ − aᵢu, 0)`` over the rows where ``hard`` is True.

    Args:
        rows: Row values ``A u``.
        lower: Lower bounds ``l``.
        upper: Upper bounds ``r``.
        hard: Boolean mask of the hard rows.
    """
    if not hard.any():
        return 0.0
    values = rows[hard]
    return float(max(0.0, np.max(values - upper[hard]), np.max(lower[hard] - values)))


class DaqpSoftenedQP(DaqpWorkspaceUser):
    """A softened variant of a compiled QP, solved by daqp with soft rows (see the module docstring).

    Stateful like a :class:`~visiwalk.pg.qp.ParametricQP` (own parameter and
    evaluation buffers): one per pattern generator.

    Args:
        compiled_qp: The QP *without* slacks, in daqp's dense layout
            (:func:`visiwalk.pg.qp.compile_qp` with ``dense=True``; its data function is shared).
        soft_rows: Indices of the softened rows (None: every row).
        weight: Slack penalty ``w`` (the ``soften_weight`` of :func:`visiwalk.pg.qp.compile_qp`).
        settings: Extra daqp settings (e.g. ``{"primal_tol": 1e-8}``).

    Raises:
        ValueError: A weight that is not positive and finite, or the sparse layout.
    """

    softened = True

    def __init__(self, compiled_qp: CompiledQP, soft_rows: tuple[int, ...] | None, weight: float,
                 settings: dict | None = None):
        if not weight > 0.0 or not math.isfinite(weight):
            raise ValueError(f"the slack weight must be positive and finite, got {weight}")
        self._init_daqp_user(compiled_qp, settings)
        self.weight = float(weight)
        soft = np.zeros(self.rows, dtype=bool)
        soft[list(range(self.rows)) if soft_rows is None else list(soft_rows)] = True
        self.soft = soft
        self.hard = ~soft
        self._cold_sense = np.where(soft, DAQP_SOFT, 0).astype(c_int)  # the soft flags only
        self._rho = np.full(self.rows, 1.0 / self.weight)
        #: Row values ``A u − clip(A u, l, r)`` of the last solution: the slacks ``ξ``
        #: (zero on the rows the solution satisfies).
        self.slack = np.zeros(self.rows)

    def _bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """The bounds at ±:data:`visiwalk.pg.qp.INFINITY` given to daqp as its own "no bound"."""
        upper, lower = self._dense.upper, self._dense.lower
        return (np.where(upper >= INFINITY, DAQP_INFINITY, upper),
                np.where(lower <= -INFINITY, -DAQP_INFINITY, lower))

    def _before_solve(self, model) -> None:
        """The per-row soft weights ``ρ = 1/w`` (after every setup or update)."""
        model.soft_weights(rho_l=self._rho, rho_u=self._rho)

    def _refusal(self, x: np.ndarray, objective: float) -> str | None:
        """A solution breaking a hard row is refused; an accepted one keeps its slacks."""
        data = self._dense
        rows = data.jacobian @ x
        violation = hard_row_violation(rows, data.lower, data.upper, self.hard)
        if violation > HARD_ROW_TOLERANCE:
            return f"daqp exit flag {self.exitflag} but hard rows violated by {violation:.3g}"
        np.subtract(rows, np.clip(rows, data.lower, data.upper), out=self.slack)
        return None

    def _fail(self, status: str) -> bool:
        """Record a failed solve: ``x`` and the slacks zero, the next solve cold."""
        self.slack[:] = 0.0
        return super()._fail(status)
