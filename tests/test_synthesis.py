"""Shortest FOV-constrained DDR paths: oracle, exact sampling, partition, feedback."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from oracle_lattice import lattice_distances
from shapely.geometry import LineString, Point

from visiwalk.maps.types import FOV, Pose2D, bearing, wrap_angles
from visiwalk.planner.canonical import UNDEFINED_REGION, WORDS, as_point, constants, solve_canonical
from visiwalk.planner.optimal_path import OptimalPath, optimal_path
from visiwalk.planner.partition import rotation_locus, special_points
from visiwalk.planner.primitives import Line, Rotation, Spiral
from visiwalk.planner.synthesis import synthesize

GOAL = (-3.0, 0.0)


def _word_index(word: str) -> int:
    return WORDS.index(word)


# ---------------------------------------------------------------------------
# Conventions and straight lines, each against an oracle that does not use the
# solver (first in the file: fast, they stop a mutation run early).
# ---------------------------------------------------------------------------


def _straight_line_admissible(start, goal, landmark, phi: float) -> int:
    """+1 / -1 if the forward / backward straight segment keeps the landmark within phi (dense
    sampling of the bearing along it, with a margin), 0 if neither does, None if too close to call."""
    start, goal, landmark = (np.asarray(value, dtype=float) for value in (start, goal, landmark))
    d = goal - start
    points = start + np.linspace(0.0, 1.0, 2001)[:, None] * d
    verdicts = []
    for direction in (1, -1):
        heading = math.atan2(direction * d[1], direction * d[0])
        worst = np.abs(bearing(points, heading, landmark)).max()
        if abs(worst - phi) < 1e-6:
            return None
        verdicts.append(worst < phi)
    return 1 if verdicts[0] else -1 if verdicts[1] else 0


# The canonical curve of docs/synthesis.md, straight from its table (an oracle that does not use
# planner.canonical): polar angle psi(rho, h) and arc length s(rho, h) of each arm, cusp at psi = 0.


def _table_arm(arm: str, rho: float, h: float, phi: float) -> tuple[float, float]:
    sin, cos, tan = math.sin(phi), math.cos(phi), math.tan(phi)
    tau = -2.0 * tan * math.log(sin)
    if arm in ("S_in", "S_out"):
        psi = tau + (math.acos(min(h / rho, 1.0)) - (math.pi / 2 - phi))
        s = math.sqrt(max(rho * rho - h * h, 0.0))
    else:
        psi = tan * math.log(rho / (h * sin))
        s = (rho - h * sin) / cos
    return (-psi, -s) if arm.endswith("_in") else (psi, s)


def _table_h_range(arm: str, rho: float, phi: float) -> tuple[float, float]:
    """Heights h for which the arm reaches radius rho (lines: rho >= h / sin; spirals between)."""
    sin = math.sin(phi)
    return (1e-12, rho * sin) if arm.startswith("S") else (rho * sin, rho / sin)


#: First and last arm of each word with both ends on the canonical curve.
_TABLE_WORDS = {"T*T": ("T_in", "T_out"), "S T*T S": ("S_in", "S_out"), "S T": ("S_in", "T_in"),
                "S T*T": ("S_in", "T_out"), "T*T S": ("T_in", "S_out"), "T S": ("T_out", "S_out")}


def _table_word(word: str, a: float, b: float, delta: float, phi: float):
    """``(length, h)`` of ``word`` from radius a to radius b sweeping delta, or None (no such arc)."""
    from scipy.optimize import brentq

    arm_q, arm_p = _TABLE_WORDS[word]
    low_q, high_q = _table_h_range(arm_q, a, phi)
    low_p, high_p = _table_h_range(arm_p, b, phi)
    low, high = max(low_q, low_p), min(high_q, high_p)
    if not low < high:
        return None

    def sweep(h):
        return _table_arm(arm_p, b, h, phi)[0] - _table_arm(arm_q, a, h, phi)[0] - delta

    if sweep(low) * sweep(high) > 0.0:
        return None
    h = brentq(sweep, low, high, xtol=1e-15, rtol=1e-15, maxiter=200)
    return _table_arm(arm_p, b, h, phi)[1] - _table_arm(arm_q, a, h, phi)[1], h


def _table_optimum(start, goal, landmark, phi: float):
    """``(word, length, (theta, v, omega), arrival heading)`` of the shortest admissible word,
    re-derived here: the straight segment when its dense bearing check passes, S(O)S behind
    (delta >= 2 phi + 2 tau), else the shortest canonical arc. Headings from the kinematics of the
    primitives' docstring: v = +1 on the incoming arms, -1 on the outgoing ones, |bearing| =
    asin(h / rho) on a line and phi on a spiral, its sign making the polar angle sweep towards the
    goal (sign sigma v), heading psi + pi - bearing, yaw rate v sin(bearing) / rho on spirals."""
    (qx, qy), (gx, gy), (lx, ly) = start, goal, landmark
    a, b = math.hypot(qx - lx, qy - ly), math.hypot(gx - lx, gy - ly)
    psi_q, psi_p = math.atan2(qy - ly, qx - lx), math.atan2(gy - ly, gx - lx)
    swept = math.remainder(psi_q - psi_p, 2 * math.pi)
    sigma, delta = (1, -swept) if swept <= 0.0 else (-1, swept)
    verdict = _straight_line_admissible(start, goal, landmark, phi)
    assert verdict is not None, "too close to the straight segment's border to call"
    if verdict:
        heading = math.atan2(verdict * (gy - qy), verdict * (gx - qx))
        return "S", math.hypot(gx - qx, gy - qy), (heading, verdict, 0.0), heading
    tau = -2.0 * math.tan(phi) * math.log(math.sin(phi))
    if delta >= 2 * phi + 2 * tau:
        return "S(O)S", a + b, (math.atan2(ly - qy, lx - qx), 1, 0.0), psi_p + math.pi
    found = {word: _table_word(word, a, b, delta, phi) for word in _TABLE_WORDS}
    word = min((word for word in found if found[word] is not None), key=lambda word: found[word][0])
    length, h = found[word]

    def motion(arm: str, rho: float, psi: float):
        v = 1 if arm.endswith("_in") else -1
        alpha = sigma * v * (math.asin(min(h / rho, 1.0)) if arm.startswith("S") else phi)
        omega = v * math.sin(alpha) / rho if arm.startswith("T") else 0.0
        return math.remainder(psi + math.pi - alpha, 2 * math.pi), v, omega

    first, last = _TABLE_WORDS[word]
    return word, length, motion(first, a, psi_q), motion(last, b, psi_p)[0]


#: An asymmetric scene: landmark off the origin, goal at polar angle 2.3 rad, phi = 40 deg.
_SCENE_LANDMARK = (0.4, -0.7)
_SCENE_GOAL = (0.4 + 2.5 * math.cos(2.3), -0.7 + 2.5 * math.sin(2.3))
#: (word, rho_Q, delta) well inside each word's region at phi = 40 deg (stable under +-0.1 m, +-0.05 rad).
_SCENE_POINTS = [("S", 4.25, 0.1), ("S", 1.0, 0.1), ("S T", 5.75, 0.5), ("S T*T", 5.0, 1.5),
                 ("S T*T S", 3.25, 1.9), ("T*T", 2.75, 1.1), ("T*T S", 1.0, 1.5), ("T S", 0.75, 0.6),
                 ("S(O)S", 3.25, 3.0)]


def _scene_start(rho: float, delta: float, sigma: int):
    psi = 2.3 - sigma * delta
    return (_SCENE_LANDMARK[0] + rho * math.cos(psi), _SCENE_LANDMARK[1] + rho * math.sin(psi))


@pytest.mark.parametrize("sigma", [1, -1])
def test_every_word_matches_the_table_of_the_canonical_curve_on_both_sides(sigma):
    """Length, word, side and feedback of both solvers at one start inside each word's region, against
    the re-derivation above; the scalar path is also sampled and checked (exact ends, FOV, length)."""
    phi = math.radians(40.0)
    fov = FOV(phi)
    starts = np.array([_scene_start(rho, delta, sigma) for _, rho, delta in _SCENE_POINTS])
    many = synthesize(starts, _SCENE_GOAL, fov, _SCENE_LANDMARK)
    crossings = []
    for index, ((word, _, _), start) in enumerate(zip(_SCENE_POINTS, starts, strict=True)):
        expected_word, length, (theta, v, omega), arrival = _table_optimum(
            start, _SCENE_GOAL, _SCENE_LANDMARK, phi)
        assert expected_word == word  # the scene is what it claims to be
        assert WORDS[many.region[index]] == word
        assert many.length[index] == pytest.approx(length, rel=1e-10), word
        assert many.side[index] == sigma
        assert math.remainder(many.theta[index] - theta, 2 * math.pi) == pytest.approx(0.0, abs=1e-9), word
        assert (many.v[index], many.omega[index]) == (v, pytest.approx(omega, abs=1e-12)), word
        if word in _TABLE_WORDS:  # the scalar canonical solver picks the same arc
            a, delta = _SCENE_POINTS[index][1:]
            solved = solve_canonical(constants(phi), a, 2.5, delta)
            assert solved[0] == pytest.approx(length, rel=1e-10), word
            assert solved[3] == pytest.approx(_table_word(word, a, 2.5, delta, phi)[1], rel=1e-9), word
        path = optimal_path(tuple(start), _SCENE_GOAL, fov, _SCENE_LANDMARK)
        assert path.word == word and path.length == pytest.approx(length, rel=1e-10), word
        assert path.side == (0 if word == "S(O)S" else sigma)
        control = path.initial_control
        assert path.start_heading == control[0]
        assert math.remainder(control[0] - theta, 2 * math.pi) == pytest.approx(0.0, abs=1e-9), word
        assert control[1:] == (v, pytest.approx(omega, abs=1e-12)), word
        _check_path(path, tuple(start), _SCENE_GOAL, _SCENE_LANDMARK, phi)
        assert math.remainder(path.goal_heading - arrival, 2 * math.pi) == pytest.approx(0.0, abs=1e-9), word
        rows = path.sample(0.05, angle_step=0.1)
        moves = np.abs(np.diff(rows, axis=0))
        assert (moves.max(axis=1) > 1e-9).all(), word  # junction rows are not repeated
        assert moves[:, 2].max() <= 0.1 + 1e-9, word  # the heading column is continuous
        crossings.append(np.abs(np.diff(wrap_angles(rows[:, 2]))).max() > math.pi)
    if sigma == 1:  # S T*T S and S(O)S cross +-pi here: wrapped, their headings would jump by 2 pi
        assert crossings[4] and crossings[8]


@pytest.mark.parametrize("degrees", [25.0, 40.0, 65.0])
def test_random_starts_match_the_table_of_the_canonical_curve(degrees):
    """Seeded random starts around the asymmetric scene: the vectorised length, word and feedback equal
    the re-derivation from the table (starts on a region border, where two words tie, are skipped)."""
    phi = math.radians(degrees)
    rng = np.random.default_rng(int(degrees))
    radius, angle = rng.uniform(0.3, 7.0, 120), rng.uniform(-math.pi, math.pi, 120)
    starts = np.stack([_SCENE_LANDMARK[0] + radius * np.cos(angle),
                       _SCENE_LANDMARK[1] + radius * np.sin(angle)], axis=-1)
    many = synthesize(starts, _SCENE_GOAL, FOV(phi), _SCENE_LANDMARK)
    words = set()
    for index, start in enumerate(starts):
        if _straight_line_admissible(start, _SCENE_GOAL, _SCENE_LANDMARK, phi) is None:
            continue
        word, length, (theta, v, omega), _ = _table_optimum(start, _SCENE_GOAL, _SCENE_LANDMARK, phi)
        a = math.dist(start, _SCENE_LANDMARK)
        delta = abs(math.remainder(math.atan2(start[1] - _SCENE_LANDMARK[1], start[0] - _SCENE_LANDMARK[0])
                                   - 2.3, 2 * math.pi))
        others = [found[0] for other in _TABLE_WORDS if other != word
                  and (found := _table_word(other, a, 2.5, delta, phi)) is not None]
        if word != "S" and min(others, default=math.inf) < length * (1 + 1e-6):
            continue
        words.add(word)
        assert many.length[index] == pytest.approx(length, rel=1e-9), (word, start)
        assert WORDS[many.region[index]] == word, start
        assert math.remainder(many.theta[index] - theta, 2 * math.pi) == pytest.approx(0.0, abs=1e-8)
        assert many.v[index] == v and many.omega[index] == pytest.approx(omega, abs=1e-12)
    assert len(words) >= 5, words


@pytest.mark.parametrize("phi", [math.pi / 2, math.radians(100.0)])
def test_wide_fov_feedback_is_the_straight_segment_and_undefined_points_face_the_landmark(phi):
    """phi >= pi/2 (pi/2 included): the chord; forward when the perpendicular foot of the landmark lies
    strictly ahead of the start, backward when it does not; S(O)S (length rho_Q + rho_P, facing the
    landmark) only when the landmark lies on the segment. The goal faces the landmark, the landmark
    itself gets heading 0 and the goal's radius; both are undefined (region -1, v = omega = 0)."""
    landmark, goal = (0.5, -0.25), (-1.5, 1.25)  # goal at polar angle atan2(1.5, -2)
    starts = np.array([
        [2.5, 2.25],  # foot inside the segment: forward first, length = chord
        [-0.2, 0.9],  # moving away from the landmark (foot behind the start): backward
        [3.7, -2.65],  # the landmark on the segment: S(O)S
        [-3.2, 3.15],  # foot past the goal end: forward
        goal, landmark,
    ])
    many = synthesize(starts, goal, FOV(phi), landmark)
    chord = np.hypot(*(np.asarray(goal) - starts).T)
    towards = np.arctan2(goal[1] - starts[:, 1], goal[0] - starts[:, 0])
    facing = np.arctan2(landmark[1] - starts[:, 1], landmark[0] - starts[:, 0])
    assert many.length[[0, 1, 3]] == pytest.approx(chord[[0, 1, 3]], rel=1e-12)
    assert many.v.tolist() == [1.0, -1.0, 1.0, 1.0, 0.0, 0.0]
    assert many.omega.tolist() == [0.0] * 6
    assert [int(value) for value in many.region] == [0, 0, WORDS.index("S(O)S"), 0, -1, -1]
    for index, expected in ((0, towards[0]), (1, towards[1] + math.pi), (2, facing[2]), (3, towards[3]),
                            (4, facing[4]), (5, 0.0)):
        assert math.remainder(many.theta[index] - expected, 2 * math.pi) == pytest.approx(0.0, abs=1e-12)
    assert many.length[2] == pytest.approx(math.dist(starts[2], landmark) + 2.5, rel=1e-12)
    assert many.length[4] == 0.0 and many.length[5] == pytest.approx(2.5, rel=1e-12)
    path = optimal_path(tuple(starts[0]), goal, FOV(phi), landmark)
    assert path.word == "S" and [type(segment) for segment in path.segments] == [Line, Rotation, Line]
    cross = (goal[0] - 2.5) * (landmark[1] - 2.25) - (goal[1] - 2.25) * (landmark[0] - 2.5)
    assert cross > 0.0 and path.side == 1  # the landmark is left of the direction of travel
    inbound, turn, outbound = path.segments
    ahead = float(np.dot(np.subtract(landmark, starts[0]), np.subtract(goal, starts[0]))) / chord[0]
    assert (inbound.length, outbound.length) == pytest.approx((ahead, chord[0] - ahead), rel=1e-12)
    assert turn.angle == pytest.approx(math.pi) and outbound.direction == -1
    _check_path(path, tuple(starts[0]), goal, landmark, phi)
    backward = optimal_path(tuple(starts[1]), goal, FOV(phi), landmark)
    assert backward.initial_control == (pytest.approx(float(wrap_angles(towards[1] + math.pi))), -1.0, 0.0)
    assert path.initial_control == (pytest.approx(towards[0]), 1.0, 0.0)


