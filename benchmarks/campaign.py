"""Campaign and paper benchmark: 1 vs 2 Dask workers, and `visiwalk paper` vs one `visiwalk walk`.

Targets (issue 13), printed as the ratios they name: a campaign on 2 workers
>= 1.8 x faster than on 1, with identical results; `visiwalk paper --seeds 20`
(the command as a user types it: one worker per CPU) wall time <= 5 x one
`visiwalk walk maps/examples/garcia2013.yaml --query paper`; the first walk in
a fresh cache (compiled QP code and heading fields) vs a warm one. Also shown:
the paper in this process (`--workers 1`) and the CPU time of each command.

Everything runs in one invocation (ratios from one run), in a private
cache folder under the system temporary folder; every configuration
(the campaign's settings, the paper's) is warmed untimed before the timed
runs (the first walk with ``VISIWALK_COMPILE=foreground``, so the compiled
QP code is in the cache). The fresh-cache walk runs once per repetition,
each time in a new empty cache folder, interleaved with the warm walks
(``benchmarks/cold_start.py`` breaks the fresh walk down further). Every time
is a whole command (interpreter start and, for campaigns, the cluster start
included).

Other processes on the machine distort every time; both sides of each ratio
are measured in the same run, interleaved, and the load average is printed.

Run: python benchmarks/campaign.py [--seeds N] [--repeat N] [--no-paper]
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
    """Wall time of one command, s; its CPU time (waited children included) is kept in CPU[name].

    Dask workers forked by multiprocessing's fork server are not children of
    the command: their CPU time is not in it (only ``--workers 1`` runs count whole).
    """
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
    load_before = os.getloadavg()
    scratch = Path(tempfile.mkdtemp(prefix="visiwalk-bench-"))
    env = dict(os.environ, VISIWALK_CACHE_DIR=str(scratch / "cache"))
    try:
        spec = scratch / "spec.yaml"
        spec.write_text(SPEC.format(seeds=options.seeds))
        walk = ["walk", str(ROOT / "maps" / "examples" / "garcia2013.yaml"), "--query", "paper", "--quiet",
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
            for name, extra in () if options.no_paper else (("paper", []), ("paper-1", ["--workers", "1"])):
                samples[name].append(timed(["paper", "-o", str(scratch / name), "--force", "--quiet",
                                            "--seeds", "20", *extra], env, name))
        median = {name: statistics.median(values) for name, values in samples.items() if values}
        cpu = {name: statistics.median(values) for name, values in CPU.items()}
        same = results(scratch / "campaign-1") == results(scratch / "campaign-2")
        tables = [scratch / name / "metrics.md" for name in ("paper", "paper-1")]
        paper_same = None if options.no_paper else tables[0].read_text() == tables[1].read_text()
        runs = len(results(scratch / "campaign-1"))
        load = os.getloadavg()
        print(f"visiwalk campaign / paper benchmark (medians of {options.repeat}; load average "
              f"{load_before[0]:.2f} before, {load[0]:.2f} / {load[1]:.2f} / {load[2]:.2f} after, "
              f"on {os.cpu_count()} CPUs)")
        print(f"  one walk (garcia2013 paper), warm cache     {median['walk']:7.2f} s")
        print(f"  one walk, fresh cache (first walk)          {median['fresh']:7.2f} s   "
              f"ratio {median['fresh'] / median['walk']:.2f} (target <= 1.5)")
        print(f"  campaign, {runs} walks, --workers 1           {median['1']:7.2f} s")
        print(f"  campaign, {runs} walks, --workers 2           {median['2']:7.2f} s   "
              f"speed-up {median['1'] / median['2']:.2f} (target >= 1.8); identical results: {same}")
        print(f"  CPU time (command, without fork-server workers): walk {cpu['walk']:.2f} s, "
              f"campaign 1 worker {cpu['1']:.2f} s, "
              f"2 workers {cpu['2']:.2f} s"
              + ("" if options.no_paper else f", paper {cpu['paper']:.2f} s, paper in process "
                                             f"{cpu['paper-1']:.2f} s"))
        if not options.no_paper:
            print(f"  paper --seeds 20 (one worker per CPU)       {median['paper']:7.2f} s   "
                  f"{median['paper'] / median['walk']:.1f} x one walk (target <= 5)")
            print(f"  paper --seeds 20 --workers 1 (in process)   {median['paper-1']:7.2f} s   "
                  f"{median['paper-1'] / median['walk']:.1f} x one walk; 2 workers speed-up "
                  f"{median['paper-1'] / median['paper']:.2f}; identical tables: {paper_same}")
        print(json.dumps({"medians_s": median, "cpu_s": cpu, "identical": same,
                          "paper_identical": paper_same, "load_before": load_before, "load_after": load}))
    finally:
        shutil.rmtree(scratch, ignore_errors=True)


if __name__ == "__main__":
    main()
