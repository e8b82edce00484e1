"""Walks keep their soles off the obstacles and the CoM at the robot radius (issue #10, item 1).

Every check is independent of the pattern generator: the walk JSON written
by ``visiwalk walk`` is read back and its soles are rebuilt as shapely
rectangles against the obstacles rebuilt from the map document
(``tests/walk_checks.py``). The full sweeps (40 + 40 random walks, the
shipped queries with 20 noise seeds) live in ``benchmarks/obstacles.py``;
here a few of each keep CI short.
"""

from __future__ import annotations

import json

import pytest
import yaml
from conftest import EXAMPLES
from random_maps import random_scene
from test_pg_obstacles import (  # noqa: F401  (the fast unit tests of pg/obstacles.py run first here too)
    test_feet_are_inflated_by_the_half_diagonal_of_the_larger_sole,
    test_fill_shifts_rows_to_the_true_frame_and_pads_unused_slots,
    test_for_map_inflates_feet_by_the_sole_half_diagonal_and_com_by_the_radius,
    test_region_rows_are_in_the_position_qp,
    test_tracker_updates_on_a_new_slot_or_when_the_com_leaves_its_region,
)
from walk_checks import check_walk

from visiwalk.cli.main import main
from visiwalk.maps.types import Pose2D
from visiwalk.pg.obstacles import ObstacleAvoidance
from visiwalk.pg.walk import SimulationSettings, simulate_constant

#: The issue's noiseless reproduction: footstep 7 overlapped the rectangle, the CoM passed 0.13 m inside.
SOLEHIT = {
    "schema_version": 1,
    "bounds": [1.5866, -2.9668, 11.8082, 4.6873],
    "robot": {"radius": 0.3065},
    "sensor": {"fov_half_angle_deg": 34.2111},
    "landmarks": [{"name": "L", "position": [4.5996, -1.8433], "range_min": 0.6333,
                   "range_max": 5.8225}],
    "obstacles": [{"type": "rectangle", "rect": [8.3824, 1.3513, 0.9007, 0.3113],
                   "yaw_deg": -101.1439}],
}

NOISE = ["--noise-xy", "0.2", "--noise-yaw", "10"]


def walk(tmp_path, capsys, map_path, *arguments) -> dict:
    output = tmp_path / "walk.json"
    code = main(["walk", str(map_path), *map(str, arguments), "-o", str(output)])
    assert code in (0, 5), capsys.readouterr().err
    return json.loads(output.read_text())


def test_the_issue_solehit_map_walks_clear(tmp_path, capsys):
    path = tmp_path / "solehit.yaml"
    path.write_text(yaml.safe_dump(SOLEHIT))
    document = walk(tmp_path, capsys, path, "--start", 9.24, 0.569, -2.5856,
                    "--goal", 2.9269, 1.666, -1.2441)
    report = check_walk(document, SOLEHIT)
    assert report.sole_hits == ()
    assert report.com_clearance_m >= 0.0


@pytest.mark.parametrize(("query", "seed"), [("across", 5), ("diagonal", 4), ("diagonal", 11)])
def test_the_issue_noisy_office_walks_clear(query, seed, tmp_path, capsys):
    path = EXAMPLES / "office.yaml"
    document = walk(tmp_path, capsys, path, "--query", query, *NOISE, "--seed", seed)
    report = check_walk(document, yaml.safe_load(path.read_text()))
    assert report.sole_hits == ()
    assert report.com_clearance_m >= 0.0


def _random_walk(index: int, noisy: bool, tmp_path, capsys):
    for offset in range(20):  # the first scene of the stream with a plan
        scene = random_scene(3000 + 7 * index + offset, across=3)
        if scene is None:
            continue
        path = tmp_path / f"scene-{scene.seed}.yaml"
        path.write_text(yaml.safe_dump(scene.document))
        output = tmp_path / f"walk-{scene.seed}.json"
        code = main(["walk", str(path), "--start", *map(str, scene.start), "--goal",
                     *map(str, scene.goal), "--seed", str(index), "--roadmap-size", "800",
                     *(NOISE if noisy else []), "-o", str(output)])
        capsys.readouterr()
        if code == 3:  # no path
            continue
        assert code in (0, 5)
        return scene, json.loads(output.read_text())
    # Every index finds one within a few offsets (measured); a skip let "no path anywhere" pass.
    pytest.fail("none of 20 random scenes has a plan")


@pytest.mark.parametrize("noisy", [False, True], ids=["noiseless", "noise"])
@pytest.mark.parametrize("index", range(3))
def test_random_map_walks_keep_soles_off_obstacles(index, noisy, tmp_path, capsys):
    scene, document = _random_walk(index, noisy, tmp_path, capsys)
    report = check_walk(document, scene.document)
    assert report.sole_hits == ()
    assert report.com_clearance_m >= 0.0


def test_walking_into_a_wall_stops_at_it(tmp_path):
    """A constant 0.2 m/s reference straight at a wall: the soles and the CoM stay clear of it."""
    from visiwalk.maps import Map

    document = {
        "schema_version": 1, "bounds": [-2.0, -3.0, 6.0, 3.0], "robot": {"radius": 0.3},
        "sensor": {"fov_half_angle_deg": 45.0},
        "landmarks": [{"name": "L", "position": [-1.5, 0.0]}],
        "obstacles": [{"type": "rectangle", "rect": [2.0, 0.0, 0.1, 2.5]}],
    }
    world = Map.from_dict(document)
    settings = SimulationSettings(obstacles=ObstacleAvoidance.for_map(world, SimulationSettings().parameters))
    result = simulate_constant((0.2, 0.0, 0.0), 15.0, start=Pose2D(0.0, 0.0, 0.0), settings=settings)
    steps = [{"index": step.index, "x": step.pose.x, "y": step.pose.y, "yaw": step.pose.yaw}
             for step in result.footsteps]
    report = check_walk({"footsteps": steps, "com": result.com.tolist()}, document)
    assert report.sole_hits == ()
    assert report.com_clearance_m >= 0.0
    # it did walk up to the wall: the CoM ends within 10 cm of the radius from its face
    assert 1.9 - 0.3 - 0.1 <= result.com[-1, 1] <= 1.9 - 0.3
    free = simulate_constant((0.2, 0.0, 0.0), 15.0, start=Pose2D(0.0, 0.0, 0.0))
    assert free.com[-1, 1] > 2.5  # without the regions it walks through