@pytest.mark.parametrize("sign", [-1.0, 1.0])
@pytest.mark.parametrize("end", ["low", "high"])
def test_mixed_word_roots_at_an_end_of_the_bracket_are_that_end(sign, end):
    """The sweep equation offset + sign tan(phi) ln(R_T / (h sin phi)) + acos(h / R_S) = delta
    (docs/synthesis.md) with delta set 1e-12 past its value at one end of the admissible heights
    [R_T sin(phi), min(R_S sin(phi), R_T / sin(phi))]: within the solvers' tolerance, the root is
    that end, for the scalar and the vectorised solver alike."""
    from visiwalk.planner.canonical import mixed_root
    from visiwalk.planner.synthesis import _mixed_roots

    phi, radius_s, radius_t = math.radians(40.0), 3.0, 1.7
    k = constants(phi)
    sin, tan = math.sin(phi), math.tan(phi)
    tau = -2.0 * tan * math.log(sin)
    bracket = {"low": radius_t * sin, "high": min(radius_s * sin, radius_t / sin)}
    h = bracket[end]
    value = tau - math.pi / 2 + phi + sign * tan * math.log(radius_t / (h * sin)) + math.acos(h / radius_s)
    # The residual increases with h for sign -1: just inside the tolerance on the side of the end.
    push = 1e-12 if (sign < 0.0) == (end == "high") else -1e-12
    delta = value + push
    assert mixed_root(k, radius_s, radius_t, sign, delta) == pytest.approx(h, rel=1e-12, abs=0.0)
    valid, roots = _mixed_roots(k, np.array([radius_s]), np.array([radius_t]), sign, np.array([delta]))
    assert valid.tolist() == [True] and roots[0] == pytest.approx(h, rel=1e-12, abs=0.0)


