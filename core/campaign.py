"""Campaigns: many walks (maps x queries x noise x seeds x settings) on Dask distributed.

A campaign file (YAML or JSON, schema ``schemas/campaign.schema.json``) lists
maps (paths, relative to the file, or shipped example names), queries,
noise levels, seeds and settings to sweep; :func:`expand` turns it into one
:class:`Task` per combination. :func:`run_tasks` runs any function over tasks
on a Dask cluster (a ``LocalCluster`` sized to the machine, or an existing
scheduler), writes each finished task's row atomically as soon as it
completes (``DIR/rows/<task key>.json``) and skips the tasks whose row is
already there, so an interrupted campaign keeps what finished and a re-run
resumes. :func:`run_campaign` is the whole job: walks (:func:`walk_task`),
the Parquet table ``DIR/runs.parquet`` (one row per run: settings and
metrics), optional walk JSON per run (``DIR/walks/<task key>.json``) and a
summary grouped by setting with paired statistics
(:mod:`visiwalk.statistics`) in ``DIR/summary.md`` and ``DIR/summary.json``.

The task key is a hash of everything the run depends on (map file content,
query, seed, noise, settings, package version): equal keys, equal results.
Walks are deterministic, so a campaign gives the same rows on 1 or N workers.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import logging
import math
import os
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from visiwalk.errors import InputError, PlanningError, SolverError

logger = logging.getLogger(__name__)

#: Walk settings a campaign may set or sweep (names of ``visiwalk.pipeline.WalkSettings``;
#: ``fov_deg`` is ``fov_half_angle`` in degrees, ``walking.NAME`` a generator parameter).
SETTING_NAMES = ("roadmap_size", "lateral", "lateral_width", "speed", "approach_radius", "fov_deg",
                 "resolution", "solver", "max_duration")
#: Noise kinds (:mod:`visiwalk.pg.noise`); ``none`` is no noise.
NOISE_KINDS = ("none", "tick", "step", "ar1", "slip", "drift")
#: Columns that measure time spent, not the walk (left out of result comparisons).
TIMING_PREFIX = "timing_"
#: Metrics where a higher value is better (every other metric: lower is better).
HIGHER_IS_BETTER = frozenset({"landmark_in_fov_fraction", "min_clearance_m", "reached",
                              "subsegments_completed"})
#: Row statuses: the walk ran, or one of the expected failures.
STATUSES = ("ok", "no_path", "solver_failure", "bad_input")


# ------------------------------------------------------------------ specification
@dataclass(frozen=True)
class Task:
    """One run of a campaign.

    Attributes:
        index: Position in the campaign's expansion order.
        map_label: The map as the campaign file names it.
        map_path: Resolved map file.
        query: Query name of the map.
        seed: Seed of the roadmap and the noise.
        noise: The noise level as the campaign gives it (kinds and levels, degrees).
        settings: Walk settings of this run (swept and fixed), by campaign name.
        swept: Names of the settings the campaign sweeps (for the summary).
        key: Hash of everything the run depends on.
    """

    index: int
    map_label: str
    map_path: str
    query: str
    seed: int
    noise: dict
    settings: dict
    swept: tuple[str, ...] = ()
    key: str = field(default="")

    def describe(self) -> dict:
        """The task's inputs as row columns."""
        row = {"task": self.key, "map": self.map_label, "query": self.query, "seed": self.seed,
               "noise": _noise_label(self.noise)}
        row.update({f"noise_{name}": value for name, value in sorted(self.noise.items())
                    if name != "model"})
        row.update({f"setting_{name}": value for name, value in sorted(self.settings.items())})
        return row

    def walk_settings(self):
        """The :class:`visiwalk.pipeline.WalkSettings` of this run."""
        return walk_settings(self.seed, self.noise, self.settings)


@dataclass(frozen=True)
class Campaign:
    """A campaign file, validated and expanded.

    Attributes:
        name: Campaign name.
        tasks: One task per combination, in expansion order.
        sweeps: Swept dimensions and their values (``noise`` included when it has several levels).
        walks: Write every run's walk JSON.
        source: The campaign file.
    """

    name: str
    tasks: tuple[Task, ...]
    sweeps: dict
    walks: bool
    source: str


def campaign_schema() -> dict:
    """The JSON schema of campaign files."""
    text = resources.files("visiwalk").joinpath("schemas", "campaign.schema.json").read_text()
    return json.loads(text)


