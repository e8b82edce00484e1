"""The three experiments of Garcia et al. 2013, Section V, and the check of the paper's claim.

All three start at (0.5, 2.5), keep the landmark at (0, 0) in view and end at
(-3, 0) on the shipped scene ``maps/examples/garcia2013.yaml``:

1. no noise, purely non-holonomic field (paper Fig. 1);
2. noise, non-holonomic (Fig. 4, 5);
3. the same noise (same seeds), with lateral motion near the locus of
   in-place rotations (Sec. IV, Fig. 6).

The noise of 2 and 3 is a :class:`~visiwalk.pipeline.WalkSettings` (the
*setting*): :func:`paper_settings` is the default of ``visiwalk paper``, the
reading of the paper's text (Sec. V) that this package takes: the robot
slides (the true CoM is pushed at every control tick, ``drift`` 1 cm) and its
localisation is noisy (``tick`` noise σ = 0.2 m and 10° on the estimate),
with a lateral band 4 σ = 0.8 m wide. Every other setting can be given.

The claim: lateral motion (3) removes the in-place rotations and the high
foot rotation speeds that noise causes in (2). It is judged from the paired
comparison (:mod:`visiwalk.statistics`) of the primary metrics of
:data:`CLAIM_METRICS` over the same seeds; metrics pinned at a limit of the
generator in more than half of the runs are flagged and left out of the
verdict. :func:`run_one` is the one walk of one experiment and seed: a plain
function that a campaign engine can map over seeds.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING

from visiwalk.errors import InputError
from visiwalk.maps.io import as_map
from visiwalk.maps.model import Map
from visiwalk.statistics import PairedComparison, judge, paired_comparison, saturated, summarise
from visiwalk.walk_settings import WalkSettings

if TYPE_CHECKING:  # the pipeline (OMPL, CasADi) is imported by what walks, not by what reads rows
    from visiwalk.pipeline import Walk

#: Measurement (localisation) noise of experiments 2 and 3 (paper Sec. V: σ = 0.2 m and 10°).
PAPER_NOISE_XY = 0.2
PAPER_NOISE_YAW = math.radians(10.0)

#: Push of the true CoM per control tick (0.1 s), standard deviation, m: the "sliding".
PAPER_DRIFT_XY = 0.01

#: The keys of the three experiments.
NOISELESS, NONHOLONOMIC, LATERAL = "1-noiseless", "2-noise-nonholonomic", "3-noise-lateral"


@dataclass(frozen=True)
class ClaimMetric:
    """A metric of the claim table.

    Attributes:
        key: Name in the walk metrics.
        label: Display name.
        unit: Unit ("" for counts).
        primary: Whether the verdict rests on it.
        cap: Name of the limit it may sit at (``"trunk_yaw_rate_max"``,
            ``"swing_rate_cap"``) or None; a metric at its cap in more than half
            of the runs is flagged as saturated and never judged.
    """

    key: str
    label: str
    unit: str = ""
    primary: bool = False
    cap: str | None = None


#: The claim's metrics (lower is better for all): in-place rotations, then foot and trunk rotation speeds.
CLAIM_METRICS = (
    ClaimMetric("stride_rotations", "in-place rotations (stride window)", primary=True),
    ClaimMetric("stride_rotation_yaw_rad", "yaw turned in place", "rad"),
    ClaimMetric("swings_large", "swings turning the foot > 0.1 rad", primary=True),
    ClaimMetric("fraction_swings_large", "share of the swings turning the foot > 0.1 rad", "fraction"),
    ClaimMetric("time_yaw_rate_high_s", "time with trunk yaw rate > 0.3 rad/s", "s"),
    ClaimMetric("yaw_rate_p95_rad_s", "trunk yaw rate p95", "rad/s", cap="trunk_yaw_rate_max"),
    ClaimMetric("yaw_rate_p99_rad_s", "trunk yaw rate p99", "rad/s", cap="trunk_yaw_rate_max"),
    ClaimMetric("fraction_at_yaw_rate_limit", "time at the trunk yaw rate limit", "fraction"),
    ClaimMetric("yaw_travel_near_locus_rad", "trunk yaw travel near the locus", "rad"),
    ClaimMetric("yaw_travel_away_rad", "trunk yaw travel away from the locus", "rad"),
    ClaimMetric("turn_backs", "turn-backs (≥ 0.15 rad)"),
    ClaimMetric("reference_jumps", "heading-reference jumps > 60°"),
    ClaimMetric("mean_heading_error_rad", "mean heading error", "rad"),
    ClaimMetric("time_heading_error_high_s", "time with heading error > 30°", "s"),
    ClaimMetric("increment_reversals", "foot yaw increment reversals"),
    ClaimMetric("fraction_swings_at_cap", "swings at the feet-yaw cap", "fraction"),
    ClaimMetric("peak_foot_yaw_rate_rad_s", "peak foot yaw rate", "rad/s", cap="swing_rate_cap"),
    ClaimMetric("in_place_rotations_en_route", "in-place rotations (instantaneous, 0.1 definition)"),
)

#: Descriptive metrics of the walks, with display names and units.
TABLE_METRICS = (
    ("steps", "steps", ""),
    ("walking_time_s", "walking time", "s"),
    ("path_length_m", "CoM path length", "m"),
    ("final_position_error_m", "final position error", "m"),
    ("final_yaw_error_rad", "final yaw error", "rad"),
    ("landmark_in_fov_fraction", "landmark in FOV", "fraction"),
    ("softened_solves", "softened QP solves", ""),
)

#: Rows added to the table when the walks are checked on a whole-body model (``--wholebody``).
WHOLEBODY_METRICS = (
    ("wholebody_infeasible_samples", "whole-body infeasible samples", ""),
    ("camera_in_fov_fraction", "landmark in the camera FOV (3-D)", "fraction"),
)


def table_metrics(setting: WalkSettings) -> tuple:
    """The table's metrics for a setting: :data:`TABLE_METRICS`, and :data:`WHOLEBODY_METRICS` if checked."""
    return TABLE_METRICS + (WHOLEBODY_METRICS if setting.wholebody else ())


