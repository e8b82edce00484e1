"""Whole-body feasibility: profiles, IK against forward kinematics, walks classified, report, CLI."""

from __future__ import annotations

import copy
import dataclasses
import json
import math

import jsonschema
import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given
from hypothesis import settings as hypothesis_settings
from hypothesis import strategies as st

from visiwalk.cli.main import main
from visiwalk.errors import InputError, WholeBodyError
from visiwalk.wholebody import check_walk, load_profile, report_schema, robot_data
from visiwalk.wholebody.camera import default_vertical_half_angle, view_of
from visiwalk.wholebody.check import CheckSettings
from visiwalk.wholebody.ik import StanceTarget, solve_stance
from visiwalk.wholebody.motion import blend, lift, walk_samples
from visiwalk.wholebody.profiles import biped_profile

needs_talos = pytest.mark.skipif(
    robot_data.robots_folder() is None,
    reason="example-robot-data is not installed (pip install 'visiwalk[robots]')")


def pg_walk(tmp_path_factory, vx: float, wz: float, duration: float) -> dict:
    """An MPC walk at a constant reference (HRP-2 parameters), through ``visiwalk pg``."""
    path = tmp_path_factory.mktemp("walks") / "walk.json"
    assert main(["--quiet", "pg", "--vref", str(vx), "0", str(wz), "--duration", str(duration),
                 "-o", str(path)]) == 0
    return json.loads(path.read_text())


@pytest.fixture(scope="module")
def straight_walk(tmp_path_factory) -> dict:
    """A 3 s walk forward with a slight turn."""
    return pg_walk(tmp_path_factory, 0.2, 0.1, 3.0)


@pytest.fixture(scope="module")
def turning_walk(tmp_path_factory) -> dict:
    """A walk turning on the spot at 0.4 rad/s (rides the pattern generator's hip window)."""
    return pg_walk(tmp_path_factory, 0.1, 0.4, 4.0)


# ---------------------------------------------------------------- profiles
@hypothesis_settings(max_examples=15, deadline=None)
@given(com_height=st.floats(0.5, 1.2), separation=st.floats(0.1, 0.3))
def test_biped_is_sized_from_the_spec(com_height, separation):
    profile = biped_profile({"com_height": com_height, "foot_separation": separation})
    values = profile.walking_values()
    assert values["com_height"] == pytest.approx(com_height, abs=1e-9)
    assert values["foot_separation"] == pytest.approx(separation, abs=1e-9)
    assert values["hip_yaw_min"] == pytest.approx(math.radians(-30.0))
    assert values["hip_yaw_max"] == pytest.approx(math.radians(45.0))


def test_robot_spec_carries_the_profile_values():
    spec = load_profile("biped", {"com_height": 0.7, "foot_separation": 0.18}).robot_spec()
    assert spec.com_height == pytest.approx(0.7, abs=1e-9)
    assert spec.foot_separation == pytest.approx(0.18, abs=1e-9)


def test_unknown_profile_is_a_wholebody_error(tmp_path):
    with pytest.raises(WholeBodyError):
        load_profile("hrp7")
    with pytest.raises(WholeBodyError, match="YAML beside it"):
        (tmp_path / "robot.urdf").write_text("<robot name='r'/>")
        load_profile(tmp_path / "robot.urdf")


def test_urdf_with_yaml_profile_matches_the_builtin(tmp_path):
    builtin = biped_profile()
    (tmp_path / "robot.urdf").write_text(builtin.urdf_text)
    posture = {name: angle for name, angle in builtin.reference_posture}
    (tmp_path / "robot.yaml").write_text(json.dumps({
        "name": "mine", "urdf": "robot.urdf", "reference_posture": posture,
        "frames": {"base": builtin.base_frame, "left_sole": builtin.left_sole_frame,
                   "right_sole": builtin.right_sole_frame, "camera": builtin.camera_frame},
        "walking": {"foot_length": 0.25}}))
    profile = load_profile(tmp_path / "robot.urdf")
    assert profile.source == "urdf"
    values = profile.walking_values()
    assert values["foot_length"] == 0.25
    for key in ("com_height", "foot_separation", "hip_yaw_min", "hip_yaw_max", "hip_yaw_rate_max"):
        assert values[key] == pytest.approx(builtin.walking_values()[key])


