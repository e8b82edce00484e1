"""Synthesis benchmark: one optimal_path call, the vectorised synthesis, a 300 x 300 field.

Targets (issue 3): a 300 x 300 heading field in <= 1 s; one ``optimal_path``
call <= 50 µs median.

Run: python benchmarks/synthesis.py
"""

from __future__ import annotations

import math
import statistics
import time

import numpy as np
from timing import median_seconds

from visiwalk.maps.types import FOV
from visiwalk.planner.field import HeadingField
from visiwalk.planner.optimal_path import optimal_path
from visiwalk.planner.synthesis import synthesize

GOAL = (-3.0, 0.0, 0.0)
FIELD_TARGET_S = 1.0
PATH_TARGET_S = 50e-6


def main() -> None:
    rng = np.random.default_rng(0)
    starts = [tuple(point) for point in rng.uniform(-6.0, 6.0, (20_000, 2))]
    print("visiwalk synthesis benchmark (medians)")
    for degrees in (30.0, 45.0, 60.0):
        fov = FOV.symmetric(math.radians(degrees))
        samples = []
        for start in starts:
            begin = time.perf_counter()
            optimal_path(start, GOAL[:2], fov)
            samples.append(time.perf_counter() - begin)
        path_median = statistics.median(samples)
        points = np.asarray(starts)
        vectorised = median_seconds(lambda fov=fov, points=points: synthesize(points, GOAL[:2], fov), 7)
        extent = (-6.0, -6.0 + 299 * 0.02, -3.0, -3.0 + 299 * 0.02)
        field = HeadingField.compute(goal=GOAL, fov=fov, extent=extent, resolution=0.02)
        assert field.shape == (300, 300)
        field_median = median_seconds(
            lambda fov=fov, extent=extent: HeadingField.compute(goal=GOAL, fov=fov, extent=extent,
                                                                resolution=0.02), 7)
        print(f"phi = {degrees:g} deg")
        print(f"  optimal_path, one call        {path_median * 1e6:8.1f} µs   "
              f"(target {PATH_TARGET_S * 1e6:.0f} µs, ratio {path_median / PATH_TARGET_S:.2f}; "
              f"p90 {np.percentile(samples, 90) * 1e6:.1f} µs)")
        print(f"  synthesize, 20000 starts      {vectorised * 1e3:8.1f} ms   "
              f"({vectorised / len(starts) * 1e6:.2f} µs per start)")
        print(f"  HeadingField 300 x 300        {field_median * 1e3:8.1f} ms   "
              f"(target {FIELD_TARGET_S * 1e3:.0f} ms, ratio {field_median / FIELD_TARGET_S:.2f})")


if __name__ == "__main__":
    main()