def load_campaign(path: str | os.PathLike) -> Campaign:
    """Read, validate and expand a campaign file.

    Raises:
        InputError: The file is missing, not YAML/JSON, breaks the schema,
            names an unknown map or query, or a setting value is invalid.
    """
    import jsonschema
    import yaml

    path = Path(path)
    try:
        text = path.read_text()
    except OSError as error:
        raise InputError(f"{path}: cannot read campaign file ({error.strerror or error})") from None
    try:
        loader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
        document = yaml.load(text, Loader=loader)  # noqa: S506 (a safe loader)
    except yaml.YAMLError as error:
        raise InputError(f"{path}: not a YAML/JSON campaign file ({error})") from None
    validator = jsonschema.Draft202012Validator(campaign_schema())
    problems = sorted(validator.iter_errors(document), key=lambda error: list(error.absolute_path))
    if problems:
        first = problems[0]
        where = "/".join(str(part) for part in first.absolute_path) or "(top level)"
        raise InputError(f"{path}: campaign field {where}: {first.message}")
    return expand(document, base=path.parent, source=str(path))


def example_map_path(name: str) -> Path | None:
    """The shipped example map called ``name`` (``maps/examples/<name>.yaml``), or None."""
    folder = Path(str(resources.files("visiwalk.maps").joinpath("examples")))
    candidate = folder / f"{name}.yaml"
    return candidate if candidate.is_file() else None


def _resolve_map(label: str, base: Path) -> Path:
    as_path = Path(label)
    if not as_path.is_absolute():
        as_path = base / as_path
    if as_path.is_file():
        return as_path.resolve()
    example = example_map_path(label)
    if example is not None:
        return example
    raise InputError(f"campaign map {label!r}: no such file and no shipped example of that name")


def expand(document: dict, base: str | os.PathLike = ".", source: str = "<campaign>") -> Campaign:
    """Every combination of a (schema-valid) campaign document as tasks.

    Order: maps, queries, noise levels, settings combinations, seeds (the
    seed varies fastest, so the runs of one setting are adjacent).

    Raises:
        InputError: Unknown map or query, or an invalid setting value.
    """
    from visiwalk import __version__
    from visiwalk.maps.io import load_map

    base = Path(base)
    seeds = document.get("seeds", 1)
    seeds = list(range(seeds)) if isinstance(seeds, int) else [int(seed) for seed in seeds]
    noises = [_noise(level) for level in document.get("noise", [{"model": "none"}])]
    if len({_noise_label(noise) for noise in noises}) != len(noises):
        raise InputError(f"{source}: two noise levels are the same")
    fixed = dict(document.get("fixed", {}))
    sweep = {name: list(values) for name, values in document.get("settings", {}).items()}
    overlap = sorted(set(fixed) & set(sweep))
    if overlap:
        raise InputError(f"{source}: settings {', '.join(overlap)} are both fixed and swept")
    names = list(sweep)
    combinations = [dict(zip(names, values, strict=True)) for values in itertools.product(*sweep.values())]
    tasks = []
    for label in document["maps"]:
        map_path = _resolve_map(str(label), base)
        digest = hashlib.sha256(map_path.read_bytes()).hexdigest()
        world = load_map(map_path)
        available = [query.name for query in world.queries if query.reachable]
        queries = document.get("queries") or available
        for query in queries:
            if query not in [candidate.name for candidate in world.queries]:
                raise InputError(f"{source}: map {label!r} has no query {query!r} "
                                 f"(it has {', '.join(q.name for q in world.queries) or 'none'})")
            for noise in noises:
                for combination in combinations:
                    settings = {**fixed, **combination}
                    _check_settings(noise, settings, source)
                    for seed in seeds:
                        identity = {"map": digest, "query": query, "seed": seed, "noise": noise,
                                    "settings": settings, "version": __version__}
                        key = hashlib.sha256(json.dumps(identity, sort_keys=True).encode()).hexdigest()[:20]
                        tasks.append(Task(len(tasks), str(label), str(map_path), query, seed, noise,
                                          settings, tuple(names), key))
    keys = [task.key for task in tasks]
    if len(set(keys)) != len(keys):
        raise InputError(f"{source}: the campaign lists the same run twice (repeated values)")
    sweeps = dict(sweep)
    if len(noises) > 1:
        sweeps["noise"] = [_noise_label(noise) for noise in noises]
    return Campaign(str(document.get("name", Path(source).stem)), tuple(tasks), sweeps,
                    bool(document.get("walks", False)), source)


