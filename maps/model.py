"""The map model: obstacles, landmarks, robot and sensor, and their geometry.

A :class:`Map` is an immutable value. Its derived geometry (inflated
obstacles, per-landmark shadows, visibility and free space) is computed once,
lazily, and cached on the instance; :meth:`Map.build_geometry` forces it.

Free space of landmark L (robot centre positions):

    free(L) = (bounds eroded by r) ∩ visibility(L) − inflate(obstacles, r)
              − disk(L, max(range_min, r))
    visibility(L) = (bounds − shadow(L)) ∩ disk(L, range_max)

with r the robot radius. Every polygonised disk errs on the safe side, so
``free`` never contains a point closer than r to an obstacle, nor a point
hidden from or out of range of L.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
import shapely
from shapely.geometry import LineString, Polygon

from visiwalk.maps import geometry
from visiwalk.maps.types import Pose2D, sole_corners

LandmarkKey = int | str


@dataclass(frozen=True)
class Landmark:
    """A visual landmark the robot must keep in view.

    Attributes:
        name: Unique name.
        position: (x, y) in the world frame, in m.
        range_min: Minimum sensing distance, in m (>= 0).
        range_max: Maximum sensing distance, in m (> range_min).
        height: Height above the floor, in m (for the 3-D camera check); None: not given.

    """

    name: str
    position: tuple[float, float]
    range_min: float = 0.0
    range_max: float = math.inf
    height: float | None = None


@dataclass(frozen=True)
class RobotSpec:
    """Humanoid dimensions used by the planner and the pattern generator.

    Defaults are the HRP-2 values of the LAAS walking-generator lineage.

    Attributes:
        radius: Radius of the disk bounding the robot for collision, in m.
        foot_length: Sole length along the foot's x axis, in m.
        foot_width: Sole width, in m.
        foot_separation: Distance between the feet centres in double support, in m.
        step_length_max: Longest forward step (foot to foot), in m.
        step_period: Duration of one step, in s.
        com_height: Constant centre-of-mass height of the cart-table model, in m.
        hip_yaw_min: Smallest (left foot yaw − trunk yaw), in rad; mirrored for the right foot.
        hip_yaw_max: Largest (left foot yaw − trunk yaw), in rad; mirrored for the right foot.
        hip_yaw_rate_max: Largest hip-yaw speed during a swing, in rad/s: opening the
            feet (toe-out) is bounded by this times ``step_period``.
        feet_crossing_max: Largest crossing (toe-in) yaw of a footstep relative to the
            other foot, in rad.
        profile: Name (or file) of a whole-body robot profile (``talos``, ``biped``, a
            YAML); ``visiwalk.wholebody.resolve_robot`` fills the values the map does not
            give from it. Empty: none.
        explicit: Names of the fields the map file gave (the rest are defaults).

    """

    radius: float = 0.3
    foot_length: float = 0.2172
    foot_width: float = 0.138
    foot_separation: float = 0.2
    step_length_max: float = 0.2
    step_period: float = 0.8
    com_height: float = 0.814
    hip_yaw_min: float = math.radians(-30.0)
    hip_yaw_max: float = math.radians(45.0)
    hip_yaw_rate_max: float = 0.4
    feet_crossing_max: float = 0.09
    profile: str = ""
    explicit: tuple[str, ...] = field(default=(), compare=False, hash=False)


@dataclass(frozen=True)
class SensorSpec:
    """The camera's field of view.

    Attributes:
        fov_half_angle: Half of the horizontal FOV, in rad, in (0, pi).
        fov_vertical_half_angle: Half of the vertical FOV, in rad, in (0, pi/2);
            None: not given (``docs/wholebody.md`` for the default used there).

    """

    fov_half_angle: float = math.radians(45.0)
    fov_vertical_half_angle: float | None = None


@dataclass(frozen=True)
class Obstacle:
    """One obstacle and where it came from.

    Attributes:
        polygon: The obstacle as a valid shapely polygon (a multipolygon for a
            mesh whose cross-section has several parts), world frame, m.
        kind: ``"polygon"``, ``"rectangle"``, ``"circle"`` or ``"mesh"``.
        spec: The obstacle's entry of the map document, for round trips.

    """

    polygon: Polygon
    kind: str
    spec: dict = field(default_factory=dict, compare=False, hash=False)


@dataclass(frozen=True)
class Query:
    """A named start/goal pair shipped with a map.

    Attributes:
        name: Query name (``--query NAME`` on the CLI).
        start: Start pose, world frame.
        goal: Goal pose, world frame.
        reachable: False for queries built to have no path (``blocked.yaml``).

    """

    name: str
    start: Pose2D
    goal: Pose2D
    reachable: bool = True


@dataclass(frozen=True)
class LandmarkGeometry:
    """Derived geometry of one landmark (shapely, prepared for fast queries).

    Attributes:
        shadow: Points hidden from the landmark, clipped to the map bounds.
        visibility: Bounds minus shadow, within ``range_max``.
        free_space: Robot-centre positions that are collision-free, visible,
            in range and outside the keep-out disk.
        keep_out_radius: ``max(range_min, robot radius)``, in m.

    """

    shadow: object
    visibility: object
    free_space: object
    keep_out_radius: float


@dataclass(frozen=True)
class Map:
    """A planar world for vision-aware walking.

    Attributes:
        bounds: ``(xmin, ymin, xmax, ymax)`` in m.
        obstacles: The obstacles.
        landmarks: The landmarks (at least one).
        robot: Robot dimensions.
        sensor: Camera field of view.
        queries: Named start/goal pairs.
        name: Map name.
        source: File the map was read from (``"<memory>"`` otherwise).

    """

    bounds: tuple[float, float, float, float]
    obstacles: tuple[Obstacle, ...]
    landmarks: tuple[Landmark, ...]
    robot: RobotSpec = RobotSpec()
    sensor: SensorSpec = SensorSpec()
    queries: tuple[Query, ...] = ()
    name: str = ""
    source: str = field(default="<memory>", compare=False)

    # ----------------------------------------------------------------- lookup
    def landmark_index(self, landmark: LandmarkKey) -> int:
        """Index of a landmark given by name or index.

        Raises:
            KeyError: No such landmark.
            TypeError: The key is neither a ``str`` nor an integer (``bool``
                and ``float`` are refused: ``True`` or ``1.0`` would silently
                select landmark 1).

        """
        if isinstance(landmark, (bool, np.bool_)) or not isinstance(landmark, (int, np.integer, str)):
            raise TypeError(f"a landmark key is a name (str) or an index (int), "
                            f"got {type(landmark).__name__} {landmark!r}")
        if isinstance(landmark, (int, np.integer)):
            index = int(landmark)
            if not 0 <= index < len(self.landmarks):
                raise KeyError(f"no landmark with index {index} in {self.source}")
            return index
        for index, candidate in enumerate(self.landmarks):
            if candidate.name == landmark:
                return index
        names = ", ".join(candidate.name for candidate in self.landmarks)
        raise KeyError(f"no landmark named {landmark!r} in {self.source} (known: {names})")

    def landmark(self, landmark: LandmarkKey) -> Landmark:
        """The :class:`Landmark` given by name or index."""
        return self.landmarks[self.landmark_index(landmark)]

    def query(self, name: str) -> Query:
        """The shipped query called ``name``.

        Raises:
            KeyError: No such query.

        """
        for candidate in self.queries:
            if candidate.name == name:
                return candidate
        names = ", ".join(candidate.name for candidate in self.queries) or "none"
        raise KeyError(f"no query named {name!r} in {self.source} (known: {names})")

    # --------------------------------------------------------------- geometry
    @cached_property
    def obstacle_geometry(self):
        """Union of all obstacles (prepared shapely geometry)."""
        union = shapely.union_all([obstacle.polygon for obstacle in self.obstacles])
        shapely.prepare(union)
        return union

    @cached_property
    def inflated_obstacles(self):
        """Obstacles grown by the robot radius, containing the true disk sum."""
        if not self.obstacles:
            return Polygon()
        inflated = geometry.conservative_buffer(self.obstacle_geometry, self.robot.radius)
        shapely.prepare(inflated)
        return inflated

    @cached_property
    def bounds_polygon(self) -> Polygon:
        """The map rectangle."""
        return geometry.bounds_box(self.bounds)

    @cached_property
    def _landmark_geometry(self) -> tuple[LandmarkGeometry, ...]:
        return tuple(self._build_landmark_geometry(lm) for lm in self.landmarks)

    def _build_landmark_geometry(self, landmark: Landmark) -> LandmarkGeometry:
        reach = geometry.farthest_corner_distance(landmark.position, self.bounds)
        polygons = [obstacle.polygon for obstacle in self.obstacles]
        overlay = geometry.overlay
        shadow = overlay(shapely.intersection, geometry.shadow(landmark.position, polygons, reach),
                         self.bounds_polygon)
        visibility = overlay(shapely.difference, self.bounds_polygon, shadow)
        if math.isfinite(landmark.range_max) and landmark.range_max < reach:
            visibility = overlay(shapely.intersection, visibility,
                                 geometry.inner_disk(landmark.position, landmark.range_max))
        keep_out_radius = max(landmark.range_min, self.robot.radius)
        eroded_bounds = self.bounds_polygon.buffer(-self.robot.radius, join_style="mitre")
        free = overlay(shapely.intersection, eroded_bounds, visibility)
        if self.obstacles:
            free = overlay(shapely.difference, free, self.inflated_obstacles)
        free = overlay(shapely.difference, free, geometry.outer_disk(landmark.position, keep_out_radius))
        for item in (shadow, visibility, free):
            shapely.prepare(item)
        return LandmarkGeometry(shadow, visibility, free, keep_out_radius)

    def build_geometry(self) -> Map:
        """Compute (and cache) every derived geometry now; returns ``self``."""
        _ = self.inflated_obstacles, self._landmark_geometry
        return self

    def shadow(self, landmark: LandmarkKey):
        """Shadow of a landmark, clipped to the bounds (shapely geometry)."""
        return self._landmark_geometry[self.landmark_index(landmark)].shadow

    def visibility(self, landmark: LandmarkKey):
        """Points of the map in line of sight and in range of a landmark."""
        return self._landmark_geometry[self.landmark_index(landmark)].visibility

    def free_space(self, landmark: LandmarkKey):
        """Free robot-centre positions for a landmark (see the module docstring)."""
        return self._landmark_geometry[self.landmark_index(landmark)].free_space

    def keep_out_radius(self, landmark: LandmarkKey) -> float:
        """Radius of the disk around a landmark the robot centre must stay out of, m."""
        return self._landmark_geometry[self.landmark_index(landmark)].keep_out_radius

    def free_area(self, landmark: LandmarkKey) -> float:
        """Area of the free space of a landmark, in m²."""
        return float(self.free_space(landmark).area)

    # ---------------------------------------------------------------- queries
    def is_free(self, landmark: LandmarkKey, xy):
        """Whether robot-centre positions are in a landmark's free space.

        Args:
            landmark: Landmark name or index.
            xy: One point ``(x, y)`` or an ``(n, 2)`` array, in m.

        Returns:
            A ``bool`` for one point, a boolean ``(n,)`` array otherwise.

        """
        if type(landmark) is str or type(landmark) is int:  # exact types: True and 1.0 hash like 1
            try:
                free = self._free_space_by_key[landmark]
            except KeyError:
                free = self.free_space(landmark)
        else:
            free = self.free_space(landmark)
        if type(xy) is tuple and len(xy) == 2:
            return bool(shapely.contains_xy(free, xy[0], xy[1]))
        return _contains(free, xy)

    @cached_property
    def _free_space_by_key(self) -> dict:
        lookup = {}
        for index, (landmark, item) in enumerate(zip(self.landmarks, self._landmark_geometry, strict=True)):
            lookup[index] = lookup[landmark.name] = item.free_space
        return lookup

    def is_free_any(self, xy):
        """Whether positions are in the free space of at least one landmark."""
        points = np.asarray(xy, dtype=float)
        result = np.zeros(points.shape[:-1], dtype=bool)
        for item in self._landmark_geometry:
            result |= shapely.contains_xy(item.free_space, points[..., 0], points[..., 1])
        return bool(result) if points.ndim == 1 else result

    def segment_free(self, landmark: LandmarkKey, start, end) -> bool:
        """Whether the whole segment from ``start`` to ``end`` is free (exact).

        The segment is tested against the free-space polygon itself
        (``covers``), not sampled.
        """
        free = self._landmark_geometry[self.landmark_index(landmark)].free_space
        start, end = tuple(map(float, start)), tuple(map(float, end))
        if start == end:
            return bool(free.covers(shapely.Point(start)))
        return bool(free.covers(LineString([start, end])))

    def sees(self, landmark: LandmarkKey, xy):
        """Whether the landmark is in line of sight and in range from positions.

        Line of sight is exact (no obstacle meets the segment from the
        landmark to the point); range is ``range_min <= distance <=
        range_max``. Points outside the map bounds are tested too.

        Args:
            landmark: Landmark name or index.
            xy: One point ``(x, y)`` or an ``(n, 2)`` array, in m.

        Returns:
            A ``bool`` or a boolean ``(n,)`` array.

        """
        item = self.landmark(landmark)
        points = np.asarray(xy, dtype=float)
        flat = points.reshape(-1, 2)
        distance = np.hypot(flat[:, 0] - item.position[0], flat[:, 1] - item.position[1])
        in_range = (distance >= item.range_min) & (distance <= item.range_max)
        visible = np.zeros(len(flat), dtype=bool)
        candidates = np.flatnonzero(in_range)
        if len(candidates):
            if self.obstacles:
                lines = shapely.linestrings(
                    np.stack(
                        [np.broadcast_to(item.position, (len(candidates), 2)), flat[candidates]],
                        axis=1,
                    )
                )
                visible[candidates] = ~shapely.intersects(self.obstacle_geometry, lines)
            else:
                visible[candidates] = True
        return bool(visible[0]) if points.ndim == 1 else visible

    def clearance(self, xy):
        """Distance from positions to the nearest obstacle, in m (inf if none)."""
        points = np.asarray(xy, dtype=float)
        if not self.obstacles:
            distance = np.full(points.shape[:-1], np.inf)
        else:
            distance = shapely.distance(
                self.obstacle_geometry, shapely.points(points.reshape(-1, 2))
            ).reshape(points.shape[:-1])
        return float(distance) if points.ndim == 1 else distance

    def foot_polygons(self, poses) -> np.ndarray:
        """Sole rectangles at poses ``(n, 3)`` (x, y, yaw) as shapely polygons."""
        poses = np.atleast_2d(np.asarray(poses, dtype=float))
        return shapely.polygons(sole_corners(poses, self.robot.foot_length, self.robot.foot_width))

    def soles_collide(self, feet) -> np.ndarray:
        """Whether sole polygons (:meth:`foot_polygons`) touch an obstacle or leave the bounds.

        The exact shapely test of :meth:`feet_collide`, for soles already built.

        Args:
            feet: ``(n,)`` shapely polygons of the soles.

        Returns:
            Boolean ``(n,)`` array, True where a sole collides.
        """
        outside = ~shapely.within(feet, self.bounds_polygon)
        if not self.obstacles:
            return outside
        return outside | shapely.intersects(self.obstacle_geometry, feet)

    def feet_collide(self, poses, backend: str = "shapely") -> np.ndarray:
        """Whether sole rectangles at poses touch an obstacle or leave the bounds.

        Args:
            poses: ``(n, 3)`` array of foot centres and yaws (x, y, yaw), m and rad.
            backend: ``"shapely"`` (exact polygon intersection, vectorised) or
                ``"fcl"`` (python-fcl solid convex prisms, see
                :mod:`visiwalk.maps.collision`).

        Returns:
            Boolean ``(n,)`` array, True where a foot collides.

        """
        poses = np.atleast_2d(np.asarray(poses, dtype=float))
        feet = self.foot_polygons(poses)
        if backend == "shapely" or not self.obstacles:
            return self.soles_collide(feet)
        if backend == "fcl":
            from visiwalk.maps.collision import FootCollisionChecker

            inside = shapely.within(feet, self.bounds_polygon)
            return ~inside | FootCollisionChecker.for_map(self).collide(poses)
        raise ValueError(f"unknown collision backend {backend!r} (shapely or fcl)")

    # ------------------------------------------------------------------- I/O
    def to_dict(self) -> dict:
        """The map as a document of the file format (see :mod:`visiwalk.maps.io`)."""
        from visiwalk.maps.io import map_to_document

        return map_to_document(self)

    def to_file(self, path) -> None:
        """Write the map to ``path`` (``.yaml``/``.yml`` or ``.json``), atomically."""
        from visiwalk.maps.io import save_map

        save_map(self, path)

    @classmethod
    def from_dict(cls, document: dict, source: str = "<memory>", base_dir=None) -> Map:
        """Build and validate a map from a document of the file format."""
        from visiwalk.maps.io import map_from_document

        return map_from_document(document, source=source, base_dir=base_dir)


def _contains(prepared_geometry, xy):
    points = np.asarray(xy, dtype=float)
    if points.ndim == 1:
        return bool(shapely.contains_xy(prepared_geometry, points[0], points[1]))
    return shapely.contains_xy(prepared_geometry, points[..., 0], points[..., 1])