def test_the_empty_path_faces_the_landmark_and_sampling_needs_a_positive_step():
    landmark, here = (0.4, -0.7), (-1.1, 1.3)
    path = optimal_path(here, (*here, 2.0), FOV(math.radians(40.0)), landmark)
    facing = math.atan2(landmark[1] - here[1], landmark[0] - here[0])
    assert path.segments == () and path.length == 0.0 and path.side == 0
    assert path.initial_control == (pytest.approx(facing), 0.0, 0.0)
    assert path.goal_heading == path.start_heading == pytest.approx(facing)
    assert path.sample(0.1).tolist() == [[*here, path.start_heading]] * 2
    for step in (0.0, -0.1, math.nan):
        with pytest.raises(ValueError, match="positive"):
            path.sample(step)
    with pytest.raises(ValueError, match="start coincides with the landmark"):
        optimal_path(landmark, here, FOV(math.radians(40.0)), landmark)
    assert as_point(Pose2D(-1.1, 1.3, 2.0), "goal") == (-1.1, 1.3) == as_point((-1.1, 1.3, 2.0), "goal")


@pytest.mark.parametrize("sigma", [1, -1])
def test_a_start_on_the_spiral_into_the_goal_is_one_spiral_without_a_final_rotation(sigma):
    """rho = rho_P exp(delta cot(phi)) at polar angle psi_P - sigma delta: the inbound spiral reaches
    the goal with the landmark on the FOV border; the cusp rotation after it is free and dropped."""
    phi, delta = math.radians(40.0), 0.3
    rho = 2.5 * math.exp(delta / math.tan(phi))
    start = _scene_start(rho, delta, sigma)
    path = optimal_path(start, _SCENE_GOAL, FOV(phi), _SCENE_LANDMARK)
    assert path.word == "T" and [type(segment) for segment in path.segments] == [Spiral]
    assert path.length == pytest.approx((rho - 2.5) / math.cos(phi), rel=1e-12)
    assert path.side == sigma and path.initial_control[1] == 1.0