def _noise(level: dict) -> dict:
    """A noise level of the campaign file, normalised (``model`` a sorted list of kinds)."""
    model = level.get("model", "tick")
    kinds = [model] if isinstance(model, str) else list(model)
    kinds = sorted({kind for kind in kinds if kind != "none"})
    normal = {"model": kinds}
    for name in ("xy", "yaw_deg", "time_constant", "slip_xy", "slip_yaw_deg", "drift_xy", "drift_yaw_deg"):
        if name in level:
            normal[name] = float(level[name])
    return normal


def _noise_label(noise: dict) -> str:
    levels = {name: value for name, value in noise.items() if name != "model" and value}
    if not noise["model"] or not levels:
        return "none"
    return "+".join(noise["model"]) + " " + " ".join(f"{name}={value:g}" for name, value in levels.items())


def walk_settings(seed: int, noise: dict, settings: dict):
    """:class:`visiwalk.pipeline.WalkSettings` from a campaign's noise level and settings.

    Raises:
        InputError: A value out of range (as ``WalkSettings``).
    """
    from visiwalk.pipeline import WalkSettings

    values = {}
    walking = []
    for name, value in settings.items():
        if name == "fov_deg":
            values["fov_half_angle"] = math.radians(value)
        elif name.startswith("walking."):
            walking.append((name.split(".", 1)[1], float(value)))
        else:
            values[name] = value
    levels = {"noise_xy": noise.get("xy", 0.0), "noise_yaw": math.radians(noise.get("yaw_deg", 0.0)),
              "noise_time_constant": noise.get("time_constant", 1.0),
              "slip_xy": noise.get("slip_xy", 0.0), "slip_yaw": math.radians(noise.get("slip_yaw_deg", 0.0)),
              "drift_xy": noise.get("drift_xy", 0.0),
              "drift_yaw": math.radians(noise.get("drift_yaw_deg", 0.0))}
    return WalkSettings(seed=seed, noise=tuple(noise["model"]), walking=tuple(sorted(walking)),
                        **levels, **values)


def _check_settings(noise: dict, settings: dict, source: str) -> None:
    try:
        walk_settings(0, noise, settings)
    except (TypeError, ValueError, InputError) as error:
        raise InputError(f"{source}: bad settings {settings} with noise {_noise_label(noise)}: "
                         f"{error}") from None


# ------------------------------------------------------------------ one walk
_MAPS: dict[str, Any] = {}


def _worker_map(path: str):
    """The map of a file, loaded and built once per worker process."""
    world = _MAPS.get(path)
    if world is None:
        from visiwalk.maps.io import load_map

        world = _MAPS[path] = load_map(path).build_geometry()
    return world


def walk_task(task: Task) -> dict:
    """Run one campaign task (a walk) and return its row: inputs, status, metrics, timings.

    The expected failures of a walk (no path, solver failure, bad input) are
    rows with that status; anything else is a bug and propagates.
    """
    from visiwalk.pipeline import walk

    started = time.perf_counter()
    row = task.describe()
    world = _worker_map(task.map_path)
    query = world.query(task.query)
    settings = task.walk_settings()
    document = None
    try:
        result = walk(world, query.start, query.goal, settings)
    except PlanningError as error:  # NoPathError included
        row.update(status="no_path", error=str(error))
    except SolverError as error:
        row.update(status="solver_failure", error=str(error))
    except InputError as error:
        row.update(status="bad_input", error=str(error))
    else:
        row.update(status="ok", error=None)
        for name, value in result.metrics.items():
            if hasattr(value, "item") and getattr(value, "ndim", None) == 0:
                value = value.item()  # numpy scalar
            if isinstance(value, float) and not math.isfinite(value):
                value = None  # JSON and the table hold no NaN / infinity
            if isinstance(value, bool | int | float | str) or value is None:
                column = f"{TIMING_PREFIX}{name}" if name.startswith("iteration_") else name
                row[column] = value
        for stage, seconds in result.stage_times.items():
            row[f"{TIMING_PREFIX}{stage}_s"] = seconds
        document = result.to_json()
    row[f"{TIMING_PREFIX}wall_s"] = time.perf_counter() - started
    row["_walk"] = document
    return row


