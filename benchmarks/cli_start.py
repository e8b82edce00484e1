"""Start-up time of ``visiwalk --help`` against a bare ``python -c "import json"``.

Target (issue 9): ``visiwalk --help`` at most 3x the bare interpreter's start-up.
Both commands run as fresh processes, alternately (so a busy machine slows both
alike); the script prints the median wall time of each and their ratio, and
lists any heavy module (scipy, casadi, ompl, shapely, matplotlib, numpy) that
``--help`` imported, which must be none.

    python benchmarks/cli_start.py [--repeat 30]
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import time
from pathlib import Path

HEAVY = ("scipy", "casadi", "ompl", "shapely", "matplotlib", "numpy")


def wall_time(command: list[str]) -> float:
    started = time.perf_counter()
    subprocess.run(command, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - started


def heavy_imports(script: Path) -> list[str]:
    """Heavy top-level modules imported by ``visiwalk --help`` (via ``-X importtime``)."""
    result = subprocess.run([sys.executable, "-X", "importtime", str(script), "--help"],
                            capture_output=True, text=True, check=True)
    names = {line.rsplit("|", 1)[-1].strip().split(".")[0] for line in result.stderr.splitlines()
             if line.startswith("import time:")}
    return sorted(names & set(HEAVY))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=30, help="runs of each command (default 30)")
    args = parser.parse_args()
    script = Path(sys.executable).with_name("visiwalk")
    bare = [sys.executable, "-c", "import json"]
    visiwalk_help = [str(script), "--help"]
    for command in (bare, visiwalk_help):  # warm the file cache
        wall_time(command)
    samples: dict[str, list[float]] = {"bare": [], "help": []}
    for _ in range(args.repeat):
        samples["bare"].append(wall_time(bare))
        samples["help"].append(wall_time(visiwalk_help))
    bare_median = statistics.median(samples["bare"])
    help_median = statistics.median(samples["help"])
    print(f"python -c 'import json'  median {bare_median * 1e3:7.1f} ms over {args.repeat} runs")
    print(f"visiwalk --help          median {help_median * 1e3:7.1f} ms over {args.repeat} runs")
    print(f"ratio {help_median / bare_median:.2f} (target <= 3)")
    print(f"heavy modules imported by --help: {', '.join(heavy_imports(script)) or 'none'}")


if __name__ == "__main__":
    main()