def test_the_straight_line_is_chosen_exactly_where_it_keeps_the_landmark_in_view():
    """The chord is a lower bound on every path: where the straight segment (forward or backward) is
    admissible the optimal length is the chord and v* its direction; elsewhere the length is longer.
    Starts are drawn near the line landmark-goal, where both straight lenses lie."""
    rng = np.random.default_rng(17)
    counts = {1: 0, -1: 0, 0: 0}
    for degrees in (20.0, 35.0, 50.0, 70.0):
        phi = math.radians(degrees)
        fov = FOV(phi)
        landmark = rng.uniform(-2.0, 2.0, 2)
        goal = landmark + rng.uniform(1.0, 4.0) * np.array([math.cos(a := rng.uniform(-3, 3)), math.sin(a)])
        axis = goal - landmark
        normal = np.array([-axis[1], axis[0]]) / np.hypot(*axis)
        t = rng.uniform(-1.0, 3.0, 300)
        starts = landmark + t[:, None] * axis + rng.normal(0.0, 0.4, 300)[:, None] * normal
        starts = starts[np.hypot(*(starts - landmark).T) > 0.05]
        many = synthesize(starts, goal, fov, tuple(landmark))
        for index, start in enumerate(starts):
            verdict = _straight_line_admissible(start, goal, landmark, phi)
            if verdict is None:
                continue
            counts[verdict] += 1
            chord = math.dist(start, goal)
            if verdict:
                assert many.length[index] == pytest.approx(chord, rel=1e-9), (degrees, start)
                assert many.v[index] == verdict and WORDS[many.region[index]] == "S"
                path = optimal_path(start, goal, fov, tuple(landmark))
                assert path.word == "S" and path.length == pytest.approx(chord, rel=1e-9)
                assert path.initial_control[1] == verdict
            else:
                assert many.length[index] > chord * (1.0 + 1e-9), (degrees, start)
    assert min(counts.values()) > 50, counts


def test_side_is_plus_one_clockwise_of_the_goal_and_on_the_line_landmark_goal():
    """Oracle: the sign of the cross product (goal - L) x (start - L); on the line itself (both rays)
    the documented tie is +1. Checked for the vectorised solver and for the paths that turn."""
    rng = np.random.default_rng(23)
    fov = FOV(math.radians(40.0))
    starts = rng.uniform(-6.0, 6.0, (400, 2))
    px, py = GOAL
    cross = px * starts[:, 1] - py * starts[:, 0]
    many = synthesize(starts, GOAL, fov)
    np.testing.assert_array_equal(many.side, np.where(cross <= 0.0, 1, -1))
    for start, side in zip(starts[:60], many.side[:60], strict=True):
        path = optimal_path(start, GOAL, fov)
        if path.word not in ("S", "S(O)S"):
            assert path.side == side
    on_line = np.array([[-5.0, 0.0], [-4.0, 0.0], [-1.0, 0.0], [1.5, 0.0], [4.0, 0.0]])
    np.testing.assert_array_equal(synthesize(on_line, GOAL, fov).side, 1)
    np.testing.assert_array_equal(synthesize(on_line, GOAL, FOV(math.radians(120.0))).side, 1)


def test_aligned_straight_paths_do_not_turn_about_the_landmark():
    fov = FOV(math.radians(30.0))
    for start in ((-5.0, 0.0), (-1.0, 0.0)):  # forward into, backward out of the goal's ray
        path = optimal_path(start, GOAL, fov)
        assert path.word == "S" and path.side == 0
        assert path.length == pytest.approx(math.dist(start, GOAL))
    turning = optimal_path((-1.0, 0.8), GOAL, fov)
    assert turning.side == 1  # clockwise of the goal (y > 0 for the goal at polar angle pi)


