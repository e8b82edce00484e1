"""Accumulates the samples of a closed-loop walk and builds its :class:`~visiwalk.pg.result.WalkResult`."""

from __future__ import annotations

import numpy as np

from visiwalk.maps.types import Footstep, Pose2D, bearing, wrap_angles
from visiwalk.pg.generator import PatternGenerator
from visiwalk.pg.lipm import center_of_pressure, integrate
from visiwalk.pg.parameters import WalkingParameters
from visiwalk.pg.result import WalkResult, WalkStats


class WalkRecorder:
    """State after every MPC iteration, the applied jerks and the sub-segment served.

    The iteration records are the generator's own (:attr:`PatternGenerator.log`),
    from the row it had when the recorder was created.

    Args:
        generator: The generator being run (its initial state is the first sample).
    """

    def __init__(self, generator: PatternGenerator):
        self.generator = generator
        self.states = [self._state()]
        self.jerks: list[tuple[float, float, float]] = []
        self.subsegments: list[int] = []
        self._first_row = len(generator.log)

    def _state(self) -> tuple[float, ...]:
        """``(t, c_x, ċ_x, c̈_x, c_y, ċ_y, c̈_y, θ, θ̇, θ̈)`` now, as floats (stacked by :meth:`result`)."""
        g = self.generator
        return (g.time, *g.com_x.tolist(), *g.com_y.tolist(), *g.trunk.tolist())

    def add(self, subsegment: int) -> None:
        """Record the iteration just run by the generator and the sub-segment it served."""
        self.jerks.append(tuple(self.generator.last_jerk.tolist()))
        self.states.append(self._state())
        self.subsegments.append(subsegment)

    def refresh(self) -> None:
        """Re-record the current sample (the true state was moved by process noise)."""
        self.states[-1] = self._state()

    def result(self, solver: str, *, reached: bool | None = None, subsegments_completed: int = 0,
               samples_outside_field: int = 0, landmarks=None,
               goal_turn_start_s: float | None = None) -> WalkResult:
        """The walk so far.

        Args:
            solver: The QP solver plugin used.
            reached: Whether the final goal was reached (None: no goal).
            subsegments_completed: Sub-goals reached.
            samples_outside_field: Iterations whose estimate lay outside the active field.
            landmarks: One landmark ``(x, y)`` per sub-segment for the largest
                bearing, or None.
            goal_turn_start_s: When the final turn to the goal yaw began, s.
        """
        g = self.generator
        p = g.parameters
        states = np.asarray(self.states)
        jerks = np.asarray(self.jerks).reshape(-1, 3)
        t = states[:, 0]
        h, gravity = p.com_height, p.gravity
        com = np.stack([t, states[:, 1], states[:, 4]], axis=1)
        velocity = np.stack([t, states[:, 2], states[:, 5]], axis=1)
        acceleration = np.stack([t, states[:, 3], states[:, 6]], axis=1)
        cop = np.stack([t, center_of_pressure(states[:, 1], states[:, 3], h, gravity),
                        center_of_pressure(states[:, 4], states[:, 6], h, gravity)], axis=1)
        trunk = np.stack([t, wrap_angles(states[:, 7])], axis=1)
        com_jerk = np.stack([t[:-1], jerks[:, 0], jerks[:, 1]], axis=1)
        com_fine, cop_fine = _interpolate(states, jerks, p)
        subsegment = np.asarray(self.subsegments, dtype=int)
        max_bearing = None
        if landmarks is not None and all(point is not None for point in landmarks):
            sample = np.append(subsegment, subsegment[-1] if len(subsegment) else 0)
            alpha = bearing(com[:, 1:3], trunk[:, 1], np.asarray(landmarks, dtype=float)[sample])
            max_bearing = float(np.max(np.abs(alpha)))
        records = g.log.records(self._first_row)
        totals = np.array([record.total_time for record in records] or [0.0])
        stats = WalkStats(
            reached=reached, subsegments_completed=subsegments_completed,
            samples_outside_field=samples_outside_field,
            softened_solves=int(sum(record.orientation.softened + record.position.softened
                                    for record in records)),
            iteration_median_s=float(np.median(totals)), iteration_p90_s=float(np.percentile(totals, 90)),
            max_abs_bearing_rad=max_bearing, goal_turn_start_s=goal_turn_start_s)
        return WalkResult(
            footsteps=_footsteps(g, float(t[-1])), com=com, cop=cop, com_velocity=velocity,
            com_acceleration=acceleration, com_jerk=com_jerk, trunk_yaw=trunk,
            com_fine=com_fine, cop_fine=cop_fine, iterations=records,
            subsegment=subsegment, parameters=p, solver=solver, stats=stats)


def _interpolate(states: np.ndarray, jerks: np.ndarray, parameters: WalkingParameters):
    """CoM and CoP every control period by exact integration of the constant jerks.

    All samples at once: row ``i`` of each (samples, steps) array is the
    integration over sample ``i`` (the same element operations as one
    :func:`~visiwalk.pg.lipm.integrate` call per sample), flattened sample by sample.
    """
    steps = parameters.interpolation_steps
    local = np.arange(steps) * parameters.control_period
    h, gravity = parameters.com_height, parameters.gravity
    count = len(jerks)
    start = states[:count]
    x = integrate(start[:, 1:4].T[:, :, None], jerks[:, 0][:, None], local)
    y = integrate(start[:, 4:7].T[:, :, None], jerks[:, 1][:, None], local)
    t = start[:, 0][:, None] + local
    com = np.stack([t, x[..., 0], y[..., 0]], axis=-1).reshape(-1, 3)
    cop = np.stack([t, center_of_pressure(x[..., 0], x[..., 2], h, gravity),
                    center_of_pressure(y[..., 0], y[..., 2], h, gravity)], axis=-1).reshape(-1, 3)
    last = states[-1]
    return (np.vstack([com, [[last[0], last[1], last[4]]]]),
            np.vstack([cop, [[last[0], *center_of_pressure(last[[1, 4]], last[[3, 6]], h, gravity)]]]))


def _footsteps(generator: PatternGenerator, end_time: float) -> tuple[Footstep, ...]:
    timeline = generator.timeline
    period = generator.parameters.sampling_period
    steps = []
    for step in sorted(generator.known):
        landing = round(timeline.landing_sample(step) * period, 9)
        if landing > end_time + 1e-9:
            continue
        liftoff = timeline.liftoff_sample(step)
        t_end = end_time if liftoff is None else min(round(liftoff * period, 9), end_time)
        x, y, yaw = generator.known[step]
        steps.append(Footstep(step + 1, timeline.side(step), Pose2D(x, y, yaw), landing, t_end))
    return tuple(steps)
