"""HeadingField: grid values, border-aware derivatives, lateral band, I/O and the CLI."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.ndimage import maximum_filter, minimum_filter
from scipy.spatial import cKDTree

from visiwalk.cli.main import main
from visiwalk.errors import InputError
from visiwalk.maps.types import FOV, wrap_angles
from visiwalk.planner.canonical import WORDS
from visiwalk.planner.field import LOCUS_REGIONS, HeadingField
from visiwalk.planner.optimal_path import optimal_path
from visiwalk.planner.synthesis import synthesize

GOAL = (-3.0, 0.0, 0.4)
EXTENT = (-6.0, 3.0, -3.5, 3.5)


def test_nearest_index_rounds_to_the_nearest_node_and_clips_to_the_grid():
    field = HeadingField.compute(goal=(-3.0, 0.0, 0.0), fov=FOV(math.radians(45.0)), landmark=(0.0, 0.0),
                                 extent=(-4.0, -2.0, 1.0, 2.0), resolution=0.1)
    x0, y0 = field.x[0], field.y[0]
    iy, ix = field.nearest_index(np.array([x0 + 0.04, x0 + 0.06, x0 + 0.26, -10.0, 10.0]),
                                 np.array([y0 + 0.06, y0 + 0.04, y0 + 0.14, -10.0, 10.0]))
    assert ix.tolist() == [0, 1, 3, 0, len(field.x) - 1]
    assert iy.tolist() == [1, 0, 1, 0, len(field.y) - 1]
    assert field.theta_at(x0 + 0.06, y0 + 0.04) == field.theta[0, 1]


def _stencil_oracle(theta: np.ndarray, label: np.ndarray, step: float, axis: int):
    """The derivative rules of planner/field.py's docstring, node by node: a link joins two
    neighbours of one piece (equal label >= 0) whose wrapped heading difference is at most pi / 3;
    central where both links exist, else second-order one-sided (two links on one side, forward
    first), else first-order one-sided, else invalid."""
    from visiwalk.planner.field import MAX_HEADING_JUMP

    theta, label = np.moveaxis(theta, axis, -1), np.moveaxis(label, axis, -1)
    derivative, valid = np.zeros(theta.shape), np.zeros(theta.shape, dtype=bool)
    count = theta.shape[-1]
    for line in np.ndindex(theta.shape[:-1]):
        t, c = theta[line], label[line]

        def diff(i, t=t):  # wrapped theta[i + 1] - theta[i]
            return math.remainder(t[i + 1] - t[i], 2 * math.pi)

        def link(i, c=c):  # link i -> i + 1
            return 0 <= i < count - 1 and c[i] == c[i + 1] >= 0 and abs(diff(i)) <= MAX_HEADING_JUMP

        for i in range(count):
            if link(i) and link(i - 1):
                value = 0.5 * (diff(i) + diff(i - 1)) / step
            elif link(i) and link(i + 1):
                value = (1.5 * diff(i) - 0.5 * diff(i + 1)) / step
            elif link(i - 1) and link(i - 2):
                value = (1.5 * diff(i - 1) - 0.5 * diff(i - 2)) / step
            elif link(i):
                value = diff(i) / step
            elif link(i - 1):
                value = diff(i - 1) / step
            else:
                continue
            derivative[line + (i,)], valid[line + (i,)] = value, True
    return np.moveaxis(derivative, -1, axis), np.moveaxis(valid, -1, axis)


def test_small_field_nodes_and_derivatives_equal_an_independent_stencil(monkeypatch):
    """A small non-square field off the origin: node coordinates, the synthesis at every node, and
    the derivatives of the documented rules (pieces = word and v; nodes closer than two steps to
    the landmark carry none); evaluating it in tiny blocks changes nothing."""
    from visiwalk.planner import field as field_module

    goal, landmark, fov, step = (-2.0, 0.8, 0.0), (0.3, -0.4), FOV(math.radians(15.0)), 0.1
    extent = (-5.0, 2.4, -2.6, 3.1)
    field = HeadingField.compute(goal=goal, fov=fov, landmark=landmark, extent=extent, resolution=step,
                                 lateral_width=0.3)
    assert field.x.size == 75 and field.y.size == 58 and field.shape == (58, 75)
    np.testing.assert_allclose(field.x, -5.0 + 0.1 * np.arange(75), atol=1e-12)
    np.testing.assert_allclose(field.y, -2.6 + 0.1 * np.arange(58), atol=1e-12)
    grid_x, grid_y = np.meshgrid(field.x, field.y)
    many = synthesize(np.stack([grid_x, grid_y], axis=-1), goal[:2], fov, landmark)
    for name in ("theta", "v", "omega", "length", "region", "side"):
        np.testing.assert_array_equal(getattr(field, name), getattr(many, name), err_msg=name)
    singular = np.hypot(grid_x - landmark[0], grid_y - landmark[1]) < 2 * step
    label = np.where((many.region >= 0) & ~singular, many.region * 3 + many.v.astype(int) + 1, -1)
    dx, valid_x = _stencil_oracle(many.theta, label, step, axis=1)
    dy, valid_y = _stencil_oracle(many.theta, label, step, axis=0)
    valid = valid_x & valid_y
    np.testing.assert_array_equal(field.derivative_valid, valid)
    np.testing.assert_allclose(field.dtheta_dx, np.where(valid, dx, 0.0), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(field.dtheta_dy, np.where(valid, dy, 0.0), rtol=1e-12, atol=1e-12)
    # The scene has every smooth piece the derivatives must keep apart, T*T S next to T S included.
    assert {WORDS.index(word) for word in ("S", "S T", "T*T", "T*T S", "T S")} <= set(np.unique(many.region))
    # ... and T*T S (forward) next to T S (backward) with a heading step below the jump limit: only
    # the labels keep them apart there.
    forward_tts = (many.region == WORDS.index("T*T S")) & (many.v == 1)
    backward_ts = (many.region == WORDS.index("T S")) & (many.v == -1)
    touching = 0
    for axis in (0, 1):
        first, second = (np.moveaxis(mask, axis, 0) for mask in (forward_tts, backward_ts))
        small = np.abs(wrap_angles(np.diff(np.moveaxis(many.theta, axis, 0), axis=0))) <= math.pi / 3
        touching += ((first[1:] & second[:-1] | second[1:] & first[:-1]) & small).sum()
    assert touching >= 1
    assert valid_x.sum() != valid.sum() != valid_y.sum()  # each axis invalidates its own nodes
    monkeypatch.setattr(field_module, "_BLOCK_NODES", 37)  # 1 row, 37-node column blocks
    blocked = HeadingField.compute(goal=goal, fov=fov, landmark=landmark, extent=extent, resolution=step,
                                   lateral_width=0.3)
    for name in ("theta", "dtheta_dx", "dtheta_dy", "derivative_valid", "locus_distance", "lateral"):
        np.testing.assert_array_equal(getattr(blocked, name), getattr(field, name), err_msg=name)
    # Lateral mode: yaw rate eps / rho at the node.
    band_iy, band_ix = np.argwhere(field.lateral)[0]
    lateral = field.linearization(field.x[band_ix], field.y[band_iy])
    rho = math.hypot(field.x[band_ix] - landmark[0], field.y[band_iy] - landmark[1])
    assert lateral.mode == "lateral" and lateral.omega == pytest.approx(lateral.lateral_sign / rho)
    assert lateral.lateral_sign == field.side[band_iy, band_ix]


def test_wide_fov_lateral_band_lies_along_the_locus_in_the_straight_line_region():
    """phi >= pi/2: the band is the straight-line region's cells within half the width of the locus."""
    field = HeadingField.compute(goal=(-2.0, 0.8), fov=FOV(math.radians(100.0)), landmark=(0.3, -0.4),
                                 extent=(-3.0, 1.5, -1.5, 1.9), resolution=0.1, lateral_width=0.4)
    expected = (field.region == WORDS.index("S")) & (field.locus_distance <= 0.2)
    assert expected.sum() > 20
    np.testing.assert_array_equal(field.lateral, expected)
    np.testing.assert_array_equal(field.lateral_sign, np.where(expected, field.side, 0))