@pytest.mark.parametrize("degrees", [30.0, 100.0])
def test_values_at_the_landmark_at_the_goal_and_exactly_behind_the_landmark(degrees):
    """At the landmark: undefined, length |goal - landmark|; at the goal: undefined, 0. Behind the
    landmark (delta = pi, foot inside the segment): the S(O)S infimum rho_Q + rho_P, forward."""
    landmark = (0.5, -0.25)
    goal = (landmark[0] - 3.0, landmark[1])
    fov = FOV(math.radians(degrees))
    behind = np.array([[landmark[0] + 2.0, landmark[1]], [landmark[0] + 0.7, landmark[1]]])
    starts = np.vstack([[landmark, goal], behind])
    many = synthesize(starts, goal, fov, landmark)
    assert many.length[0] == pytest.approx(3.0) and many.region[0] == UNDEFINED_REGION
    assert many.length[1] == 0.0 and many.region[1] == UNDEFINED_REGION
    assert many.v[0] == many.v[1] == 0.0 and many.omega[0] == many.omega[1] == 0.0
    for index, start in enumerate(behind, start=2):
        expected = math.dist(start, landmark) + 3.0
        assert many.length[index] == pytest.approx(expected, rel=1e-12)
        assert WORDS[many.region[index]] == "S(O)S" and many.v[index] == 1.0
        assert abs(bearing(start, many.theta[index], landmark)) < 1e-12  # faces the landmark
        path = optimal_path(start, goal, fov, landmark)
        assert path.word == "S(O)S" and path.length == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize("degrees", [30.0, 45.0, 60.0])
def test_special_points_row_0_is_the_side_clockwise_of_the_goal(degrees):
    """Row 0 is sigma = +1: for the goal at polar angle pi that is the upper half plane (the table);
    row 1 its mirror image about the line landmark-goal."""
    points = special_points(GOAL, FOV(math.radians(degrees)))
    for name, expected in TABLE[degrees].items():
        assert points[name][0] == pytest.approx(expected, abs=1.5e-3)
        assert points[name][1] == pytest.approx((expected[0], -expected[1]), abs=1.5e-3)
    plus, minus = rotation_locus(GOAL, FOV(math.radians(degrees)))
    assert (plus[1:-1, 1] >= -1e-12).all() and (minus[1:-1, 1] <= 1e-12).all()


# ---------------------------------------------------------------------------
# Independent oracle: log-polar lattice Dijkstra (tests/oracle_lattice.py).
# ---------------------------------------------------------------------------


#: The 30 degree lattice (15 s, the finest in psi) runs in tests/test_synthesis_lattice.py.
LATTICE_DEGREES = [45.0, 60.0]


def lattice_for(degrees: float):
    """``(phi, lattice distances)`` to GOAL at a half-angle of ``degrees``."""
    phi = math.radians(degrees)
    # Start side sigma = +1 of the goal at polar angle pi: psi in [0, pi + margin].
    result = lattice_distances(
        goal_radius=3.0, goal_angle=math.pi, half_angle=phi, step=0.02,
        radius_range=(0.05, 8.0), angle_range=(-math.pi, 0.05), max_step=8, subdivision=2,
    )
    return phi, result


@pytest.fixture(scope="module", params=LATTICE_DEGREES, ids=lambda deg: f"phi{deg:g}")
def lattice(request):
    return lattice_for(request.param)


def test_analytic_length_never_above_the_lattice_upper_bound(lattice):
    phi, result = lattice
    points = result.points()
    reached = np.isfinite(result.distances)
    synthesis = synthesize(points, GOAL, FOV(phi))
    assert reached.sum() > 10_000
    excess = synthesis.length[reached] - result.distances[reached]
    assert excess.max() <= 1e-9, f"analytic length above an admissible path by {excess.max():.3g}"


def test_gap_to_the_lattice_is_small_on_resolved_nodes(lattice):
    phi, result = lattice
    fov = FOV(phi)
    points = result.points()
    goal_i = int(np.argmin(np.abs(result.log_radii - math.log(3.0))))
    goal_j = int(np.argmin(np.abs(result.polar_angles - math.pi)))
    # Nodes an even number of steps away from the goal: the T*T cusp is a node.
    stride_r, stride_psi = 8, 16
    gaps, words = [], set()
    for i in range(goal_i % stride_r, result.log_radii.size, stride_r):
        if not 1.0 <= math.exp(result.log_radii[i]) <= 7.0:
            continue
        for j in range(goal_j % stride_psi, result.polar_angles.size, stride_psi):
            if math.pi - result.polar_angles[j] > fov.max_sweep - 0.05:
                continue  # near or behind the landmark: the lattice cannot reach r = -inf
            path = optimal_path(points[i, j], GOAL, fov)
            if path.length < 1e-9:
                continue
            words.add(path.word)
            gaps.append((result.distances[i, j] - path.length) / path.length)
    gaps = np.array(gaps)
    assert gaps.size > 100
    assert gaps.min() >= -1e-12
    assert gaps.max() < 1e-3, f"relative gap {gaps.max():.2e}"
    assert {"S", "S T", "S T*T S", "T*T", "T*T S", "T S"} <= words


def test_vectorised_synthesis_matches_optimal_path():
    rng = np.random.default_rng(3)
    for degrees in (15.0, 30.0, 50.0, 75.0, 120.0):
        fov = FOV(math.radians(degrees))
        landmark = tuple(rng.uniform(-2.0, 2.0, 2))
        goal = tuple(rng.uniform(-4.0, 4.0, 2))
        starts = rng.uniform(-7.0, 7.0, (400, 2))
        many = synthesize(starts, goal, fov, landmark)
        for index, start in enumerate(starts):
            path = optimal_path(start, goal, fov, landmark)
            theta, v, omega = path.initial_control
            assert many.length[index] == pytest.approx(path.length, rel=1e-9, abs=1e-12)
            assert WORDS[many.region[index]] == path.word
            assert math.remainder(many.theta[index] - theta, 2 * math.pi) == pytest.approx(
                0.0, abs=1e-7)
            assert many.v[index] == v
            assert many.omega[index] == pytest.approx(omega, abs=1e-9)


# ---------------------------------------------------------------------------
# Exact sampled paths (hypothesis).
# ---------------------------------------------------------------------------

