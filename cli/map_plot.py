"""Drawing maps: obstacles, inflated obstacles, shadows, sensor ranges, free space.

matplotlib is imported lazily and no GUI backend is ever selected: figures are
``matplotlib.figure.Figure`` objects rendered by their own canvas.
"""

from __future__ import annotations

import math

import numpy as np
import shapely

#: One colour per landmark (cycled).
LANDMARK_COLOURS = ("#d4a017", "#7b3294", "#008837", "#e66101", "#0571b0")


def new_figure(width: float = 7.0, height: float = 6.0):
    """A new Agg-safe figure and its single axes (equal aspect)."""
    from matplotlib.figure import Figure

    figure = Figure(figsize=(width, height))
    axes = figure.subplots()
    axes.set_aspect("equal")
    return figure, axes


def fill_geometry(axes, geometry, **style) -> None:
    """Fill a shapely (multi)polygon, holes included, on matplotlib axes."""
    from matplotlib.patches import PathPatch
    from matplotlib.path import Path

    for polygon in shapely.get_parts(geometry):
        if polygon.is_empty or polygon.geom_type != "Polygon":
            continue
        vertices, codes = [], []
        for ring in [polygon.exterior, *polygon.interiors]:
            coords = np.asarray(ring.coords)
            vertices.extend(coords)
            codes.extend([Path.MOVETO] + [Path.LINETO] * (len(coords) - 2) + [Path.CLOSEPOLY])
        axes.add_patch(PathPatch(Path(np.asarray(vertices), codes), **style))
        style.pop("label", None)


def draw_map(axes, world, *, landmarks=None, shadows: bool = True, ranges: bool = True,
             free_space: bool = False, inflated: bool = True) -> None:
    """Draw a map on matplotlib axes.

    Args:
        axes: Matplotlib axes.
        world: A :class:`visiwalk.maps.Map`.
        landmarks: Indices or names of the landmarks whose shadows and ranges
            to draw (all by default).
        shadows: Draw each landmark's shadow.
        ranges: Draw each landmark's sensing range circles.
        free_space: Outline each landmark's free space.
        inflated: Draw the obstacles inflated by the robot radius.

    """
    xmin, ymin, xmax, ymax = world.bounds
    axes.plot([xmin, xmax, xmax, xmin, xmin], [ymin, ymin, ymax, ymax, ymin], color="black", lw=1.0)
    selected = range(len(world.landmarks)) if landmarks is None else [
        world.landmark_index(key) for key in landmarks
    ]
    for index in selected:
        landmark = world.landmarks[index]
        colour = LANDMARK_COLOURS[index % len(LANDMARK_COLOURS)]
        if shadows and world.obstacles:
            fill_geometry(axes, world.shadow(index), facecolor=colour, alpha=0.15, edgecolor="none",
                          label=f"shadow of {landmark.name}")
        if free_space:
            for polygon in shapely.get_parts(world.free_space(index)):
                for ring in [polygon.exterior, *polygon.interiors]:
                    coords = np.asarray(ring.coords)
                    axes.plot(coords[:, 0], coords[:, 1], color=colour, lw=0.6, ls=":")
        if ranges:
            angles = np.linspace(0.0, 2.0 * math.pi, 181)
            for radius in (landmark.range_min, landmark.range_max):
                if 0.0 < radius < 1e6:
                    axes.plot(landmark.position[0] + radius * np.cos(angles),
                              landmark.position[1] + radius * np.sin(angles),
                              color=colour, lw=0.7, ls="--")
        axes.plot(*landmark.position, marker="*", markersize=14, color=colour,
                  markeredgecolor="black", zorder=6, ls="none", label=f"landmark {landmark.name}")
    if world.obstacles:
        if inflated:
            fill_geometry(axes, world.inflated_obstacles, facecolor="none", edgecolor="0.45",
                          lw=0.8, ls="--", label="inflated by robot radius")
        fill_geometry(axes, world.obstacle_geometry, facecolor="0.35", edgecolor="black", lw=0.8,
                      label="obstacle")
    margin = 0.02 * max(xmax - xmin, ymax - ymin)
    axes.set_xlim(xmin - margin, xmax + margin)
    axes.set_ylim(ymin - margin, ymax + margin)
    axes.set_xlabel("x [m]")
    axes.set_ylabel("y [m]")
