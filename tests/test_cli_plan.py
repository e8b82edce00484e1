"""``visiwalk plan``: exit codes, JSON against the shipped schema, nothing written on error."""

from __future__ import annotations

import json
import math

import jsonschema
import numpy as np
import pytest
from conftest import EXAMPLES, GARCIA, NEAR_PI, SHIPPED_MAPS, run_cli, same_direction

from visiwalk.cli.main import main
from visiwalk.maps import load_map
from visiwalk.results import plan_schema


def run(capsys, *argv):
    code = main(["plan", *map(str, argv)])
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def test_the_paper_query_writes_a_valid_plan_and_figure(tmp_path, capsys):
    output, figure = tmp_path / "plan.json", tmp_path / "plan.png"
    code, out, err = run(capsys, EXAMPLES / "garcia2013.yaml", "--query", "paper", "-o", output,
                         "--plot", figure)
    assert code == 0, err
    assert "wrote" in out and figure.stat().st_size > 10_000
    document = json.loads(output.read_text())
    jsonschema.validate(document, plan_schema())
    assert document["frame"] == "world" and document["units"]["angle"] == "rad"
    assert document["segments"][0]["word"] == "S T*T S"
    assert document["start"] == {"x": 0.5, "y": 2.5, "yaw": -1.7}
    kinds = [primitive["kind"] for primitive in document["segments"][0]["primitives"]]
    assert kinds == ["S", "T", "*", "T", "S"]


@pytest.mark.parametrize("map_path", SHIPPED_MAPS, ids=lambda path: path.stem)
def test_every_shipped_query_exits_0_or_3_for_the_blocked_ones(map_path, tmp_path, capsys):
    world = load_map(map_path)
    for query in world.queries:
        output = tmp_path / f"{query.name}.json"
        code, _, err = run(capsys, map_path, "--query", query.name, "--roadmap-size", 1000, "-o", output)
        if query.reachable:
            assert code == 0, err
            document = json.loads(output.read_text())
            jsonschema.validate(document, plan_schema())
            check_document(document, world)
        else:
            assert code == 3
            assert err.count("\n") == 1 and "no path" in err
            assert not output.exists()


def check_document(document, world):
    segments = document["segments"]
    assert segments[0]["start"] == document["start"] and segments[-1]["goal"] == document["goal"]
    for before, after in zip(segments, segments[1:], strict=False):
        assert before["goal"] == after["start"]
    assert [segment["goal"] for segment in segments[:-1]] == document["subgoals"]
    assert document["length"] == pytest.approx(sum(segment["length"] for segment in segments), abs=1e-6)
    names = {landmark.name for landmark in world.landmarks}
    assert {segment["landmark"] for segment in segments} <= names
    rows = np.array(document["path"]["rows"])
    assert len(rows) == len(document["path"]["segment"])
    assert np.allclose(rows[0, :2], [document["start"]["x"], document["start"]["y"]])
    assert np.allclose(rows[-1, :2], [document["goal"]["x"], document["goal"]["y"]])
    steps = document["footsteps"]
    assert [step["index"] for step in steps] == list(range(len(steps)))
    assert all(a["side"] != b["side"] for a, b in zip(steps[1:], steps[2:], strict=False))
    assert all(step["t_start"] <= step["t_end"] for step in steps)
    # Feet of the final pair stand beside the goal, one foot separation apart.
    last = steps[-2:]
    gap = math.hypot(last[0]["x"] - last[1]["x"], last[0]["y"] - last[1]["y"])
    assert gap == pytest.approx(world.robot.foot_separation, abs=1e-6)


def test_same_seed_same_file_other_seed_other_roadmap(tmp_path, capsys):
    paths = [tmp_path / name for name in ("a.json", "b.json", "c.json")]
    for path, seed in zip(paths, (5, 5, 6), strict=True):
        code, _, err = run(capsys, EXAMPLES / "office.yaml", "--query", "diagonal", "--seed", seed,
                           "--roadmap-size", 800, "-o", path)
        assert code == 0, err
    documents = [json.loads(path.read_text()) for path in paths]
    for document in documents:
        document["stats"] = {key: value for key, value in document["stats"].items() if "time" not in key}
    assert documents[0] == documents[1]
    assert documents[0]["segments"] != documents[2]["segments"]


def test_explicit_poses_and_a_roadmap_figure(tmp_path, capsys):
    output, figure = tmp_path / "plan.json", tmp_path / "plan.svg"
    code, _, err = run(capsys, EXAMPLES / "corridor.yaml", "--start", 1.5, 1.5, 3.1, "--goal", 14.5, 1.5,
                       0.0, "--roadmap-size", 600, "-o", output, "--plot", figure, "--plot-roadmap")
    assert code == 0, err
    assert figure.read_text().lstrip().startswith("<?xml")
    document = json.loads(output.read_text())
    jsonschema.validate(document, plan_schema())
    assert document["parameters"]["roadmap_size"] == 600