# ------------------------------------------------------------------ the engine
def default_workers() -> int:
    """Worker processes of the default ``LocalCluster``: the CPUs this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


def row_path(directory: Path, key: str) -> Path:
    """Where a finished task's row is kept."""
    return directory / "rows" / f"{key}.json"


def finished_rows(directory: str | os.PathLike, tasks: Iterable[Task]) -> dict[str, dict]:
    """Rows already written for ``tasks`` (unreadable row files count as not finished)."""
    directory = Path(directory)
    rows = {}
    for task in tasks:
        path = row_path(directory, task.key)
        try:
            row = json.loads(path.read_text())
        except (OSError, ValueError):
            continue
        if isinstance(row, dict) and row.get("task") == task.key:
            rows[task.key] = row
    return rows


def _write_json_atomic(path: Path, document: Any) -> None:
    from visiwalk.output import json_bytes, write_file

    path.parent.mkdir(parents=True, exist_ok=True)
    write_file(path, json_bytes(document))


@dataclass
class RunReport:
    """What :func:`run_tasks` did.

    Attributes:
        rows: One row per task, in task order.
        computed: Tasks run now.
        skipped: Tasks whose row was already written.
        workers: Worker processes used (0 when nothing was run).
        wall_s: Wall time, s.
    """

    rows: list[dict]
    computed: int
    skipped: int
    workers: int
    wall_s: float


def run_tasks(tasks: Sequence[Task], directory: str | os.PathLike, *,
              function: Callable[[Task], dict] = walk_task, scheduler: str | None = None,
              workers: int | None = None, walks: bool = False,
              on_result: Callable[[dict, int, int], None] | None = None) -> RunReport:
    """Run ``function`` over the tasks not finished yet, on Dask distributed.

    Each finished task's row is written to ``DIR/rows/<key>.json`` (temporary
    file + rename) as soon as the cluster reports it, so a killed run keeps
    every finished task and a re-run computes only the others.

    Args:
        tasks: The tasks (keys unique).
        directory: Output folder (created).
        function: Task -> row dict (importable by the workers: a module-level
            function). A ``"_walk"`` entry, if any, is the run's walk JSON.
        scheduler: Address of an existing Dask scheduler (``tcp://host:8786``);
            None starts a ``LocalCluster``.
        workers: Worker processes of the ``LocalCluster`` (default
            :func:`default_workers`, never more than the tasks to run).
        walks: Write each run's walk JSON to ``DIR/walks/<key>.json``.
        on_result: Called ``(row, done, total)`` after each row is written
            (also for skipped tasks, first).

    Returns:
        The :class:`RunReport`; rows in task order.

    Raises:
        Exception: The first exception a task raised (after every other task
            finished and was written).
    """
    started = time.perf_counter()
    directory = Path(directory)
    (directory / "rows").mkdir(parents=True, exist_ok=True)
    done = finished_rows(directory, tasks)
    total = len(tasks)
    count = 0
    for task in tasks:
        if task.key in done and on_result is not None:
            count += 1
            on_result(done[task.key], count, total)
    todo = [task for task in tasks if task.key not in done]
    used = 0
    failures: list[BaseException] = []
    if todo:
        with Cluster(scheduler, workers, len(todo)) as cluster:
            used = cluster.worker_count
            keys = [f"visiwalk-{task.key}" for task in todo]
            for index, row, error in cluster.as_completed(function, todo, keys):
                if error is not None:  # a bug in one task: keep the others
                    logger.error("campaign task %s failed: %s", todo[index].key, error)
                    failures.append(error)
                    continue
                document = row.pop("_walk", None)
                if walks and document is not None:
                    _write_json_atomic(directory / "walks" / f"{row['task']}.json", document)
                _write_json_atomic(row_path(directory, row["task"]), row)
                done[row["task"]] = row
                count += 1
                if on_result is not None:
                    on_result(row, count, total)
    if failures:
        raise failures[0]
    rows = [done[task.key] for task in tasks]
    return RunReport(rows, len(todo), total - len(todo), used, time.perf_counter() - started)


