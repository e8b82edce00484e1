"""Figures of ``visiwalk walk`` in the style of Garcia et al. 2013 (Fig. 1, 4, 5, 6).

Top view: the heading field of a sub-segment as background, the map, the
sub-goals, footsteps coloured by support (double support hatched), the CoM
solid and the CoP dashed. Velocities: x, y and yaw rate against time.
matplotlib is imported lazily; no GUI backend is ever selected.
"""

from __future__ import annotations

import numpy as np

from visiwalk.cli.field_plot import draw_field
from visiwalk.cli.map_plot import draw_map
from visiwalk.cli.pg_plot import draw_velocities, draw_walk


def background_field_index(outcome) -> int:
    """The sub-segment whose field is drawn: the one active over the most samples."""
    counts = [int((outcome.result.subsegment == index).sum()) for index in range(len(outcome.fields))]
    return max(range(len(counts)), key=counts.__getitem__)


def view_limits(world, outcome, margin: float = 0.5) -> tuple[float, float, float, float]:
    """Axes limits: the walk, the landmarks and the sub-goals with a margin, within the map."""
    points = [outcome.result.com[:, 1:3], outcome.plan.path[:, :2]]
    points.append([landmark.position for landmark in world.landmarks])
    points = np.vstack(points)
    xmin, ymin, xmax, ymax = world.bounds
    return (max(points[:, 0].min() - margin, xmin), min(points[:, 0].max() + margin, xmax),
            max(points[:, 1].min() - margin, ymin), min(points[:, 1].max() + margin, ymax))


def walk_figure(world, outcome, *, title: str | None = None, lateral: bool = True):
    """Top view of a walk over its heading field and map.

    Args:
        world: The map.
        outcome: A :class:`visiwalk.pipeline.Walk`.
        title: Figure title.
        lateral: Draw the lateral band of the field.

    Returns:
        A ``matplotlib.figure.Figure``.
    """
    from matplotlib.figure import Figure

    low_x, high_x, low_y, high_y = view_limits(world, outcome)
    width = 9.0
    figure = Figure(figsize=(width, max(3.5, min(0.8 * width * (high_y - low_y) / (high_x - low_x), 12.0))))
    axes = figure.subplots()
    field = outcome.fields[background_field_index(outcome)]
    draw_field(axes, field, lateral=lateral, alpha=0.3, special=False, arrow_width=0.0012)
    draw_map(axes, world, shadows=True, ranges=False, inflated=True)
    for index, subgoal in enumerate(outcome.plan.subgoals):
        axes.plot(subgoal.x, subgoal.y, marker="D", color="white", markeredgecolor="black", zorder=8,
                  ls="none", label="sub-goal" if index == 0 else None)
    goal = outcome.plan.goal
    axes.plot(goal.x, goal.y, marker="X", markersize=10, color="tab:red", markeredgecolor="black",
              zorder=8, ls="none", label="goal")
    draw_walk(axes, outcome.result, landmark=None,
              fov_half_angle=world.sensor.fov_half_angle)
    low_x, high_x, low_y, high_y = view_limits(world, outcome)
    axes.set_aspect("equal", adjustable="box")
    axes.set_xlim(low_x, high_x)
    axes.set_ylim(low_y, high_y)
    axes.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7)
    if title:
        axes.set_title(title, fontsize=10)
    return figure


def velocity_figure(outcome, *, title: str | None = None):
    """CoM x and y velocities and trunk yaw rate against time (paper Fig. 5)."""
    from matplotlib.figure import Figure

    figure = Figure(figsize=(8.0, 3.6))
    axes = figure.subplots()
    draw_velocities(axes, outcome.result)
    axes.set_title(title or "velocities", fontsize=10)
    return figure

