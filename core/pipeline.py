"""The whole pipeline of :func:`visiwalk.walk` (and ``visiwalk walk``).

    map + (start, goal) ──► planner.global_planner.plan ──► GlobalPlan
        ──► one planner.field.HeadingField per sub-segment
        ──► pg.walk.simulate ──► pg.result.WalkResult
        ──► visiwalk.metrics.walk_metrics ──► Walk

Each stage consumes the previous stage's value; nothing here writes files
except :meth:`Walk.save` and :meth:`Walk.plot`, on request. The options and
the result live in :mod:`visiwalk.walk_settings` (:class:`WalkSettings`) and
:mod:`visiwalk.walk_result` (:class:`Walk`); this module re-exports them.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import os
import time
from collections.abc import Callable
from dataclasses import replace

import numpy as np

from visiwalk.errors import InputError
from visiwalk.maps.io import as_map
from visiwalk.maps.model import Map
from visiwalk.maps.types import FOV, Pose2D
from visiwalk.metrics import sole_polygons, walk_metrics
from visiwalk.pg.obstacles import ObstacleAvoidance
from visiwalk.pg.walk import SimulationSettings, simulate
from visiwalk.planner.field import HeadingField
from visiwalk.planner.field_cache import cached_field
from visiwalk.planner.global_planner import GlobalPlan, plan
from visiwalk.recovery import RecoveryMonitor, turning_rate
from visiwalk.verification import verify
from visiwalk.walk_result import Walk
from visiwalk.walk_settings import (
    FIELD_RESOLUTION,
    LATERAL_WIDTH,
    WalkSettings,
    lateral_band_width,
    robot_walking_parameters,
)

__all__ = [
    "FIELD_MARGIN",
    "FIELD_NODES_MAX",
    "FIELD_RESOLUTION",
    "LATERAL_WIDTH",
    "Walk",
    "WalkSettings",
    "field_extent",
    "fov_half_angle",
    "heading_fields",
    "lateral_band_width",
    "locus_distance_rows",
    "robot_walking_parameters",
    "walk",
]

logger = logging.getLogger(__name__)

#: Largest number of nodes of one heading field (the step grows beyond it).
FIELD_NODES_MAX = 400_000

#: Margin around a sub-segment's path covered by its field, m (plus 3 σ of noise).
FIELD_MARGIN = 1.0


def field_extent(world: Map, subsegment, margin: float) -> tuple[float, float, float, float]:
    """Region ``(xmin, xmax, ymin, ymax)`` covered by a sub-segment's heading field.

    The bounding box of the sub-segment's optimal path grown by ``margin``,
    clipped to the map bounds.
    """
    samples = subsegment.path.sample(0.05)[:, :2]
    low = samples.min(axis=0) - margin
    high = samples.max(axis=0) + margin
    xmin, ymin, xmax, ymax = world.bounds
    return (max(low[0], xmin), min(high[0], xmax), max(low[1], ymin), min(high[1], ymax))


def fov_half_angle(world: Map, settings: WalkSettings) -> float:
    """The FOV half-angle of a walk, rad: the setting, else the map's sensor."""
    return world.sensor.fov_half_angle if settings.fov_half_angle is None else settings.fov_half_angle


def heading_fields(world: Map, global_plan: GlobalPlan, settings: WalkSettings) -> tuple[HeadingField, ...]:
    """One heading field per sub-segment, goal q_s, landmark of the sub-segment.

    Fields come from :func:`visiwalk.planner.field_cache.cached_field` (memory and
    ``$VISIWALK_CACHE_DIR/fields``): equal inputs are computed once.
    """
    fov = FOV.symmetric(fov_half_angle(world, settings))
    margin = FIELD_MARGIN + 3.0 * settings.noise_xy
    fields = []
    for subsegment in global_plan.subsegments:
        extent = field_extent(world, subsegment, margin)
        area = (extent[1] - extent[0]) * (extent[3] - extent[2])
        resolution = max(settings.resolution, math.sqrt(area / FIELD_NODES_MAX) * 1.01)
        fields.append(cached_field(
            goal=subsegment.goal,
            fov=fov,
            landmark=world.landmark(subsegment.landmark).position,
            extent=extent,
            resolution=resolution,
            lateral_width=settings.band_width() if settings.lateral else 0.0,
        ))
    return tuple(fields)