@pytest.mark.parametrize(("arguments", "message"), [
    ({"extent": (0.0, 1.0, 1.0, 0.0)}, "ymin < ymax"),
    ({"extent": (0.0, 1.0, 0.5, 0.5)}, "ymin < ymax"),
    ({"extent": (0.0, 0.0, 0.0, 1.0)}, "xmin < xmax"),
    ({"extent": (0.0, 1.0, math.nan, 1.0)}, "finite"),
    ({"resolution": math.inf}, "resolution"),
    ({"resolution": -0.1}, "resolution"),
    ({"lateral_width": -0.01}, "lateral width"),
    ({"lateral_width": math.nan}, "lateral width"),
])
def test_compute_rejects_each_bad_argument(arguments, message):
    values = {"goal": (-2.0, 0.8), "fov": FOV(0.5), "extent": (-3.0, -1.0, 0.0, 1.0), "resolution": 0.5,
              **arguments}
    with pytest.raises(ValueError, match=message):
        HeadingField.compute(**values)


def test_load_rejects_another_format_version_and_mismatched_grids(tmp_path):
    field = HeadingField.compute(goal=(-2.0, 0.8), fov=FOV(0.5), extent=(-3.0, -1.0, 0.0, 1.5),
                                 resolution=0.5)
    assert field.shape == (4, 5)
    arrays = field._arrays()
    np.savez(tmp_path / "version.npz", **{**arrays, "format_version": np.array(2)})
    with pytest.raises(InputError, match="version.npz: heading field format 2 is not supported"):
        HeadingField.load(tmp_path / "version.npz")
    np.savez(tmp_path / "shape.npz", **{**arrays, "lateral": arrays["lateral"].T})
    with pytest.raises(InputError, match=r"shape.npz: grid lateral has shape \(5, 4\), expected \(4, 5\)"):
        HeadingField.load(tmp_path / "shape.npz")
    np.savez(tmp_path / "good.npz", **arrays)
    loaded = HeadingField.load(tmp_path / "good.npz")
    assert loaded.goal == field.goal and loaded.landmark == field.landmark and loaded.fov == field.fov
    assert loaded.extent == field.extent == (-3.0, -1.0, 0.0, 1.5)


