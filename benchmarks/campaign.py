"""Campaign and paper benchmark: 1 vs 2 Dask workers, and `visiwalk paper` vs one `visiwalk walk`.

Targets (issue 13): a campaign on 2 workers >= 1.8 x faster than on 1, with
identical results; `visiwalk paper --seeds 20` wall time <= 5 x one
`visiwalk walk maps/examples/garcia2013.yaml --query paper`; the first walk
in a fresh cache (compiled QP code and heading fields) vs a warm one.

Everything runs in one invocation (ratios from one run), in a private
cache folder under the system temporary folder; every configuration
(the campaign's settings, the paper's) is warmed untimed before the timed
runs (the first walk with ``VISIWALK_COMPILE=foreground``, so the compiled
QP code is in the cache). The fresh-cache walk runs once per repetition,
each time in a new empty cache folder, interleaved with the warm walks
(``benchmarks/cold_start.py`` breaks the fresh walk down further). Every time is a whole command
(interpreter start and, for campaigns, the cluster start included).

Run: python benchmarks/campaign.py [--seeds N] [--repeat N]
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pyarrow.parquet as pq

ROOT = Path(__file__).resolve().parents[1]
SPEC = """
name: benchmark
maps: [garcia2013]
queries: [paper]
noise:
  - {{model: tick, xy: 0.2, yaw_deg: 10}}
seeds: {seeds}
settings:
  lateral: [false, true]
"""


def command() -> list[str]:
    return [sys.executable, "-m", "visiwalk.cli.main"]


CPU: dict[str, list[float]] = {}


def timed(arguments: list[str], env: dict, name: str | None = None) -> float:
    """Wall time of one command, s; its CPU time (children included) is kept in CPU[name]."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    subprocess.run(command() + arguments, check=True, env=env, stdout=subprocess.DEVNULL)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if name is not None:
        CPU.setdefault(name, []).append(after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime)
    return wall


def results(folder: Path) -> list[dict]:
    rows = pq.read_table(folder / "runs.parquet").to_pylist()
    return [{key: value for key, value in row.items() if not key.startswith("timing_")} for row in rows]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=20,
                        help="seeds per setting of the campaign (default 20)")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--no-paper", action="store_true", help="skip the two paper runs")
    options = parser.parse_args()
    scratch = Path(tempfile.mkdtemp(prefix="visiwalk-bench-"))
    env = dict(os.environ, VISIWALK_CACHE_DIR=str(scratch / "cache"))
    try:
        spec = scratch / "spec.yaml"
        spec.write_text(SPEC.format(seeds=options.seeds))
        walk = ["walk", "--example", "garcia2013", "--query", "paper", "--quiet",
                "-o", str(scratch / "w.json")]
        timed(walk, dict(env, VISIWALK_COMPILE="foreground"))  # compiled QP code and field cached
        # Warm every field configuration the timed runs use (the campaign's lateral
        # setting, the paper's settings) untimed, so the 1-worker run, timed first,
        # does not pay for the cache alone (that biased the speed-up superlinear).
        timed(["campaign", str(spec), "-o", str(scratch / "warm"), "--quiet", "--workers", "1"], env)
        if not options.no_paper:
            timed(["paper", "-o", str(scratch / "warm-paper"), "--force", "--quiet", "--seeds", "1"], env)
        samples: dict[str, list[float]] = {"walk": [], "fresh": [], "paper": [], "paper-1": [], "1": [],
                                           "2": []}
        for repetition in range(options.repeat):
            samples["walk"].append(timed(walk, env, "walk"))
            # fresh cache (compiled QP code and field): a new empty folder each time
            fresh_cache = str(scratch / f"fresh-{repetition}")
            samples["fresh"].append(timed(walk, dict(env, VISIWALK_CACHE_DIR=fresh_cache)))
            for workers in ("1", "2"):
                out = scratch / f"campaign-{workers}"
                shutil.rmtree(out, ignore_errors=True)
                samples[workers].append(timed(["campaign", str(spec), "-o", str(out), "--quiet",
                                               "--workers", workers], env, workers))
            for name, extra in () if options.no_paper else (("paper", ["--workers", "2"]), ("paper-1", [])):
                samples[name].append(timed(["paper", "-o", str(scratch / name), "--force", "--quiet",
                                            "--seeds", "20", *extra], env))
        median = {name: statistics.median(values) for name, values in samples.items() if values}
        cpu = {name: statistics.median(values) for name, values in CPU.items()}
        same = results(scratch / "campaign-1") == results(scratch / "campaign-2")
        runs = len(results(scratch / "campaign-1"))
        print(f"visiwalk campaign / paper benchmark (medians of {options.repeat}; "
              f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs)")
        print(f"  one walk (garcia2013 paper), warm cache     {median['walk']:7.2f} s")
        print(f"  one walk, fresh cache (first walk)          {median['fresh']:7.2f} s   "
              f"ratio {median['fresh'] / median['walk']:.2f} (target <= 1.5)")
        print(f"  campaign, {runs} walks, 1 worker             {median['1']:7.2f} s")
        print(f"  campaign, {runs} walks, 2 workers            {median['2']:7.2f} s   "
              f"speed-up {median['1'] / median['2']:.2f} (target >= 1.8); identical results: {same}")
        print(f"  CPU time (all processes): walk {cpu['walk']:.2f} s, campaign 1 worker {cpu['1']:.2f} s, "
              f"2 workers {cpu['2']:.2f} s")
        if not options.no_paper:
            print(f"  paper --seeds 20, 2 workers                 {median['paper']:7.2f} s   "
                  f"{median['paper'] / median['walk']:.1f} x one walk (target <= 5)")
            print(f"  paper --seeds 20, in process (no cluster)   {median['paper-1']:7.2f} s   "
                  f"{median['paper-1'] / median['walk']:.1f} x one walk")
        print(json.dumps({"medians_s": median, "cpu_s": cpu, "identical": same}))
    finally:
        shutil.rmtree(scratch, ignore_errors=True)


if __name__ == "__main__":
    main()