coordinates = st.floats(-8.0, 8.0, allow_nan=False)
narrow = st.floats(math.radians(5.0), math.radians(89.0))
wide = st.floats(math.radians(90.0), math.radians(175.0))


def _check_path(path: OptimalPath, start, goal, landmark, phi: float) -> None:
    assert path.word in WORDS
    step = max(path.length, 1e-3) / 3000.0
    rows = path.sample(step)
    assert rows.shape[1] == 3
    assert tuple(rows[0, :2]) == tuple(map(float, start))
    assert tuple(rows[-1, :2]) == tuple(map(float, goal))
    rho = np.hypot(rows[:, 0] - landmark[0], rows[:, 1] - landmark[1])
    away = rho > 1e-9 * (1.0 + path.length)
    if path.word != "S(O)S":
        assert away.all()
    assert np.abs(bearing(rows[away, :2], rows[away, 2], landmark)).max() <= phi + 1e-9
    steps = np.hypot(*np.diff(rows[:, :2], axis=0).T)
    assert steps.max(initial=0.0) <= step * (1 + 1e-9) + 1e-12
    # Chords of a spiral of curvature sin(phi)/rho are shorter by (kappa step)^2 / 24.
    chord_error = (step / rho[away].min()) ** 2 / 12.0 if path.word != "S(O)S" else 0.0
    # Arcs shorter than 1e-10 (1 + rho_start + rho_goal) are dropped by the synthesis.
    resolution = 1e-10 * (1.0 + rho[0] + rho[-1])
    assert steps.sum() <= path.length * (1 + 1e-12) + resolution
    assert steps.sum() == pytest.approx(path.length, rel=1e-9 + chord_error, abs=max(1e-9, resolution))
    assert sum(segment.length for segment in path.segments) == pytest.approx(path.length, rel=1e-12)
    # Consecutive segments join exactly, headings included.
    for before, after in zip(path.segments, path.segments[1:], strict=False):
        assert math.hypot(before.end.x - after.start.x, before.end.y - after.start.y) <= 1e-9 * (
            1 + path.length)
        assert abs(math.remainder(before.end.yaw - after.start.yaw, 2 * math.pi)) <= 1e-8
    # The velocity is direction * (cos theta, sin theta): backward moves opposite to the heading.
    for segment in path.segments:
        if isinstance(segment, Rotation) or segment.length < 1e-6:
            continue
        piece = segment.sample(segment.length / 50.0)
        motion = np.diff(piece[:, :2], axis=0)
        heading = np.stack([np.cos(piece[:-1, 2]), np.sin(piece[:-1, 2])], axis=-1)
        cosine = np.sum(motion * heading, axis=1) / np.hypot(*motion.T)
        assert (segment.direction * cosine > 0.99).all()
    theta, v, _ = path.initial_control
    if path.segments:
        assert abs(math.remainder(theta - rows[0, 2], 2 * math.pi)) <= 1e-9
        assert v == path.segments[0].direction


@settings(max_examples=250, deadline=None)
@given(coordinates, coordinates, coordinates, coordinates, coordinates, coordinates,
       st.one_of(narrow, wide))
def test_sampled_paths_are_exact_and_keep_the_landmark_in_view(qx, qy, gx, gy, lx, ly, phi):
    start, goal, landmark = (qx, qy), (gx, gy), (lx, ly)
    if math.hypot(gx - lx, gy - ly) < 1e-3 or math.hypot(qx - lx, qy - ly) < 1e-3:
        return
    if phi >= math.pi / 2 and LineString([start, goal]).distance(Point(landmark)) < 1e-6:
        return  # the straight optimal path runs through the landmark: the bearing is undefined there
    path = optimal_path(start, goal, FOV(phi), landmark)
    _check_path(path, start, goal, landmark, phi)
    resolution = 1e-10 * (1.0 + math.hypot(qx - lx, qy - ly) + math.hypot(gx - lx, gy - ly))
    assert path.length >= math.hypot(gx - qx, gy - qy) * (1 - 1e-12) - resolution
    if path.word == "S(O)S":
        assert path.length == pytest.approx(
            math.hypot(qx - lx, qy - ly) + math.hypot(gx - lx, gy - ly))


@settings(max_examples=150, deadline=None)
@given(coordinates, coordinates, coordinates, coordinates, narrow, st.floats(0.2, 5.0),
       st.floats(-math.pi, math.pi))
def test_length_is_invariant_under_similarities_and_mirrors(qx, qy, gx, gy, phi, scale, turn):
    if math.hypot(gx, gy) < 1e-2 or math.hypot(qx, qy) < 1e-2:
        return
    fov = FOV(phi)
    reference = optimal_path((qx, qy), (gx, gy), fov)
    mirrored = optimal_path((qx, -qy), (gx, -gy), fov)
    assert mirrored.length == pytest.approx(reference.length, rel=1e-9, abs=1e-12)
    cos_t, sin_t = math.cos(turn), math.sin(turn)
    offset = (1.7, -2.3)

    def move(x, y):
        return (offset[0] + scale * (cos_t * x - sin_t * y), offset[1] + scale * (sin_t * x + cos_t * y))

    moved = optimal_path(move(qx, qy), move(gx, gy), fov, offset)
    assert moved.length == pytest.approx(scale * reference.length, rel=1e-8, abs=1e-9)


def test_reversed_path_has_the_same_length():
    rng = np.random.default_rng(11)
    fov = FOV(math.radians(40.0))
    for _ in range(300):
        start, goal = rng.uniform(-5, 5, 2), rng.uniform(-5, 5, 2)
        forward = optimal_path(start, goal, fov)
        backward = optimal_path(goal, start, fov)
        assert backward.length == pytest.approx(forward.length, rel=1e-9)


