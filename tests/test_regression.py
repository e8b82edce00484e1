"""Bit-identical regression: footsteps and CoM of the shipped maps' queries.

``tests/data/walk_regression.npz`` holds, for every reachable query of
``maps/examples/*.yaml``, the footsteps and CoM that ``visiwalk walk`` (noiseless,
default settings) produced at the recorded commit; today's library walk must give
exactly the same numbers (atol 0). When a change of the walk is deliberate,
regenerate the file with ``python tests/data/regenerate.py`` and say so in the
commit.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent / "data"))
from regenerate import OUTPUT, shipped_queries, walk_arrays  # noqa: E402

EXPECTED = np.load(OUTPUT)


def test_every_shipped_query_is_recorded():
    recorded = {key.rsplit("/", 1)[0] for key in EXPECTED.files}
    assert recorded == {f"{path.stem}/{query}" for path, query in shipped_queries()}


@pytest.mark.parametrize(("map_path", "query"), shipped_queries(),
                         ids=[f"{path.stem}-{query}" for path, query in shipped_queries()])
def test_walk_is_bit_identical_to_the_recorded_one(map_path, query):
    arrays = walk_arrays(map_path, query)
    for name, values in arrays.items():
        expected = EXPECTED[f"{map_path.stem}/{query}/{name}"]
        assert values.shape == expected.shape, name
        np.testing.assert_array_equal(values, expected, err_msg=f"{map_path.stem}/{query} {name}")
