"""pg/noise.py value by value: each component's exact draws from its documented stream, the sums of
several components, the builder's and the value types' fields (oracle: ``numpy.random.default_rng``
with the stream keys of the module docstring, arithmetic by hand)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pg_scenes import normal_draws

from visiwalk.errors import InputError
from visiwalk.pg.noise import (
    CorrelatedNoise,
    Displacement,
    DriftNoise,
    LocalizationNoise,
    NoiseModel,
    SlipNoise,
    StepNoise,
    TickNoise,
    noise_model,
)

PERIOD = 0.1


def test_zero_levels_are_valid_and_a_zero_time_constant_is_not():
    StepNoise(0.0, 0.1), SlipNoise(0.1, 0.0), DriftNoise(0.0, 0.0)  # accepted (none raises)
    # zero-level measurement components are accepted and their estimates are zero
    for component in (TickNoise(0.0, 0.0), CorrelatedNoise(0.0, 0.0, 0.5)):
        process = NoiseModel((component,), seed=1).start(PERIOD)
        for landed in (False, True, False):
            assert not np.any(process.estimate(landed))
    with pytest.raises(InputError, match="time_constant"):
        CorrelatedNoise(0.1, 0.1, 0.0)


def test_measurement_components_add_their_own_streams():
    seed = 11
    process = NoiseModel((TickNoise(0.1, 0.02), StepNoise(0.05, 0.01)), seed=seed).start(PERIOD)
    tick = normal_draws(np.random.default_rng(seed), 3, 0.1, 0.02)
    step = normal_draws(np.random.default_rng([seed, 1]), 2, 0.05, 0.01)
    for k, landed in enumerate((False, False, True)):
        held = step[1] if landed else step[0]
        np.testing.assert_allclose(process.estimate(landed), tick[k] + held, rtol=0, atol=1e-15)


def test_ar1_starts_stationary_and_then_filters_its_innovations():
    seed, tau = 6, 2.0
    process = NoiseModel((CorrelatedNoise(0.1, 0.05, tau),), seed=seed).start(PERIOD)
    w = normal_draws(np.random.default_rng([seed, 2]), 3, 0.1, 0.05)
    a = math.exp(-PERIOD / tau)
    expected = [w[0]]
    for innovation in w[1:]:
        expected.append(a * expected[-1] + math.sqrt(1.0 - a * a) * innovation)
    for value in expected:
        np.testing.assert_allclose(process.estimate(False), value, rtol=0, atol=1e-15)


def test_process_components_draw_from_the_slip_and_drift_streams_and_add_up():
    seed = 13
    process = NoiseModel((DriftNoise(0.01, 0.004), SlipNoise(0.03, 0.02)), seed=seed).start(PERIOD)
    drift = normal_draws(np.random.default_rng([seed, 4]), 2, 0.01, 0.004)
    slip = normal_draws(np.random.default_rng([seed, 3]), 1, 0.03, 0.02)
    push = process.perturb_truth(False)
    assert push == Displacement(*map(float, drift[0]), feet=False)
    both = process.perturb_truth(True)
    assert (both.dx, both.dy, both.dyaw) == pytest.approx(tuple(drift[1] + slip[0]), abs=1e-15)
    assert both.feet
    assert NoiseModel((TickNoise(0.1, 0.1),)).start(PERIOD).perturb_truth(True) is None


def test_displacements_add_field_by_field_and_a_slide_wins():
    total = Displacement(1.0, 2.0, 3.0, False) + Displacement(10.0, 20.0, 30.0, True)
    assert total == Displacement(11.0, 22.0, 33.0, True)
    assert (Displacement(0.5, 0.25, -1.0, False) + Displacement(0.5, 0.25, 4.0, False)) == Displacement(
        1.0, 0.5, 3.0, False)


def test_a_model_is_noiseless_only_when_every_level_of_every_component_is_zero():
    assert NoiseModel().is_noiseless
    assert NoiseModel((TickNoise(0.0, 0.0), DriftNoise(0.0, 0.0))).is_noiseless
    assert not NoiseModel((TickNoise(0.0, 0.0), SlipNoise(0.01, 0.0))).is_noiseless
    assert not NoiseModel((TickNoise(0.0, 0.1),)).is_noiseless
    assert not NoiseModel((DriftNoise(0.2, 0.0),)).is_noiseless


def test_the_builder_passes_each_level_to_its_component():
    model = noise_model(("ar1", "drift", "slip"), sigma_xy=0.1, sigma_yaw=0.2, time_constant=2.5,
                        slip_xy=0.03, slip_yaw=0.04, drift_xy=0.01, drift_yaw=0.02, seed=7)
    assert model.components == (CorrelatedNoise(0.1, 0.2, 2.5), DriftNoise(0.01, 0.02), SlipNoise(0.03, 0.04))
    assert model.seed == 7
    assert model.describe()["components"][0] == {"kind": "ar1", "sigma_xy": 0.1, "sigma_yaw": 0.2,
                                                 "time_constant": 2.5}
    assert noise_model(("", "step"), sigma_xy=0.1).kinds == ("step",)


def test_localization_noise_keeps_its_levels_and_seed():
    assert LocalizationNoise(0.3, 0.1, seed=9).model() == NoiseModel((TickNoise(0.3, 0.1),), seed=9)


def test_negative_localisation_levels_are_rejected():
    for sigma_xy, sigma_yaw in ((-0.1, 0.1), (0.1, -0.1)):
        with pytest.raises(InputError):
            LocalizationNoise(sigma_xy, sigma_yaw)


def test_the_tick_model_keeps_its_levels_apart():
    assert NoiseModel.tick(0.3, 0.1, 2) == NoiseModel((TickNoise(0.3, 0.1),), seed=2)


@pytest.mark.parametrize(("sigma_xy", "sigma_yaw"), [(0.2, math.radians(10.0)), (0.0, 0.05), (0.03, 0.0),
                                                     (0.0, 0.0), (1e-300, 7.0)])
def test_tick_draws_are_three_scalar_normal_draws_bit_for_bit(sigma_xy, sigma_yaw):
    """visiwalk 0.1's draw sequence, exactly: every offset and the stream left behind (zeros' signs too)."""
    for seed in range(40):
        process = NoiseModel.tick(sigma_xy, sigma_yaw, seed).start(PERIOD)
        oracle = np.random.default_rng(seed)
        for _ in range(25):
            expected = np.zeros(3) + np.array([oracle.normal(0.0, sigma_xy), oracle.normal(0.0, sigma_xy),
                                               oracle.normal(0.0, sigma_yaw)])
            assert process.estimate().tobytes() == expected.tobytes(), seed
        assert process._streams["tick"].random() == oracle.random()
