"""Occupancy-grid import benchmark (issue 14).

Targets: a 1000 x 1000-cell grid imports in <= 2 s and plans like its polygon
original (the same queries solvable, paths within one cell of clearance).

The grid is ``maps/examples/office.yaml`` rasterised (cells touching an
obstacle are occupied) into 12 mm cells over [0, 12] x [-2, 10] m, i.e.
1000 x 1000 cells, written as a map_server PGM + YAML in a temporary folder.
"Import" is ``load_map`` of a visiwalk map using it: read the PGM, classify,
polygonise, simplify, validate. Planning compares, per query and seed, the
global plan on the original and on the grid map; clearance is the distance
of the sampled DDR path to the *original* obstacles minus the robot radius.

Run: python benchmarks/grid.py [--seeds 3]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np
import shapely
import yaml

from visiwalk.errors import NoPathError
from visiwalk.maps import load_map
from visiwalk.maps.grid import map_server_document, rasterize, write_pgm
from visiwalk.planner.global_planner import plan

EXAMPLES = Path(__file__).resolve().parents[1] / "maps" / "examples"
RESOLUTION = 0.012


def write_grid_map(folder: Path) -> Path:
    office = load_map(EXAMPLES / "office.yaml")
    shade, origin = rasterize(office.obstacle_geometry, (0.0, -2.0, 12.0, 10.0), RESOLUTION)
    assert shade.shape == (1000, 1000), shade.shape
    (folder / "big.pgm").write_bytes(write_pgm(shade))
    (folder / "big.yaml").write_text(yaml.safe_dump(map_server_document("big.pgm", RESOLUTION, origin)))
    document = yaml.safe_load((EXAMPLES / "office.yaml").read_text())
    document["obstacles"] = [{"type": "occupancy_grid", "file": "big.yaml"}]
    path = folder / "office_big_grid.yaml"
    path.write_text(yaml.safe_dump(document))
    return path


def clearance(path_xy: np.ndarray, obstacles, radius: float) -> float:
    return float(shapely.distance(obstacles, shapely.points(path_xy)).min() - radius)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--seeds", type=int, default=3)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        map_path = write_grid_map(Path(folder))
        times = []
        for _ in range(5):
            start = time.perf_counter()
            grid_world = load_map(map_path)
            times.append(time.perf_counter() - start)
        start = time.perf_counter()
        grid_world.build_geometry()
        geometry_time = time.perf_counter() - start
    office = load_map(EXAMPLES / "office.yaml").build_geometry()
    polygons = grid_world.obstacles[0].polygon
    vertices = shapely.get_num_coordinates(polygons)
    print(f"1000 x 1000 grid import (read + polygonise + validate): median {np.median(times):.3f} s, "
          f"max {max(times):.3f} s (target <= 2 s); then free-space geometry {geometry_time:.3f} s")
    print(f"  {len(getattr(polygons, 'geoms', [polygons]))} polygons, {vertices} vertices; area "
          f"{polygons.area:.3f} m² vs original {office.obstacle_geometry.area:.3f} m²; Hausdorff "
          f"{shapely.hausdorff_distance(polygons, office.obstacle_geometry):.4f} m "
          f"(cell {RESOLUTION} m)")
    radius = office.robot.radius
    solved = {"polygons": 0, "grid": 0}
    worst = 0.0
    for query in office.queries:
        for seed in range(args.seeds):
            row, values = [], []
            for label, world in (("polygons", office), ("grid", grid_world)):
                try:
                    result = plan(world, query.start, query.goal, seed=seed)
                except NoPathError as error:
                    row.append(f"no path ({error.reason})")
                    continue
                solved[label] += 1
                value = clearance(result.path[:, :2], office.obstacle_geometry, radius)
                values.append(value)
                row.append(f"{result.length:6.2f} m, clearance {value:+.4f} m")
            delta = (values[1] - values[0]) / RESOLUTION if len(values) == 2 else float("nan")
            worst = max(worst, abs(delta))
            print(f"  {query.name:<9} seed {seed}: polygons {row[0]} | grid {row[-1]} | "
                  f"clearance difference {delta:+.2f} cells")
    total = len(office.queries) * args.seeds
    print(f"solved: polygons {solved['polygons']}/{total}, grid {solved['grid']}/{total}; largest clearance "
          f"difference {worst:.2f} cells (clearance to the original obstacles, grid minus polygons)")


if __name__ == "__main__":
    main()
