"""visiwalk export: ROS 2 bags read back with independent readers; StepTarget / IHMC lists round-trip."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from mcap.reader import make_reader
from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_typestore
from walk_factory import synthetic_walk, write_walk

from visiwalk.cli.main import main
from visiwalk.cli.steps import from_ihmc, from_step_targets, steps_document, to_ihmc, to_step_targets
from visiwalk.maps import load_map
from visiwalk.maps.grid import load_occupancy_grid

STORE = get_typestore(Stores.ROS2_HUMBLE)


def _yaw(quaternion) -> float:
    return 2.0 * math.atan2(quaternion.z, quaternion.w)


def _read_mcap(folder):
    """Every message with mcap's own reader; CDR decoded by rosbags from the schema name in the file."""
    (path,) = folder.glob("*.mcap")
    messages = {}
    with path.open("rb") as stream:
        for schema, channel, message in make_reader(stream).iter_messages(log_time_order=True):
            assert schema.encoding == "ros2msg" and channel.message_encoding == "cdr"
            decoded = STORE.deserialize_cdr(message.data, schema.name)
            messages.setdefault(channel.topic, []).append((message.log_time, schema.name, decoded))
    return messages


@pytest.fixture
def grid_walk(tmp_path, examples_dir):
    document = synthetic_walk(str(examples_dir / "office_from_grid.yaml"))
    return document, write_walk(tmp_path / "walk.json", document)


def test_bag_holds_every_sample_with_its_time(grid_walk, tmp_path, examples_dir):
    document, walk_path = grid_walk
    bag = tmp_path / "bag"
    assert main(["export", walk_path, "--format", "rosbag2", "-o", str(bag)]) == 0
    messages = _read_mcap(bag)
    com, cop, steps = np.array(document["com"]), np.array(document["cop"]), document["footsteps"]
    yaw = np.array(document["trunk_yaw"])[:, 1]
    expected_counts = {"/visiwalk/com": len(com), "/visiwalk/com_path": 1, "/visiwalk/cop": len(cop),
                       "/visiwalk/footsteps": 1, "/visiwalk/soles": len(steps), "/visiwalk/fov": len(com),
                       "/visiwalk/plan/subgoals": 1, "/visiwalk/plan/path": 1, "/visiwalk/map/markers": 1,
                       "/map": 1}
    assert {topic: len(items) for topic, items in messages.items()} == expected_counts
    ns = np.rint(com[:, 0] * 1e9).astype(np.int64)
    poses = messages["/visiwalk/com"]
    assert [item[0] for item in poses] == ns.tolist()
    assert all(item[1] == "geometry_msgs/msg/PoseStamped" for item in poses)
    stamps = [m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for _, _, m in poses]
    assert stamps == ns.tolist() and all(m.header.frame_id == "map" for _, _, m in poses)
    np.testing.assert_allclose([[m.pose.position.x, m.pose.position.y] for _, _, m in poses], com[:, 1:],
                               atol=1e-12)
    np.testing.assert_allclose([_yaw(m.pose.orientation) for _, _, m in poses], yaw, atol=1e-12)
    (_, _, path), = messages["/visiwalk/com_path"]
    assert len(path.poses) == len(com)
    np.testing.assert_allclose([[p.pose.position.x, p.pose.position.y] for p in path.poses], com[:, 1:])
    assert [item[0] for item in messages["/visiwalk/cop"]] == np.rint(cop[:, 0] * 1e9).astype(int).tolist()
    np.testing.assert_allclose([[m.point.x, m.point.y] for _, _, m in messages["/visiwalk/cop"]], cop[:, 1:])
    (_, _, array), = messages["/visiwalk/footsteps"]
    np.testing.assert_allclose([[p.position.x, p.position.y, _yaw(p.orientation)] for p in array.poses],
                               [[s["x"], s["y"], s["yaw"]] for s in steps], atol=1e-12)
    world = load_map(examples_dir / "office_from_grid.yaml")
    soles = messages["/visiwalk/soles"]
    assert [item[0] for item in soles] == sorted(round(s["t_start"] * 1e9) for s in steps)
    by_landing = sorted(steps, key=lambda s: (s["t_start"], s["index"]))
    for (_, _, message), step in zip(soles, by_landing, strict=True):
        (marker,) = message.markers
        assert marker.id == step["index"] and marker.type == marker.CUBE and marker.ns == "soles"
        assert (marker.color.r > marker.color.b) == (step["side"] == "left")
        assert math.isclose(marker.scale.x, world.robot.foot_length)
        assert math.isclose(marker.scale.y, world.robot.foot_width)
    (_, _, grid_message), = messages["/map"]
    grid = load_occupancy_grid(examples_dir / "grids" / "office.yaml")
    assert (grid_message.info.width, grid_message.info.height) == (grid.width, grid.height)
    assert grid_message.info.resolution == np.float32(grid.resolution)      # float32 in the message
    assert (grid_message.info.origin.position.x, grid_message.info.origin.position.y) == (-0.25, -0.25)
    np.testing.assert_array_equal(grid_message.data, grid.data.ravel())


