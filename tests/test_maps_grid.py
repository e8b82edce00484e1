"""ROS occupancy grids: image readers, the three map_server modes, polygons that only grow obstacles."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st
from PIL import Image

from visiwalk.cli.main import main
from visiwalk.errors import MapError
from visiwalk.maps import load_map
from visiwalk.maps.grid import OccupancyGrid, load_occupancy_grid, write_pgm
from visiwalk.maps.grid_polygons import cell_union, grid_obstacles
from visiwalk.maps.types import Pose2D


def oracle_value(pixel: int, mode: str, negate: bool, occupied: float, free: float, alpha: int = 255) -> int:
    """nav2_map_server's rule for one 8-bit pixel, written out scalar by scalar."""
    shade = pixel / 255.0
    if negate:
        shade = 1.0 - shade
    if mode == "raw":
        value = round(shade * 255.0)
        return value if value <= 100 else -1
    occupancy = 1.0 - shade
    if occupancy > occupied:
        return 100
    if occupancy < free:
        return 0
    if mode == "trinary" or alpha < 255:
        return -1
    return round(100.0 * (occupancy - free) / (occupied - free))


def write_grid(folder, pixels: np.ndarray, fmt: str = "p5", **fields) -> str:
    """A map_server YAML + image of 8-bit pixels (rows top to bottom; a png may have RGBA pixels,
    shape (rows, columns, 4)); returns the YAML path."""
    name = {"p5": "grid.pgm", "p2": "grid.pgm", "png": "grid.png"}[fmt]
    if fmt == "p5":
        (folder / name).write_bytes(write_pgm(pixels / 255.0))
    elif fmt == "p2":
        height, width = pixels.shape
        body = "\n".join(" ".join(str(int(v)) for v in row) for row in pixels)
        (folder / name).write_text(f"P2\n# a comment\n{width} {height}\n255\n{body}\n")
    else:
        Image.fromarray(pixels.astype(np.uint8), mode="L" if pixels.ndim == 2 else "RGBA").save(folder / name)
    document = {"image": name, "resolution": 0.1, "origin": [0.0, 0.0, 0.0], "negate": 0,
                "occupied_thresh": 0.65, "free_thresh": 0.196, **fields}
    path = folder / "grid.yaml"
    path.write_text(yaml.safe_dump(document))
    return str(path)


# Hand cases first: a mutation run (pytest -x) stops at the first failure.
def test_raw_thresholds_are_strict_on_both_sides():
    """Raw values exactly at 100 occupied_thresh / 100 free_thresh (50 and 25, exact) are neither
    occupied nor free; one above / below is."""
    data = np.array([[49, 50, 51, 24, 25, 26]], dtype=np.int8)
    grid = OccupancyGrid(data=data, resolution=0.1, origin=Pose2D(0.0, 0.0, 0.0), mode="raw",
                         occupied_thresh=0.5, free_thresh=0.25)
    occupied_only = grid.obstacle_mask(unknown_is_obstacle=False)
    assert occupied_only.tolist() == [[False, False, True, False, False, False]]
    assert grid.obstacle_mask(unknown_is_obstacle=True).tolist() == [[True, True, True, False, True, True]]


def test_equal_thresholds_are_refused_and_a_zero_free_threshold_is_not(tmp_path):
    path = write_grid(tmp_path, np.full((2, 3), 255), occupied_thresh=0.4, free_thresh=0.4)
    with pytest.raises(MapError) as error:
        load_occupancy_grid(path)
    assert error.value.field == "$.occupied_thresh"
    pixels = np.array([[0, 255, 128]])
    grid = load_occupancy_grid(write_grid(tmp_path, pixels, free_thresh=0.0))
    assert grid.free_thresh == 0.0
    assert grid.data.tolist() == [[100, -1, -1]]  # occupancy 0 is not below 0: nothing is free


def test_a_partly_transparent_pixel_is_unknown_in_scale_mode(tmp_path):
    rgba = np.zeros((1, 4, 4), dtype=np.uint8)
    rgba[0, :, :3] = 128
    rgba[0, :, 3] = (255, 254, 200, 0)
    path = write_grid(tmp_path, rgba, "png", resolution=1.0, free_thresh=0.25, mode="scale")
    between = round(100 * ((1 - 128 / 255) - 0.25) / 0.4)
    assert load_occupancy_grid(path).data.tolist() == [[between, -1, -1, -1]]


