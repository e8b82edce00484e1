"""Section V end to end: ``visiwalk paper`` outputs, every run recomputed by an independent script."""

from __future__ import annotations

import dataclasses
import importlib.util
import json
import math
import subprocess
import sys
from pathlib import Path

import jsonschema
import pytest
from conftest import ROOT

from visiwalk.cli.main import main
from visiwalk.experiments import (
    CLAIM_METRICS,
    LATERAL,
    NOISELESS,
    NONHOLONOMIC,
    TABLE_METRICS,
    paper_settings,
)
from visiwalk.pipeline import WalkSettings
from visiwalk.results import walk_schema


def recompute_script():
    spec = importlib.util.spec_from_file_location("recompute", ROOT / "benchmarks" / "recompute_section_v.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


# ---------------------------------------------------------------- fast checks of the pieces (no walk)


def test_the_three_experiments_of_a_setting():
    from visiwalk.experiments import PAPER_DRIFT_XY, experiments

    setting = paper_settings()
    assert setting.noise == ("tick", "drift") and setting.noise_xy == 0.2
    assert setting.noise_yaw == pytest.approx(math.radians(10.0))
    assert setting.drift_xy == PAPER_DRIFT_XY == 0.01
    assert setting.recovery is False and paper_settings(recovery=True).recovery is True
    first, second, third = experiments(setting)
    assert (first.key, second.key, third.key) == (NOISELESS, NONHOLONOMIC, LATERAL)
    assert (first.noisy, second.noisy, third.noisy) == (False, True, True)
    assert first.settings.noise == () and not first.settings.noisy and first.settings.lateral is False
    assert second.settings.lateral is False and third.settings.lateral is True
    assert second.settings.noise == third.settings.noise == ("tick", "drift")
    assert second.title == "(2) noise tick 0.2 m / 10° + drift 0.01 m, non-holonomic"
    assert third.title == "(3) noise tick 0.2 m / 10° + drift 0.01 m, lateral band 0.8 m"


def test_the_jobs_run_every_seed_of_the_noisy_experiments_and_one_noiseless_walk():
    from visiwalk.experiments import _jobs

    jobs = [(experiment.key, seed) for experiment, seed in _jobs(3, None)]
    assert jobs == [(NOISELESS, 0), (NONHOLONOMIC, 0), (NONHOLONOMIC, 1), (NONHOLONOMIC, 2),
                    (LATERAL, 0), (LATERAL, 1), (LATERAL, 2)]


def test_the_representative_seed_has_the_median_difference():
    from visiwalk.experiments import figure_runs, representative_seed

    # (2) - (3) per seed: 5, 1, 1, 0, 6 -> median 1, first reached at seed 11 (the sums would pick seed 10)
    runs = {NONHOLONOMIC: [{"seed": 10 + i, "stride_rotations": v} for i, v in enumerate([5, 3, 8, 2, 6])],
            LATERAL: [{"seed": 10 + i, "stride_rotations": v} for i, v in enumerate([0, 2, 7, 2, 0])]}
    assert representative_seed(runs) == 11
    assert figure_runs(runs) == [(NOISELESS, 0), (NONHOLONOMIC, 11), (LATERAL, 11)]


def test_the_metric_caps_of_a_walk():
    from types import SimpleNamespace

    from visiwalk.experiments import metric_caps

    parameters = SimpleNamespace(trunk_yaw_rate_max=0.5, feet_opening_max=0.1, feet_crossing_max=0.08,
                                 step_period=0.8)
    caps = metric_caps(SimpleNamespace(result=SimpleNamespace(parameters=parameters)))
    assert caps == {"trunk_yaw_rate_max": 0.5, "swing_rate_cap": pytest.approx(0.18 / 0.8)}


def synthetic_runs():
    """Six seeds: (3) removes every in-place rotation and large swing; (2)'s peak foot rate is at its cap."""
    before, after = [], []
    for index in range(6):
        common = {m.key: 1.0 for m in CLAIM_METRICS}
        before.append(dict(common, stride_rotations=3 + index, swings_large=10 + index,
                           peak_foot_yaw_rate_rad_s=0.225, yaw_rate_p95_rad_s=0.2 + 0.01 * index))
        after.append(dict(common, stride_rotations=0, swings_large=1,
                          peak_foot_yaw_rate_rad_s=0.1 + 0.01 * index,
                          yaw_rate_p95_rad_s=0.1 + 0.01 * index))
    after[2]["in_place_rotations_en_route"] = None  # undefined in one run: not compared
    return {NONHOLONOMIC: before, LATERAL: after}


def test_the_claim_compares_two_to_three_and_flags_a_cap_reached_on_one_side():
    from visiwalk.experiments import compare

    claim = compare(synthetic_runs(), {"trunk_yaw_rate_max": 0.5, "swing_rate_cap": 0.225})
    rotations = claim["comparisons"]["stride_rotations"]
    assert (rotations["wins"], rotations["losses"], rotations["ties"]) == (6, 0, 0)
    assert rotations["mean_before"] == 5.5 and rotations["mean_after"] == 0.0
    assert rotations["p_value"] == pytest.approx(2 / 64)  # exact: both all-one-sign assignments of 6 ranks
    assert claim["primary"] == ["stride_rotations", "swings_large"]
    assert claim["saturated"] == ["peak_foot_yaw_rate_rad_s"]
    assert "in_place_rotations_en_route" not in claim["comparisons"]
    assert claim["verdict"] == "holds"


def test_table_cells_and_labels():
    from visiwalk.experiments import _cell, _label

    summary = {"mean": 2.0, "std": 0.5}
    assert _cell(summary, "", False) == "2" and _cell(summary, "", True) == "2.00 ± 0.50"
    assert _cell(summary, "s", False) == "2.000" and _cell(summary, "s", True) == "2.000 ± 0.500"
    assert _cell({"mean": None, "std": None}, "s", True) == "n/a"
    assert _label("walking time", "s") == "walking time (s)"
    assert _label("landmark in FOV", "fraction") == "landmark in FOV" and _label("steps", "") == "steps"


def test_the_whole_body_rows_only_for_checked_walks():
    from types import SimpleNamespace

    from visiwalk.experiments import WHOLEBODY_METRICS, table_metrics, wholebody_metrics

    assert table_metrics(WalkSettings()) == TABLE_METRICS
    assert table_metrics(WalkSettings(wholebody=True)) == TABLE_METRICS + WHOLEBODY_METRICS
    assert wholebody_metrics(SimpleNamespace(wholebody=None)) == {}
    report = SimpleNamespace(infeasible_samples=2, camera=SimpleNamespace(in_view_fraction=0.75))
    assert wholebody_metrics(SimpleNamespace(wholebody=report)) == {"wholebody_infeasible_samples": 2,
                                                                    "camera_in_fov_fraction": 0.75}


def test_a_kept_walk_is_handed_out_once():
    from visiwalk import experiments as module

    marker = object()
    module._KEPT["h15-test"] = marker
    assert module.take_walk("h15-test") is marker
    assert module.take_walk("h15-test") is None and "h15-test" not in module._KEPT


@pytest.fixture(scope="module")
def paper_folder(tmp_path_factory):
    """``visiwalk paper`` on the Dask engine (2 workers), as a command: its outputs are checked below."""
    folder = tmp_path_factory.mktemp("paper")
    result = subprocess.run([str(Path(sys.executable).with_name("visiwalk")), "paper", "-o", str(folder),
                             "--seeds", "3", "--quiet", "--workers", "2"],
                            capture_output=True, text=True, timeout=900)
    assert result.returncode == 0, result.stderr
    # --quiet: no INFO line of Dask (scheduler, nannies, workers) either
    assert "distributed" not in result.stderr and "INFO" not in result.stderr, result.stderr
    return folder


def test_paper_writes_tables_runs_and_figures(paper_folder):
    metrics = json.loads((paper_folder / "metrics.json").read_text())
    assert set(metrics["experiments"]) == {"1-noiseless", NONHOLONOMIC, LATERAL}
    names = sorted(path.name for path in (paper_folder / "runs").iterdir())
    assert names == ["1-noiseless-0.json"] + [f"{key}-{seed}.json" for key in (NONHOLONOMIC, LATERAL)
                                              for seed in range(3)]
    for name in ("fig1-noiseless.png", "fig4-nonholonomic.png", "fig5-velocities.png", "fig6-lateral.png"):
        assert (paper_folder / name).read_bytes()[:4] == b"\x89PNG"
    for experiment in metrics["experiments"].values():
        for metric in [m.key for m in CLAIM_METRICS] + [k for k, _, _ in TABLE_METRICS]:
            assert set(experiment["summary"][metric]) == {"mean", "std", "min", "max", "count"}
    claim = metrics["claim"]
    assert claim["verdict"] in ("holds", "partly holds", "does not hold")
    assert "Wilcoxon p = " in claim["sentence"] and claim["primary"]
    for comparison in claim["comparisons"].values():
        assert 0.0 <= comparison["p_value"] <= 1.0
        assert comparison["wins"] + comparison["losses"] + comparison["ties"] == 3
    # the peak foot yaw rate sits at its cap (0.225 rad/s) in every run: flagged, never judged
    assert "peak_foot_yaw_rate_rad_s" in claim["saturated"]
    assert "peak_foot_yaw_rate_rad_s" not in claim["primary"]
    table = (paper_folder / "metrics.md").read_text()
    assert claim["sentence"] in table and "saturated" in table


def test_every_run_is_a_valid_walk_recording_every_setting(paper_folder):
    schema = walk_schema()
    fields = {f.name for f in dataclasses.fields(WalkSettings)}
    default = paper_settings()
    for path in sorted((paper_folder / "runs").iterdir()):
        document = json.loads(path.read_text())
        jsonschema.validate(document, schema)
        settings = document["settings"]
        assert fields <= set(settings)
        noisy = not path.name.startswith("1-")
        assert settings["lateral"] == path.name.startswith("3-")
        assert settings["lateral_band_width"] == pytest.approx(0.8)
        if noisy:
            assert settings["noise"] == ["tick", "drift"] and settings["drift_xy"] == default.drift_xy
            assert settings["noise_yaw"] == pytest.approx(math.radians(10.0))
            kinds = [c["kind"] for c in document["noise"]["model"]["components"]]
            assert kinds == ["tick", "drift"] and document["noise"]["model"]["seed"] == settings["seed"]
        else:
            assert document["noise"]["model"] is None
        assert len(document["heading_reference"]) == len(document["com"]) - 1
        assert len(document["locus_distance"]) == len(document["com"])


def test_recomputed_metrics_equal_the_table(paper_folder):
    assert recompute_script().compare(paper_folder) == []


def test_the_recomputation_can_fail(paper_folder, tmp_path):
    import shutil

    copy = tmp_path / "copy"
    shutil.copytree(paper_folder, copy)
    path = copy / "runs" / f"{NONHOLONOMIC}-1.json"
    document = json.loads(path.read_text())
    document["trunk_yaw"] = [[t, 0.0] for t, _ in document["trunk_yaw"]]  # a walk that never turns
    path.write_text(json.dumps(document))
    problems = recompute_script().compare(copy)
    assert problems and all(f"{NONHOLONOMIC} seed 1 " in problem for problem in problems)


def test_paper_settings_on_the_command_line_are_recorded(tmp_path):
    assert main(["paper", "-o", str(tmp_path), "--seeds", "1", "--quiet", "--noise", "tick",
                 "--lateral-width", "0.5", "--feet-crossing-max", "6", "--approach-radius", "0.4",
                 "--fov", "40", "--speed", "0.18", "--trunk-yaw-rate-max", "0.6"]) == 0
    document = json.loads((tmp_path / "runs" / f"{LATERAL}-0.json").read_text())
    settings = document["settings"]
    assert settings["noise"] == ["tick"] and settings["lateral_band_width"] == 0.5
    assert settings["walking"] == {"feet_crossing_max": pytest.approx(math.radians(6)),
                                   "trunk_yaw_rate_max": 0.6}
    assert document["parameters"]["feet_crossing_max"] == pytest.approx(math.radians(6))
    assert settings["approach_radius"] == 0.4 and settings["speed"] == 0.18
    assert settings["fov_half_angle"] == pytest.approx(math.radians(40))
    # a foot turns at most opening (0.4 rad/s x 0.8 s) + crossing between two placements
    assert document["claim_settings"]["swing_cap_rad"] == pytest.approx(0.32 + math.radians(6))


@pytest.mark.parametrize("arguments, message", [
    (["--noise", "wobble"], "unknown noise kind"),
    (["--noise-xy", "-1"], "--noise-xy"),
    (["--walking", "no_such=1"], "unknown generator parameter"),
    (["--fov", "200"], "--fov"),
])
def test_bad_settings_are_one_line_errors(arguments, message, tmp_path, capsys):
    assert main(["paper", "-o", str(tmp_path / "out"), "--seeds", "1", "--quiet", *arguments]) == 2
    assert message in capsys.readouterr().err


def test_the_campaign_engine_gives_the_same_runs_and_documents():
    from visiwalk.experiments import run_paper

    def comparable(run):
        return {key: value for key, value in run.items() if not key.startswith("iteration_")}

    local = run_paper(seeds=1)
    engine = run_paper(seeds=1, workers=2)
    assert {key: [comparable(run) for run in runs] for key, runs in engine.runs.items()} == \
           {key: [comparable(run) for run in runs] for key, runs in local.runs.items()}
    assert engine.claim["verdict"] == local.claim["verdict"]
    documents = {(key, seed): document for key, seed, document in engine.documents()}
    for key, seed, document in local.documents():
        assert documents[(key, seed)]["footsteps"] == document["footsteps"]
        assert documents[(key, seed)]["com"] == document["com"]
    # the figures' walks came back from the workers (none recomputed here), equal to their documents
    assert {key: [seed for seed, _ in pairs] for key, pairs in engine.walks.items()} == \
           {NOISELESS: [0], NONHOLONOMIC: [0], LATERAL: [0]}
    assert engine.walk(LATERAL, 0).to_json()["com"] == documents[(LATERAL, 0)]["com"]
    assert engine.walk(NOISELESS, 0).to_json()["footsteps"] == documents[(NOISELESS, 0)]["footsteps"]


def test_figures_drawn_on_the_workers_are_the_figures_drawn_here():
    """`visiwalk paper` on the engine: the workers keep the walks and draw the figures; same bytes as here.

    Also: one walk a worker no longer keeps is walked again there (the same figure).
    """
    from visiwalk import experiments
    from visiwalk.campaign_engine import open_cluster
    from visiwalk.cli.paper_command import _submit_figures, figure_specs, render_figure
    from visiwalk.experiments import run_paper

    local = run_paper(seeds=2)
    expected = {name: render_figure(local.map, name, spec, [local.walk(*walk) for walk in walks])
                for name, spec, walks in figure_specs(local)}
    with open_cluster(None, 2, 5) as cluster:
        engine = run_paper(seeds=2, cluster=cluster, keep_walks=True)
        assert engine.walks == {} and sorted(engine.places) == sorted(
            (key, seed) for key, runs in local.runs.items() for seed in range(len(runs)))
        assert figure_specs(engine) == figure_specs(local)
        noiseless_worker, noiseless_task = engine.places[(NOISELESS, 0)]
        cluster.call(noiseless_worker, experiments.forget_walks, [noiseless_task.key])
        drawn = {name: future.result() for name, future in _submit_figures(cluster, engine)}
    assert drawn.keys() == expected.keys()
    for name, data in drawn.items():
        assert data[:4] == b"\x89PNG" and data == expected[name], name