def wholebody_metrics(walked: Walk) -> dict:
    """A walk's whole-body numbers for the table (empty when the walk was not checked)."""
    report = walked.wholebody
    if report is None:
        return {}
    return {"wholebody_infeasible_samples": report.infeasible_samples,
            "camera_in_fov_fraction": None if report.camera is None else report.camera.in_view_fraction}


#: Sentence of the claim (paper Sec. V, Fig. 4-6).
CLAIM = ("Paper claim, lateral motion (3) removes the in-place rotations and the high foot rotation "
         "speeds that noise causes in (2), tested as (3) lower than (2) on the same seeds")


def paper_settings(**changes) -> WalkSettings:
    """The default setting of ``visiwalk paper`` (sliding + noisy localisation), with ``changes``.

    The paper "perturbed the current position of the CoM with white gaussian
    noise" (σ = 0.2 m, 10°), motivated by sliding on the floor and a noisy
    localisation: here the estimate gets the white noise at every control tick
    and the true CoM is pushed by :data:`PAPER_DRIFT_XY` per tick. The band
    is left to its default width, 4 σ = 0.8 m. The paper's walks follow their
    heading field to the goal without replanning: ``recovery`` is off (it is a
    row of the sensitivity table).
    """
    base = WalkSettings(noise=("tick", "drift"), noise_xy=PAPER_NOISE_XY, noise_yaw=PAPER_NOISE_YAW,
                        drift_xy=PAPER_DRIFT_XY, recovery=False)
    return replace(base, **changes)


@dataclass(frozen=True)
class Experiment:
    """One experiment of Section V.

    Attributes:
        key: Short name used in file names.
        title: Human title.
        settings: Walk settings (the seed is set per run).
        noisy: Whether it runs over several seeds.
    """

    key: str
    title: str
    settings: WalkSettings
    noisy: bool


