"""Drawing a heading field in the style of Garcia et al. 2013, Fig. 3.

Regions of the synthesis in colour, arrows of the optimal heading theta*
(black: forward, white: backward, i.e. the robot walks opposite to the arrow),
the locus of in-place rotations, and optionally (Fig. 3(b)) the lateral band
with its lateral-motion arrows. matplotlib is imported lazily; no GUI backend
is ever selected.
"""

from __future__ import annotations

import math

import numpy as np

from visiwalk.planner.canonical import WORDS
from visiwalk.planner.field import HeadingField
from visiwalk.planner.partition import rotation_locus, special_points

#: Display categories: (label, colour). "S" is split by the sign of v*.
CATEGORIES: tuple[tuple[str, str], ...] = (
    ("S forward (wedge)", "#ffffbf"),
    ("S backward (lens)", "#d9ef8b"),
    ("S T", "#fdae61"),
    ("S T*T", "#c2a5cf"),
    ("S T*T S", "#e34a33"),
    ("T*T", "#abd9e9"),
    ("T*T S", "#74add1"),
    ("T S", "#3a62a8"),
    ("T", "#999999"),
    ("S(O)S behind the landmark", "#bdbdbd"),
    ("undefined", "#ffffff"),
)
#: Approximate number of theta* arrows along the longer side of the grid.
ARROWS_ALONG = 32


def _categories(field: HeadingField) -> np.ndarray:
    """Display category index of every node."""
    region = field.region.astype(int)
    category = np.full(region.shape, len(CATEGORIES) - 1)
    s_code = WORDS.index("S")
    category[(region == s_code) & (field.v > 0)] = 0
    category[(region == s_code) & (field.v <= 0)] = 1
    for code, word in enumerate(WORDS):
        if word != "S":
            category[region == code] = code + 1
    return category


