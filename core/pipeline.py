"""The whole pipeline of :func:`visiwalk.walk` (and ``visiwalk walk``).

    map + (start, goal) ──► planner.global_planner.plan ──► GlobalPlan
        ──► one planner.field.HeadingField per sub-segment
        ──► pg.walk.simulate ──► pg.result.WalkResult
        ──► visiwalk.metrics.walk_metrics ──► Walk

Each stage consumes the previous stage's value; nothing here writes files
except :meth:`Walk.save` and :meth:`Walk.plot`, on request.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import os
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np

from visiwalk.errors import InputError
from visiwalk.maps.io import as_map
from visiwalk.maps.model import Map
from visiwalk.maps.types import FOV, Pose2D
from visiwalk.metrics import sole_polygons, walk_metrics
from visiwalk.pg.noise import NoiseModel, noise_model
from visiwalk.pg.obstacles import DEFAULT_MARGIN_SIGMAS, ObstacleAvoidance
from visiwalk.pg.parameters import WalkingParameters
from visiwalk.pg.result import WalkResult
from visiwalk.pg.walk import SimulationSettings, simulate
from visiwalk.planner.field import HeadingField
from visiwalk.planner.field_cache import cached_field
from visiwalk.planner.global_planner import DEFAULT_ROADMAP_SIZE, ROADMAP_SIZE_MAX, GlobalPlan, plan
from visiwalk.recovery import RecoveryMonitor, turning_rate
from visiwalk.verification import Verification, verify

logger = logging.getLogger(__name__)

#: Default grid step of the heading fields, m.
FIELD_RESOLUTION = 0.02

#: Default full width of the lateral band around the rotation locus, m.
LATERAL_WIDTH = 0.3

#: Largest number of nodes of one heading field (the step grows beyond it).
FIELD_NODES_MAX = 400_000

#: Margin around a sub-segment's path covered by its field, m (plus 3 σ of noise).
FIELD_MARGIN = 1.0


@dataclass(frozen=True)
class WalkSettings:
    """Options of a walk: everything the result may depend on (all recorded in the walk JSON).

    Attributes:
        seed: Seed of the roadmap and of the noise streams (>= 0).
        roadmap_size: Milestones of the roadmap (built only when needed).
        noise: Kinds of noise combined (:mod:`visiwalk.pg.noise`): measurement
            ``tick`` (white, every control tick: visiwalk 0.1's), ``step``
            (redrawn at every landing), ``ar1`` (correlated, time constant
            ``noise_time_constant``), process ``slip`` (the robot slides at
            every landing) and ``drift`` (the true CoM is pushed every tick).
            A kind whose levels are all zero adds nothing; all zero: no noise.
        noise_xy: Standard deviation of the measurement noise on x and y, m.
        noise_yaw: Standard deviation of the measurement noise on the yaw, rad.
        noise_time_constant: Correlation time of the ``ar1`` noise, s.
        slip_xy: Standard deviation of the slide at a landing, m.
        slip_yaw: Standard deviation of the turn at a landing, rad.
        drift_xy: Standard deviation of the push of the true CoM per tick, m.
        drift_yaw: Standard deviation of the push of the trunk yaw per tick, rad.
        lateral: Use lateral motion near the locus of in-place rotations (Sec. IV).
        lateral_width: Full width of the lateral band, m; None: :func:`lateral_band_width`
            of ``noise_xy`` (at least 4 σ, so that an estimate of a CoM on the locus
            falls inside the band with 95 % probability).
        speed: Walking speed for |v*| = 1, m/s.
        approach_radius: Distance to the final goal (m) below which the field is
            replaced by the approach reference; 0 disables it.
        fov_half_angle: FOV half-angle, rad; None: the map's sensor.
        walking: Overrides of :class:`visiwalk.pg.parameters.WalkingParameters`
            fields as ``(name, value)`` pairs (e.g. ``feet_crossing_max``,
            ``trunk_yaw_rate_max``).
        resolution: Grid step of the heading fields, m.
        solver: QP solver of the pattern generator (None: the default).
        max_duration: Longest simulated walk, s.
        avoid_obstacles: Keep footsteps and CoM in convex free regions
            (:mod:`visiwalk.pg.obstacles`).
        obstacle_margin_sigmas: Under localisation noise, the regions keep
            this many ``noise_xy`` farther from the obstacles (k of the k σ
            margin, see ``docs/regions.md``).
        robot: Robot profile (``biped``, ``talos``, a profile YAML) replacing the
            map's ``robot.profile``: its walking values (sole, feet separation, CoM
            height, hip-yaw window; they replace the map's own) drive the pattern
            generator and the whole-body check. None: the map's profile, if any.
        recovery: Replan from the current estimate when the walk drifts off its plan
            (:mod:`visiwalk.recovery`: free space left, no progress, landmark out of
            view too long); every replanning is listed in :attr:`Walk.replans`.
        wholebody: Check the walk on the robot's whole-body model
            (:func:`visiwalk.wholebody.check_walk`; the map's or ``robot``'s
            profile, else the built-in biped sized from the walking parameters).

    Raises:
        InputError: A value out of its range (the message names the attribute).
    """

    seed: int = 0
    roadmap_size: int = DEFAULT_ROADMAP_SIZE
    noise: tuple[str, ...] = ("tick",)
    noise_xy: float = 0.0
    noise_yaw: float = 0.0
    noise_time_constant: float = 1.0
    slip_xy: float = 0.0
    slip_yaw: float = 0.0
    drift_xy: float = 0.0
    drift_yaw: float = 0.0
    lateral: bool = True
    lateral_width: float | None = None
    speed: float = 0.2
    approach_radius: float = 0.5
    fov_half_angle: float | None = None
    walking: tuple[tuple[str, float], ...] = ()
    resolution: float = FIELD_RESOLUTION
    solver: str | None = None
    max_duration: float = 240.0
    avoid_obstacles: bool = True
    obstacle_margin_sigmas: float = DEFAULT_MARGIN_SIGMAS
    robot: str | None = None
    wholebody: bool = False
    recovery: bool = True

    def __post_init__(self) -> None:
        if not (math.isfinite(self.obstacle_margin_sigmas) and self.obstacle_margin_sigmas >= 0.0):
            raise InputError(f"walk setting obstacle_margin_sigmas must be a finite number >= 0, "
                             f"got {self.obstacle_margin_sigmas}")
        if self.seed < 0:
            raise InputError(f"walk setting seed must be >= 0, got {self.seed}")
        for name, unit in (("noise_xy", "m"), ("noise_yaw", "rad"), ("slip_xy", "m"), ("slip_yaw", "rad"),
                           ("drift_xy", "m"), ("drift_yaw", "rad"), ("noise_time_constant", "s")):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise InputError(f"walk setting {name} must be a finite number >= 0 {unit}, got {value}")
        try:
            self.noise_model()
        except InputError as error:
            raise InputError(f"walk setting noise: {error}") from None
        if not (self.lateral_width is None
                or (math.isfinite(self.lateral_width) and self.lateral_width >= 0.0)):
            raise InputError(f"walk setting lateral_width must be a finite number >= 0 m, "
                             f"got {self.lateral_width}")
        if not (math.isfinite(self.approach_radius) and self.approach_radius >= 0.0):
            raise InputError(f"walk setting approach_radius must be a finite number >= 0 m, "
                             f"got {self.approach_radius}")
        if self.fov_half_angle is not None and not 0.0 < self.fov_half_angle < math.pi:
            raise InputError(f"walk setting fov_half_angle must lie in (0, pi) rad, "
                             f"got {self.fov_half_angle}")
        self.walking_parameters()  # InputError for an unknown or bad generator parameter
        if not (math.isfinite(self.speed) and 0.0 < self.speed <= 1.0):
            raise InputError(f"walk setting speed must be in (0, 1] m/s, got {self.speed}")
        if not (math.isfinite(self.resolution) and self.resolution > 0.0):
            raise InputError(f"walk setting resolution must be > 0 m, got {self.resolution}")
        if not 1 <= self.roadmap_size <= ROADMAP_SIZE_MAX:
            raise InputError(f"walk setting roadmap_size must be in [1, {ROADMAP_SIZE_MAX}], "
                             f"got {self.roadmap_size}")
        if not (math.isfinite(self.max_duration) and self.max_duration > 0.0):
            raise InputError(f"walk setting max_duration must be > 0 s, got {self.max_duration}")


    def noise_model(self) -> NoiseModel | None:
        """The :class:`visiwalk.pg.noise.NoiseModel` of these settings (None: no noise at all)."""
        model = noise_model(self.noise, sigma_xy=self.noise_xy, sigma_yaw=self.noise_yaw,
                            time_constant=self.noise_time_constant, slip_xy=self.slip_xy,
                            slip_yaw=self.slip_yaw, drift_xy=self.drift_xy, drift_yaw=self.drift_yaw,
                            seed=self.seed)
        if model.is_noiseless:
            return None
        # components whose levels are all zero draw nothing that matters: leave them out
        active = tuple(c for c in model.components if c.sigma_xy > 0.0 or c.sigma_yaw > 0.0)
        return NoiseModel(active, self.seed)

    @property
    def noisy(self) -> bool:
        """Whether any noise level is non-zero."""
        return self.noise_model() is not None

    def noise_label(self) -> str:
        """Short text of the noise, e.g. ``tick 0.2 m / 10° + drift 0.01 m``, or ``none``."""
        model = self.noise_model()
        if model is None:
            return "none"
        parts = []
        for component in model.components:
            text = f"{component.kind} {component.sigma_xy:g} m"
            if component.sigma_yaw:
                text += f" / {math.degrees(component.sigma_yaw):g}°"
            if component.kind == "ar1":
                text += f", τ {self.noise_time_constant:g} s"
            parts.append(text)
        return " + ".join(parts)

    def band_width(self) -> float:
        """Full width of the lateral band, m (``lateral_width`` or its noise-based default)."""
        return lateral_band_width(self.noise_xy) if self.lateral_width is None else self.lateral_width

    def walking_parameters(self, robot=None) -> WalkingParameters:
        """The pattern generator's parameters with ``walking`` applied.

        Args:
            robot: The map's :class:`~visiwalk.maps.model.RobotSpec`: its values,
                filled from its profile or :attr:`robot` (:func:`robot_walking_parameters`),
                replace the defaults. None: the defaults.
        """
        names = {f.name for f in dataclasses.fields(WalkingParameters)}
        changes = {}
        for name, value in self.walking:
            if name not in names:
                raise InputError(f"walk setting walking: unknown generator parameter {name!r}")
            changes[name] = value
        try:
            if robot is None:
                return WalkingParameters(**changes)
            return robot_walking_parameters(robot, self.robot, **changes)
        except (TypeError, ValueError) as error:
            raise InputError(f"walk setting walking: {error}") from None

    def describe(self) -> dict:
        """Every setting, JSON-ready (what the walk JSON records under ``settings``)."""
        document = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        document["noise"] = list(self.noise)
        document["walking"] = {name: value for name, value in self.walking}
        document["lateral_band_width"] = self.band_width()
        model = self.noise_model()
        document["noise_model"] = None if model is None else model.describe()
        return document


def lateral_band_width(noise_xy: float) -> float:
    """Default full width of the lateral band for a measurement noise ``noise_xy`` (m).

    A CoM on the locus is estimated within ±1.96 σ of it (perpendicular to
    the locus) with 95 % probability: the band's half width is 2 σ, its full
    width 4 σ, and never below :data:`LATERAL_WIDTH`.
    """
    return max(LATERAL_WIDTH, 4.0 * noise_xy)


@dataclass(frozen=True, eq=False)
class Walk:
    """Everything a walk produced: what :func:`walk` returns.

    Attributes:
        map: The map walked on.
        settings: The walk options.
        plan: The global plan.
        fields: One heading field per sub-segment.
        result: The closed-loop walk (footsteps, CoM, CoP, trunk yaw, timings).
        metrics: Walk metrics (:mod:`visiwalk.metrics`).
        active_segment: ``(n,)`` sub-segment active at each CoM sample.
        stage_times: Wall time of each stage, s (``plan``, ``fields``, ``walk``,
            ``wholebody`` when checked).
        wholebody: The whole-body report (:class:`visiwalk.wholebody.WholeBodyReport`)
            when ``settings.wholebody``, else None.
        replans: The replannings of the walk (:class:`visiwalk.recovery.Replan`), in order;
            ``fields`` holds the first plan's fields, then each new plan's.
        verification: The independent check of the walk
            (:class:`visiwalk.verification.Verification`): ``outcome`` and its reasons.
    """

    map: Map = field(repr=False)
    settings: WalkSettings
    plan: GlobalPlan = field(repr=False)
    fields: tuple[HeadingField, ...] = field(repr=False)
    result: WalkResult = field(repr=False)
    metrics: dict
    active_segment: np.ndarray = field(repr=False)
    stage_times: dict
    wholebody: object = field(default=None, repr=False)
    verification: Verification | None = None
    replans: tuple = ()

    @property
    def outcome(self) -> str:
        """``reached``, ``collided``, ``missed``, ``lost_view`` or ``infeasible``.

        Decided by :func:`visiwalk.verification.verify` from the walk's arrays.
        """
        return "reached" if self.verification is None else self.verification.outcome

    @property
    def outcome_reasons(self) -> tuple[str, ...]:
        """Why the walk is not ``reached`` (one sentence per failed check)."""
        return () if self.verification is None else self.verification.reasons

    def subsegments(self) -> tuple:
        """The sub-segments walked, in the order of :attr:`fields`: the first plan's, then each replan's."""
        return tuple(self.plan.subsegments) + tuple(
            segment for replanned in self.replans if replanned.plan is not None
            for segment in replanned.plan.subsegments)

    @property
    def start(self) -> Pose2D:
        """Start pose of the walk."""
        return self.plan.start

    @property
    def goal(self) -> Pose2D:
        """Goal pose of the walk."""
        return self.plan.goal

    def to_json(self) -> dict:
        """The JSON document ``visiwalk walk`` writes (:func:`visiwalk.results.walk_document`)."""
        from visiwalk.results import walk_document

        return walk_document(self)

    def save(self, path: str | os.PathLike) -> None:
        """Write :meth:`to_json` to a ``.json`` file atomically (:mod:`visiwalk.output`).

        Raises:
            InputError: The folder is missing or the file cannot be written.
        """
        from visiwalk.output import json_bytes, write_file

        write_file(path, json_bytes(self.to_json()))

    def plot(self, path: str | os.PathLike, *, velocities: bool = False, title: str | None = None) -> None:
        """Write a figure of the walk (``.png``, ``.svg`` or ``.pdf``, after the suffix).

        Args:
            path: The figure file.
            velocities: The velocity profiles (``visiwalk walk --plot-velocities``)
                instead of the top view (``--plot``).
            title: Figure title (default: the map and the walk options).

        Raises:
            InputError: Another suffix, or the file cannot be written.
        """
        from visiwalk.cli.walk_plot import velocity_figure, walk_figure
        from visiwalk.output import figure_bytes, write_file

        title = self.title() if title is None else title
        if velocities:
            figure = velocity_figure(self, title=title)
        else:
            figure = walk_figure(self.map, self, title=title, lateral=self.settings.lateral)
        write_file(path, figure_bytes(figure, path))

    def title(self) -> str:
        """Short description for figures: the map, the field kind and the noise."""
        settings = self.settings
        text = f"{self.map.name}: {'lateral' if settings.lateral else 'non-holonomic'} field"
        if settings.noisy:
            text += f", noise {settings.noise_label()}"
        return text

    def summary(self) -> str:
        """One line: outcome, steps, time, path, final position and yaw error, clearance, time in view."""
        metrics = self.metrics
        clearance = metrics["min_clearance_m"]
        verification = self.verification
        com_clearance = None if verification is None else verification.com_clearance_m
        clearance_text = ("no obstacles" if clearance is None else
                          f"clearance soles {clearance:.3f} m"
                          + ("" if com_clearance is None else
                             f", CoM {com_clearance - verification.robot_radius_m:+.3f} m beyond the radius"))
        return (
            f"{self.outcome}: {metrics['steps']} steps, {metrics['walking_time_s']:.1f} s, CoM path "
            f"{metrics['path_length_m']:.2f} m (plan {self.plan.length:.2f} m, "
            f"{len(self.plan.subsegments)} sub-segments), final error "
            f"{metrics['final_position_error_m']:.3f} m / {metrics['final_yaw_error_rad']:.3f} rad, "
            f"{clearance_text}, landmark in FOV "
            f"{100 * metrics['landmark_in_fov_fraction']:.1f} % of {metrics['walking_time_s']:.1f} s"
            + ("" if verification is None else
               f" ({100 * verification.landmark_in_fov_promised_fraction:.1f} % where the plan keeps it in "
               f"view, {100 * verification.view_promised_fraction:.0f} % of the walk)")
            + f", in-place rotations {metrics['in_place_rotations']}, peak foot yaw rate "
            f"{math.degrees(metrics['peak_foot_yaw_rate_rad_s']):.1f} °/s"
        )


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


def robot_walking_parameters(robot, profile: str | None = None, **overrides) -> WalkingParameters:
    """The pattern generator's parameters for a map's robot.

    Args:
        robot: The map's :class:`~visiwalk.maps.model.RobotSpec`.
        profile: A robot profile replacing ``robot.profile`` (None: keep it); its
            values also replace those the map gives explicitly (the map's sole
            sizes were written for the map's own robot).
        **overrides: ``WalkingParameters`` fields set last (e.g. ``feet_crossing_max``).

    Returns:
        ``WalkingParameters.from_robot`` of the robot, after filling the values
        the map does not give from its profile (:func:`visiwalk.wholebody.resolve_robot`;
        pinocchio is imported only when there is a profile), then the overrides.

    Raises:
        WholeBodyError: The profile cannot be loaded.
    """
    if profile:  # a profile chosen for this walk replaces every value it supplies, even the map's own
        robot = replace(robot, profile=profile, explicit=())
    if getattr(robot, "profile", ""):
        from visiwalk.wholebody import resolve_robot

        robot = resolve_robot(robot)
    return WalkingParameters.from_robot(robot, **overrides)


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
