"""Independent oracles for walks: soles, CoP support, reachability, feet-yaw and hip limits.

Everything is recomputed here from the footsteps and the sampled trajectories with shapely and
plain numpy, with the HRP-2 numbers written out, never with the pattern generator's own code.
"""

from __future__ import annotations

import math

import numpy as np
from shapely.geometry import MultiPoint, Point, Polygon

from visiwalk.pg.parameters import WalkingParameters

PARAMETERS = WalkingParameters()
RIGHT_POLYGON = Polygon([(-0.28, -0.2), (-0.2, -0.3), (0.0, -0.4), (0.2, -0.3), (0.28, -0.2)])
LEFT_POLYGON = Polygon([(x, -y) for x, y in RIGHT_POLYGON.exterior.coords])


def shrunk_sole(step, parameters=PARAMETERS) -> np.ndarray:
    half_length = parameters.foot_length / 2 - parameters.cop_margin_x
    half_width = parameters.foot_width / 2 - parameters.cop_margin_y
    local = np.array([[half_length, half_width], [-half_length, half_width],
                      [-half_length, -half_width], [half_length, -half_width]])
    c, s = math.cos(step.pose.yaw), math.sin(step.pose.yaw)
    return local @ np.array([[c, s], [-s, c]]) + np.array([step.pose.x, step.pose.y])


def fov_fraction(result, landmark=(0.0, 0.0), half_angle=0.25 * math.pi) -> float:
    """Share of CoM samples whose landmark bearing from the trunk is within ±φ."""
    delta = np.asarray(landmark) - result.com[:, 1:]
    bearing = np.array([math.remainder(math.atan2(dy, dx) - yaw, 2 * math.pi)
                        for (dx, dy), yaw in zip(delta, result.trunk_yaw[:, 1], strict=True)])
    return float(np.mean(np.abs(bearing) <= half_angle + 1e-9))


def contact_feet(result, t: float):
    end = result.com[-1, 0]
    feet = [step for step in result.footsteps
            if step.t_start - 1e-9 <= t < step.t_end - 1e-9
            or (abs(step.t_end - end) < 1e-9 and t >= step.t_start - 1e-9)]
    return feet


def assert_cop_in_support(result, parameters=PARAMETERS, tolerance=1e-6):
    worst = 0.0
    for t, x, y in result.cop:
        feet = contact_feet(result, t)
        assert 1 <= len(feet) <= 2, f"{len(feet)} feet in contact at t={t}"
        hull = MultiPoint(np.vstack([shrunk_sole(step, parameters) for step in feet])).convex_hull
        distance = hull.distance(Point(x, y))
        worst = max(worst, distance)
        assert distance <= tolerance, f"CoP ({x:.4f}, {y:.4f}) {distance:.2e} m outside at t={t}"
    return worst


def assert_reachable(result, tolerance=1e-6):
    steps = sorted(result.footsteps, key=lambda step: step.index)
    for previous, step in zip(steps[1:], steps[2:], strict=False):
        assert previous.side != step.side
        c, s = math.cos(previous.pose.yaw), math.sin(previous.pose.yaw)
        dx, dy = step.pose.x - previous.pose.x, step.pose.y - previous.pose.y
        local = Point(c * dx + s * dy, -s * dx + c * dy)
        polygon = RIGHT_POLYGON if step.side == "right" else LEFT_POLYGON
        assert polygon.distance(local) <= tolerance, f"footstep {step.index} unreachable: {local}"


def integrate_jerks(result, parameters=PARAMETERS):
    """Independent integration of the applied jerks from the initial state."""
    period = parameters.sampling_period
    state = np.zeros((2, 3))
    state[:, 0] = result.com[0, 1:]
    rows = [state.copy()]
    for _, jx, jy in result.com_jerk:
        for axis, jerk in enumerate((jx, jy)):
            c, v, a = state[axis]
            state[axis] = (c + v * period + a * period**2 / 2 + jerk * period**3 / 6,
                           v + a * period + jerk * period**2 / 2, a + jerk * period)
        rows.append(state.copy())
    return np.array(rows)


def assert_at_rest_in_final_stance(result, parameters=PARAMETERS):
    """The walk ends standing: slow CoM whose capture point lies in the last double support."""
    assert np.max(np.abs(result.com_velocity[-1, 1:])) < 0.02
    omega = math.sqrt(parameters.gravity / parameters.com_height)
    capture = result.com[-1, 1:] + result.com_velocity[-1, 1:] / omega
    last = [step for step in result.footsteps if abs(step.t_end - result.com[-1, 0]) < 1e-9]
    assert len(last) == 2
    hull = MultiPoint(np.vstack([shrunk_sole(step, parameters) for step in last])).convex_hull
    assert hull.distance(Point(*capture)) <= 1e-6


# Feet-yaw limits of the HRP-2 defaults, written out here: 0.09 rad of crossing (toe-in), an
# opening (toe-out) of 0.4 rad/s hip-yaw speed over a 0.8 s swing = 0.32 rad (below the 30° hip side).
CROSSING_MAX = 0.09
OPENING_MAX = 0.4 * 0.8


def assert_feet_yaw_within_limit(result, tolerance=1e-6):
    """Each footstep's yaw relative to the foot before it: toe-in <= CROSSING_MAX, toe-out <= OPENING_MAX.

    A left foot is toe-in when it turns clockwise of the right foot (its toe points at it), a
    right foot when it turns counter-clockwise of the left one.
    """
    steps = sorted(result.footsteps, key=lambda step: step.index)
    for previous, step in zip(steps[1:], steps[2:], strict=False):
        turn = math.remainder(step.pose.yaw - previous.pose.yaw, 2 * math.pi)
        outward = turn if step.side == "left" else -turn  # > 0: toe-out, < 0: toe-in
        assert -CROSSING_MAX - tolerance <= outward <= OPENING_MAX + tolerance, \
            f"footstep {step.index} ({step.side}) turns {turn:.4f} rad from the previous foot"


def assert_hip_window_at_contact(result):
    """Every foot in contact stays within ±30° of the trunk (both legs' hip ranges, -30°..45°)."""
    high = math.radians(30.0)
    for t, trunk in result.trunk_yaw[1:]:
        for foot in contact_feet(result, t):
            relative = math.remainder(foot.pose.yaw - trunk, 2 * math.pi)
            assert abs(relative) <= high + 1e-6, f"hip window left at t={t}: {relative}"
