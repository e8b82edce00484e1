"""What a simulated walk produces: footsteps, sampled trajectories and the generator's own facts."""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from visiwalk.maps.types import Footstep
from visiwalk.pg.generator import IterationRecord
from visiwalk.pg.parameters import WalkingParameters


@dataclass(frozen=True)
class WalkStats:
    """Facts only the pattern generator knows (the walk metrics are computed from the arrays).

    Attributes:
        reached: Whether the stop was triggered at the final goal (None for a
            constant-reference walk, which has no goal).
        subsegments_completed: Sub-goals reached, the final goal included (0 for
            a constant-reference walk).
        samples_outside_field: MPC iterations whose estimate lay outside the active field.
        softened_solves: QP solves that needed softened constraints.
        iteration_median_s: Median wall time of one MPC iteration, in s.
        iteration_p90_s: 90th percentile of the iteration time, in s.
        max_abs_bearing_rad: Largest |bearing| of the active landmark from the
            trunk over the CoM samples, in rad (None without a landmark).
        goal_turn_start_s: Time the final turn on the spot to the goal yaw
            began, in s (None if the walk never turned at the goal). From then on
            the landmark is released when the goal yaw cannot see it.
    """

    reached: bool | None
    subsegments_completed: int
    samples_outside_field: int
    softened_solves: int
    iteration_median_s: float
    iteration_p90_s: float
    max_abs_bearing_rad: float | None = None
    goal_turn_start_s: float | None = None

    def as_dict(self) -> dict:
        """The facts as a JSON-ready dict (field names as keys)."""
        return asdict(self)


@dataclass(frozen=True)
class WalkResult:
    """A simulated walk, world frame, SI units.

    Attributes:
        footsteps: Every foot placement in order (initial feet first).
        com: (n, 3) rows ``[t, x, y]`` at every sample ``T``.
        cop: (n, 3) rows ``[t, x, y]`` of ``c − (h/g) c̈`` at every sample.
        com_velocity: (n, 3) rows ``[t, ẋ, ẏ]``.
        com_acceleration: (n, 3) rows ``[t, ẍ, ÿ]``.
        com_jerk: (n − 1, 3) rows ``[t, x⃛, y⃛]``, jerk applied on ``[t, t + T)``.
        trunk_yaw: (n, 2) rows ``[t, yaw]``, yaw wrapped to [−π, π).
        com_fine: CoM rows ``[t, x, y]`` every control period (5 ms).
        cop_fine: CoP rows ``[t, x, y]`` every control period.
        iterations: Per-iteration record (timings, statuses, reference mode).
        subsegment: (n − 1,) index of the sub-segment active at each iteration.
        parameters: The walking parameters used.
        solver: The QP solver plugin used.
        stats: The generator's facts (:class:`WalkStats`).
    """

    footsteps: tuple[Footstep, ...]
    com: np.ndarray
    cop: np.ndarray
    com_velocity: np.ndarray
    com_acceleration: np.ndarray
    com_jerk: np.ndarray
    trunk_yaw: np.ndarray
    com_fine: np.ndarray
    cop_fine: np.ndarray
    iterations: tuple[IterationRecord, ...]
    subsegment: np.ndarray
    parameters: WalkingParameters
    solver: str
    stats: WalkStats

    def __post_init__(self) -> None:
        for name in ("com", "cop", "com_velocity", "com_acceleration", "com_jerk", "trunk_yaw",
                     "com_fine", "cop_fine"):
            if not np.all(np.isfinite(getattr(self, name))):
                raise ValueError(f"internal error: non-finite values in WalkResult.{name}")

    def to_json(self) -> dict:
        """The JSON document ``visiwalk pg`` writes (:func:`visiwalk.results.walk_result_to_json`)."""
        from visiwalk.results import walk_result_to_json

        return walk_result_to_json(self)

    def save(self, path) -> None:
        """Write :meth:`to_json` to a ``.json`` file atomically (:mod:`visiwalk.output`)."""
        from visiwalk.output import json_bytes, write_file

        write_file(path, json_bytes(self.to_json()))

    def plot(self, path, *, title: str | None = None) -> None:
        """Write the figure of ``visiwalk pg --plot`` (top view and velocities; png, svg or pdf)."""
        from visiwalk.cli.pg_plot import walk_figure
        from visiwalk.output import figure_bytes, write_file

        write_file(path, figure_bytes(walk_figure(self, title=title), path))

    @property
    def sample_subsegment(self) -> np.ndarray:
        """(n,) sub-segment active at each CoM sample (the last sample keeps the last one)."""
        last = self.subsegment[-1] if len(self.subsegment) else 0
        return np.append(self.subsegment, last).astype(int)
