"""Convex collision-free regions around a seed point, as a fixed number of half-planes.

The pattern generator keeps its previewed footsteps and CoM samples in such a
region (construction below). For a seed ``s`` (the support foot, or the
CoM) and obstacles ``O`` inflated by a radius ``r`` (the sole's half-diagonal
for a foot centre: every sole rectangle, whatever its yaw, lies in the disk of
that radius around its centre; the robot radius for the CoM), the region is

    R = { p : a_i · p <= b_i,  i = 0 .. K - 1 }

with ``K`` fixed (:data:`DEFAULT_ROWS`), so a QP that takes ``(a_i, b_i)`` as
parameters keeps its structure. ``R`` never meets ``O ⊕ disk(r)``, contains
``s`` when ``s`` is free, and contains the disk of radius ``d / √2`` around
``s`` with ``d`` the distance from ``s`` to the nearest inflated obstacle or
border (``d`` itself unless the row budget runs out, see below).

Construction (the separating step of IRIS, Deits and Tedrake 2015, with the
ellipsoid fixed to a ball at ``s``):

1. ``B``: the box ``|p - s|_inf <= reach`` intersected with the map bounds
   eroded by ``r`` (4 rows). ``R_0 = B``.
2. While ``O_r ∩ R_j`` is not empty (``O_r`` the inflated obstacles): let
   ``c`` be its point nearest ``s``, at distance ``d_j``, and add the
   half-plane ``H_j = {p : n · p <= n · c - δ}`` with ``n = (c - s) / d_j``
   (the tangent at ``c`` of the disk of radius ``d_j`` around ``s``, moved
   by ``δ`` = :data:`SEPARATION` towards ``s`` for a strict separation);
   ``R_{j+1} = R_j ∩ H_j``. ``s`` stays inside (``n · s = n · c - d_j``).
   For a convex obstacle ``P`` with nearest point ``c`` the projection
   inequality ``n · (p - c) >= 0`` for all ``p`` in ``P`` says ``H_j``
   excludes all of ``P``; for a non-convex one (or overlapping inflated
   obstacles) it excludes at least a neighbourhood of ``c``, and the loop
   goes on with what is left, which is farther from ``s``.
3. Row budget. If ``K - 4`` obstacle rows are used and ``O_r ∩ R_j`` is still
   not empty, its nearest point is at ``d_j`` from ``s``: the open disk of
   radius ``d_j`` misses ``O_r ∩ R_j``, and so does the box of half-size
   ``d_j / √2`` (inscribed in that disk). The box rows shrink to it (still
   4 rows) and the loop ends: ``R`` is then free by construction.
4. Unused rows are padded with ``0 · p <= 1`` (always true).

Every half-plane is at distance ``>= d`` (the seed's clearance) from ``s``,
so ``R`` contains the disk of radius ``min(d, reach)`` unless step 3 ran
(then ``min(d, reach) / √2`` at least). The loop ends after at most
``K - 4`` rows.

A seed inside ``O_r`` (possible under localisation noise: the seed is an
estimate) is first moved to the nearest free point (:meth:`RegionBuilder.free_seed`), so
that the region is a free neighbourhood of where the robot believes it is;
the region then does not contain the original seed.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import Polygon

from visiwalk.maps import geometry

#: Default number of half-plane rows of a region (4 box rows + 6 obstacle rows).
DEFAULT_ROWS = 10

#: Default half-size of the box around the seed, m.
DEFAULT_REACH = 1.5

#: Strict separation between a region and the obstacles, m.
SEPARATION = 1e-6

#: How far inside the free set a seed in (or within this of a) collision is moved, m.
SEED_PUSH = 1e-3

#: The padding row ``0 · p <= 1``.
PADDING_OFFSET = 1.0


@dataclass(frozen=True)
class ConvexRegion:
    """The region ``{p : normals @ p <= offsets}`` (world frame).

    Attributes:
        normals: ``(K, 2)`` row normals ``a_i`` (unit or zero for padding).
        offsets: ``(K,)`` right-hand sides ``b_i``, m.
        seed: The seed the region was grown from (after :func:`free_seed`).
        used: Number of rows that are not padding.
    """

    normals: np.ndarray
    offsets: np.ndarray
    seed: np.ndarray
    used: int

    @property
    def rows(self) -> int:
        """``K``."""
        return int(len(self.offsets))

    def contains(self, points, tolerance: float = 0.0) -> np.ndarray:
        """Whether points ``(..., 2)`` satisfy every row (within ``tolerance``, m)."""
        points = np.asarray(points, dtype=float)
        values = points @ self.normals.T - self.offsets
        return np.all(values <= tolerance, axis=-1)

    def polygon(self) -> Polygon:
        """The region as a shapely polygon (empty if infeasible)."""
        active = self.normals[: self.used]
        box_rows = _box_from_rows(active[:4], self.offsets[:4])
        vertices = box_rows
        for normal, offset in zip(active[4:], self.offsets[4 : self.used], strict=True):
            vertices = clip_convex(vertices, normal, offset)
            if len(vertices) < 3:
                return Polygon()
        return Polygon(vertices) if len(vertices) >= 3 else Polygon()

    def translated(self, shift) -> ConvexRegion:
        """The region moved by ``shift`` (m): ``{p + shift : p in R}``."""
        shift = np.asarray(shift, dtype=float)
        offsets = self.offsets + self.normals @ shift
        return ConvexRegion(self.normals, offsets, self.seed + shift, self.used)


def clip_convex(vertices: np.ndarray, normal: np.ndarray, offset: float) -> np.ndarray:
    """Sutherland-Hodgman: the convex polygon ``vertices`` cut by ``normal · p <= offset``."""
    if len(vertices) == 0:
        return vertices
    values = vertices @ normal - offset
    kept = []
    count = len(vertices)
    for index in range(count):
        current, following = vertices[index], vertices[(index + 1) % count]
        value, next_value = values[index], values[(index + 1) % count]
        if value <= 0.0:
            kept.append(current)
        if (value < 0.0 < next_value) or (next_value < 0.0 < value):
            fraction = value / (value - next_value)
            kept.append(current + fraction * (following - current))
    return np.array(kept) if kept else np.zeros((0, 2))


def _box_from_rows(normals: np.ndarray, offsets: np.ndarray) -> np.ndarray:
    """Corners of the axis-aligned box of the first four rows (+x, -x, +y, -y)."""
    xmax, xmin, ymax, ymin = offsets[0], -offsets[1], offsets[2], -offsets[3]
    if xmin > xmax or ymin > ymax:
        return np.zeros((0, 2))
    return np.array([[xmin, ymin], [xmax, ymin], [xmax, ymax], [xmin, ymax]])


def _box_rows(xmin: float, ymin: float, xmax: float, ymax: float):
    normals = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])
    offsets = np.array([xmax, -xmin, ymax, -ymin])
    return normals, offsets


class RegionBuilder:
    """Regions for one set of obstacles and one inflation radius (geometry cached).

    Args:
        obstacles: Shapely polygons (or one geometry), world frame, m.
        bounds: ``(xmin, ymin, xmax, ymax)`` of the map, m.
        inflation: ``r`` (m, >= 0): regions keep this far from obstacles and
            inside the bounds eroded by it.
        margin: Extra distance (m, >= 0) added to ``inflation`` (e.g. a
            localisation margin).
        rows: ``K`` (>= 5).
        reach: Half-size of the box around the seed, m.
    """

    def __init__(self, obstacles, bounds, inflation: float, *, margin: float = 0.0,
                 rows: int = DEFAULT_ROWS, reach: float = DEFAULT_REACH):
        if rows < 5:
            raise ValueError(f"a region needs at least 5 rows (4 box rows + 1), got {rows}")
        if not (inflation >= 0.0 and margin >= 0.0 and reach > 0.0):
            raise ValueError("inflation and margin must be >= 0 and reach > 0")
        self.rows = int(rows)
        self.reach = float(reach)
        self.radius = float(inflation) + float(margin)
        xmin, ymin, xmax, ymax = (float(value) for value in bounds)
        self.bounds = (xmin + self.radius, ymin + self.radius, xmax - self.radius, ymax - self.radius)
        if isinstance(obstacles, list | tuple):
            union = shapely.union_all(list(obstacles)) if obstacles else Polygon()
        else:
            union = obstacles if obstacles is not None else Polygon()
        if union.is_empty or self.radius == 0.0:
            self.inflated = union
        else:
            self.inflated = geometry.conservative_buffer(union, self.radius)
        shapely.prepare(self.inflated)

    @classmethod
    def for_map(cls, world, inflation: float, **options) -> RegionBuilder:
        """A builder for the obstacles and bounds of a :class:`visiwalk.maps.Map`."""
        polygons = [obstacle.polygon for obstacle in world.obstacles]
        return cls(polygons, world.bounds, inflation, **options)

    def clearance(self, xy) -> float:
        """Distance (m) from ``xy`` to the inflated obstacles and the eroded border (< 0 inside)."""
        x, y = float(xy[0]), float(xy[1])
        xmin, ymin, xmax, ymax = self.bounds
        border = min(x - xmin, xmax - x, y - ymin, ymax - y)
        if self.inflated.is_empty:
            return border
        point = shapely.Point(x, y)
        if self.inflated.intersects(point):
            return -float(self.inflated.boundary.distance(point))
        return min(border, float(self.inflated.distance(point)))

    def free_seed(self, xy) -> np.ndarray:
        """``xy`` if it is free, else the nearest point of the free set eroded by :data:`SEED_PUSH`.

        "Free" means at least :data:`SEED_PUSH` from the inflated obstacles, so
        that the rows' :data:`SEPARATION` leaves the seed strictly inside.

        The free set is the eroded bounds minus the inflated obstacles. When
        GEOS fails on degenerate input, the first free point on rings of
        growing radius (1 mm to 3 m) around ``xy`` is taken; when there is
        none, ``xy`` (clipped to the bounds) is returned and the region
        built from it is not free (the only case).
        """
        point = np.array([float(xy[0]), float(xy[1])])
        xmin, ymin, xmax, ymax = self.bounds
        if xmin <= xmax and ymin <= ymax:
            point = np.clip(point, [xmin, ymin], [xmax, ymax])
        if self.inflated.is_empty or not shapely.dwithin(self.inflated, shapely.Point(point), SEED_PUSH):
            return point
        core = self._free_core
        if not core.is_empty:
            with np.errstate(invalid="ignore"):
                line = shapely.shortest_line(shapely.Point(point), core)
            candidate = np.asarray(shapely.get_coordinates(line)[1])
            if np.all(np.isfinite(candidate)) and not self.inflated.intersects(shapely.Point(candidate)):
                return candidate  # at SEED_PUSH from the obstacles up to rounding
        # GEOS can fail on nearly degenerate input (coordinates like 1e-133): search rings
        angles = np.linspace(0.0, 2.0 * math.pi, 32, endpoint=False)
        for radius in (1e-3, 3e-3, 1e-2, 3e-2, 0.1, 0.3, 1.0, 3.0):
            ring = point + radius * np.column_stack([np.cos(angles), np.sin(angles)])
            inside = ((ring[:, 0] >= xmin) & (ring[:, 0] <= xmax) & (ring[:, 1] >= ymin)
                      & (ring[:, 1] <= ymax))
            free = inside & ~shapely.dwithin(self.inflated, shapely.points(ring), SEED_PUSH)
            if free.any():
                return ring[int(np.flatnonzero(free)[0])]
        return point

    @functools.cached_property
    def _free_core(self):
        xmin, ymin, xmax, ymax = self.bounds
        if xmin > xmax or ymin > ymax:
            return Polygon()
        free = shapely.box(xmin, ymin, xmax, ymax).difference(self.inflated)
        return free.buffer(-SEED_PUSH) if not free.is_empty else free

    def region(self, seed) -> ConvexRegion:
        """The convex free region grown from ``seed`` (m, world frame)."""
        s = self.free_seed(seed)
        xmin, ymin, xmax, ymax = self.bounds
        box = (max(xmin, s[0] - self.reach), max(ymin, s[1] - self.reach),
               min(xmax, s[0] + self.reach), min(ymax, s[1] + self.reach))
        box_normals, box_offsets = _box_rows(*box)
        vertices = _box_from_rows(box_normals, box_offsets)
        normals: list[np.ndarray] = []
        offsets: list[float] = []
        budget = self.rows - 4
        # only the obstacles inside the box matter: clip once (fast), intersect the small rest
        local = self.inflated if self.inflated.is_empty else shapely.clip_by_rect(self.inflated, *box)
        while len(vertices) >= 3 and not local.is_empty:
            polygon = Polygon(vertices)
            remaining = local.intersection(polygon)
            if remaining.is_empty or remaining.area == 0.0:
                break
            line = shapely.shortest_line(shapely.Point(s), remaining)
            nearest = np.asarray(shapely.get_coordinates(line)[1])
            distance = math.hypot(*(nearest - s))
            if distance <= 0.0:
                break  # the seed could not be freed: no obstacle row is meaningful
            if len(normals) == budget:
                half = distance / math.sqrt(2.0) * (1.0 - 1e-9)
                box = (max(box[0], s[0] - half), max(box[1], s[1] - half),
                       min(box[2], s[0] + half), min(box[3], s[1] + half))
                box_normals, box_offsets = _box_rows(*box)
                break
            normal = (nearest - s) / distance
            offset = float(normal @ nearest) - SEPARATION
            normals.append(normal)
            offsets.append(offset)
            vertices = clip_convex(vertices, normal, offset)
        used = 4 + len(normals)
        all_normals = np.zeros((self.rows, 2))
        all_offsets = np.full(self.rows, PADDING_OFFSET)
        all_normals[:4] = box_normals
        all_offsets[:4] = box_offsets
        if normals:
            all_normals[4:used] = np.array(normals)
            all_offsets[4:used] = np.array(offsets)
        return ConvexRegion(all_normals, all_offsets, s, used)
