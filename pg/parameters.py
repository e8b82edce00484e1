"""Parameters of the walking pattern generator (HRP-2 defaults of the LAAS lineage)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from visiwalk.maps.model import RobotSpec

#: Default k of the localisation margin ``k σ`` of the obstacle regions (``visiwalk.pg.obstacles``).
DEFAULT_MARGIN_SIGMAS = 1.0


@dataclass(frozen=True)
class WalkingParameters:
    """Everything the pattern generator needs, in SI units.

    Defaults are the HRP-2 values of jrl-walkgen / nmpc_walkgen (see
    ``docs/mpc.md``). Override with :meth:`with_changes` or keyword arguments.

    Attributes:
        sampling_period: MPC sampling period ``T`` in s.
        horizon: Number of predicted samples ``N``.
        com_height: Constant CoM height ``h`` in m.
        gravity: ``g`` in m/s².
        step_period: Duration of one single-support phase in s (a multiple of ``T``).
        initial_double_support: Double-support duration before the first step, in s.
        final_double_support: Double-support duration kept after the closing step, in s.
        control_period: Interpolation period of the output trajectories, in s.
        foot_length: Sole size along the foot x axis, in m (the map's ``robot.foot_length``).
        foot_width: Sole size along the foot y axis, in m (``robot.foot_width``).
        cop_margin_x: Security margin removed from each end of the sole along x, in m.
        cop_margin_y: Security margin removed from each side of the sole along y, in m.
        foot_separation: Lateral distance between the foot centres in double support, in m
            (``robot.foot_separation``).
        reachability_x: Vertices x (m) of the polygon where a right foot may land,
            in the frame of the left support foot (mirrored in y for a left foot).
        reachability_y: Vertices y (m) of the same polygon, counter-clockwise order.
        freeze_samples: A footstep is frozen once it lands in fewer than this many samples.
        velocity_weight: ``α``, weight of the CoM velocity tracking.
        average_velocity_weight: Weight of the error of the *mean* CoM velocity over
            the horizon (nmpc_walkgen's ``b`` term, 0 there). With the
            instantaneous term alone the lateral sway dominates and sideways
            references are barely followed (mean 0.012 m/s for 0.1 m/s); 5
            gives 0.105 m/s (0.052 for 0.05), keeps 0.2 m/s forward within
            0.3 %, and the paper-scene walk takes 35 s instead of 43 s with 5
            instead of 15 lateral/non-holonomic switches. 0 is the plain
            Herdt cost.
        cop_weight: ``β``, weight of the CoP centring on the support foot.
        stance_cop_weight: ``β`` on the samples of the final double support
            once a stop is requested: centring the CoP there makes the last
            free footstep land under the CoM and the CoM come to rest above the
            middle of the stance instead of at its border.
        jerk_weight: ``γ``, weight of the CoM jerk.
        objective_scale: Factor applied to the whole position objective (conditioning).
        trunk_yaw_weight: Weight of the trunk yaw tracking (orientation QP).
        feet_yaw_weight: Weight of the support-foot yaw tracking (orientation QP).
        yaw_jerk_weight: Weight of the trunk yaw jerk (orientation QP).
        orientation_objective_scale: Factor applied to the orientation objective.
        feet_crossing_max: Largest *crossing* (toe-in) yaw of a footstep relative to
            the previous foot, in rad (the 5° "upper crossing angle" of the LAAS
            generators): a left foot turns at most this much clockwise of the right
            foot before it, a right foot at most this much counter-clockwise of the
            left. The map's ``robot.feet_crossing_max``.
        hip_yaw_min: Smallest (foot yaw − trunk yaw) of the left foot, in rad; mirrored
            (trunk yaw − foot yaw) for the right foot (``robot.hip_yaw_min``).
        hip_yaw_max: Largest (foot yaw − trunk yaw) of the left foot, in rad; mirrored
            (``robot.hip_yaw_max``).
        hip_yaw_rate_max: Largest hip-yaw speed of the swing, in rad/s
            (``robot.hip_yaw_rate_max``): opening the feet (toe-out) is bounded by
            what the hip turns during one swing, ``hip_yaw_rate_max × step_period``,
            and by the hip range (see :attr:`feet_opening_max`). HRP-2's hip-yaw
            joint is faster; 0.4 rad/s is the budget of a walking generator that
            also keeps the landmark in view (0.32 rad per 0.8 s step, a turn of
            0.41 rad per stride on the spot instead of 0.18 with a symmetric 5°).
        hip_limits_both_legs: Keep the trunk within the hip range of both legs at
            every sample, i.e. the intersection ``[max(min, −max), min(max, −min)]``
            relative to the support foot (consecutive footstep yaws differ by at most
            :attr:`feet_yaw_step_max`). With False only the support leg's window applies;
            it alternates every step by ``max + min`` (15°), and a trunk pinned
            against it (feet lagging a fast heading change) swings at the rate
            limit at every step.
        trunk_yaw_rate_max: Largest |trunk yaw rate|, in rad/s.
        trunk_yaw_acceleration_max: Largest |trunk yaw acceleration|, in rad/s². The
            acceleration is piecewise linear, so this bounds it between samples too and
            keeps the rate from bulging past ``trunk_yaw_rate_max`` within a sample.
        fov_margin: The trunk keeps the landmark at least this far inside the FOV, in rad.
        softening_weight: Penalty (relative to the scaled objective) on constraint
            violations when a failed QP is re-solved with softened constraints.
    """

    sampling_period: float = 0.1
    horizon: int = 16
    com_height: float = 0.814
    gravity: float = 9.81
    step_period: float = 0.8
    initial_double_support: float = 0.8
    final_double_support: float = 1.6
    control_period: float = 0.005
    foot_length: float = 0.2172
    foot_width: float = 0.138
    cop_margin_x: float = 0.04
    cop_margin_y: float = 0.04
    foot_separation: float = 0.2
    reachability_x: tuple[float, ...] = field(default=(-0.28, -0.2, 0.0, 0.2, 0.28))
    reachability_y: tuple[float, ...] = field(default=(-0.2, -0.3, -0.4, -0.3, -0.2))
    freeze_samples: int = 3
    velocity_weight: float = 1.0
    average_velocity_weight: float = 5.0
    cop_weight: float = 1e-6
    stance_cop_weight: float = 1.0
    jerk_weight: float = 1e-5
    objective_scale: float = 1e5
    trunk_yaw_weight: float = 1.0
    feet_yaw_weight: float = 1.0
    yaw_jerk_weight: float = 1e-5
    orientation_objective_scale: float = 1e3
    feet_crossing_max: float = 0.09
    hip_yaw_min: float = math.radians(-30.0)
    hip_yaw_max: float = math.radians(45.0)
    hip_yaw_rate_max: float = 0.4
    hip_limits_both_legs: bool = True
    trunk_yaw_rate_max: float = 0.5
    trunk_yaw_acceleration_max: float = 5.0
    fov_margin: float = math.radians(3.0)
    softening_weight: float = 1e4

    def __post_init__(self) -> None:
        positive = ("sampling_period", "com_height", "gravity", "step_period", "control_period",
                    "cop_weight", "stance_cop_weight", "jerk_weight", "yaw_jerk_weight",
                    "trunk_yaw_weight", "feet_yaw_weight",
                    "foot_length", "foot_width", "foot_separation", "objective_scale",
                    "orientation_objective_scale", "feet_crossing_max", "hip_yaw_rate_max",
                    "trunk_yaw_rate_max", "trunk_yaw_acceleration_max")
        for name in positive:
            if not getattr(self, name) > 0.0:
                raise ValueError(f"WalkingParameters.{name} must be > 0, got {getattr(self, name)}")
        if self.horizon < 2:
            raise ValueError("WalkingParameters.horizon must be >= 2")
        for name in ("step_period", "initial_double_support", "final_double_support"):
            ratio = getattr(self, name) / self.sampling_period
            if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
                raise ValueError(f"WalkingParameters.{name} must be a positive multiple of "
                                 f"sampling_period ({self.sampling_period} s)")
        if self.horizon > 2 * self.step_samples:
            raise ValueError("the horizon may preview at most two future footsteps "
                             "(horizon <= 2 * step_period / sampling_period)")
        interpolation = self.sampling_period / self.control_period
        if abs(interpolation - round(interpolation)) > 1e-9:
            raise ValueError("sampling_period must be a multiple of control_period")
        if 2.0 * self.cop_margin_x >= self.foot_length or 2.0 * self.cop_margin_y >= self.foot_width:
            raise ValueError("CoP margins leave no room in the sole")
        if len(self.reachability_x) != len(self.reachability_y) or len(self.reachability_x) < 3:
            raise ValueError("reachability_x and reachability_y need the same length >= 3")
        if not self.hip_yaw_min < 0.0 < self.hip_yaw_max:
            raise ValueError("hip_yaw_min < 0 < hip_yaw_max is required")
        if not 0 <= self.freeze_samples <= self.step_samples:
            raise ValueError("freeze_samples must lie in [0, step samples]")

    @property
    def step_samples(self) -> int:
        """Samples per single-support phase."""
        return round(self.step_period / self.sampling_period)

    @property
    def initial_double_support_samples(self) -> int:
        """Samples of double support before the first step."""
        return round(self.initial_double_support / self.sampling_period)

    @property
    def final_double_support_samples(self) -> int:
        """Samples of double support kept after the closing step."""
        return round(self.final_double_support / self.sampling_period)

    @property
    def interpolation_steps(self) -> int:
        """Control periods per sampling period."""
        return round(self.sampling_period / self.control_period)

    @property
    def feet_opening_max(self) -> float:
        """Largest opening (toe-out) yaw of a footstep relative to the previous foot, in rad.

        What the hip turns in one swing at :attr:`hip_yaw_rate_max`, and at most
        the narrower side of the hip range ``min(hip_yaw_max, −hip_yaw_min)`` (the
        trunk must stay within both legs' windows).
        """
        return min(self.hip_yaw_rate_max * self.step_period, self.hip_yaw_max, -self.hip_yaw_min)

    @property
    def feet_yaw_step_max(self) -> float:
        """Largest |yaw change| between consecutive footsteps, either way, in rad."""
        return max(self.feet_opening_max, self.feet_crossing_max)

    def feet_yaw_bounds(self, side: str) -> tuple[float, float]:
        """Bounds (rad) of a footstep's yaw minus the previous foot's, for a foot of ``side``.

        Toe-in (crossing) is bounded by :attr:`feet_crossing_max`, toe-out by
        :attr:`feet_opening_max`: ``[−crossing, opening]`` for a left foot,
        ``[−opening, crossing]`` for a right foot.
        """
        if side == "left":
            return -self.feet_crossing_max, self.feet_opening_max
        return -self.feet_opening_max, self.feet_crossing_max

    @property
    def cop_half_length(self) -> float:
        """Half length (m) of the sole shrunk by the margins."""
        return self.foot_length / 2.0 - self.cop_margin_x

    @property
    def cop_half_width(self) -> float:
        """Half width (m) of the sole shrunk by the margins."""
        return self.foot_width / 2.0 - self.cop_margin_y

    def with_changes(self, **changes) -> WalkingParameters:
        """Return a copy with some fields replaced (validated again)."""
        return replace(self, **changes)

    @classmethod
    def from_robot(cls, robot: RobotSpec, **overrides) -> WalkingParameters:
        """Walking parameters of the map's robot.

        Every field of ``robot`` that is also a field of this class (same
        name, same unit: ``foot_length``, ``foot_width``, ``foot_separation``,
        ``step_period``, ``com_height``, ...) is taken from it; the others keep
        their defaults.

        Args:
            robot: The robot description (the map's ``robot`` block).
            **overrides: Further field values, applied last.
        """
        names = {item.name for item in fields(cls)}
        values = {item.name: getattr(robot, item.name) for item in fields(robot) if item.name in names}
        values.update(overrides)
        return cls(**values)
