"""Soles on obstacles and CoM clearance over seeded random maps and the shipped maps' queries.

Every walk is checked independently (``tests/walk_checks.py``: shapely soles
from the footsteps against the obstacles rebuilt from the map document, CoM
distance minus the robot radius). Random scenes come from
``tests/random_maps.py`` (seeds ``3000 + i``); scenes the planner cannot
solve are skipped and counted. The noisy walks use the paper's noise (0.2 m,
10°) with the scene index as the noise seed. Also reported: softened
position-QP solves, walks that reached the goal, median MPC iteration time.

Usage:
    python benchmarks/obstacles.py random [--walks 40] [--noise] [--no-avoid]
    python benchmarks/obstacles.py shipped [--seeds 20] [--no-avoid] [--maps office ...]
Last line: ``sole_hits <n> walks <n> min_com_clearance_m <value>``.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

from random_maps import random_scene  # noqa: E402
from walk_checks import check_walk  # noqa: E402

from visiwalk.errors import PlanningError  # noqa: E402
from visiwalk.maps import Map, Pose2D, load_map  # noqa: E402
from visiwalk.maps.io import parse_document  # noqa: E402
from visiwalk.pipeline import WalkSettings, walk  # noqa: E402

#: Obstacles placed near the start-goal segment of every random scene.
ACROSS = 3

#: Obstacle types the oracle rebuilds itself.
PRIMITIVES = ("rectangle", "polygon", "circle")

#: The paper's localisation noise.
NOISE_XY, NOISE_YAW = 0.2, math.radians(10.0)


def walk_document(outcome) -> dict:
    """The parts of a walk JSON the checks read, from a :class:`visiwalk.pipeline.Walk`."""
    steps = [{"index": step.index, "x": step.pose.x, "y": step.pose.y, "yaw": step.pose.yaw}
             for step in outcome.result.footsteps]
    return {"footsteps": steps, "com": np.asarray(outcome.result.com).tolist()}


def run_one(world: Map, document: dict, start: Pose2D, goal: Pose2D, settings: WalkSettings,
            label: str, rows: list[dict]) -> bool:
    """Walk, check, print and append one row; False (nothing appended) when there is no plan."""
    started = time.perf_counter()
    try:
        outcome = walk(world, start, goal, settings)
    except PlanningError:
        return False
    derived = any(spec["type"] not in PRIMITIVES for spec in document.get("obstacles", []))
    # a mesh slice or a grid's polygons come from the loaded map (the oracle rebuilds primitives only)
    polygons = [obstacle.polygon for obstacle in world.obstacles] if derived else None
    report = check_walk(walk_document(outcome), document, polygons)
    records = outcome.result.iterations
    row = {
        "sole_hits": len(report.sole_hits),
        "clearance": report.com_clearance_m,
        "softened_position": sum(record.position.softened for record in records),
        "reached": bool(outcome.result.stats.reached),
        "iteration_median_s": float(np.median([record.total_time for record in records])),
        "seconds": time.perf_counter() - started,
    }
    print(f"{label}: {row}", flush=True)
    rows.append(row)
    return True


def summarise(rows: list[dict], skipped: int) -> None:
    hits = sum(row["sole_hits"] for row in rows)
    walks_hit = sum(row["sole_hits"] > 0 for row in rows)
    clearance = min((row["clearance"] for row in rows), default=math.inf)
    negative = sum(row["clearance"] < 0.0 for row in rows)
    softened = [row["softened_position"] for row in rows]
    reached = sum(row["reached"] for row in rows)
    print(f"walks {len(rows)} (skipped, no plan: {skipped}); walks with a sole on an obstacle {walks_hit}"
          f" ({hits} soles); walks with CoM clearance < 0: {negative}; reached {reached}")
    if rows:
        print(f"softened position solves per walk: median {np.median(softened):.0f}, max {max(softened)};"
              f" median iteration {np.median([r['iteration_median_s'] for r in rows]) * 1e6:.0f} us;"
              f" wall {sum(r['seconds'] for r in rows):.0f} s")
    print(f"sole_hits {hits} walks {len(rows)} min_com_clearance_m {clearance:.4f}")


def random_walks(count: int, noise: bool, avoid: bool) -> None:
    rows, skipped, index = [], 0, 0
    while len(rows) < count and index < 10 * count:
        scene = random_scene(3000 + index, across=ACROSS)
        index += 1
        if scene is None:
            skipped += 1
            continue
        world = Map.from_dict(scene.document)
        settings = WalkSettings(seed=index, noise_xy=NOISE_XY if noise else 0.0,
                                noise_yaw=NOISE_YAW if noise else 0.0, avoid_obstacles=avoid,
                                roadmap_size=800)
        if not run_one(world, scene.document, Pose2D(*scene.start), Pose2D(*scene.goal), settings,
                       f"scene {scene.seed}", rows):
            skipped += 1
    summarise(rows, skipped)


def shipped_walks(seeds: int, avoid: bool, maps: list[str] | None = None) -> None:
    rows, skipped = [], 0
    for path in sorted((ROOT / "maps" / "examples").glob("*.yaml")):
        if maps and path.stem not in maps:
            continue
        world = load_map(path)
        document = parse_document(path.read_text(), str(path))
        for query in world.queries:
            if not query.reachable:
                continue
            for seed in range(seeds):
                settings = WalkSettings(seed=seed, noise_xy=NOISE_XY, noise_yaw=NOISE_YAW,
                                        avoid_obstacles=avoid)
                if not run_one(world, document, query.start, query.goal, settings,
                               f"{path.stem}/{query.name} seed {seed}", rows):
                    skipped += 1
    summarise(rows, skipped)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("kind", choices=("random", "shipped"))
    parser.add_argument("--walks", type=int, default=40)
    parser.add_argument("--seeds", type=int, default=20)
    parser.add_argument("--noise", action="store_true")
    parser.add_argument("--no-avoid", action="store_true")
    parser.add_argument("--maps", nargs="+", help="shipped maps to walk (file stems; default all)")
    arguments = parser.parse_args()
    if arguments.kind == "random":
        random_walks(arguments.walks, arguments.noise, not arguments.no_avoid)
    else:
        shipped_walks(arguments.seeds, not arguments.no_avoid, arguments.maps)


if __name__ == "__main__":
    main()