class Cluster:
    """A Dask client on an existing scheduler, or on a ``LocalCluster`` closed at exit.

    Args:
        scheduler: Address of a running scheduler (``tcp://host:8786``); None
            starts a ``LocalCluster`` of worker processes, one thread each.
        workers: Worker processes of the ``LocalCluster`` (default
            :func:`default_workers`, at most ``jobs``).
        jobs: Number of jobs to come (bounds the default worker count).

    Raises:
        InputError: The scheduler cannot be reached.
    """

    def __init__(self, scheduler: str | None = None, workers: int | None = None,
                 jobs: int | None = None) -> None:
        self.scheduler, self.workers, self.jobs = scheduler, workers, jobs
        self.cluster = None
        self.client = None

    def __enter__(self) -> Cluster:
        from dask.distributed import Client, LocalCluster

        if self.scheduler:
            try:
                self.client = Client(self.scheduler, timeout=30)
            except (OSError, TimeoutError) as error:
                raise InputError(f"scheduler {self.scheduler}: cannot connect ({error})") from None
            return self
        count = self.workers if self.workers is not None else default_workers()
        if self.jobs is not None:
            count = min(count, self.jobs)
        # One thread per worker process, and no BLAS thread pools inside them.
        os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
        os.environ.setdefault("OMP_NUM_THREADS", "1")
        self.cluster = LocalCluster(n_workers=max(1, count), threads_per_worker=1, processes=True,
                                    dashboard_address=":0", silence_logs=logging.ERROR)
        self.client = Client(self.cluster)
        return self

    def __exit__(self, *exc) -> None:
        if self.client is not None:
            self.client.close()
        if self.cluster is not None:
            self.cluster.close()

    @property
    def worker_count(self) -> int:
        """Workers connected now."""
        return len(self.client.scheduler_info()["workers"])

    def as_completed(self, function: Callable, items: Sequence, keys: Sequence[str] | None = None):
        """Submit ``function(item)`` for every item; yield ``(index, result, error)`` as each finishes.

        ``error`` is the exception the job raised (then ``result`` is None).
        ``function`` must be importable by the workers (a module-level function).
        """
        from dask.distributed import as_completed

        futures = {}
        for index, item in enumerate(items):
            key = keys[index] if keys is not None else None
            futures[self.client.submit(function, item, key=key, pure=False)] = index
        for future in as_completed(list(futures)):
            index = futures.pop(future)
            try:
                result, error = future.result(), None
            except Exception as raised:
                result, error = None, raised
            finally:
                future.release()
            yield index, result, error


# ------------------------------------------------------------------ outputs
def result_columns(row: dict) -> dict:
    """A row without its timing columns: what must not depend on the cluster."""
    return {name: value for name, value in row.items() if not name.startswith(TIMING_PREFIX)}