def test_grid_to_world_and_extent_of_a_turned_non_square_grid():
    """Oracle: origin + R(yaw) (column, row) r, written out; 3 rows x 5 columns, yaw 0.5."""
    grid = OccupancyGrid(data=np.zeros((3, 5), dtype=np.int8), resolution=0.2, origin=Pose2D(1.0, -2.0, 0.5))
    assert (grid.height, grid.width) == (3, 5)
    c, s = math.cos(0.5), math.sin(0.5)
    points = np.array([[5.0, 0.0], [0.0, 3.0], [2.5, 1.5]])
    expected = [[1.0 + 0.2 * (c * u - s * v), -2.0 + 0.2 * (s * u + c * v)] for u, v in points]
    np.testing.assert_allclose(grid.grid_to_world(points), expected, atol=1e-15)
    corners = np.array([[1.0 + 0.2 * (c * u - s * v), -2.0 + 0.2 * (s * u + c * v)]
                        for u, v in ((0, 0), (5, 0), (5, 3), (0, 3))])
    np.testing.assert_allclose(grid.extent(), [*corners.min(axis=0), *corners.max(axis=0)], atol=1e-15)


def test_rasterize_marks_touched_cells_and_the_unknown_margin():
    """Bounds [0, 0.52] x [0, 0.3] m at 0.1 m with a 0.1 m margin: 8 columns (7.2 rounded up) and
    5 rows from (-0.1, -0.1); a box obstacle [0.22, 0.28] x [0.02, 0.05] touches cell (row 1,
    column 3) only. Known cells have their centre strictly inside the bounds."""
    from visiwalk.maps.grid import rasterize

    shade, origin = rasterize(shapely.box(0.22, 0.02, 0.28, 0.05), (0.0, 0.0, 0.52, 0.3), 0.1, margin=0.1)
    assert origin == Pose2D(-0.1, -0.1, 0.0)
    assert shade.shape == (5, 8)
    unknown = 205.0 / 255.0
    expected = np.full((5, 8), unknown)
    expected[1:4, 1:6] = 1.0           # centres 0.05 .. 0.25 (y), 0.05 .. 0.45 (x)
    expected[1, 3] = 0.0               # the obstacle's cell (row 1 from the bottom)
    np.testing.assert_array_equal(shade[::-1], expected)


@pytest.mark.parametrize("mode", ["trinary", "scale"])
def test_a_pixel_exactly_at_a_threshold_is_neither_occupied_nor_free(mode):
    """map_server: occupied only above occupied_thresh, free only below free_thresh (exact binary
    fractions here: occupancy 0.75 and 0.25 with thresholds 0.75 and 0.25)."""
    from visiwalk.maps.grid import occupancy_values

    shade = np.array([[0.25, 0.75, 0.0, 1.0]])  # occupancy 0.75, 0.25, 1, 0
    data = occupancy_values(shade, None, mode, False, 0.75, 0.25)[0]
    between = -1 if mode == "trinary" else (100, 0)
    assert data[2] == 100 and data[3] == 0
    if mode == "trinary":
        assert data[0] == data[1] == between
    else:  # scale: the ends of the linear ramp
        assert (data[0], data[1]) == between


def test_raw_values_zero_to_100_are_kept_and_zero_is_free():
    """Raw mode: a cell of value 0 is free, 1..100 scale up to occupied, anything else unknown."""
    data = np.array([[0, 1, 50, 100, -1]], dtype=np.int8)
    for threshold in (0.25, 0.65):
        grid = OccupancyGrid(data=data, resolution=0.1, origin=Pose2D(0.0, 0.0, 0.0), mode="raw",
                             occupied_thresh=threshold, free_thresh=0.01)
        mask = grid.obstacle_mask(unknown_is_obstacle=False)
        assert mask.tolist() == [[False, False, 50 > 100 * threshold, True, False]]
        assert grid.obstacle_mask(unknown_is_obstacle=True).tolist() == [
            [False, True, True, True, True]]


@pytest.mark.parametrize("fmt", ["p5", "p2", "png"])
@pytest.mark.parametrize("mode", ["trinary", "scale", "raw"])
@pytest.mark.parametrize("negate", [0, 1])
def test_every_pixel_value_follows_map_server(tmp_path, fmt, mode, negate):
    pixels = np.arange(256, dtype=np.int64).reshape(16, 16)
    grid = load_occupancy_grid(write_grid(tmp_path, pixels, fmt, mode=mode, negate=negate))
    expected = np.array([[oracle_value(int(p), mode, bool(negate), 0.65, 0.196) for p in row]
                         for row in pixels[::-1]])
    assert grid.data.dtype == np.int8 and grid.data.shape == (16, 16)
    np.testing.assert_array_equal(grid.data, expected)


