"""Map files: schema, round trips, shipped examples and every bad-input case."""

from __future__ import annotations

import json
import math
import os

import jsonschema
import numpy as np
import pytest
import shapely
import yaml
from conftest import GARCIA, SHIPPED_MAPS, run_cli
from hypothesis import given, settings
from hypothesis import strategies as st

from visiwalk.cli.main import main
from visiwalk.errors import MapError
from visiwalk.maps import Map, load_map, map_schema


# Hand cases first: a mutation run (pytest -x) stops at the first failure, and the shipped-map
# tests below take most of this file's time.
def _edge_documents() -> dict:
    """Bad documents just beyond a limit (built on call: ``variant`` is defined further down)."""
    return {
        "inverted y bounds": (variant(bounds=[0, 10, 10, 0]), "$.bounds", "ymin < ymax"),
        "inverted x bounds": (variant(bounds=[10, 0, 0, 10]), "$.bounds", "xmin < xmax"),
        "too wide": (variant(bounds=[-60000, 0, 60000, 10]), "$.bounds", "extent"),
        "too tall": (variant(bounds=[0, -60000, 10, 60000]), "$.bounds", "extent"),
        "hip min half turn": (variant(robot={"hip_yaw_min": -math.pi}), "$.robot.hip_yaw_min", "(-pi, 0)"),
        "hip max half turn": (variant(robot={"hip_yaw_max": math.pi}), "$.robot.hip_yaw_max", "(0, pi)"),
        "huge negative coordinate": (variant(landmarks=[{"name": "L", "position": [-2e5, 1]}]),
                                     "$.landmarks[0].position[0]", "largest supported magnitude"),
        "infinite landmark position": (variant(landmarks=[{"name": "L", "position": [1, math.inf]}]),
                                       "$.landmarks[0].position[1]", "finite"),
        "huge range_min": (variant(landmarks=[{"name": "L", "position": [1, 1], "range_min": 2e5}]),
                           "$.landmarks[0].range_min", "largest supported magnitude"),
        "third landmark repeats the first": (
            variant(landmarks=[{"name": "L", "position": [1, 1]}, {"name": "M", "position": [2, 1]},
                               {"name": "L", "position": [3, 1]}]),
            "$.landmarks[2].name", "duplicate landmark name"),
        "duplicate query": (variant(queries=[{"name": "q", "start": [2, 2, 0], "goal": [8, 8, 0]},
                                             {"name": "q", "start": [8, 2, 0], "goal": [2, 8, 0]}]),
                            "$.queries[1].name", "duplicate query name"),
    }


EDGE_CASES = ["inverted y bounds", "inverted x bounds", "too wide", "too tall", "hip min half turn",
              "hip max half turn", "huge negative coordinate", "infinite landmark position", "huge range_min",
              "third landmark repeats the first", "duplicate query"]


@pytest.mark.parametrize("case", EDGE_CASES)
def test_documents_just_beyond_a_limit_name_file_field_and_problem(case, tmp_path, capsys):
    _assert_rejected(*_edge_documents()[case], tmp_path, capsys)


def _assert_rejected(document: dict, field: str, problem: str, tmp_path, capsys) -> None:
    """The loader raises a MapError naming ``field`` and ``problem``; ``map validate`` exits 2 with
    one stderr line naming the file, the field and the problem, and no traceback."""
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(document))
    with pytest.raises(MapError) as caught:
        load_map(path)
    assert caught.value.field == field
    assert problem in caught.value.problem
    code = main(["map", "validate", str(path)])
    captured = capsys.readouterr()
    assert code == 2
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and str(path) in lines[0] and field in lines[0] and problem in lines[0]
    assert "Traceback" not in captured.err


