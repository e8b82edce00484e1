"""Campaign engine (visiwalk.campaign.run_tasks) with cheap task functions: resume, kill, spec errors."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import cloudpickle
import pyarrow.parquet as pq
import pytest

from visiwalk.campaign import Task, expand, finished_rows, load_campaign, run_tasks, write_table
from visiwalk.errors import InputError

cloudpickle.register_pickle_by_value(sys.modules[__name__])  # workers cannot import tests/


def make_tasks(count: int) -> list[Task]:
    return [Task(index, "m", "m.yaml", "q", index, {"model": []},
                 {"lateral": index % 2 == 0}, ("lateral",), f"task{index:03d}") for index in range(count)]


def square(task: Task) -> dict:
    marker = os.environ.get("CAMPAIGN_TEST_MARKERS")
    if marker:
        Path(marker, task.key).write_text("computed")
    return {**task.describe(), "status": "ok", "value": task.seed**2, "timing_wall_s": 0.0,
            "_walk": {"seed": task.seed}}


def test_run_tasks_runs_every_task_once_and_resumes(tmp_path, monkeypatch):
    markers = tmp_path / "markers"
    markers.mkdir()
    monkeypatch.setenv("CAMPAIGN_TEST_MARKERS", str(markers))
    tasks = make_tasks(5)
    seen = []
    report = run_tasks(tasks[:3], tmp_path / "out", function=square, workers=2, walks=True,
                       on_result=lambda row, done, total: seen.append((row["task"], done, total)))
    assert (report.computed, report.skipped, report.workers) == (3, 0, 2)
    assert [row["value"] for row in report.rows] == [0, 1, 4]
    assert sorted(done for _, done, _ in seen) == [1, 2, 3] and {total for *_, total in seen} == {3}
    assert json.loads((tmp_path / "out" / "walks" / "task001.json").read_text()) == {"seed": 1}
    assert "_walk" not in json.loads((tmp_path / "out" / "rows" / "task001.json").read_text())
    for path in markers.iterdir():
        path.unlink()
    report = run_tasks(tasks, tmp_path / "out", function=square, workers=1)
    assert (report.computed, report.skipped) == (2, 3)
    assert sorted(path.name for path in markers.iterdir()) == ["task003", "task004"]
    assert [row["value"] for row in report.rows] == [0, 1, 4, 9, 16]
    report = run_tasks(tasks, tmp_path / "out", function=square)
    assert (report.computed, report.skipped, report.workers) == (0, 5, 0)


def test_an_unreadable_row_is_run_again(tmp_path):
    tasks = make_tasks(2)
    run_tasks(tasks, tmp_path, function=square, workers=1)
    (tmp_path / "rows" / "task001.json").write_text('{"task": "task0')  # a torn file
    assert set(finished_rows(tmp_path, tasks)) == {"task000"}
    assert run_tasks(tasks, tmp_path, function=square, workers=1).computed == 1


def fails_on_two(task: Task) -> dict:
    if task.seed == 2:
        raise RuntimeError("bug in task 2")
    return square(task)


def test_a_failing_task_keeps_the_others(tmp_path):
    with pytest.raises(RuntimeError, match="bug in task 2"):
        run_tasks(make_tasks(4), tmp_path, function=fails_on_two, workers=1)
    assert set(finished_rows(tmp_path, make_tasks(4))) == {"task000", "task001", "task003"}


def test_table_has_one_row_per_run_and_every_column(tmp_path):
    rows = [{"task": "a", "value": 1.5, "status": "ok"}, {"task": "b", "status": "no_path", "error": "x"}]
    write_table(rows, tmp_path / "runs.parquet")
    table = pq.read_table(tmp_path / "runs.parquet").to_pylist()
    assert table == [{"task": "a", "value": 1.5, "status": "ok", "error": None},
                     {"task": "b", "value": None, "status": "no_path", "error": "x"}]
    assert [path.name for path in tmp_path.iterdir()] == ["runs.parquet"]


KILLED_SCRIPT = textwrap.dedent("""
    import sys, time
    import cloudpickle
    sys.path.insert(0, {tests!r})
    import test_campaign_engine as engine
    from visiwalk.campaign import run_tasks

    def slow(task):
        time.sleep(0.4)
        return engine.square(task)

    cloudpickle.register_pickle_by_value(sys.modules[__name__])
    if __name__ == "__main__":  # the cluster's worker processes re-import this file
        run_tasks(engine.make_tasks(12), {out!r}, function=slow, workers=1)
