"""pg/packing.QPPacker: blocks written into the QP parameter vectors, against hand-computed values."""

from __future__ import annotations

import math

import numpy as np
import pytest

from visiwalk.maps.types import Pose2D
from visiwalk.pg.generator import PatternGenerator
from visiwalk.pg.parameters import WalkingParameters
from visiwalk.pg.reference import ConstantReference

PHI = math.radians(45.0)


@pytest.mark.parametrize("margin_deg", [0.0, 3.0, 10.0])
def test_fov_rows_are_the_landmark_direction_plus_minus_phi_minus_margin(margin_deg):
    parameters = WalkingParameters(fov_margin=math.radians(margin_deg))
    landmark = np.array([3.0, 1.0])
    walker = PatternGenerator(parameters, Pose2D(0.0, 0.0, 0.3), "daqp", landmark=landmark,
                              fov_half_angle=PHI)
    walker.step(ConstantReference(0.1, 0.0, 0.0, parameters))
    low, high = walker.packer.orientation["fov_low"], walker.packer.orientation["fov_high"]
    half_width = PHI - math.radians(margin_deg)
    assert np.allclose(high - low, 2.0 * half_width, atol=1e-12)
    # centred on the landmark direction seen from the CoM (which stays within 0.5 m of the start)
    centre = 0.5 * (low + high)
    assert np.all(np.abs(centre - math.atan2(1.0, 3.0)) < math.atan2(0.5, 2.5))


def test_without_a_landmark_the_fov_rows_are_unbounded():
    parameters = WalkingParameters()
    walker = PatternGenerator(parameters, Pose2D(0.0, 0.0, 0.0), "daqp")
    walker.step(ConstantReference(0.1, 0.0, 0.0, parameters))
    assert np.all(walker.packer.orientation["fov_low"] < -1e9)
    assert np.all(walker.packer.orientation["fov_high"] > 1e9)