def experiments(setting: WalkSettings | None = None) -> tuple[Experiment, ...]:
    """The three experiments for a noise setting (default :func:`paper_settings`)."""
    setting = paper_settings() if setting is None else setting
    noise = setting.noise_label()
    noiseless = replace(setting, noise=(), lateral=False)
    return (
        Experiment(NOISELESS, "(1) no noise, non-holonomic", noiseless, False),
        Experiment(NONHOLONOMIC, f"(2) noise {noise}, non-holonomic", replace(setting, lateral=False), True),
        Experiment(LATERAL, f"(3) noise {noise}, lateral band {setting.band_width():g} m",
                   replace(setting, lateral=True), True),
    )


def paper_map_path() -> Path:
    """Path of the shipped paper scene ``garcia2013.yaml``."""
    return Path(str(resources.files("visiwalk.maps").joinpath("examples/garcia2013.yaml")))


def run_one(world: Map, experiment: Experiment, seed: int, query: str = "paper") -> Walk:
    """One walk of one experiment with one seed (a plain function: campaigns map it over seeds)."""
    from visiwalk.pipeline import walk

    poses = world.query(query)
    return walk(world, poses.start, poses.goal, replace(experiment.settings, seed=seed))


def _jobs(seeds: int, setting: WalkSettings | None) -> list[tuple[Experiment, int]]:
    """The ``(experiment, seed)`` pairs of a run: ``seeds`` seeds for the noisy experiments, one otherwise."""
    return [(experiment, seed) for experiment in experiments(setting)
            for seed in range(seeds if experiment.noisy else 1)]


def run_experiments(world: Map, seeds: int, setting: WalkSettings | None = None,
                    progress: Callable[[], None] | None = None,
                    runner: Callable[[list[tuple[Experiment, int]]], list[Walk]] | None = None,
                    ) -> dict[str, list[tuple[int, Walk]]]:
    """Run every experiment; returns, per experiment key, the (seed, walk) pairs.

    Args:
        world: The scene (with a query ``paper``).
        seeds: Seeds of experiments 2 and 3 (``0 .. seeds − 1``, the same for both).
        setting: The noise setting (default :func:`paper_settings`).
        progress: Called after each walk when walks run here.
        runner: Runs a list of ``(experiment, seed)`` jobs and returns their walks in
            order (e.g. on a Dask cluster with :func:`run_one`); default: one by one.
    """
    jobs = _jobs(seeds, setting)
    if runner is None:
        walks = []
        for experiment, seed in jobs:
            walks.append(run_one(world, experiment, seed))
            if progress is not None:
                progress()
    else:
        walks = list(runner(jobs))
    result: dict[str, list[tuple[int, Walk]]] = {}
    for (experiment, seed), walked in zip(jobs, walks, strict=True):
        result.setdefault(experiment.key, []).append((seed, walked))
    return result


#: Walks a worker process keeps after :func:`paper_task`, by task key, until fetched or forgotten.
_KEPT: dict[str, Walk] = {}

#: At most this many walks are kept per worker process (the oldest are dropped first).
KEPT_WALKS_MAX = 256


def paper_task(task) -> dict:
    """One walk of the paper on the campaign engine (:func:`visiwalk.campaign_engine.run_tasks`).

    ``task.settings`` holds the experiment key and the walk settings (as
    ``dataclasses.asdict``). Returns the small row ``{"task", "experiment",
    "seed", "metrics", "caps", "_worker"}`` with the walk JSON as bytes in
    ``"_walk"`` (rendered here, in the worker); the :class:`Walk` itself stays
    in this worker process (:func:`take_walk` fetches it for the figures).
    """
    from visiwalk.campaign_engine import TASK_WALL, WALK_ENTRY, worker_address
    from visiwalk.output import json_bytes

    started = time.perf_counter()
    walked = _task_walk(task)
    while len(_KEPT) >= KEPT_WALKS_MAX:
        del _KEPT[next(iter(_KEPT))]
    _KEPT[task.key] = walked
    data = json_bytes(walked.to_json())
    return {"task": task.key, "experiment": task.settings["experiment"], "seed": task.seed,
            "metrics": dict(walked.metrics, **wholebody_metrics(walked)), "caps": metric_caps(walked),
            "_worker": worker_address(), TASK_WALL: time.perf_counter() - started, WALK_ENTRY: data}