def test_wide_fov_gives_the_straight_segment():
    fov = FOV(math.radians(100.0))
    path = optimal_path((-2.0, 0.5), (2.0, 0.5), fov)
    assert path.word == "S"
    assert path.length == pytest.approx(4.0)
    assert [type(segment) for segment in path.segments] == [Line, Rotation, Line]
    _check_path(path, (-2.0, 0.5), (2.0, 0.5), (0.0, 0.0), fov.half_angle)


def test_degenerate_queries():
    fov = FOV(math.radians(30.0))
    same = optimal_path((1.0, 2.0), (1.0, 2.0), fov)
    assert same.length == 0.0 and same.segments == ()
    assert same.sample(0.1).shape == (2, 3)
    with pytest.raises(ValueError, match="goal coincides with the landmark"):
        optimal_path((1.0, 0.0), (0.0, 0.0), fov)
    with pytest.raises(ValueError, match="start coincides with the landmark"):
        optimal_path((2.0, 1.0), (1.0, 1.0), fov, landmark=(2.0, 1.0))
    with pytest.raises(ValueError, match="half angle"):
        FOV.symmetric(math.pi)
    with pytest.raises(ValueError, match="asymmetric"):
        FOV.from_limits(-0.3, 0.5)
    assert FOV.from_limits(-0.4, 0.4) == FOV(0.4)
    # On the spiral through the goal: the single-spiral word.
    k = 1.0 / math.tan(fov.half_angle)
    rho = 3.0 * math.exp(0.3 * k)  # T_in spiral rho = rho_P e^{(psi_P - psi) cot(phi)}
    start = (rho * math.cos(math.pi - 0.3), rho * math.sin(math.pi - 0.3))
    single = optimal_path(start, GOAL, fov)
    assert single.word == "T"
    assert single.length == pytest.approx((rho - 3.0) / math.cos(fov.half_angle))
    assert isinstance(single.segments[0], Spiral)


def test_behind_the_landmark_is_reported_as_its_own_word():
    fov = FOV(math.radians(30.0))
    path = optimal_path((3.0, 0.2), GOAL, fov)
    assert path.word == "S(O)S"
    assert path.length == pytest.approx(math.hypot(3.0, 0.2) + 3.0)
    theta, v, omega = path.initial_control
    assert v == 1.0 and omega == 0.0
    assert abs(bearing(np.array([3.0, 0.2]), theta, (0.0, 0.0))) < 1e-12  # faces the landmark


# ---------------------------------------------------------------------------
# Partition of the plane and locus of in-place rotations.
# ---------------------------------------------------------------------------

#: synthesis.md, "Numbers to test against" (upper side), goal (-3, 0).
TABLE = {
    30.0: {"C*": (-0.522, 0.538), "P2": (0.090, 2.999), "P3": (-8.357, 8.611)},
    45.0: {"C*": (-1.154, 0.958), "P2": (-0.550, 2.949), "P3": (-4.615, 3.834)},
    60.0: {"C*": (-1.976, 1.075), "P2": (-1.630, 2.519), "P3": (-3.514, 1.912)},
}
TAU = {30.0: 45.86, 45.0: 39.71, 60.0: 28.55}
MEETING = {
    "C*": {"T*T", "T*T S", "T S"},
    "P2": {"T*T", "T*T S", "S T*T", "S T*T S"},
    "P3": {"T*T", "S T", "S T*T"},
}


@pytest.mark.parametrize("degrees", [30.0, 45.0, 60.0])
def test_special_points_match_the_table_and_lie_where_regions_meet(degrees):
    fov = FOV(math.radians(degrees))
    assert math.degrees(fov.spiral_sweep) == pytest.approx(TAU[degrees], abs=0.01)
    points = special_points(GOAL, fov)
    angles = np.linspace(0.0, 2.0 * math.pi, 72, endpoint=False)
    ring = np.stack([np.cos(angles), np.sin(angles)], axis=-1)
    for name, expected in TABLE[degrees].items():
        upper = points[name][np.argmax(points[name][:, 1])]
        assert upper == pytest.approx(expected, abs=1.5e-3)
        for point in points[name]:
            radius = 1e-3 * max(1.0, math.hypot(*point))
            words = {WORDS[code] for code in synthesize(point + radius * ring, GOAL, fov).region}
            assert words == MEETING[name], name


@pytest.mark.parametrize("degrees", [30.0, 45.0, 60.0])
def test_cusps_lie_on_the_locus_of_in_place_rotations(degrees):
    fov = FOV(math.radians(degrees))
    phi, rho_goal = fov.half_angle, 3.0
    tau = fov.spiral_sweep
    rng = np.random.default_rng(5)
    # Circle of synthesis.md (side sigma = +1 in the frame where the goal is on +x).
    centre = np.sin(phi) ** 2 * np.exp(-1j * tau) * rho_goal / 2 * (1 + 1j / math.tan(phi))
    radius = rho_goal * math.sin(phi) / 2
    cusps = 0
    locus = np.concatenate(rotation_locus(GOAL, fov, spacing=1e-3))
    for start in rng.uniform(-6.0, 6.0, (600, 2)):
        path = optimal_path(start, GOAL, fov)
        for segment in path.segments:
            if not isinstance(segment, Rotation) or path.word == "S(O)S":
                continue
            cusps += 1
            # Canonical frame: goal on +x axis (rotate by -pi), side sigma = +1 (mirror if needed).
            z = complex(segment.start.x, segment.start.y) * np.exp(-1j * math.pi)
            if path.side < 0:
                z = z.conjugate()
            on_circle = abs(abs(z - centre) - radius) < 1e-9
            on_spiral = abs(abs(z) - rho_goal * math.exp(np.angle(z) / math.tan(phi))) < 1e-9
            assert on_circle or on_spiral
            # Paths ending with a line turn on the arc, those ending with a spiral on the spiral.
            if path.word.endswith("T*T S"):
                assert on_circle
            else:
                assert on_spiral and path.word.endswith("T*T")
            assert np.hypot(*(locus - (segment.start.x, segment.start.y)).T).min() < 2e-3
    assert cusps > 50


# ---------------------------------------------------------------------------
# Closed-loop feedback: re-solve at every step, apply (theta*, v*).
# ---------------------------------------------------------------------------


