"""visiwalk.pipeline and the root API: walk(), settings, Walk.to_json/save/plot, maps given as paths."""

from __future__ import annotations

import json
import math
import os
import re
from pathlib import Path

import jsonschema
import numpy as np
import pytest
from conftest import EXAMPLES, ROOT

import visiwalk
from visiwalk.cli.main import main
from visiwalk.errors import InputError
from visiwalk.pipeline import WalkSettings
from visiwalk.results import walk_schema

GARCIA = EXAMPLES / "garcia2013.yaml"

#: Members of a walk document that measure wall time (differ from run to run).
WALL_TIME = ("timings", "stage_times")
WALL_TIME_METRICS = ("iteration_median_s", "iteration_p90_s")


@pytest.fixture(scope="module")
def garcia_walk():
    world = visiwalk.load_map(GARCIA)
    query = world.query("paper")
    return visiwalk.walk(str(GARCIA), query.start, query.goal)


def without_wall_time(document: dict) -> dict:
    document = {key: value for key, value in document.items() if key not in WALL_TIME}
    document["metrics"] = {key: value for key, value in document["metrics"].items()
                           if key not in WALL_TIME_METRICS}
    return document


def test_plan_accepts_a_map_file_path_or_a_map():
    world = visiwalk.load_map(GARCIA).build_geometry()
    query = world.query("paper")
    from_path = visiwalk.plan(str(GARCIA), query.start, query.goal)
    from_map = visiwalk.plan(world, query.start, query.goal)
    assert isinstance(from_path, visiwalk.GlobalPlan)
    assert [segment.word for segment in from_path.subsegments] == [s.word for s in from_map.subsegments]
    assert from_path.length == from_map.length
    assert from_path.to_json()["map"]["source"] == from_map.to_json()["map"]["source"] == str(GARCIA)


def test_walk_save_writes_exactly_the_cli_document(garcia_walk, tmp_path, capsys):
    code = main(["walk", str(GARCIA), "--query", "paper", "--quiet", "-o", str(tmp_path / "cli.json")])
    assert code == (0 if garcia_walk.outcome == "reached" else 5)
    garcia_walk.save(tmp_path / "library.json")
    cli = json.loads((tmp_path / "cli.json").read_text())
    library = json.loads((tmp_path / "library.json").read_text())
    jsonschema.validate(library, walk_schema())
    assert without_wall_time(library) == without_wall_time(cli)
    assert set(library) == set(cli) and set(library["metrics"]) == set(cli["metrics"])
    assert library == json.loads(json.dumps(garcia_walk.to_json()))


def test_walk_plot_writes_both_figures(garcia_walk, tmp_path):
    garcia_walk.plot(tmp_path / "walk.png")
    garcia_walk.plot(tmp_path / "velocities.svg", velocities=True)
    assert (tmp_path / "walk.png").read_bytes().startswith(b"\x89PNG")
    assert b"<svg" in (tmp_path / "velocities.svg").read_bytes()[:500]
    with pytest.raises(InputError, match="plot format"):
        garcia_walk.plot(tmp_path / "walk.bmp")
    assert sorted(path.name for path in tmp_path.iterdir()) == ["velocities.svg", "walk.png"]


def test_plan_save_and_plot(tmp_path):
    world = visiwalk.load_map(GARCIA)
    query = world.query("paper")
    plan = visiwalk.plan(world, query.start, query.goal, seed=3)
    plan.save(tmp_path / "plan.json")
    plan.plot(tmp_path / "plan.png")
    document = json.loads((tmp_path / "plan.json").read_text())
    assert document["parameters"] == {"seed": 3, "roadmap_size": 2000, "switch": "rotate",
                                      "strict_headings": False}
    assert (tmp_path / "plan.png").stat().st_size > 1000


@pytest.mark.parametrize(("changes", "name"), [
    ({"noise_xy": -0.1}, "noise_xy"), ({"noise_yaw": float("nan")}, "noise_yaw"),
    ({"lateral_width": -1.0}, "lateral_width"), ({"speed": 2.0}, "speed"),
    ({"resolution": 0.0}, "resolution"),
    ({"roadmap_size": 0}, "roadmap_size"), ({"seed": -1}, "seed"), ({"max_duration": 0.0}, "max_duration"),
])
def test_bad_settings_name_the_setting_never_a_cli_flag(changes, name):
    with pytest.raises(InputError) as raised:
        WalkSettings(**changes)
    message = str(raised.value)
    assert f"walk setting {name} " in message and "--" not in message


def test_walk_refuses_a_malformed_pose():
    with pytest.raises(InputError, match="start pose"):
        visiwalk.walk(GARCIA, (0.5,), (-3.0, 0.0, 0.0))