def _task_walk(task) -> Walk:
    """The walk of a :func:`paper_task` task, walked here."""
    from visiwalk.campaign_engine import worker_map
    from visiwalk.pipeline import walk

    world = worker_map(task.map_path)
    poses = world.query(task.query)
    return walk(world, poses.start, poses.goal, WalkSettings(**task.settings["walk"]))


def kept_walk(task) -> Walk:
    """The walk :func:`paper_task` kept for ``task`` in this process (forgotten here), else walked again.

    Walks are deterministic: one walked again (its worker dropped it, or the
    task ran on another worker) is the same walk.
    """
    walked = _KEPT.pop(task.key, None)
    return _task_walk(task) if walked is None else walked


def take_walk(key: str) -> Walk | None:
    """The walk :func:`paper_task` kept for task ``key`` in this process (forgotten here), or None."""
    return _KEPT.pop(key, None)


def forget_walks(keys: list[str]) -> None:
    """Forget the kept walks of these task keys in this process."""
    for key in keys:
        _KEPT.pop(key, None)


def _paper_tasks(world: Map, jobs: list[tuple[Experiment, int]]) -> list:
    """One campaign task per ``(experiment, seed)`` job of :func:`paper_task`."""
    import dataclasses
    import hashlib
    import json

    from visiwalk import __version__
    from visiwalk.campaign_spec import Task

    tasks = []
    for index, (experiment, seed) in enumerate(jobs):
        settings = dataclasses.asdict(replace(experiment.settings, seed=seed))
        text = json.dumps([experiment.key, seed, settings, world.source, __version__], sort_keys=True,
                          default=str)
        tasks.append(Task(index, world.name, str(world.source), "paper", seed, {"model": []},
                          {"experiment": experiment.key, "walk": settings},
                          key=hashlib.sha256(text.encode()).hexdigest()[:16]))
    return tasks


def run_experiments_on_engine(world: Map, seeds: int, setting: WalkSettings | None = None, *,
                              cluster, progress: Callable[[], None] | None = None,
                              ) -> tuple[dict[str, list], dict[str, list]]:
    """:func:`run_experiments` on the campaign engine (the rows of :func:`paper_task`).

    Args:
        world: The scene; it must have been read from a file (the workers load it).
        seeds: Seeds of experiments 2 and 3.
        setting: The noise setting (default :func:`paper_settings`).
        cluster: The runner (:func:`visiwalk.campaign_engine.open_cluster`, entered).
        progress: Called after each walk.

    Returns:
        Per experiment key, the ``(seed, row)`` pairs (each row with its task in ``"_task"``) and
        the ``(seed, walk JSON bytes)`` pairs.

    Raises:
        InputError: The scene is not a file.
    """
    import tempfile

    from visiwalk.campaign_engine import run_tasks

    if not Path(world.source).is_file():
        raise InputError(f"the campaign engine needs a map file, not {world.source}")
    jobs = _jobs(seeds, setting)
    tasks = _paper_tasks(world, jobs)
    documents: dict[str, bytes] = {}
    with tempfile.TemporaryDirectory(prefix="visiwalk-paper-") as folder:
        report = run_tasks(tasks, folder, function=paper_task, cluster=cluster, documents=documents,
                           on_result=(lambda row, done, total: progress()) if progress else None)
    rows: dict[str, list[tuple[int, dict]]] = {}
    files: dict[str, list[tuple[int, bytes]]] = {}
    for (experiment, seed), row, task in zip(jobs, report.rows, tasks, strict=True):
        row["_task"] = task  # where the walk is kept: row["_worker"]
        rows.setdefault(experiment.key, []).append((seed, row))
        files.setdefault(experiment.key, []).append((seed, documents[row["task"]]))
    return rows, files


def representative_seed(runs: dict[str, list[dict]], metric: str = "stride_rotations") -> int:
    """The seed whose (2) − (3) difference of ``metric`` is the median one (ties: the lowest seed).

    Args:
        runs: Per experiment key, each walk's metrics with its ``seed`` (:attr:`PaperResults.runs`).
        metric: The metric compared.
    """
    import numpy as np

    before = {run["seed"]: run[metric] for run in runs[NONHOLONOMIC]}
    after = {run["seed"]: run[metric] for run in runs[LATERAL]}
    seeds = sorted(before)
    difference = np.array([before[seed] - after[seed] for seed in seeds], dtype=float)
    median = float(np.median(difference))
    return seeds[int(np.argmin(np.abs(difference - median)))]


