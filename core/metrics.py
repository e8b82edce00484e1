"""Metrics of a walk: the one metric vocabulary of visiwalk (units in the names).

Pure functions of a :class:`visiwalk.pg.walk.WalkResult` (no I/O), used by
:func:`visiwalk.walk`, ``visiwalk walk``, ``visiwalk pg`` and the paper's
experiments (:mod:`visiwalk.experiments`); the walk JSON schema types every key.
Definitions:

* ``steps``: footsteps placed by the walk, i.e. every footstep except the two
  feet the robot stands on at the start.
* ``walking_time_s``: time of the last CoM sample.
* ``path_length_m``: length of the CoM polyline (at the MPC period T).
* ``in_place_rotations``: episodes of turning on the spot. A CoM sample is
  *rotating in place* when the trunk turns faster than
  :data:`ROTATION_RATE_MIN` (0.1 rad/s) with an instantaneous turning radius
  |v| / |ω| below :data:`ROTATION_RADIUS_MAX` (0.25 m, less than the feet
  distance); an episode is a maximal run of such samples lasting at least
  :data:`ROTATION_DURATION_MIN` (0.3 s). Velocities are central differences
  of the CoM and trunk-yaw samples.
* ``in_place_rotations_en_route``: those episodes that lie between the first
  lift-off and the landing of the final stance, i.e. not the alignment turns
  standing on both feet at the start and at the goal.
* ``peak_foot_yaw_rate_rad_s``: the largest |yaw change| of a foot between two
  consecutive placements of that foot, divided by the swing time between them
  (lift-off of the earlier placement to touch-down of the later).
* ``foot_yaw_travel_rad``: sum over the swings of the |yaw change| of the
  swinging foot; ``mean_foot_yaw_rate_rad_s``: its mean rate over the swings.
  Unlike the peak (capped by the feet-yaw limit of the orientation stage),
  these grow with every unnecessary turn.
* ``final_position_error_m``: distance from the midpoint of the last two
  footsteps to the goal; ``final_com_error_m``: from the last CoM sample.
* ``final_yaw_error_rad``: |wrap(mean yaw of the last two footsteps − goal yaw)|.
* ``landmark_in_fov_fraction``: fraction of CoM samples at which the bearing
  of the landmark from the trunk heading is within the FOV half-angle.
  ``visiwalk.pipeline.walk`` adds ``landmark_in_fov_promised_fraction``, the
  same restricted to the samples where the plan promises view (the start
  alignment, the plan's blind turns and a blind goal yaw left out), from
  :func:`visiwalk.verification.view_promise`.
* ``min_clearance_m``: smallest distance between a sole rectangle and an
  obstacle (``None`` on a map without obstacles).
* ``reached``, ``subsegments_completed``, ``samples_outside_field``,
  ``softened_solves``, ``iteration_median_s``, ``iteration_p90_s``,
  ``max_abs_bearing_rad``: the facts only the generator knows, copied from
  ``WalkResult.stats`` (:class:`visiwalk.pg.result.WalkStats`).

* the metrics of the paper's claim (stride-window in-place rotations, trunk
  yaw rate statistics, yaw travel near the locus, turn-backs, heading
  reference jumps and error, feet swings): :mod:`visiwalk.claim_metrics`.

Metrics that need an input not given (no goal, no landmark, no map) are ``None``.
"""

from __future__ import annotations

import math

import numpy as np
import shapely

from visiwalk.claim_metrics import claim_metrics, same_foot_pairs, swing_cap
from visiwalk.maps.types import bearing, wrap_angle
from visiwalk.pg.parameters import WalkingParameters
from visiwalk.planner.footprints import footstep_poses

ROTATION_RATE_MIN = 0.1
ROTATION_RADIUS_MAX = 0.25
ROTATION_DURATION_MIN = 0.3


