"""Whole-body check speed: IK time per sample (median over samples and runs) on MPC walks.

    python benchmarks/wholebody.py [--robots biped talos] [--repeat 3]

Walks: a 10 s forward walk with a slight turn and a 6 s turn on the spot
(``visiwalk pg``, HRP-2 parameters). Prints per robot
and walk: samples, median and mean IK time per sample, mean
iterations, whole check time, and the largest task residual of the feasible samples.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import tempfile
from pathlib import Path

import numpy as np

from visiwalk.cli.main import main as visiwalk
from visiwalk.wholebody import check_walk, load_profile, robot_data


def pg_walk(vx: float, wz: float, duration: float) -> dict:
    """A constant-reference MPC walk through ``visiwalk pg`` (HRP-2 parameters)."""
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "walk.json"
        with contextlib.redirect_stdout(io.StringIO()):  # the command's summary line
            visiwalk(["--quiet", "pg", "--vref", str(vx), "0", str(wz), "--duration", str(duration),
                      "-o", str(path)])
        return json.loads(path.read_text())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", nargs="+", default=["biped", "talos"])
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    walks = {"forward 0.2 m/s, 0.1 rad/s": pg_walk(0.2, 0.1, 10.0),
             "turn 0.1 m/s, 0.4 rad/s": pg_walk(0.1, 0.4, 6.0)}
    print(f"{'robot':8} {'walk':28} {'samples':>7} {'median ms':>9} {'mean ms':>7} {'iter':>5} "
          f"{'check ms':>8} {'residual':>9} {'infeasible':>10}")
    for name in args.robots:
        if name == "talos" and robot_data.robots_folder() is None:
            print("talos: example-robot-data not installed, skipped")
            continue
        for label, walk in walks.items():
            profile = load_profile(name, walk["parameters"])
            profile.model()
            per_sample, totals = [], []
            for _ in range(args.repeat):
                report = check_walk(walk, profile)
                per_sample.append(report.timings["per_sample_median_s"])
                totals.append(report.timings["total_s"])
            mean = report.timings["ik_s"] / report.samples
            residual = max(value for value in report.max_residual.values() if value is not None)
            print(f"{name:8} {label:28} {report.samples:7d} {1e3 * np.median(per_sample):9.3f} "
                  f"{1e3 * mean:7.3f} {report.timings['iterations_mean']:5.2f} "
                  f"{1e3 * np.median(totals):8.1f} {residual:9.1e} {report.infeasible_samples:10d}")


if __name__ == "__main__":
    main()