def _starts_by_word(fov: FOV, count: int = 4000) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(7)
    candidates = rng.uniform(-12.0, 12.0, (count, 2))
    candidates = candidates[np.hypot(*candidates.T) > 0.3]
    synthesis = synthesize(candidates, GOAL, fov)
    starts = {}
    for word in ("S", "S T", "S T*T", "S T*T S", "T*T", "T*T S", "T S"):
        # Well inside the region: all 8 neighbours at 5 cm share the word.
        for start in candidates[synthesis.region == _word_index(word)]:
            offsets = 0.05 * np.array([[1, 0], [-1, 0], [0, 1], [0, -1], [1, 1], [-1, -1], [1, -1],
                                       [-1, 1]])
            if (synthesize(start + offsets, GOAL, fov).region == _word_index(word)).all():
                starts[word] = start
                break
    return starts


@pytest.mark.parametrize("degrees", [30.0, 45.0, 60.0])
def test_closed_loop_resolving_reproduces_the_optimal_length(degrees):
    fov = FOV(math.radians(degrees))
    starts = _starts_by_word(fov)
    assert set(starts) == {"S", "S T", "S T*T", "S T*T S", "T*T", "T*T S", "T S"}
    for word, start in starts.items():
        optimal = optimal_path(start, GOAL, fov).length
        step = optimal / 1500.0
        position = np.array(start, dtype=float)
        travelled = 0.0
        for _ in range(4000):
            remaining = math.hypot(position[0] - GOAL[0], position[1] - GOAL[1])
            if remaining <= step:
                travelled += remaining
                break
            path = optimal_path(position, GOAL, fov)
            theta, v, _ = path.initial_control
            assert abs(bearing(position, theta, (0.0, 0.0))) <= fov.half_angle + 1e-9
            position = position + v * step * np.array([math.cos(theta), math.sin(theta)])
            travelled += step
        else:
            pytest.fail(f"{word}: closed loop from {start} did not reach the goal")
        assert travelled == pytest.approx(optimal, rel=5e-3), word


@pytest.mark.parametrize("distance", [1e-11, 5e-11, 1e-10, 2e-10, 1e-9])
@pytest.mark.parametrize("phi", [0.5, 1.0, 2.0])
def test_nearly_coincident_start_and_goal(distance, phi):
    path = optimal_path((0.0, 1.0), (distance, 1.0), FOV(phi), (0.0, 0.0))
    rows = path.sample(0.01)
    assert tuple(rows[0, :2]) == (0.0, 1.0) and tuple(rows[-1, :2]) == (distance, 1.0)
    assert path.length <= distance * 10


# ---------------------------------------------------------------------------
# planner/canonical.py: the canonical solver's own numbers.
# ---------------------------------------------------------------------------


@settings(max_examples=300, deadline=None)
@given(st.floats(0.2, 8.0), st.floats(0.2, 8.0), st.floats(0.0, 1.0),
       st.floats(math.radians(5.0), math.radians(85.0)))
def test_canonical_length_is_the_length_of_the_path_it_describes(a, b, fraction, phi):
    """solve_canonical's length equals the built (and sampled) path's; never below the chord."""
    k = constants(phi)
    assert k.tau == pytest.approx(-2.0 * math.tan(phi) * math.log(math.sin(phi)), rel=1e-12)
    assert k.psi_max == pytest.approx(2.0 * phi + 2.0 * k.tau, rel=1e-12)
    delta = fraction * k.psi_max * (1.0 - 1e-6)
    best = solve_canonical(k, a, b, delta)
    start, goal = (a * math.cos(delta), -a * math.sin(delta)), (b, 0.0)
    chord = math.hypot(start[0] - goal[0], start[1] - goal[1])
    if best is None:
        return
    length = best[0]
    assert length >= chord * (1.0 - 1e-9) - 1e-9 * (a + b)
    path = optimal_path(start, goal, FOV(phi), (0.0, 0.0))
    if path.word == "S":
        assert path.length <= length * (1.0 + 1e-9) + 1e-12
    else:
        assert path.length == pytest.approx(length, rel=1e-8, abs=1e-10)
        sampled = path.sample(max(path.length, 1e-3) / 2000.0)
        steps = np.hypot(*np.diff(sampled[:, :2], axis=0).T).sum()
        assert steps == pytest.approx(length, rel=1e-3, abs=1e-9)


def test_canonical_spiral_cusp_word_has_the_closed_form_length():
    """T*T from two radii: length (a + b - 2 c) / cos(phi), c = sqrt(ab) exp(-delta cot(phi) / 2)."""
    for degrees in (20.0, 40.0, 60.0, 80.0):
        phi = math.radians(degrees)
        k = constants(phi)
        a, b = 2.0, 2.5
        delta = 0.3 * k.psi_max
        best = solve_canonical(k, a, b, delta)
        cusp = math.sqrt(a * b) * math.exp(-0.5 * delta / math.tan(phi))
        if cusp <= min(a, b) and max(a, b) * math.sin(phi) ** 2 <= cusp:
            # Independent: arc length of a log spiral rho(s) at bearing phi is |d rho| / cos(phi).
            assert best[0] <= (a + b - 2.0 * cusp) / math.cos(phi) * (1 + 1e-12)


@pytest.mark.parametrize("value", [(1.0,), (1.0, 2.0, 3.0, 4.0), (math.nan, 0.0), (0.0, math.inf),
                                   (1.0, 2.0, math.nan)])
def test_as_point_rejects_bad_lengths_and_any_non_finite_number(value):
    with pytest.raises(ValueError, match="start"):
        as_point(value, "start")


def test_as_point_keeps_the_order_of_x_and_y():
    assert as_point((1.0, 2.0), "p") == (1.0, 2.0)
    assert as_point((1.0, 2.0, 3.0), "p") == (1.0, 2.0)
    assert as_point(Pose2D(4.0, 5.0, 6.0), "p") == (4.0, 5.0)
