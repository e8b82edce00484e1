"""``--switch fov`` keeps a landmark in view at every landmark switch (issue #10, item 7).

The oracle is computed here from the plan's sub-segments and the map
document: at a sub-goal where the landmark changes from a to b, the switch
is blind when the directions to a and b differ by more than 2 phi (no
heading sees both), and a non-blind switch must have a sub-goal yaw that
sees both. Nothing here calls the planner's helpers.
"""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest
from random_maps import random_scene

from visiwalk.errors import NoPathError
from visiwalk.maps import Map
from visiwalk.maps.types import Pose2D
from visiwalk.planner.global_planner import plan

#: Random scenes of the sweep.
SCENES = 80

#: Angles are compared with this slack, rad.
TOLERANCE = 1e-7

#: The issue's reproduction: segments B then A switching where they are 80 deg apart.
ISSUE_MAP = {
    "schema_version": 1,
    "bounds": [-3.65, 0.0, 6.41, 8.3],
    "robot": {"radius": 0.33},
    "sensor": {"fov_half_angle_deg": 30.0},
    "landmarks": [
        {"name": "A", "position": [5.9, 1.63], "range_min": 0.91, "range_max": 7.94},
        {"name": "B", "position": [0.71, 6.03], "range_min": 0.98, "range_max": 6.03},
        {"name": "C", "position": [4.08, 4.59], "range_min": 0.37, "range_max": 7.72},
    ],
    "obstacles": [],
}


def _angle(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def switch_report(document: dict, result) -> tuple[int, int]:
    """(blind switches, non-blind switches whose sub-goal yaw misses a landmark)."""
    positions = {spec["name"]: spec["position"] for spec in document["landmarks"]}
    phi = math.radians(document["sensor"]["fov_half_angle_deg"])
    blind = unseen = 0
    for before, after in zip(result.subsegments, result.subsegments[1:], strict=False):
        if before.landmark == after.landmark:
            continue
        q = before.goal
        directions = [
            math.atan2(positions[name][1] - q.y, positions[name][0] - q.x)
            for name in (before.landmark, after.landmark)
        ]
        if abs(_angle(directions[0] - directions[1])) > 2.0 * phi + TOLERANCE:
            blind += 1
        elif any(abs(_angle(direction - q.yaw)) > phi + TOLERANCE for direction in directions):
            unseen += 1
    return blind, unseen


def _plan(document, start, goal, switch, **options):
    world = Map.from_dict(document)
    return plan(world, Pose2D(*start), Pose2D(*goal), landmark_switch=switch, roadmap_size=600,
                **options)


def test_issue_map_has_no_blind_switch_under_fov():
    result = _plan(ISSUE_MAP, (-0.7, 2.57, 1.24), (4.58, 0.46, 0.68), "fov", strict_headings=True)
    assert switch_report(ISSUE_MAP, result) == (0, 0)
    assert result.stats.blind_switches == 0


def test_issue_map_with_the_issue_roadmap_size():
    world = Map.from_dict(ISSUE_MAP)
    result = plan(world, Pose2D(-0.7, 2.57, 1.24), Pose2D(4.58, 0.46, 0.68),
                  landmark_switch="fov", strict_headings=True)
    assert switch_report(ISSUE_MAP, result) == (0, 0)
    assert result.stats.blind_switches == 0


@functools.cache
def fov_plan(seed: int):
    """Random scene ``1000 + seed`` and its fov plan (None if no scene or no path)."""
    scene = random_scene(1000 + seed, landmarks=(3, 5), obstacles=(0, 3), reach=(3.0, 7.0))
    if scene is None:
        return None, None
    try:
        return scene, _plan(scene.document, scene.start, scene.goal, "fov")
    except NoPathError:
        return scene, None


@pytest.mark.parametrize("seed", range(SCENES))
def test_random_maps_never_switch_blind_under_fov(seed):
    scene, result = fov_plan(seed)
    if result is None:
        pytest.skip("no valid start/goal drawn or no path")
    assert switch_report(scene.document, result) == (0, 0)
    assert result.stats.blind_switches == 0


def test_random_maps_exercise_landmark_switches():
    """Guard against a vacuous sweep: some fov plans above do change landmark.

    (Before the fix, scene 1010 of this sweep had a blind switch under fov.)
    """
    switching = planned = 0
    for seed in range(SCENES):
        _, result = fov_plan(seed)
        if result is None:
            continue
        planned += 1
        names = [segment.landmark for segment in result.subsegments]
        switching += any(a != b for a, b in zip(names, names[1:], strict=False))
    assert switching >= SCENES // 8
    # The sweep skips a scene without a start/goal or a path (6 of 80 measured): bound the
    # skips so a planner that fails on most scenes cannot pass the sweep by skipping.
    assert planned >= SCENES * 0.85


def corridor_scene(seed: int) -> dict:
    """Two landmarks facing each other down an empty corridor; ranges overlap only mid-way."""
    rng = np.random.default_rng(seed)
    length = float(rng.uniform(10.0, 14.0))
    height = float(rng.uniform(2.0, 3.0))
    reach = float(length * rng.uniform(0.6, 0.7))
    return {
        "schema_version": 1,
        "bounds": [0.0, 0.0, length, height],
        "robot": {"radius": 0.3},
        "sensor": {"fov_half_angle_deg": float(rng.uniform(25.0, 45.0))},
        "landmarks": [
            {"name": "W", "position": [0.05, height / 2.0], "range_min": 0.5, "range_max": reach},
            {"name": "E", "position": [length - 0.05, height / 2.0], "range_min": 0.5,
             "range_max": reach},
        ],
        "obstacles": [],
    }


@pytest.mark.parametrize("seed", range(4))
def test_a_corridor_forces_a_blind_switch_under_rotate_and_none_under_fov(seed):
    document = corridor_scene(seed)
    length, height = document["bounds"][2], document["bounds"][3]
    start, goal = (1.5, height / 2.0, math.pi), (length - 1.5, height / 2.0, 0.0)
    result = _plan(document, start, goal, "rotate")
    blind, unseen = switch_report(document, result)
    assert blind > 0 and unseen == 0
    assert result.stats.blind_switches == blind
    with pytest.raises(NoPathError):
        _plan(document, start, goal, "fov")
