"""The three experiments of Garcia et al. 2013, Section V (library side of ``visiwalk paper``).

All three start at (0.5, 2.5), keep the landmark at (0, 0) in view and end at
(-3, 0) on the shipped scene ``maps/examples/garcia2013.yaml``:

1. no localisation noise, purely non-holonomic field (paper Fig. 1);
2. localisation noise σ = 0.2 m and 10° on x, y, yaw, non-holonomic (Fig. 4, 5);
3. the same noise, with lateral motion near the locus of in-place rotations
   (Sec. IV, Fig. 6).

Experiments 2 and 3 run over the same seeds (paired). :func:`run_paper` runs
them and returns a :class:`PaperResults` (every walk's metrics, the summaries,
the paper's claim checked, the JSON document and the Markdown table).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from importlib import resources
from pathlib import Path

from visiwalk.maps.io import as_map
from visiwalk.maps.model import Map
from visiwalk.pipeline import Walk, WalkSettings, walk
from visiwalk.statistics import summarise

#: Localisation noise of experiments 2 and 3 (paper Sec. V).
PAPER_NOISE_XY = 0.2
PAPER_NOISE_YAW = math.radians(10.0)

#: Differences below this are ties in the claim check (both metrics are O(1)).
CLAIM_TOLERANCE = 1e-6

#: Metrics reported in the table, with their display names and units.
TABLE_METRICS = (
    ("steps", "steps", ""),
    ("walking_time_s", "walking time", "s"),
    ("path_length_m", "CoM path length", "m"),
    ("in_place_rotations", "in-place rotations", ""),
    ("in_place_rotations_en_route", "in-place rotations en route", ""),
    ("peak_foot_yaw_rate_rad_s", "peak foot yaw rate", "rad/s"),
    ("mean_foot_yaw_rate_rad_s", "mean foot yaw rate", "rad/s"),
    ("foot_yaw_travel_rad", "foot yaw travel", "rad"),
    ("final_position_error_m", "final position error", "m"),
    ("final_yaw_error_rad", "final yaw error", "rad"),
    ("landmark_in_fov_fraction", "landmark in FOV", "fraction"),
    ("min_clearance_m", "min clearance", "m"),
)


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


def experiments() -> tuple[Experiment, ...]:
    """The three experiments of the paper."""
    noise = {"noise_xy": PAPER_NOISE_XY, "noise_yaw": PAPER_NOISE_YAW}
    return (
        Experiment("1-noiseless", "(1) no noise, non-holonomic", WalkSettings(lateral=False), False),
        Experiment("2-noise-nonholonomic", "(2) noise 0.2 m / 10°, non-holonomic",
                   WalkSettings(lateral=False, **noise), True),
        Experiment("3-noise-lateral", "(3) noise 0.2 m / 10°, lateral motion near the locus",
                   WalkSettings(lateral=True, **noise), True),
    )


def claim_check(runs: dict[str, list[dict]]) -> dict:
    """The paper's claim: (3) has fewer in-place rotations and a lower peak foot yaw rate than (2).

    In-place rotations are counted en route (the alignment turns standing at
    the start and at the goal are the same task in both experiments).
    """
    nonholonomic, lateral = runs["2-noise-nonholonomic"], runs["3-noise-lateral"]
    result = {}
    for key in ("in_place_rotations_en_route", "peak_foot_yaw_rate_rad_s"):
        before = summarise([run[key] for run in nonholonomic])["mean"]
        after = summarise([run[key] for run in lateral])["mean"]
        wins = sum(b[key] > a[key] + CLAIM_TOLERANCE for b, a in zip(nonholonomic, lateral, strict=True))
        result[key] = {"experiment_2_mean": before, "experiment_3_mean": after,
                       "lower_in_3": after < before - CLAIM_TOLERANCE, "seeds_where_3_is_lower": wins,
                       "seeds": len(lateral)}
    result["holds"] = all(item["lower_in_3"] for item in result.values())
    travel = "foot_yaw_travel_rad"
    result["supplementary"] = {
        travel: {"experiment_2_mean": summarise([run[travel] for run in nonholonomic])["mean"],
                 "experiment_3_mean": summarise([run[travel] for run in lateral])["mean"],
                 "seeds_where_3_is_lower": sum(b[travel] > a[travel] + CLAIM_TOLERANCE
                                               for b, a in zip(nonholonomic, lateral, strict=True))},
    }
    return result


def _cell(summary: dict, unit: str, noisy: bool) -> str:
    if summary["mean"] is None:
        return "n/a (no obstacles)" if unit == "m" else "n/a"
    digits = 0 if unit == "" and not noisy else 3
    text = f"{summary['mean']:.{digits}f}"
    if noisy:
        text += f" ± {summary['std']:.{max(digits, 2)}f}"
    return text


def markdown_table(summaries: dict[str, dict], chosen: tuple[Experiment, ...], seeds: int,
                   claim: dict) -> str:
    """The metrics table (Markdown), one column per experiment."""
    header = "| metric | " + " | ".join(experiment.title for experiment in chosen) + " |"
    lines = [header, "|---|" + "---|" * len(chosen)]
    for key, name, unit in TABLE_METRICS:
        cells = [_cell(summaries[experiment.key][key], unit, experiment.noisy) for experiment in chosen]
        label = f"{name} ({unit})" if unit and unit != "fraction" else name
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    rotations = claim["in_place_rotations_en_route"]
    travel = claim["supplementary"]["foot_yaw_travel_rad"]
    yaw_rate = claim["peak_foot_yaw_rate_rad_s"]
    lines += [
        "",
        f"Noisy experiments: mean ± sample standard deviation over {seeds} seeds (the same seeds for "
        "(2) and (3)).",
        "",
        "Paper claim, (3) has fewer in-place rotations and a lower peak foot yaw rate than (2): "
        f"**{'holds' if claim['holds'] else 'does not hold'}** here "
        f"(en-route rotations {rotations['experiment_2_mean']:.2f} → {rotations['experiment_3_mean']:.2f}, "
        f"lower in {rotations['seeds_where_3_is_lower']}/{rotations['seeds']} seeds; "
        f"peak foot yaw rate {yaw_rate['experiment_2_mean']:.3f} → "
        f"{yaw_rate['experiment_3_mean']:.3f} rad/s, "
        f"lower in {yaw_rate['seeds_where_3_is_lower']}/{yaw_rate['seeds']} seeds).",
        "",
        f"Supplementary: total foot yaw travel {travel['experiment_2_mean']:.3f} → "
        f"{travel['experiment_3_mean']:.3f} rad, lower in {travel['seeds_where_3_is_lower']}/"
        f"{yaw_rate['seeds']} seeds.",
    ]
    return "\n".join(lines) + "\n"


def paper_map_path() -> Path:
    """Path of the shipped paper scene ``garcia2013.yaml``."""
    return Path(str(resources.files("visiwalk.maps").joinpath("examples/garcia2013.yaml")))


def run_experiments(world: Map, seeds: int,
                    progress: Callable[[], None] | None = None) -> dict[str, list[tuple[int, Walk]]]:
    """Run every experiment; returns, per experiment key, the (seed, walk) pairs."""
    query = world.query("paper")
    walks: dict[str, list[tuple[int, Walk]]] = {}
    for experiment in experiments():
        walks[experiment.key] = []
        for seed in range(seeds if experiment.noisy else 1):
            settings = replace(experiment.settings, seed=seed)
            walks[experiment.key].append((seed, walk(world, query.start, query.goal, settings)))
            if progress is not None:
                progress()
    return walks


@dataclass(frozen=True, eq=False)
class PaperResults:
    """The outcome of the three experiments.

    Attributes:
        map: The scene.
        seeds: Noise seeds of experiments 2 and 3.
        walks: Per experiment key, the (seed, walk) pairs.
        runs: Per experiment key, each walk's metrics with its ``seed``.
        summaries: Per experiment key and table metric, :func:`visiwalk.statistics.summarise` of the runs.
        claim: :func:`claim_check` of the runs.
    """

    map: Map = field(repr=False)
    seeds: int
    walks: dict = field(repr=False)
    runs: dict = field(repr=False)
    summaries: dict = field(repr=False)
    claim: dict

    def to_json(self) -> dict:
        """The ``metrics.json`` document of ``visiwalk paper``."""
        query = self.map.query("paper")
        return {
            "schema_version": 1,
            "scene": {"map": self.map.name, "start": list(query.start.xy), "goal": list(query.goal.xy),
                      "landmark": list(self.map.landmarks[0].position),
                      "fov_half_angle": self.map.sensor.fov_half_angle},
            "seeds": self.seeds,
            "noise": {"sigma_xy": PAPER_NOISE_XY, "sigma_yaw": PAPER_NOISE_YAW},
            "experiments": {
                experiment.key: {"title": experiment.title, "lateral": experiment.settings.lateral,
                                 "noisy": experiment.noisy, "runs": self.runs[experiment.key],
                                 "summary": self.summaries[experiment.key]}
                for experiment in experiments()
            },
            "claim": self.claim,
        }

    def table(self) -> str:
        """The Markdown table of ``metrics.md`` (:func:`markdown_table`)."""
        return markdown_table(self.summaries, experiments(), self.seeds, self.claim)


def run_paper(map_or_path: Map | str | None = None, seeds: int = 20,
              progress: Callable[[], None] | None = None) -> PaperResults:
    """Run the three experiments and check the paper's claim.

    Args:
        map_or_path: The scene (default the shipped ``garcia2013.yaml``); it needs
            a query named ``paper``.
        seeds: Noise seeds of experiments 2 and 3 (the same for both).
        progress: Called after each walk (``1 + 2 * seeds`` walks).

    Returns:
        The :class:`PaperResults`.
    """
    world = as_map(paper_map_path() if map_or_path is None else map_or_path)
    walks = run_experiments(world, seeds, progress)
    runs = {key: [dict(walked.metrics, seed=seed) for seed, walked in pairs] for key, pairs in walks.items()}
    summaries = {key: {metric: summarise([run[metric] for run in items]) for metric, _, _ in TABLE_METRICS}
                 for key, items in runs.items()}
    return PaperResults(world, seeds, walks, runs, summaries, claim_check(runs))