""")


def test_a_killed_campaign_resumes_without_recomputing_finished_tasks(tmp_path, monkeypatch):
    out = tmp_path / "out"
    script = tmp_path / "run.py"
    script.write_text(KILLED_SCRIPT.format(tests=str(Path(__file__).parent), out=str(out)))
    process = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE,
                               start_new_session=True, env={**os.environ, "CAMPAIGN_TEST_MARKERS": ""})
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline:
            if len(list((out / "rows").glob("*.json"))) >= 3 if (out / "rows").is_dir() else False:
                break
            time.sleep(0.05)
        else:
            pytest.fail("the campaign never finished 3 tasks")
    finally:
        os.killpg(process.pid, signal.SIGKILL)  # the command and its cluster, mid-run
        process.wait(timeout=30)
    finished = finished_rows(out, make_tasks(12))
    assert 3 <= len(finished) < 12
    before = {key: (out / "rows" / f"{key}.json").read_bytes() for key in finished}
    markers = tmp_path / "markers"
    markers.mkdir()
    monkeypatch.setenv("CAMPAIGN_TEST_MARKERS", str(markers))
    report = run_tasks(make_tasks(12), out, function=square, workers=1)
    assert report.skipped == len(finished) and report.computed == 12 - len(finished)
    assert {path.name for path in markers.iterdir()} == {task.key for task in make_tasks(12)} - set(finished)
    assert all((out / "rows" / f"{key}.json").read_bytes() == data for key, data in before.items())
    assert [row["value"] for row in report.rows] == [index**2 for index in range(12)]
    assert not list((out / "rows").glob(".*"))  # no temporary file was left as a row


def test_expand_every_combination_in_order():
    document = {"maps": ["garcia2013"], "queries": ["paper"], "seeds": [3, 4],
                "noise": [{"model": "none"}, {"model": "tick", "xy": 0.2, "yaw_deg": 10}],
                "settings": {"lateral": [False, True], "speed": [0.2, 0.3]}, "fixed": {"lateral_width": 0.5}}
    campaign = expand(document)
    assert len(campaign.tasks) == 2 * 2 * 2 * 2
    first, last = campaign.tasks[0], campaign.tasks[-1]
    assert (first.seed, first.settings, first.noise["model"]) == (
        3, {"lateral_width": 0.5, "lateral": False, "speed": 0.2}, [])
    assert (last.seed, last.settings["lateral"], last.settings["speed"]) == (4, True, 0.3)
    assert last.noise["xy"] == 0.2
    settings = last.walk_settings()
    assert (settings.seed, settings.noise, settings.noise_xy) == (4, ("tick",), 0.2)
    assert settings.lateral_width == 0.5
    assert settings.noise_yaw == pytest.approx(0.17453292519943295)
    assert campaign.tasks[1].seed == 4 and campaign.tasks[1].settings == first.settings  # seed fastest
    assert len({task.key for task in campaign.tasks}) == 16
    assert set(campaign.sweeps) == {"lateral", "speed", "noise"}
    assert expand(document).tasks == campaign.tasks  # keys are stable
    changed = expand({**document, "fixed": {"lateral_width": 0.6}})
    assert not {task.key for task in changed.tasks} & {task.key for task in campaign.tasks}


@pytest.mark.parametrize(("text", "message"), [
    ("maps: []", "campaign field maps"),
    ("maps: [garcia2013]\nseeds: 0", "campaign field seeds"),
    ("maps: [garcia2013]\nsettings: {colour: [1]}", "campaign field settings"),
    ("maps: [garcia2013]\nnoise: [{model: wind}]", "campaign field noise/0/model"),
    ("maps: [garcia2013]\nfixed: {walking.colour: 1}", "unknown generator parameter 'colour'"),
    ("maps: [garcia2013]\nnoise: [{xy: 0.1}, {model: tick, xy: 0.1}]", "two noise levels are the same"),
    ("maps: [nowhere]", "no such file and no shipped example"),
    ("maps: [garcia2013]\nqueries: [elsewhere]", "has no query 'elsewhere'"),
    ("maps: [garcia2013]\nsettings: {speed: [2.0]}", "campaign field settings/speed/0"),
    ("maps: [garcia2013]\nsettings: {lateral: [true]}\nfixed: {lateral: false}", "both fixed and swept"),
    ("maps: [garcia2013\n", "not a YAML/JSON campaign file"),
])
def test_bad_campaign_files_are_input_errors(tmp_path, text, message):
    path = tmp_path / "spec.yaml"
    path.write_text(text)
    with pytest.raises(InputError, match=message):
        load_campaign(path)


def test_maps_are_found_relative_to_the_campaign_file(tmp_path):
    shipped = Path(__file__).resolve().parents[1] / "maps" / "examples" / "garcia2013.yaml"
    (tmp_path / "scene.yaml").write_bytes(shipped.read_bytes())
    (tmp_path / "spec.yaml").write_text("maps: [scene.yaml]\nseeds: 2\n")
    campaign = load_campaign(tmp_path / "spec.yaml")
    assert [task.query for task in campaign.tasks] == ["paper", "paper"]
    assert campaign.tasks[0].map_path == str(tmp_path / "scene.yaml")
    # Same content as the shipped example: same task keys.
    assert [task.key for task in campaign.tasks] == [
        task.key for task in expand({"maps": ["garcia2013"], "seeds": 2}).tasks]


def test_run_tasks_on_an_existing_scheduler(tmp_path):
    from dask.distributed import LocalCluster

    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=":0") as cluster:
        report = run_tasks(make_tasks(3), tmp_path, function=square, scheduler=cluster.scheduler_address)
        assert (report.computed, report.workers) == (3, 1)
        assert cluster.scheduler_address.startswith("tcp://")
    assert [row["value"] for row in report.rows] == [0, 1, 4]
