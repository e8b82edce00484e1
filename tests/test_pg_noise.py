"""Noise models of the closed loop: draws against numpy oracles, and their effect on a walk."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from pg_scenes import normal_draws

from visiwalk.errors import InputError
from visiwalk.maps.types import Pose2D
from visiwalk.pg.noise import (
    CorrelatedNoise,
    DriftNoise,
    LocalizationNoise,
    NoiseModel,
    SlipNoise,
    StepNoise,
    TickNoise,
    noise_model,
)
from visiwalk.pg.walk import SimulationSettings, simulate

PERIOD = 0.1


@given(st.integers(0, 2**31), st.floats(0.0, 1.0), st.floats(0.0, 1.0))
def test_tick_draws_the_sequence_of_visiwalk_0_1(seed, sigma_xy, sigma_yaw):
    """Oracle: default_rng(seed), three scalar normal draws x, y, yaw per tick (the 0.1 loop)."""
    process = NoiseModel.tick(sigma_xy, sigma_yaw, seed).start(PERIOD)
    expected = normal_draws(np.random.default_rng(seed), 20, sigma_xy, sigma_yaw)
    for tick in range(20):
        assert process.estimate(landed=tick % 8 == 0).tolist() == expected[tick].tolist()
        assert process.perturb_truth(landed=tick % 8 == 0) is None


def test_adding_a_component_keeps_the_draws_of_the_others():
    alone = NoiseModel.tick(0.2, 0.1, seed=5).start(PERIOD)
    combined = NoiseModel((TickNoise(0.2, 0.1), DriftNoise(0.01)), seed=5).start(PERIOD)
    for _ in range(50):
        assert np.array_equal(alone.estimate(), combined.estimate())
        assert combined.perturb_truth() is not None


def test_step_noise_is_held_between_landings_and_redrawn_at_each():
    process = NoiseModel((StepNoise(0.2, 0.1),), seed=1).start(PERIOD)
    first = process.estimate()
    held = [process.estimate(landed=False) for _ in range(7)]
    assert all(np.array_equal(first, value) for value in held)
    after = process.estimate(landed=True)
    assert not np.array_equal(first, after)
    assert np.array_equal(after, process.estimate(landed=False))


def test_ar1_has_the_stationary_spread_and_the_correlation_time():
    sigma, tau = 0.2, 1.0
    process = NoiseModel((CorrelatedNoise(sigma, 0.0, tau),), seed=2).start(PERIOD)
    x = np.array([process.estimate()[0] for _ in range(40000)])
    assert abs(np.std(x) - sigma) < 0.1 * sigma
    lag = round(tau / PERIOD)
    correlation = np.corrcoef(x[:-lag], x[lag:])[0, 1]
    assert abs(correlation - math.exp(-1.0)) < 0.06
    # white noise (tick) at the same level has no correlation at that lag
    white = NoiseModel.tick(sigma, 0.0, seed=2).start(PERIOD)
    w = np.array([white.estimate()[0] for _ in range(40000)])
    assert abs(np.corrcoef(w[:-lag], w[lag:])[0, 1]) < 0.03


def test_slip_moves_the_robot_only_at_landings_and_drift_every_tick():
    slip = NoiseModel((SlipNoise(0.02, 0.01),), seed=3).start(PERIOD)
    assert slip.perturb_truth(landed=False) is None
    move = slip.perturb_truth(landed=True)
    assert move.feet and (move.dx, move.dy) != (0.0, 0.0)
    drift = NoiseModel((DriftNoise(0.01),), seed=3).start(PERIOD)
    pushes = [drift.perturb_truth(landed=False) for _ in range(4000)]
    assert all(not p.feet and p.dyaw == 0.0 for p in pushes)
    assert abs(np.std([p.dx for p in pushes]) - 0.01) < 0.001
    assert np.all(slip.estimate() == 0.0)  # process noise alone leaves the estimate exact


@pytest.mark.parametrize("bad", [
    lambda: NoiseModel((TickNoise(0.1), TickNoise(0.2))),
    lambda: TickNoise(-0.1),
    lambda: CorrelatedNoise(0.1, 0.0, 0.0),
    lambda: DriftNoise(math.nan),
    lambda: noise_model("wobble"),
    lambda: NoiseModel((), seed=-1),
])
def test_bad_models_are_input_errors(bad):
    with pytest.raises(InputError):
        bad()


def test_noise_model_builder_and_description():
    model = noise_model(("slip", "tick"), sigma_xy=0.2, sigma_yaw=0.1, slip_xy=0.02, seed=4)
    assert model.kinds == ("slip", "tick")
    assert model.describe() == {"seed": 4, "components": [
        {"kind": "slip", "sigma_xy": 0.02, "sigma_yaw": 0.0},
        {"kind": "tick", "sigma_xy": 0.2, "sigma_yaw": 0.1}]}
    assert noise_model("none").components == ()
    assert noise_model("tick").is_noiseless and not model.is_noiseless


@pytest.fixture(scope="module")
def paper_field():
    from visiwalk.maps.types import FOV
    from visiwalk.planner.field import HeadingField

    return HeadingField.compute(goal=(-3.0, 0.0, 0.0), fov=FOV.symmetric(math.radians(45.0)),
                                landmark=(0.0, 0.0), extent=(-4.5, 2.0, -2.0, 4.0), resolution=0.02)


START = Pose2D(0.5, 2.5, -1.7)


def test_localization_noise_is_the_tick_model(paper_field):
    old = simulate([paper_field], START, SimulationSettings(
        noise=LocalizationNoise(0.2, math.radians(10), seed=3), max_duration=8.0))
    new = simulate([paper_field], START, SimulationSettings(
        noise=NoiseModel.tick(0.2, math.radians(10), seed=3), max_duration=8.0))
    assert np.array_equal(old.com, new.com) and np.array_equal(old.trunk_yaw, new.trunk_yaw)


def test_slip_moves_the_landed_feet_rigidly_and_the_walk_still_arrives(paper_field):
    clean = simulate([paper_field], START)
    slipping = simulate([paper_field], START, SimulationSettings(noise=NoiseModel((SlipNoise(0.03, 0.02),),
                                                                                  seed=1)))
    assert slipping.stats.reached
    assert math.dist(slipping.com[-1, 1:], (-3.0, 0.0)) <= 0.05 + 1e-9
    moved = [abs(a.pose.x - b.pose.x) + abs(a.pose.y - b.pose.y)
             for a, b in zip(clean.footsteps[2:6], slipping.footsteps[2:6], strict=True)]
    assert max(moved) > 0.01
    # consecutive feet stay within the kinematic limits: the slide moved them together
    for previous, step in zip(slipping.footsteps[1:], slipping.footsteps[2:], strict=False):
        assert math.dist(previous.pose.xy, step.pose.xy) <= 0.45


def test_drift_pushes_the_true_com_and_is_corrected(paper_field):
    drifting = simulate([paper_field], START,
                        SimulationSettings(noise=NoiseModel((DriftNoise(0.01),), seed=2)))
    assert drifting.stats.reached
    steps = np.hypot(*np.diff(drifting.com[:, 1:], axis=0).T)
    clean = simulate([paper_field], START)
    clean_steps = np.hypot(*np.diff(clean.com[:, 1:], axis=0).T)
    assert np.percentile(steps, 99) > np.percentile(clean_steps, 99)


@pytest.mark.parametrize("component", [TickNoise(0.2, 0.1), StepNoise(0.2, 0.1),
                                       CorrelatedNoise(0.2, 0.1, 1.0), SlipNoise(0.03, 0.02),
                                       DriftNoise(0.01, 0.01)])
def test_two_seeds_give_two_different_noise_sequences(component):
    """Seed sensitivity: the same model with seeds 1 and 2 draws different sequences (and 1, 1 the same)."""
    def sequence(seed):
        process = NoiseModel((component,), seed=seed).start(PERIOD)
        rows = []
        for tick in range(30):
            landed = tick % 8 == 0
            move = process.perturb_truth(landed)
            rows.append([*process.estimate(landed), *((move.dx, move.dy, move.dyaw) if move else (0, 0, 0))])
        return np.array(rows)

    first, again, second = sequence(1), sequence(1), sequence(2)
    assert np.array_equal(first, again)
    assert np.any(first != 0.0)
    assert not np.allclose(first, second)


def test_two_noise_seeds_give_two_different_walks(paper_field):
    walks = [simulate([paper_field], START, SimulationSettings(
        noise=NoiseModel.tick(0.2, math.radians(10), seed=seed), max_duration=4.0)) for seed in (1, 2)]
    assert walks[0].com.shape == walks[1].com.shape
    assert not np.allclose(walks[0].com[:, 1:], walks[1].com[:, 1:])


def test_a_slip_and_a_drift_in_one_tick_add_up_and_move_the_feet():
    """Oracle: the two components drawn alone from the same seed (their own streams), summed by hand."""
    both = NoiseModel((SlipNoise(0.02, 0.01), DriftNoise(0.01, 0.005)), seed=9).start(PERIOD)
    slip = NoiseModel((SlipNoise(0.02, 0.01),), seed=9).start(PERIOD)
    drift = NoiseModel((DriftNoise(0.01, 0.005),), seed=9).start(PERIOD)
    for landed in (False, True, False, True):
        total, alone_slip, alone_drift = (process.perturb_truth(landed) for process in (both, slip, drift))
        if not landed:
            assert alone_slip is None and total == alone_drift and not total.feet
            continue
        assert (total.dx, total.dy, total.dyaw) == pytest.approx(
            (alone_slip.dx + alone_drift.dx, alone_slip.dy + alone_drift.dy,
             alone_slip.dyaw + alone_drift.dyaw), abs=1e-15)
        assert total.feet  # a slide of the whole robot, even with a push on top
