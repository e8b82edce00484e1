"""Campaign outputs: the Parquet table of runs and the summary grouped by setting.

:func:`write_table` writes one row per run (settings and metrics);
:func:`summarise_campaign` groups the runs by swept setting with the paired
statistics of :mod:`visiwalk.statistics`, and :func:`summary_markdown`
renders that summary.
"""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from pathlib import Path

from visiwalk.campaign_spec import Campaign, noise_label

#: Columns that measure time spent, not the walk (left out of result comparisons).
TIMING_PREFIX = "timing_"
#: Metrics where a higher value is better (every other metric: lower is better).
HIGHER_IS_BETTER = frozenset({"landmark_in_fov_fraction", "min_clearance_m", "reached",
                              "subsegments_completed"})
#: Row statuses: the walk ran, or one of the expected failures.
STATUSES = ("ok", "no_path", "solver_failure", "bad_input")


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
            value = noise_label(task.noise) if dimension == "noise" else task.settings[dimension]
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


__all__ = ["HIGHER_IS_BETTER", "STATUSES", "TIMING_PREFIX", "result_columns", "summarise_campaign",
           "summary_markdown", "write_table"]
