"""Pure planar geometry behind the map model: inflation, shadows, visibility.

Everything here is a function of shapely geometries and numbers; no I/O.

Conventions:
    * Obstacles are closed polygons (holes allowed). A point Q is *hidden*
      from a landmark L when the segment LQ meets an obstacle.
    * Polygonised disks are built so that the approximation errs on the safe
      side for its use (see :func:`outer_disk` and :func:`conservative_buffer`).
"""

from __future__ import annotations

import math

import numpy as np
import shapely
from shapely.geometry import Polygon, box

#: Segments per quarter circle for every buffered or polygonised disk.
QUAD_SEGMENTS = 16

#: GEOS's buffer input simplification tolerance, as a fraction of the distance.
BUFFER_SIMPLIFY_FACTOR = 0.01

#: Grid (m) of the fixed-precision overlay used when GEOS's floating-point
#: overlay fails on nearly degenerate input (coordinates like 1e-124, edges
#: almost touching). Far below the inflation margin, so still conservative.
FALLBACK_GRID = 1e-9

#: Largest angle (rad) an obstacle edge may subtend from the landmark before
#: it is split for shadow projection.
MAX_EDGE_ANGLE = math.radians(20.0)


def outward_radius(radius: float, quad_segments: int = QUAD_SEGMENTS) -> float:
    """Radius of a polygonised circle whose edges stay outside the true circle.

    A regular polygon with ``4 * quad_segments`` vertices on a circle of radius
    ``R`` has its edge midpoints at ``R cos(pi / (4 quad_segments))``. Choosing
    ``R = r / cos(pi / (4 quad_segments))`` puts every edge at distance >= r.

    Args:
        radius: True radius r, in m.
        quad_segments: Segments per quarter circle.

    Returns:
        The vertex radius R, in m.

    """
    return radius / math.cos(math.pi / (4 * quad_segments))


def conservative_buffer(geometry, radius: float, quad_segments: int = QUAD_SEGMENTS):
    """Minkowski sum with a disk, over-approximated.

    shapely's ``buffer`` places its arc vertices on the true circle, so its
    chords cut inside the disk sum (about 1.2 mm for r = 0.25 m at 8 segments
    per quarter). Moreover GEOS simplifies the input ring with a tolerance of
    1 % of the buffer distance before offsetting, which we measured to lose
    up to 0.15 % of the distance near shallow concavities. Buffering by
    :func:`outward_radius` times ``1 + BUFFER_SIMPLIFY_FACTOR`` makes the
    polygon contain every point closer than ``radius`` to ``geometry``.

    Args:
        geometry: A shapely geometry.
        radius: Inflation radius, in m (> 0).
        quad_segments: Segments per quarter circle.

    Returns:
        A polygon containing the true disk sum.

    """
    distance = outward_radius(radius, quad_segments) * (1.0 + BUFFER_SIMPLIFY_FACTOR)
    buffered = geometry.buffer(distance, quad_segs=quad_segments)
    if buffered.area < geometry.area:
        # GEOS 3.14 returns an empty polygon for a box buffered by <= 1e-17 m: keep the geometry
        buffered = shapely.union(buffered, geometry)
    return buffered


def outer_disk(center, radius: float, quad_segments: int = QUAD_SEGMENTS) -> Polygon:
    """A polygon that contains the closed disk (used for keep-out disks)."""
    return shapely.Point(center).buffer(outward_radius(radius, quad_segments), quad_segs=quad_segments)


def inner_disk(center, radius: float, quad_segments: int = QUAD_SEGMENTS) -> Polygon:
    """A polygon contained in the closed disk (used for sensor ranges)."""
    return shapely.Point(center).buffer(radius, quad_segs=quad_segments)


def _rings(polygon: Polygon):
    yield np.asarray(polygon.exterior.coords)
    for interior in polygon.interiors:
        yield np.asarray(interior.coords)


def shadow(landmark_xy, obstacles, reach: float):
    """Exact shadow that polygonal obstacles cast from a point landmark.

    A point Q is in the shadow when the segment from the landmark L to Q
    meets an obstacle. For one obstacle edge (a, b) the points hidden by it
    form the region beyond the edge between the rays L->a and L->b; as a
    polygon this is ``[a, b, L + k (b - L), L + k (a - L)]`` with the far
    points at distance ``>= reach`` from L. The union of these quads over
    every edge facing L (holes included) and of the obstacles themselves is
    the shadow. Edges subtending more than :data:`MAX_EDGE_ANGLE` are split so the
    far chord stays beyond ``reach * cos(MAX_EDGE_ANGLE / 2)``; the far points
    are placed at ``reach / cos(MAX_EDGE_ANGLE / 2)`` so the shadow is exact
    within the disk of radius ``reach`` around L.

    Args:
        landmark_xy: Landmark position (x, y), in m, outside every obstacle.
        obstacles: Iterable of shapely polygons or multipolygons.
        reach: Distance from L up to which the shadow must be exact, in m.

    Returns:
        The shadow as a shapely geometry (possibly empty).

    """
    landmark = np.asarray(landmark_xy, dtype=float)
    far = reach / math.cos(MAX_EDGE_ANGLE / 2.0) * 1.001
    polygons = [
        shapely.geometry.polygon.orient(part, 1.0)
        for polygon in obstacles for part in shapely.get_parts(polygon) if not part.is_empty
    ]
    rings = [ring for polygon in polygons for ring in _rings(polygon)]
    quads = list(edge_shadow_quads(landmark, rings, far)) if rings else []
    pieces = polygons + quads
    if not pieces:
        return Polygon()
    # The snap-rounding overlay (grid_size) is used on purpose: GEOS 3.14's
    # floating-point unary union of these many quads sharing vertices was
    # measured to drop part of the shadow silently (0.34 m² on a hypothesis
    # example), and to raise TopologyExceptions on nearly degenerate input.
    try:
        union = shapely.union_all(pieces, grid_size=FALLBACK_GRID)
    except shapely.errors.GEOSException:
        snapped = [shapely.set_precision(shapely.make_valid(piece), FALLBACK_GRID) for piece in pieces]
        union = shapely.union_all(snapped, grid_size=FALLBACK_GRID)
    return union if union.is_valid else shapely.make_valid(union)


