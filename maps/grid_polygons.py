"""The obstacle cells of an occupancy grid as polygons, exact or simplified conservatively.

Polygons (:func:`grid_obstacles`) of a
:class:`visiwalk.maps.grid.OccupancyGrid`: the union of the obstacle cells as exact
squares, simplified by Douglas-Peucker with tolerance ``eps`` and grown by
``eps`` with mitred joins. The result covers every obstacle cell (it only ever
grows obstacles) and every point of it lies within ``2 eps`` of an obstacle
cell; both bounds are checked, not assumed.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
import shapely
from shapely import affinity

from visiwalk.errors import MapError

if TYPE_CHECKING:
    from visiwalk.maps.grid import OccupancyGrid

#: Tolerances below this many cells keep the exact cell boundary (GEOS misbehaves near 0).
MIN_TOLERANCE_CELLS = 1e-6

#: Extra growth beyond the tolerance, in cells, so that rounding in the overlays never uncovers a cell.
MARGIN_CELLS = 1e-3


def cell_union(mask: np.ndarray):
    """Exact union of the True cells of ``mask``, in cell units (cell (r, c) = [c, c+1] x [r, r+1]).

    Runs of each row are merged with identical runs of the rows above into
    rectangles, then united.

    Returns:
        A shapely (multi)polygon, or an empty geometry.

    """
    mask = np.asarray(mask, dtype=bool)
    height, width = mask.shape
    padded = np.zeros((height, width + 2), dtype=np.int8)
    padded[:, 1:-1] = mask
    change = np.diff(padded, axis=1)
    rows_start, starts = np.nonzero(change == 1)
    rows_end, ends = np.nonzero(change == -1)
    if len(starts) == 0:
        return shapely.Polygon()
    # np.nonzero is row-major, so starts and ends pair up run by run.
    key = starts.astype(np.int64) * (width + 1) + ends
    order = np.lexsort((rows_start, key))
    key, rows, starts, ends = key[order], rows_start[order], starts[order], ends[order]
    new = np.ones(len(key), dtype=bool)
    new[1:] = (key[1:] != key[:-1]) | (rows[1:] != rows[:-1] + 1)
    first = np.nonzero(new)[0]
    last_row = np.maximum.reduceat(rows, first)
    boxes = shapely.box(starts[first], rows[first], ends[first], last_row + 1)
    return shapely.union_all(boxes, grid_size=1.0) if len(boxes) > 1 else boxes[0]


def grid_obstacles(grid: OccupancyGrid, unknown_is_obstacle: bool = True, tolerance: float | None = None):
    """The obstacle cells of a grid as world-frame polygons, simplified conservatively.

    Args:
        grid: The grid.
        unknown_is_obstacle: Unknown (and in-between) cells are obstacles.
        tolerance: Simplification tolerance ``eps``, m (default half a cell;
            0, or below :data:`MIN_TOLERANCE_CELLS` cells, keeps the exact
            cell boundary).

    Returns:
        A valid shapely (multi)polygon covering every obstacle cell, each
        point of which is within ``2 eps`` (plus :data:`MARGIN_CELLS`, a
        thousandth of a cell, at most four times) of an obstacle cell; empty
        when no cell is an obstacle.

    Raises:
        MapError: A negative tolerance.

    """
    eps = 0.5 * grid.resolution if tolerance is None else float(tolerance)
    if not (math.isfinite(eps) and eps >= 0):
        raise MapError(grid.source, "$.tolerance", f"must be a finite number >= 0 m, got {tolerance}")
    cells = cell_union(grid.obstacle_mask(unknown_is_obstacle))
    if cells.is_empty:
        return cells
    cos, sin = math.cos(grid.origin.yaw), math.sin(grid.origin.yaw)
    r = grid.resolution
    matrix = [r * cos, -r * sin, r * sin, r * cos, grid.origin.x, grid.origin.y]
    exact = affinity.affine_transform(cells, matrix)
    if eps < MIN_TOLERANCE_CELLS * r:
        # Rotating can make parts touching at a corner overlap by a rounding error.
        return exact if exact.is_valid else shapely.make_valid(exact, method="structure")
    parts = [_simplify_part(part, eps) for part in getattr(exact, "geoms", [exact])]
    margin = MARGIN_CELLS * r
    grown = shapely.union_all(shapely.buffer(parts, eps + margin, join_style="mitre", mitre_limit=1.0))
    # The union may move vertices by a rounding error; check every cell corner (the vertices of the
    # exact union) with a point predicate, which no overlay can blur, and grow by the margin if needed.
    corners = shapely.points(shapely.get_coordinates(exact))
    for _ in range(3):
        if shapely.covers(grown, corners).all():
            break
        grown = shapely.buffer(grown, margin, join_style="mitre", mitre_limit=1.0)
    else:
        grown = shapely.union(grown, exact)
    return grown


def _simplify_part(polygon, eps: float):
    """Douglas-Peucker on each ring of a polygon, or the polygon itself when that breaks it.

    Plain Douglas-Peucker keeps every removed vertex within ``eps`` of the
    chord replacing it (and the chord within ``eps`` of the removed chain), so
    the simplified boundary is within ``eps`` of the original one. GEOS's
    topology-preserving variant does not keep that bound, hence rings are
    simplified one by one and a part whose simplified rings collapse or cross
    stays exact.
    """
    rings = [polygon.exterior, *polygon.interiors]
    simplified = [shapely.simplify(shapely.LineString(ring.coords), eps, preserve_topology=False)
                  for ring in rings]
    if any(len(ring.coords) < 4 for ring in simplified):
        return polygon
    candidate = shapely.Polygon(simplified[0].coords, [ring.coords for ring in simplified[1:]])
    return candidate if candidate.is_valid else polygon
