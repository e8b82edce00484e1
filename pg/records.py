"""What the pattern generator keeps of each MPC iteration: solve times, statuses, modes.

The generator appends one flat row per iteration to its :class:`IterationLog`
(no record objects in the loop); :class:`IterationRecord` values are built
from the rows when they are asked for (:meth:`IterationLog.record`,
:meth:`IterationLog.records`), e.g. once at the end of a walk.
"""

from __future__ import annotations

import math
from typing import NamedTuple


class SolveRecord(NamedTuple):
    """Summary of one QP solve kept per iteration (times in s).

    Immutable named tuples, as :class:`IterationRecord`: a walk builds one
    record per iteration at its end, ~3x cheaper than frozen dataclasses.
    """

    build_time: float
    solve_time: float
    status: str
    found: bool
    softened: bool


class IterationRecord(NamedTuple):
    """Everything measured in one MPC iteration.

    Attributes:
        iteration: Sample index ``k``.
        time: ``k T`` in s.
        mode: Reference mode ("constant", "nonholonomic", "lateral", "rotation", "stop").
        orientation: The orientation QP solve.
        position: The position QP solve.
        reference_time: Time spent computing references and layouts, in s.
        total_time: Wall time of the whole iteration, in s.
        heading_reference: Trunk yaw target of the first predicted sample, rad
            (true frame, unwrapped near the trunk yaw).
    """

    iteration: int
    time: float
    mode: str
    orientation: SolveRecord
    position: SolveRecord
    reference_time: float
    total_time: float
    heading_reference: float = math.nan


#: Fields of one row of :class:`IterationLog`, in order.
ROW_FIELDS = ("iteration", "time", "mode",
              "orientation_build", "orientation_solve", "orientation_status", "orientation_found",
              "orientation_softened",
              "position_build", "position_solve", "position_status", "position_found", "position_softened",
              "reference_time", "total_time", "heading_reference")


def record_from_row(row: tuple) -> IterationRecord:
    """The :class:`IterationRecord` of one log row (fields as :data:`ROW_FIELDS`)."""
    return IterationRecord(row[0], row[1], row[2], SolveRecord(*row[3:8]), SolveRecord(*row[8:13]),
                           row[13], row[14], row[15])


class IterationLog:
    """The rows of one generator's iterations (one tuple each, fields as :data:`ROW_FIELDS`)."""

    def __init__(self):
        self.rows: list[tuple] = []

    def __len__(self) -> int:
        return len(self.rows)

    def record(self, index: int = -1) -> IterationRecord:
        """The record of iteration row ``index`` (default the last one)."""
        return record_from_row(self.rows[index])

    def records(self, start: int = 0, stop: int | None = None) -> tuple[IterationRecord, ...]:
        """The records of rows ``start .. stop − 1``."""
        return tuple(record_from_row(row) for row in self.rows[start:stop])
