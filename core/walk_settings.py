"""The options of a walk: :class:`WalkSettings` (what :func:`visiwalk.walk` takes).

Every value a walk's result may depend on is a field of :class:`WalkSettings`,
checked when it is made (:class:`visiwalk.errors.InputError` naming the
field) and recorded in the walk JSON (:meth:`WalkSettings.describe`). The
pattern generator's parameters of a walk come from the map's robot and the
``walking`` overrides (:meth:`WalkSettings.walking_parameters`,
:func:`robot_walking_parameters`). :mod:`visiwalk.pipeline` re-exports these names.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, replace

from visiwalk.errors import InputError
from visiwalk.pg.noise import NoiseModel, noise_model
from visiwalk.pg.parameters import DEFAULT_MARGIN_SIGMAS, WalkingParameters
from visiwalk.planner.limits import DEFAULT_ROADMAP_SIZE, ROADMAP_SIZE_MAX

#: Default grid step of the heading fields, m.
FIELD_RESOLUTION = 0.02

#: Default full width of the lateral band around the rotation locus, m.
LATERAL_WIDTH = 0.3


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
            view too long); every replanning is listed in :attr:`visiwalk.walk_result.Walk.replans`.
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