def test_profile_with_a_missing_frame_is_refused(tmp_path):
    builtin = biped_profile()
    (tmp_path / "robot.urdf").write_text(builtin.urdf_text)
    (tmp_path / "robot.yaml").write_text(json.dumps({
        "name": "mine", "urdf": "robot.urdf", "reference_posture": {},
        "frames": {"base": "pelvis", "left_sole": "left_sole", "right_sole": "right_sole", "camera": "eye"}}))
    with pytest.raises(WholeBodyError, match="eye"):
        load_profile(tmp_path / "robot.yaml").model()


@needs_talos
def test_talos_profile_measures_its_walking_values():
    values = load_profile("talos").walking_values()
    model = load_profile("talos").model()
    assert model.dof == 18
    assert values["hip_yaw_min"] == pytest.approx(-0.349065850399)
    assert values["hip_yaw_max"] == pytest.approx(math.pi / 2, abs=1e-9)
    assert 0.8 < values["com_height"] < 0.95
    assert values["foot_separation"] == pytest.approx(0.17, abs=1e-3)


# ---------------------------------------------------------------- IK
@pytest.mark.parametrize("name", ["biped", pytest.param("talos", marks=needs_talos)])
def test_ik_reaches_targets_taken_from_forward_kinematics(name):
    robot = load_profile(name).model()
    rng = np.random.default_rng(7)
    for _ in range(20):
        truth = robot.q_reference.copy()
        truth[robot.joint_indices] += rng.uniform(-0.15, 0.15, len(robot.joints))
        yaw = rng.uniform(-math.pi, math.pi)
        truth[:2] += rng.uniform(-1.0, 1.0, 2)
        truth[3:7] = pin.Quaternion(pin.utils.rpyToMatrix(0.0, 0.0, yaw)).coeffs()
        data = robot.model.createData()
        pin.framesForwardKinematics(robot.model, data, truth)
        target = StanceTarget(data.oMf[robot.left_sole].copy(), data.oMf[robot.right_sole].copy(),
                              pin.centerOfMass(robot.model, data, truth).copy(), yaw)
        solution = solve_stance(robot, target, robot.q_reference)
        assert solution.converged and solution.residual <= 1e-9
        # independent check: forward kinematics of the solution on a fresh data object
        check = robot.model.createData()
        pin.framesForwardKinematics(robot.model, check, solution.q)
        for frame, placement in ((robot.left_sole, target.left_sole), (robot.right_sole, target.right_sole)):
            assert np.allclose(check.oMf[frame].homogeneous, placement.homogeneous, atol=1e-8)
        assert np.allclose(pin.centerOfMass(robot.model, check, solution.q), target.com, atol=1e-8)
        assert np.allclose(solution.q[robot.joint_indices], truth[robot.joint_indices], atol=1e-6)


# ---------------------------------------------------------------- swing and camera
@given(st.floats(0.0, 1.0))
def test_swing_profile_is_symmetric_and_bounded(tau):
    assert 0.0 <= blend(tau) <= 1.0
    assert blend(tau) + blend(1.0 - tau) == pytest.approx(1.0)
    assert 0.0 <= lift(tau, 0.05) <= 0.05 + 1e-15
    assert lift(tau, 0.05) == pytest.approx(lift(1.0 - tau, 0.05))


def test_swing_endpoints():
    assert blend(0.0) == 0.0 and blend(1.0) == 1.0 and lift(0.5, 0.05) == pytest.approx(0.05)
    assert lift(0.0) == 0.0 and lift(1.0) == 0.0


def test_swing_foot_moves_only_between_liftoff_and_landing(straight_walk):
    samples = walk_samples(straight_walk)
    steps = straight_walk["footsteps"]
    for k, t in enumerate(samples.t):
        for side, feet in (("left", samples.left), ("right", samples.right)):
            on_ground = [s for s in steps if s["side"] == side and s["t_start"] <= t <= s["t_end"]]
            if on_ground:
                assert feet[k][2] == 0.0
                assert feet[k][:2] == pytest.approx([on_ground[0]["x"], on_ground[0]["y"]])
            else:
                assert samples.swing[k] == side and feet[k][2] > 0.0


