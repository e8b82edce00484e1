"""maps.collision and Map.feet_collide: both backends against a hand-built sole and shapely.

The oracle builds each sole rectangle itself (centre, yaw, full length and
width, by the rotation matrix written out here) and intersects it with the
obstacle polygons as given: no helper of the library builds a sole here.
Poses whose sole lies within 1e-6 m of an obstacle border are left out (the
backends may round either way there).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from shapely.geometry import Polygon

from visiwalk.maps import Map

FOOT_LENGTH, FOOT_WIDTH = 0.25, 0.14
BORDER_EPS = 1e-6


def hand_sole(x: float, y: float, yaw: float, length: float = FOOT_LENGTH,
              width: float = FOOT_WIDTH) -> Polygon:
    c, s = math.cos(yaw), math.sin(yaw)
    local = [(length / 2, width / 2), (-length / 2, width / 2), (-length / 2, -width / 2),
             (length / 2, -width / 2)]
    return Polygon([(x + c * u - s * v, y + s * u + c * v) for u, v in local])


def world_with(obstacles, bounds=(-3.0, -3.0, 3.0, 3.0), length=FOOT_LENGTH, width=FOOT_WIDTH) -> Map:
    return Map.from_dict({
        "schema_version": 1, "bounds": list(bounds),
        "robot": {"radius": 0.3, "foot_length": length, "foot_width": width},
        "landmarks": [{"name": "L", "position": [bounds[0] + 0.1, bounds[1] + 0.1]}],
        "obstacles": obstacles,
    })


OBSTACLES = {
    "polygon_with_hole": {"type": "polygon", "points": [[-2, -2], [0, -2], [0, 0], [-2, 0]],
                          "holes": [[[-1.5, -1.5], [-0.5, -1.5], [-0.5, -0.5], [-1.5, -0.5]]]},
    "triangle": {"type": "polygon", "points": [[0.5, 0.5], [2.5, 0.8], [1.0, 2.5]]},
    "rectangle_turned": {"type": "rectangle", "rect": [1.5, -1.5, 0.6, 0.25], "yaw_deg": 35.0},
    "circle": {"type": "circle", "center": [-1.5, 1.5], "radius": 0.5},
}


def hand_obstacle(spec) -> Polygon:
    """The obstacle from its spec with shapely directly (circles: the map's own polygon is tested
    against separately, a true disk is used only where the answer is unambiguous)."""
    if spec["type"] == "polygon":
        return Polygon(spec["points"], spec.get("holes", []))
    if spec["type"] == "rectangle":
        cx, cy, hx, hy = spec["rect"]
        yaw = math.radians(spec.get("yaw_deg", 0.0))
        c, s = math.cos(yaw), math.sin(yaw)
        return Polygon([(cx + c * u - s * v, cy + s * u + c * v)
                        for u, v in [(hx, hy), (-hx, hy), (-hx, -hy), (hx, -hy)]])
    return shapely.Point(spec["center"]).buffer(spec["radius"], quad_segs=256)


def random_poses(rng, obstacle: Polygon, count: int) -> np.ndarray:
    """Poses near the obstacle: inside, outside, straddling the border."""
    xmin, ymin, xmax, ymax = obstacle.bounds
    margin = FOOT_LENGTH
    xs = rng.uniform(xmin - margin, xmax + margin, count)
    ys = rng.uniform(ymin - margin, ymax + margin, count)
    return np.column_stack([xs, ys, rng.uniform(-math.pi, math.pi, count)])


def oracle(obstacle: Polygon, poses: np.ndarray, bounds) -> tuple[np.ndarray, np.ndarray]:
    """(collides, decided) for each pose: decided False within BORDER_EPS of a border."""
    box = shapely.box(*bounds)
    collides, decided = [], []
    for x, y, yaw in poses:
        sole = hand_sole(x, y, yaw)
        gap = sole.distance(obstacle)
        depth = sole.intersection(obstacle).area
        out = not box.contains(sole)
        margin_out = sole.difference(box).area
        clear_of_border = box.exterior.distance(sole) > BORDER_EPS or margin_out > 1e-12
        collides.append(out or gap == 0.0)
        decided.append((gap > BORDER_EPS or depth > BORDER_EPS ** 2) and clear_of_border)
    return np.array(collides), np.array(decided)


@pytest.mark.parametrize("backend", ["shapely", "fcl"])
@pytest.mark.parametrize("kind", sorted(OBSTACLES))
def test_both_backends_agree_with_a_hand_built_sole_on_every_obstacle_type(kind, backend):
    spec = OBSTACLES[kind]
    world = world_with([spec])
    obstacle = hand_obstacle(spec)
    rng = np.random.default_rng(sum(map(ord, kind)))
    poses = random_poses(rng, obstacle, 300)
    expected, decided = oracle(obstacle, poses, world.bounds)
    if kind == "circle":  # the map polygonises disks outwards: decide only away from the ring band
        outer = shapely.Point(spec["center"]).buffer(spec["radius"] * 1.01, quad_segs=256)
        decided &= np.array([hand_sole(*pose).distance(outer) > 0 or hand_sole(*pose).intersects(obstacle)
                             for pose in poses])
    assert decided.sum() > 200 and expected[decided].any() and (~expected[decided]).any()
    got = world.feet_collide(poses, backend=backend)
    wrong = np.flatnonzero(decided & (got != expected))
    assert wrong.size == 0, [(poses[i].tolist(), bool(expected[i])) for i in wrong[:5]]


@pytest.mark.parametrize("backend", ["shapely", "fcl"])
def test_a_sole_just_touching_with_its_corner_or_its_tip_collides(backend):
    # box obstacle [1, 2] x [-1, 1]; a sole at yaw 0 ending 1 mm into it, and 1 mm short of it
    world = world_with([{"type": "polygon", "points": [[1, -1], [2, -1], [2, 1], [1, 1]]}])
    half = FOOT_LENGTH / 2
    poses = np.array([[1.0 - half + 1e-3, 0.0, 0.0], [1.0 - half - 1e-3, 0.0, 0.0],
                      # turned 90 deg: the sole's half width reaches the obstacle
                      [1.0 - FOOT_WIDTH / 2 + 1e-3, 0.0, math.pi / 2],
                      [1.0 - FOOT_WIDTH / 2 - 1e-3, 0.0, math.pi / 2],
                      # turned 45 deg: the front corner reaches (l / 2 + w / 2) / sqrt(2) along x
                      [1.0 - (half + FOOT_WIDTH / 2) / math.sqrt(2) + 1e-3, 0.0, math.pi / 4],
                      [1.0 - (half + FOOT_WIDTH / 2) / math.sqrt(2) - 1e-3, 0.0, math.pi / 4],
                      # entirely inside the obstacle (solid, not a hollow mesh)
                      [1.5, 0.0, 0.3]])
    expected = [True, False, True, False, True, False, True]
    assert world.feet_collide(poses, backend=backend).tolist() == expected


@pytest.mark.parametrize("backend", ["shapely", "fcl"])
@pytest.mark.parametrize(("length", "width"), [(0.3, 0.1), (0.12, 0.12), (0.4, 0.2)])
def test_sole_size_comes_from_the_robot(backend, length, width):
    world = world_with([{"type": "polygon", "points": [[1, -1], [2, -1], [2, 1], [1, 1]]}],
                       length=length, width=width)
    poses = np.array([[1.0 - length / 2 + 1e-3, 0.0, 0.0], [1.0 - length / 2 - 1e-3, 0.0, 0.0],
                      [1.0 - width / 2 + 1e-3, 0.0, -math.pi / 2],
                      [1.0 - width / 2 - 1e-3, 0.0, -math.pi / 2]])
    assert world.feet_collide(poses, backend=backend).tolist() == [True, False, True, False]


@pytest.mark.parametrize("backend", ["shapely", "fcl"])
def test_soles_leaving_the_bounds_collide_and_free_soles_do_not(backend):
    world = world_with([{"type": "circle", "center": [0.0, 0.0], "radius": 0.3}])
    half = FOOT_LENGTH / 2
    poses = np.array([[3.0 - half + 1e-3, 1.0, 0.0], [3.0 - half - 1e-3, 1.0, 0.0],
                      [1.0, -3.0 + FOOT_WIDTH / 2 - 1e-3, 0.0], [1.0, -3.0 + FOOT_WIDTH / 2 + 1e-3, 0.0],
                      [0.0, 0.3 + FOOT_WIDTH / 2 + 0.01, 0.0], [0.0, 0.3 + FOOT_WIDTH / 2 - 0.01, 0.0]])
    assert world.feet_collide(poses, backend=backend).tolist() == [True, False, True, False, False, True]


def test_an_unknown_backend_is_refused():
    world = world_with([{"type": "circle", "center": [0.0, 0.0], "radius": 0.3}])
    with pytest.raises(ValueError, match="backend"):
        world.feet_collide(np.zeros((1, 3)), backend="bullet")
