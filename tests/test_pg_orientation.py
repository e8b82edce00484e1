"""pg.orientation: landmark directions for the FOV rows."""

from __future__ import annotations

import math

import numpy as np

from visiwalk.maps.types import wrap_angles


def test_landmark_directions_stay_within_pi_of_the_reference():
    from visiwalk.pg.orientation import landmark_directions

    generator = np.random.default_rng(3)
    positions = generator.uniform(-3.0, 3.0, size=(200, 2))
    for reference in (-40.0, -math.pi, 0.0, 2.5, math.pi, 17.0):
        directions = landmark_directions(positions, (0.5, 0.5), reference)
        assert np.all(np.abs(directions - reference) <= math.pi)
        expected = np.arctan2(0.5 - positions[:, 1], 0.5 - positions[:, 0])
        assert np.abs(wrap_angles(directions - expected)).max() < 1e-12
