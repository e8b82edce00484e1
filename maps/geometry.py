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
    return geometry.buffer(distance, quad_segs=quad_segments)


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
    every edge (holes included) and of the obstacles themselves is the
    shadow. Edges subtending more than :data:`MAX_EDGE_ANGLE` are split so the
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
    quads = []
    polygons = [
        part for polygon in obstacles for part in shapely.get_parts(polygon) if not part.is_empty
    ]
    for polygon in polygons:
        for ring in _rings(polygon):
            starts, ends = ring[:-1], ring[1:]
            for a, b in zip(starts, ends, strict=True):
                quads.extend(_edge_shadow_quads(landmark, a, b, far))
    pieces = polygons + quads
    if not pieces:
        return Polygon()
    return shapely.union_all(pieces)


def _edge_shadow_quads(landmark: np.ndarray, a: np.ndarray, b: np.ndarray, far: float):
    relative_a, relative_b = a - landmark, b - landmark
    cross = relative_a[0] * relative_b[1] - relative_a[1] * relative_b[0]
    dot = float(relative_a @ relative_b)
    angle = abs(math.atan2(cross, dot))
    if angle < 1e-12:
        return []
    pieces = max(1, math.ceil(angle / MAX_EDGE_ANGLE))
    quads = []
    fractions = np.linspace(0.0, 1.0, pieces + 1)
    points = a + fractions[:, None] * (b - a)
    for start, end in zip(points[:-1], points[1:], strict=True):
        far_start = landmark + far * _unit(start - landmark)
        far_end = landmark + far * _unit(end - landmark)
        quad = Polygon([start, end, far_end, far_start])
        if not quad.is_valid:
            quad = shapely.make_valid(quad)
        quads.append(quad)
    return quads


def _unit(vector: np.ndarray) -> np.ndarray:
    return vector / math.hypot(vector[0], vector[1])


def bounds_box(bounds) -> Polygon:
    """The rectangle ``(xmin, ymin, xmax, ymax)`` as a polygon."""
    return box(*bounds)


def farthest_corner_distance(point, bounds) -> float:
    """Largest distance from ``point`` to a corner of ``bounds``, in m."""
    xmin, ymin, xmax, ymax = bounds
    corners = np.array([[xmin, ymin], [xmin, ymax], [xmax, ymin], [xmax, ymax]])
    return float(np.max(np.hypot(*(corners - np.asarray(point)).T)))