def test_png_colour_and_alpha(tmp_path):
    rgba = np.zeros((2, 3, 4), dtype=np.uint8)
    rgba[..., 3] = 255
    rgba[0, 0, :3] = 255                      # white: free
    rgba[0, 1, :3] = (255, 0, 0)              # mean 85: occupancy 0.67, occupied
    rgba[0, 2] = (128, 128, 128, 100)         # grey, transparent: unknown in scale mode
    rgba[1, :, :3] = 128                      # grey: in between
    path = write_grid(tmp_path, rgba, "png", resolution=1.0, free_thresh=0.25, mode="scale")
    grid = load_occupancy_grid(path)
    between = round(100 * ((1 - 128 / 255) - 0.25) / 0.4)
    np.testing.assert_array_equal(grid.data, [[between] * 3, [0, 100, -1]])


def test_sixteen_bit_pgm(tmp_path):
    pixels = np.array([[0, 65535], [30000, 65535]], dtype=">u2")
    (tmp_path / "grid.pgm").write_bytes(b"P5\n2 2\n65535\n" + pixels.tobytes())
    (tmp_path / "grid.yaml").write_text(yaml.safe_dump(
        {"image": "grid.pgm", "resolution": 1.0, "origin": [0, 0, 0], "negate": 0,
         "occupied_thresh": 0.65, "free_thresh": 0.25}))
    np.testing.assert_array_equal(load_occupancy_grid(tmp_path / "grid.yaml").data, [[-1, 0], [100, 0]])


def test_origin_with_yaw_places_cells(tmp_path):
    pixels = np.full((5, 8), 255)
    pixels[4 - 1, 6] = 0                    # row 1 from the bottom, column 6
    yaw = 0.7
    grid = load_occupancy_grid(write_grid(tmp_path, pixels, origin=[1.5, -2.0, yaw]))
    obstacles = grid_obstacles(grid, tolerance=0.0)
    centre = np.array([1.5, -2.0]) + 0.1 * np.array(
        [math.cos(yaw) * 6.5 - math.sin(yaw) * 1.5, math.sin(yaw) * 6.5 + math.cos(yaw) * 1.5])
    assert obstacles.contains(shapely.Point(centre))
    assert math.isclose(obstacles.area, 0.01, rel_tol=1e-9)
    assert math.isclose(obstacles.centroid.x, centre[0], abs_tol=1e-9)
    assert math.isclose(obstacles.centroid.y, centre[1], abs_tol=1e-9)


def _cell_points(mask: np.ndarray) -> np.ndarray:
    rows, columns = np.nonzero(mask)
    offsets = np.array([[0.5, 0.5], [0, 0], [1, 0], [0, 1], [1, 1]])
    return (np.stack([columns, rows], axis=1)[:, None, :] + offsets[None]).reshape(-1, 2)


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), density=st.floats(0.05, 0.7), tolerance_cells=st.floats(0.0, 2.5),
       yaw=st.floats(-math.pi, math.pi), unknown_free=st.booleans())
def test_polygons_cover_every_obstacle_cell_and_grow_at_most_twice_the_tolerance(
        seed, density, tolerance_cells, yaw, unknown_free):
    rng = np.random.default_rng(seed)
    height, width = rng.integers(1, 40, size=2)
    blobs = rng.random((height, width)) < density
    blobs |= np.roll(blobs, 1, axis=0) & (rng.random((height, width)) < 0.5)   # some larger shapes
    data = np.where(blobs, 100, np.where(rng.random((height, width)) < 0.1, -1, 0)).astype(np.int8)
    resolution = 0.05
    grid = OccupancyGrid(data=data, resolution=resolution, origin=Pose2D(0.3, -0.2, yaw))
    mask = (data == 100) | ((data == -1) & (not unknown_free))
    obstacles = grid_obstacles(grid, unknown_is_obstacle=not unknown_free,
                               tolerance=tolerance_cells * resolution)
    if not mask.any():
        assert obstacles.is_empty
        return
    assert obstacles.is_valid
    points = shapely.points(grid.grid_to_world(_cell_points(mask)))
    if tolerance_cells >= 1e-6:
        assert shapely.covers(obstacles, points).all()
    else:   # the exact cell boundary: corners lie on it, up to rounding of the rotation
        assert shapely.distance(obstacles, points).max() < 1e-12
        centres = shapely.points(grid.grid_to_world(_cell_points(mask).reshape(-1, 5, 2)[:, 0]))
        assert shapely.covers(obstacles, centres).all()
    exact = grid_obstacles(grid, unknown_is_obstacle=not unknown_free, tolerance=0.0)
    assert math.isclose(exact.area, mask.sum() * resolution**2, rel_tol=1e-9)
    bound = shapely.buffer(exact, (2 * tolerance_cells + 4e-3) * resolution + 1e-9, quad_segs=64)
    assert shapely.difference(obstacles, bound).area < 1e-12


