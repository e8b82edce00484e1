"""Map files: YAML or JSON documents described by a shipped JSON Schema.

Every problem is reported as a :class:`~visiwalk.errors.MapError`
naming the file, the field as a JSON path (``$.obstacles[3].points``) and the
problem. Writing is atomic (temporary file and rename).

Document structure (``schema_version: 1``)::

    name: office
    bounds: [xmin, ymin, xmax, ymax]            # m
    robot: {radius: 0.3, foot_length: 0.2172, ...}
    sensor: {fov_half_angle_deg: 45}            # or fov_half_angle (rad)
    landmarks: [{name: L1, position: [x, y], range_min: 0.5, range_max: 8}]
    obstacles:
      - {type: polygon, points: [[x, y], ...], holes: [[[x, y], ...]]}
      - {type: rectangle, rect: [cx, cy, half_x, half_y], yaw_deg: 30}
      - {type: circle, center: [x, y], radius: r}
      - {type: mesh, file: table.stl, height: 0.5, scale: 1, offset: [x, y], yaw: 0}
      - {type: occupancy_grid, file: grids/office.yaml, unknown: obstacle, tolerance: 0.01}
    queries: [{name: main, start: [x, y, yaw], goal: [x, y, yaw]}]
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import fields
from functools import cache
from importlib import resources
from pathlib import Path

import jsonschema
import numpy as np
import shapely
import yaml
from shapely.geometry import Polygon

from visiwalk.errors import MapError
from visiwalk.maps import geometry
from visiwalk.maps.model import Landmark, Map, Obstacle, Query, RobotSpec, SensorSpec
from visiwalk.maps.types import Pose2D
from visiwalk.output import write_file

SCHEMA_VERSION = 1

#: Grid (m) that mesh cross-section vertices are snapped to before polygonising.
MESH_SNAP = 1e-6

#: Largest magnitude of a number in a map file (coordinates, extents, sizes;
#: m, or degrees, or a scale): beyond it the geometry overflows or loses every
#: centimetre of precision, so such a number is a mistake, not a map.
MAX_MAGNITUDE = 1e5


@cache
def map_schema() -> dict:
    """The JSON Schema of map documents, as shipped in the package."""
    text = resources.files("visiwalk.maps").joinpath("schemas/map.schema.json").read_text()
    return json.loads(text)


#: File suffixes :func:`load_map` reads (lower case).
MAP_SUFFIXES = (".yaml", ".yml", ".json")


def as_map(map_or_path: Map | str | os.PathLike) -> Map:
    """A :class:`Map` as given, or the map file at a path, read and built.

    Every library function that takes a map accepts either.

    Raises:
        MapError: As :func:`load_map`.
    """
    if isinstance(map_or_path, Map):
        return map_or_path
    return load_map(map_or_path).build_geometry()


def load_map(path: str | os.PathLike) -> Map:
    """Read, validate and build a map file (``.yaml``, ``.yml`` or ``.json``).

    Args:
        path: The map file.

    Returns:
        The map, with its geometry not yet built (it is built on first use).

    Raises:
        MapError: Unsupported suffix, missing file, syntax error (with
            line), schema violation, a non-finite number or an inconsistent
            map, with the file and the field named.

    """
    path = Path(path)
    source = str(path)
    if path.suffix.lower() in (".pgm", ".png"):
        raise MapError(source, "$", "an occupancy-grid image, not a map: refer to its map_server YAML "
                       "from a map's obstacles as {type: occupancy_grid, file: GRID.yaml} "
                       "(docs/occupancy-grids.md)")
    if path.suffix.lower() not in MAP_SUFFIXES:
        raise MapError(source, "$", f"unsupported file type {path.suffix or '(none)'!r}, "
                       "use .yaml, .yml or .json")
    if not path.is_file():
        raise MapError(source, "$", "file not found" if not path.exists() else "not a file")
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as error:
        raise MapError(source, "$", f"cannot read file ({error})") from None
    document = parse_document(text, source, suffix=path.suffix.lower())
    return map_from_document(document, source=source, base_dir=path.parent)


def parse_document(text: str, source: str, suffix: str = ".yaml") -> dict:
    """Parse YAML or JSON text into a document, reporting syntax errors with lines."""
    if suffix == ".json":
        try:
            document = json.loads(text)
        except json.JSONDecodeError as error:
            raise MapError(
                source, "$", f"JSON syntax error at line {error.lineno}, column {error.colno}: {error.msg}"
            ) from None
    else:
        try:
            document = yaml.safe_load(text)
        except yaml.MarkedYAMLError as error:
            mark = error.problem_mark or error.context_mark
            where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
            raise MapError(source, "$", f"YAML syntax error{where}: {error.problem}") from None
        except yaml.YAMLError as error:
            raise MapError(source, "$", f"YAML syntax error: {error}") from None
    if not isinstance(document, dict):
        raise MapError(source, "$", "the document must be a mapping with schema_version, bounds, ...")
    return document


def validate_document(document: dict, source: str = "<memory>") -> None:
    """Check a document against the shipped JSON Schema.

    Raises:
        MapError: The most relevant schema violation, with its JSON path.

    """
    validator = jsonschema.Draft202012Validator(map_schema())
    error = jsonschema.exceptions.best_match(validator.iter_errors(document))
    if error is not None:
        raise MapError(source, _json_path(error.absolute_path), _schema_message(error))
    _reject_non_finite(document, "$", source)


def _schema_message(error: jsonschema.ValidationError) -> str:
    if error.validator == "additionalProperties":
        return f"unknown key: {error.message.split('(')[-1].rstrip(')')}"
    if error.validator == "oneOf":
        return "give exactly one of fov_half_angle (rad) or fov_half_angle_deg"
    if error.validator == "not":
        return "give yaw (rad) or yaw_deg, not both"
    return error.message


def _json_path(parts) -> str:
    path = "$"
    for part in parts:
        path += f"[{part}]" if isinstance(part, int) else f".{part}"
    return path


def _reject_non_finite(node, path: str, source: str) -> None:
    """Every number is finite and at most :data:`MAX_MAGNITUDE` in magnitude.

    A landmark's ``range_max`` is the exception: any value above its
    ``range_min``, ``.inf`` meaning unlimited.
    """
    if isinstance(node, bool):
        return
    range_max = path.startswith("$.landmarks[") and path.endswith("].range_max")
    if isinstance(node, float) and not math.isfinite(node):
        if math.isnan(node):
            raise MapError(source, path, "NaN is not a number this file may hold")
        if not (range_max and node > 0):
            raise MapError(source, path, f"must be a finite number, got {node}")
    elif isinstance(node, int | float) and abs(node) > MAX_MAGNITUDE and not range_max:
        raise MapError(source, path, f"{node:g} is beyond the largest supported magnitude {MAX_MAGNITUDE:g}")
    if isinstance(node, dict):
        for key, value in node.items():
            _reject_non_finite(value, f"{path}.{key}", source)
    elif isinstance(node, list):
        for index, value in enumerate(node):
            _reject_non_finite(value, f"{path}[{index}]", source)


def map_from_document(document: dict, source: str = "<memory>", base_dir=None) -> Map:
    """Validate a document and build the :class:`Map` it describes.

    Args:
        document: The parsed file.
        source: Name of the file for error messages.
        base_dir: Folder that mesh paths are relative to (defaults to the
            current folder).

    Raises:
        MapError: As for :func:`load_map`.

    """
    if "schema_version" not in document and {"image", "resolution", "origin"} <= set(document):
        raise MapError(source, "$", "a ROS map_server grid, not a visiwalk map: refer to it from a map's "
                       "obstacles as {type: occupancy_grid, file: ...} (docs/occupancy-grids.md)")
    validate_document(document, source)
    base_dir = Path(base_dir) if base_dir is not None else Path(".")
    bounds = tuple(float(value) for value in document["bounds"])
    if not (bounds[0] < bounds[2] and bounds[1] < bounds[3]):
        raise MapError(source, "$.bounds", "need xmin < xmax and ymin < ymax")
    if max(bounds[2] - bounds[0], bounds[3] - bounds[1]) > MAX_MAGNITUDE:
        raise MapError(source, "$.bounds", f"the map extent must be at most {MAX_MAGNITUDE:g} m")
    robot = _robot(document.get("robot", {}), source)
    sensor = _sensor(document.get("sensor", {}), source)
    bounds_polygon = geometry.bounds_box(bounds)
    obstacles = tuple(
        _obstacle(spec, f"$.obstacles[{index}]", source, base_dir, bounds_polygon)
        for index, spec in enumerate(document.get("obstacles", []))
    )
    union = shapely.union_all([obstacle.polygon for obstacle in obstacles]) if obstacles else None
    landmarks = tuple(
        _landmark(spec, f"$.landmarks[{index}]", source, union)
        for index, spec in enumerate(document["landmarks"])
    )
    _require_unique([lm.name for lm in landmarks], "$.landmarks", "landmark", source)
    queries = tuple(
        _query(spec, f"$.queries[{index}]", source, bounds_polygon)
        for index, spec in enumerate(document.get("queries", []))
    )
    _require_unique([query.name for query in queries], "$.queries", "query", source)
    return Map(
        bounds=bounds,
        obstacles=obstacles,
        landmarks=landmarks,
        robot=robot,
        sensor=sensor,
        queries=queries,
        name=str(document.get("name", Path(source).stem)),
        source=source,
    )


def _require_unique(names, path: str, what: str, source: str) -> None:
    seen = set()
    for index, name in enumerate(names):
        if name in seen:
            raise MapError(source, f"{path}[{index}].name", f"duplicate {what} name {name!r}")
        seen.add(name)


def _robot(spec: dict, source: str) -> RobotSpec:
    values = {}
    for key, value in spec.items():
        if key == "profile":
            if not isinstance(value, str) or not value:
                raise MapError(source, "$.robot.profile", f"must be a profile name or file, got {value!r}")
            values[key] = value
        elif key in ("hip_yaw_min", "hip_yaw_max"):
            if not (-math.pi < value < math.pi) or (value >= 0 if key == "hip_yaw_min" else value <= 0):
                allowed = "(-pi, 0)" if key == "hip_yaw_min" else "(0, pi)"
                raise MapError(source, f"$.robot.{key}", f"must lie in {allowed} rad, got {value}")
            values[key] = float(value)
        elif not value > 0:
            raise MapError(source, f"$.robot.{key}", f"must be a positive finite number, got {value}")
        else:
            values[key] = float(value)
    return RobotSpec(**values, explicit=tuple(sorted(values)))


def _sensor(spec: dict, source: str) -> SensorSpec:
    if not spec:
        return SensorSpec()
    if "fov_half_angle_deg" in spec:
        key, value = "fov_half_angle_deg", math.radians(spec["fov_half_angle_deg"])
        allowed = "(0, 180) degrees"
    else:
        key, value = "fov_half_angle", float(spec["fov_half_angle"])
        allowed = "(0, pi) rad"
    if not 0.0 < value < math.pi:
        raise MapError(source, f"$.sensor.{key}", f"FOV half-angle must be in {allowed}, got {spec[key]}")
    vertical = None
    for key, scale in (("fov_vertical_half_angle_deg", math.pi / 180.0), ("fov_vertical_half_angle", 1.0)):
        if key in spec:
            vertical = float(spec[key]) * scale
            if not 0.0 < vertical < math.pi / 2:
                raise MapError(source, f"$.sensor.{key}", f"vertical half-FOV must be in (0, 90) degrees, "
                               f"got {spec[key]}")
    return SensorSpec(fov_half_angle=value, fov_vertical_half_angle=vertical)


def _obstacle(spec: dict, path: str, source: str, base_dir: Path, bounds_polygon) -> Obstacle:
    kind = spec["type"]
    if kind == "polygon":
        polygon = _polygon(spec, path, source)
    elif kind == "rectangle":
        polygon = _rectangle(spec, path, source)
    elif kind == "circle":
        if not spec["radius"] > 0:
            raise MapError(source, f"{path}.radius", f"must be positive, got {spec['radius']}")
        polygon = geometry.outer_disk(spec["center"], float(spec["radius"]))
    elif kind == "occupancy_grid":
        polygon = _occupancy_grid(spec, path, source, base_dir, bounds_polygon)
    else:
        polygon = _mesh(spec, path, source, base_dir)
    if not bounds_polygon.covers(polygon):
        raise MapError(source, path, f"{kind} obstacle lies (partly) outside the bounds")
    return Obstacle(polygon=polygon, kind=kind, spec=dict(spec))


def _polygon(spec: dict, path: str, source: str) -> Polygon:
    shell = np.asarray(spec["points"], dtype=float)
    holes = [np.asarray(hole, dtype=float) for hole in spec.get("holes", [])]
    for ring, ring_path in [(shell, f"{path}.points")] + [
        (hole, f"{path}.holes[{index}]") for index, hole in enumerate(holes)
    ]:
        if len(np.unique(ring, axis=0)) < 3 or np.linalg.matrix_rank(ring - ring.mean(axis=0), tol=1e-9) < 2:
            raise MapError(source, ring_path, "degenerate ring (fewer than 3 distinct, non-collinear points)")
        if not shapely.LinearRing(ring).is_simple:
            raise MapError(source, ring_path, "self-intersecting ring")
    polygon = Polygon(shell, holes)
    if not polygon.is_valid:
        reason = shapely.is_valid_reason(polygon)
        raise MapError(source, path, f"invalid polygon: {reason}")
    return shapely.geometry.polygon.orient(polygon)


def _rectangle(spec: dict, path: str, source: str) -> Polygon:
    center_x, center_y, half_x, half_y = (float(value) for value in spec["rect"])
    if not (half_x > 0 and half_y > 0):
        raise MapError(source, f"{path}.rect", "half extents must be positive")
    yaw = math.radians(spec["yaw_deg"]) if "yaw_deg" in spec else float(spec.get("yaw", 0.0))
    corners = np.array([[half_x, half_y], [-half_x, half_y], [-half_x, -half_y], [half_x, -half_y]])
    rotation = np.array([[math.cos(yaw), -math.sin(yaw)], [math.sin(yaw), math.cos(yaw)]])
    return Polygon(corners @ rotation.T + [center_x, center_y])


def _mesh(spec: dict, path: str, source: str, base_dir: Path) -> Polygon:
    from visiwalk.maps.mesh import MeshSliceError, slice_mesh_file

    mesh_path = base_dir / spec["file"]
    if not mesh_path.is_file():
        raise MapError(source, f"{path}.file", f"mesh file not found: {mesh_path}")
    numbers = {"height": float(spec["height"]), "scale": float(spec.get("scale", 1.0)),
               "yaw": float(spec.get("yaw", 0.0))}
    offset = tuple(float(value) for value in spec.get("offset", (0.0, 0.0)))
    try:
        return slice_mesh_file(
            mesh_path,
            height=numbers["height"],
            scale=numbers["scale"],
            offset=offset,
            yaw=numbers["yaw"],
            snap=MESH_SNAP,
        )
    except MeshSliceError as error:
        raise MapError(source, f"{path}.file", str(error)) from None


def _occupancy_grid(spec: dict, path: str, source: str, base_dir: Path, bounds_polygon):
    """Obstacles of a map_server grid (``visiwalk.maps.grid``), clipped to the map bounds."""
    from visiwalk.maps.grid import load_occupancy_grid
    from visiwalk.maps.grid_polygons import grid_obstacles

    grid_path = base_dir / spec["file"]
    if not grid_path.is_file():
        raise MapError(source, f"{path}.file", f"occupancy grid YAML not found: {grid_path}")
    grid = load_occupancy_grid(grid_path)
    tolerance = spec.get("tolerance")
    if tolerance is not None and not tolerance >= 0:
        raise MapError(source, f"{path}.tolerance", f"must be >= 0 m, got {tolerance}")
    polygons = grid_obstacles(grid, unknown_is_obstacle=spec.get("unknown", "obstacle") == "obstacle",
                              tolerance=tolerance)
    if polygons.is_empty:
        raise MapError(source, f"{path}.file", "the grid has no obstacle cell")
    return shapely.intersection(polygons, bounds_polygon)


def _landmark(spec: dict, path: str, source: str, obstacle_union) -> Landmark:
    position = tuple(float(value) for value in spec["position"])
    range_min = float(spec.get("range_min", 0.0))
    range_max = float(spec.get("range_max", math.inf))
    if not range_min >= 0:
        raise MapError(source, f"{path}.range_min", f"must be >= 0, got {range_min}")
    if not range_max > range_min:
        raise MapError(source, f"{path}.range_max", f"must exceed range_min ({range_min}), got {range_max}")
    if obstacle_union is not None and obstacle_union.distance(shapely.Point(position)) < 1e-9:
        raise MapError(source, f"{path}.position", f"landmark {spec['name']!r} is inside an obstacle")
    height = spec.get("height")
    if height is not None and not float(height) >= 0:
        raise MapError(source, f"{path}.height", f"must be >= 0 m, got {height}")
    return Landmark(spec["name"], position, range_min, range_max, None if height is None else float(height))


def _query(spec: dict, path: str, source: str, bounds_polygon) -> Query:
    poses = {}
    for key in ("start", "goal"):
        values = [float(value) for value in spec[key]]
        if not bounds_polygon.covers(shapely.Point(values[:2])):
            raise MapError(source, f"{path}.{key}", "pose lies outside the bounds")
        poses[key] = Pose2D(*values)
    return Query(spec["name"], poses["start"], poses["goal"], bool(spec.get("reachable", True)))


# ---------------------------------------------------------------------- dump
def map_to_document(world: Map, target_dir=None) -> dict:
    """The document of a map (inverse of :func:`map_from_document`).

    Args:
        world: The map.
        target_dir: Folder the document will be written to; mesh paths are
            rewritten relative to it so the written file loads again.

    """
    robot_defaults, given = RobotSpec(), world.robot.explicit
    robot = {
        item.name: getattr(world.robot, item.name)
        for item in fields(RobotSpec)
        if item.name != "explicit"
        and (item.name in given or getattr(world.robot, item.name) != getattr(robot_defaults, item.name))
    }
    document = {
        "schema_version": SCHEMA_VERSION,
        "name": world.name,
        "bounds": list(world.bounds),
        "robot": robot,
        "sensor": {"fov_half_angle": world.sensor.fov_half_angle,
                   **({} if world.sensor.fov_vertical_half_angle is None
                      else {"fov_vertical_half_angle": world.sensor.fov_vertical_half_angle})},
        "landmarks": [_landmark_document(landmark) for landmark in world.landmarks],
        "obstacles": [_obstacle_document(obstacle, world, target_dir) for obstacle in world.obstacles],
        "queries": [
            _query_document(query) for query in world.queries
        ],
    }
    if not robot:
        del document["robot"]
    return document


def _landmark_document(landmark: Landmark) -> dict:
    entry = {"name": landmark.name, "position": list(landmark.position), "range_min": landmark.range_min}
    if math.isfinite(landmark.range_max):
        entry["range_max"] = landmark.range_max
    if landmark.height is not None:
        entry["height"] = landmark.height
    return entry


def _query_document(query: Query) -> dict:
    entry = {
        "name": query.name,
        "start": [float(value) for value in query.start.as_array()],
        "goal": [float(value) for value in query.goal.as_array()],
    }
    if not query.reachable:
        entry["reachable"] = False
    return entry


def _obstacle_document(obstacle: Obstacle, world: Map, target_dir) -> dict:
    spec = dict(obstacle.spec)
    if not spec:
        polygon = obstacle.polygon
        return {
            "type": "polygon",
            "points": [list(point) for point in polygon.exterior.coords[:-1]],
            "holes": [[list(point) for point in ring.coords[:-1]] for ring in polygon.interiors],
        }
    if spec["type"] in ("mesh", "occupancy_grid") and target_dir is not None:
        source_dir = Path(world.source).parent if world.source != "<memory>" else Path(".")
        absolute = (source_dir / spec["file"]).resolve()
        spec["file"] = os.path.relpath(absolute, Path(target_dir).resolve())
    return spec


def save_map(world: Map, path: str | os.PathLike) -> None:
    """Write a map as YAML (``.yaml``/``.yml``) or JSON (``.json``), atomically.

    Raises:
        InputError: The folder is missing or the file cannot be written.
    """
    path = Path(path)
    document = map_to_document(world, target_dir=path.parent)
    if path.suffix.lower() == ".json":
        text = json.dumps(document, indent=1, allow_nan=False) + "\n"
    else:
        text = yaml.safe_dump(document, sort_keys=False, default_flow_style=None)
    write_file(path, text.encode("utf-8"))