def in_place_rotation_episodes(com: np.ndarray, trunk_yaw: np.ndarray) -> list[tuple[float, float]]:
    """Episodes of rotation in place, as (t_begin, t_end) pairs in s.

    Args:
        com: Rows ``[t, x, y]`` (s, m, m), uniformly sampled.
        trunk_yaw: Rows ``[t, yaw]`` at the same times (s, rad).
    """
    if len(com) < 3:
        return []
    times = com[:, 0]
    velocity = np.gradient(com[:, 1:], times, axis=0)
    yaw = np.unwrap(trunk_yaw[:, 1])
    yaw_rate = np.gradient(yaw, times)
    speed = np.hypot(velocity[:, 0], velocity[:, 1])
    rotating = (np.abs(yaw_rate) > ROTATION_RATE_MIN) & (speed < ROTATION_RADIUS_MAX * np.abs(yaw_rate))
    episodes = []
    index = 0
    while index < len(rotating):
        if not rotating[index]:
            index += 1
            continue
        end = index
        while end + 1 < len(rotating) and rotating[end + 1]:
            end += 1
        if times[end] - times[index] >= ROTATION_DURATION_MIN - 1e-9:
            episodes.append((float(times[index]), float(times[end])))
        index = end + 1
    return episodes


def foot_swings(footsteps) -> list[tuple[float, float]]:
    """Every swing as (|yaw change| in rad, swing duration in s).

    A swing goes from the lift-off of one placement of a foot to the
    touch-down of the next placement of the same foot
    (:func:`visiwalk.claim_metrics.same_foot_pairs`). Unlike
    :func:`visiwalk.claim_metrics.swing_increments` (signed, per side, every
    pair), pairs without swing time (``t_start - t_end <= 1e-9``) are left out,
    so that each swing has a rate.
    """
    swings = []
    for earlier, step in same_foot_pairs(footsteps):
        duration = step.t_start - earlier.t_end
        if duration > 1e-9:
            swings.append((abs(wrap_angle(step.pose.yaw - earlier.pose.yaw)), duration))
    return swings


def peak_foot_yaw_rate(footsteps) -> float:
    """Largest foot yaw rate over the swings, in rad/s (0 with no swing)."""
    return max((turn / duration for turn, duration in foot_swings(footsteps)), default=0.0)


def sole_polygons(world, footsteps) -> np.ndarray:
    """The sole rectangles of a walk's footsteps on ``world`` (:meth:`visiwalk.maps.Map.foot_polygons`).

    Built once per walk and given to :func:`walk_metrics` (clearance) and
    :func:`visiwalk.verification.verify` (soles on obstacles).
    """
    return world.foot_polygons(footstep_poses(footsteps))


def walk_metrics(result, *, goal=None, landmark_xy=None, fov_half_angle=None, world=None,
                 locus_distance=None, soles=None) -> dict:
    """All metrics of a walk (see the module docstring for the definitions).

    Args:
        result: A :class:`visiwalk.pg.result.WalkResult` (footsteps, ``com`` and
            ``trunk_yaw`` rows, the generator's ``stats``).
        goal: Final goal pose (:class:`~visiwalk.maps.types.Pose2D`).
        landmark_xy: The landmark to keep in view, ``(2,)``, or the landmark
            of the active sub-segment at each CoM sample, ``(n, 2)``, in m.
        fov_half_angle: FOV half-angle, rad (one value, or one per CoM sample).
        world: The map, for the clearance.
        locus_distance: Rows ``[t, d]``: distance (m) of the CoM to the locus of
            in-place rotations at each CoM sample, for the yaw travel near it.
        soles: The footsteps' :func:`sole_polygons` on ``world``, if already
            built (None: built here).

    Returns:
        A JSON-ready dict of numbers (``None`` where undefined).
    """
    footsteps = list(result.footsteps)
    com = np.asarray(result.com, dtype=float)
    trunk_yaw = np.asarray(result.trunk_yaw, dtype=float)
    metrics = {
        "steps": max(0, len(footsteps) - 2),
        "walking_time_s": float(com[-1, 0]),
        "path_length_m": float(np.sum(np.hypot(*np.diff(com[:, 1:], axis=0).T))),
    }
    metrics.update(_turning_metrics(footsteps, com, trunk_yaw))
    metrics.update(_goal_metrics(footsteps, com, goal))
    metrics.update(_view_metrics(com, trunk_yaw, landmark_xy, fov_half_angle))
    clearance = None
    if world is not None and world.obstacles:
        soles = sole_polygons(world, footsteps) if soles is None else soles
        clearance = float(np.min(shapely.distance(world.obstacle_geometry, soles)))
    metrics["min_clearance_m"] = clearance
    metrics.update(result.stats.as_dict())
    # a result without its generator parameters is compared with the defaults' limits
    parameters = getattr(result, "parameters", None) or WalkingParameters()
    metrics.update(claim_metrics(
        com, trunk_yaw, footsteps, heading_reference=heading_reference_rows(result),
        locus_distance=locus_distance, rate_limit=parameters.trunk_yaw_rate_max,
        swing_cap=swing_cap(parameters)))
    return metrics


