"""The figures of Section V (Garcia et al. 2013, Fig. 4, 5, 6), drawn from walk outcomes.

* :func:`top_view_figure` (Fig. 4 for the non-holonomic walk, Fig. 6 for the
  lateral one): heading field, map, footsteps, CoM, CoP and trunk yaw, with a
  zoomed inset near the goal (Fig. 4) or near the locus of in-place
  rotations (Fig. 6); every colour and line has a legend entry.
* :func:`robot_frame_velocity_figure` (Fig. 5): forward and lateral CoM
  velocity in the robot (trunk) frame and the trunk yaw rate, one panel
  each, several walks overlaid (e.g. (2) and (3) on the same seed).

matplotlib is imported lazily and no backend is ever selected.
"""

from __future__ import annotations

import numpy as np

from visiwalk.cli.field_plot import field_legend_handles
from visiwalk.cli.walk_plot import background_field_index, view_limits

#: Half size of the zoomed insets, m.
INSET_HALF_SIZE = 0.55

#: Colours of the walks overlaid in the velocity figure, in order.
WALK_COLOURS = ("tab:red", "tab:blue", "tab:green", "tab:purple")


def robot_frame_velocities(result) -> np.ndarray:
    """Rows ``[t, forward, lateral, yaw_rate]`` (s, m/s, m/s, rad/s) of a walk.

    The CoM velocity is rotated into the trunk frame (forward along the trunk
    heading, lateral to its left); the yaw rate is the central difference of
    the unwrapped trunk yaw.
    """
    t = result.com_velocity[:, 0]
    yaw = np.unwrap(result.trunk_yaw[:, 1])
    c, s = np.cos(yaw), np.sin(yaw)
    vx, vy = result.com_velocity[:, 1], result.com_velocity[:, 2]
    rate = np.gradient(yaw, t) if len(t) > 1 else np.zeros_like(t)
    return np.column_stack([t, c * vx + s * vy, -s * vx + c * vy, rate])


def locus_crossing(outcome) -> tuple[float, float]:
    """The CoM sample closest to the locus of in-place rotations of its field, (x, y) in m."""
    result = outcome.result
    field = outcome.fields[background_field_index(outcome)]
    com = result.com
    iy, ix = field.nearest_index(com[:, 1], com[:, 2])
    distance = np.where(field.region[iy, ix] >= 0, field.locus_distance[iy, ix], np.inf)
    # the approach near the goal also passes the locus (it ends at the goal): skip the last metre
    goal = np.asarray(outcome.plan.goal.xy)
    far = np.hypot(com[:, 1] - goal[0], com[:, 2] - goal[1]) > 1.0
    candidates = np.where(far, distance, np.inf)
    index = int(np.argmin(candidates if np.isfinite(candidates).any() else distance))
    return float(com[index, 1]), float(com[index, 2])


def _draw_scene(axes, world, outcome, lateral: bool, legend: bool) -> list:
    from visiwalk.cli.field_plot import draw_field
    from visiwalk.cli.map_plot import draw_map
    from visiwalk.cli.pg_plot import draw_walk

    field = outcome.fields[background_field_index(outcome)]
    category = draw_field(axes, field, lateral=lateral, alpha=0.3, special=False, arrow_width=0.0012)
    draw_map(axes, world, shadows=True, ranges=False, inflated=True)
    goal = outcome.plan.goal
    axes.plot(goal.x, goal.y, marker="X", markersize=10, color="tab:red", markeredgecolor="black",
              zorder=8, ls="none", label="goal")
    draw_walk(axes, outcome.result, landmark=None, fov_half_angle=world.sensor.fov_half_angle)
    if not legend:
        existing = axes.get_legend()
        if existing is not None:
            existing.remove()
    return field_legend_handles(field, category, lateral)


def top_view_figure(world, outcome, *, title: str, lateral: bool, zoom: str):
    """Fig. 4 / Fig. 6: a walk from above with a zoomed inset.

    Args:
        world: The map.
        outcome: The walk outcome (plan, fields, result).
        title: Figure title.
        lateral: Whether the walk used the lateral band (drawn).
        zoom: ``"goal"`` (Fig. 4) or ``"locus"`` (Fig. 6): where the inset looks.

    Returns:
        A ``matplotlib.figure.Figure``.
    """
    from matplotlib.figure import Figure

    if zoom not in ("goal", "locus"):
        raise ValueError(f"zoom must be 'goal' or 'locus', got {zoom!r}")
    low_x, high_x, low_y, high_y = view_limits(world, outcome)
    width = 11.0
    height = max(4.5, min(0.62 * width * (high_y - low_y) / (high_x - low_x), 12.0))
    figure = Figure(figsize=(width, height))
    axes = figure.add_axes((0.07, 0.1, 0.56, 0.8))
    field_handles = _draw_scene(axes, world, outcome, lateral, legend=True)
    axes.set_aspect("equal", adjustable="box")
    axes.set_xlim(low_x, high_x)
    axes.set_ylim(low_y, high_y)
    axes.set_xlabel("x (m)")
    axes.set_ylabel("y (m)")
    axes.set_title(title, fontsize=10)
    walk_handles, walk_labels = axes.get_legend_handles_labels()
    axes.get_legend().remove()
    center = outcome.plan.goal.xy if zoom == "goal" else locus_crossing(outcome)
    inset = figure.add_axes((0.64, 0.06, 0.34, 0.34))
    _draw_scene(inset, world, outcome, lateral, legend=False)
    inset.set_xlim(center[0] - INSET_HALF_SIZE, center[0] + INSET_HALF_SIZE)
    inset.set_ylim(center[1] - INSET_HALF_SIZE, center[1] + INSET_HALF_SIZE)
    inset.set_aspect("equal", adjustable="box")
    inset.set_title(f"zoom near the {'goal' if zoom == 'goal' else 'locus'}", fontsize=8)
    inset.set_xlabel("x (m)", fontsize=7)
    inset.set_ylabel("y (m)", fontsize=7)
    inset.tick_params(labelsize=6)
    axes.indicate_inset_zoom(inset, edgecolor="black")
    labels = walk_labels + [handle.get_label() for handle in field_handles]
    figure.legend(handles=walk_handles + field_handles, labels=labels, loc="upper left",
                  bbox_to_anchor=(0.64, 0.92), fontsize=6.5, ncol=2, frameon=False)
    return figure


def robot_frame_velocity_figure(walks, *, title: str):
    """Fig. 5: forward, lateral CoM velocity (trunk frame) and yaw rate of several walks.

    Args:
        walks: ``(label, outcome)`` pairs, overlaid in :data:`WALK_COLOURS`.
        title: Figure title.

    Returns:
        A ``matplotlib.figure.Figure`` with three panels sharing the time axis.
    """
    from matplotlib.figure import Figure

    figure = Figure(figsize=(9.0, 7.0))
    panels = figure.subplots(3, 1, sharex=True)
    names = (("forward velocity (m/s)", 1), ("lateral velocity (m/s)", 2), ("yaw rate (rad/s)", 3))
    for (label, outcome), colour in zip(walks, WALK_COLOURS, strict=False):
        rows = robot_frame_velocities(outcome.result)
        for axes, (_, column) in zip(panels, names, strict=True):
            axes.plot(rows[:, 0], rows[:, column], color=colour, linewidth=0.9, label=label)
    for axes, (name, _) in zip(panels, names, strict=True):
        axes.set_ylabel(name, fontsize=8)
        axes.grid(True, linewidth=0.3)
        axes.legend(loc="upper right", fontsize=7)
    panels[-1].set_xlabel("t (s)")
    figure.suptitle(title, fontsize=10)
    return figure
