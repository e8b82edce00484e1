"""Meshes as obstacles: slice a triangle mesh at a height into 2-D polygons."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import shapely
from shapely.geometry import MultiLineString, Polygon


class MeshSliceError(ValueError):
    """The mesh could not be read or has no cross-section at the height."""


def slice_mesh_file(
    path: Path,
    height: float,
    scale: float = 1.0,
    offset: tuple[float, float] = (0.0, 0.0),
    yaw: float = 0.0,
    snap: float = 1e-6,
):
    """Cross-section of a mesh file (STL, OBJ, PLY) at ``z = height``.

    The mesh is scaled, cut by the plane ``z = height`` (mesh frame, after
    scaling) with :func:`trimesh.intersections.mesh_plane`, the cut segments
    are snapped to a ``snap`` grid so that their ends meet exactly, noded and
    polygonised. Faces of the arrangement are solid when a ray from their
    representative point crosses the cut an odd number of times (even-odd
    rule), so holes and nested solids come out right and no closed loop is
    dropped. The result is rotated by ``yaw`` and translated by ``offset``.

    Args:
        path: Mesh file.
        height: Cutting height, in m (mesh frame, after scaling).
        scale: Uniform scale applied to the mesh vertices.
        offset: Translation (x, y) in the world frame, in m.
        yaw: Rotation about z applied before the translation, in rad.
        snap: Coordinate grid for snapping, in m.

    Returns:
        A shapely polygon or multipolygon.

    Raises:
        MeshSliceError: Unreadable mesh or empty cross-section.

    """
    import trimesh

    try:
        mesh = trimesh.load(str(path), force="mesh")
    except Exception as error:  # trimesh raises many types for bad files
        raise MeshSliceError(f"cannot read mesh {path}: {error}") from None
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise MeshSliceError(f"mesh {path} has no triangles")
    vertices = np.asarray(mesh.vertices, dtype=float) * scale
    cut_mesh = trimesh.Trimesh(vertices=vertices, faces=mesh.faces, process=False)
    segments = trimesh.intersections.mesh_plane(
        cut_mesh, plane_normal=[0.0, 0.0, 1.0], plane_origin=[0.0, 0.0, height]
    )
    if len(segments) == 0:
        z_min, z_max = vertices[:, 2].min(), vertices[:, 2].max()
        raise MeshSliceError(
            f"mesh {path} does not cross height {height} m (it spans z in [{z_min:.3g}, {z_max:.3g}])"
        )
    polygon = polygons_from_segments(segments[:, :, :2], snap)
    if polygon.is_empty:
        raise MeshSliceError(f"cross-section of {path} at height {height} m encloses no area")
    cosine, sine = math.cos(yaw), math.sin(yaw)
    return shapely.affinity.affine_transform(
        polygon, [cosine, -sine, sine, cosine, float(offset[0]), float(offset[1])]
    )


def polygons_from_segments(segments: np.ndarray, snap: float):
    """Solid region enclosed by planar segments ``(n, 2, 2)`` (even-odd rule)."""
    snapped = np.round(np.asarray(segments, dtype=float) / snap) * snap
    keep = np.any(snapped[:, 0] != snapped[:, 1], axis=1)
    snapped = snapped[keep]
    lines = shapely.set_precision(MultiLineString(list(snapped)), snap)
    noded = shapely.union_all(shapely.get_parts(lines))
    faces = list(shapely.get_parts(shapely.polygonize(shapely.get_parts(noded))))
    solid = [face for face in faces if _crossings_odd(face.representative_point(), snapped)]
    if not solid:
        return Polygon()
    return shapely.union_all(solid)


def _crossings_odd(point, segments: np.ndarray) -> bool:
    x, y = point.x, point.y
    a, b = segments[:, 0], segments[:, 1]
    straddles = (a[:, 1] > y) != (b[:, 1] > y)
    with np.errstate(divide="ignore", invalid="ignore"):
        crossing_x = a[:, 0] + (y - a[:, 1]) * (b[:, 0] - a[:, 0]) / (b[:, 1] - a[:, 1])
    return bool(np.count_nonzero(straddles & (crossing_x > x)) % 2)