@pytest.mark.parametrize(
    ("arguments", "code", "message"),
    [
        (["--query", "nope"], 2, "no query named"),
        (["--query", "across", "--start", "1", "1", "0"], 2, "not both"),
        (["--start", "1", "1", "0"], 2, "--goal"),
        (["--query", "across", "--roadmap-size", "0"], 2, "--roadmap-size"),
        (["--start", "4", "6", "0", "--goal", "11", "4", "0"], 2, "bad start pose"),
        (["--start", "1.5", "4", "0", "--goal", "40", "4", "0"], 2, "bad goal pose"),
        (["--start", "1.5", "4", "3.1", "--goal", "11", "4", "0", "--strict-headings"], 3, "invalid"),
    ],
)
def test_errors_are_one_line_with_their_exit_code(tmp_path, capsys, arguments, code, message):
    output = tmp_path / "plan.json"
    got, _, err = run(capsys, EXAMPLES / "office.yaml", *arguments, "-o", output)
    assert got == code
    assert err.count("\n") == 1 and message in err
    assert not output.exists()


def test_bad_files_are_input_errors(tmp_path, capsys):
    code, _, err = run(capsys, tmp_path / "missing.yaml", "--query", "x", "-o", tmp_path / "plan.json")
    assert code == 2 and err.count("\n") == 1
    code, _, err = run(capsys, EXAMPLES / "office.yaml", "--query", "across", "-o", tmp_path / "plan.txt")
    assert code == 2 and ".json" in err
    code, _, err = run(capsys, EXAMPLES / "office.yaml", "--query", "across", "-o",
                       tmp_path / "nowhere" / "plan.json")
    assert code == 2 and "does not exist" in err
    code, _, err = run(capsys, EXAMPLES / "office.yaml", "--query", "across", "-o", tmp_path / "p.json",
                       "--plot", tmp_path / "p.gif")
    assert code == 2 and not (tmp_path / "p.json").exists()


def test_the_schema_rejects_what_it_must(tmp_path, capsys):
    output = tmp_path / "plan.json"
    assert run(capsys, EXAMPLES / "garcia2013.yaml", "--query", "paper", "-o", output)[0] == 0
    document = json.loads(output.read_text())
    schema = plan_schema()
    for mutate in (
        lambda d: d["footsteps"][0].update(side=0),
        lambda d: d["footsteps"][0].update(yaw=4.0),
        lambda d: d.update(frame="odom"),
        lambda d: d["segments"][0].update(word="S(O)S"),
        lambda d: d.pop("stats"),
    ):
        broken = json.loads(json.dumps(document))
        mutate(broken)
        with pytest.raises(jsonschema.ValidationError):
            jsonschema.validate(broken, schema)


def test_help_lists_examples(capsys):
    assert main(["plan", "--help"]) == 0
    assert "examples:" in capsys.readouterr().out


def test_another_process_writes_the_same_plan(tmp_path, capsys):
    import subprocess
    import sys

    here, there = tmp_path / "here.json", tmp_path / "there.json"
    arguments = [str(EXAMPLES / "office.yaml"), "--query", "across", "--seed", "11",
                 "--roadmap-size", "700"]
    assert run(capsys, *arguments, "-o", here)[0] == 0
    completed = subprocess.run(
        [sys.executable, "-c", "import sys; from visiwalk.cli.main import main; sys.exit(main(sys.argv[1:]))",
         "plan", *arguments, "-o", str(there)],
        capture_output=True, text=True, timeout=120, check=False,
    )
    assert completed.returncode == 0, completed.stderr
    assert "leaked" not in completed.stderr
    documents = [json.loads(path.read_text()) for path in (here, there)]
    for document in documents:
        document["stats"] = {key: value for key, value in document["stats"].items() if "time" not in key}
    assert documents[0] == documents[1]


@pytest.mark.parametrize("yaw", NEAR_PI)
def test_plan_to_a_goal_yaw_of_pi_writes_a_schema_valid_plan(yaw, tmp_path, capsys):
    output = tmp_path / "plan.json"
    code, _, err = run_cli(capsys, "plan", GARCIA, "--start", 0.5, 2.5, -1.7, "--goal", -3, 0,
                       repr(yaw), "-o", output)
    assert code == 0, err
    document = json.loads(output.read_text())
    jsonschema.validate(document, plan_schema())
    assert same_direction(document["goal"]["yaw"], yaw, 1e-8)
    assert same_direction(document["path"]["rows"][-1][2], yaw, 1e-6)