def figure_runs(runs: dict[str, list[dict]]) -> list[tuple[str, int]]:
    """The ``(experiment key, seed)`` walks the paper's figures draw: (1), and (2), (3) of the median seed."""
    seed = representative_seed(runs)
    return [(NOISELESS, 0), (NONHOLONOMIC, seed), (LATERAL, seed)]


def metric_caps(walked: Walk) -> dict[str, float]:
    """The limits a claim metric may sit at, for one walk's generator parameters."""
    from visiwalk.claim_metrics import swing_cap

    parameters = walked.result.parameters
    return {"trunk_yaw_rate_max": parameters.trunk_yaw_rate_max,
            "swing_rate_cap": swing_cap(parameters) / parameters.step_period}


def compare(runs: dict[str, list[dict]], caps: dict[str, float]) -> dict:
    """Paired comparisons (2) → (3) of every claim metric, with saturation flags and the verdict.

    Args:
        runs: Per experiment key, each walk's metrics in seed order.
        caps: The limits of :func:`metric_caps`.

    Returns:
        ``{"comparisons": {key: PairedComparison.as_dict() + "saturated"},
        "verdict": ..., "sentence": ..., "primary": [...], "saturated": [...]}``.
    """
    before, after = runs[NONHOLONOMIC], runs[LATERAL]
    comparisons: dict[str, PairedComparison] = {}
    flags: dict[str, bool] = {}
    for metric in CLAIM_METRICS:
        a = [run[metric.key] for run in before]
        b = [run[metric.key] for run in after]
        if any(value is None for value in a + b):
            continue
        comparisons[metric.key] = paired_comparison(metric.key, a, b)
        cap = caps.get(metric.cap) if metric.cap else None
        flags[metric.key] = cap is not None and (saturated(a, cap, tolerance=0.02)
                                                 or saturated(b, cap, tolerance=0.02))
    primary = [comparisons[m.key] for m in CLAIM_METRICS
               if m.primary and m.key in comparisons and not flags[m.key]]
    units = {m.key: m.unit for m in CLAIM_METRICS if m.unit not in ("", "fraction")}
    verdict = judge(CLAIM, primary, units)
    return {
        "comparisons": {key: {**c.as_dict(), "saturated": flags[key]} for key, c in comparisons.items()},
        "primary": [c.metric for c in primary],
        "saturated": [key for key, flag in flags.items() if flag],
        **verdict,
    }