@pytest.fixture(scope="module", params=[30.0, 45.0, 60.0], ids=lambda deg: f"phi{deg:g}")
def field(request) -> HeadingField:
    return HeadingField.compute(goal=GOAL, fov=FOV(math.radians(request.param)),
                                landmark=(0.0, 0.0), extent=EXTENT, resolution=0.05,
                                lateral_width=0.4)


def _labels(field: HeadingField) -> np.ndarray:
    return np.where(field.region >= 0, field.region.astype(int) * 3 + field.v.astype(int) + 1, -1)


def test_grid_layout_and_values_match_the_synthesis(field):
    assert field.shape == (field.y.size, field.x.size) == (141, 181)
    assert field.x[0] == EXTENT[0] and field.x[-1] == pytest.approx(EXTENT[1])
    assert field.goal.yaw == pytest.approx(0.4)
    rng = np.random.default_rng(2)
    for iy, ix in zip(rng.integers(0, field.shape[0], 60), rng.integers(0, field.shape[1], 60),
                      strict=True):
        start = (field.x[ix], field.y[iy])
        if field.region[iy, ix] < 0:
            continue
        path = optimal_path(start, GOAL[:2], field.fov)
        theta, v, omega = path.initial_control
        assert field.length[iy, ix] == pytest.approx(path.length, rel=1e-9)
        assert WORDS[field.region[iy, ix]] == path.word
        assert math.remainder(field.theta[iy, ix] - theta, 2 * math.pi) == pytest.approx(0, abs=1e-7)
        assert (field.v[iy, ix], field.omega[iy, ix]) == pytest.approx((v, omega))
    goal_index = field.nearest_index(*GOAL[:2])
    assert field.region[goal_index] == -1 and not field.derivative_valid[goal_index]


def _check_derivatives_inside_smooth_regions(field: HeadingField) -> np.ndarray:
    """Grid derivatives vs central differences (1e-6 m) of the exact synthesis."""
    grid_x, grid_y = np.meshgrid(field.x, field.y)
    labels = _labels(field)
    # "Inside": the 7 x 7 neighbourhood is one smooth piece (theta* has a square-root
    # profile at some borders, e.g. S T | T*T, where no grid derivative is accurate).
    interior = (minimum_filter(labels, 7, mode="nearest") == maximum_filter(labels, 7, mode="nearest"))
    interior &= labels >= 0
    interior &= np.hypot(grid_x - field.landmark[0], grid_y - field.landmark[1]) > 0.3
    assert field.derivative_valid[interior].all()
    # Inside, the grid uses central differences of the unwrapped heading.
    inner = interior[1:-1, 1:-1]
    theta = field.theta
    central_x = np.remainder(theta[1:-1, 2:] - theta[1:-1, :-2] + np.pi, 2 * np.pi) - np.pi
    central_y = np.remainder(theta[2:, 1:-1] - theta[:-2, 1:-1] + np.pi, 2 * np.pi) - np.pi
    assert field.dtheta_dx[1:-1, 1:-1][inner] == pytest.approx(
        central_x[inner] / (2 * field.resolution), abs=1e-9)
    assert field.dtheta_dy[1:-1, 1:-1][inner] == pytest.approx(
        central_y[inner] / (2 * field.resolution), abs=1e-9)
    points = np.stack([grid_x[interior], grid_y[interior]], axis=-1)
    epsilon = 1e-6
    for offset, grid in (((epsilon, 0.0), field.dtheta_dx), ((0.0, epsilon), field.dtheta_dy)):
        plus = synthesize(points + offset, field.goal.xy, field.fov, field.landmark)
        minus = synthesize(points - np.array(offset), field.goal.xy, field.fov, field.landmark)
        exact = np.remainder(plus.theta - minus.theta + np.pi, 2 * np.pi) - np.pi
        exact /= 2 * epsilon
        error = np.abs(grid[interior] - exact)
        assert (error <= 0.03 * np.abs(exact) + 0.035).all(), error.max()
    return interior


