"""pg/horizon.HorizonSupport: the hip blend's known values against hand-computed clips."""

from __future__ import annotations

import numpy as np
import pytest

from visiwalk.pg.horizon import HorizonSupport
from visiwalk.pg.parameters import WalkingParameters
from visiwalk.pg.support import SupportTimeline

PARAMETERS = WalkingParameters()


def known_steps(yaw_of, count: int = 10) -> dict:
    return {step: (0.1 * step, 0.1 * (-1) ** step, yaw_of(step)) for step in range(-1, count)}


@pytest.mark.parametrize("iteration", [3, 6, 9, 12, 15])
def test_known_neighbour_yaws_are_clipped_to_the_step_limit(iteration):
    # every footstep known, yaws alternating +-2 rad: each neighbour is 4 rad off the support, far
    # beyond feet_yaw_step_max, so each single-support triplet is (y, -sign(y) L, -sign(y) L)
    limit = PARAMETERS.feet_yaw_step_max
    support = HorizonSupport(PARAMETERS, PARAMETERS.horizon)
    support.update(SupportTimeline(2, 8, "left"), iteration, known_steps(lambda s: 2.0 * (-1) ** s), 10)
    triplets = np.asarray(support.blend_q).reshape(-1, 3)
    single = triplets[np.any(triplets[:, 1:] != 0.0, axis=1)]
    assert len(single) >= 2
    assert np.all(np.abs(triplets[:, 0]) == 2.0)
    for yaw, previous, following in single:
        assert previous == pytest.approx(-np.sign(yaw) * limit, abs=1e-12)
        assert following == pytest.approx(-np.sign(yaw) * limit, abs=1e-12)


@pytest.mark.parametrize("iteration", [3, 9, 15])
def test_known_neighbour_yaws_within_the_limit_pass_unchanged(iteration):
    support = HorizonSupport(PARAMETERS, PARAMETERS.horizon)
    yaw_of = lambda step: 0.1 * step  # noqa: E731  (each neighbour 0.1 rad away)
    support.update(SupportTimeline(2, 8, "left"), iteration, known_steps(yaw_of), 10)
    triplets = np.asarray(support.blend_q).reshape(-1, 3)
    single = triplets[np.any(triplets[:, 1:] != 0.0, axis=1)]
    assert len(single) >= 2
    for _, previous, following in single:
        assert previous == pytest.approx(-0.1, abs=1e-12) and following == pytest.approx(0.1, abs=1e-12)