def test_fov_cone_colour_follows_the_active_landmark_bearing(grid_walk, tmp_path, examples_dir):
    document, walk_path = grid_walk
    bag = tmp_path / "bag"
    assert main(["export", walk_path, "--format", "rosbag2", "-o", str(bag)]) == 0
    world = load_map(examples_dir / "office_from_grid.yaml")
    positions = {landmark.name: landmark.position for landmark in world.landmarks}
    active = [positions[document["segments"][k]["landmark"]] for k in document["com_segment"]]
    greens = []
    for (_, _, message), (_, x, y), (_, yaw), target in zip(
            _read_mcap(bag)["/visiwalk/fov"], document["com"], document["trunk_yaw"], active, strict=True):
        cone, landmark = message.markers
        assert (cone.points[1].x, cone.points[1].y) == (x, y)
        offset = math.remainder(math.atan2(target[1] - y, target[0] - x) - yaw, 2 * math.pi)
        visible = abs(offset) <= world.sensor.fov_half_angle
        assert (cone.color.g > cone.color.r) == visible == (landmark.color.g > landmark.color.r)
        assert (landmark.pose.position.x, landmark.pose.position.y) == target
        greens.append(visible)
    assert any(greens) and not all(greens)


def test_bag_reads_with_rosbags_and_refuses_to_overwrite(grid_walk, tmp_path, capsys):
    _, walk_path = grid_walk
    bag = tmp_path / "bag"
    assert main(["export", walk_path, "--format", "rosbag2", "-o", str(bag)]) == 0
    with Reader(bag) as reader:
        counts = {connection.topic: connection.msgcount for connection in reader.connections}
        assert reader.message_count == sum(counts.values())
        assert reader.start_time == 0 and reader.duration == 8 * 10**9 + 1
        durability = {connection.topic: [qos.durability.name for qos in connection.ext.offered_qos_profiles]
                      for connection in reader.connections}
        assert durability["/map"] == ["TRANSIENT_LOCAL"] and durability["/visiwalk/com"] == []
    capsys.readouterr()
    assert main(["export", walk_path, "--format", "rosbag2", "-o", str(bag)]) == 2
    assert "already exists" in capsys.readouterr().err
    assert main(["export", walk_path, "--format", "rosbag2", "-o", str(tmp_path / "no" / "bag")]) == 2
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bag", "walk.json"]


def test_walk_without_map_or_optional_keys(tmp_path, capsys):
    document = synthetic_walk("nowhere/missing.yaml")
    for key in ("segments", "com_segment", "start", "goal", "subgoals", "metrics", "map"):
        document.pop(key)
    walk_path = write_walk(tmp_path / "walk.json", document)
    assert main(["export", walk_path, "--format", "rosbag2", "-o", str(tmp_path / "bag")]) == 0
    topics = set(_read_mcap(tmp_path / "bag"))
    assert topics == {"/visiwalk/com", "/visiwalk/com_path", "/visiwalk/cop", "/visiwalk/footsteps",
                      "/visiwalk/soles", "/visiwalk/fov"}
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"com": [[0, 1, 2]]}))
    capsys.readouterr()
    assert main(["export", str(bad), "--format", "steps", "-o", str(tmp_path / "s.json")]) == 2
    err = capsys.readouterr().err
    assert "cop: required key missing" in err and len(err.strip().splitlines()) == 1


