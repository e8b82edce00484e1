"""Exit codes of the ``visiwalk`` command (the only table of them).

| code | meaning |
|---|---|
| 0 | success |
| 1 | internal error (a bug), or a closed output pipe |
| 2 | bad input: a map file, a value, a pose, a usage error (``InputError``, ``MapError``) |
| 3 | no path (``PlanningError``, ``NoPathError``) |
| 4 | a QP failed even with softened constraints (``SolverError``) |
| 5 | the walk ran but its independent check (:mod:`visiwalk.verification`) failed: |
|   | collided, missed, lost_view or infeasible for the robot; its outputs are still written |
| 130 | interrupted (SIGINT, Ctrl-C) |
| 143 | terminated (SIGTERM) |

The library raises the errors of :mod:`visiwalk.errors`; only the command line
turns them into exit codes, with :func:`exit_code`.
"""

from __future__ import annotations

from visiwalk.errors import (
    InputError,
    PlanningError,
    SolverError,
    VisiwalkError,
    WholeBodyError,
)

OK = 0
INTERNAL_ERROR = 1
BAD_INPUT = 2
NO_PATH = 3
SOLVER_FAILURE = 4
MISSED_PROMISE = 5
INTERRUPTED = 130
TERMINATED = 143

#: Error class -> exit code, most specific first (the first ``isinstance`` match wins).
ERROR_CODES: tuple[tuple[type[VisiwalkError], int], ...] = (
    (InputError, BAD_INPUT),
    (PlanningError, NO_PATH),
    (SolverError, SOLVER_FAILURE),
    (WholeBodyError, BAD_INPUT),
)


def exit_code(error: BaseException) -> int:
    """The exit code of an error that ends a command.

    Args:
        error: The exception.

    Returns:
        The code of the first matching class of :data:`ERROR_CODES`, else
        :data:`INTERNAL_ERROR`.

    """
    for error_class, code in ERROR_CODES:
        if isinstance(error, error_class):
            return code
    return INTERNAL_ERROR
