"""Distance to the locus of in-place rotations: closed form vs brute force, blocked grid evaluation."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import cKDTree

from visiwalk.maps.types import FOV, Pose2D
from visiwalk.planner import field as field_module
from visiwalk.planner.field import HeadingField, _locus_distance
from visiwalk.planner.partition import rotation_locus


def polyline_distance(points: np.ndarray, vertices: np.ndarray) -> np.ndarray:
    """Brute force: distance of each point to every segment of a dense polyline (exact per segment)."""
    start, end = vertices[:-1], vertices[1:]
    edge = end - start
    length2 = np.maximum((edge**2).sum(axis=1), 1e-300)
    offset = points[:, None, :] - start[None, :, :]
    t = np.clip((offset * edge[None]).sum(axis=2) / length2, 0.0, 1.0)
    nearest = start[None] + t[..., None] * edge[None]
    return np.sqrt(((points[:, None, :] - nearest) ** 2).sum(axis=2)).min(axis=1)


def brute_force(points, goal, fov, landmark, spacing=5e-4):
    return np.minimum(*(polyline_distance(points, side)
                        for side in rotation_locus(goal.xy, fov, landmark, spacing=spacing)))


@settings(max_examples=25, deadline=None)
@given(
    degrees=st.floats(5.0, 175.0),
    radius=st.floats(0.5, 4.0),
    heading=st.floats(-math.pi, math.pi),
    landmark=st.tuples(st.floats(-2.0, 2.0), st.floats(-2.0, 2.0)),
    seed=st.integers(0, 2**16),
)
def test_closed_form_distance_matches_a_dense_polyline(degrees, radius, heading, landmark, seed):
    fov = FOV(math.radians(degrees))
    goal = Pose2D(landmark[0] + radius * math.cos(heading), landmark[1] + radius * math.sin(heading), 0.0)
    rng = np.random.default_rng(seed)
    # Points all around, and points close to the locus (the band is what the field uses).
    locus = np.concatenate(rotation_locus(goal.xy, fov, landmark, spacing=0.05))
    near = locus[rng.integers(0, len(locus), 150)] + rng.normal(0.0, 0.1, (150, 2))
    far = np.asarray(landmark) + rng.uniform(-2.5 * radius, 2.5 * radius, (150, 2))
    points = np.concatenate([near, far])
    exact = _locus_distance(points[:, 0], points[:, 1], goal, fov, landmark)
    oracle = brute_force(points, goal, fov, landmark)
    # A chord of a dense polyline is at most h^2 / (8 R) from the curve (R >= 0.04 m here).
    np.testing.assert_allclose(exact, oracle, rtol=0.0, atol=2e-6)


@pytest.mark.parametrize("degrees", [20.0, 45.0, 70.0, 90.0, 130.0])
def test_field_distance_equals_the_previous_kdtree_distance_within_its_sampling_error(degrees):
    fov = FOV(math.radians(degrees))
    goal = Pose2D(-2.0, 1.0, 0.0)
    landmark = (0.3, -0.2)
    resolution = 0.05
    field = HeadingField.compute(goal=goal, fov=fov, landmark=landmark, extent=(-4.0, 2.0, -2.5, 3.0),
                                 resolution=resolution)
    grid_x, grid_y = np.meshgrid(field.x, field.y)
    spacing = 0.1 * resolution
    sides = rotation_locus(goal.xy, fov, landmark, spacing=spacing)
    previous = cKDTree(np.concatenate(sides)).query(
        np.stack([grid_x.ravel(), grid_y.ravel()], axis=-1))[0].reshape(field.shape)
    # The sampled distance over-estimates by at most half the largest gap between samples (the
    # spiral is sampled uniformly in angle, so gaps reach a few times `spacing` near the goal),
    # and never under-estimates.
    gap = max(np.hypot(*np.diff(side, axis=0).T).max() for side in sides)
    assert (field.locus_distance <= previous + 1e-12).all()
    assert (previous - field.locus_distance <= 0.5 * gap + 1e-8).all()  # arc vs chord: 1e-9
    assert (previous - field.locus_distance).max() > 0.05 * gap  # the oracle can tell them apart


def test_blocked_evaluation_equals_one_block(monkeypatch):
    fov = FOV(math.radians(40.0))
    arguments = dict(goal=(-3.0, 0.5, 0.2), fov=fov, landmark=(0.0, 0.0), extent=(-5.0, 1.0, -2.0, 2.5),
                     resolution=0.05, lateral_width=0.4)
    blocked = HeadingField.compute(**arguments)
    assert blocked.shape[0] * blocked.shape[1] > field_module._BLOCK_NODES // 4
    monkeypatch.setattr(field_module, "_BLOCK_NODES", 10**9)
    whole = HeadingField.compute(**arguments)
    monkeypatch.setattr(field_module, "_BLOCK_NODES", 7)  # one row / few columns per block
    tiny = HeadingField.compute(**arguments)
    for name in ("theta", "dtheta_dx", "dtheta_dy", "derivative_valid", "v", "omega", "length", "region",
                 "side", "locus_distance", "lateral", "lateral_sign"):
        for other in (whole, tiny):
            assert getattr(other, name).dtype == getattr(blocked, name).dtype, name
            assert np.array_equal(getattr(other, name), getattr(blocked, name)), name
