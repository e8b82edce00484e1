"""The whole pipeline of ``visiwalk walk``: global plan, heading fields, closed-loop MPC.

    map + (start, goal) ──► planner.global_planner.plan ──► GlobalPlan
        ──► one planner.field.HeadingField per sub-segment
        ──► pg.walk.simulate ──► WalkResult (+ walk metrics)

Each stage consumes the previous stage's value; nothing here does I/O.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from visiwalk.cli.common import MAX_ROADMAP_SIZE
from visiwalk.cli.metrics import walk_metrics
from visiwalk.errors import InputError
from visiwalk.maps import Map, Pose2D
from visiwalk.maps.types import FOV
from visiwalk.pg.noise import LocalizationNoise
from visiwalk.pg.obstacles import DEFAULT_MARGIN_SIGMAS, ObstacleAvoidance
from visiwalk.pg.result import WalkResult
from visiwalk.pg.walk import SimulationSettings, simulate
from visiwalk.planner.field import HeadingField
from visiwalk.planner.global_planner import DEFAULT_ROADMAP_SIZE, GlobalPlan, plan

#: Default grid step of the heading fields, m.
FIELD_RESOLUTION = 0.02

#: Default full width of the lateral band around the rotation locus, m.
LATERAL_WIDTH = 0.3

#: Largest number of nodes of one heading field (the step grows beyond it).
FIELD_NODES_MAX = 400_000

#: Margin around a sub-segment's path covered by its field, m (plus 3 σ of noise).
FIELD_MARGIN = 1.0

#: Metrics of the generator that the walk metrics do not already define.
GENERATOR_METRICS = ("reached", "subsegments_completed", "softened_solves", "iteration_median_s",
                     "iteration_p90_s", "max_abs_bearing_rad")


@dataclass(frozen=True)
class WalkSettings:
    """Options of a walk (the ``visiwalk walk`` flags).

    Attributes:
        seed: Seed of the roadmap and of the localisation noise.
        roadmap_size: Milestones of the roadmap (built only when needed).
        noise_xy: Standard deviation of the localisation noise on x and y, m.
        noise_yaw: Standard deviation of the localisation noise on the yaw, rad.
        lateral: Use lateral motion near the locus of in-place rotations (Sec. IV).
        lateral_width: Full width of the lateral band, m.
        speed: Walking speed for |v*| = 1, m/s.
        resolution: Grid step of the heading fields, m.
        solver: QP solver of the pattern generator.
        max_duration: Longest simulated walk, s.
        avoid_obstacles: Keep footsteps and CoM in convex free regions
            (:mod:`visiwalk.pg.obstacles`).
        obstacle_margin_sigmas: Under localisation noise, the regions keep
            this many ``noise_xy`` farther from the obstacles (k of the k σ
            margin, see ``docs/regions.md``).
    """

    seed: int = 0
    roadmap_size: int = DEFAULT_ROADMAP_SIZE
    noise_xy: float = 0.0
    noise_yaw: float = 0.0
    lateral: bool = True
    lateral_width: float = LATERAL_WIDTH
    speed: float = 0.2
    resolution: float = FIELD_RESOLUTION
    solver: str | None = None
    max_duration: float = 240.0
    avoid_obstacles: bool = True
    obstacle_margin_sigmas: float = DEFAULT_MARGIN_SIGMAS

    def __post_init__(self) -> None:
        for name in ("noise_xy", "noise_yaw"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise InputError(f"--{name.replace('_', '-')} must be >= 0, got {value}")
        if not (math.isfinite(self.lateral_width) and self.lateral_width >= 0.0):
            raise InputError(f"--lateral-width must be a finite number >= 0 m, got {self.lateral_width}")
        if not (math.isfinite(self.speed) and 0.0 < self.speed <= 1.0):
            raise InputError(f"--speed must be in (0, 1] m/s, got {self.speed}")
        if not (math.isfinite(self.resolution) and self.resolution > 0.0):
            raise InputError(f"field resolution must be > 0 m, got {self.resolution}")
        if not 1 <= self.roadmap_size <= MAX_ROADMAP_SIZE:
            raise InputError(f"--roadmap-size must be in [1, {MAX_ROADMAP_SIZE}], got {self.roadmap_size}")


@dataclass(frozen=True)
class WalkOutcome:
    """Everything a walk produced.

    Attributes:
        plan: The global plan.
        fields: One heading field per sub-segment.
        result: The closed-loop walk.
        metrics: Walk metrics (:mod:`visiwalk.cli.metrics`) and generator metrics.
        active_segment: ``(n,)`` sub-segment active at each CoM sample.
        stage_times: Wall time of each stage, s (``plan``, ``fields``, ``walk``).
    """

    plan: GlobalPlan
    fields: tuple[HeadingField, ...]
    result: WalkResult
    metrics: dict
    active_segment: np.ndarray
    stage_times: dict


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


def heading_fields(world: Map, global_plan: GlobalPlan, settings: WalkSettings) -> tuple[HeadingField, ...]:
    """One heading field per sub-segment, goal q_s, landmark of the sub-segment."""
    fov = FOV.symmetric(world.sensor.fov_half_angle)
    margin = FIELD_MARGIN + 3.0 * settings.noise_xy
    fields = []
    for subsegment in global_plan.subsegments:
        extent = field_extent(world, subsegment, margin)
        area = (extent[1] - extent[0]) * (extent[3] - extent[2])
        resolution = max(settings.resolution, math.sqrt(area / FIELD_NODES_MAX) * 1.01)
        fields.append(HeadingField.compute(
            goal=subsegment.goal,
            fov=fov,
            landmark=world.landmark(subsegment.landmark).position,
            extent=extent,
            resolution=resolution,
            lateral_width=settings.lateral_width if settings.lateral else 0.0,
        ))
    return tuple(fields)


def run_walk(world: Map, start: Pose2D, goal: Pose2D, settings: WalkSettings = WalkSettings(), *,
             progress: Callable[[str, float], None] | None = None) -> WalkOutcome:
    """Plan, build the heading fields and walk closed-loop.

    Args:
        world: The map.
        start: Start pose (CoM between the parallel feet), world frame.
        goal: Goal pose, world frame.
        settings: Walk options.
        progress: Called with a stage name and its fraction done.

    Returns:
        The :class:`WalkOutcome`.

    Raises:
        NoPathError: The planner found no path (exit code 3).
        SolverError: A QP failed even with softened constraints.
    """
    report = progress or (lambda stage, fraction: None)
    times = {}
    started = time.perf_counter()
    report("plan", 0.0)
    global_plan = plan(world, start, goal, seed=settings.seed, roadmap_size=settings.roadmap_size)
    times["plan"] = time.perf_counter() - started
    report("fields", 0.0)
    started = time.perf_counter()
    fields = heading_fields(world, global_plan, settings)
    times["fields"] = time.perf_counter() - started
    noise = None
    if settings.noise_xy > 0.0 or settings.noise_yaw > 0.0:
        noise = LocalizationNoise(settings.noise_xy, settings.noise_yaw, settings.seed)
    started = time.perf_counter()
    options = {} if settings.solver is None else {"solver": settings.solver}
    simulation = SimulationSettings(speed=settings.speed, noise=noise, max_duration=settings.max_duration,
                                    **options)
    if settings.avoid_obstacles:
        margin = settings.obstacle_margin_sigmas * settings.noise_xy
        simulation = dataclasses.replace(simulation, obstacles=ObstacleAvoidance.for_map(
            world, simulation.parameters, margin=margin))
    result = simulate(fields, start, simulation, progress=lambda fraction: report("walk", fraction))
    times["walk"] = time.perf_counter() - started
    landmarks = np.array([field.landmark for field in fields])
    # Iteration k moves the CoM from sample k to k + 1; the last sample keeps the last segment.
    active = np.append(result.subsegment, result.subsegment[-1] if len(result.subsegment) else 0).astype(int)
    metrics = walk_metrics(
        result.footsteps,
        result.com,
        result.trunk_yaw,
        goal=goal,
        landmark_xy=landmarks[active],
        fov_half_angle=world.sensor.fov_half_angle,
        world=world,
    )
    stats = result.stats.as_dict()
    metrics.update({key: stats[key] for key in GENERATOR_METRICS})
    return WalkOutcome(global_plan, fields, result, metrics, active, times)
