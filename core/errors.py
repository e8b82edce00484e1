"""The one exception hierarchy of visiwalk (``visiwalk.errors``).

Every error a user can cause or meet derives from :class:`VisiwalkError`::

    VisiwalkError
    ├── InputError          bad input that is not a map file (a pose, a value, a field file)
    │   └── MapError        a map file or one of its fields
    ├── PlanningError       the planner could not produce a plan
    │   └── NoPathError     no path between start and goal
    ├── SolverError         a QP of the pattern generator failed even softened
    └── WholeBodyError      a robot model or profile problem

Each layer raises its own; the library never exits. The command line maps the
classes to exit codes in :mod:`visiwalk.cli.exit_codes` and prints ``str(error)``
as one line. This module imports nothing of visiwalk, so every subpackage may
import it.
"""

from __future__ import annotations


class VisiwalkError(Exception):
    """Base of every error raised on purpose by visiwalk."""


class InputError(VisiwalkError):
    """Bad user input that is not a map file (a CLI value, a pose, a field file)."""


class MapError(InputError):
    """A map file or one of its fields is wrong.

    Attributes:
        source: File the error is in (or ``"<map>"`` for in-memory maps).
        field: JSON path of the field, e.g. ``"$.obstacles[3].points"``.
        problem: What is wrong, in a few words.

    """

    def __init__(self, source: str, field: str, problem: str) -> None:
        self.source = str(source)
        self.field = field
        self.problem = problem
        super().__init__(f"{self.source}: {field}: {problem}")


class PlanningError(VisiwalkError):
    """The planner could not produce a plan."""


class NoPathError(PlanningError):
    """No path exists (or none was found) between start and goal.

    Attributes:
        reason: One of ``"start invalid"``, ``"goal invalid"``,
            ``"no roadmap connection"``, ... (a short machine-readable tag).
        detail: A human sentence with the numbers.

    """

    def __init__(self, reason: str, detail: str = "") -> None:
        self.reason = reason
        self.detail = detail
        super().__init__(f"no path: {reason}" + (f" ({detail})" if detail else ""))


class SolverError(VisiwalkError):
    """A QP of the walking pattern generator failed and could not be recovered.

    Attributes:
        iteration: MPC iteration index.
        status: Solver status string.
        state: Short description of the state at failure (CoM, support, ...).

    """

    def __init__(self, message: str, *, iteration: int = -1, status: str = "", state: str = ""):
        self.iteration = iteration
        self.status = status
        self.state = state
        parts = [message]
        if iteration >= 0:
            parts.append(f"iteration {iteration}")
        if status:
            parts.append(f"status {status}")
        if state:
            parts.append(f"state {state}")
        super().__init__(", ".join(parts))


class WholeBodyError(VisiwalkError):
    """A robot model or robot profile problem (unknown profile, model that cannot be built)."""