def test_derivatives_agree_with_finite_differences_inside_smooth_regions(field):
    interior = _check_derivatives_inside_smooth_regions(field)
    assert interior.sum() > 15_000


def test_derivatives_unwrap_the_heading_where_it_crosses_pi():
    # Goal (3, 0): theta* ~ pi in the forward wedge beyond it (x > 3), wrapping to -pi.
    field = HeadingField.compute(goal=(3.0, 0.0, 0.0), fov=FOV(math.radians(45.0)),
                                 landmark=(0.0, 0.0), extent=(2.0, 7.0, -2.0, 2.0), resolution=0.05)
    interior = _check_derivatives_inside_smooth_regions(field)
    crossing = interior & (np.abs(field.theta) > math.pi - 0.05)
    assert crossing.sum() > 50
    assert (field.theta[crossing] > 0).any() and (field.theta[crossing] < 0).any()


def test_derivatives_are_never_taken_across_a_discontinuity(field):
    labels = _labels(field)
    # Both x-neighbours in another piece: no x-derivative, so the cell is marked invalid.
    isolated_x = np.zeros(labels.shape, dtype=bool)
    isolated_x[:, 1:-1] = (labels[:, 1:-1] != labels[:, 2:]) & (labels[:, 1:-1] != labels[:, :-2])
    isolated_y = np.zeros(labels.shape, dtype=bool)
    isolated_y[1:-1] = (labels[1:-1] != labels[2:]) & (labels[1:-1] != labels[:-2])
    assert not field.derivative_valid[isolated_x | isolated_y].any()
    # Across the locus of in-place rotations theta* jumps by ~2 phi: the pieces differ.
    jumps = np.abs(np.remainder(np.diff(field.theta, axis=1) + np.pi, 2 * np.pi) - np.pi)
    big = jumps > 0.5
    assert big.any()
    assert (labels[:, 1:][big] != labels[:, :-1][big]).all() or (
        np.hypot(*np.meshgrid(field.x[1:], field.y))[big] < 0.6).all()
    valid = field.derivative_valid
    assert np.abs(field.dtheta_dx[valid]).max() < 1.0 / field.resolution
    assert (field.dtheta_dx[~valid] == 0).all() and (field.dtheta_dy[~valid] == 0).all()


def _doc_locus(field: HeadingField, count: int = 20000) -> np.ndarray:
    """The eye of synthesis.md from its own formulas (circle arc and spiral), world frame."""
    phi = field.fov.half_angle
    tau = -2 * math.tan(phi) * math.log(math.sin(phi))
    rho_goal = 3.0
    centre = math.sin(phi) ** 2 * np.exp(-1j * tau) * rho_goal / 2 * (1 + 1j / math.tan(phi))
    radius = rho_goal * math.sin(phi) / 2
    circle = centre + radius * np.exp(1j * np.linspace(0, 2 * math.pi, count))
    angle = np.angle(circle)
    arc = circle[(angle >= -tau - phi - 1e-12) & (angle <= -tau + 1e-12)]
    psi = np.linspace(-tau, 0.0, count)
    spiral = rho_goal * np.exp(psi / math.tan(phi)) * np.exp(1j * psi)
    canonical = np.concatenate([arc, spiral])
    world = np.concatenate([canonical, canonical.conjugate()]) * np.exp(1j * math.pi)
    return np.stack([world.real, world.imag], axis=-1)