footstep_lists = st.lists(
    st.tuples(st.sampled_from(["left", "right"]), st.floats(-20, 20), st.floats(-20, 20),
              st.floats(-math.pi, math.pi, exclude_max=True), st.floats(0.0, 2.0), st.floats(0.0, 2.0)),
    min_size=2, max_size=30)


def _footsteps(rows):
    steps, t = [], 0.0
    for index, (side, x, y, yaw, gap, stay) in enumerate(rows):
        t += gap
        steps.append({"index": index, "side": side, "x": x, "y": y, "yaw": yaw, "t_start": t,
                      "t_end": t + stay})
    return steps


@settings(max_examples=200, deadline=None)
@given(rows=footstep_lists)
def test_step_targets_round_trip_and_match_frame_composition(rows):
    steps = _footsteps(rows)
    targets = to_step_targets(steps)
    for previous, step, target in zip(steps[:-1], steps[1:], targets["steps"], strict=True):
        # Oracle: homogeneous transforms, previous^-1 @ step.
        def matrix(pose):
            c, s = math.cos(pose["yaw"]), math.sin(pose["yaw"])
            return np.array([[c, -s, pose["x"]], [s, c, pose["y"]], [0, 0, 1]])
        relative = np.linalg.solve(matrix(previous), matrix(step))
        assert target["pose"]["x"] == pytest.approx(relative[0, 2], abs=1e-9)
        assert target["pose"]["y"] == pytest.approx(relative[1, 2], abs=1e-9)
        assert math.remainder(target["pose"]["theta"] - math.atan2(relative[1, 0], relative[0, 0]),
                              2 * math.pi) == pytest.approx(0.0, abs=1e-9)
        assert target["leg"] == (1 if step["side"] == "left" else 0)
    back = from_step_targets(json.loads(json.dumps(targets)))
    assert [s["side"] for s in back] == [s["side"] for s in steps]
    for got, want in zip(back, steps, strict=True):
        assert got["x"] == pytest.approx(want["x"], abs=1e-7)
        assert got["y"] == pytest.approx(want["y"], abs=1e-7)
        assert math.remainder(got["yaw"] - want["yaw"], 2 * math.pi) == pytest.approx(0.0, abs=1e-9)


@settings(max_examples=200, deadline=None)
@given(rows=footstep_lists)
def test_ihmc_round_trip(rows):
    steps = _footsteps(rows)
    # Walk-like timing: a foot lifts off after the previous footstep landed and before it lands again.
    for number, step in enumerate(steps):
        later = [s for s in steps[number + 1:] if s["side"] == step["side"]]
        step["t_end"] = (later[0]["t_start"] + steps[steps.index(later[0]) - 1]["t_start"]) / 2 if later \
            else steps[-1]["t_start"]
    message = to_ihmc(steps)
    assert len(message["initial_stance"]) == len({s["side"] for s in steps})
    for data in message["footstep_data_list"]:
        assert data["swing_duration"] >= -1e-12 and data["transfer_duration"] >= -1e-12
        assert data["robot_side"] in (0, 1)
        assert math.isclose(math.hypot(data["orientation"]["z"], data["orientation"]["w"]), 1.0)
    back = from_ihmc(json.loads(json.dumps(message)))
    assert len(back) == len(steps)
    last = {s["side"]: s["index"] for s in steps}
    for got, want in zip(back, steps, strict=True):
        assert got["side"] == want["side"] and got["index"] == want["index"]
        for key in ("x", "y", "t_start"):
            assert got[key] == pytest.approx(want[key], abs=1e-9)
        assert math.remainder(got["yaw"] - want["yaw"], 2 * math.pi) == pytest.approx(0.0, abs=1e-9)
        if want["index"] != last[want["side"]]:
            assert got["t_end"] == pytest.approx(want["t_end"], abs=1e-9)


def test_steps_file(grid_walk, tmp_path):
    document, walk_path = grid_walk
    assert main(["export", walk_path, "--format", "steps", "-o", str(tmp_path / "steps.json")]) == 0
    written = json.loads((tmp_path / "steps.json").read_text())
    assert written == json.loads(json.dumps(steps_document(document["footsteps"])))
    assert len(written["step_targets"]["steps"]) == len(document["footsteps"]) - 1
    assert len(written["ihmc"]["footstep_data_list"]) == len(document["footsteps"]) - 2
    # The first IHMC step is footstep 2 (right): it swings from footstep 0 once footstep 1 stands.
    first = written["ihmc"]["footstep_data_list"][0]
    assert first["robot_side"] == 1 and first["swing_duration"] == pytest.approx(1.6 - 0.8)


