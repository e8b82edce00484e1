"""The lens scene of the planner tests: two range-limited landmarks whose free spaces meet in a lens.

A (-3, 3) and B (3, 3), range 0.5 m to 5 m, in the bounds [-6, 6] x [-2, 8], robot radius 0.2 m:
the lens is x^2 + (y - 3)^2 <= 16, |x| small; seen from a lens point the two landmarks are 74 to
180 degrees apart (74 at its tips (0, -1), (0, 7)).
"""

from __future__ import annotations

from visiwalk.maps import Map

A, B = (-3.0, 3.0), (3.0, 3.0)


def lens_map(fov_deg: float = 45.0, landmarks=(), obstacles=()) -> Map:
    """The lens scene with half-angle ``fov_deg``, further ``landmarks`` (name, position, range_max;
    range_min 0.5 m) after A and B, and ``obstacles`` (map-file obstacle specs)."""
    specs = [{"name": "A", "position": list(A), "range_min": 0.5, "range_max": 5.0},
             {"name": "B", "position": list(B), "range_min": 0.5, "range_max": 5.0}]
    specs += [{"name": name, "position": list(xy), "range_min": 0.5, "range_max": reach}
              for name, xy, reach in landmarks]
    return Map.from_dict({"schema_version": 1, "bounds": [-6.0, -2.0, 6.0, 8.0], "robot": {"radius": 0.2},
                          "sensor": {"fov_half_angle_deg": fov_deg}, "landmarks": specs,
                          "obstacles": list(obstacles)})