def test_a_rectangle_turned_by_yaw_deg_90_stands_along_y():
    """rect [5, 5, 2, 0.5] turned by 90 degrees: 1 m wide along x, 4 m long along y."""
    world = Map.from_dict(variant(obstacles=[{"type": "rectangle", "rect": [5, 5, 2, 0.5], "yaw_deg": 90}]))
    np.testing.assert_allclose(world.obstacles[0].polygon.bounds, [4.5, 3.0, 5.5, 7.0], atol=1e-12)
    turned = Map.from_dict(variant(obstacles=[{"type": "rectangle", "rect": [5, 5, 2, 0.5], "yaw": -0.5}]))
    tip = (5 + 1.8 * math.cos(-0.5), 5 + 1.8 * math.sin(-0.5))  # along the long axis, turned clockwise
    assert shapely.contains_xy(turned.obstacles[0].polygon, *tip)


def test_a_query_on_the_border_of_the_map_loads():
    """covers, not contains: x = xmin and y = ymax are inside the bounds."""
    world = Map.from_dict(variant(queries=[{"name": "q", "start": [0, 5, 0], "goal": [7, 10, 1]}]))
    assert (world.queries[0].start.x, world.queries[0].goal.y) == (0.0, 10.0)


def test_a_circle_obstacle_holds_the_whole_true_disk():
    """Oracle: points on the true circle (between the polygon's vertices too) are covered, and the
    polygon reaches at most 0.5 % beyond the radius."""
    world = Map.from_dict(variant(obstacles=[{"type": "circle", "center": [6.5, 4.0], "radius": 0.8}]))
    polygon = world.obstacles[0].polygon
    angles = np.linspace(0.0, 2.0 * math.pi, 3601)
    ring = np.column_stack([6.5 + 0.8 * np.cos(angles), 4.0 + 0.8 * np.sin(angles)])
    assert shapely.covers(polygon, shapely.points(ring)).all()
    vertices = np.asarray(polygon.exterior.coords)
    assert np.hypot(vertices[:, 0] - 6.5, vertices[:, 1] - 4.0).max() < 0.8 * 1.005


def test_robot_values_set_in_code_are_written():
    from visiwalk.maps import Landmark, RobotSpec

    world = Map(bounds=(0.0, 0.0, 4.0, 3.0), obstacles=(), landmarks=(Landmark("L", (1.0, 2.0)),),
                robot=RobotSpec(radius=0.4, step_period=0.7))
    document = world.to_dict()
    assert document["robot"] == {"radius": 0.4, "step_period": 0.7}
    assert Map.from_dict(document).robot == world.robot
    plain = Map(bounds=(0.0, 0.0, 4.0, 3.0), obstacles=(), landmarks=(Landmark("L", (1.0, 2.0)),))
    assert "robot" not in plain.to_dict()


@pytest.mark.parametrize("suffix", [".json", ".yaml"])
def test_an_unlimited_range_and_an_unreachable_query_survive_a_round_trip(suffix, tmp_path):
    document = variant(landmarks=[{"name": "L", "position": [1, 1], "range_min": 0.5}],
                       queries=[{"name": "open", "start": [2, 2, 0], "goal": [8, 8, 0]},
                                {"name": "shut", "start": [2, 8, 0], "goal": [8, 2, 0], "reachable": False}])
    world = Map.from_dict(document)
    written = world.to_dict()
    assert "range_max" not in written["landmarks"][0]
    assert [query.get("reachable", True) for query in written["queries"]] == [True, False]
    assert "reachable" not in written["queries"][0]
    world.to_file(tmp_path / f"copy{suffix}")
    again = load_map(tmp_path / f"copy{suffix}")
    assert again.landmarks == world.landmarks and again.landmarks[0].range_max == math.inf
    assert [query.reachable for query in again.queries] == [True, False]


def _grid_world(folder, shade: np.ndarray, landmark: list, **obstacle) -> Map:
    """A 3 m x 2 m map with one landmark whose only obstacle is the map_server grid of ``shade``
    (occupancy shades, rows top to bottom, 0.5 m cells from the origin), written into ``folder``."""
    from visiwalk.maps.grid import write_pgm

    (folder / "grid.pgm").write_bytes(write_pgm(shade))
    (folder / "grid.yaml").write_text(yaml.safe_dump(
        {"image": "grid.pgm", "resolution": 0.5, "origin": [0.0, 0.0, 0.0], "negate": 0,
         "occupied_thresh": 0.65, "free_thresh": 0.25}))
    document = {"schema_version": 1, "bounds": [0, 0, 3, 2],
                "landmarks": [{"name": "L", "position": landmark}],
                "obstacles": [{"type": "occupancy_grid", "file": "grid.yaml", **obstacle}]}
    return Map.from_dict(document, base_dir=folder)


