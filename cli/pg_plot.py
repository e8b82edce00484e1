"""Pictures of a walk: footsteps, CoM and CoP from above, velocities over time.

matplotlib is imported lazily and no GUI backend is ever selected
(``matplotlib.figure.Figure`` only).
"""

from __future__ import annotations

import numpy as np

from visiwalk.cli.plan_plot import draw_soles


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
    parameters = result.parameters
    draw_soles(axes, result.footsteps, parameters.foot_length, parameters.foot_width,
               highlighted=double_support_indices(result), zorder=1)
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