def test_lateral_band_surrounds_the_locus_and_points_to_the_goal_side(field):
    grid_x, grid_y = np.meshgrid(field.x, field.y)
    locus = _doc_locus(field)
    near = np.isin(field.region, LOCUS_REGIONS)
    cells = np.stack([grid_x[near], grid_y[near]], axis=-1)
    distance, _ = cKDTree(locus).query(cells)
    lateral = field.lateral[near]
    assert lateral.sum() > 100
    half = 0.5 * field.lateral_width
    assert (distance[lateral] <= half + 0.01).all()
    assert (distance[~lateral] >= half - 0.01).all()
    assert not field.lateral[~near].any()
    assert (field.lateral_sign[field.lateral] == field.side[field.lateral]).all()
    assert (field.lateral_sign[~field.lateral] == 0).all()
    # Walking eps (-sin psi, cos psi) reduces the polar angle left to sweep to the goal.
    band_x, band_y = grid_x[field.lateral], grid_y[field.lateral]
    sign = field.lateral_sign[field.lateral]
    psi = np.arctan2(band_y, band_x)
    moved = psi + sign * 1e-3 / np.hypot(band_x, band_y)
    before = np.abs(wrap_angles(psi - math.pi))
    after = np.abs(wrap_angles(moved - math.pi))
    assert (after < before).all()


