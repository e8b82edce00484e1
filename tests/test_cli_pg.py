"""``visiwalk pg`` end to end: files, JSON schema, exit codes."""

from __future__ import annotations

import json
import math

import jsonschema
import numpy as np
import pytest
from conftest import NEAR_PI, run_cli, same_direction

from visiwalk.cli.main import main
from visiwalk.metrics import walk_metrics
from visiwalk.pg.walk import simulate_constant
from visiwalk.results import walk_result_to_json, walk_schema


def test_pg_command_writes_valid_json_and_plot(tmp_path, capsys):
    output = tmp_path / "pg.json"
    plot = tmp_path / "pg.png"
    code = main(["pg", "--vref", "0.2", "0", "0", "--duration", "3", "-o", str(output), "--plot", str(plot)])
    assert code == 0
    assert "footsteps" in capsys.readouterr().out
    document = json.loads(output.read_text())
    jsonschema.validate(document, walk_schema())
    assert document["frame"] == "world" and document["solver"] == "daqp"
    assert plot.stat().st_size > 10_000
    com = np.array(document["com"])
    assert np.allclose(np.diff(com[:, 0]), 0.1)
    assert len(document["timings"]) == len(com) - 1
    steps = document["footsteps"]
    assert [step["index"] for step in steps] == list(range(len(steps)))
    assert {step["side"] for step in steps} == {"left", "right"}
    assert all(timing["position"]["status"] for timing in document["timings"])


def test_pg_command_rejects_bad_input_and_writes_nothing(tmp_path, capsys):
    output = tmp_path / "pg.json"
    assert main(["pg", "--vref", "0.2", "0", "0", "--duration", "-1", "-o", str(output)]) == 2
    assert "duration" in capsys.readouterr().err
    assert main(["pg", "--vref", "0.2", "0", "0", "--duration", "2", "-o", str(output),
                 "--plot", str(tmp_path / "pg.bmp")]) == 2
    assert main(["pg", "--vref", "0.2", "0", "0", "--duration", "2", "--solver", "nope",
                 "-o", str(output)]) == 2
    assert not output.exists()


def test_walk_json_roundtrip_matches_result():
    result = simulate_constant((0.1, 0.05, 0.0), 2.0)
    document = json.loads(json.dumps(walk_result_to_json(result, walk_metrics(result)), allow_nan=False))
    jsonschema.validate(document, walk_schema())
    assert len(document["footsteps"]) == len(result.footsteps)
    np.testing.assert_allclose(np.array(document["cop"]), result.cop, atol=1e-9)
    for step, row in zip(result.footsteps, document["footsteps"], strict=True):
        assert math.isclose(row["yaw"], step.pose.yaw, abs_tol=1e-9)
        assert row["t_end"] >= row["t_start"]


def test_pg_command_checks_outputs_before_work(tmp_path, capsys):
    assert main(["pg", "--vref", "0.2", "0", "0", "--duration", "2", "-o", str(tmp_path / "pg.txt")]) == 2
    assert main(["pg", "--vref", "0.2", "0", "0", "--duration", "2",
                 "-o", str(tmp_path / "missing" / "pg.json")]) == 2
    assert "does not exist" in capsys.readouterr().err


def test_field_walk_json_and_plot(tmp_path):
    from visiwalk.cli.pg_plot import walk_figure
    from visiwalk.maps.types import FOV, Pose2D
    from visiwalk.output import figure_bytes, write_file
    from visiwalk.pg.walk import SimulationSettings, simulate
    from visiwalk.planner.field import HeadingField

    field = HeadingField.compute(goal=(-3.0, 0.0, 0.0), fov=FOV.symmetric(math.radians(45.0)),
                                 landmark=(0.0, 0.0), extent=(-4.5, 2.0, -2.0, 4.0), resolution=0.05)
    result = simulate([field], Pose2D(0.5, 2.5, -1.7), SimulationSettings(max_duration=12.0))
    document = walk_result_to_json(result, walk_metrics(result), {"command": "pg"})
    jsonschema.validate(document, walk_schema())
    assert {timing["mode"] for timing in document["timings"]} >= {"nonholonomic", "stop"}
    figure = walk_figure(result, landmark=field.landmark, fov_half_angle=field.fov.half_angle, title="field")
    write_file(tmp_path / "walk.svg", figure_bytes(figure, tmp_path / "walk.svg"))
    assert (tmp_path / "walk.svg").stat().st_size > 10_000


@pytest.mark.parametrize("yaw", NEAR_PI)
def test_pg_at_a_start_yaw_of_pi_writes_a_schema_valid_result(yaw, tmp_path, capsys):
    output = tmp_path / "pg.json"
    code, _, err = run_cli(capsys, "pg", "--vref", 0.2, 0, 0, "--duration", 0.5, "--start", 0, 0,
                       repr(yaw), "-o", output)
    assert code == 0, err
    document = json.loads(output.read_text())
    jsonschema.validate(document, walk_schema())
    assert same_direction(document["footsteps"][0]["yaw"], yaw, 1e-8)


def test_a_walk_result_saves_the_pg_document_and_its_figure(tmp_path):
    result = simulate_constant((0.1, 0.0, 0.1), 1.6)
    result.save(tmp_path / "pg.json")
    result.plot(tmp_path / "pg.png", title="constant")
    document = json.loads((tmp_path / "pg.json").read_text())
    jsonschema.validate(document, walk_schema())
    assert document == json.loads(json.dumps(result.to_json()))
    assert len(document["footsteps"]) == len(result.footsteps)
    assert (tmp_path / "pg.png").read_bytes()[:4] == b"\x89PNG"
