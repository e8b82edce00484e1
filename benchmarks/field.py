"""Heading-field benchmark: scaling with the grid size and peak memory per node.

Target (issue 13, item 3): a 1000 x 1000 field in <= 12 x the time of a
300 x 300 one over the same extent (11.1 x is exactly linear), and the peak
memory per node halved (446 B/node before the linear-time locus distance and
the blocked evaluation). Also times the previous KD-tree distance to the
rotation locus (sampled at 0.1 x the resolution, one query per node) on the
same grids (one run) for comparison. Runs of the two sizes are interleaved so that
machine load affects both alike; ratios come from one run.

Run: python benchmarks/field.py [--repeat N]
"""

from __future__ import annotations

import argparse
import math
import statistics
import time
import tracemalloc

import numpy as np
from scipy.spatial import cKDTree

from visiwalk.maps.types import FOV, Pose2D
from visiwalk.planner.field import HeadingField
from visiwalk.planner.partition import rotation_locus

GOAL = Pose2D(-3.0, 0.0, 0.0)
EXTENT = (-6.0, 3.0, -4.5, 4.5)
SIZES = (300, 1000)
RATIO_TARGET = 12.0
MEMORY_BEFORE = 446.0  # B/node at peak, commit f318c7f (tracemalloc, 300 x 300)


def compute(size: int, fov: FOV) -> HeadingField:
    return HeadingField.compute(goal=GOAL, fov=fov, extent=EXTENT,
                                resolution=(EXTENT[1] - EXTENT[0]) / (size - 1))


def kdtree_distance(size: int, fov: FOV) -> np.ndarray:
    """The previous implementation: nearest of the locus sampled at 0.1 x the resolution."""
    resolution = (EXTENT[1] - EXTENT[0]) / (size - 1)
    x = EXTENT[0] + resolution * np.arange(size)
    grid_x, grid_y = np.meshgrid(x, EXTENT[2] + resolution * np.arange(size))
    tree = cKDTree(np.concatenate(rotation_locus(GOAL.xy, fov, spacing=0.1 * resolution)))
    return tree.query(np.stack([grid_x.ravel(), grid_y.ravel()], axis=-1))[0]


def interleaved_medians(function, fov: FOV, repeat: int) -> dict[int, float]:
    samples = {size: [] for size in SIZES}
    for _ in range(repeat):
        for size in SIZES:
            start = time.perf_counter()
            function(size, fov)
            samples[size].append(time.perf_counter() - start)
    return {size: statistics.median(values) for size, values in samples.items()}


def peak_bytes_per_node(size: int, fov: FOV) -> float:
    tracemalloc.start()
    compute(size, fov)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return peak / size**2


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=7)
    repeat = parser.parse_args().repeat
    print(f"visiwalk heading-field benchmark (medians of {repeat}, extent {EXTENT} m)")
    for degrees in (30.0, 45.0, 60.0):
        fov = FOV(math.radians(degrees))
        field = interleaved_medians(compute, fov, repeat)
        ratio = field[1000] / field[300]
        print(f"phi = {degrees:g} deg")
        print(f"  field 300^2 {field[300] * 1e3:8.1f} ms   1000^2 {field[1000] * 1e3:8.1f} ms   "
              f"ratio {ratio:5.2f} (target <= {RATIO_TARGET:g}, linear 11.1)")
    fov = FOV(math.radians(45.0))
    tree = interleaved_medians(kdtree_distance, fov, 1)
    print(f"previous KD-tree locus distance alone (phi 45 deg, one run): 300^2 {tree[300] * 1e3:.0f} ms, "
          f"1000^2 {tree[1000] * 1e3:.0f} ms, ratio {tree[1000] / tree[300]:.2f}")
    for size in SIZES:
        peak = peak_bytes_per_node(size, fov)
        print(f"peak memory {size}^2 (tracemalloc): {peak:6.1f} B/node "
              f"({peak / MEMORY_BEFORE:.2f} x the {MEMORY_BEFORE:g} B/node before; "
              f"the field itself keeps 61 B/node)")


if __name__ == "__main__":
    main()
