"""The start and the goal of a plan: which landmarks they may use, or why they are invalid.

By default every landmark whose free space ``F_l`` contains the start (goal)
may be used; with ``strict`` (``strict_headings`` of
:func:`visiwalk.planner.global_planner.plan`) only those the given yaw keeps
in view. A pose where the robot disk does not fit is bad input
(:class:`visiwalk.errors.InputError`); one where it fits but that is in no
``F_l`` (or sees none, with ``strict``) has no path
(:class:`visiwalk.errors.NoPathError`), each with the numbers of the failure.
"""

from __future__ import annotations

import math

from visiwalk.errors import InputError, NoPathError
from visiwalk.maps.types import Pose2D
from visiwalk.planner.coviewability import LandmarkViews


def allowed_at_endpoint(world, views: LandmarkViews, pose: Pose2D, role: str, strict: bool) -> list[int]:
    """The landmarks the plan may use at its start or goal.

    Args:
        world: The map.
        views: The landmarks' views of ``world``.
        pose: The start or goal pose.
        role: ``"start"`` or ``"goal"`` (named in the messages and reasons).
        strict: Keep only the landmarks ``pose.yaw`` keeps in view.

    Returns:
        The landmark indices, in landmark order.

    Raises:
        InputError: The robot disk does not fit at ``pose``.
        NoPathError: ``"<role> invalid"``: no landmark's free space contains
            the pose, or (``strict``) its yaw sees none of them.
    """
    free = views.free_landmarks(pose.xy)
    if not free:
        problem = _pose_problem(world, pose, role)
        if problem is not None:
            raise InputError(f"bad {role} pose: {problem}")
        raise NoPathError(f"{role} invalid", _explain_not_free(world, pose))
    if not strict:
        return free
    seen = [index for index in free if views.sees(index, pose)]
    if not seen:
        bearings = ", ".join(
            f"{views.names[index]} at bearing {views.bearing(index, pose):+.3f} rad"
            for index in free
        )
        raise NoPathError(
            f"{role} invalid",
            f"{role} yaw {pose.yaw:.3f} rad keeps no landmark within the FOV"
            f" ±{views.phi:.3f} rad ({bearings})",
        )
    return seen


def _pose_problem(world, pose: Pose2D, role: str) -> str | None:
    """Why the robot disk cannot stand at ``pose`` (outside the bounds, on an obstacle), or None."""
    xmin, ymin, xmax, ymax = world.bounds
    if not (xmin <= pose.x <= xmax and ymin <= pose.y <= ymax):
        return f"{role} ({pose.x:.6g}, {pose.y:.6g}) is outside the map bounds {world.bounds}"
    clearance = float(world.clearance(pose.xy))
    if clearance < world.robot.radius:
        return (
            f"{role} ({pose.x:.3f}, {pose.y:.3f}) is {clearance:.3f} m from an obstacle,"
            f" closer than the robot radius {world.robot.radius} m"
        )
    edge = min(pose.x - xmin, xmax - pose.x, pose.y - ymin, ymax - pose.y)
    if edge < world.robot.radius:
        return (
            f"{role} ({pose.x:.3f}, {pose.y:.3f}) is {edge:.3f} m from the map border,"
            f" closer than the robot radius {world.robot.radius} m"
        )
    return None


def _explain_not_free(world, pose: Pose2D) -> str:
    """Why a pose where the robot fits is in no landmark's free space."""
    reasons = []
    for index, landmark in enumerate(world.landmarks):
        distance = math.hypot(pose.xy[0] - landmark.position[0], pose.xy[1] - landmark.position[1])
        if not world.sees(index, pose.xy):
            reasons.append(f"{landmark.name} hidden or out of range ({distance:.2f} m)")
        else:
            reasons.append(
                f"{landmark.name} closer than its keep-out radius"
                f" {world.keep_out_radius(index):.2f} m ({distance:.2f} m)"
            )
    return f"({pose.x:.3f}, {pose.y:.3f}) is in no landmark's free space: " + "; ".join(
        reasons
    )