def test_grid_obstacles_grown_past_the_bounds_are_clipped_to_them(tmp_path):
    """A grid whose occupied cells touch its edge: the default growth (half a cell) reaches past
    the map bounds (the grid's extent), and the obstacle is cut back to the bounds, not refused."""
    shade = np.ones((4, 6))
    shade[:, 0] = 0.0  # the left column occupied, touching the border x = 0
    world = _grid_world(tmp_path, shade, [2.5, 1.0])
    polygon = world.obstacles[0].polygon
    assert polygon.bounds == pytest.approx((0.0, 0.0, 0.5 + 0.5 * 0.501, 2.0), abs=1e-9)
    assert shapely.box(0, 0, 3, 2).covers(polygon)


def test_a_yaml_syntax_error_names_its_line_and_column_counted_from_one(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text("schema_version: 1\nname: x\nbounds: [0, 0, 1, 1\nlandmarks: []\n")
    with pytest.raises(MapError) as caught:
        load_map(path)
    import yaml as pyyaml

    try:
        pyyaml.safe_load(path.read_text())
    except pyyaml.MarkedYAMLError as error:
        mark = error.problem_mark or error.context_mark
    assert f"at line {mark.line + 1}, column {mark.column + 1}" in caught.value.problem
    assert mark.line + 1 >= 3  # the bracket opened on line 3 is never closed


def test_an_obstacle_with_a_hole_built_in_code_keeps_the_hole_when_written(tmp_path):
    from visiwalk.maps import Landmark, Obstacle

    ring = shapely.Polygon([(2, 2), (7, 2), (7, 6), (2, 6)], [[(3, 3), (5, 3), (5, 4.5), (3, 4.5)]])
    world = Map(bounds=(0.0, 0.0, 10.0, 8.0), obstacles=(Obstacle(ring, "polygon"),),
                landmarks=(Landmark("L", (1.0, 1.0)),))
    document = world.to_dict()
    assert len(document["obstacles"][0]["holes"]) == 1
    world.to_file(tmp_path / "holed.yaml")
    again = load_map(tmp_path / "holed.yaml")
    assert again.obstacles[0].polygon.symmetric_difference(ring).area < 1e-12
    assert not again.obstacle_geometry.covers(shapely.Point(4.0, 3.5))  # inside the hole


@pytest.mark.parametrize("path", SHIPPED_MAPS, ids=lambda p: p.stem)
def test_shipped_maps_validate_against_schema_and_load(path):
    document = yaml.safe_load(path.read_text())
    jsonschema.validate(document, map_schema())
    world = load_map(path).build_geometry()
    assert world.queries, "every shipped map has at least one query"
    for index in range(len(world.landmarks)):
        assert world.free_area(index) > 1.0


def test_shipped_set_is_complete():
    names = {path.stem for path in SHIPPED_MAPS}
    assert {"garcia2013", "office", "corridor", "blocked", "kitchen"} <= names
    office = load_map(SHIPPED_MAPS[[p.stem for p in SHIPPED_MAPS].index("office")])
    assert len(office.obstacles) >= 8 and len(office.landmarks) >= 2
    paper = load_map(SHIPPED_MAPS[[p.stem for p in SHIPPED_MAPS].index("garcia2013")])
    query = paper.query("paper")
    assert paper.landmarks[0].position == (0.0, 0.0)
    assert (query.start.x, query.start.y, query.goal.x, query.goal.y) == (0.5, 2.5, -3.0, 0.0)


@pytest.mark.parametrize("path", SHIPPED_MAPS, ids=lambda p: p.stem)
@pytest.mark.parametrize("suffix", [".yaml", ".json"])
def test_load_dump_load_round_trip(path, suffix, tmp_path):
    world = load_map(path)
    target = tmp_path / f"copy{suffix}"
    world.to_file(target)
    again = load_map(target)
    assert again.bounds == world.bounds
    assert again.landmarks == world.landmarks
    assert again.robot == world.robot
    assert math.isclose(again.sensor.fov_half_angle, world.sensor.fov_half_angle)
    assert again.queries == world.queries
    assert len(again.obstacles) == len(world.obstacles)
    for first, second in zip(world.obstacles, again.obstacles, strict=True):
        assert first.polygon.symmetric_difference(second.polygon).area < 1e-9
    rng = np.random.default_rng(0)
    xmin, ymin, xmax, ymax = world.bounds
    points = rng.uniform([xmin, ymin], [xmax, ymax], (2000, 2))
    for index in range(len(world.landmarks)):
        assert np.array_equal(world.is_free(index, points), again.is_free(index, points))


def test_mesh_slicing_keeps_every_loop(examples_dir):
    world = load_map(examples_dir / "kitchen.yaml")
    furniture = world.obstacles[0].polygon
    parts = sorted(furniture.geoms, key=lambda p: p.area)
    # The L-shaped counter (1.92 m²) and the ring table (annulus 0.8 / 0.35 m, 12-gon).
    assert math.isclose(parts[1].area, 1.92, rel_tol=1e-6)
    assert len(parts[0].interiors) == 1
    assert 1.4 < parts[0].area < math.pi * (0.8**2 - 0.35**2)
    assert not world.is_free(0, (5.5, 3.5))  # inside the table's hole: too narrow for the robot


BASE = {
    "schema_version": 1,
    "bounds": [0, 0, 10, 10],
    "landmarks": [{"name": "L", "position": [1, 1]}],
    "obstacles": [{"type": "rectangle", "rect": [5, 5, 1, 1]}],
}


def variant(**changes):
    document = json.loads(json.dumps(BASE))
    for path, value in changes.items():
        node = document
        keys = path.split("__")
        for key in keys[:-1]:
            node = node[int(key)] if key.isdigit() else node[key]
        last = keys[-1]
        if value is DELETE:
            del node[last]
        elif last.isdigit():
            node[int(last)] = value
        else:
            node[last] = value
    return document


DELETE = object()

BAD_DOCUMENTS = {
    "schema violation": (variant(bounds=[0, 0, 10]), "$.bounds", "too short"),
    "missing key": (variant(landmarks=DELETE), "$", "'landmarks' is a required property"),
    "unknown key": (variant(colour="red"), "$", "unknown key"),
    "self-intersecting": (
        variant(obstacles=[{"type": "rectangle", "rect": [5, 5, 1, 1]},
                           {"type": "polygon", "points": [[2, 2], [4, 4], [4, 2], [2, 4]]}]),
        "$.obstacles[1].points", "self-intersecting",
    ),
    "degenerate": (
        variant(obstacles=[{"type": "polygon", "points": [[2, 2], [3, 3], [4, 4]]}]),
        "$.obstacles[0].points", "degenerate",
    ),
    "overlapping hole": (
        variant(obstacles=[{"type": "polygon", "points": [[2, 2], [4, 2], [4, 4], [2, 4]],
                            "holes": [[[3, 3], [5, 3], [5, 3.5]]]}]),
        "$.obstacles[0]", "invalid polygon",
    ),
    "outside bounds": (
        variant(obstacles=[{"type": "rectangle", "rect": [9.5, 5, 1, 1]}]),
        "$.obstacles[0]", "outside the bounds",
    ),
    "landmark inside obstacle": (variant(landmarks=[{"name": "L", "position": [5, 5]}]),
                                 "$.landmarks[0].position", "inside an obstacle"),
    "non-positive radius": (variant(robot={"radius": 0}), "$.robot.radius", "positive"),
    "non-positive circle": (
        variant(obstacles=[{"type": "circle", "center": [5, 5], "radius": -1}]),
        "$.obstacles[0].radius", "positive",
    ),
    "fov half turn": (variant(sensor={"fov_half_angle_deg": 180}), "$.sensor.fov_half_angle_deg",
                      "(0, 180)"),
    "fov half turn rad": (variant(sensor={"fov_half_angle": math.pi}), "$.sensor.fov_half_angle",
                          "(0, pi)"),
    "fov too wide": (variant(sensor={"fov_half_angle_deg": 190}), "$.sensor.fov_half_angle_deg",
                     "(0, 180)"),
    "fov zero": (variant(sensor={"fov_half_angle": 0.0}), "$.sensor.fov_half_angle", "(0, pi)"),
    "missing mesh": (
        variant(obstacles=[{"type": "mesh", "file": "nowhere.stl", "height": 0.5}]),
        "$.obstacles[0].file", "mesh file not found",
    ),
    "duplicate landmark": (variant(landmarks=[{"name": "L", "position": [1, 1]},
                                              {"name": "L", "position": [2, 2]}]),
                           "$.landmarks[1].name", "duplicate landmark name"),
    "range order": (variant(landmarks=[{"name": "L", "position": [1, 1], "range_min": 3,
                                        "range_max": 2}]), "$.landmarks[0].range_max", "exceed"),
    "empty range": (variant(landmarks=[{"name": "L", "position": [1, 1], "range_min": 2,
                                        "range_max": 2}]), "$.landmarks[0].range_max", "exceed"),
    "infinite point": (
        variant(obstacles=[{"type": "polygon", "points": [[2, 2], [4, 2], [4, math.inf]]}]),
        "$.obstacles[0].points[2][1]", "finite",
    ),
    "infinite bound": (variant(bounds=[0, 0, math.inf, 10]), "$.bounds[2]", "finite"),
    "query outside": (variant(queries=[{"name": "q", "start": [20, 1, 0], "goal": [2, 2, 0]}]),
                      "$.queries[0].start", "outside the bounds"),
    "query above": (variant(queries=[{"name": "q", "start": [2, 2, 0], "goal": [5, 10.5, 5]}]),
                    "$.queries[0].goal", "outside the bounds"),
    "hip min zero": (variant(robot={"hip_yaw_min": 0.0}), "$.robot.hip_yaw_min", "(-pi, 0)"),
    "hip max zero": (variant(robot={"hip_yaw_max": 0.0}), "$.robot.hip_yaw_max", "(0, pi)"),
    "vertical fov right angle": (
        variant(sensor={"fov_half_angle_deg": 45, "fov_vertical_half_angle_deg": 90}),
        "$.sensor.fov_vertical_half_angle_deg", "(0, 90)"),
    "negative height": (variant(landmarks=[{"name": "L", "position": [1, 1], "height": -0.1}]),
                        "$.landmarks[0].height", ">= 0"),
}


def test_edge_values_that_are_valid_load_as_written():
    """Each limit just inside: range_min 0, height 0, hip yaws one side of 0, an 89 degree vertical
    FOV, a query yaw far outside [-pi, pi) (only x, y are bounded); reachable defaults to true."""
    document = variant(
        landmarks=[{"name": "L", "position": [1, 1], "range_min": 0.0, "range_max": 6.0, "height": 0.0}],
        robot={"hip_yaw_min": -0.01, "hip_yaw_max": 0.01},
        sensor={"fov_half_angle_deg": 45, "fov_vertical_half_angle_deg": 89},
        queries=[{"name": "q", "start": [2, 2, 20.0], "goal": [8, 9.5, -7.0]}])
    world = Map.from_dict(document)
    landmark = world.landmarks[0]
    assert (landmark.range_min, landmark.range_max, landmark.height) == (0.0, 6.0, 0.0)
    assert (world.robot.hip_yaw_min, world.robot.hip_yaw_max) == (-0.01, 0.01)
    assert world.sensor.fov_vertical_half_angle == pytest.approx(math.radians(89))
    query = world.queries[0]
    assert query.reachable is True and query.goal.y == 9.5
    assert query.start.yaw == pytest.approx(math.remainder(20.0, 2 * math.pi))


@pytest.mark.parametrize("case", sorted(BAD_DOCUMENTS))
def test_bad_documents_name_file_field_and_problem(case, tmp_path, capsys):
    _assert_rejected(*BAD_DOCUMENTS[case], tmp_path, capsys)


def test_unlimited_range_is_the_one_infinity_allowed(tmp_path):
    path = tmp_path / "map.yaml"
    path.write_text("schema_version: 1\nbounds: [0, 0, 10, 10]\n"
                    "landmarks: [{name: L, position: [1, 1], range_max: .inf}]\n")
    assert load_map(path).landmarks[0].range_max == math.inf


def test_syntax_errors_report_the_line(tmp_path, capsys):
    yaml_path = tmp_path / "bad.yaml"
    yaml_path.write_text("schema_version: 1\nbounds: [0, 0, 1, 1\nlandmarks: []\n")
    assert main(["map", "validate", str(yaml_path)]) == 2
    assert "YAML syntax error at line" in capsys.readouterr().err
    json_path = tmp_path / "bad.json"
    json_path.write_text('{\n "schema_version": 1,\n "bounds": [0, 0, 1, 1,]\n}\n')
    assert main(["map", "validate", str(json_path)]) == 2
    err = capsys.readouterr().err
    assert "JSON syntax error at line 3" in err and len(err.strip().splitlines()) == 1


def test_missing_file(tmp_path, capsys):
    assert main(["map", "show", str(tmp_path / "none.yaml")]) == 2
    assert "file not found" in capsys.readouterr().err


def test_show_writes_picture_atomically(examples_dir, tmp_path, capsys):
    target = tmp_path / "office.png"
    assert main(["map", "show", str(examples_dir / "office.yaml"), "--plot", str(target)]) == 0
    out = capsys.readouterr().out
    assert "free" in out and "poster" in out
    assert target.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert main(["map", "show", str(examples_dir / "office.yaml"), "--plot",
                 str(tmp_path / "missing" / "x.png")]) == 2
    assert list(tmp_path.iterdir()) == [target]


@pytest.mark.parametrize("path", SHIPPED_MAPS, ids=lambda p: p.stem)
def test_shipped_query_poses_are_free_and_face_a_landmark(path):
    world = load_map(path)
    for query in world.queries:
        for pose in (query.start, query.goal):
            facing = [
                index
                for index, landmark in enumerate(world.landmarks)
                if world.is_free(index, pose.xy)
                and abs(math.remainder(math.atan2(landmark.position[1] - pose.y,
                                                  landmark.position[0] - pose.x)
                                       - pose.yaw, 2 * math.pi)) <= world.sensor.fov_half_angle
            ]
            assert facing, (query.name, pose)


def test_written_files_get_the_usual_permissions(examples_dir, tmp_path):
    target = tmp_path / "copy.yaml"
    load_map(examples_dir / "office.yaml").to_file(target)
    mask = os.umask(0)
    os.umask(mask)
    assert target.stat().st_mode & 0o777 == 0o666 & ~mask


RECTANGLE_MAP = """schema_version: 1
bounds: [-5.0, -5.0, 5.0, 5.0]
landmarks:
  - {name: L, position: [0.0, 0.0]}
obstacles:
  - {type: rectangle, name: box, rect: [2.0, 2.0, 0.5, 0.5], YAW}
"""


@pytest.mark.parametrize("yaw", ["yaw: .inf", "yaw: -.inf", "yaw_deg: .inf", "yaw: .nan"])
def test_a_rectangle_with_a_non_finite_yaw_is_a_map_error(yaw, tmp_path, capsys):
    path = tmp_path / "map.yaml"
    path.write_text(RECTANGLE_MAP.replace("YAW", yaw))
    code, _, err = run_cli(capsys, "map", "validate", path)
    assert code == 2, err
    assert len(err.strip().splitlines()) == 1
    assert "$.obstacles[0].yaw" in err and "Traceback" not in err


def test_a_rectangle_with_a_finite_yaw_is_accepted(tmp_path, capsys):
    path = tmp_path / "map.yaml"
    path.write_text(RECTANGLE_MAP.replace("YAW", "yaw_deg: 45"))
    code, _, err = run_cli(capsys, "map", "validate", path)
    assert code == 0, err


@pytest.mark.parametrize("name", ["good.txt", "good", "good.yaml.bak"])
def test_load_map_refuses_other_suffixes(name, tmp_path, capsys):
    path = tmp_path / name
    path.write_text(GARCIA.read_text())
    code, _, err = run_cli(capsys, "map", "validate", path)
    assert code == 2
    assert len(err.strip().splitlines()) == 1
    assert "unsupported file type" in err and ".yaml, .yml or .json" in err


@pytest.mark.parametrize("name", ["good.yaml", "good.YML", "good.yml"])
def test_load_map_accepts_yaml_suffixes(name, tmp_path):
    from visiwalk.maps import load_map

    path = tmp_path / name
    path.write_text(GARCIA.read_text())
    assert load_map(path).name == "garcia2013"


@settings(max_examples=40, deadline=None)
@given(st.floats(3.0, 7.0), st.floats(3.0, 7.0), st.floats(0.1, 1.5), st.floats(0.1, 1.5),
       st.floats(-180.0, 180.0), st.booleans())
def test_rectangle_corners_are_the_rotated_half_extents(cx, cy, half_x, half_y, yaw_deg, in_degrees):
    """Oracle: corner = centre + half_x (cos, sin) +- half_y (-sin, cos), the body axes turned by +yaw."""
    yaw = math.radians(yaw_deg)
    spec = {"type": "rectangle", "rect": [cx, cy, half_x, half_y]}
    spec.update({"yaw_deg": yaw_deg} if in_degrees else {"yaw": yaw})
    world = Map.from_dict(variant(obstacles=[spec], landmarks=[{"name": "L", "position": [0.5, 0.5]}]))
    polygon = world.obstacles[0].polygon
    axis_x, axis_y = np.array([math.cos(yaw), math.sin(yaw)]), np.array([-math.sin(yaw), math.cos(yaw)])
    expected = [np.array([cx, cy]) + sx * half_x * axis_x + sy * half_y * axis_y
                for sx in (-1, 1) for sy in (-1, 1)]
    corners = np.asarray(polygon.exterior.coords)[:-1]
    assert len(corners) == 4
    for corner in expected:
        assert np.min(np.hypot(*(corners - corner).T)) < 1e-9
    assert polygon.area == pytest.approx(4.0 * half_x * half_y)
    # A point just inside the tip of the long body axis is inside; the mirror turn (-yaw) would miss it.
    along = np.array([cx, cy]) + 0.95 * half_x * axis_x + 0.9 * half_y * axis_y
    assert shapely.contains_xy(polygon, *along)


def test_unknown_grid_cells_are_obstacles_unless_the_map_says_free(tmp_path):
    """The documented default of an occupancy_grid obstacle's ``unknown`` key is ``obstacle``:
    a grid whose middle column is unknown (occupancy 0.5, between the thresholds) and whose
    other cells are free loads with an obstacle over that column; with ``unknown: free`` the grid
    has no obstacle cell, which the loader refuses."""
    shade = np.ones((4, 6))
    shade[:, 3] = 0.5  # x in [1.5, 2.0]: unknown

    def load(**unknown):
        return _grid_world(tmp_path, shade, [0.5, 1.0], **unknown)

    for world in (load(), load(unknown="obstacle")):
        covered = shapely.union_all([obstacle.polygon for obstacle in world.obstacles])
        assert covered.covers(shapely.box(1.5, 0.0, 2.0, 2.0))
        assert not covered.intersects(shapely.box(0.0, 0.0, 1.2, 2.0))
    with pytest.raises(MapError, match="no obstacle cell"):
        load(unknown="free")
