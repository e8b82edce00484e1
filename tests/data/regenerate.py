"""Regenerate ``walk_regression.npz``: footsteps and CoM of the shipped maps' queries.

The regression test (``tests/test_regression.py``) compares today's ``visiwalk walk``
output with this file exactly (atol 0). Run this script only when a change of the
walk's behaviour is deliberate, and say so in the commit message::

    python tests/data/regenerate.py            # writes tests/data/walk_regression.npz

It runs ``visiwalk walk MAP --query NAME`` (noiseless, default settings) through
the CLI of the installed package for every query of ``maps/examples/*.yaml``
that is reachable, and stores, per query ``<map>/<query>``:

- ``<map>/<query>/footsteps``: ``(n, 6)`` rows ``[side (0 left, 1 right), x, y, yaw, t_start, t_end]``
- ``<map>/<query>/com``: ``(m, 3)`` rows ``[t, x, y]``.
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "maps" / "examples"
OUTPUT = Path(__file__).resolve().parent / "walk_regression.npz"


def shipped_queries() -> list[tuple[Path, str]]:
    """``(map path, query name)`` of every reachable query of the shipped maps."""
    found = []
    for path in sorted(EXAMPLES.glob("*.yaml")):
        document = yaml.safe_load(path.read_text())
        for query in document.get("queries", []) or []:
            if query.get("reachable", True):
                found.append((path, query["name"]))
    return found


def walk_arrays(map_path: Path, query: str) -> dict[str, np.ndarray]:
    """Footsteps and CoM of ``visiwalk walk MAP --query QUERY`` (noiseless, defaults)."""
    with tempfile.TemporaryDirectory() as folder:
        output = Path(folder) / "walk.json"
        done = subprocess.run([sys.executable, "-m", "visiwalk.cli.main", "walk", str(map_path),
                               "--query", query, "--quiet", "-o", str(output)])
        if done.returncode not in (0, 5):  # 5: the walk ran (and wrote its JSON) but missed a promise
            raise RuntimeError(f"visiwalk walk {map_path} --query {query} exited {done.returncode}")
        document = json.loads(output.read_text())
    footsteps = np.array([[0.0 if step["side"] == "left" else 1.0, step["x"], step["y"], step["yaw"],
                           step["t_start"], step["t_end"]] for step in document["footsteps"]])
    return {"footsteps": footsteps, "com": np.array(document["com"], dtype=float)}


def main() -> None:
    """Walk every shipped query and write :data:`OUTPUT`."""
    arrays = {}
    for map_path, query in shipped_queries():
        for name, values in walk_arrays(map_path, query).items():
            arrays[f"{map_path.stem}/{query}/{name}"] = values
        print(f"{map_path.stem}/{query}: {len(arrays[f'{map_path.stem}/{query}/footsteps'])} footsteps")
    np.savez_compressed(OUTPUT, **arrays)
    print(f"wrote {OUTPUT} ({OUTPUT.stat().st_size} bytes)")


if __name__ == "__main__":
    main()