@given(st.floats(-1.5, 1.5), st.floats(-1.0, 1.0))
def test_camera_angles_against_a_direct_construction(horizontal, vertical):
    # optical frame looking along world +x: x_cam = -y_world, y_cam = -z_world, z_cam = +x_world
    rotation = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
    distance = 3.0
    landmark = np.array([distance, -distance * math.tan(horizontal), -distance * math.tan(vertical)])
    view = view_of(rotation, np.zeros(3), landmark, math.radians(45), math.radians(30))
    assert view.horizontal == pytest.approx(horizontal, abs=1e-9)
    # elevation below the camera's x-z plane: atan(d_y / |(d_x, d_z)|)
    elevation = math.atan2(math.tan(vertical), math.hypot(math.tan(horizontal), 1.0))
    assert view.vertical == pytest.approx(elevation, abs=1e-9)
    expected = abs(horizontal) <= math.radians(45) and abs(vertical) <= math.radians(30)
    if abs(abs(horizontal) - math.radians(45)) > 1e-9 and abs(abs(vertical) - math.radians(30)) > 1e-9:
        assert view.in_view == expected


def test_landmark_behind_the_camera_is_out_of_view():
    rotation = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
    view = view_of(rotation, np.zeros(3), np.array([-2.0, 0.0, 0.0]), 1.0, 1.0)
    assert not view.in_view and view.off_axis == pytest.approx(math.pi)


def test_default_vertical_fov_is_a_4_by_3_image():
    assert math.degrees(default_vertical_half_angle(math.radians(45))) == pytest.approx(36.8699, abs=1e-4)


# ---------------------------------------------------------------- walks classified
def test_mpc_walk_is_feasible_on_the_biped(straight_walk):
    report = check_walk(straight_walk, "biped")
    assert report.feasible and report.infeasible_samples == 0
    assert max(report.max_residual.values()) <= 1e-6
    assert report.samples == len(straight_walk["com"])


def test_turning_walk_is_feasible_on_the_biped(turning_walk):
    report = check_walk(turning_walk)
    assert report.feasible, report.first_infeasible


def test_com_too_high_for_the_legs_is_unreachable(straight_walk):
    walk = copy.deepcopy(straight_walk)
    walk["parameters"]["com_height"] = 0.814
    robot = biped_profile({"com_height": 0.814})
    report = check_walk(walk, robot, settings=CheckSettings(com_height=1.3))
    assert not report.feasible
    assert report.unreachable_samples == report.samples
    assert report.first_infeasible.reason == "unreachable"


def test_turn_beyond_the_hip_range_fails_on_the_hip_yaw(straight_walk):
    walk = copy.deepcopy(straight_walk)
    # every foot 40° right of the trunk: left hip yaw -40° < -30° (right hip -40° within [-45°, 30°])
    for step in walk["footsteps"]:
        step["yaw"] = step["yaw"] - math.radians(40.0)
    report = check_walk(walk, "biped")
    assert not report.feasible
    assert report.first_infeasible.reason == "joint limit"
    assert report.first_infeasible.what == "left_hip_yaw"
    assert report.first_infeasible.t == 0.0  # the walk starts with the feet along the trunk
    assert report.first_infeasible.excess == pytest.approx(math.radians(10.0), abs=1e-6)
    assert report.worst_excess["left_hip_yaw"] >= math.radians(10.0) - 1e-6


@needs_talos
def test_turning_walk_planned_for_hrp2_fails_on_talos_hip(turning_walk):
    report = check_walk(turning_walk, "talos")
    assert not report.feasible
    assert set(report.worst_excess) <= {"leg_left_1_joint", "leg_right_1_joint"}
    # at most the gap between the pattern generator's -30° and Talos's -20° (the generator's
    # continuous hip window is shrunk by half the feet-yaw step, so the trunk rides below -30°)
    assert 1e-3 < max(report.worst_excess.values()) <= math.radians(10.0) + 1e-3


def test_report_follows_its_schema(straight_walk):
    document = check_walk(straight_walk, settings=CheckSettings(rows=True)).to_json()
    jsonschema.validate(document, report_schema())
    assert len(document["rows"]) == document["samples"]


def test_bad_walk_documents_are_input_errors(straight_walk):
    with pytest.raises(InputError, match="footsteps"):
        check_walk({"com": [[0, 0, 0]], "trunk_yaw": [[0, 0]]})
    walk = copy.deepcopy(straight_walk)
    walk["footsteps"][0]["side"] = "middle"
    with pytest.raises(InputError, match="side"):
        check_walk(walk)


