"""``visiwalk walk``, ``paper`` and ``demo`` end to end, checked independently of the pipeline."""

from __future__ import annotations

import json
import math

import jsonschema
import numpy as np
import pytest
import shapely
from conftest import EXAMPLES, GARCIA, run_cli

from visiwalk.cli.main import main
from visiwalk.experiments import TABLE_METRICS
from visiwalk.maps import load_map
from visiwalk.results import walk_schema

WALK_METRICS = {key for key, _, _ in TABLE_METRICS} | {"final_com_error_m", "reached"}


def sole_polygons(document, world):
    half_length, half_width = world.robot.foot_length / 2, world.robot.foot_width / 2
    polygons = []
    for step in document["footsteps"]:
        c, s = math.cos(step["yaw"]), math.sin(step["yaw"])
        corners = [(step["x"] + c * dx - s * dy, step["y"] + s * dx + c * dy)
                   for dx, dy in ((half_length, half_width), (-half_length, half_width),
                                  (-half_length, -half_width), (half_length, -half_width))]
        polygons.append(shapely.Polygon(corners))
    return polygons


def check_walk(document, world, goal_xy, *, fov_fraction_min: float):
    jsonschema.validate(document, walk_schema())
    assert document["command"] == "walk" and WALK_METRICS <= set(document["metrics"])
    # Footsteps never touch an obstacle (independent sole rectangles).
    if world.obstacles:
        union = shapely.union_all([obstacle.polygon for obstacle in world.obstacles])
        assert not any(union.intersects(polygon) for polygon in sole_polygons(document, world))
    # The landmark of the active sub-segment stays in the FOV of the trunk.
    com = np.array(document["com"])
    yaw = np.array(document["trunk_yaw"])[:, 1]
    positions = {lm.name: lm.position for lm in world.landmarks}
    active = [positions[document["segments"][index]["landmark"]] for index in document["com_segment"]]
    assert len(active) == len(com)
    active = np.array(active)
    bearing = np.arctan2(active[:, 1] - com[:, 2], active[:, 0] - com[:, 1]) - yaw
    wrapped = np.remainder(bearing + math.pi, 2 * math.pi) - math.pi
    visible = np.abs(wrapped) <= world.sensor.fov_half_angle + 1e-9
    assert math.isclose(visible.mean(), document["metrics"]["landmark_in_fov_fraction"], abs_tol=1e-12)
    assert visible.mean() >= fov_fraction_min
    # The last two footsteps stand at the goal.
    last = document["footsteps"][-2:]
    middle = np.mean([[step["x"], step["y"]] for step in last], axis=0)
    assert math.dist(middle, goal_xy) <= 0.15
    # Times are consistent: footsteps in order, CoM sampled at T.
    starts = [step["t_start"] for step in document["footsteps"]]
    assert starts == sorted(starts)
    assert np.allclose(np.diff(com[:, 0]), document["parameters"]["sampling_period"])


@pytest.mark.parametrize(("map_name", "query", "fov_fraction_min"),
                         [("garcia2013", "paper", 1.0), ("office", "diagonal", 1.0),
                          # across switches landmarks where no heading sees both (a "blind
                          # switch"): the feet turn at most 0.09 rad a step meanwhile.
                          ("office", "across", 0.75)])
def test_walk_end_to_end(map_name, query, fov_fraction_min, tmp_path, capsys):
    output = tmp_path / "walk.json"
    plot = tmp_path / "walk.png"
    velocities = tmp_path / "velocities.svg"
    code = main(["walk", str(EXAMPLES / f"{map_name}.yaml"), "--query", query, "-o", str(output),
                 "--plot", str(plot), "--plot-velocities", str(velocities)])
    err = capsys.readouterr().err
    world = load_map(EXAMPLES / f"{map_name}.yaml")
    document = json.loads(output.read_text())  # written whatever the outcome
    assert code == (0 if document["outcome"] == "reached" else 5), err
    assert (document["outcome"] == "reached") == (document["outcome_reasons"] == [])
    if code == 5:
        assert err.strip().splitlines()[-1].startswith(f"visiwalk walk: {document['outcome']}: ")
    check_walk(document, world, world.query(query).goal.xy, fov_fraction_min=fov_fraction_min)
    assert plot.read_bytes()[:4] == b"\x89PNG" and b"<svg" in velocities.read_bytes()[:400]


def test_noisy_walk_is_reproducible_and_the_seed_matters(tmp_path):
    paths = [tmp_path / "a.json", tmp_path / "b.json", tmp_path / "c.json"]
    for path, seed in zip(paths, ("4", "4", "5"), strict=True):
        assert main(["walk", str(EXAMPLES / "garcia2013.yaml"), "--query", "paper", "--noise-xy", "0.2",
                     "--noise-yaw", "10", "--seed", seed, "-o", str(path), "--quiet"]) in (0, 5)
    first, second, other = (json.loads(path.read_text()) for path in paths)
    assert first["footsteps"] == second["footsteps"]
    assert first["com"] == second["com"]
    assert other["com"] != first["com"]


