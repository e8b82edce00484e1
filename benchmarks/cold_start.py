"""First walk in a fresh cache vs a warm one (issue 13 target: ratio <= 1.5).

Every sample is the whole command ``visiwalk walk maps/examples/garcia2013.yaml
--query paper`` in a subprocess (interpreter start, imports, plan, field, walk,
output). Cache states, each in its own ``VISIWALK_CACHE_DIR``:

- warm: compiled QP data and the heading field in the cache;
- fresh: an empty cache folder (the default background compile);
- fresh, foreground compile: ``VISIWALK_COMPILE=foreground`` (the behaviour
  before the background compile: the walk waits for the C compiler);
- field only cold: the compiled libraries copied in, no field;
- compile only cold: the field copied in, no library.

The states are interleaved round by round so that every ratio compares
samples taken under the same machine load (medians over the rounds).

Run: python benchmarks/cold_start.py [--rounds N]
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
WALK = ["walk", str(ROOT / "maps" / "examples" / "garcia2013.yaml"), "--query", "paper", "--quiet"]


def timed(cache: Path, output: Path, **env: str) -> float:
    """Wall time of one walk command with ``cache`` as its cache folder, s."""
    environment = {name: value for name, value in os.environ.items() if name != "VISIWALK_COMPILE"}
    environment.update(VISIWALK_CACHE_DIR=str(cache), **env)
    start = time.perf_counter()
    subprocess.run([sys.executable, "-m", "visiwalk.cli.main", *WALK, "-o", str(output)], check=True,
                   env=environment, stdout=subprocess.DEVNULL)
    return time.perf_counter() - start


def uptime() -> str:
    try:
        return subprocess.run(["uptime"], capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "load average " + " ".join(f"{value:.2f}" for value in os.getloadavg())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=5, help="samples of every cache state (default 5)")
    options = parser.parse_args()
    scratch = Path(tempfile.mkdtemp(prefix="visiwalk-cold-"))
    try:
        warm = scratch / "warm"
        timed(warm, scratch / "w.json", VISIWALK_COMPILE="foreground")  # fills the cache, untimed
        libraries = sorted(warm.glob("*.so"))
        states = ("warm", "fresh", "fresh, foreground compile", "field only cold", "compile only cold")
        samples: dict[str, list[float]] = {state: [] for state in states}
        before = uptime()
        for round_ in range(options.rounds):
            for state in states:
                cache = warm if state == "warm" else scratch / f"{round_}-{states.index(state)}"
                if state == "field only cold":
                    cache.mkdir()
                    for library in libraries:
                        shutil.copy2(library, cache / library.name)
                elif state == "compile only cold":
                    shutil.copytree(warm / "fields", cache / "fields")
                extra = {"VISIWALK_COMPILE": "foreground"} if "foreground" in state else {}
                samples[state].append(timed(cache, scratch / "w.json", **extra))
                if cache != warm:
                    shutil.rmtree(cache, ignore_errors=True)
        after = uptime()
        median = {state: statistics.median(values) for state, values in samples.items()}
        print(f"first walk in a fresh cache vs a warm one (garcia2013 --query paper, whole command, "
              f"medians of {options.rounds} interleaved rounds)")
        print(f"  before: {before}")
        print(f"  after:  {after}")
        for state in states:
            ratio = median[state] / median["warm"]
            target = "   (target <= 1.5)" if state == "fresh" else ""
            print(f"  {state:28s} {median[state]:6.2f} s   ratio to warm {ratio:5.2f}{target}")
        print(json.dumps({"medians_s": median, "samples_s": samples,
                          "fresh_over_warm": median["fresh"] / median["warm"]}))
    finally:
        shutil.rmtree(scratch, ignore_errors=True)


if __name__ == "__main__":
    main()