def test_readme_step_target_snippet_runs(examples_dir):
    from pathlib import Path

    readme = (Path(examples_dir).parents[1] / "README.md").read_text()
    start = readme.index("<!-- step-target-snippet -->")
    lines = []
    for line in readme[start:].splitlines()[2:]:     # the indented block after the marker
        if line and not line.startswith("    "):
            break
        lines.append(line[4:])
    block = "\n".join(lines)
    steps = _footsteps([("right", 0, 0, 0.3, 0, 1), ("left", 0.1, 0.2, 0.5, 1, 1),
                        ("right", 0.4, 0.1, -3.1, 1, 1)])
    namespace = {"steps": steps}
    exec(block, namespace)  # noqa: S102
    expected = [(t["pose"]["x"], t["pose"]["y"], t["pose"]["theta"], t["leg"])
                for t in to_step_targets(steps)["steps"]]
    assert namespace["targets"] == [pytest.approx(row, abs=1e-12) for row in expected]


def test_planned_path_is_rebuilt_as_the_planner_made_it(examples_dir, tmp_path):
    from visiwalk.cli.walk_source import planned_path, read_walk
    from visiwalk.planner.global_planner import plan

    world = load_map(examples_dir / "office.yaml")
    query = world.query("diagonal")
    result = plan(world, query.start, query.goal, seed=0)
    assert len(result.subsegments) > 1
    document = synthetic_walk(str(examples_dir / "office.yaml"))

    def pose(p):
        return {"x": p.x, "y": p.y, "yaw": p.yaw}
    document["segments"] = [{"landmark": s.landmark, "word": s.word, "length": s.length,
                             "start": pose(s.start), "goal": pose(s.goal)} for s in result.subsegments]
    walk = read_walk(write_walk(tmp_path / "walk.json", document))
    rebuilt = planned_path(walk)

    def positions(rows):
        xy = np.asarray(rows)[:, :2]
        keep = np.ones(len(xy), dtype=bool)
        keep[1:] = np.abs(np.diff(xy, axis=0)).max(axis=1) > 1e-12
        return xy[keep]
    np.testing.assert_allclose(positions(rebuilt), positions(result.path), atol=1e-9)
    document["plan_path"] = [[0.0, 0.0, 0.0], [1.0, 1.0, 0.5]]
    walk = read_walk(write_walk(tmp_path / "walk.json", document))
    np.testing.assert_array_equal(planned_path(walk), [[0, 0, 0], [1, 1, 0.5]])


def test_a_real_walk_round_trips_through_the_bag(examples_dir, tmp_path):
    walk_path = tmp_path / "walk.json"
    assert main(["--quiet", "walk", str(examples_dir / "office_from_grid.yaml"), "--query", "across",
                 "-o", str(walk_path)]) in (0, 5)
    document = json.loads(walk_path.read_text())
    assert main(["export", str(walk_path), "--format", "rosbag2", "-o", str(tmp_path / "bag")]) == 0
    messages = _read_mcap(tmp_path / "bag")
    com, cop = np.array(document["com"]), np.array(document["cop"])
    for topic, rows in (("/visiwalk/com", com), ("/visiwalk/cop", cop), ("/visiwalk/fov", com)):
        assert [item[0] for item in messages[topic]] == np.rint(rows[:, 0] * 1e9).astype(np.int64).tolist()
    assert len(messages["/visiwalk/soles"]) == len(document["footsteps"])
    assert len(messages["/map"]) == 1 and len(messages["/visiwalk/plan/path"]) == 1
    (_, _, path), = messages["/visiwalk/plan/path"]
    start, goal = document["segments"][0]["start"], document["segments"][-1]["goal"]
    first, last = path.poses[0].pose.position, path.poses[-1].pose.position
    assert (first.x, first.y) == pytest.approx((start["x"], start["y"]), abs=1e-9)
    assert (last.x, last.y) == pytest.approx((goal["x"], goal["y"]), abs=1e-9)
    assert main(["view", str(walk_path), "-o", str(tmp_path / "walk.html")]) == 0
    assert (tmp_path / "walk.html").stat().st_size < 2_000_000