@dataclass(frozen=True, eq=False)
class PaperResults:
    """The outcome of the three experiments.

    Attributes:
        map: The scene.
        seeds: Seeds of experiments 2 and 3.
        setting: The noise setting.
        walks: Per experiment key, the (seed, walk) pairs.
        runs: Per experiment key, each walk's metrics with its ``seed``.
        summaries: Per experiment key and metric, :func:`~visiwalk.statistics.summarise`.
        claim: :func:`compare` of the runs.
        files: On the engine, per experiment key, the ``(seed, walk JSON bytes)`` pairs the
            workers rendered.
        places: With ``run_paper(keep_walks=True)``, per ``(experiment key, seed)``, the
            worker address that keeps the walk and its task (:func:`kept_walk` of the task on
            that worker hands it out; :func:`forget_walks` of the task keys drops them).
    """

    map: Map = field(repr=False)
    seeds: int
    setting: WalkSettings
    walks: dict = field(repr=False)
    runs: dict = field(repr=False)
    summaries: dict = field(repr=False)
    claim: dict
    files: dict = field(default_factory=dict, repr=False)
    places: dict = field(default_factory=dict, repr=False)

    def experiments(self) -> tuple[Experiment, ...]:
        """The experiments run."""
        return experiments(self.setting)

    def run_files(self):
        """Every run's walk JSON file (``visiwalk.output.json_bytes``): ``(key, seed, bytes)``, in order.

        On the engine the workers rendered them (:attr:`files`); otherwise they
        are rendered here from :attr:`walks`.
        """
        from visiwalk.output import json_bytes

        if self.files:
            for key, pairs in self.files.items():
                for seed, data in pairs:
                    yield key, seed, data
            return
        for key, pairs in self.walks.items():
            for seed, walked in pairs:
                yield key, seed, json_bytes(walked.to_json())

    def documents(self):
        """Every run's walk JSON document: ``(experiment key, seed, document)`` triples, in order."""
        import json

        if self.files:
            for key, seed, data in self.run_files():
                yield key, seed, json.loads(data)
            return
        for key, pairs in self.walks.items():
            for seed, walked in pairs:
                yield key, seed, walked.to_json()

    def walk(self, key: str, seed: int) -> Walk:
        """The walk of one experiment and seed.

        Every walk when they ran in this process; on the engine, the walks of
        the figures (:func:`figure_runs`), fetched from the workers. Any other
        is recomputed (identical: walks are deterministic).
        """
        pairs = self.walks.setdefault(key, [])
        for known, walked in pairs:
            if known == seed:
                return walked
        experiment = next(e for e in self.experiments() if e.key == key)
        walked = run_one(self.map, experiment, seed)
        pairs.append((seed, walked))
        return walked

    def to_json(self) -> dict:
        """The ``metrics.json`` document of ``visiwalk paper``."""
        query = self.map.query("paper")
        return {
            "schema_version": 2,
            "scene": {"map": self.map.name, "start": list(query.start.xy), "goal": list(query.goal.xy),
                      "landmark": list(self.map.landmarks[0].position),
                      "fov_half_angle": self.map.sensor.fov_half_angle},
            "seeds": self.seeds,
            "setting": self.setting.describe(),
            "experiments": {
                experiment.key: {"title": experiment.title, "settings": experiment.settings.describe(),
                                 "noisy": experiment.noisy, "runs": self.runs[experiment.key],
                                 "summary": self.summaries[experiment.key]}
                for experiment in self.experiments()
            },
            "claim": self.claim,
        }

    def table(self) -> str:
        """The Markdown tables of ``metrics.md`` (:func:`markdown_table`)."""
        return markdown_table(self)


def run_paper(map_or_path: Map | str | None = None, seeds: int = 20, setting: WalkSettings | None = None,
              progress: Callable[[], None] | None = None, runner=None, *, workers: int | None = None,
              scheduler: str | None = None, cluster=None, figures: bool = True,
              keep_walks: bool = False) -> PaperResults:
    """Run the three experiments and check the paper's claim.

    Args:
        map_or_path: The scene (default the shipped ``garcia2013.yaml``); it needs
            a query named ``paper``.
        seeds: Seeds of experiments 2 and 3 (the same for both).
        setting: The noise setting (default :func:`paper_settings`).
        progress: Called after each walk (``1 + 2 * seeds`` walks).
        runner: See :func:`run_experiments`.
        workers: Run the walks on the Dask campaign engine with this many local
            worker processes (:func:`run_experiments_on_engine`); None or 1 with
            no ``scheduler`` or ``cluster``: one by one in this process.
        scheduler: Run them on an existing Dask scheduler instead.
        cluster: Run them on this entered runner of
            :func:`visiwalk.campaign_engine.open_cluster` (left open: one
            cluster for several calls) instead.
        figures: On the engine, fetch the walks of :func:`figure_runs` from the
            workers into :attr:`PaperResults.walks` (so figures recompute none).
        keep_walks: On an entered ``cluster``, fetch no walk: every walk stays in
            the worker that ran it (:attr:`PaperResults.places`), for work on the
            workers (e.g. drawing the figures there); the caller then makes the
            workers forget them (:func:`forget_walks`).

    Returns:
        The :class:`PaperResults`.
    """
    world = as_map(paper_map_path() if map_or_path is None else map_or_path)
    setting = paper_settings() if setting is None else setting
    names = [key for key, _, _ in table_metrics(setting)] + [metric.key for metric in CLAIM_METRICS]
    places: dict = {}
    if cluster is None and scheduler is None and (workers is None or workers <= 1):
        walks = run_experiments(world, seeds, setting, progress, runner)
        runs = {key: [dict(walked.metrics, seed=seed, **wholebody_metrics(walked)) for seed, walked in pairs]
                for key, pairs in walks.items()}
        caps, files = metric_caps(walks[NONHOLONOMIC][0][1]), {}
    else:
        from contextlib import nullcontext

        from visiwalk.campaign_engine import open_cluster

        jobs = len(_jobs(seeds, setting))
        opened = open_cluster(scheduler, workers, jobs) if cluster is None else nullcontext(cluster)
        with opened as engine:
            rows, files = run_experiments_on_engine(world, seeds, setting, cluster=engine, progress=progress)
            runs = {key: [dict(row["metrics"], seed=seed) for seed, row in pairs]
                    for key, pairs in rows.items()}
            if keep_walks and cluster is not None:
                walks = {}
                places = {(key, seed): (row.get("_worker"), row["_task"])
                          for key, pairs in rows.items() for seed, row in pairs}
            else:
                walks = _fetch_walks(engine, rows, figure_runs(runs) if figures else [])
        caps = rows[NONHOLONOMIC][0][1]["caps"]
    summaries = {key: {name: summarise([run.get(name) for run in items]) for name in names}
                 for key, items in runs.items()}
    claim = compare(runs, caps)
    return PaperResults(world, seeds, setting, walks, runs, summaries, claim, files, places)


