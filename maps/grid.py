"""ROS occupancy grids (``map_server`` / ``nav2_map_server`` YAML + PGM/PNG) and their polygons.

A map_server YAML names an image and how to read it::

    image: office.pgm              # relative to the YAML file; PGM (P2/P5) or PNG
    resolution: 0.02              # m per cell
    origin: [0.0, 0.0, 0.0]       # pose of the lower-left pixel's corner: x, y (m), yaw (rad)
    negate: 0
    occupied_thresh: 0.65
    free_thresh: 0.25
    mode: trinary                 # trinary | scale | raw (optional, default trinary)

Pixels become ``nav_msgs/OccupancyGrid`` values as ``nav2_map_server`` does
(``docs/occupancy-grids.md``): shade ``s = pixel / max`` in [0, 1], ``s = 1 - s``
when ``negate``, occupancy ``p = 1 - s``; *trinary*: ``p > occupied_thresh`` →
100, ``p < free_thresh`` → 0, else unknown (-1); *scale*: the same, but the
cells in between get ``round(100 (p - free) / (occupied - free))`` and a
transparent pixel is unknown; *raw*: ``round(255 s)`` when it is at most 100,
else unknown. Row 0 of :attr:`OccupancyGrid.data` is the image's *bottom*
row, as in ROS.

The obstacle cells as polygons: :mod:`visiwalk.maps.grid_polygons`.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import shapely
import yaml

from visiwalk.errors import MapError
from visiwalk.maps.types import Pose2D

#: map_server modes.
MODES = ("trinary", "scale", "raw")

#: Image suffixes read (lower case).
IMAGE_SUFFIXES = (".pgm", ".png")

#: ``nav_msgs/OccupancyGrid`` values.
OCCUPIED, FREE, UNKNOWN = 100, 0, -1

#: Default thresholds (the nav2_map_server defaults).
DEFAULT_OCCUPIED_THRESH = 0.65
DEFAULT_FREE_THRESH = 0.25


@dataclass(frozen=True, eq=False)
class OccupancyGrid:
    """An occupancy grid as ROS publishes it (``nav_msgs/OccupancyGrid``).

    Attributes:
        data: ``int8`` array (height, width): 100 occupied, 0 free, -1 unknown,
            1..99 in-between (scale and raw modes); row 0 is the row at the
            origin (the image's bottom row), column 0 the origin's column.
        resolution: Cell side, m.
        origin: Pose of the corner of cell (0, 0) in the world frame (m, rad);
            the grid's x axis points along ``origin.yaw``.
        mode: ``"trinary"``, ``"scale"`` or ``"raw"``.
        occupied_thresh: Occupancy above which a pixel is occupied.
        free_thresh: Occupancy below which a pixel is free.
        source: The YAML file (for messages).

    """

    data: np.ndarray
    resolution: float
    origin: Pose2D
    mode: str = "trinary"
    occupied_thresh: float = DEFAULT_OCCUPIED_THRESH
    free_thresh: float = DEFAULT_FREE_THRESH
    source: str = "<memory>"

    @property
    def height(self) -> int:
        """Number of rows (cells along the grid's y axis)."""
        return int(self.data.shape[0])

    @property
    def width(self) -> int:
        """Number of columns (cells along the grid's x axis)."""
        return int(self.data.shape[1])

    def obstacle_mask(self, unknown_is_obstacle: bool = True) -> np.ndarray:
        """Boolean (height, width) array of the cells that are obstacles.

        Occupied cells (100) always are; unknown (-1) and in-between (1..99)
        cells are when ``unknown_is_obstacle``. In raw mode a value counts as
        occupied above ``100 occupied_thresh`` and free below ``100 free_thresh``.
        """
        data = self.data.astype(np.int16)
        if self.mode == "raw":
            occupied = data > 100.0 * self.occupied_thresh
            free = (data >= 0) & (data < 100.0 * self.free_thresh)
        else:
            occupied = data == OCCUPIED
            free = data == FREE
        return occupied | (~free & unknown_is_obstacle)

    def grid_to_world(self, points_grid: np.ndarray) -> np.ndarray:
        """World coordinates (m) of points given in cell units (column, row) from the origin corner."""
        points = np.asarray(points_grid, dtype=float) * self.resolution
        cos, sin = math.cos(self.origin.yaw), math.sin(self.origin.yaw)
        x = self.origin.x + cos * points[..., 0] - sin * points[..., 1]
        y = self.origin.y + sin * points[..., 0] + cos * points[..., 1]
        return np.stack([x, y], axis=-1)

    def extent(self) -> tuple[float, float, float, float]:
        """Axis-aligned bounds ``(xmin, ymin, xmax, ymax)`` of the whole grid, m."""
        corners = self.grid_to_world(np.array([[0, 0], [self.width, 0], [self.width, self.height],
                                               [0, self.height]]))
        return (*corners.min(axis=0).tolist(), *corners.max(axis=0).tolist())


# ---------------------------------------------------------------------- reading
def load_occupancy_grid(path: str | os.PathLike) -> OccupancyGrid:
    """Read a map_server YAML and its image.

    Args:
        path: The YAML file.

    Raises:
        MapError: Missing or unreadable file, a missing or wrong field, or an
            unreadable image, naming the file and the field.

    """
    path = Path(path)
    source = str(path)
    if not path.is_file():
        raise MapError(source, "$", "occupancy grid YAML not found")
    try:
        document = yaml.safe_load(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as error:
        raise MapError(source, "$", f"cannot read map_server YAML ({_first_line(error)})") from None
    if not isinstance(document, dict):
        raise MapError(source, "$", "a map_server YAML is a mapping with image, resolution, origin, ...")
    for key in ("image", "resolution", "origin"):
        if key not in document:
            raise MapError(source, f"$.{key}", "required map_server key missing (is this a map_server YAML?)")
    unknown = sorted(set(document) - {"image", "resolution", "origin", "negate", "occupied_thresh",
                                      "free_thresh", "mode"})
    if unknown:
        raise MapError(source, f"$.{unknown[0]}", "unknown map_server key")
    resolution = _number(document["resolution"], source, "$.resolution")
    if not resolution > 0:
        raise MapError(source, "$.resolution", f"must be a positive number of m per cell, got {resolution}")
    origin = document["origin"]
    if not (isinstance(origin, list) and len(origin) == 3):
        raise MapError(source, "$.origin", "must be [x, y, yaw] (m, m, rad)")
    origin = Pose2D(*(_number(value, source, f"$.origin[{index}]") for index, value in enumerate(origin)))
    negate = document.get("negate", 0)
    if negate not in (0, 1, True, False):
        raise MapError(source, "$.negate", f"must be 0 or 1, got {negate!r}")
    occupied = _number(document.get("occupied_thresh", DEFAULT_OCCUPIED_THRESH), source, "$.occupied_thresh")
    free = _number(document.get("free_thresh", DEFAULT_FREE_THRESH), source, "$.free_thresh")
    if not 0.0 <= free <= 1.0:
        raise MapError(source, "$.free_thresh", f"must be in [0, 1], got {free}")
    if not free < occupied <= 1.0:
        raise MapError(source, "$.occupied_thresh", f"must be in (free_thresh = {free}, 1], got {occupied}")
    mode = document.get("mode", "trinary")
    if mode not in MODES:
        raise MapError(source, "$.mode", f"must be one of {', '.join(MODES)}, got {mode!r}")
    if not isinstance(document["image"], str) or not document["image"]:
        raise MapError(source, "$.image", "must be the image file name")
    image_path = path.parent / document["image"]
    shade, alpha = read_image(image_path, source)
    data = occupancy_values(shade, alpha, mode=mode, negate=bool(negate), occupied_thresh=occupied,
                            free_thresh=free)
    return OccupancyGrid(data=data, resolution=resolution, origin=origin, mode=mode,
                         occupied_thresh=occupied, free_thresh=free, source=source)


def _number(value, source: str, field: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise MapError(source, field, f"must be a finite number, got {value!r}")
    return float(value)


def _first_line(error: Exception) -> str:
    return str(error).strip().splitlines()[0] if str(error).strip() else type(error).__name__


def occupancy_values(shade: np.ndarray, alpha: np.ndarray | None, mode: str, negate: bool,
                     occupied_thresh: float, free_thresh: float) -> np.ndarray:
    """``nav_msgs/OccupancyGrid`` values of an image (see the module docstring).

    Args:
        shade: Grey levels in [0, 1], image rows top to bottom.
        alpha: Opacity in [0, 1] (same shape) or None.
        mode: ``"trinary"``, ``"scale"`` or ``"raw"``.
        negate: Invert the shades first.
        occupied_thresh: Occupancy above which a cell is occupied.
        free_thresh: Occupancy below which a cell is free.

    Returns:
        ``int8`` array with row 0 the image's bottom row.

    """
    shade = np.asarray(shade, dtype=float)
    if negate:
        shade = 1.0 - shade
    if mode == "raw":
        value = np.rint(shade * 255.0)
        data = np.where(value <= 100, value, UNKNOWN)
    else:
        occupancy = 1.0 - shade
        data = np.full(shade.shape, UNKNOWN, dtype=float)
        if mode == "scale":
            between = np.rint(100.0 * (occupancy - free_thresh) / (occupied_thresh - free_thresh))
            data = np.clip(between, 0, 100)
            if alpha is not None:
                data = np.where(alpha < 1.0, UNKNOWN, data)
        data = np.where(occupancy > occupied_thresh, OCCUPIED, data)
        data = np.where(occupancy < free_thresh, FREE, data)
    return np.ascontiguousarray(data[::-1].astype(np.int8))


def read_image(path: Path, source: str) -> tuple[np.ndarray, np.ndarray | None]:
    """Grey levels in [0, 1] and opacity (or None) of a PGM (P2/P5) or PNG image.

    Colour pixels are averaged over their channels (as map_server does).

    Raises:
        MapError: Missing, unsupported or corrupt image, naming ``$.image``.

    """
    if path.suffix.lower() not in IMAGE_SUFFIXES:
        raise MapError(source, "$.image", f"unsupported image type {path.suffix or '(none)'!r}, "
                       "use .pgm or .png")
    if not path.is_file():
        raise MapError(source, "$.image", f"image not found: {path}")
    if path.suffix.lower() == ".pgm":
        return read_pgm(path, source), None
    try:
        from matplotlib import image as mpl_image

        pixels = np.asarray(mpl_image.imread(path), dtype=float)
    except (OSError, ValueError, SyntaxError) as error:
        raise MapError(source, "$.image", f"cannot read PNG {path.name} ({_first_line(error)})") from None
    if pixels.ndim == 2:
        return pixels, None
    if pixels.shape[2] in (2, 4):
        colour, alpha = pixels[..., :-1], pixels[..., -1]
    else:
        colour, alpha = pixels, None
    return colour.mean(axis=2), alpha


def read_pgm(path: Path, source: str) -> np.ndarray:
    """Grey levels in [0, 1] of a binary (P5) or ASCII (P2) PGM file, rows top to bottom.

    Raises:
        MapError: Not a PGM or a truncated one, naming ``$.image``.

    """
    data = path.read_bytes()
    tokens: list[bytes] = []
    position = 0
    while len(tokens) < 4:
        while position < len(data) and data[position:position + 1].isspace():
            position += 1
        if position < len(data) and data[position:position + 1] == b"#":
            end = data.find(b"\n", position)
            position = len(data) if end < 0 else end + 1
            continue
        start = position
        while position < len(data) and not data[position:position + 1].isspace():
            position += 1
        if start == position:
            raise MapError(source, "$.image", f"{path.name}: truncated PGM header")
        tokens.append(data[start:position])
    magic = tokens[0]
    if magic not in (b"P2", b"P5"):
        raise MapError(source, "$.image", f"{path.name}: not a grey PGM (P2 or P5), magic {magic[:2]!r}")
    try:
        width, height, maxval = (int(token) for token in tokens[1:])
    except ValueError:
        raise MapError(source, "$.image", f"{path.name}: bad PGM header") from None
    if width < 1 or height < 1 or not 0 < maxval < 65536:
        raise MapError(source, "$.image", f"{path.name}: bad PGM size {width} x {height} or maxval {maxval}")
    count = width * height
    if magic == b"P5":
        dtype = np.dtype(">u2") if maxval > 255 else np.dtype("u1")
        body = data[position + 1:position + 1 + count * dtype.itemsize]
        if len(body) < count * dtype.itemsize:
            raise MapError(source, "$.image", f"{path.name}: truncated PGM ({width} x {height} expected)")
        values = np.frombuffer(body, dtype=dtype)
    else:
        try:
            values = np.array(data[position:].split(), dtype=np.int64)
        except ValueError:
            raise MapError(source, "$.image", f"{path.name}: non-numeric ASCII PGM data") from None
        if len(values) < count:
            raise MapError(source, "$.image", f"{path.name}: truncated PGM ({width} x {height} expected)")
        values = values[:count]
    if values.max(initial=0) > maxval:
        raise MapError(source, "$.image", f"{path.name}: pixel above maxval {maxval}")
    return values.reshape(height, width).astype(float) / maxval


def write_pgm(shade: np.ndarray) -> bytes:
    """A binary PGM (P5, maxval 255) of grey levels in [0, 1], rows top to bottom."""
    pixels = np.clip(np.rint(np.asarray(shade, dtype=float) * 255.0), 0, 255).astype(np.uint8)
    height, width = pixels.shape
    return f"P5\n{width} {height}\n255\n".encode() + pixels.tobytes()


# ---------------------------------------------------------------------- writing
def rasterize(obstacles, bounds, resolution: float, margin: float = 0.0) -> tuple[np.ndarray, Pose2D]:
    """Conservative trinary image of polygons: a cell is occupied when it touches an obstacle.

    Args:
        obstacles: A shapely (multi)polygon, world frame, m.
        bounds: ``(xmin, ymin, xmax, ymax)`` of the known area, m.
        resolution: Cell side, m.
        margin: Width of an unknown band added around the bounds, m.

    Returns:
        Grey levels in [0, 1] (rows top to bottom: 0 occupied, 1 free, 205/255
        unknown, as map_saver writes them) and the origin of the lower-left cell.

    """
    xmin, ymin, xmax, ymax = (float(value) for value in bounds)
    x0, y0 = xmin - margin, ymin - margin
    width = math.ceil(round((xmax + margin - x0) / resolution, 9))
    height = math.ceil(round((ymax + margin - y0) / resolution, 9))
    columns, rows = np.meshgrid(np.arange(width), np.arange(height))
    boxes = shapely.box(x0 + columns * resolution, y0 + rows * resolution,
                        x0 + (columns + 1) * resolution, y0 + (rows + 1) * resolution)
    shapely.prepare(obstacles)
    occupied = shapely.intersects(obstacles, boxes)
    centre_x, centre_y = x0 + (columns + 0.5) * resolution, y0 + (rows + 0.5) * resolution
    known = (centre_x > xmin) & (centre_x < xmax) & (centre_y > ymin) & (centre_y < ymax)
    shade = np.where(occupied, 0.0, np.where(known, 1.0, 205.0 / 255.0))
    return shade[::-1], Pose2D(x0, y0, 0.0)


def map_server_document(image: str, resolution: float, origin: Pose2D, mode: str = "trinary",
                        negate: bool = False, occupied_thresh: float = DEFAULT_OCCUPIED_THRESH,
                        free_thresh: float = DEFAULT_FREE_THRESH) -> dict:
    """The map_server YAML document of an image."""
    return {"image": image, "mode": mode, "resolution": float(resolution),
            "origin": [float(origin.x), float(origin.y), float(origin.yaw)], "negate": int(negate),
            "occupied_thresh": float(occupied_thresh), "free_thresh": float(free_thresh)}


def grid_map_document(grid_file: str | os.PathLike, landmarks, queries=(), name: str | None = None,
                      unknown: str = "obstacle", tolerance: float | None = None, robot: dict | None = None,
                      sensor: dict | None = None, relative_to: str | os.PathLike = ".") -> dict:
    """A visiwalk map document taking its obstacles from a map_server grid (``visiwalk map import-grid``).

    Args:
        grid_file: The map_server YAML.
        landmarks: ``(name, x, y)`` triples (m).
        queries: ``(name, start, goal)`` with poses ``[x, y, yaw]`` (m, rad).
        name: Map name (default: the grid file's stem).
        unknown: ``"obstacle"`` or ``"free"``: what unknown cells are.
        tolerance: Simplification tolerance (m), None for the default.
        robot: The map's ``robot`` block, if any.
        sensor: The map's ``sensor`` block (default 45° half-FOV).
        relative_to: Folder the map document will be written to (the grid
            path is written relative to it).

    Returns:
        The document; its bounds are the grid's axis-aligned extent.

    Raises:
        MapError: An unreadable grid.

    """
    grid = load_occupancy_grid(grid_file)
    relative = os.path.relpath(Path(grid_file).resolve(), Path(relative_to).resolve())
    if relative.startswith(".."):
        relative = str(Path(grid_file).resolve())
    obstacle = {"type": "occupancy_grid", "file": relative, "unknown": unknown}
    if tolerance is not None:
        obstacle["tolerance"] = float(tolerance)
    document = {"schema_version": 1, "name": name or Path(grid_file).stem,
                "bounds": [round(value, 9) for value in grid.extent()]}
    if robot:
        document["robot"] = dict(robot)
    document["sensor"] = sensor or {"fov_half_angle_deg": 45}
    document["landmarks"] = [{"name": str(label), "position": [float(x), float(y)]}
                             for label, x, y in landmarks]
    document["obstacles"] = [obstacle]
    if queries:
        document["queries"] = [{"name": str(label), "start": [float(v) for v in start],
                                "goal": [float(v) for v in goal]} for label, start, goal in queries]
    return document