def walk(map_or_path: Map | str | os.PathLike, start, goal, settings: WalkSettings | None = None, *,
         progress: Callable[[str, float], None] | None = None) -> Walk:
    """Plan, build the heading fields and walk closed-loop: what ``visiwalk walk`` does.

    Args:
        map_or_path: The map, or the path of a map file.
        start: Start pose (CoM between the parallel feet), world frame: a
            :class:`~visiwalk.maps.types.Pose2D` or ``(x, y, yaw)``.
        goal: Goal pose, world frame, likewise.
        settings: Walk options (default :class:`WalkSettings`).
        progress: Called with a stage name (``plan``, ``fields``, ``walk``) and
            the fraction of it done.

    Returns:
        The :class:`Walk`.

    Raises:
        MapError: The map file is wrong.
        NoPathError: The planner found no path.
        SolverError: A QP failed even with softened constraints.
    """
    world = as_map(map_or_path)
    settings = WalkSettings() if settings is None else settings
    start, goal = _pose(start, "start"), _pose(goal, "goal")
    report = progress or (lambda stage, fraction: None)
    times = {}
    started = time.perf_counter()
    report("plan", 0.0)
    global_plan = plan(world, start, goal, seed=settings.seed, roadmap_size=settings.roadmap_size)
    times["plan"] = time.perf_counter() - started
    logger.info("stage plan: %.2f s", times["plan"])
    report("fields", 0.0)
    started = time.perf_counter()
    fields = heading_fields(world, global_plan, settings)
    times["fields"] = time.perf_counter() - started
    logger.info("stage fields: %d heading fields, %.2f s", len(fields), times["fields"])
    started = time.perf_counter()
    options = {} if settings.solver is None else {"solver": settings.solver}
    parameters = settings.walking_parameters(world.robot)
    monitor = None
    if settings.recovery:
        def replan(estimate: Pose2D):
            fresh = plan(world, estimate, goal, seed=settings.seed, roadmap_size=settings.roadmap_size)
            return fresh, heading_fields(world, fresh, settings)

        monitor = RecoveryMonitor(world, goal, global_plan, replan,
                                  fov_half_angle=fov_half_angle(world, settings), speed=settings.speed,
                                  yaw_rate=turning_rate(parameters),
                                  approach_radius=settings.approach_radius)
    simulation = SimulationSettings(parameters=parameters, speed=settings.speed,
                                    approach_radius=settings.approach_radius, noise=settings.noise_model(),
                                    max_duration=settings.max_duration, monitor=monitor, **options)
    if settings.avoid_obstacles:
        margin = settings.obstacle_margin_sigmas * settings.noise_xy
        simulation = dataclasses.replace(simulation, obstacles=ObstacleAvoidance.for_map(
            world, simulation.parameters, margin=margin))
    result = simulate(fields, start, simulation, progress=lambda fraction: report("walk", fraction))
    replans = () if monitor is None else tuple(monitor.replans)
    fields = fields + tuple(field for replanned in replans for field in replanned.fields)
    times["walk"] = time.perf_counter() - started
    logger.info("stage walk: %d MPC iterations, %d footsteps, %.2f s", len(result.com) - 1,
                len(result.footsteps), times["walk"])
    landmarks = np.array([field.landmark for field in fields])
    # Iteration k moves the CoM from sample k to k + 1; the last sample keeps the last segment.
    active = np.append(result.subsegment, result.subsegment[-1] if len(result.subsegment) else 0).astype(int)
    soles = sole_polygons(world, result.footsteps)  # built once: clearance and verification
    metrics = walk_metrics(result, goal=goal, landmark_xy=landmarks[active],
                           fov_half_angle=fov_half_angle(world, settings), world=world,
                           locus_distance=locus_distance_rows(result.com, fields, active), soles=soles)
    walked = Walk(world, settings, global_plan, fields, result, metrics, active, times, replans=replans)
    checked = None
    if settings.wholebody:
        from visiwalk.wholebody import check_walk

        report("wholebody", 0.0)
        started = time.perf_counter()
        checked = check_walk(walked.to_json(), settings.robot, world=world)
        times["wholebody"] = time.perf_counter() - started
        logger.info("stage wholebody: %d samples on %s, %d infeasible, %.2f s", checked.samples,
                    checked.robot, checked.infeasible_samples, times["wholebody"])
    verification = verify(world, global_plan, result, metrics, fov_half_angle=fov_half_angle(world, settings),
                          noise_xy=settings.noise_xy, noise_yaw=settings.noise_yaw, wholebody=checked,
                          replans=replans, soles=soles)
    metrics = {**metrics, "landmark_in_fov_promised_fraction": verification.landmark_in_fov_promised_fraction}
    logger.info("verification: %s%s", verification.outcome,
                "".join(f"; {reason}" for reason in verification.reasons))
    return replace(walked, metrics=metrics, wholebody=checked, verification=verification)


def locus_distance_rows(com: np.ndarray, fields, active: np.ndarray) -> np.ndarray:
    """Rows ``[t, d]``: distance (m) of each CoM sample to the rotation locus of its active field.

    Outside a field's grid the nearest node's distance is used.
    """
    distance = np.empty(len(com))
    for index, heading_field in enumerate(fields):
        chosen = active == index
        if np.any(chosen):
            iy, ix = heading_field.nearest_index(com[chosen, 1], com[chosen, 2])
            distance[chosen] = heading_field.locus_distance[iy, ix]
    return np.column_stack([com[:, 0], distance])


def _pose(value, name: str) -> Pose2D:
    """A :class:`Pose2D` from a pose or ``(x, y[, yaw])``; InputError naming ``name`` otherwise."""
    if isinstance(value, Pose2D):
        return value
    try:
        return Pose2D.from_sequence(value)
    except (TypeError, ValueError) as error:
        raise InputError(f"{name} pose: {error}") from None
