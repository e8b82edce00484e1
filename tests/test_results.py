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


def test_json_yaws_wrap_before_rounding():
    from visiwalk.results import json_yaws

    assert json_yaws(4.0) == round(4.0 - 2 * math.pi, 9)
    assert json_yaws(np.array([-4.0, 3.5, 0.25])).tolist() == [round(2 * math.pi - 4.0, 9),
                                                              round(3.5 - 2 * math.pi, 9), 0.25]


def test_pose_and_footstep_documents_by_hand():
    from visiwalk.maps.types import Footstep, Pose2D
    from visiwalk.results import footstep_document, pose_document

    assert pose_document(Pose2D(1.25, -2.5, 7.0)) == {"x": 1.25, "y": -2.5,
                                                      "yaw": round(7.0 - 2 * math.pi, 9)}
    step = Footstep(3, "right", Pose2D(0.5, -0.1, -0.2), 1.2, 2.0)
    assert footstep_document(step) == {"index": 3, "side": "right", "x": 0.5, "y": -0.1, "yaw": -0.2,
                                       "t_start": 1.2, "t_end": 2.0}


def test_json_numbers_are_plain_and_finite():
    from visiwalk.results import _number

    assert _number(float("nan")) is None and _number(float("inf")) is None
    assert _number(np.float64(-np.inf)) is None
    assert _number(True) is True and _number(np.bool_(False)) is False
    assert type(_number(np.bool_(False))) is bool
    assert type(_number(np.int64(3))) is int and _number(np.float32(1.5)) == 1.5
    assert _number([1.0, float("nan"), (2, np.float64(3.0))]) == [1.0, None, [2, 3.0]]


def test_a_walk_document_keeps_each_solver_timing_and_each_row_set_apart():
    from types import SimpleNamespace

    from visiwalk.pg.parameters import WalkingParameters
    from visiwalk.results import walk_result_to_json

    orientation = SimpleNamespace(build_time=0.1, solve_time=0.2, status="ok", softened=False)
    position = SimpleNamespace(build_time=0.3, solve_time=0.4, status="softened", softened=True)
    record = SimpleNamespace(iteration=0, time=0.1, mode="walk", orientation=orientation, position=position,
                             reference_time=0.05, total_time=1.0)
    rows = np.array([[0.0, 1.0, 2.0], [0.1, 1.1, 2.1]])
    result = SimpleNamespace(footsteps=(), iterations=(record,), parameters=WalkingParameters(), solver="qp",
                             com=rows, cop=rows + 0.5, com_velocity=rows * 2.0,
                             trunk_yaw=np.array([[0.0, 0.3], [0.1, 0.4]]))
    document = walk_result_to_json(result, {"steps": 0})
    assert document["timings"] == [{"iteration": 0, "t": 0.1, "mode": "walk",
                                    "orientation": {"build": 0.1, "solve": 0.2, "status": "ok",
                                                    "softened": False},
                                    "position": {"build": 0.3, "solve": 0.4, "status": "softened",
                                                 "softened": True},
                                    "reference": 0.05, "total": 1.0}]
    assert document["com"] == [[0.0, 1.0, 2.0], [0.1, 1.1, 2.1]]
    assert document["cop"] == [[0.5, 1.5, 2.5], [0.6, 1.6, 2.6]]
    assert document["com_velocity"] == [[0.0, 2.0, 4.0], [0.2, 2.2, 4.2]]
    assert document["trunk_yaw"] == [[0.0, 0.3], [0.1, 0.4]] and document["metrics"] == {"steps": 0}


