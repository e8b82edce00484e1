"""visiwalk campaign end to end: real walks on a 2-worker cluster equal the same walks run serially."""

from __future__ import annotations

import json

import jsonschema
import pyarrow.parquet as pq
import pytest

from visiwalk.campaign import load_campaign, result_columns, walk_task
from visiwalk.cli.main import main
from visiwalk.results import walk_schema

SPEC = """
name: smoke
maps: [garcia2013]
queries: [paper]
noise:
  - {model: tick, xy: 0.2, yaw_deg: 10}
seeds: [0, 1]
settings:
  lateral: [false, true]
walks: true
"""


@pytest.fixture(scope="module")
def campaign_run(tmp_path_factory):
    folder = tmp_path_factory.mktemp("campaign")
    spec = folder / "spec.yaml"
    spec.write_text(SPEC)
    assert main(["campaign", str(spec), "-o", str(folder / "out"), "--workers", "2", "--quiet"]) == 0
    return spec, folder / "out"


def test_campaign_rows_equal_serial_runs(campaign_run):
    spec, out = campaign_run
    campaign = load_campaign(spec)
    table = pq.read_table(out / "runs.parquet").to_pylist()
    assert [row["task"] for row in table] == [task.key for task in campaign.tasks]
    for task, row in zip(campaign.tasks, table, strict=True):
        serial = walk_task(task)
        serial.pop("_walk")
        assert row["status"] == "ok" and row["steps"] > 10
        expected = result_columns(serial)
        assert {name: row.get(name) for name in expected} == expected
    assert {row["setting_lateral"] for row in table} == {False, True}
    assert {row["noise"] for row in table} == {"tick xy=0.2 yaw_deg=10"}


def test_campaign_writes_walks_and_a_paired_summary(campaign_run):
    spec, out = campaign_run
    campaign = load_campaign(spec)
    schema = walk_schema()
    for task in campaign.tasks:
        document = json.loads((out / "walks" / f"{task.key}.json").read_text())
        jsonschema.validate(document, schema)
    summary = json.loads((out / "summary.json").read_text())
    lateral = summary["dimensions"]["lateral"]
    assert lateral["values"] == ["false", "true"]
    paired = lateral["paired"]["true vs false"]["in_place_rotations"]
    assert paired["n"] == 2 and paired["wins"] + paired["losses"] + paired["ties"] == 2
    assert "Paired, true vs false" in (out / "summary.md").read_text()


def test_a_rerun_skips_every_finished_run(campaign_run, capsys):
    spec, out = campaign_run
    before = pq.read_table(out / "runs.parquet").to_pylist()
    capsys.readouterr()
    assert main(["campaign", str(spec), "-o", str(out), "--workers", "1"]) == 0
    printed = capsys.readouterr().out
    assert "0 run now" in printed and "4 already finished" in printed
    assert pq.read_table(out / "runs.parquet").to_pylist() == before


def test_bad_options_are_input_errors(tmp_path, capsys):
    spec = tmp_path / "spec.yaml"
    spec.write_text(SPEC)
    assert main(["campaign", str(spec), "-o", str(tmp_path / "out"), "--workers", "0"]) == 2
    assert "--workers must be >= 1" in capsys.readouterr().err
    assert main(["campaign", str(tmp_path / "missing.yaml"), "-o", str(tmp_path / "out")]) == 2
    assert "cannot read campaign file" in capsys.readouterr().err
