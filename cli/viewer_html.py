"""``visiwalk view``: one self-contained HTML file that plays a walk over its map.

Everything is inline: the page's CSS and JavaScript (``cli/viewer/``) and the
walk's data as JSON; a Content-Security-Policy forbids every network access.
The data (:func:`viewer_data`) are the walk's own samples rounded to 0.1 mm
and 1e-4 rad: CoM, trunk yaw, CoP, footsteps, the per-sample "landmark in
view" flag (the ``landmark_in_fov_fraction`` definition) and active landmark,
the planned path (:func:`visiwalk.cli.walk_source.planned_path`), the map's
obstacles and shadows, and the metrics.

The page exposes ``window.visiwalkViewer``: ``state`` (``t``, ``x``, ``y``,
``yaw``, ``in_view``, ``landmark``, ``soles``: what is drawn now), ``setTime(t)``,
``play()``, ``pause()`` and ``frames`` (frames drawn), used by the tests and
the benchmark. The robot pose at time ``t`` is the CoM and trunk yaw
interpolated linearly between samples; the view flag and the active landmark
are those of the last sample at or before ``t``.
"""

from __future__ import annotations

import html
import json
import math
from importlib import resources

import numpy as np

from visiwalk.cli.walk_source import WalkData, foot_size, planned_path

#: Decimal digits kept for lengths (m) and angles (rad).
DIGITS = 4

#: Map geometry is simplified to this tolerance before embedding, m.
MAP_TOLERANCE = 0.002

#: Metrics shown, with their labels.
METRIC_LABELS = {
    "steps": "steps", "walking_time_s": "walking time (s)", "path_length_m": "CoM path length (m)",
    "landmark_in_fov_fraction": "landmark in FOV", "min_clearance_m": "min clearance (m)",
    "final_position_error_m": "final position error (m)", "final_yaw_error_rad": "final yaw error (rad)",
    "in_place_rotations": "in-place rotations", "peak_foot_yaw_rate_rad_s": "peak foot yaw rate (rad/s)",
    "reached": "reached",
}


def _rings(geometry) -> list[list[list[float]]]:
    """Polygons of a shapely geometry as lists of rings (exterior first), rounded."""
    if geometry is None or geometry.is_empty:
        return []
    simplified = geometry.simplify(MAP_TOLERANCE, preserve_topology=True)
    polygons = []
    for polygon in getattr(simplified, "geoms", [simplified]):
        if polygon.geom_type != "Polygon" or polygon.is_empty:
            continue
        rings = [polygon.exterior, *polygon.interiors]
        polygons.append([np.round(np.asarray(ring.coords)[:-1], DIGITS).ravel().tolist() for ring in rings])
    return polygons


def _flat(array) -> list[float]:
    return np.round(np.asarray(array, dtype=float), DIGITS).ravel().tolist()


def viewer_data(walk: WalkData) -> dict:
    """The JSON the page embeds (see the module docstring)."""
    document, world = walk.document, walk.world
    landmark_index = np.full(len(walk.com), -1)
    landmarks = []
    if world is not None:
        names = [item.name for item in world.landmarks]
        landmarks = [{"name": item.name, "x": item.position[0], "y": item.position[1],
                      "range_max": item.range_max if math.isfinite(item.range_max) else None}
                     for item in world.landmarks]
        segments = document.get("segments") or []
        active = document.get("com_segment")
        if segments and active and len(active) == len(walk.com):
            per_segment = np.array([names.index(s["landmark"]) if s.get("landmark") in names else -1
                                    for s in segments])
            landmark_index = per_segment[np.clip(np.asarray(active, dtype=int), 0, len(segments) - 1)]
    robot = world.robot if world is not None else None
    steps = walk.footsteps
    data = {
        "title": (document.get("map") or {}).get("name", "walk"),
        "t": _flat(walk.com[:, 0]),
        "com": _flat(walk.com[:, 1:]),
        "yaw": _flat(walk.trunk_yaw[:, 1]),
        "cop_t": _flat(walk.cop[:, 0]),
        "cop": _flat(walk.cop[:, 1:]),
        "in_view": walk.in_view.astype(int).tolist(),
        "landmark": landmark_index.astype(int).tolist(),
        "footsteps": [[0 if s["side"] == "left" else 1, round(s["x"], DIGITS), round(s["y"], DIGITS),
                       round(s["yaw"], DIGITS), round(s["t_start"], DIGITS), round(s["t_end"], DIGITS)]
                      for s in steps],
        "foot": list(foot_size(document, world)),
        "radius": robot.radius if robot else 0.3,
        "fov": world.sensor.fov_half_angle if world is not None else math.radians(45.0),
        "landmarks": landmarks,
        "metrics": [[label, document.get("metrics", {})[key]] for key, label in METRIC_LABELS.items()
                    if key in (document.get("metrics") or {})],
    }
    if isinstance(document.get("outcome"), str):
        reasons = document.get("outcome_reasons") or []
        data["metrics"].insert(0, ["outcome", document["outcome"] + (f" ({'; '.join(map(str, reasons))})"
                                                                     if reasons else "")])
    planned = planned_path(walk)
    data["plan"] = _flat(planned[:, :2]) if planned is not None else []
    points = [walk.com[:, 1:], walk.cop[:, 1:], np.array([[s["x"], s["y"]] for s in steps])]
    if world is not None:
        data["bounds"] = list(world.bounds)
        data["obstacles"] = _rings(world.obstacle_geometry) if world.obstacles else []
        data["shadows"] = [_rings(world.shadow(index)) for index in range(len(world.landmarks))]
    else:
        everything = np.vstack(points)
        low, high = everything.min(axis=0) - 1.0, everything.max(axis=0) + 1.0
        data["bounds"] = [*low.round(DIGITS).tolist(), *high.round(DIGITS).tolist()]
        data["obstacles"], data["shadows"] = [], []
    return data


def _asset(name: str) -> str:
    return resources.files("visiwalk.cli").joinpath(f"viewer/{name}").read_text(encoding="utf-8")


def viewer_html(walk: WalkData) -> str:
    """The whole page as text."""
    data = json.dumps(viewer_data(walk), separators=(",", ":"), allow_nan=False)
    # "</" cannot end the script element early once escaped.
    data = data.replace("</", "<\\/")
    title = html.escape(f"visiwalk: {(walk.document.get('map') or {}).get('name', 'walk')}")
    return f"""<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta http-equiv="Content-Security-Policy"
      content="default-src 'none'; script-src 'unsafe-inline'; style-src 'unsafe-inline'; img-src data:">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>{title}</title>
<style>
{_asset("viewer.css")}
</style>
</head>
<body>
<header><h1>{title}</h1><span id="legend"></span></header>
<main>
<canvas id="scene" aria-label="top view of the walk"></canvas>
<aside><table id="metrics"><caption>metrics</caption></table>
<p id="status"></p></aside>
</main>
<footer>
<button id="play" type="button">play</button>
<select id="speed" aria-label="playback speed"><option value="1">1x</option><option value="2">2x</option>
<option value="4" selected>4x</option><option value="8">8x</option></select>
<input id="time" type="range" min="0" step="0.01" value="0" aria-label="time (s)">
<output id="clock">0.00 s</output>
</footer>
<script id="walk-data" type="application/json">{data}</script>
<script>
{_asset("viewer.js")}
</script>
</body>
</html>
"""