def test_cell_union_merges_runs_into_exact_shapes():
    mask = np.zeros((6, 7), dtype=bool)
    mask[1:5, 1:6] = True
    mask[2:4, 2:5] = False          # a ring with a 3 x 2 hole
    mask[5, 6] = True               # touching at a corner only
    union = cell_union(mask)
    assert union.area == mask.sum()
    assert union.buffer(-1e-9).contains(shapely.Point(1.5, 1.5))
    assert not union.contains(shapely.Point(3.5, 3.0))      # inside the hole


@pytest.mark.parametrize(("change", "field", "words"), [
    ({"image": "missing.pgm"}, "$.image", "not found"),
    ({"image": "grid.bmp"}, "$.image", "unsupported image type"),
    ({"mode": "fancy"}, "$.mode", "trinary"),
    ({"resolution": 0}, "$.resolution", "positive"),
    ({"resolution": "fine"}, "$.resolution", "finite number"),
    ({"resolution": True}, "$.resolution", "finite number"),
    ({"origin": [0, 0]}, "$.origin", "[x, y, yaw]"),
    ({"origin": [0, float("nan"), 0]}, "$.origin[1]", "finite"),
    ({"free_thresh": 0.7}, "$.occupied_thresh", "free_thresh"),
    ({"negate": 2}, "$.negate", "0 or 1"),
    ({"colour": 1}, "$.colour", "unknown map_server key"),
])
def test_bad_map_server_yaml_names_file_and_field(tmp_path, change, field, words):
    path = write_grid(tmp_path, np.full((3, 3), 255), **change)
    with pytest.raises(MapError) as error:
        load_occupancy_grid(path)
    assert error.value.field == field and words in error.value.problem
    assert error.value.source == path and "\n" not in str(error.value)


@pytest.mark.parametrize(("body", "words"), [
    (b"P6\n1 1\n255\n\x00\x00\x00", "not a grey PGM"),
    (b"P5\n4 4\n255\n\x00\x00", "truncated PGM"),
    (b"P5\n4", "truncated PGM header"),
    (b"P2\n2 1\n255\n0 x\n", "non-numeric"),
    (b"P2\n2 1\n100\n0 200\n", "above maxval"),
])
def test_corrupt_pgm(tmp_path, body, words):
    path = write_grid(tmp_path, np.full((1, 1), 255))
    (tmp_path / "grid.pgm").write_bytes(body)
    with pytest.raises(MapError, match=words):
        load_occupancy_grid(path)


