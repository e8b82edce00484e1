"""Drawing a global plan: map, shadows, roadmap, sub-goals, primitives, footprints.

matplotlib is imported lazily (inside the functions) and no GUI backend is
selected: figures are ``matplotlib.figure.Figure`` objects. Colours: each
sub-segment's path takes its landmark's colour (as in the map figures), left
soles red, right soles blue.
"""

from __future__ import annotations

import math

import numpy as np

from visiwalk.cli.map_plot import LANDMARK_COLOURS, draw_map, new_figure
from visiwalk.maps.types import sole_corners

LEFT_COLOUR = "tab:red"
RIGHT_COLOUR = "tab:blue"


def draw_roadmap(axes, roadmap, *, colour: str = "0.6") -> None:
    """Draw every roadmap edge as a thin line and the milestones as dots."""
    from matplotlib.collections import LineCollection

    if roadmap is None or roadmap.size == 0:
        return
    segments = np.stack([roadmap.vertices[roadmap.edges[:, 0]], roadmap.vertices[roadmap.edges[:, 1]]],
                        axis=1)
    axes.add_collection(LineCollection(segments, colors=colour, linewidths=0.25, alpha=0.6, zorder=1,
                                       label=f"roadmap ({roadmap.size} milestones)"))
    axes.plot(roadmap.vertices[:, 0], roadmap.vertices[:, 1], ".", color=colour, markersize=1.0,
              zorder=1)


def draw_soles(axes, footsteps, foot_length: float, foot_width: float, *,
               highlighted: frozenset[int] | set[int] = frozenset(), zorder: float = 4) -> None:
    """Draw sole rectangles at their yaw (left red, right blue): the one sole drawing of the plots.

    Args:
        axes: matplotlib axes.
        footsteps: Objects with ``index``, ``side`` ("left" | "right") and
            ``pose`` (``x, y, yaw`` in m, rad): plan footprints or walk footsteps.
        foot_length: Sole length, in m.
        foot_width: Sole width, in m.
        highlighted: Indices drawn stronger and hatched (the double-support
            stances of a walk).
        zorder: Drawing order of the soles.
    """
    from matplotlib.patches import Polygon

    labelled = set()
    for step in footsteps:
        corners = sole_corners(step.pose, foot_length, foot_width)
        colour = LEFT_COLOUR if step.side == "left" else RIGHT_COLOUR
        label = None if step.side in labelled else f"{step.side} sole"
        labelled.add(step.side)
        strong = step.index in highlighted
        axes.add_patch(Polygon(corners, closed=True, facecolor=colour, edgecolor=colour,
                               alpha=0.35 if strong else 0.25, lw=1.6 if strong else 0.6,
                               hatch="///" if strong else None, zorder=zorder, label=label))


def plan_figure(world, result, *, roadmap=None, title: str | None = None):
    """The picture of ``visiwalk plan --plot``.

    Args:
        world: The :class:`visiwalk.maps.Map`.
        result: The :class:`visiwalk.planner.plan_result.GlobalPlan`.
        roadmap: A roadmap to draw (``--plot-roadmap``), or None.
        title: Figure title (a default summary otherwise).

    Returns:
        A ``matplotlib.figure.Figure``.

    """
    figure, axes = new_figure(8.0, 6.5)
    draw_map(axes, world)
    draw_roadmap(axes, roadmap)
    if result.roadmap_path is not None:
        points = result.roadmap_path.points
        axes.plot(points[:, 0], points[:, 1], color="0.25", lw=0.9, ls=":", zorder=3,
                  label="shortest roadmap path")
    drawn = set()
    for segment in result.subsegments:
        index = world.landmark_index(segment.landmark)
        colour = LANDMARK_COLOURS[index % len(LANDMARK_COLOURS)]
        rows = segment.path.sample(0.02)
        label = None if segment.landmark in drawn else f"primitives keeping {segment.landmark} in view"
        drawn.add(segment.landmark)
        axes.plot(rows[:, 0], rows[:, 1], color=colour, lw=1.8, zorder=5, label=label)
    draw_soles(axes, result.footprints, world.robot.foot_length, world.robot.foot_width)
    arrow = 0.3
    for position, pose in enumerate(result.subgoals):
        axes.plot(pose.x, pose.y, "o", color="white", markeredgecolor="black", markersize=5, zorder=7,
                  label="sub-goal q_s" if position == 0 else None)
        axes.arrow(pose.x, pose.y, arrow * math.cos(pose.yaw), arrow * math.sin(pose.yaw), width=0.012,
                   color="black", length_includes_head=True, zorder=7)
    for pose, marker, name in ((result.start, "o", "start"), (result.goal, "X", "goal")):
        axes.plot(pose.x, pose.y, marker=marker, color="tab:green", markeredgecolor="black",
                  markersize=9, ls="none", zorder=8, label=name)
        axes.arrow(pose.x, pose.y, 1.5 * arrow * math.cos(pose.yaw), 1.5 * arrow * math.sin(pose.yaw),
                   width=0.02, color="tab:green", length_includes_head=True, zorder=8)
    if title is None:
        words = ", ".join(segment.word for segment in result.subsegments[:6])
        more = ", ..." if len(result.subsegments) > 6 else ""
        title = (f"{world.name}: {len(result.subsegments)} sub-segments ({words}{more}), "
                 f"{result.length:.2f} m, {len(result.footprints)} footsteps")
    axes.set_title(title, fontsize=9)
    axes.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7)
    return figure
