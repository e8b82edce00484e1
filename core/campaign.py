"""Campaigns: many walks (maps x queries x noise x seeds x settings) on Dask distributed.

The whole job of ``visiwalk campaign``: :func:`run_campaign` expands nothing
itself (a :class:`~visiwalk.campaign_spec.Campaign` from
:func:`~visiwalk.campaign_spec.load_campaign`), runs one :func:`walk_task` per
task on the engine (:func:`visiwalk.campaign_engine.run_tasks`: a Dask cluster,
or this process with one worker; resumable) and writes the Parquet table
``DIR/runs.parquet`` (one row per run: settings and metrics), the optional
walk JSON per run (``DIR/walks/<task key>.json``) and a summary grouped by
setting with paired statistics in ``DIR/summary.md`` and ``DIR/summary.json``
(:mod:`visiwalk.campaign_summary`).

Walks are deterministic, so a campaign gives the same rows on 1 or N workers.
The names of the three modules are re-exported here.
"""

from __future__ import annotations

import functools
import math
import os
import time
from collections.abc import Callable
from pathlib import Path

from visiwalk.campaign_engine import (
    TASK_WALL,
    WALK_ENTRY,
    Cluster,
    InProcess,
    RunReport,
    default_workers,
    finish_closing,
    finished_rows,
    open_cluster,
    row_path,
    run_tasks,
    worker_map,
)
from visiwalk.campaign_spec import (
    NOISE_KINDS,
    SETTING_NAMES,
    Campaign,
    Task,
    campaign_schema,
    example_map_path,
    expand,
    load_campaign,
    noise_label,
    walk_settings,
)
from visiwalk.campaign_summary import (
    HIGHER_IS_BETTER,
    STATUSES,
    TIMING_PREFIX,
    result_columns,
    summarise_campaign,
    summary_markdown,
    write_table,
)
from visiwalk.errors import InputError, PlanningError, SolverError


def walk_task(task: Task, document: bool = True) -> dict:
    """Run one campaign task (a walk) and return its row: inputs, status, metrics, timings.

    The expected failures of a walk (no path, solver failure, bad input) are
    rows with that status; anything else is a bug and propagates.

    Args:
        task: The run.
        document: Also render the walk JSON, as bytes (``visiwalk.output.json_bytes``),
            into the row's :data:`~visiwalk.campaign_engine.WALK_ENTRY` (None when
            the walk failed): the worker serialises it, not the command collecting rows.
    """
    from visiwalk.output import json_bytes
    from visiwalk.pipeline import walk

    started = time.perf_counter()
    row = task.describe()
    world = worker_map(task.map_path)
    query = world.query(task.query)
    settings = task.walk_settings()
    data = None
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
        if document:
            data = json_bytes(result.to_json())
    row[TASK_WALL] = time.perf_counter() - started
    if document:
        row[WALK_ENTRY] = data
    return row


def run_campaign(campaign: Campaign, directory: str | os.PathLike, *, scheduler: str | None = None,
                 workers: int | None = None,
                 on_result: Callable[[dict, int, int], None] | None = None,
                 cluster: Cluster | InProcess | None = None) -> RunReport:
    """Run a campaign and write its table and summary.

    Writes ``DIR/rows/*.json`` (one per finished run, as they finish),
    ``DIR/walks/*.json`` (if the campaign asks), ``DIR/runs.parquet``,
    ``DIR/summary.json`` and ``DIR/summary.md``. ``cluster``: an entered
    runner of :func:`open_cluster` to use instead of ``scheduler`` / ``workers``.

    Returns:
        The :class:`RunReport` of :func:`run_tasks`.
    """
    directory = Path(directory)
    function = walk_task if campaign.walks else functools.partial(walk_task, document=False)
    report = run_tasks(campaign.tasks, directory, function=function, scheduler=scheduler, workers=workers,
                       walks=campaign.walks, on_result=on_result, cluster=cluster)
    write_table(report.rows, directory / "runs.parquet")
    summary = summarise_campaign(campaign, report.rows)
    from visiwalk.output import json_bytes, write_files

    write_files([(directory / "summary.json", json_bytes(summary)),
                 (directory / "summary.md", summary_markdown(summary).encode())])
    return report


__all__ = ["HIGHER_IS_BETTER", "NOISE_KINDS", "SETTING_NAMES", "STATUSES", "TIMING_PREFIX", "WALK_ENTRY",
           "Campaign", "Cluster", "InProcess", "RunReport", "Task", "campaign_schema", "default_workers",
           "example_map_path", "expand", "finish_closing", "finished_rows", "load_campaign", "noise_label",
           "open_cluster", "result_columns", "row_path", "run_campaign", "run_tasks", "summarise_campaign",
           "summary_markdown", "walk_settings", "walk_task", "worker_map", "write_table"]
