"""maps.grid_polygons: cell_union merges stacked runs into rectangles, never across a gap."""

from __future__ import annotations

import numpy as np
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
