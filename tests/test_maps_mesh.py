"""maps.mesh: cross-sections of meshes written here (prisms with known outlines) against those outlines.

Oracle: each test mesh is the extrusion of a shapely polygon built in the test (trimesh only
triangulates it); its cross-section at any height inside the prism is that polygon, scaled,
turned by +yaw and moved by the offset with the rotation written out below.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from shapely.geometry import Polygon

from visiwalk.maps.mesh import MeshSliceError, polygons_from_segments, slice_mesh_file


def _prism_file(tmp_path, outline: Polygon, z_min: float, z_max: float, name: str = "prism.stl"):
    """The extrusion of ``outline`` from z_min to z_max as a closed triangle mesh file."""
    import trimesh

    vertices, faces = [], []
    def vertex(x, y, z):
        vertices.append((x, y, z))
        return len(vertices) - 1
    for triangle in shapely.get_parts(shapely.constrained_delaunay_triangles(outline)):
        corners = np.asarray(triangle.exterior.coords)[:3]
        first, second = corners[1] - corners[0], corners[2] - corners[0]
        if first[0] * second[1] - first[1] * second[0] < 0:
            corners = corners[::-1]
        faces.append([vertex(x, y, z_max) for x, y in corners])
        faces.append([vertex(x, y, z_min) for x, y in corners[::-1]])
    for ring in [outline.exterior, *outline.interiors]:
        coords = np.asarray(ring.coords)
        for (x0, y0), (x1, y1) in zip(coords[:-1], coords[1:], strict=True):
            a, b = vertex(x0, y0, z_min), vertex(x1, y1, z_min)
            c, d = vertex(x1, y1, z_max), vertex(x0, y0, z_max)
            faces += [[a, b, c], [a, c, d]]
    mesh = trimesh.Trimesh(vertices=np.array(vertices), faces=np.array(faces), process=True)
    path = tmp_path / name
    mesh.export(path)
    return path


def _placed(outline: Polygon, scale: float, yaw: float, offset) -> Polygon:
    c, s = math.cos(yaw), math.sin(yaw)
    def move(ring):
        return [(offset[0] + scale * (c * x - s * y), offset[1] + scale * (s * x + c * y)) for x, y in ring]
    return Polygon(move(outline.exterior.coords), [move(ring.coords) for ring in outline.interiors])


#: An asymmetric L (no axis of symmetry), all edges axis-parallel.
L_SHAPE = Polygon([(0.0, 0.0), (0.8, 0.0), (0.8, 0.2), (0.3, 0.2), (0.3, 0.5), (0.0, 0.5)])

#: A slanted quadrilateral with a slanted triangular hole.
HOLED = Polygon([(0.0, 0.0), (1.0, 0.2), (1.2, 0.9), (0.1, 1.1)],
                [[(0.3, 0.3), (0.8, 0.45), (0.4, 0.8)]])


def test_slice_of_an_l_prism_is_the_l_placed_by_yaw_and_offset(tmp_path):
    path = _prism_file(tmp_path, L_SHAPE, 0.0, 1.0)
    yaw, offset = 0.6, (1.5, -0.7)
    section = slice_mesh_file(path, height=0.4, yaw=yaw, offset=offset)
    expected = _placed(L_SHAPE, 1.0, yaw, offset)
    assert section.symmetric_difference(expected).area < 1e-9
    assert section.area == pytest.approx(0.8 * 0.2 + 0.3 * 0.3, rel=1e-9)
    # the long arm of the L points along +yaw from the offset
    tip = (offset[0] + 0.75 * math.cos(yaw) - 0.1 * math.sin(yaw),
           offset[1] + 0.75 * math.sin(yaw) + 0.1 * math.cos(yaw))
    assert section.contains(shapely.Point(tip))


def test_scale_applies_to_the_mesh_and_to_the_cutting_height(tmp_path):
    """The prism spans z in [1, 2]; scaled by 2 it spans [2, 4]: height 3 cuts it, height 1.5 does not."""
    path = _prism_file(tmp_path, L_SHAPE, 1.0, 2.0)
    section = slice_mesh_file(path, height=3.0, scale=2.0, yaw=-0.3, offset=(0.2, 4.0))
    expected = _placed(L_SHAPE, 2.0, -0.3, (0.2, 4.0))
    assert section.symmetric_difference(expected).area < 1e-9
    assert section.area == pytest.approx(4.0 * (0.8 * 0.2 + 0.3 * 0.3), rel=1e-9)
    with pytest.raises(MeshSliceError, match="does not cross"):
        slice_mesh_file(path, height=1.5, scale=2.0)


def test_a_prism_above_the_floor_is_cut_at_the_given_height_only(tmp_path):
    path = _prism_file(tmp_path, L_SHAPE, 1.0, 2.0)
    assert slice_mesh_file(path, height=1.25).symmetric_difference(L_SHAPE).area < 1e-9
    for height in (0.0, 0.5, 2.5):
        with pytest.raises(MeshSliceError, match="does not cross"):
            slice_mesh_file(path, height=height)


def test_a_hole_stays_a_hole_with_slanted_edges(tmp_path):
    path = _prism_file(tmp_path, HOLED, 0.0, 0.7)
    section = slice_mesh_file(path, height=0.35, yaw=2.5, offset=(-1.0, 0.5))
    expected = _placed(HOLED, 1.0, 2.5, (-1.0, 0.5))
    assert section.symmetric_difference(expected).area < 1e-9
    assert len(section.interiors) == 1
    hole_centre = np.mean(np.asarray(expected.interiors[0].coords)[:3], axis=0)
    assert not section.intersects(shapely.Point(hole_centre))


def test_polygons_from_segments_even_odd_on_nested_squares():
    """Three nested axis-parallel squares (sides 6, 4, 2): solid, hole, solid again."""
    def square(half):
        corners = [(-half, -half), (half, -half), (half, half), (-half, half)]
        return [[corners[i], corners[(i + 1) % 4]] for i in range(4)]
    segments = np.array(square(3.0) + square(2.0) + square(1.0)) + [0.5, -0.25]
    solid = polygons_from_segments(segments, 1e-6)
    assert solid.area == pytest.approx(36.0 - 16.0 + 4.0, rel=1e-9)
    for point, inside in (((0.5, -0.25), True), ((2.0, -0.25), False), ((3.0, -0.25), True),
                          ((4.0, -0.25), False)):
        assert solid.contains(shapely.Point(point)) is inside, point


def test_polygons_from_segments_of_a_slanted_triangle():
    corners = np.array([(0.0, 0.0), (2.0, 0.5), (0.7, 1.9)])
    segments = np.stack([corners, np.roll(corners, -1, axis=0)], axis=1)
    solid = polygons_from_segments(segments, 1e-6)
    assert solid.symmetric_difference(Polygon(corners)).area < 1e-9
