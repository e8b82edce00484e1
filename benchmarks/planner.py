"""Global planner benchmark: paper scene and office map, medians against the targets.

Targets (issue 4): the paper scene in < 100 ms; the office map in < 1 s
including a 2000-milestone roadmap. "cold" timings load the map file and
build its free-space geometry too; "warm" ones reuse a loaded map (the
planner itself, roadmap included, is always rebuilt: plan() caches nothing).

Run: python benchmarks/planner.py [--repeat N]
"""

from __future__ import annotations

import argparse
from pathlib import Path

from timing import timed_median as median_seconds

from visiwalk.maps import load_map
from visiwalk.planner.global_planner import build_map_roadmap, plan

EXAMPLES = Path(__file__).resolve().parents[1] / "maps" / "examples"


def report(name: str, seconds: float, target: float | None = None, note: str = "") -> None:
    ratio = f"  ({seconds / target:5.2f} x target {target * 1e3:.0f} ms)" if target else ""
    print(f"{name:<44} {seconds * 1e3:9.1f} ms{ratio}  {note}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=7)
    repeat = parser.parse_args().repeat

    paper_file = EXAMPLES / "garcia2013.yaml"
    paper = load_map(paper_file).build_geometry()
    query = paper.query("paper")
    seconds, result = median_seconds(lambda: plan(paper, query.start, query.goal), repeat)
    report("paper scene, warm", seconds, 0.1, f"{result.subsegments[0].word}, {result.length:.3f} m")
    seconds, _ = median_seconds(
        lambda: plan(load_map(paper_file), query.start, query.goal), repeat)
    report("paper scene, cold (load + geometry + plan)", seconds, 0.1)

    office_file = EXAMPLES / "office.yaml"
    office = load_map(office_file).build_geometry()
    seconds, built = median_seconds(lambda: build_map_roadmap(office, 2000, seed=0), repeat)
    report("office roadmap, 2000 milestones", seconds, None,
           f"{built.size} vertices, {len(built.edges)} edges, {built.checked_motions} motions checked")
    for name in ("across", "diagonal"):
        query = office.query(name)
        seconds, result = median_seconds(
            lambda query=query: plan(office, query.start, query.goal, roadmap_size=2000), repeat)
        report(f"office {name}, warm", seconds, 1.0,
               f"{len(result.subsegments)} sub-segments, depth {result.stats.recursion_depth}, "
               f"roadmap {result.stats.roadmap_time * 1e3:.0f} ms")
        seconds, _ = median_seconds(
            lambda query=query: plan(load_map(office_file), query.start, query.goal,
                                     roadmap_size=2000), repeat)
        report(f"office {name}, cold (load + geometry + plan)", seconds, 1.0)

    for path in sorted(EXAMPLES.glob("*.yaml")):
        if path.stem in ("garcia2013", "office"):
            continue
        world = load_map(path).build_geometry()
        for query in world.queries:
            if not query.reachable:
                continue
            seconds, result = median_seconds(
                lambda world=world, query=query: plan(world, query.start, query.goal), repeat)
            report(f"{path.stem} {query.name}, warm", seconds, None,
                   f"{len(result.subsegments)} sub-segments, {result.length:.2f} m")


if __name__ == "__main__":
    main()
