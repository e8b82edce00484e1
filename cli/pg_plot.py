"""Pictures of a walk: footsteps, CoM and CoP from above, velocities over time.

matplotlib is imported lazily and no GUI backend is ever selected
(``matplotlib.figure.Figure`` only).
"""

from __future__ import annotations

import math

import numpy as np

LEFT_COLOR = "tab:red"
RIGHT_COLOR = "tab:blue"


def _sole_corners(x: float, y: float, yaw: float, length: float, width: float) -> np.ndarray:
    local = np.array([[length / 2, width / 2], [-length / 2, width / 2],
                      [-length / 2, -width / 2], [length / 2, -width / 2]])
    rotation = np.array([[math.cos(yaw), -math.sin(yaw)], [math.sin(yaw), math.cos(yaw)]])
    return local @ rotation.T + np.array([x, y])


def double_support_indices(result) -> set[int]:
    """Footstep indices standing in a double support: the initial pair and the final pair."""
    if not result.footsteps:
        return set()
    end = max(step.t_end for step in result.footsteps)
    indices = {step.index for step in result.footsteps if step.t_start == 0.0}
    final = [step.index for step in result.footsteps if abs(step.t_end - end) < 1e-9 and step.t_start > 0.0]
    if len(final) >= 1:
        indices.update(final)
        indices.update(step.index for step in result.footsteps if abs(step.t_end - end) < 1e-9)
    return indices


def draw_walk(axes, result, landmark=None, fov_half_angle: float | None = None) -> None:
    """Draw a walk from above on ``axes``.

    Footsteps are sole rectangles at their yaw (left red, right blue, the
    double-support stances hatched), the CoM solid, the CoP dashed.
    """
    from matplotlib.patches import Polygon

    parameters = result.parameters
    double = double_support_indices(result)
    for step in result.footsteps:
        color = LEFT_COLOR if step.side == "left" else RIGHT_COLOR
        corners = _sole_corners(step.pose.x, step.pose.y, step.pose.yaw, parameters.sole_length,
                                parameters.sole_width)
        in_double = step.index in double
        axes.add_patch(Polygon(corners, closed=True, facecolor=color, edgecolor=color,
                               alpha=0.35 if in_double else 0.18, linewidth=1.6 if in_double else 0.8,
                               hatch="///" if in_double else None))
    axes.plot([], [], color=LEFT_COLOR, linewidth=6, alpha=0.3, label="left foot")
    axes.plot([], [], color=RIGHT_COLOR, linewidth=6, alpha=0.3, label="right foot")
    axes.plot(result.com_fine[:, 1], result.com_fine[:, 2], color="black", linewidth=1.2, label="CoM")
    axes.plot(result.cop_fine[:, 1], result.cop_fine[:, 2], color="tab:green", linewidth=0.9,
              linestyle="--", label="CoP")
    axes.plot(result.com[0, 1], result.com[0, 2], "o", color="black", markersize=4)
    axes.plot(result.com[-1, 1], result.com[-1, 2], "s", color="black", markersize=4)
    stride = max(1, len(result.com) // 40)
    yaw = result.trunk_yaw[::stride, 1]
    axes.quiver(result.com[::stride, 1], result.com[::stride, 2], np.cos(yaw), np.sin(yaw),
                angles="xy", scale_units="xy", scale=12.0, width=0.0025, color="0.45", alpha=0.7,
                  label="trunk yaw")
    if landmark is not None:
        axes.plot(landmark[0], landmark[1], marker="*", markersize=12, color="gold",
                  markeredgecolor="black", linestyle="none", label="landmark")
    axes.set_aspect("equal", adjustable="datalim")
    axes.set_xlabel("x (m)")
    axes.set_ylabel("y (m)")
    axes.grid(True, linewidth=0.3)
    axes.legend(loc="best", fontsize=7)


def draw_velocities(axes, result) -> None:
    """CoM velocities and trunk yaw rate against time (like the paper's Fig. 5)."""
    velocity = result.com_velocity
    axes.plot(velocity[:, 0], velocity[:, 1], label="x velocity (m/s)")
    axes.plot(velocity[:, 0], velocity[:, 2], label="y velocity (m/s)")
    yaw = np.unwrap(result.trunk_yaw[:, 1])
    if len(yaw) > 1:
        rate = np.gradient(yaw, result.trunk_yaw[:, 0])
        axes.plot(result.trunk_yaw[:, 0], rate, label="yaw rate (rad/s)")
    axes.set_xlabel("t (s)")
    axes.grid(True, linewidth=0.3)
    axes.legend(loc="best", fontsize=7)


def walk_figure(result, landmark=None, fov_half_angle: float | None = None, title: str | None = None):
    """A two-panel figure: the walk from above and the velocities over time."""
    from matplotlib.figure import Figure

    figure = Figure(figsize=(11, 5.5))
    grid = figure.add_gridspec(1, 2, width_ratios=[1.6, 1.0])
    draw_walk(figure.add_subplot(grid[0, 0]), result, landmark, fov_half_angle)
    draw_velocities(figure.add_subplot(grid[0, 1]), result)
    if title:
        figure.suptitle(title)
    return figure