def test_linearization_modes(field):
    band_iy, band_ix = np.argwhere(field.lateral)[len(np.argwhere(field.lateral)) // 2]
    x, y = field.x[band_ix] + 0.01, field.y[band_iy] - 0.02
    lateral = field.linearization(x, y)
    assert lateral.mode == "lateral" and lateral.index == (band_iy, band_ix)
    assert lateral.v == 0.0 and lateral.lateral_sign in (1, -1)
    psi = math.atan2(lateral.y0, lateral.x0)
    # Faces the landmark; heading derivatives are those of atan2(y, x) + pi.
    facing = math.atan2(-lateral.y0, -lateral.x0)
    assert math.remainder(lateral.theta0 - facing, 2 * math.pi) == pytest.approx(0.0, abs=1e-12)
    rho2 = lateral.x0**2 + lateral.y0**2
    assert (lateral.dtheta_dx, lateral.dtheta_dy) == pytest.approx((-lateral.y0 / rho2,
                                                                    lateral.x0 / rho2))
    assert lateral.velocity_direction == pytest.approx(
        (-lateral.lateral_sign * math.sin(psi), lateral.lateral_sign * math.cos(psi)))
    plain = field.linearization(-5.0, 1.0)
    iy, ix = plain.index
    assert plain.mode == "nonholonomic" and plain.lateral_sign == 0
    assert abs(plain.x0 + 5.0) <= field.resolution / 2 and abs(plain.y0 - 1.0) <= field.resolution / 2
    assert (plain.theta0, plain.dtheta_dx, plain.dtheta_dy, plain.v) == (
        field.theta[iy, ix], field.dtheta_dx[iy, ix], field.dtheta_dy[iy, ix], field.v[iy, ix])
    assert plain.velocity_direction == pytest.approx(
        (plain.v * math.cos(plain.theta0), plain.v * math.sin(plain.theta0)))
    assert field.theta_at(-5.0, 1.0) == plain.theta0
    assert field.theta_at(np.array([-5.0, 0.0]), np.array([1.0, 3.0])).shape == (2,)
    assert field.contains(0.0, 0.0) and not field.contains(3.5, 0.0)
    assert field.contains(np.array([0.0, 9.0]), np.array([0.0, 0.0])).tolist() == [True, False]


def test_linearization_rejects_non_finite_points(field):
    for x, y in ((math.nan, 0.0), (0.0, math.nan), (math.inf, 0.0), (0.0, -math.inf)):
        with pytest.raises(ValueError, match="finite"):
            field.linearization(x, y)


def test_linearization_marks_points_outside_the_grid(field):
    xmin, xmax, ymin, ymax = field.extent
    inner = field.linearization(0.5 * (xmin + xmax), 0.5 * (ymin + ymax))
    assert inner.inside
    corner = field.linearization(xmin, ymin)
    assert corner.inside and corner.index == (0, 0)
    last = (field.y.size - 1, field.x.size - 1)
    for x, y, index in ((xmin - 1.0, ymin, (0, 0)), (xmax + 0.2, ymax + 3.0, last),
                        (xmin - 1e-6, 0.5 * (ymin + ymax), None)):
        outside = field.linearization(x, y)
        assert not outside.inside and not field.contains(x, y)
        if index is not None:
            assert outside.index == index  # the nearest border node, as before
    # positional construction (12 fields) still works and defaults to inside
    values = [getattr(inner, name) for name in (
        "x0", "y0", "theta0", "dtheta_dx", "dtheta_dy", "v", "omega", "mode", "lateral_sign",
        "velocity_direction", "derivative_valid", "index")]
    assert type(inner)(*values) == inner


def test_width_zero_disables_the_band():
    fov = FOV(math.radians(45.0))
    field = HeadingField.compute(goal=GOAL, fov=fov, extent=(-4, 1, -2, 2), resolution=0.1,
                                 lateral_width=0.0)
    assert not field.lateral.any()


def test_save_load_round_trip(field, tmp_path):
    path = tmp_path / "field.npz"
    field.save(path)
    loaded = HeadingField.load(path)
    for name in ("x", "y", "theta", "dtheta_dx", "dtheta_dy", "derivative_valid", "v", "omega",
                 "length", "region", "side", "locus_distance", "lateral", "lateral_sign"):
        original, copy = getattr(field, name), getattr(loaded, name)
        assert copy.dtype == original.dtype and np.array_equal(copy, original), name
    assert loaded.goal == field.goal and loaded.landmark == field.landmark
    assert loaded.fov == field.fov and loaded.resolution == field.resolution
    assert loaded.lateral_width == field.lateral_width
    assert loaded.linearization(-1.0, 0.7) == field.linearization(-1.0, 0.7)


def test_load_rejects_bad_files(tmp_path):
    junk = tmp_path / "junk.npz"
    junk.write_bytes(b"not a zip")
    with pytest.raises(InputError, match="junk.npz: not a visiwalk field file"):
        HeadingField.load(junk)
    other = tmp_path / "other.npz"
    np.savez(other, theta=np.zeros((2, 2)))
    with pytest.raises(InputError, match="other.npz: not a visiwalk field file .missing"):
        HeadingField.load(other)
    array = tmp_path / "array.npy"
    np.save(array, np.zeros(3))
    with pytest.raises(InputError, match="array.npy: not a visiwalk field file"):
        HeadingField.load(array)
    pickled = tmp_path / "pickled.npz"
    with open(pickled, "wb") as handle:  # np.save(path) would append .npy
        np.save(handle, np.array([{"a": 1}], dtype=object), allow_pickle=True)
    with pytest.raises(InputError, match="pickled.npz: not a visiwalk field file") as raised:
        HeadingField.load(pickled)
    assert "pickled" not in str(raised.value).split(":", 1)[1]
    broken = tmp_path / "broken.npz"
    broken.write_bytes(b"PK\x03\x04" + b"\x00" * 40)
    with pytest.raises(InputError, match="broken.npz: cannot read heading field"):
        HeadingField.load(broken)
    with pytest.raises(InputError):
        HeadingField.load(tmp_path / "missing.npz")


def test_compute_rejects_bad_values():
    fov = FOV(math.radians(30.0))
    with pytest.raises(ValueError, match="resolution"):
        HeadingField.compute(goal=GOAL, fov=fov, extent=EXTENT, resolution=0.0)
    with pytest.raises(ValueError, match="xmin < xmax"):
        HeadingField.compute(goal=GOAL, fov=fov, extent=(1, 0, 0, 1))
    with pytest.raises(ValueError, match="goal coincides with the landmark"):
        HeadingField.compute(goal=(1.0, 1.0, 0.0), fov=fov, landmark=(1.0, 1.0), extent=EXTENT)
    with pytest.raises(ValueError, match="too large"):
        HeadingField.compute(goal=GOAL, fov=fov, extent=(-1e3, 1e3, -1e3, 1e3), resolution=0.01)


def test_wide_fov_field_is_straight_lines():
    field = HeadingField.compute(goal=GOAL, fov=FOV(math.radians(120.0)), extent=(-5, 2, -2, 2),
                                 resolution=0.1)
    defined = field.region >= 0
    assert set(np.unique(field.region[defined]).tolist()) <= {WORDS.index("S"), WORDS.index("S(O)S")}
    grid_x, grid_y = np.meshgrid(field.x, field.y)
    # Collinear behind-the-landmark nodes have length rho_Q + rho_P: also the distance.
    assert field.length[defined] == pytest.approx(np.hypot(grid_x + 3, grid_y)[defined], abs=1e-9)


# ---------------------------------------------------------------------------
# CLI
# ---------------------------------------------------------------------------


def test_cli_writes_the_field_and_the_plot(tmp_path, capsys):
    output, picture = tmp_path / "field.npz", tmp_path / "field.png"
    code = main(["field", "--goal", "-3", "0", "0.4", "--landmark", "0", "0", "--fov", "30",
                 "--extent", "-5", "2", "-2", "2", "--resolution", "0.05", "--lateral-width",
                 "0.3", "-o", str(output), "--plot", str(picture), "--lateral"])
    assert code == 0
    text = capsys.readouterr().out
    assert "heading field 141 x 81 nodes" in text and "wrote" in text
    loaded = HeadingField.load(output)
    assert loaded.lateral_width == 0.3 and loaded.goal.yaw == pytest.approx(0.4)
    assert picture.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize(
    ("arguments", "message"),
    [
        (["--fov", "0"], "--fov must be a half angle in (0, 180)"),
        (["--fov", "180"], "--fov must be a half angle in (0, 180)"),
        (["--fov", "30", "--resolution", "0"], "--resolution must be > 0"),
        (["--fov", "30", "--resolution", "-1"], "--resolution must be > 0"),
        (["--fov", "30", "--lateral-width", "-0.1"], "--lateral-width must be >= 0"),
        (["--fov", "30", "--extent", "1", "0", "0", "1"], "--extent must satisfy"),
        (["--fov", "nan"], "finite"),
    ],
)
def test_cli_rejects_bad_values_with_one_line(tmp_path, capsys, arguments, message):
    output = tmp_path / "field.npz"
    code = main(["field", "--goal", "-3", "0", "0", "--landmark", "0", "0", *arguments,
                 "-o", str(output)])
    assert code == 2
    error = capsys.readouterr().err
    assert message in error and error.count("\n") == 1
    assert not output.exists()


def test_cli_rejects_goal_at_landmark_and_bad_outputs(tmp_path, capsys):
    base = ["field", "--landmark", "1", "1", "--fov", "30"]
    assert main([*base, "--goal", "1", "1", "0", "-o", str(tmp_path / "f.npz")]) == 2
    assert "at the landmark" in capsys.readouterr().err
    assert main([*base, "--goal", "0", "0", "0", "-o", str(tmp_path / "f.txt")]) == 2
    assert "must end with .npz" in capsys.readouterr().err
    assert main([*base, "--goal", "0", "0", "0", "-o", str(tmp_path / "f.npz"), "--plot",
                 str(tmp_path / "f.gif")]) == 2
    assert "plot must end with" in capsys.readouterr().err
    assert main([*base, "--goal", "0", "0", "0", "-o", str(tmp_path / "nowhere" / "f.npz")]) == 2
    assert "does not exist" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


# ---------------------------------------------------------------------------
# The derivative stencils and the lateral linearisation on their own (issue 15).
# ---------------------------------------------------------------------------


def test_derivative_stencils_are_exact_on_quadratics_piece_by_piece():
    """Central and second-order one-sided differences are exact on a quadratic; one node pieces invalid."""
    from visiwalk.planner.field import _blocked_derivative, _derivative

    step = 0.05
    x = np.arange(12) * step
    y = np.arange(7) * step
    xx, yy = np.meshgrid(x, y, indexing="ij")
    theta = 0.4 * xx**2 - 0.7 * xx + 0.3 * yy**2 + 0.2 * yy + 0.1 * xx * yy
    label = np.zeros(theta.shape, dtype=int)
    label[5:, :] = 1  # a label change between i = 4 and 5: never differentiate across it
    label[11, :] = 2  # a one-node piece along x
    dx, valid_x = _derivative(theta, label, step, 0)
    exact_dx = 0.8 * xx - 0.7 + 0.1 * yy
    assert valid_x[:11].all() and not valid_x[11].any()
    np.testing.assert_allclose(dx[:11], exact_dx[:11], atol=1e-9)
    dy, valid_y = _derivative(theta, label, step, 1)
    assert valid_y.all()
    np.testing.assert_allclose(dy, 0.6 * yy + 0.2 + 0.1 * xx, atol=1e-9)
    blocked, blocked_valid = _blocked_derivative(theta, label, step, 1)
    np.testing.assert_array_equal(blocked, dy)
    np.testing.assert_array_equal(blocked_valid, valid_y)
    # Undefined cells (label < 0) are never valid; a two-node piece is first-order exact on lines.
    label2 = np.full((6, 1), -1)
    label2[2:4, 0] = 3
    line = (np.arange(6) * 0.3 * step).reshape(6, 1)
    line[[0, 1, 4, 5], 0] = [0.5, -0.4, 0.9, 0.2]  # outside the piece: must not be used
    d, valid = _derivative(line, label2, step, 0)
    np.testing.assert_array_equal(valid[:, 0], [False, False, True, True, False, False])
    np.testing.assert_allclose(d[2:4, 0], 0.3, atol=1e-12)
    # A jump above MAX_HEADING_JUMP breaks the link.
    jump = np.array([[0.0], [0.01], [0.02], [2.0], [2.01], [2.02]])
    d, valid = _derivative(jump, np.zeros((6, 1), dtype=int), 0.01, 0)
    np.testing.assert_allclose(d[:, 0], 1.0, atol=1e-9)
    assert valid.all()


def test_lateral_polar_angle_gradient_matches_finite_differences():
    from visiwalk.planner.field import lateral_polar_angle

    rng = np.random.default_rng(15)
    for _ in range(50):
        x0, y0, lx, ly = rng.uniform(-4.0, 4.0, 4)
        if math.hypot(x0 - lx, y0 - ly) < 0.2:
            continue
        polar, (gx, gy) = lateral_polar_angle(x0, y0, (lx, ly))
        assert polar == pytest.approx(math.atan2(y0 - ly, x0 - lx), abs=1e-15)
        h = 1e-6
        fx = math.remainder(math.atan2(y0 - ly, x0 + h - lx) - math.atan2(y0 - ly, x0 - h - lx),
                            2 * math.pi) / (2 * h)
        fy = math.remainder(math.atan2(y0 + h - ly, x0 - lx) - math.atan2(y0 - h - ly, x0 - lx),
                            2 * math.pi) / (2 * h)
        assert gx == pytest.approx(fx, rel=1e-5, abs=1e-7)
        assert gy == pytest.approx(fy, rel=1e-5, abs=1e-7)
    # At the landmark the radius is floored: finite, no division by zero.
    polar, gradient = lateral_polar_angle(1.0, 2.0, (1.0, 2.0))
    assert all(math.isfinite(value) for value in (polar, *gradient))


def test_nonholonomic_velocity_direction_is_the_first_motion_of_the_optimal_path(field):
    """Oracle: the first sampled step of optimal_path from the node (backward nodes move opposite to
    their heading), for forward and backward nodes alike."""
    rng = np.random.default_rng(12)
    seen = {1.0: 0, -1.0: 0}
    for iy, ix in zip(rng.integers(0, field.shape[0], 400), rng.integers(0, field.shape[1], 400),
                      strict=True):
        if field.region[iy, ix] < 0 or field.lateral[iy, ix] or field.v[iy, ix] == 0.0:
            continue
        node = (float(field.x[ix]), float(field.y[iy]))
        if math.hypot(*node) < 0.2 or math.dist(node, GOAL[:2]) < 0.2:
            continue
        linear = field.linearization(*node)
        assert linear.mode == "nonholonomic" and linear.index == (iy, ix)
        path = optimal_path(node, GOAL[:2], field.fov)
        rows = path.sample(1e-4)
        moving = np.flatnonzero(np.hypot(*(rows[:, :2] - node).T) > 0)[0]
        motion = (rows[moving, :2] - node) / np.hypot(*(rows[moving, :2] - node))
        assert linear.velocity_direction == pytest.approx(tuple(motion), abs=1e-3)
        seen[linear.v] += 1
    assert min(seen.values()) > 5, seen


def test_contains_checks_each_axis_against_its_own_extent(field):
    """EXTENT is not square (x to 3.0 m, y to 3.5 m): oracle = the node range per axis."""
    rng = np.random.default_rng(4)
    x = rng.uniform(-7.0, 4.0, 2000)
    y = rng.uniform(-4.5, 4.5, 2000)
    expected = (x >= field.x[0]) & (x <= field.x[-1]) & (y >= field.y[0]) & (y <= field.y[-1])
    np.testing.assert_array_equal(field.contains(x, y), expected)
    assert field.contains(0.0, 3.4) and not field.contains(3.4, 0.0)
    assert field.contains(-5.9, -3.4) and not field.contains(-3.4, -6.0)
    # one point at a time (Python floats, numpy scalars, the node range's ends, NaN): the same answers
    edges = [float(field.x[0]), float(field.x[-1]), float(field.y[0]), float(field.y[-1]), math.nan]
    points = [*zip(x[:300].tolist(), y[:300].tolist(), strict=True),
              *((a, b) for a in edges for b in edges), *zip(x[300:310], y[300:310], strict=True)]
    for px, py in points:
        assert field.contains(px, py) == bool(field.contains(np.array([px]), np.array([py]))[0]), (px, py)


def test_no_derivative_is_taken_within_two_grid_steps_of_the_landmark(field):
    """The heading turns by 2 pi around the landmark: its nodes there carry no derivative."""
    gx, gy = np.meshgrid(field.x, field.y)
    near = np.hypot(gx, gy) < 2.0 * field.resolution
    assert near.sum() >= 9
    assert not field.derivative_valid[near].any()
    assert (field.dtheta_dx[near] == 0.0).all() and (field.dtheta_dy[near] == 0.0).all()