def write_table(rows: Sequence[dict], path: str | os.PathLike) -> None:
    """The Parquet table, one row per run (temporary file + rename)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    path = Path(path)
    columns: dict[str, None] = {}
    for row in rows:
        columns.update(dict.fromkeys(row))
    table = pa.Table.from_pylist([{name: row.get(name) for name in columns} for row in rows])
    temporary = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        pq.write_table(table, temporary)
        os.replace(temporary, path)
    finally:
        temporary.unlink(missing_ok=True)


def _numeric_metrics(rows: Sequence[dict]) -> list[str]:
    skip = {"seed"}
    names: dict[str, None] = {}
    for row in rows:
        for name, value in row.items():
            if (name in skip or name.startswith(("setting_", "noise_", TIMING_PREFIX))
                    or isinstance(value, str) or value is None):
                continue
            if isinstance(value, bool | int | float):
                names[name] = None
    return list(names)


def summarise_campaign(campaign: Campaign, rows: Sequence[dict]) -> dict:
    """Per swept dimension: each value's summary per metric, and paired comparisons to the first value.

    Runs are paired across the values of one dimension when every other input
    (map, query, seed, noise, other settings) is equal; only runs with status
    ``ok`` enter the statistics.
    """
    from visiwalk.statistics import paired_comparison, summarise

    by_task = {row["task"]: row for row in rows}
    tasks = [task for task in campaign.tasks if task.key in by_task]
    ok_rows = [by_task[task.key] for task in tasks if by_task[task.key].get("status") == "ok"]
    metrics = _numeric_metrics(ok_rows)
    statuses = {status: sum(1 for row in rows if row.get("status") == status) for status in STATUSES}
    summary = {"name": campaign.name, "runs": len(rows), "statuses": statuses, "metrics": metrics,
               "dimensions": {}}
    for dimension, values in campaign.sweeps.items():
        labels = [_value_label(value) for value in values]
        groups: dict[str, dict[tuple, dict]] = {label: {} for label in labels}
        for task in tasks:
            row = by_task[task.key]
            if row.get("status") != "ok":
                continue
            value = _noise_label(task.noise) if dimension == "noise" else task.settings[dimension]
            rest = (task.map_label, task.query, task.seed,
                    None if dimension == "noise" else json.dumps(task.noise, sort_keys=True),
                    json.dumps({k: v for k, v in task.settings.items() if k != dimension}, sort_keys=True))
            groups[_value_label(value)][rest] = row
        entry = {"values": labels, "summary": {}, "paired": {}}
        for label in labels:
            group = list(groups[label].values())
            entry["summary"][label] = {metric: summarise([row.get(metric) for row in group])
                                       for metric in metrics}
        baseline = labels[0]
        for label in labels[1:]:
            common = sorted(set(groups[baseline]) & set(groups[label]), key=str)
            comparisons = {}
            for metric in metrics:
                pairs = [(groups[baseline][k].get(metric), groups[label][k].get(metric)) for k in common]
                pairs = [(a, b) for a, b in pairs if a is not None and b is not None]
                if not pairs:
                    continue
                before, after = zip(*pairs, strict=True)
                comparisons[metric] = paired_comparison(
                    metric, [float(v) for v in before], [float(v) for v in after],
                    lower_is_better=metric not in HIGHER_IS_BETTER).as_dict()
            entry["paired"][f"{label} vs {baseline}"] = comparisons
        summary["dimensions"][dimension] = entry
    return summary


def _value_label(value) -> str:
    return json.dumps(value) if not isinstance(value, str) else value


def summary_markdown(summary: dict) -> str:
    """The summary as Markdown: per dimension, mean ± sd per value, then the paired comparisons."""
    lines = [f"# Campaign {summary['name']}", "",
             f"{summary['runs']} runs: " + ", ".join(f"{count} {status}"
                                                      for status, count in summary["statuses"].items()
                                                      if count), ""]
    for dimension, entry in summary["dimensions"].items():
        values = entry["values"]
        lines += [f"## {dimension}", "", "| metric | " + " | ".join(values) + " |",
                  "|---|" + "---|" * len(values)]
        for metric in summary["metrics"]:
            cells = []
            for value in values:
                stats = entry["summary"][value][metric]
                cells.append("–" if stats["mean"] is None else
                             f"{stats['mean']:.4g} ± {stats['std']:.2g} (n={stats['count']})")
            lines.append(f"| {metric} | " + " | ".join(cells) + " |")
        for pair, comparisons in entry["paired"].items():
            lines += ["", f"Paired, {pair} (same map, query, seed and other settings):", "",
                      "| metric | n | mean before | mean after | median diff | better / worse / ties "
                      "| Wilcoxon p |", "|---|---|---|---|---|---|---|"]
            for metric, c in comparisons.items():
                lines.append(f"| {metric} | {c['n']} | {c['mean_before']:.4g} | {c['mean_after']:.4g} | "
                             f"{c['median_difference']:.3g} | {c['wins']} / {c['losses']} / {c['ties']} | "
                             f"{c['p_value']:.3g} |")
        lines.append("")
    return "\n".join(lines) + "\n"


def run_campaign(campaign: Campaign, directory: str | os.PathLike, *, scheduler: str | None = None,
                 workers: int | None = None,
                 on_result: Callable[[dict, int, int], None] | None = None) -> RunReport:
    """Run a campaign and write its table and summary.

    Writes ``DIR/rows/*.json`` (one per finished run, as they finish),
    ``DIR/walks/*.json`` (if the campaign asks), ``DIR/runs.parquet``,
    ``DIR/summary.json`` and ``DIR/summary.md``.

    Returns:
        The :class:`RunReport` of :func:`run_tasks`.
    """
    directory = Path(directory)
    report = run_tasks(campaign.tasks, directory, scheduler=scheduler, workers=workers,
                       walks=campaign.walks, on_result=on_result)
    write_table(report.rows, directory / "runs.parquet")
    summary = summarise_campaign(campaign, report.rows)
    from visiwalk.output import json_bytes, write_files

    write_files([(directory / "summary.json", json_bytes(summary)),
                 (directory / "summary.md", summary_markdown(summary).encode())])
    return report


__all__ = ["Campaign", "Cluster", "RunReport", "Task", "campaign_schema",
           "default_workers", "expand", "finished_rows", "load_campaign", "result_columns",
           "run_campaign", "run_tasks", "summarise_campaign", "summary_markdown", "walk_task",
           "write_table"]
