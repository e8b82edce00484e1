"""A seeded generator of random scenes for property tests (maps, starts, goals).

Independent of the planner and the pattern generator: a scene is a map
document (the dict a map file holds) plus a start and a goal pose, drawn
with numpy from one seed. Obstacles are rotated rectangles, landmarks are
points with random sensing ranges. Start and goal are drawn until they are
at least ``radius + margin`` from every obstacle and from the map border and
within range of some landmark, tested here with shapely on the raw
rectangles (not with the map's own free-space code).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely
from shapely import affinity
from shapely.geometry import Point, box


@dataclass(frozen=True)
class Scene:
    """A random map document with a start and a goal.

    Attributes:
        seed: The seed it came from.
        document: The map document (``Map.from_dict`` input).
        start: ``(x, y, yaw)``, world frame.
        goal: ``(x, y, yaw)``, world frame.
    """

    seed: int
    document: dict
    start: tuple[float, float, float]
    goal: tuple[float, float, float]

    def obstacles(self) -> list:
        """The obstacles as shapely polygons, built here from the document."""
        return [rectangle_polygon(spec) for spec in self.document["obstacles"]]


def rectangle_polygon(spec: dict):
    """A ``{type: rectangle, rect: [cx, cy, half_x, half_y], yaw_deg | yaw (rad)}`` entry as a polygon."""
    cx, cy, half_x, half_y = spec["rect"]
    shape = box(cx - half_x, cy - half_y, cx + half_x, cy + half_y)
    if "yaw_deg" not in spec and "yaw" in spec:
        return affinity.rotate(shape, float(spec["yaw"]), origin=(cx, cy), use_radians=True)
    return affinity.rotate(shape, spec.get("yaw_deg", 0.0), origin=(cx, cy))


def random_scene(
    seed: int,
    *,
    obstacles: tuple[int, int] = (1, 4),
    landmarks: tuple[int, int] = (1, 3),
    size: tuple[float, float] = (8.0, 12.0),
    min_distance: float = 3.0,
    margin: float = 0.15,
    reach: tuple[float, float] = (5.0, 9.0),
    across: int = 0,
) -> Scene | None:
    """Draw one scene, or None if no valid start/goal was found in 200 draws.

    Args:
        seed: Seed of the numpy generator.
        obstacles: Inclusive range of the obstacle count.
        landmarks: Inclusive range of the landmark count.
        size: Range of the map's width and height, m.
        min_distance: Smallest start-goal distance, m.
        margin: Extra clearance of start and goal beyond the robot radius, m.
        reach: Range of ``range_max - range_min`` of the landmarks, m.
        across: Extra obstacles drawn last, centred within 1 m of the
            start-goal segment (kept ``radius + margin`` away from start and
            goal), so that the walk must pass near them. Scenes with
            ``across=0`` do not depend on this option's draws.
    """
    rng = np.random.default_rng(seed)
    width, height = rng.uniform(*size, size=2)
    x0, y0 = rng.uniform(-3.0, 3.0, size=2)
    bounds = [float(x0), float(y0), float(x0 + width), float(y0 + height)]
    radius = float(rng.uniform(0.25, 0.35))
    fov_deg = float(rng.uniform(30.0, 50.0))

    def inside(margin_xy: float, count: int = 1) -> np.ndarray:
        return np.column_stack([
            rng.uniform(bounds[0] + margin_xy, bounds[2] - margin_xy, count),
            rng.uniform(bounds[1] + margin_xy, bounds[3] - margin_xy, count),
        ])

    obstacle_specs = []
    for _ in range(int(rng.integers(obstacles[0], obstacles[1] + 1))):
        cx, cy = inside(1.0)[0]
        spec = {
            "type": "rectangle",
            "rect": [float(cx), float(cy), float(rng.uniform(0.15, 0.75)), float(rng.uniform(0.1, 0.5))],
            "yaw_deg": float(rng.uniform(-180.0, 180.0)),
        }
        obstacle_specs.append(spec)
    shapes = [rectangle_polygon(spec) for spec in obstacle_specs]
    union = shapely.union_all(shapes) if shapes else shapely.Polygon()
    landmark_specs = []
    for index in range(int(rng.integers(landmarks[0], landmarks[1] + 1))):
        for _ in range(100):
            position = inside(0.5)[0]
            if union.distance(Point(position)) > 0.3:
                break
        range_min = float(rng.uniform(0.3, 1.0))
        landmark_specs.append({
            "name": chr(ord("A") + index),
            "position": [float(position[0]), float(position[1])],
            "range_min": range_min,
            "range_max": float(range_min + rng.uniform(*reach)),
        })
    clearance = radius + margin
    border = box(*bounds).exterior

    def valid(xy) -> bool:
        point = Point(xy)
        if union.distance(point) < clearance or border.distance(point) < clearance:
            return False
        for spec in landmark_specs:
            distance = math.dist(xy, spec["position"])
            if spec["range_min"] + clearance < distance < spec["range_max"] - 0.1:
                return True
        return False

    start = goal = None
    for _ in range(200):
        a, b = inside(clearance, 2)
        if math.dist(a, b) >= min_distance and valid(a) and valid(b):
            start, goal = a, b
            break
    if start is None:
        return None
    document = {
        "schema_version": 1,
        "bounds": bounds,
        "robot": {"radius": radius},
        "sensor": {"fov_half_angle_deg": fov_deg},
        "landmarks": landmark_specs,
        "obstacles": obstacle_specs,
    }
    yaws = rng.uniform(-math.pi, math.pi, size=2)
    placed = 0
    for _ in range(50 * across):
        if placed == across:
            break
        along = rng.uniform(0.2, 0.8)
        center = start + along * (goal - start) + rng.uniform(-1.0, 1.0, size=2)
        spec = {
            "type": "rectangle",
            "rect": [float(center[0]), float(center[1]), float(rng.uniform(0.15, 0.6)),
                     float(rng.uniform(0.1, 0.4))],
            "yaw_deg": float(rng.uniform(-180.0, 180.0)),
        }
        shape = rectangle_polygon(spec)
        if (shape.distance(Point(start)) < clearance or shape.distance(Point(goal)) < clearance
                or any(shape.distance(Point(s["position"])) < 0.3 for s in landmark_specs)
                or not box(*bounds).contains(shape)):
            continue
        obstacle_specs.append(spec)
        placed += 1
    return Scene(
        seed=seed,
        document=document,
        start=(float(start[0]), float(start[1]), float(yaws[0])),
        goal=(float(goal[0]), float(goal[1]), float(yaws[1])),
    )