def readme_python_session() -> str:
    text = (ROOT / "README.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    assert len(blocks) == 1, "the README has one Python session"
    return blocks[0]


def test_the_readme_python_session_runs_as_written(tmp_path, capsys):
    code = readme_python_session()
    assert len(code.strip().splitlines()) <= 10
    (tmp_path / "maps").symlink_to(ROOT / "maps")
    previous = Path.cwd()
    os.chdir(tmp_path)
    try:
        exec(compile(code, "README.md", "exec"), {})
    finally:
        os.chdir(previous)
    document = json.loads((tmp_path / "walk.json").read_text())
    jsonschema.validate(document, walk_schema())
    assert document["metrics"]["reached"] is True
    assert (tmp_path / "walk.png").stat().st_size > 10_000
    assert "steps" in capsys.readouterr().out


def test_the_maps_robot_drives_the_walk_and_the_json_shows_it(tmp_path):
    """#10 item 5: the issue's robot block walks differently from HRP-2 and the JSON records it."""
    document = json.loads(json.dumps({
        "schema_version": 1, "bounds": [-5, -4, 5, 4],
        "robot": {"radius": 0.3, "foot_length": 0.26, "foot_width": 0.10, "foot_separation": 0.24,
                  "step_period": 1.0, "com_height": 0.7},
        "sensor": {"fov_half_angle_deg": 45},
        "landmarks": [{"name": "L", "position": [0, 0], "range_min": 0.5, "range_max": 9}],
    }))
    from visiwalk.maps.io import map_from_document

    world = map_from_document(document).build_geometry()
    walked = visiwalk.walk(world, (2.0, 2.0, -2.4), (-2.0, 2.0, -1.0))
    written = walked.to_json()
    parameters = written["parameters"]
    for name, value in document["robot"].items():
        if name != "radius":
            assert parameters[name] == value, name
    # footsteps land every step_period = 1.0 s (10 samples), not HRP-2's 0.8 s
    landings = sorted({step["t_start"] for step in written["footsteps"][2:]})
    assert np.allclose(np.diff(landings)[:3], 1.0)
    # the double-support stance at the start is the map's feet separation apart
    first, second = written["footsteps"][:2]
    assert math.dist((first["x"], first["y"]), (second["x"], second["y"])) == pytest.approx(0.24)


def test_the_maps_hip_yaw_rate_and_crossing_limit_reach_the_mpc_and_the_json(tmp_path):
    """#10 item 5: ``hip_yaw_rate_max`` / ``feet_crossing_max`` of the robot block are what the MPC used."""
    from visiwalk.maps.io import load_map, map_from_document, save_map

    crossing, rate = 0.05, 0.25
    document = {
        "schema_version": 1, "bounds": [-5, -4, 5, 4],
        "robot": {"radius": 0.3, "hip_yaw_rate_max": rate, "feet_crossing_max": crossing},
        "sensor": {"fov_half_angle_deg": 45},
        "landmarks": [{"name": "L", "position": [0, 0], "range_min": 0.5, "range_max": 9}],
    }
    save_map(map_from_document(document), tmp_path / "m.yaml")
    world = load_map(tmp_path / "m.yaml")  # the values survive a save/load round trip
    assert (world.robot.hip_yaw_rate_max, world.robot.feet_crossing_max) == (rate, crossing)
    walked = visiwalk.walk(world, (2.0, 2.0, -2.4), (-2.0, 2.0, -1.0))
    assert (walked.result.parameters.hip_yaw_rate_max, walked.result.parameters.feet_crossing_max) == (
        rate, crossing)
    written = walked.to_json()
    assert written["parameters"]["hip_yaw_rate_max"] == rate
    assert written["parameters"]["feet_crossing_max"] == crossing
    # independent oracle on the footsteps: no toe-in beyond the map's crossing limit, no opening beyond
    # what the hip turns in one swing (yaw of each footstep minus the previous one, sign by side)
    steps = written["footsteps"]
    for previous, step in zip(steps, steps[1:], strict=False):
        change = math.remainder(step["yaw"] - previous["yaw"], math.tau)
        opening = change if step["side"] == "left" else -change
        assert -crossing - 1e-6 <= opening <= rate * written["parameters"]["step_period"] + 1e-6
    # the CLI's override wins over the map and is what the JSON shows
    output = tmp_path / "w.json"
    main(["walk", str(tmp_path / "m.yaml"), "--start", "2", "2", "-2.4", "--goal", "-2", "2", "-1",
          "--feet-crossing-max", "3", "--hip-yaw-rate-max", "0.3", "-o", str(output)])
    parameters = json.loads(output.read_text())["parameters"]
    assert parameters["feet_crossing_max"] == pytest.approx(math.radians(3))
    assert parameters["hip_yaw_rate_max"] == 0.3