def write_map(tmp_path, **changes):
    document = {
        "schema_version": 1,
        "bounds": [0, 0, 10, 6],
        "sensor": {"fov_half_angle_deg": 45},
        "landmarks": [{"name": "L", "position": [1, 3], "range_min": 0.5, "range_max": 9}],
        "obstacles": [{"type": "rectangle", "rect": [5, 3, 0.5, 1.0]}],
    }
    document.update(changes)
    path = tmp_path / "map.json"
    path.write_text(json.dumps(document))
    return path


@pytest.mark.parametrize(
    ("arguments", "expected_code", "message"),
    [
        (["--start", "5", "3", "0", "--goal", "8", "1", "0"], 2, "bad start pose"),
        (["--start", "2", "3", "0", "--goal", "12", "3", "0"], 2, "outside the map bounds"),
        (["--start", "2", "3", "0", "--goal", "7", "3", "3.1"], 3, "goal invalid"),
        (["--start", "2", "3", "0"], 2, "--goal"),
        (["--query", "nope"], 2, "no query named"),
        (["--start", "2", "3", "0", "--goal", "8", "1", "0", "--speed", "-1"], 2, "--speed"),
        (["--start", "2", "3", "0", "--goal", "8", "1", "0", "--frobnicate"], 2, "unrecognized"),
    ],
)
def test_walk_bad_input_one_line_and_no_output(arguments, expected_code, message, tmp_path, capsys):
    map_path = write_map(tmp_path)
    output = tmp_path / "out" / "walk.json"
    output.parent.mkdir()
    code = main(["walk", str(map_path), *arguments, "-o", str(output),
                 "--plot", str(tmp_path / "out" / "w.png")])
    captured = capsys.readouterr()
    assert code == expected_code
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], captured.err
    assert "Traceback" not in captured.err
    assert list(output.parent.iterdir()) == []


def test_walk_bad_map_file(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("schema_version: 1\nbounds: [0, 0, 1]\nlandmarks: [{name: L, position: [0, 0]}]\n")
    output = tmp_path / "walk.json"
    assert main(["walk", str(bad), "--start", "0", "0", "0", "--goal", "1", "1", "0", "-o", str(output)]) == 2
    err = capsys.readouterr().err
    assert "$.bounds" in err and len(err.strip().splitlines()) == 1
    assert not output.exists()


def test_demo_writes_its_outputs(tmp_path, capsys):
    assert main(["demo", "-o", str(tmp_path / "demo"), "--quiet"]) == 0
    names = sorted(path.name for path in (tmp_path / "demo").iterdir())
    assert names == ["map.png", "walk-velocities.png", "walk.json", "walk.png"]
    jsonschema.validate(json.loads((tmp_path / "demo" / "walk.json").read_text()), walk_schema())


def test_demo_reports_a_walk_that_misses_its_promise_and_exits_5(tmp_path, capsys, monkeypatch):
    """#10 item 6 for the demo: a walk cut short after 5 s is 'missed', its outputs are still written."""
    import dataclasses

    from visiwalk.cli import demo_command

    real_walk = demo_command.walk

    def short_walk(world, start, goal, settings, **options):
        return real_walk(world, start, goal, dataclasses.replace(settings, max_duration=5.0), **options)

    monkeypatch.setattr(demo_command, "walk", short_walk)
    code = main(["demo", "-o", str(tmp_path / "demo"), "--quiet"])
    out, err = capsys.readouterr()
    assert code == 5, err
    document = json.loads((tmp_path / "demo" / "walk.json").read_text())
    assert document["outcome"] == "missed" and document["metrics"]["reached"] is False
    assert err.strip().splitlines()[-1].startswith("visiwalk demo: missed: the walk stopped")
    assert "walk: missed:" in out
    assert sorted(path.name for path in (tmp_path / "demo").iterdir()) == [
        "map.png", "walk-velocities.png", "walk.json", "walk.png"]


@pytest.mark.parametrize("command", ["paper", "demo"])
def test_unwritable_output_folder_fails_before_any_work(command, tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("")
    assert main([command, "-o", str(blocker / "inside"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "cannot create the output folder" in err


def test_walk_writes_nothing_when_a_figure_cannot_be_written(tmp_path, capsys):
    output = tmp_path / "walk.json"
    code = main(["walk", str(EXAMPLES / "garcia2013.yaml"), "--query", "paper", "-o", str(output),
                 "--plot", "/proc/visiwalk-test.png", "--quiet"])
    assert code == 2 and "cannot write" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("width", ["-1", "inf", "nan"])
def test_a_bad_lateral_width_exits_2_with_one_line(width, tmp_path, capsys):
    output = tmp_path / "w.json"
    code, _, err = run_cli(capsys, "walk", GARCIA, "--query", "paper", "--lateral-width", width,
                       "-o", output)
    assert code == 2, err
    assert len(err.strip().splitlines()) == 1 and "--lateral-width" in err
    assert not output.exists()
