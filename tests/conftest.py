"""Shared fixtures: paths of the shipped maps; compiled CasADi code kept out of the home folder."""

from __future__ import annotations

import json
import math
import os
import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import Phase, settings

# CI runs the same examples every time (reproducible); local runs explore new ones.
settings.register_profile("ci", derandomize=True, database=None, print_blob=True)
settings.register_profile("dev", print_blob=True)
# tools/mutation.py only needs to know whether a test fails, not its smallest example.
settings.register_profile("mutation", derandomize=True, database=None,
                          phases=(Phase.explicit, Phase.generate))
settings.load_profile(os.environ.get("VISIWALK_HYPOTHESIS_PROFILE")
                      or ("ci" if os.environ.get("CI") else "dev"))

# Compiled QP data functions go to a shared temporary folder, never ~/.cache
# (set at import time, before any test builds a QP; repeated runs reuse it).
os.environ.setdefault("VISIWALK_CACHE_DIR",
                      str(Path(tempfile.gettempdir()) / f"visiwalk-test-cache-{os.getuid()}"))

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "maps" / "examples"
SHIPPED_MAPS = sorted(EXAMPLES.glob("*.yaml"))
GARCIA = EXAMPLES / "garcia2013.yaml"


@pytest.fixture
def examples_dir() -> Path:
    return EXAMPLES


#: pi and one ulp either side, with both signs (angles at the wrap-around).
NEAR_PI = [
    float(value)
    for sign in (-1.0, 1.0)
    for value in (np.nextafter(sign * math.pi, -np.inf), sign * math.pi, np.nextafter(sign * math.pi, np.inf))
]


def same_direction(a, b, tolerance=1e-12):
    """Whether angles ``a`` and ``b`` (rad) point the same way (element-wise)."""
    return np.logical_and(np.abs(np.sin(a) - np.sin(b)) < tolerance,
                          np.abs(np.cos(a) - np.cos(b)) < tolerance)


def run_cli(capsys, *argv):
    """Run ``visiwalk ARGV`` in-process: ``(exit code, stdout, stderr)``."""
    from visiwalk.cli.main import main

    code = main([*map(str, argv)])
    captured = capsys.readouterr()
    return code, captured.out, captured.err


#: An open room, one landmark, one square obstacle near the bottom wall (verification, recovery).
ROOM = {
    "schema_version": 1,
    "bounds": [0, 0, 10, 6],
    "robot": {"radius": 0.3},
    "sensor": {"fov_half_angle_deg": 45},
    "landmarks": [{"name": "L", "position": [5, 5.5], "range_min": 0.5, "range_max": 9}],
    "obstacles": [{"type": "rectangle", "rect": [5, 1.0, 0.5, 0.5]}],
}


@pytest.fixture(scope="module")
def room():
    """:data:`ROOM` as a built map."""
    from visiwalk.maps.io import map_from_document

    return map_from_document(json.loads(json.dumps(ROOM))).build_geometry()


@pytest.fixture(scope="module")
def room_plan(room):
    """A plan across :data:`ROOM` whose end yaws face the landmark (in view throughout)."""
    from visiwalk.maps.types import Pose2D
    from visiwalk.planner.global_planner import plan

    return plan(room, Pose2D(2.0, 3.0, 0.7), Pose2D(8.0, 3.0, 2.4))