def test_map_with_grid_obstacles_and_cli_errors(tmp_path, capsys):
    pixels = np.full((20, 30), 255)
    pixels[5:9, 10:14] = 0
    pixels[:, :2] = 205                              # unknown strip on the left
    grid_path = write_grid(tmp_path, pixels)
    output = tmp_path / "map.yaml"
    assert main(["map", "import-grid", grid_path, "--landmark", "tag", "2.5", "1.0", "--query", "q",
                 "0.5", "0.5", "0", "2.5", "0.5", "0", "-o", str(output)]) == 0
    world = load_map(output)
    assert world.bounds == (0.0, 0.0, 3.0, 2.0)
    assert world.obstacles[0].kind == "occupancy_grid"
    assert world.obstacle_geometry.covers(shapely.Point(1.2, 1.3))          # occupied cell centre
    assert world.obstacle_geometry.covers(shapely.Point(0.1, 1.0))          # unknown is an obstacle
    document = yaml.safe_load(output.read_text())
    document["obstacles"][0]["unknown"] = "free"
    output.write_text(yaml.safe_dump(document))
    assert not load_map(output).obstacle_geometry.covers(shapely.Point(0.1, 1.0))
    capsys.readouterr()
    # A landmark in an occupied cell, a missing grid, a visiwalk map given as a grid.
    assert main(["map", "import-grid", grid_path, "--landmark", "tag", "1.2", "1.3", "-o",
                 str(tmp_path / "bad.yaml")]) == 2
    assert "$.landmarks[0].position" in capsys.readouterr().err
    assert main(["map", "import-grid", str(tmp_path / "nope.yaml"), "--landmark", "t", "1", "1", "-o",
                 str(tmp_path / "bad.yaml")]) == 2
    assert main(["map", "import-grid", str(output), "--landmark", "t", "1", "1", "-o",
                 str(tmp_path / "bad.yaml")]) == 2
    err = capsys.readouterr().err
    assert "not found" in err and "$.image: required map_server key missing" in err
    assert len(err.strip().splitlines()) == 2 and not (tmp_path / "bad.yaml").exists()
    document["obstacles"][0]["tolerance"] = -1.0
    output.write_text(yaml.safe_dump(document))
    with pytest.raises(MapError, match=r"\$.obstacles\[0\].tolerance"):
        load_map(output)


def test_shipped_grid_example_is_reproducible_and_conservative(examples_dir, tmp_path):
    import importlib.util

    spec = importlib.util.spec_from_file_location("make_office_grid", examples_dir / "make_office_grid.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    (tmp_path / "office.yaml").write_bytes((examples_dir / "office.yaml").read_bytes())
    module.HERE = tmp_path
    module.main(["--output-dir", str(tmp_path)])
    for name in ("grids/office.pgm", "grids/office.yaml", "office_from_grid.yaml"):
        assert (tmp_path / name).read_bytes() == (examples_dir / name).read_bytes(), name
    office = load_map(examples_dir / "office.yaml")
    from_grid = load_map(examples_dir / "office_from_grid.yaml")
    assert from_grid.landmarks == office.landmarks and from_grid.queries == office.queries
    original, imported = office.obstacle_geometry, from_grid.obstacle_geometry
    assert shapely.difference(original, imported).area < 1e-12      # only grows
    grid = load_occupancy_grid(examples_dir / "grids" / "office.yaml")
    growth = grid.resolution * math.sqrt(2) + 2 * 0.5 * grid.resolution   # rasterising + simplifying
    assert shapely.difference(imported, shapely.buffer(original, growth + 1e-9, quad_segs=64)).area < 1e-12


def test_a_grid_given_where_a_map_is_expected_says_what_to_do(examples_dir, capsys):
    for path in (examples_dir / "grids" / "office.yaml", examples_dir / "grids" / "office.pgm"):
        with pytest.raises(MapError, match="occupancy_grid"):
            load_map(path)
        assert main(["map", "show", str(path)]) == 2
        err = capsys.readouterr().err
        assert "occupancy_grid" in err and len(err.strip().splitlines()) == 1


def test_import_of_a_rotated_png_grid(tmp_path):
    pixels = np.full((10, 20), 254)
    pixels[2:4, 5:9] = 0
    grid_path = write_grid(tmp_path, pixels, "png", origin=[1.0, 2.0, 0.5])
    output = tmp_path / "map.json"
    assert main(["map", "import-grid", grid_path, "--landmark", "tag", "1.5", "2.6", "-o", str(output)]) == 0
    world = load_map(output)
    c, s = math.cos(0.5), math.sin(0.5)
    corners = np.array([[1 + c * u - s * v, 2 + s * u + c * v] for u, v in ((0, 0), (2, 0), (2, 1), (0, 1))])
    np.testing.assert_allclose(world.bounds, [*corners.min(axis=0), *corners.max(axis=0)], atol=1e-9)
    # Occupied cell (row 6 from the bottom, column 6): centre in the world, inside the obstacles.
    centre = (1 + c * 0.65 - s * 0.65, 2 + s * 0.65 + c * 0.65)
    assert world.obstacle_geometry.covers(shapely.Point(centre))
    # 0.4 x 0.2 m of cells, grown by the default half-cell tolerance on every side: at most 0.5 x 0.3 m.
    assert 0.08 < world.obstacle_geometry.area <= 0.5 * 0.3 + 1e-6
