"""Metrics of a walk, as reported by ``visiwalk walk`` and ``visiwalk paper``.

Pure functions of the walk's arrays (no I/O). Definitions:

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
* ``min_clearance_m``: smallest distance between a sole rectangle and an
  obstacle (``None`` on a map without obstacles).
"""

from __future__ import annotations

import math

import numpy as np
import shapely

from visiwalk.maps.types import bearing, wrap_angle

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
    touch-down of the next placement of the same foot.
    """
    swings = []
    previous: dict[str, object] = {}
    for step in footsteps:
        earlier = previous.get(step.side)
        if earlier is not None:
            duration = step.t_start - earlier.t_end
            if duration > 1e-9:
                swings.append((abs(wrap_angle(step.pose.yaw - earlier.pose.yaw)), duration))
        previous[step.side] = step
    return swings


def peak_foot_yaw_rate(footsteps) -> float:
    """Largest foot yaw rate over the swings, in rad/s (0 with no swing)."""
    return max((turn / duration for turn, duration in foot_swings(footsteps)), default=0.0)


def walk_metrics(footsteps, com: np.ndarray, trunk_yaw: np.ndarray, *, goal, landmark_xy,
                 fov_half_angle: float, world=None) -> dict:
    """All metrics of a walk (see the module docstring for the definitions).

    Args:
        footsteps: Sequence of footsteps with ``side``, ``pose`` (Pose2D),
            ``t_start`` and ``t_end``; the first two are the initial stance.
        com: CoM rows ``[t, x, y]`` at the MPC period.
        trunk_yaw: Rows ``[t, yaw]`` at the same times.
        goal: Final goal pose (Pose2D).
        landmark_xy: The landmark to keep in view, ``(2,)``, or the landmark
            of the active sub-segment at each CoM sample, ``(n, 2)``, in m.
        fov_half_angle: FOV half-angle, in rad.
        world: The map, for the clearance (optional).

    Returns:
        A JSON-ready dict of numbers (``None`` where undefined).
    """
    com = np.asarray(com, dtype=float)
    trunk_yaw = np.asarray(trunk_yaw, dtype=float)
    landmark = np.broadcast_to(np.asarray(landmark_xy, dtype=float), (len(com), 2))
    alpha = bearing(com[:, 1:3], trunk_yaw[:, 1], landmark)
    last_two = list(footsteps)[-2:]
    middle = np.mean([[step.pose.x, step.pose.y] for step in last_two], axis=0)
    mean_yaw = math.atan2(
        sum(math.sin(step.pose.yaw) for step in last_two), sum(math.cos(step.pose.yaw) for step in last_two)
    )
    clearance = None
    if world is not None and world.obstacles:
        poses = np.array([[step.pose.x, step.pose.y, step.pose.yaw] for step in footsteps])
        clearance = float(np.min(shapely.distance(world.obstacle_geometry, world.foot_polygons(poses))))
    episodes = in_place_rotation_episodes(com, trunk_yaw)
    steps = list(footsteps)
    swings = foot_swings(steps)
    first_liftoff = min(step.t_end for step in steps[:2])
    final_landing = max(step.t_start for step in steps[-2:])
    en_route = [episode for episode in episodes
                if episode[0] >= first_liftoff - 1e-9 and episode[1] <= final_landing + 1e-9]
    return {
        "steps": max(0, len(footsteps) - 2),
        "walking_time_s": float(com[-1, 0]),
        "path_length_m": float(np.sum(np.hypot(*np.diff(com[:, 1:], axis=0).T))),
        "in_place_rotations": len(episodes),
        "in_place_rotations_en_route": len(en_route),
        "peak_foot_yaw_rate_rad_s": float(peak_foot_yaw_rate(footsteps)),
        "mean_foot_yaw_rate_rad_s": float(np.mean([turn / duration for turn, duration in swings]))
        if swings else 0.0,
        "foot_yaw_travel_rad": float(sum(turn for turn, _ in swings)),
        "final_position_error_m": float(math.dist(middle, (goal.x, goal.y))),
        "final_com_error_m": float(math.dist(com[-1, 1:], (goal.x, goal.y))),
        "final_yaw_error_rad": abs(wrap_angle(mean_yaw - goal.yaw)),
        "landmark_in_fov_fraction": float(np.mean(np.abs(alpha) <= fov_half_angle + 1e-9)),
        "min_clearance_m": clearance,
    }
