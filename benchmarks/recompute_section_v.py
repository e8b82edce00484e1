"""Recompute the Section V claim metrics from the walk files of ``visiwalk paper -o DIR``.

An independent check of ``DIR/metrics.json``: this script reads only
``DIR/runs/<experiment>-<seed>.json`` (the walk schema) and re-implements the
definitions of ``core/claim_metrics.py`` (stride-window in-place rotations,
trunk yaw rate statistics, yaw travel near/away from the locus, turn-backs,
heading-reference jumps and error, feet swings) in plain Python, without
importing visiwalk. It prints every mismatch and exits 1 if there is one.

    python benchmarks/recompute_section_v.py DIR
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

WINDOW_S = 1.6
TURN_MIN = 0.2
RADIUS = 0.5
RATE_HIGH = 0.3
RATE_TOLERANCE = 0.01
NEAR_M = 0.4
TURN_BACK = 0.15
JUMP = math.radians(60.0)
ERROR_HIGH = math.radians(30.0)
SWING_LARGE = 0.1
CAP_TOLERANCE = 0.005
INCREMENT_MIN = 0.02


def wrap(angle: float) -> float:
    return math.atan2(math.sin(angle), math.cos(angle))


def unwrap(values: list[float]) -> list[float]:
    out = [values[0]]
    for value in values[1:]:
        out.append(out[-1] + wrap(value - out[-1]))
    return out


def percentile(values: list[float], q: float) -> float:
    """Linear interpolation between closest ranks (numpy's default)."""
    ordered = sorted(values)
    position = (len(ordered) - 1) * q / 100.0
    low = math.floor(position)
    high = min(low + 1, len(ordered) - 1)
    return ordered[low] + (ordered[high] - ordered[low]) * (position - low)


def inside(t: float, span) -> bool:
    return span[0] - 1e-9 <= t <= span[1] + 1e-9


def recompute(walk: dict) -> dict:
    claim = walk["claim_settings"]
    com = walk["com"]
    times = [row[0] for row in com]
    yaw = unwrap([row[1] for row in walk["trunk_yaw"]])
    steps = walk["footsteps"]
    span = (min(s["t_end"] for s in steps[:2]), max(s["t_start"] for s in steps[-2:]))
    span = (span[0], max(span))
    period = sorted(b - a for a, b in zip(times, times[1:], strict=False))[len(times) // 2 - 1]
    lag = max(1, round(WINDOW_S / period))

    # stride-window rotations
    flags = []
    for i in range(len(times) - lag):
        turn = abs(yaw[i + lag] - yaw[i])
        moved = math.hypot(com[i + lag][1] - com[i][1], com[i + lag][2] - com[i][2])
        flags.append(inside(times[i], span) and inside(times[i + lag], span)
                     and turn >= TURN_MIN and moved <= RADIUS * turn)
    episodes, episode_yaw, i = 0, 0.0, 0
    while i < len(flags):
        if flags[i]:
            j = i
            while j + 1 < len(flags) and flags[j + 1]:
                j += 1
            episodes += 1
            episode_yaw += sum(abs(yaw[k + 1] - yaw[k]) for k in range(i, j + lag))
            i = j + 1
        else:
            i += 1

    # yaw rates over the intervals inside the span
    rates, durations, near, away = [], [], 0.0, 0.0
    distance = [row[1] for row in walk["locus_distance"]]
    for k in range(len(times) - 1):
        if not (inside(times[k], span) and inside(times[k + 1], span)):
            continue
        dt = times[k + 1] - times[k]
        rates.append(abs(yaw[k + 1] - yaw[k]) / dt)
        durations.append(dt)
        if distance[k] <= NEAR_M:
            near += abs(yaw[k + 1] - yaw[k])
        else:
            away += abs(yaw[k + 1] - yaw[k])
    limit = claim["trunk_yaw_rate_max"]

    # turn-backs
    values = [y for t, y in zip(times, yaw, strict=True) if inside(t, span)]
    backs, direction = 0, 0
    extremum = low = high = values[0]
    for value in values[1:]:
        if direction == 0:
            low, high = min(low, value), max(high, value)
            if high - value >= TURN_BACK:
                direction, extremum = -1, value
            elif value - low >= TURN_BACK:
                direction, extremum = 1, value
        elif (value - extremum) * direction > 0:
            extremum = value
        elif (extremum - value) * direction >= TURN_BACK:
            direction, extremum, backs = -direction, value, backs + 1

    # heading reference
    reference = walk["heading_reference"]
    trunk = walk["trunk_yaw"]
    jumps = sum(1 for a, b in zip(reference, reference[1:], strict=False)
                if inside(a[0], span) and inside(b[0], span) and abs(wrap(b[1] - a[1])) > JUMP)
    errors, high_time = [], 0.0
    for k in range(min(len(reference), len(trunk) - 1)):
        if inside(reference[k][0], span):
            error = abs(wrap(reference[k][1] - trunk[k + 1][1]))
            errors.append(error)
            if error > ERROR_HIGH:
                high_time += trunk[k + 1][0] - trunk[k][0]

    # feet
    last, swings, signs = {}, [], {"left": [], "right": []}
    for step in steps:
        side = step["side"]
        if side in last:
            increment = wrap(step["yaw"] - last[side])
            swings.append(abs(increment))
            if abs(increment) > INCREMENT_MIN:
                signs[side].append(increment > 0)
        last[side] = step["yaw"]
    cap = claim["swing_cap_rad"]
    reversals = sum(sum(1 for a, b in zip(s, s[1:], strict=False) if a != b) for s in signs.values())

    return {
        "stride_rotations": episodes,
        "stride_rotation_yaw_rad": episode_yaw,
        "yaw_rate_p95_rad_s": percentile(rates, 95) if rates else 0.0,
        "yaw_rate_p99_rad_s": percentile(rates, 99) if rates else 0.0,
        "time_yaw_rate_high_s": sum(d for r, d in zip(rates, durations, strict=True) if r > RATE_HIGH),
        "fraction_at_yaw_rate_limit": (sum(r >= limit - RATE_TOLERANCE for r in rates) / len(rates)
                                       if rates else 0.0),
        "yaw_travel_near_locus_rad": near,
        "yaw_travel_away_rad": away,
        "turn_backs": backs,
        "reference_jumps": jumps,
        "mean_heading_error_rad": sum(errors) / len(errors) if errors else 0.0,
        "time_heading_error_high_s": high_time,
        "swings_large": sum(s > SWING_LARGE for s in swings),
        "fraction_swings_large": sum(s > SWING_LARGE for s in swings) / len(swings) if swings else 0.0,
        "fraction_swings_at_cap": (sum(s >= cap - CAP_TOLERANCE for s in swings) / len(swings)
                                   if swings else 0.0),
        "increment_reversals": reversals,
    }


def compare(folder: Path, tolerance: float = 1e-6) -> list[str]:
    """Mismatches between the recomputed metrics and ``metrics.json`` (empty: all equal)."""
    table = json.loads((folder / "metrics.json").read_text())
    problems = []
    for key, experiment in table["experiments"].items():
        for run in experiment["runs"]:
            walk = json.loads((folder / "runs" / f"{key}-{run['seed']}.json").read_text())
            for name, value in recompute(walk).items():
                reported = run[name]
                if abs(value - reported) > tolerance * max(1.0, abs(reported)):
                    problems.append(f"{key} seed {run['seed']} {name}: recomputed {value!r}, "
                                    f"table {reported!r}")
        for name, summary in experiment["summary"].items():
            values = [run[name] for run in experiment["runs"] if run.get(name) is not None]
            if values and summary.get("mean") is not None:
                mean = sum(values) / len(values)
                if abs(mean - summary["mean"]) > tolerance * max(1.0, abs(mean)):
                    problems.append(f"{key} {name}: mean of runs {mean!r}, summary {summary['mean']!r}")
    return problems


def main(argv: list[str]) -> int:
    if len(argv) != 1:
        print(__doc__)
        return 2
    problems = compare(Path(argv[0]))
    for problem in problems:
        print(problem)
    print("all recomputed metrics equal the table" if not problems else f"{len(problems)} mismatches")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