def _fetch_walks(engine, rows: dict[str, list], wanted: list[tuple[str, int]]) -> dict[str, list]:
    """The walks ``wanted`` from the workers that ran them; every worker then forgets its kept walks."""
    walks: dict[str, list] = {}
    for key, seed in wanted:
        row = next(row for known, row in rows.get(key, []) if known == seed)
        walked = engine.call(row.get("_worker"), take_walk, row["task"])
        if walked is not None:  # None: that worker dropped it (then it is recomputed if drawn)
            walks.setdefault(key, []).append((seed, walked))
    engine.broadcast(forget_walks, [row["task"] for pairs in rows.values() for _, row in pairs])
    return walks


# ---------------------------------------------------------------------- tables


def _cell(summary: dict, unit: str, noisy: bool) -> str:
    if summary["mean"] is None:
        return "n/a"
    digits = 0 if unit == "" and not noisy else (2 if unit == "" else 3)
    text = f"{summary['mean']:.{digits}f}"
    if noisy:
        text += f" ± {summary['std']:.{max(digits, 2)}f}"
    return text


def _label(name: str, unit: str) -> str:
    return f"{name} ({unit})" if unit and unit != "fraction" else name


def markdown_table(results: PaperResults) -> str:
    """The claim table (paired statistics) and the descriptive table (Markdown)."""
    chosen = results.experiments()
    claim = results.claim
    setting = results.setting
    robot = f", robot {setting.robot}" if setting.robot else ""
    checked = ", checked on the whole-body model" if setting.wholebody else ""
    lines = [f"Setting: noise {setting.noise_label()}, lateral band {setting.band_width():g} m, "
             f"{results.seeds} paired seeds{robot}{checked}.", "",
             "| claim metric | (1) no noise | (2) non-holonomic | (3) lateral | (3) better / worse / tie | "
             "Wilcoxon p |", "|---|---|---|---|---|---|"]
    summaries = results.summaries
    for metric in CLAIM_METRICS:
        comparison = claim["comparisons"].get(metric.key)
        if comparison is None:
            continue
        cells = [_cell(summaries[e.key][metric.key], metric.unit, e.noisy) for e in chosen]
        name = _label(metric.label, metric.unit)
        if metric.primary:
            name = f"**{name}**"
        flag = " (saturated: at its cap in > 50 % of runs, not judged)" if comparison["saturated"] else ""
        lines.append(f"| {name}{flag} | " + " | ".join(cells)
                     + f" | {comparison['wins']} / {comparison['losses']} / {comparison['ties']} "
                       f"| {comparison['p_value']:.2g} |")
    lines += ["", "Primary metrics in bold; mean ± sample standard deviation over the seeds; "
              "(3) better = lower on the same seed; two-sided Wilcoxon signed-rank test on the pairs.", "",
              claim["sentence"], "",
              "| metric | " + " | ".join(e.title for e in chosen) + " |", "|---|" + "---|" * len(chosen)]
    for key, name, unit in table_metrics(setting):
        cells = [_cell(summaries[e.key][key], unit, e.noisy) for e in chosen]
        lines.append(f"| {_label(name, unit)} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------------- sensitivity


#: Generator overrides that make the feet-yaw limit symmetric, ±0.09 rad (visiwalk 0.1): opening
#: the feet bounded like crossing them.
SYMMETRIC_FEET = (("hip_yaw_rate_max", 0.09 / 0.8),)

#: The settings of the sensitivity table: name → changes to :func:`paper_settings`.
SENSITIVITY_SETTINGS: dict[str, dict] = {
    "default: tick 0.2 m / 10° + drift 1 cm, band 0.8 m": {},
    "0.1 noise: tick only, band 0.3 m": {"noise": ("tick",), "drift_xy": 0.0, "lateral_width": 0.3},
    "tick only (no slide), band 0.8 m": {"noise": ("tick",), "drift_xy": 0.0},
    "slide only (drift 1 cm), band 0.3 m": {"noise": ("drift",), "noise_xy": 0.0, "noise_yaw": 0.0},
    "narrow band 0.3 m": {"lateral_width": 0.3},
    "slip at landings 3 cm / 1° + tick": {"noise": ("tick", "slip"), "drift_xy": 0.0, "slip_xy": 0.03,
                                           "slip_yaw": math.radians(1.0)},
    "correlated localisation (ar1, τ 1 s) + drift": {"noise": ("ar1", "drift")},
    "symmetric feet limit 0.09 rad (0.1)": {"walking": SYMMETRIC_FEET},
    "replanning on (visiwalk.recovery)": {"recovery": True},
}

#: Metrics shown in the sensitivity table.
SENSITIVITY_METRICS = ("stride_rotations", "swings_large", "fraction_swings_large", "time_yaw_rate_high_s",
                       "turn_backs", "fraction_swings_at_cap")


def sensitivity(seeds: int, settings: dict[str, dict] | None = None, map_or_path=None,
                progress: Callable[[], None] | None = None, *, workers: int | None = None,
                scheduler: str | None = None, cluster=None) -> list[tuple[str, PaperResults]]:
    """Run the paper's experiments under several settings (default :data:`SENSITIVITY_SETTINGS`).

    ``workers``, ``scheduler`` and ``cluster`` as in :func:`run_paper`; one
    cluster serves every setting.
    """
    from contextlib import nullcontext

    from visiwalk.campaign_engine import open_cluster

    settings = SENSITIVITY_SETTINGS if settings is None else settings
    world = as_map(paper_map_path() if map_or_path is None else map_or_path)
    local = cluster is None and scheduler is None and (workers is None or workers <= 1)
    opened = nullcontext(cluster) if local or cluster is not None else open_cluster(scheduler, workers)
    with opened as engine:
        return [(name, run_paper(world, seeds, paper_settings(**changes), progress, cluster=engine,
                                 figures=False))
                for name, changes in settings.items()]


def sensitivity_table(rows: list[tuple[str, PaperResults]]) -> str:
    """Markdown: per setting, (2) → (3) of the key metrics with wins/losses and p, and the verdict."""
    labels = {metric.key: _label(metric.label, metric.unit) for metric in CLAIM_METRICS}
    header = "| setting | " + " | ".join(labels[key] for key in SENSITIVITY_METRICS) + " | verdict |"
    lines = [header, "|---|" + "---|" * (len(SENSITIVITY_METRICS) + 1)]
    for name, results in rows:
        cells = []
        for key in SENSITIVITY_METRICS:
            c = results.claim["comparisons"][key]
            cells.append(f"{c['mean_before']:.2f} → {c['mean_after']:.2f} ({c['wins']}/{c['losses']}, "
                         f"p = {c['p_value']:.2g})")
        lines.append(f"| {name} | " + " | ".join(cells) + f" | {results.claim['verdict']} |")
    return "\n".join(lines) + "\n"
