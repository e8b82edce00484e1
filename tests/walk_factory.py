"""A synthetic walk document (``visiwalk walk``'s layout), cheap to build, for export and viewer tests."""

from __future__ import annotations

import json
import math

import numpy as np

EXAMPLES_GRID_MAP = "office_from_grid.yaml"


def synthetic_walk(map_source: str, duration: float = 8.0, dt: float = 0.1, seed: int = 0) -> dict:
    """A walk from (3, 4.5) heading east, turning slowly, with alternating footsteps every 0.8 s.

    The active landmark switches from door_sign to poster halfway, so the FOV
    test sees both colours.
    """
    rng = np.random.default_rng(seed)
    t = np.round(np.arange(0.0, duration + 1e-9, dt), 9)
    yaw = 0.3 * np.sin(t / duration * math.pi) - 0.2
    speed = 0.18
    x = 3.0 + np.concatenate([[0.0], np.cumsum(speed * dt * np.cos(yaw[:-1]))])
    y = 4.5 + np.concatenate([[0.0], np.cumsum(speed * dt * np.sin(yaw[:-1]))])
    com = np.column_stack([t, x, y])
    cop = np.column_stack([t, x + rng.normal(0, 0.01, len(t)), y + rng.normal(0, 0.01, len(t))])
    footsteps = []
    period = 0.8
    for index in range(int(duration / period) + 1):
        side = "right" if index % 2 == 0 else "left"
        landing = 0.0 if index < 2 else index * period
        k = min(int(round(landing / dt)), len(t) - 1)
        normal = -1.0 if side == "right" else 1.0
        footsteps.append({
            "index": index, "side": side,
            "x": round(float(x[k] - 0.1 * normal * math.sin(yaw[k])), 9),
            "y": round(float(y[k] + 0.1 * normal * math.cos(yaw[k])), 9),
            "yaw": round(float(yaw[k]), 9), "t_start": round(landing, 9),
            "t_end": round(min(landing + (period if index == 0 else 2 * period), duration), 9),
        })
    half = len(t) // 2
    return {
        "schema_version": 1, "frame": "world", "units": {"length": "m", "angle": "rad", "time": "s"},
        "solver": "synthetic", "command": "walk",
        "map": {"name": "office_from_grid", "source": map_source},
        "footsteps": footsteps, "com": com.round(9).tolist(), "cop": cop.round(9).tolist(),
        "trunk_yaw": np.column_stack([t, yaw]).round(9).tolist(),
        "start": {"x": 3.0, "y": 4.5, "yaw": -0.2},
        "goal": {"x": float(x[-1]), "y": float(y[-1]), "yaw": -0.2},
        "subgoals": [{"x": float(x[half]), "y": float(y[half]), "yaw": float(yaw[half])}],
        "segments": [_segment("door_sign", 3.0), _segment("poster", 4.0)],
        "com_segment": [0] * half + [1] * (len(t) - half),
        "metrics": {"steps": len(footsteps), "walking_time_s": duration, "landmark_in_fov_fraction": 0.5},
    }


def _segment(landmark: str, x: float) -> dict:
    return {"landmark": landmark, "word": "S", "length": 1.0, "start": {"x": x, "y": 4.5, "yaw": 0.0},
            "goal": {"x": x + 1.0, "y": 4.5, "yaw": 0.0}}


def write_walk(path, document: dict) -> str:
    path.write_text(json.dumps(document))
    return str(path)
