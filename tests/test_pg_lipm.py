"""LIPM prediction matrices against step-by-step simulation (independent recursion)."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from visiwalk.pg.lipm import PredictionMatrices, integrate, transition_matrices


def simulate_steps(state, jerks, period):
    """Independent: Taylor expansion of a constant-jerk segment, one sample at a time."""
    rows = []
    c, v, a = state
    for jerk in jerks:
        c, v, a = (c + v * period + a * period**2 / 2 + jerk * period**3 / 6,
                   v + a * period + jerk * period**2 / 2, a + jerk * period)
        rows.append((c, v, a))
    return np.array(rows)


@settings(max_examples=40, deadline=None)
@given(st.integers(1, 20), st.floats(0.01, 0.3), st.integers(0, 2**31 - 1))
def test_prediction_matches_recursion(horizon, period, seed):
    rng = np.random.default_rng(seed)
    state = rng.normal(size=3)
    jerks = rng.normal(size=horizon) * 5
    height, gravity = 0.814, 9.81
    matrices = PredictionMatrices.build(period, horizon, height, gravity)
    expected = simulate_steps(state, jerks, period)
    np.testing.assert_allclose(matrices.Pps @ state + matrices.Ppu @ jerks, expected[:, 0], atol=1e-9)
    np.testing.assert_allclose(matrices.Pvs @ state + matrices.Pvu @ jerks, expected[:, 1], atol=1e-9)
    np.testing.assert_allclose(matrices.Pas @ state + matrices.Pau @ jerks, expected[:, 2], atol=1e-9)
    cop = expected[:, 0] - height / gravity * expected[:, 2]
    np.testing.assert_allclose(matrices.Pzs @ state + matrices.Pzu @ jerks, cop, atol=1e-9)


def test_transition_and_integrate_agree():
    state_matrix, control = transition_matrices(0.1)
    state = np.array([0.3, -0.2, 1.5])
    np.testing.assert_allclose(state_matrix @ state + control * 2.0, integrate(state, 2.0, 0.1), atol=1e-12)
    times = np.array([0.0, 0.05, 0.1])
    np.testing.assert_allclose(integrate(state, 2.0, times)[-1], integrate(state, 2.0, 0.1), atol=1e-12)


def test_prediction_is_lower_triangular():
    matrices = PredictionMatrices.build(0.1, 16, 0.814)
    for name in ("Ppu", "Pvu", "Pau", "Pzu"):
        assert np.allclose(np.triu(getattr(matrices, name), 1), 0.0)


def test_center_of_pressure_is_the_cart_table_formula_by_hand():
    """z = c - (h/g) c'': h = 0.8 m, g = 10 m/s^2, so 0.08 s^2 per m/s^2 of acceleration."""
    from visiwalk.pg.lipm import center_of_pressure

    positions, accelerations = np.array([0.3, -0.2, 1.0]), np.array([1.0, -2.5, 0.0])
    np.testing.assert_allclose(center_of_pressure(positions, accelerations, 0.8, 10.0),
                               [0.3 - 0.08, -0.2 + 0.2, 1.0], atol=1e-15)


def test_build_refuses_an_empty_horizon_or_a_non_positive_period_and_keeps_its_inputs():
    import pytest

    for period, horizon in ((0.0, 4), (-0.1, 4), (0.1, 0)):
        with pytest.raises(ValueError):
            PredictionMatrices.build(period, horizon, 0.814)
    matrices = PredictionMatrices.build(0.05, 1, 0.7, 9.0)
    stored = (matrices.sampling_period, matrices.horizon, matrices.com_height, matrices.gravity)
    assert stored == (0.05, 1, 0.7, 9.0)
    assert matrices.Pps.shape == (1, 3) and matrices.Ppu.shape == (1, 1)
    np.testing.assert_allclose(matrices.Pzs, [[1.0, 0.05, 0.05**2 / 2 - 0.7 / 9.0]], atol=1e-15)
