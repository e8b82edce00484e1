"""The lattice oracle at the finest FOV (30 degrees, about 15 s): the slow net behind test_synthesis.py.

tests/test_synthesis.py runs the same two checks at 45 and 60 degrees in a few seconds.
"""

from __future__ import annotations

import pytest
from test_synthesis import (  # noqa: F401  (pytest collects the imported tests here too)
    lattice_for,
    test_analytic_length_never_above_the_lattice_upper_bound,
    test_gap_to_the_lattice_is_small_on_resolved_nodes,
)


@pytest.fixture(scope="module", params=[30.0], ids=lambda deg: f"phi{deg:g}")
def lattice(request):
    return lattice_for(request.param)
