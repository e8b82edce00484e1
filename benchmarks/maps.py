"""Map geometry benchmark: build time and free-point query throughput.

Targets (issue 2): all free-space geometry of the office map in < 50 ms;
scalar free-point query <= 3 µs; vectorised >= 5 M points/s.

Run: python benchmarks/maps.py
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from timing import median_seconds

from visiwalk.maps import load_map

OFFICE = Path(__file__).resolve().parents[1] / "maps" / "examples" / "office.yaml"


def main() -> None:
    build = median_seconds(lambda: load_map(OFFICE).build_geometry(), 15)
    load_only = median_seconds(lambda: load_map(OFFICE), 15)
    world = load_map(OFFICE).build_geometry()
    rng = np.random.default_rng(0)
    points = rng.uniform([0, 0], [12, 8], (1_000_000, 2))
    scalar_points = [tuple(point) for point in points[:50_000]]

    def scalar_loop():
        for point in scalar_points:
            world.is_free("poster", point)

    scalar = median_seconds(scalar_loop, 5) / len(scalar_points)
    vector = median_seconds(lambda: world.is_free("poster", points), 5)
    print(f"office load (parse + validate)      median {load_only * 1e3:8.2f} ms")
    print(f"office load + all free geometry     median {build * 1e3:8.2f} ms   (target < 50 ms, "
          f"ratio {build / 0.05:.2f})")
    print(f"scalar is_free                      median {scalar * 1e6:8.2f} µs   (target <= 3 µs, "
          f"ratio {scalar / 3e-6:.2f})")
    print(f"vectorised is_free                  median {len(points) / vector / 1e6:8.2f} M points/s "
          f"(target >= 5, ratio {len(points) / vector / 5e6:.2f})")


if __name__ == "__main__":
    main()