# ---------------------------------------------------------------- command line
def test_check_command_exit_codes(tmp_path, straight_walk, capsys):
    walk_file = tmp_path / "walk.json"
    walk_file.write_text(json.dumps(straight_walk))
    report_file = tmp_path / "report.json"
    assert main(["--quiet", "check", str(walk_file), "-o", str(report_file),
                 "--plot", str(tmp_path / "margins.png")]) == 0
    assert json.loads(report_file.read_text())["feasible"] is True
    assert (tmp_path / "margins.png").stat().st_size > 0

    infeasible = copy.deepcopy(straight_walk)
    for step in infeasible["footsteps"]:
        step["yaw"] -= math.radians(40.0)
    bad_file = tmp_path / "turned.json"
    bad_file.write_text(json.dumps(infeasible))
    capsys.readouterr()
    assert main(["--quiet", "check", str(bad_file), "-o", str(tmp_path / "bad.json")]) == 5
    error = capsys.readouterr().err.strip().splitlines()
    assert len(error) == 1 and "left_hip_yaw" in error[0] and "t = " in error[0]
    assert (tmp_path / "bad.json").is_file()

    (tmp_path / "broken.json").write_text("{not json")
    assert main(["--quiet", "check", str(tmp_path / "broken.json"), "-o", str(tmp_path / "x.json")]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1
    assert not (tmp_path / "x.json").exists()
    assert main(["--quiet", "check", str(walk_file), "--robot", "nobody",
                 "-o", str(tmp_path / "y.json")]) == 2


# ---------------------------------------------------------------- maps
def test_map_robot_profile_fills_the_values_the_map_does_not_give(tmp_path):
    from visiwalk.maps import load_map
    from visiwalk.wholebody import resolve_robot

    path = tmp_path / "map.yaml"
    path.write_text(json.dumps({
        "schema_version": 1, "bounds": [0, 0, 5, 5], "obstacles": [],
        "robot": {"profile": "biped", "com_height": 0.7, "radius": 0.35},
        "sensor": {"fov_half_angle_deg": 45, "fov_vertical_half_angle_deg": 30},
        "landmarks": [{"name": "L", "position": [1, 1], "height": 1.2}]}))
    world = load_map(path)
    assert world.robot.profile == "biped" and world.landmarks[0].height == 1.2
    assert world.sensor.fov_vertical_half_angle == pytest.approx(math.radians(30))
    spec = resolve_robot(world.robot)
    assert spec.com_height == 0.7 and spec.radius == 0.35
    assert spec.hip_yaw_min == pytest.approx(math.radians(-30)) and spec.profile == "biped"
    assert resolve_robot(load_map(path).robot) == spec


@needs_talos
def test_talos_profile_spec_has_talos_hips():
    from visiwalk.maps.model import RobotSpec
    from visiwalk.wholebody import resolve_robot

    spec = resolve_robot(RobotSpec(profile="talos", radius=0.4, explicit=("profile", "radius")))
    assert spec.hip_yaw_min == pytest.approx(-0.349065850399) and spec.radius == 0.4
    assert spec.foot_separation == pytest.approx(0.17, abs=1e-3)


@needs_talos
def test_talos_hip_yaw_speed_reaches_the_walking_parameters_unless_the_map_gives_one():
    """#10 item 5: the profile's hip_yaw_rate_max (the URDF's velocity limit) drives the MPC."""
    import xml.etree.ElementTree as ElementTree

    from visiwalk.maps.model import RobotSpec
    from visiwalk.pg.parameters import WalkingParameters
    from visiwalk.wholebody import resolve_robot

    profile = load_profile("talos")
    joints = {joint.get("name"): joint for joint in ElementTree.fromstring(profile.urdf_text).iter("joint")
              if joint.get("type")}  # not the transmissions' <joint> references
    velocity = float(joints["leg_left_1_joint"].find("limit").get("velocity"))  # Talos's left hip yaw
    spec = resolve_robot(RobotSpec(profile="talos", explicit=("profile",)))
    assert spec.hip_yaw_rate_max == pytest.approx(velocity)
    assert WalkingParameters.from_robot(spec).hip_yaw_rate_max == pytest.approx(velocity)
    given = resolve_robot(RobotSpec(profile="talos", hip_yaw_rate_max=0.3,
                                    explicit=("profile", "hip_yaw_rate_max")))
    assert WalkingParameters.from_robot(given).hip_yaw_rate_max == 0.3


# ---------------------------------------------------------------- walks planned for a profile
def walk_document_of(result) -> dict:
    """The walk-JSON keys check_walk reads, straight from a WalkResult (no writer involved)."""
    steps = [{"index": s.index, "side": s.side, "x": s.pose.x, "y": s.pose.y, "yaw": s.pose.yaw,
              "t_start": s.t_start, "t_end": s.t_end} for s in result.footsteps]
    return {"footsteps": steps, "com": result.com.tolist(), "trunk_yaw": result.trunk_yaw.tolist(),
            "parameters": {"com_height": result.parameters.com_height}}


@pytest.mark.parametrize("name", ["biped", pytest.param("talos", marks=needs_talos)])
def test_turn_planned_with_the_profile_parameters_is_feasible_on_its_model(name):
    from visiwalk.pg.parameters import WalkingParameters
    from visiwalk.pg.walk import SimulationSettings, simulate_constant

    spec = load_profile(name).robot_spec()
    parameters = WalkingParameters.from_robot(spec)
    assert parameters.hip_yaw_min == pytest.approx(spec.hip_yaw_min)
    walk = walk_document_of(simulate_constant((0.1, 0.0, 0.4), 4.0,
                                                settings=SimulationSettings(parameters=parameters)))
    report = check_walk(walk, name)
    assert report.feasible, report.first_infeasible
    assert max(report.max_residual.values()) <= 1e-6


def test_walk_wholebody_writes_the_summary(tmp_path):
    from visiwalk.results import walk_schema

    path = tmp_path / "walk.json"
    assert main(["--quiet", "walk", "--example", "garcia2013", "--query", "paper", "--wholebody",
                 "-o", str(path)]) == 0
    document = json.loads(path.read_text())
    jsonschema.validate(document, walk_schema())
    assert document["wholebody"]["feasible"] is True and document["wholebody"]["robot"] == "biped"
    assert document["wholebody"]["samples"] == len(document["com"])
    assert "wholebody" in document["stage_times"]


def test_paper_wholebody_adds_its_rows():
    from visiwalk.experiments import paper_settings, run_paper

    results = run_paper(seeds=1, setting=paper_settings(noise=("tick",), drift_xy=0.0, wholebody=True))
    for runs in results.runs.values():
        assert all(run["wholebody_infeasible_samples"] == 0 for run in runs)
        assert all(0.0 <= run["camera_in_fov_fraction"] <= 1.0 for run in runs)
    table = results.table()
    assert "whole-body infeasible samples" in table and "camera FOV (3-D)" in table
    unchecked = dataclasses.replace(results, setting=dataclasses.replace(results.setting, wholebody=False))
    assert "whole-body" not in unchecked.table()


def test_walk_infeasible_for_its_robot_exits_5_with_the_first_sample(tmp_path, capsys):
    builtin = biped_profile()
    (tmp_path / "tall.urdf").write_text(builtin.urdf_text)
    (tmp_path / "tall.yaml").write_text(json.dumps({
        "name": "tall", "urdf": "tall.urdf", "reference_posture": dict(builtin.reference_posture),
        "frames": {"base": builtin.base_frame, "left_sole": builtin.left_sole_frame,
                   "right_sole": builtin.right_sole_frame, "camera": builtin.camera_frame},
        "walking": {"com_height": 1.3}}))  # the MPC walks 1.3 m high on legs built for 0.814 m
    path = tmp_path / "walk.json"
    capsys.readouterr()
    code = main(["--quiet", "walk", "--example", "garcia2013", "--query", "paper",
                 "--robot", str(tmp_path / "tall.yaml"), "--wholebody", "-o", str(path)])
    assert code == 5
    error = capsys.readouterr().err.strip().splitlines()
    assert len(error) == 1 and "infeasible" in error[0]
    assert "out of reach" in error[0] and "t = 0 s" in error[0]
    document = json.loads(path.read_text())
    assert document["outcome"] == "infeasible" and document["wholebody"]["feasible"] is False
    assert document["parameters"]["com_height"] == 1.3
