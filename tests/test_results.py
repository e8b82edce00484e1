"""visiwalk.results: JSON numbers inside the schemas' bounds."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import NEAR_PI, same_direction

from visiwalk.results import plan_schema


@pytest.mark.parametrize("angle", NEAR_PI)
def test_json_yaws_stay_inside_the_schema_bounds(angle):
    from visiwalk.results import json_yaws

    bound = plan_schema()["$defs"]["yaw"]
    for value in (json_yaws(angle), *json_yaws(np.array([angle, angle]))):
        assert -math.pi <= value < math.pi
        assert bound["minimum"] <= value <= bound["maximum"]
        assert same_direction(value, angle, 1e-8)
