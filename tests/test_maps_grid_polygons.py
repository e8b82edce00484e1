"""maps.grid_polygons: cell_union merges stacked runs into rectangles, never across a gap."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

from visiwalk.maps.grid_polygons import cell_union


def _parts(geometry):
    return sorted(shapely.get_parts(geometry), key=lambda part: part.bounds)


def test_stacked_equal_runs_become_one_rectangle_and_a_gap_row_splits_them():
    """Oracle: the rectangles drawn by hand. Rows 0-1 and 3-5 hold the same run [1, 4) with row 2
    empty: two rectangles, not one over the gap; a third block [5, 7) x [1, 5) beside them.
    Each is a box with exactly its four corners (stacked runs merged, not united row by row)."""
    mask = np.zeros((7, 8), dtype=bool)
    mask[0:2, 1:4] = True
    mask[3:6, 1:4] = True
    mask[1:5, 5:7] = True
    union = cell_union(mask)
    expected = [shapely.box(1, 0, 4, 2), shapely.box(1, 3, 4, 6), shapely.box(5, 1, 7, 5)]
    parts = _parts(union)
    assert len(parts) == 3
    for part, box in zip(parts, _parts(shapely.MultiPolygon(expected)), strict=True):
        assert part.equals(box)
        assert len(part.exterior.coords) == 5, part.wkt  # four corners and the closing point
    assert union.area == mask.sum() == 6 + 9 + 8
    assert not union.intersects(shapely.Point(2.5, 2.5))  # the empty row between the first two


def test_a_solid_block_is_returned_as_its_box():
    mask = np.zeros((5, 4), dtype=bool)
    mask[1:4, 0:3] = True
    union = cell_union(mask)
    assert union.geom_type == "Polygon" and union.equals(shapely.box(0, 1, 3, 4))
    assert len(union.exterior.coords) == 5


def test_runs_of_different_columns_in_adjacent_rows_stay_apart():
    """Rows 0-1 hold runs [0, 3) then [1, 2) (a T turned over); row 2 holds [0, 1) and [2, 3)."""
    mask = np.array([[1, 1, 1], [0, 1, 0], [1, 0, 1]], dtype=bool)
    union = cell_union(mask)
    assert union.area == mask.sum() == 6
    for x, y in ((0.5, 0.5), (1.5, 1.5), (0.5, 2.5), (2.5, 2.5)):
        assert union.contains(shapely.Point(x, y))
    for x, y in ((0.5, 1.5), (2.5, 1.5), (1.5, 2.5)):
        assert not union.intersects(shapely.Point(x, y))


def _grid(data, resolution=0.1, origin=(0.0, 0.0, 0.0)):
    from visiwalk.maps.grid import OccupancyGrid
    from visiwalk.maps.types import Pose2D

    return OccupancyGrid(data=np.asarray(data, dtype=np.int8), resolution=resolution, origin=Pose2D(*origin))


def _grown_cell_area(side: float, grow: float) -> float:
    """A square of side ``side`` grown by ``grow`` with mitre limit 1: the square of side
    side + 2 grow with its four corners bevelled at ``grow`` from the cell's corners (each cut-off
    triangle: height grow (sqrt 2 - 1) over its hypotenuse, area that height squared)."""
    return (side + 2.0 * grow) ** 2 - 4.0 * (grow * (math.sqrt(2.0) - 1.0)) ** 2


def test_one_cell_grows_by_half_a_cell_and_the_margin_by_default():
    """Default eps half a cell, margin a thousandth of a cell: grown by 0.501 r on every side."""
    from visiwalk.maps.grid_polygons import grid_obstacles

    data = np.zeros((3, 4))
    data[1, 2] = 100
    for resolution in (0.1, 0.04):
        grown = grid_obstacles(_grid(data, resolution))
        grow = 0.501 * resolution
        assert grown.area == pytest.approx(_grown_cell_area(resolution, grow), rel=1e-9)
        np.testing.assert_allclose(grown.bounds, [2 * resolution - grow, resolution - grow,
                                                  3 * resolution + grow, 2 * resolution + grow], atol=1e-12)


def test_a_tolerance_just_above_the_cut_off_grows_the_cells():
    """1e-7 m is 2e-6 cells at r = 0.05 m: above MIN_TOLERANCE_CELLS, so the cell is simplified
    and grown (by eps + margin = 1e-7 + 5e-5 m), not returned exact; below it, exact."""
    from visiwalk.maps.grid_polygons import grid_obstacles

    data = np.zeros((2, 2))
    data[0, 1] = 100
    grid = _grid(data, 0.05)
    grown = grid_obstacles(grid, tolerance=1e-7)
    assert grown.area == pytest.approx(_grown_cell_area(0.05, 1e-7 + 5e-5), rel=1e-9)
    exact = grid_obstacles(grid, tolerance=1e-8)
    assert exact.area == pytest.approx(0.05**2, rel=1e-12)


def test_cells_of_a_turned_grid_land_where_the_origin_yaw_puts_them():
    """Oracle: the cell centre (column 6.5, row 1.5) in cells, turned by +yaw and moved by the origin."""
    from visiwalk.maps.grid_polygons import grid_obstacles

    data = np.zeros((4, 8))
    data[1, 6] = 100
    yaw = 0.7
    cells = grid_obstacles(_grid(data, 0.1, (1.5, -2.0, yaw)), tolerance=0.0)
    centre = (1.5 + 0.1 * (math.cos(yaw) * 6.5 - math.sin(yaw) * 1.5),
              -2.0 + 0.1 * (math.sin(yaw) * 6.5 + math.cos(yaw) * 1.5))
    assert cells.area == pytest.approx(0.01, rel=1e-9)
    assert cells.centroid.distance(shapely.Point(centre)) < 1e-9
    grown = grid_obstacles(_grid(data, 0.1, (1.5, -2.0, yaw)))
    assert grown.centroid.distance(shapely.Point(centre)) < 1e-9


def test_a_free_pocket_inside_obstacle_cells_stays_free_after_simplifying():
    """A 7 x 7 ring of cells around a 3 x 3 free pocket: the pocket shrinks by eps + margin on every
    side (tolerance 0.2 cells), it does not fill."""
    from visiwalk.maps.grid_polygons import grid_obstacles

    data = np.zeros((9, 10))
    data[1:8, 2:9] = 100
    data[3:6, 4:7] = 0
    grown = grid_obstacles(_grid(data, 0.1), tolerance=0.02)
    assert len(grown.interiors) == 1
    side = 0.3 - 2 * (0.02 + 1e-4)
    assert shapely.Polygon(grown.interiors[0]).area == pytest.approx(side**2, rel=1e-9)
    assert not grown.contains(shapely.Point(0.55, 0.45))


@pytest.mark.parametrize("tolerance_cells", [0.8, 1.5, 2.5])
def test_a_one_cell_pocket_that_simplifying_collapses_keeps_the_part_exact(tolerance_cells):
    """A 7 x 7 block with a one-cell hole: at 0.8 cells Douglas-Peucker turns the hole into a
    back-and-forth of 3 points, from 1.5 cells (above the cell's diagonal) into 2; the part is then
    grown exact: the result still covers every cell corner, is valid, and the pocket is filled by
    the growth (eps + margin >= half a cell)."""
    from visiwalk.maps.grid_polygons import grid_obstacles

    data = np.zeros((9, 9))
    data[1:8, 1:8] = 100
    data[4, 4] = 0
    resolution = 0.1
    grid = _grid(data, resolution, (0.2, -0.3, 0.0))
    eps = tolerance_cells * resolution
    grown = grid_obstacles(grid, tolerance=eps)
    assert grown.is_valid and grown.geom_type == "Polygon" and len(grown.interiors) == 0
    corners = np.array([[0.2 + resolution * column, -0.3 + resolution * row]
                        for row in range(1, 9) for column in range(1, 9)])
    assert shapely.covers(grown, shapely.points(corners)).all()
    # the block grown by eps + margin with bevelled corners (the exact part is what is grown)
    assert grown.area == pytest.approx(_grown_cell_area(0.7, eps + resolution * 1e-3), rel=1e-9)


def test_simplify_part_keeps_a_part_exact_when_its_simplified_rings_would_cross():
    """A 10 x 10 square with a bump 1 deep on top, and a triangular hole whose tip reaches into the
    bump. At eps 1.2 Douglas-Peucker flattens the bump (1 < 1.2) but keeps the triangle (its height
    above the chord from its first corner to its tip is 3.2 / |(0.8, 2)| = 1.49 > 1.2): the tip
    would stick out of the flattened shell, so the part stays exact. Without the hole it is the box."""
    from visiwalk.maps.grid_polygons import _simplify_part

    shell = [(0, 0), (10, 0), (10, 10), (6, 10), (6, 11), (4, 11), (4, 10), (0, 10)]
    holed = shapely.Polygon(shell, [[(4.2, 8.5), (5.8, 8.5), (5.0, 10.5)]])
    assert holed.is_valid
    kept = _simplify_part(holed, 1.2)
    assert kept.is_valid and kept.equals(holed)
    assert _simplify_part(shapely.Polygon(shell), 1.2).equals(shapely.box(0, 0, 10, 10))


def test_two_separate_blocks_are_both_kept():
    mask = np.zeros((4, 7), dtype=bool)
    mask[0:2, 0:2] = True
    mask[1:4, 4:7] = True
    union = cell_union(mask)
    assert union.area == mask.sum() == 4 + 9
    first, second = _parts(union)
    assert first.equals(shapely.box(0, 0, 2, 2)) and second.equals(shapely.box(4, 1, 7, 4))
