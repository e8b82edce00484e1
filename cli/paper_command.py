"""``visiwalk paper``: the three experiments of Garcia et al. 2013, Section V.

All three start at (0.5, 2.5), keep the landmark at (0, 0) in view and end at
(-3, 0) on the shipped scene ``garcia2013.yaml``:

1. no localisation noise, purely non-holonomic field (paper Fig. 1);
2. localisation noise σ = 0.2 m and 10° on x, y, yaw, non-holonomic (Fig. 4, 5);
3. the same noise, with lateral motion near the locus of in-place rotations
   (Sec. IV, Fig. 6).

Experiments 2 and 3 run over the same seeds (paired). Outputs: one top-view
and one velocity figure per experiment (seed 0 for the noisy ones),
``metrics.json`` (every walk and the summaries) and ``metrics.md``.
"""

from __future__ import annotations

import argparse
import math
import statistics
from dataclasses import dataclass, replace

from visiwalk.cli.demo_command import paper_map_path
from visiwalk.cli.folders import add_force_argument, prepare_output_folder
from visiwalk.cli.output import figure_bytes, json_bytes, write_all_atomic
from visiwalk.cli.pipeline import WalkOutcome, WalkSettings, run_walk
from visiwalk.cli.progress import progress_bar
from visiwalk.errors import InputError
from visiwalk.maps import Map, load_map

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


def register(subparsers) -> None:
    """Add the ``paper`` subcommand."""
    parser = subparsers.add_parser(
        "paper",
        help="reproduce the three experiments of Garcia et al. 2013, Section V",
        description=(
            "Run the paper's experiments on the shipped scene (start (0.5, 2.5), landmark (0, 0), "
            "goal (-3, 0)): (1) no noise, (2) noise 0.2 m / 10° non-holonomic, (3) the same noise "
            "with lateral motion. Writes figures, metrics.json and metrics.md."
        ),
        epilog="example:\n  visiwalk paper -o paper --seeds 20",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("-o", "--output", default="visiwalk-paper", metavar="DIR",
                        help="output folder (default ./visiwalk-paper)")
    add_force_argument(parser)
    parser.add_argument("--seeds", type=int, default=20, metavar="N",
                        help="noise seeds for experiments 2 and 3 (default 20)")
    parser.set_defaults(handler=run)


def summarise(values: list) -> dict:
    """Mean, standard deviation (sample, n − 1), min and max of the defined values."""
    defined = [float(value) for value in values if value is not None]
    if not defined:
        return {"mean": None, "std": None, "min": None, "max": None, "count": 0}
    return {
        "mean": statistics.fmean(defined),
        "std": statistics.stdev(defined) if len(defined) > 1 else 0.0,
        "min": min(defined),
        "max": max(defined),
        "count": len(defined),
    }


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


def run_experiments(world: Map, seeds: int, progress=None) -> dict[str, list[tuple[int, WalkOutcome]]]:
    """Run every experiment; returns, per experiment key, the (seed, outcome) pairs."""
    query = world.query("paper")
    outcomes: dict[str, list[tuple[int, WalkOutcome]]] = {}
    for experiment in experiments():
        outcomes[experiment.key] = []
        for seed in range(seeds if experiment.noisy else 1):
            settings = replace(experiment.settings, seed=seed)
            outcomes[experiment.key].append((seed, run_walk(world, query.start, query.goal, settings)))
            if progress is not None:
                progress()
    return outcomes


def run(args: argparse.Namespace) -> int:
    """Run the experiments and write figures and tables."""
    if not 1 <= args.seeds <= 1000:
        raise InputError(f"--seeds must be in [1, 1000], got {args.seeds}")
    output = prepare_output_folder(args.output, force=args.force)
    world = load_map(paper_map_path()).build_geometry()
    chosen = experiments()
    total = 1 + 2 * args.seeds
    with progress_bar(not args.quiet) as bars:
        task = bars.add_task("paper experiments", total=total)
        outcomes = run_experiments(world, args.seeds, lambda: bars.advance(task))
    runs = {key: [dict(outcome.metrics, seed=seed) for seed, outcome in pairs]
            for key, pairs in outcomes.items()}
    summaries = {key: {metric: summarise([run[metric] for run in items]) for metric, _, _ in TABLE_METRICS}
                 for key, items in runs.items()}
    claim = claim_check(runs)
    figures = _figures(world, chosen, outcomes)
    query = world.query("paper")
    document = {
        "schema_version": 1,
        "scene": {"map": world.name, "start": list(query.start.xy), "goal": list(query.goal.xy),
                  "landmark": list(world.landmarks[0].position),
                  "fov_half_angle": world.sensor.fov_half_angle},
        "seeds": args.seeds,
        "noise": {"sigma_xy": PAPER_NOISE_XY, "sigma_yaw": PAPER_NOISE_YAW},
        "experiments": {
            experiment.key: {"title": experiment.title, "lateral": experiment.settings.lateral,
                             "noisy": experiment.noisy, "runs": runs[experiment.key],
                             "summary": summaries[experiment.key]}
            for experiment in chosen
        },
        "claim": claim,
    }
    table = markdown_table(summaries, chosen, args.seeds, claim)
    files = [(output / "metrics.json", json_bytes(document)), (output / "metrics.md", table.encode())]
    files += [(output / name, figure_bytes(figure, output / name)) for figure, name in figures]
    write_all_atomic(files)
    print(table)
    print(f"wrote {output / 'metrics.json'}, {output / 'metrics.md'} and {len(figures)} figures")
    return 0


def _figures(world: Map, chosen: tuple[Experiment, ...], outcomes) -> list:
    from visiwalk.cli.walk_plot import velocity_figure, walk_figure

    figures = []
    for experiment in chosen:
        seed, outcome = outcomes[experiment.key][0]
        title = experiment.title + (f", seed {seed}" if experiment.noisy else "")
        figures.append((walk_figure(world, outcome, title=title, lateral=experiment.settings.lateral),
                        f"{experiment.key}.png"))
        figures.append((velocity_figure(outcome, title=title), f"{experiment.key}-velocities.png"))
    return figures