def overlay(operation, first, second):
    """``operation(first, second)`` (shapely.intersection, difference, ...), robustly.

    GEOS's floating-point overlay can fail with a ``TopologyException`` on
    nearly degenerate input; it is then redone in fixed precision on a
    :data:`FALLBACK_GRID` grid.
    """
    try:
        return operation(first, second)
    except shapely.errors.GEOSException:
        pass
    first, second = (shapely.set_precision(shapely.make_valid(item), FALLBACK_GRID)
                     for item in (first, second))
    return operation(first, second, grid_size=FALLBACK_GRID)


def edge_shadow_quads(landmark: np.ndarray, rings: list[np.ndarray], far: float) -> np.ndarray:
    """Shadow quads ``[a, b, L + far u_b, L + far u_a]`` of every ring edge (vectorised).

    Only edges facing the landmark are used (a ray from L enters the obstacle
    through one of them), edges are split into pieces subtending at most
    :data:`MAX_EDGE_ANGLE`, and edges collinear with the landmark are skipped.

    Args:
        landmark: Landmark position L, ``(2,)``, in m.
        rings: Closed rings, each ``(k, 2)`` with the first point repeated last,
            oriented with the solid on their left (exterior counter-clockwise,
            holes clockwise).
        far: Distance of the far points from L, in m.

    Returns:
        Array of shapely polygons.
    """
    starts = np.concatenate([ring[:-1] for ring in rings])
    ends = np.concatenate([ring[1:] for ring in rings])
    relative_a, relative_b = starts - landmark, ends - landmark
    cross = relative_a[:, 0] * relative_b[:, 1] - relative_a[:, 1] * relative_b[:, 0]
    dot = np.sum(relative_a * relative_b, axis=1)
    sweep = np.arctan2(cross, dot)
    # With the solid on the left of every ring, L sees the outer side of the
    # edge a -> b when cross(a - L, b - L) < 0: only those edges can be where
    # a ray from L enters the obstacle, so only they cast shadow quads.
    keep = (np.abs(sweep) >= 1e-12) & (cross < 0.0)
    starts, ends, sweep = starts[keep], ends[keep], sweep[keep]
    pieces = np.maximum(1, np.ceil(np.abs(sweep) / MAX_EDGE_ANGLE)).astype(int)
    edge = np.repeat(np.arange(len(starts)), pieces)
    offset = np.arange(len(edge)) - np.repeat(np.cumsum(pieces) - pieces, pieces)
    # Split at equal angles seen from L (equal lengths would not bound the
    # angle of a piece near L): the ray at angle psi meets a + t (b - a) at
    # t = cross(a - L, u) / cross(u, b - a), u = (cos psi, sin psi).
    start_angle = np.arctan2(starts[:, 1] - landmark[1], starts[:, 0] - landmark[0])
    near_a = _along_edge(landmark, starts, ends, edge, start_angle, sweep, offset / pieces[edge])
    near_b = _along_edge(landmark, starts, ends, edge, start_angle, sweep, (offset + 1) / pieces[edge])
    far_a = landmark + far * _units(near_a - landmark)
    far_b = landmark + far * _units(near_b - landmark)
    quads = shapely.polygons(np.stack([near_a, near_b, far_b, far_a, near_a], axis=1))
    invalid = ~shapely.is_valid(quads)
    if invalid.any():
        quads[invalid] = shapely.make_valid(quads[invalid])
    return quads


def _along_edge(landmark, starts, ends, edge, start_angle, sweep, fraction) -> np.ndarray:
    """Points of edges ``edge`` seen from the landmark at ``fraction`` of their sweep."""
    angle = start_angle[edge] + fraction * sweep[edge]
    unit = np.stack([np.cos(angle), np.sin(angle)], axis=1)
    relative = starts[edge] - landmark
    direction = ends[edge] - starts[edge]
    numerator = relative[:, 0] * unit[:, 1] - relative[:, 1] * unit[:, 0]
    denominator = unit[:, 0] * direction[:, 1] - unit[:, 1] * direction[:, 0]
    t = np.clip(numerator / denominator, 0.0, 1.0)
    t = np.where(fraction <= 0.0, 0.0, np.where(fraction >= 1.0, 1.0, t))
    return starts[edge] + t[:, None] * direction


def _units(vectors: np.ndarray) -> np.ndarray:
    return vectors / np.hypot(vectors[:, 0], vectors[:, 1])[:, None]


def bounds_box(bounds) -> Polygon:
    """The rectangle ``(xmin, ymin, xmax, ymax)`` as a polygon."""
    return box(*bounds)


def farthest_corner_distance(point, bounds) -> float:
    """Largest distance from ``point`` to a corner of ``bounds``, in m."""
    xmin, ymin, xmax, ymax = bounds
    corners = np.array([[xmin, ymin], [xmin, ymax], [xmax, ymin], [xmax, ymax]])
    return float(np.max(np.hypot(*(corners - np.asarray(point)).T)))