def heading_reference_rows(result) -> np.ndarray:
    """Rows ``[t, θ_ref]`` (s, rad): the trunk yaw target set at each MPC iteration."""
    rows = [[record.time, getattr(record, "heading_reference", math.nan)]
            for record in getattr(result, "iterations", ())]
    return np.asarray(rows, dtype=float).reshape(-1, 2)


def _turning_metrics(footsteps: list, com: np.ndarray, trunk_yaw: np.ndarray) -> dict:
    episodes = in_place_rotation_episodes(com, trunk_yaw)
    swings = foot_swings(footsteps)
    first_liftoff = min(step.t_end for step in footsteps[:2])
    final_landing = max(step.t_start for step in footsteps[-2:])
    en_route = [episode for episode in episodes
                if episode[0] >= first_liftoff - 1e-9 and episode[1] <= final_landing + 1e-9]
    return {
        "in_place_rotations": len(episodes),
        "in_place_rotations_en_route": len(en_route),
        "peak_foot_yaw_rate_rad_s": float(peak_foot_yaw_rate(footsteps)),
        "mean_foot_yaw_rate_rad_s": float(np.mean([turn / duration for turn, duration in swings]))
        if swings else 0.0,
        "foot_yaw_travel_rad": float(sum(turn for turn, _ in swings)),
    }


def _goal_metrics(footsteps: list, com: np.ndarray, goal) -> dict:
    if goal is None:
        return {"final_position_error_m": None, "final_com_error_m": None, "final_yaw_error_rad": None}
    last_two = footsteps[-2:]
    middle = np.mean([[step.pose.x, step.pose.y] for step in last_two], axis=0)
    mean_yaw = math.atan2(
        sum(math.sin(step.pose.yaw) for step in last_two), sum(math.cos(step.pose.yaw) for step in last_two)
    )
    return {
        "final_position_error_m": float(math.dist(middle, (goal.x, goal.y))),
        "final_com_error_m": float(math.dist(com[-1, 1:], (goal.x, goal.y))),
        "final_yaw_error_rad": abs(wrap_angle(mean_yaw - goal.yaw)),
    }


def _view_metrics(com: np.ndarray, trunk_yaw: np.ndarray, landmark_xy, fov_half_angle) -> dict:
    if landmark_xy is None or fov_half_angle is None:
        return {"landmark_in_fov_fraction": None}
    landmark = np.broadcast_to(np.asarray(landmark_xy, dtype=float), (len(com), 2))
    alpha = np.abs(bearing(com[:, 1:3], trunk_yaw[:, 1], landmark))
    inside = alpha <= np.asarray(fov_half_angle, dtype=float) + 1e-9
    return {"landmark_in_fov_fraction": float(np.mean(inside))}
