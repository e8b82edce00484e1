"""Figures of ``visiwalk check``: joint margins over time and the camera's view cone on the walk."""

from __future__ import annotations

import math

import numpy as np


def margins_figure(report, title: str = "", count: int = 4):
    """Margins of the binding joints (smallest over the walk) against time.

    Args:
        report: A :class:`visiwalk.wholebody.report.WholeBodyReport`.
        title: Figure title.
        count: How many joints to draw.

    Returns:
        A matplotlib figure: margins in degrees (negative = beyond the limit),
        the infeasible samples marked, swing phases shaded.

    """
    from matplotlib.figure import Figure

    figure = Figure(figsize=(10, 4.5), layout="constrained")
    axes = figure.add_subplot()
    t = report.t
    for side, colour in (("left", "tab:red"), ("right", "tab:blue")):
        swinging = np.array([swing == side for swing in report.swing])
        if swinging.any():
            axes.fill_between(t, 0, 1, where=swinging, transform=axes.get_xaxis_transform(), color=colour,
                              alpha=0.08, step="mid", label=f"{side} foot swinging")
    styles = ("-", "--", "-.", ":")  # joints whose margins coincide (mirrored roll joints) stay visible
    for number, j in enumerate(report.binding_joints(count)):
        axes.plot(t, np.degrees(report.margins[:, j]), linestyle=styles[number % len(styles)],
                  label=report.joints[j])
    axes.axhline(0.0, color="black", linewidth=0.8, label="joint limit")
    bad = np.array([status != "ok" for status in report.status])
    if bad.any():
        worst = np.degrees(report.margins.min(axis=1))
        axes.plot(t[bad], worst[bad], "x", color="black", label="infeasible sample")
    axes.set_xlabel("time (s)")
    axes.set_ylabel("margin to the nearest joint limit (°)")
    verdict = "feasible" if report.feasible else f"{report.infeasible_samples} infeasible samples"
    axes.set_title(f"{title}: {report.robot}, {verdict}" if title else f"{report.robot}, {verdict}")
    axes.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small")
    axes.grid(True, alpha=0.3)
    return figure


def camera_figure(report, document: dict, title: str = "", cones: int = 12):
    """Top view of the walk with the camera's horizontal view cone, and its angles over time.

    Args:
        report: A report with a camera check (``report.camera`` not None).
        document: The walk document (footsteps, CoM).
        title: Figure title.
        cones: How many view cones to draw along the walk.

    Returns:
        A matplotlib figure with two panels.

    """
    from matplotlib.figure import Figure
    from matplotlib.patches import Polygon, Wedge

    camera = report.camera
    figure = Figure(figsize=(12, 5.5), layout="constrained")
    top, angles = figure.subplots(1, 2, gridspec_kw={"width_ratios": [1.1, 1]})
    com = np.asarray(document["com"], dtype=float)
    top.plot(com[:, 1], com[:, 2], color="0.3", linewidth=1.2, label="CoM")
    from visiwalk.cli.walk_source import foot_size
    from visiwalk.maps.types import Pose2D, sole_corners

    length, width = foot_size(document)
    for side, colour in (("left", "tab:red"), ("right", "tab:blue")):
        first = True
        for step in document["footsteps"]:
            if step["side"] != side:
                continue
            corners = sole_corners(Pose2D(step["x"], step["y"], step["yaw"]), length, width)
            top.add_patch(Polygon(np.asarray(corners), closed=True, fill=False, edgecolor=colour,
                                  linewidth=0.7, label=f"{side} footsteps" if first else None))
            first = False
    track = report.camera_track
    in_view = np.array([view.in_view for view in report.views])
    span = max(np.ptp(com[:, 1]), np.ptp(com[:, 2]), 1.0)
    radius = 0.25 * span
    half = math.degrees(camera.horizontal_half_angle)
    picks = np.unique(np.linspace(0, len(track) - 1, min(cones, len(track))).round().astype(int))
    for number, k in enumerate(picks):
        x, y, heading = track[k]
        colour = "tab:green" if in_view[k] else "tab:orange"
        top.add_patch(Wedge((x, y), radius, math.degrees(heading) - half, math.degrees(heading) + half,
                            facecolor=colour, alpha=0.15, edgecolor=colour,
                            label="view cone, landmark in view" if number == 0 else None))
    if (~in_view).any():
        top.plot(track[~in_view, 0], track[~in_view, 1], ".", color="tab:orange", markersize=4,
                 label="camera, landmark out of view")
        top.add_patch(Wedge((0, 0), 0, 0, 1, facecolor="tab:orange", alpha=0.15,
                            label="view cone, landmark out of view"))
    landmarks = np.unique(report.landmarks[:, :2], axis=0)
    top.plot(landmarks[:, 0], landmarks[:, 1], "*", color="gold", markeredgecolor="black", markersize=14,
             label="landmark")
    top.set_aspect("equal")
    top.set_xlabel("x (m)")
    top.set_ylabel("y (m)")
    top.set_title(f"{title}: camera of {report.robot}" if title else f"camera of {report.robot}")
    top.legend(loc="best", fontsize="small")
    top.grid(True, alpha=0.3)

    t = report.t
    horizontal = np.degrees([view.horizontal for view in report.views])
    vertical = np.degrees([view.vertical for view in report.views])
    off_axis = np.degrees([view.off_axis for view in report.views])
    angles.plot(t, horizontal, color="tab:purple", label="horizontal angle, azimuth (right +)")
    angles.plot(t, vertical, color="tab:brown", label="vertical angle, elevation (down +)")
    angles.plot(t, off_axis, color="0.4", linestyle=":", label="angle to the optical axis")
    for limit, colour, name in ((camera.horizontal_half_angle, "tab:purple", "horizontal"),
                                (camera.vertical_half_angle, "tab:brown", "vertical")):
        angles.axhline(math.degrees(limit), color=colour, linestyle="--", linewidth=0.8,
                       label=f"{name} half-FOV ±{math.degrees(limit):.1f}°")
        angles.axhline(-math.degrees(limit), color=colour, linestyle="--", linewidth=0.8)
    angles.set_xlabel("time (s)")
    angles.set_ylabel("landmark angle in the camera (°)")
    angles.set_title(f"landmark in view {100 * camera.in_view_fraction:.1f} % of the samples")
    angles.legend(loc="best", fontsize="small")
    angles.grid(True, alpha=0.3)
    return figure