def test_a_plan_document_records_each_statistic_under_its_own_name():
    from types import SimpleNamespace

    from visiwalk.maps.types import Pose2D
    from visiwalk.results import plan_document

    stats = SimpleNamespace(planning_time=0.5, roadmap_time=0.25, roadmap_size=300, roadmap_edges=1200,
                            roadmap_path_length=4.5, recursion_depth=2, subproblems=3, optimal_paths=4,
                            seed=7, blind_switches=1, start_heading_sees_landmark=True,
                            goal_heading_sees_landmark=False)
    world = SimpleNamespace(name="room", source="room.yaml", sensor=SimpleNamespace(fov_half_angle=0.75))
    result = SimpleNamespace(map=world, subsegments=(), path=np.array([[0.0, 0.0, 4.0], [1.0, 0.5, 0.0]]),
                             path_segment=np.array([0, 0]), footprints=(), stats=stats,
                             parameters={"seed": 7}, start=Pose2D(0.0, 0.0, 0.0), goal=Pose2D(1.0, 0.5, 0.0),
                             subgoals=(), length=1.118)
    document = plan_document(result)
    assert document["stats"] == {"planning_time": 0.5, "roadmap_time": 0.25, "roadmap_size": 300,
                                 "roadmap_edges": 1200, "roadmap_path_length": 4.5, "recursion_depth": 2,
                                 "subproblems": 3, "optimal_paths": 4, "seed": 7, "blind_switches": 1,
                                 "start_heading_sees_landmark": True, "goal_heading_sees_landmark": False}
    assert document["path"]["rows"] == [[0.0, 0.0, round(4.0 - 2 * math.pi, 9)], [1.0, 0.5, 0.0]]
    assert document["path"]["segment"] == [0, 0] and document["fov_half_angle"] == 0.75


def test_a_non_finite_number_anywhere_is_rejected():
    from visiwalk.results import _reject_non_finite

    _reject_non_finite({"a": [1.0, {"b": [2.0]}]})
    with pytest.raises(ValueError, match=r"non-finite number at \$\.a\[1\]"):
        _reject_non_finite({"a": [1.0, float("nan")]})
    with pytest.raises(ValueError, match=r"non-finite number at \$\.a\[0\]\.b"):
        _reject_non_finite({"a": [{"b": float("inf")}]})


def test_a_pipeline_walk_document_by_hand():
    """A hand-made Walk: its poses, the yaw rate of a trunk turning 0.5 rad/s across pi, the claim limits."""
    from types import SimpleNamespace

    from visiwalk.maps.types import Pose2D
    from visiwalk.pg.parameters import WalkingParameters
    from visiwalk.results import walk_document
    from visiwalk.walk_result import Walk
    from visiwalk.walk_settings import WalkSettings

    t = np.arange(11) * 0.1
    rows = np.column_stack([t, 0.2 * t, np.zeros(11)])
    trunk = np.column_stack([t, (3.0 + 0.5 * t + math.pi) % (2 * math.pi) - math.pi])
    result = SimpleNamespace(footsteps=(), iterations=(), parameters=WalkingParameters(), solver="qp",
                             com=rows, cop=rows, trunk_yaw=trunk,
                             com_velocity=np.column_stack([t, np.full(11, 0.2), np.zeros(11)]))
    plan = SimpleNamespace(start=Pose2D(1.0, 2.0, 0.5), goal=Pose2D(3.0, 4.0, -0.5), subgoals=(),
                           subsegments=())
    walked = Walk(map=SimpleNamespace(name="room", source="room.yaml"), settings=WalkSettings(), plan=plan,
                  fields=(), result=result, metrics={"steps": 0}, active_segment=np.zeros(11, dtype=int),
                  stage_times={"plan": 0.1})
    document = walk_document(walked)
    assert document["start"] == {"x": 1.0, "y": 2.0, "yaw": 0.5}
    assert document["goal"] == {"x": 3.0, "y": 4.0, "yaw": -0.5}
    velocities = np.array(document["velocities"])
    assert velocities[:, :3].tolist() == document["com_velocity"]
    assert velocities[:, 3] == pytest.approx(np.full(11, 0.5))
    # HRP-2 defaults: a foot turns at most opening 0.32 rad + crossing 0.09 rad per swing
    assert document["claim_settings"] == {"trunk_yaw_rate_max": 0.5, "swing_cap_rad": pytest.approx(0.41)}
    assert document["outcome"] == "reached" and document["outcome_reasons"] == []
    assert "verification" not in document and "wholebody" not in document
    assert document["noise"] == {"label": "none", "model": None}
    assert document["stage_times"] == {"plan": 0.1} and document["com_segment"] == [0] * 11
