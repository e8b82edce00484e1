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