def draw_field(axes, field: HeadingField, *, lateral: bool = False, arrow_width: float = 0.0031,
               alpha: float = 1.0, special: bool = True) -> np.ndarray:
    """Draw a heading field on existing axes: regions, θ* arrows, the rotation locus.

    Args:
        axes: Matplotlib axes.
        field: The field to draw.
        lateral: Draw the lateral band and its lateral-motion arrows (Fig. 3(b)).
        arrow_width: Quiver shaft width, as a fraction of the axes width.
        alpha: Opacity of the region colours (lower it to draw a walk on top).
        special: Mark the special points C*, P2, P3.

    Returns:
        The display category of every node (for legends).
    """
    from matplotlib.colors import BoundaryNorm, ListedColormap

    xmin, xmax, ymin, ymax = field.extent
    half = 0.5 * field.resolution
    category = _categories(field)
    colours = [colour for _, colour in CATEGORIES]
    colour_map = ListedColormap(colours)
    norm = BoundaryNorm(np.arange(len(colours) + 1) - 0.5, len(colours))
    axes.imshow(category, origin="lower", cmap=colour_map, norm=norm, interpolation="nearest", alpha=alpha,
                extent=(xmin - half, xmax + half, ymin - half, ymax + half))

    band = field.lateral if lateral else np.zeros(field.shape, dtype=bool)
    if lateral and band.any():
        overlay = np.zeros((*field.shape, 4))
        overlay[band] = (1.0, 1.0, 1.0, 0.55)
        axes.imshow(overlay, origin="lower", interpolation="nearest",
                    extent=(xmin - half, xmax + half, ymin - half, ymax + half))

    ny, nx = field.shape
    stride = max(1, round(max(nx, ny) / ARROWS_ALONG))
    spacing = stride * field.resolution
    iy, ix = np.meshgrid(np.arange(stride // 2, ny, stride), np.arange(stride // 2, nx, stride),
                         indexing="ij")
    keep = (field.region[iy, ix] >= 0) & ~band[iy, ix]
    arrow_style = dict(angles="xy", scale_units="xy", scale=1.0 / (0.75 * spacing), pivot="mid",
                       width=arrow_width, headwidth=4.0, headlength=4.5,
                       headaxislength=4.0)
    for forward, face, edge in ((True, "black", "black"), (False, "white", "black")):
        chosen = keep & ((field.v[iy, ix] > 0) == forward)
        if not chosen.any():
            continue
        theta = field.theta[iy[chosen], ix[chosen]]
        axes.quiver(field.x[ix[chosen]], field.y[iy[chosen]], np.cos(theta), np.sin(theta),
                    color=face, edgecolor=edge, linewidth=0.0 if forward else 0.5, zorder=3,
                    **arrow_style)

    if lateral and band.any():
        fine = max(1, round(0.6 * stride))
        jy, jx = np.meshgrid(np.arange(0, ny, fine), np.arange(0, nx, fine), indexing="ij")
        chosen = band[jy, jx]
        px, py = field.x[jx[chosen]], field.y[jy[chosen]]
        psi = np.arctan2(py - field.landmark[1], px - field.landmark[0])
        sign = field.lateral_sign[jy[chosen], jx[chosen]]
        axes.quiver(px, py, -sign * np.sin(psi), sign * np.cos(psi), color="#0030ff", zorder=4,
                    **{**arrow_style, "scale": 1.0 / (0.6 * spacing)})

    goal = field.goal.xy
    for points in rotation_locus(goal, field.fov, field.landmark,
                                 spacing=0.2 * field.resolution):
        axes.plot(points[:, 0], points[:, 1], color="#111111", linewidth=2.2, zorder=5)
    if special and field.fov.half_angle < math.pi / 2:
        for name, points in special_points(goal, field.fov, field.landmark).items():
            for point in points:
                if xmin <= point[0] <= xmax and ymin <= point[1] <= ymax:
                    axes.plot(point[0], point[1], "o", color="black", markersize=3.5, zorder=6)
                    axes.annotate(name, point, xytext=(4, 4), textcoords="offset points",
                                  fontsize=8, zorder=6,
                                  bbox=dict(boxstyle="round,pad=0.15", facecolor="white",
                                            edgecolor="none", alpha=0.75))
    return category


def field_legend_handles(field: HeadingField, category: np.ndarray, lateral: bool) -> list:
    """Legend handles of :func:`draw_field`: the regions present, the θ* arrows, the locus, the band.

    Args:
        field: The field drawn.
        category: What :func:`draw_field` returned.
        lateral: Whether the lateral band was drawn.
    """
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    present = set(np.unique(category).tolist())
    handles = [Patch(facecolor=colour, edgecolor="#555555", label=label)
               for index, (label, colour) in enumerate(CATEGORIES) if index in present]
    handles += [
        Line2D([], [], color="black", marker=r"$\rightarrow$", markersize=12, linestyle="none",
               label="θ*, v* = +1 (forward)"),
        Line2D([], [], color="white", markeredgecolor="black", marker=r"$\rightarrow$",
               markersize=12, linestyle="none", label="θ*, v* = −1 (walks backward)"),
        Line2D([], [], color="#111111", linewidth=2.2, label="locus of in-place rotations"),
    ]
    if lateral and field.lateral.any():
        handles += [
            Patch(facecolor="white", edgecolor="#555555", label=f"lateral band ({field.lateral_width:g} m)"),
            Line2D([], [], color="#0030ff", marker=r"$\rightarrow$", markersize=12, linestyle="none",
                   label="lateral motion"),
        ]
    return handles


def field_figure(field: HeadingField, lateral: bool = False, width: float = 9.0):
    """The Fig. 3 style picture of a heading field.

    Args:
        field: The field to draw.
        lateral: Draw the lateral band and its lateral-motion arrows
            (Fig. 3(b)) instead of theta* inside the band.
        width: Figure width, in inches.

    Returns:
        A ``matplotlib.figure.Figure``.

    """
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D

    xmin, xmax, ymin, ymax = field.extent
    half = 0.5 * field.resolution
    aspect = (ymax - ymin) / (xmax - xmin)
    figure = Figure(figsize=(width, max(3.0, min(width * aspect * 0.78, 2.0 * width))))
    axes = figure.subplots()
    axes.set_aspect("equal")
    category = draw_field(axes, field, lateral=lateral, arrow_width=0.0022 * width / 9.0 * 1.4)
    goal = field.goal.xy
    axes.plot(*field.landmark, marker="*", markersize=16, color="#ffd700",
              markeredgecolor="black", zorder=7, linestyle="none")
    axes.plot(*goal, marker="o", markersize=8, color="#d7191c", markeredgecolor="black", zorder=7)
    yaw_length = 0.06 * max(xmax - xmin, ymax - ymin)
    axes.annotate("", xy=(goal[0] + yaw_length * math.cos(field.goal.yaw),
                          goal[1] + yaw_length * math.sin(field.goal.yaw)), xytext=goal,
                  arrowprops=dict(arrowstyle="->", color="#d7191c", linewidth=1.6), zorder=7)

    axes.set_xlim(xmin - half, xmax + half)
    axes.set_ylim(ymin - half, ymax + half)
    axes.set_xlabel("x [m]")
    axes.set_ylabel("y [m]")
    title = "lateral motion near the rotation locus" if lateral else "optimal heading θ*"
    axes.set_title(
        f"{title}: goal ({goal[0]:g}, {goal[1]:g}), landmark ({field.landmark[0]:g}, "
        f"{field.landmark[1]:g}), φ = {math.degrees(field.fov.half_angle):g}°",
        fontsize=10,
    )
    handles = field_legend_handles(field, category, lateral)
    handles += [
        Line2D([], [], color="#ffd700", markeredgecolor="black", marker="*", markersize=12,
               linestyle="none", label="landmark"),
        Line2D([], [], color="#d7191c", markeredgecolor="black", marker="o", linestyle="none",
               label="goal (arrow: goal yaw)"),
    ]
    axes.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8,
                frameon=False)
    return figure
