"""visiwalk.walk_settings: every range check on both sides, the noise model, label and band width by hand."""

from __future__ import annotations

import math

import pytest

from visiwalk.errors import InputError
from visiwalk.planner.global_planner import ROADMAP_SIZE_MAX
from visiwalk.walk_settings import LATERAL_WIDTH, WalkSettings, lateral_band_width


def test_the_seed_must_be_non_negative():
    assert WalkSettings(seed=0).seed == 0
    for seed in (-1, -2):
        with pytest.raises(InputError, match="seed must be >= 0"):
            WalkSettings(seed=seed)


@pytest.mark.parametrize("name", ["noise_xy", "noise_yaw", "slip_xy", "slip_yaw", "drift_xy", "drift_yaw",
                                  "noise_time_constant"])
def test_every_noise_level_must_be_finite_and_non_negative(name):
    assert getattr(WalkSettings(**{name: 0.5}), name) == 0.5
    for value in (-0.01, math.inf, math.nan):
        with pytest.raises(InputError, match=f"walk setting {name} must be a finite number >= 0"):
            WalkSettings(**{name: value})


def test_the_fov_half_angle_lies_strictly_between_zero_and_pi():
    assert WalkSettings(fov_half_angle=math.pi - 1e-6).fov_half_angle == math.pi - 1e-6
    assert WalkSettings(fov_half_angle=1e-6).fov_half_angle == 1e-6
    for value in (math.pi, 0.0, -0.1, 4.0):
        with pytest.raises(InputError, match="fov_half_angle must lie in"):
            WalkSettings(fov_half_angle=value)


def test_the_speed_may_be_one_metre_per_second_but_not_more():
    assert WalkSettings(speed=1.0).speed == 1.0
    for value in (1.0 + 1e-9, 0.0, -0.2, math.nan):
        with pytest.raises(InputError, match="speed must be in"):
            WalkSettings(speed=value)


def test_the_roadmap_size_range_includes_both_ends():
    assert WalkSettings(roadmap_size=ROADMAP_SIZE_MAX).roadmap_size == ROADMAP_SIZE_MAX
    assert WalkSettings(roadmap_size=1).roadmap_size == 1
    for value in (0, ROADMAP_SIZE_MAX + 1):
        with pytest.raises(InputError, match="roadmap_size must be in"):
            WalkSettings(roadmap_size=value)


def test_a_noise_on_the_yaw_only_is_kept():
    settings = WalkSettings(noise=("tick", "drift"), noise_yaw=0.1)
    model = settings.noise_model()
    assert [(c.kind, c.sigma_xy, c.sigma_yaw) for c in model.components] == [("tick", 0.0, 0.1)]
    assert settings.noisy and not WalkSettings(noise=("tick", "drift")).noisy
    drift = WalkSettings(noise=("drift",), drift_yaw=0.02).noise_model()
    assert [(c.kind, c.sigma_xy, c.sigma_yaw) for c in drift.components] == [("drift", 0.0, 0.02)]


def test_the_noise_label_in_metres_and_degrees():
    settings = WalkSettings(noise=("tick", "drift"), noise_xy=0.2, noise_yaw=math.radians(10), drift_xy=0.01)
    assert settings.noise_label() == "tick 0.2 m / 10° + drift 0.01 m"
    assert WalkSettings(noise=("tick",), noise_yaw=math.radians(5)).noise_label() == "tick 0 m / 5°"
    # only the correlated noise has a time constant
    correlated = WalkSettings(noise=("ar1",), noise_xy=0.1, noise_time_constant=2.0)
    assert correlated.noise_label() == "ar1 0.1 m, τ 2 s"
    assert WalkSettings(noise=("tick",), noise_xy=0.1, noise_time_constant=2.0).noise_label() == "tick 0.1 m"
    assert WalkSettings().noise_label() == "none"


@pytest.mark.parametrize(("noise_xy", "width"),
                         [(0.0, 0.3), (0.05, 0.3), (0.075, 0.3), (0.1, 0.4), (0.2, 0.8)])
def test_the_default_band_is_four_sigma_wide_and_never_below_0_3_m(noise_xy, width):
    assert LATERAL_WIDTH == 0.3
    assert lateral_band_width(noise_xy) == pytest.approx(width)
    # the band follows the position noise only, whatever the yaw noise
    settings = WalkSettings(noise_xy=noise_xy, noise_yaw=0.5)
    assert settings.band_width() == pytest.approx(width)
    assert settings.describe()["lateral_band_width"] == pytest.approx(width)
    assert WalkSettings(noise_xy=noise_xy, lateral_width=0.5).band_width() == 0.5


def test_the_walking_overrides_apply_without_a_robot():
    parameters = WalkSettings(walking=(("trunk_yaw_rate_max", 0.6), ("feet_crossing_max", 0.05)))
    assert parameters.walking_parameters().trunk_yaw_rate_max == 0.6
    assert parameters.walking_parameters().feet_crossing_max == 0.05
    assert parameters.describe()["walking"] == {"trunk_yaw_rate_max": 0.6, "feet_crossing_max": 0.05}
    with pytest.raises(InputError, match="unknown generator parameter 'no_such'"):
        WalkSettings(walking=(("no_such", 1.0),))


def test_zero_is_a_valid_approach_radius_band_width_and_margin_but_not_a_duration_or_resolution():
    assert WalkSettings(approach_radius=0.0).approach_radius == 0.0  # 0 disables the approach
    assert WalkSettings(lateral_width=0.0).band_width() == 0.0
    assert WalkSettings(obstacle_margin_sigmas=0.0).obstacle_margin_sigmas == 0.0
    for name, message in (("approach_radius", "approach_radius must be"),
                          ("lateral_width", "lateral_width must"),
                          ("obstacle_margin_sigmas", "obstacle_margin_sigmas must")):
        with pytest.raises(InputError, match=message):
            WalkSettings(**{name: -0.01})
    for name in ("max_duration", "resolution"):
        with pytest.raises(InputError, match=f"{name} must be > 0"):
            WalkSettings(**{name: 0.0})
        assert getattr(WalkSettings(**{name: 1e-3}), name) == 1e-3
