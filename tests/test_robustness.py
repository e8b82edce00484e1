"""Robustness fixes found in review: angles at +-pi, non-finite input, tracebacks, partial output."""

from __future__ import annotations

import json
import math

import jsonschema
import numpy as np
import pytest
from conftest import EXAMPLES

from visiwalk.cli.main import main
from visiwalk.maps.types import Pose2D, wrap_angle, wrap_angles
from visiwalk.results import plan_schema, walk_schema

GARCIA = EXAMPLES / "garcia2013.yaml"
PI = math.pi
#: pi and one ulp either side, with both signs.
NEAR_PI = [
    float(value)
    for sign in (-1.0, 1.0)
    for value in (np.nextafter(sign * PI, -np.inf), sign * PI, np.nextafter(sign * PI, np.inf))
]


def run(capsys, *argv):
    code = main([*map(str, argv)])
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def _same_direction(a, b, tolerance=1e-12):
    return np.logical_and(np.abs(np.sin(a) - np.sin(b)) < tolerance,
                          np.abs(np.cos(a) - np.cos(b)) < tolerance)


# ----------------------------------------------------------- 1. yaw at +-pi
def test_wrap_angles_stays_in_half_open_interval_near_every_multiple_of_pi():
    multiples = np.arange(-200, 201) * PI
    angles = np.concatenate([np.nextafter(multiples, -np.inf), multiples,
                             np.nextafter(multiples, np.inf)])
    wrapped = wrap_angles(angles)
    assert wrapped.min() >= -PI and wrapped.max() < PI
    assert np.all(_same_direction(wrapped, angles, 1e-9))
    scalar = np.array([wrap_angle(float(angle)) for angle in angles])
    assert scalar.min() >= -PI and scalar.max() < PI


@pytest.mark.parametrize("angle", NEAR_PI)
def test_wrap_angles_of_an_angle_next_to_pi(angle):
    wrapped = float(wrap_angles(np.array([angle]))[0])
    assert -PI <= wrapped < PI
    assert _same_direction(wrapped, angle)


@pytest.mark.parametrize("angle", NEAR_PI)
def test_json_yaws_stay_inside_the_schema_bounds(angle):
    from visiwalk.results import json_yaws

    bound = plan_schema()["$defs"]["yaw"]
    for value in (json_yaws(angle), *json_yaws(np.array([angle, angle]))):
        assert -PI <= value < PI
        assert bound["minimum"] <= value <= bound["maximum"]
        assert _same_direction(value, angle, 1e-8)


@pytest.mark.parametrize("yaw", NEAR_PI)
def test_pg_at_a_start_yaw_of_pi_writes_a_schema_valid_result(yaw, tmp_path, capsys):
    output = tmp_path / "pg.json"
    code, _, err = run(capsys, "pg", "--vref", 0.2, 0, 0, "--duration", 0.5, "--start", 0, 0,
                       repr(yaw), "-o", output)
    assert code == 0, err
    document = json.loads(output.read_text())
    jsonschema.validate(document, walk_schema())
    assert _same_direction(document["footsteps"][0]["yaw"], yaw, 1e-8)


@pytest.mark.parametrize("yaw", NEAR_PI)
def test_plan_to_a_goal_yaw_of_pi_writes_a_schema_valid_plan(yaw, tmp_path, capsys):
    output = tmp_path / "plan.json"
    code, _, err = run(capsys, "plan", GARCIA, "--start", 0.5, 2.5, -1.7, "--goal", -3, 0,
                       repr(yaw), "-o", output)
    assert code == 0, err
    document = json.loads(output.read_text())
    jsonschema.validate(document, plan_schema())
    assert _same_direction(document["goal"]["yaw"], yaw, 1e-8)
    assert _same_direction(document["path"]["rows"][-1][2], yaw, 1e-6)


# ------------------------------------------------------ 2. NaN and infinity
@pytest.mark.parametrize("values", [(math.nan, 0.0, 0.0), (0.0, math.inf, 0.0), (0.0, 0.0, -math.inf),
                                    (0.0, 0.0, math.nan)])
def test_pose2d_refuses_non_finite_numbers(values):
    with pytest.raises(ValueError, match="finite"):
        Pose2D(*values)


@pytest.mark.parametrize(
    ("argv", "option"),
    [
        (["plan", GARCIA, "--start", 0.5, 2.5, "inf", "--goal", -3, 0, 0], "--start"),
        (["plan", GARCIA, "--start", 0.5, 2.5, 0, "--goal", -3, "inf", 0], "--goal"),
        (["walk", GARCIA, "--start", "nan", 2.5, 0, "--goal", -3, 0, 0], "--start"),
        (["pg", "--vref", 0.2, 0, 0, "--duration", 2, "--start", "nan", 0, 0], "--start"),
    ],
    ids=["plan-start-inf", "plan-goal-inf", "walk-start-nan", "pg-start-nan"],
)
def test_non_finite_poses_exit_2_with_one_line_and_no_file(argv, option, tmp_path, capsys):
    output = tmp_path / "out.json"
    code, _, err = run(capsys, *argv, "-o", output)
    assert code == 2
    assert len(err.strip().splitlines()) == 1 and option in err and "finite" in err
    assert not output.exists()


# ------------------------------------------------------------ 3. tracebacks
RECTANGLE_MAP = """schema_version: 1
bounds: [-5.0, -5.0, 5.0, 5.0]
landmarks:
  - {name: L, position: [0.0, 0.0]}
obstacles:
  - {type: rectangle, name: box, rect: [2.0, 2.0, 0.5, 0.5], YAW}
"""


@pytest.mark.parametrize("yaw", ["yaw: .inf", "yaw: -.inf", "yaw_deg: .inf", "yaw: .nan"])
def test_a_rectangle_with_a_non_finite_yaw_is_a_map_error(yaw, tmp_path, capsys):
    path = tmp_path / "map.yaml"
    path.write_text(RECTANGLE_MAP.replace("YAW", yaw))
    code, _, err = run(capsys, "map", "validate", path)
    assert code == 2, err
    assert len(err.strip().splitlines()) == 1
    assert "$.obstacles[0].yaw" in err and "Traceback" not in err


def test_a_rectangle_with_a_finite_yaw_is_accepted(tmp_path, capsys):
    path = tmp_path / "map.yaml"
    path.write_text(RECTANGLE_MAP.replace("YAW", "yaw_deg: 45"))
    code, _, err = run(capsys, "map", "validate", path)
    assert code == 0, err


@pytest.mark.parametrize("width", ["-1", "inf", "nan"])
def test_a_bad_lateral_width_exits_2_with_one_line(width, tmp_path, capsys):
    output = tmp_path / "w.json"
    code, _, err = run(capsys, "walk", GARCIA, "--query", "paper", "--lateral-width", width,
                       "-o", output)
    assert code == 2, err
    assert len(err.strip().splitlines()) == 1 and "--lateral-width" in err
    assert not output.exists()


def test_a_closed_stdout_pipe_exits_quietly(tmp_path):
    import subprocess
    import sys

    command = [sys.executable, "-c", "from visiwalk.cli.main import run; run()", "pg", "--vref",
               "0.2", "0", "0", "--duration", "0.5", "-o", str(tmp_path / "pg.json")]
    child = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    child.stdout.close()  # like `| head -0`: the reader is gone before the summary line
    err = child.stderr.read().decode()
    child.stderr.close()
    assert child.wait(timeout=120) == 1
    assert "Traceback" not in err and "BrokenPipe" not in err and "Exception ignored" not in err


# ------------------------------------------------------ 5. map file suffixes
@pytest.mark.parametrize("name", ["good.txt", "good", "good.yaml.bak"])
def test_load_map_refuses_other_suffixes(name, tmp_path, capsys):
    path = tmp_path / name
    path.write_text(GARCIA.read_text())
    code, _, err = run(capsys, "map", "validate", path)
    assert code == 2
    assert len(err.strip().splitlines()) == 1
    assert "unsupported file type" in err and ".yaml, .yml or .json" in err


@pytest.mark.parametrize("name", ["good.yaml", "good.YML", "good.yml"])
def test_load_map_accepts_yaml_suffixes(name, tmp_path):
    from visiwalk.maps import load_map

    path = tmp_path / name
    path.write_text(GARCIA.read_text())
    assert load_map(path).name == "garcia2013"


# --------------------------------------------------- 4. all files or none
UNWRITABLE = "/proc/visiwalk-robustness"  # an existing folder nobody may create files in


@pytest.mark.parametrize(
    ("argv", "name"),
    [
        (["plan", GARCIA, "--query", "paper"], "p.json"),
        (["pg", "--vref", 0.2, 0, 0, "--duration", 0.5], "pg.json"),
        (["field", "--goal", -3, 0, 0, "--landmark", 0, 0, "--fov", 30, "--resolution", 0.2], "f.npz"),
    ],
    ids=["plan", "pg", "field"],
)
def test_an_unwritable_plot_leaves_no_first_file(argv, name, tmp_path, capsys):
    output = tmp_path / name
    code, _, err = run(capsys, *argv, "-o", output, "--plot", f"{UNWRITABLE}.png")
    assert code == 2, err
    assert len(err.strip().splitlines()) == 1 and "cannot write" in err
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    ("argv", "name"),
    [
        (["plan", GARCIA, "--query", "paper"], "p.json"),
        (["field", "--goal", -3, 0, 0, "--landmark", 0, 0, "--fov", 30, "--resolution", 0.2], "f.npz"),
    ],
    ids=["plan", "field"],
)
def test_an_unwritable_output_leaves_no_plot(argv, name, tmp_path, capsys):
    plot = tmp_path / "figure.svg"
    code, _, err = run(capsys, *argv, "-o", f"{UNWRITABLE}-{name}", "--plot", plot)
    assert code == 2, err
    assert list(tmp_path.iterdir()) == []


def test_write_files_writes_every_file_with_the_usual_mode(tmp_path):
    import os

    from visiwalk.output import write_files

    (tmp_path / "b.bin").write_bytes(b"old")
    write_files([(tmp_path / "a.json", b"{}\n"), (str(tmp_path / "b.bin"), b"\x00\x01")])
    assert (tmp_path / "a.json").read_bytes() == b"{}\n"
    assert (tmp_path / "b.bin").read_bytes() == b"\x00\x01"
    mask = os.umask(0)
    os.umask(mask)
    assert (tmp_path / "a.json").stat().st_mode & 0o777 == 0o666 & ~mask
    assert sorted(path.name for path in tmp_path.iterdir()) == ["a.json", "b.bin"]


def test_write_files_touches_nothing_when_one_file_fails(tmp_path):
    from visiwalk.errors import InputError
    from visiwalk.output import write_files

    (tmp_path / "keep.json").write_bytes(b"old")
    for failing in (f"{UNWRITABLE}.png", tmp_path / "missing" / "x.png"):
        with pytest.raises(InputError):
            write_files([(tmp_path / "keep.json", b"new"), (tmp_path / "new.npz", b"data"),
                              (failing, b"png")])
        assert sorted(path.name for path in tmp_path.iterdir()) == ["keep.json"]
        assert (tmp_path / "keep.json").read_bytes() == b"old"


def test_figure_bytes_follows_the_suffix():
    from matplotlib.figure import Figure

    from visiwalk.errors import InputError
    from visiwalk.output import figure_bytes

    figure = Figure()
    figure.add_subplot().plot([0, 1], [1, 0])
    assert figure_bytes(figure, "x.PNG").startswith(b"\x89PNG")
    assert figure_bytes(figure, "x.pdf").startswith(b"%PDF")
    assert b"<svg" in figure_bytes(figure, "x.svg")
    with pytest.raises(InputError):
        figure_bytes(figure, "x.jpg")


# --------------------------------------------------------- 6. landmark keys
@pytest.fixture(scope="module")
def two_landmark_map():
    from visiwalk.maps import load_map

    world = load_map(EXAMPLES / "office.yaml").build_geometry()
    assert len(world.landmarks) >= 2
    return world


@pytest.mark.parametrize("key", [True, False, np.True_, 1.0, 0.0, 1.5, None, (1,)],
                         ids=repr)
def test_landmark_keys_must_be_names_or_integers(two_landmark_map, key):
    world = two_landmark_map
    point = world.landmarks[1].position
    with pytest.raises(TypeError, match="landmark key"):
        world.landmark_index(key)
    with pytest.raises(TypeError, match="landmark key"):
        world.is_free(key, (point[0] + 1.0, point[1]))
    with pytest.raises(TypeError, match="landmark key"):
        world.is_free(key, np.array([[point[0] + 1.0, point[1]]]))


def test_integer_and_name_keys_still_agree(two_landmark_map):
    world = two_landmark_map
    points = np.array([[x, y] for x in np.linspace(world.bounds[0], world.bounds[2], 9)
                       for y in np.linspace(world.bounds[1], world.bounds[3], 9)])
    for index, landmark in enumerate(world.landmarks):
        assert world.landmark_index(np.int64(index)) == index == world.landmark_index(landmark.name)
        by_name = world.is_free(landmark.name, points)
        assert np.array_equal(world.is_free(index, points), by_name)
        assert np.array_equal(world.is_free(np.int64(index), points), by_name)
        assert [world.is_free(index, (float(x), float(y))) for x, y in points] == by_name.tolist()
    with pytest.raises(KeyError):
        world.is_free(len(world.landmarks), (0.0, 0.0))
    with pytest.raises(KeyError):
        world.is_free(-1, (0.0, 0.0))


# ------------------------------------------------------ 7. one bearing()
def _body_frame_bearing(points_xy, heading, landmark_xy):
    """Independent oracle: the landmark's direction in the body frame (rotate by -heading)."""
    dx = landmark_xy[0] - points_xy[..., 0]
    dy = landmark_xy[1] - points_xy[..., 1]
    cosine, sine = np.cos(heading), np.sin(heading)
    return np.arctan2(-sine * dx + cosine * dy, cosine * dx + sine * dy)


def test_bearing_matches_the_body_frame_oracle_and_is_shared():
    from visiwalk.maps.types import bearing

    generator = np.random.default_rng(7)
    points = generator.uniform(-5.0, 5.0, size=(40, 25, 2))
    headings = generator.uniform(-20.0, 20.0, size=(40, 25))
    landmark = (0.3, -1.2)
    alpha = bearing(points, headings, landmark)
    assert alpha.shape == (40, 25)
    assert alpha.min() >= -PI and alpha.max() < PI
    difference = wrap_angles(alpha - _body_frame_bearing(points, headings, landmark))
    assert np.abs(difference).max() < 1e-9
    # counter-clockwise positive: a landmark straight to the left is at +pi/2
    assert bearing(np.array([0.0, 0.0]), 0.0, (0.0, 1.0)) == pytest.approx(PI / 2)
    assert bearing(np.array([0.0, 0.0]), 0.5, (1.0, 0.0)) == pytest.approx(-0.5)
    # one heading broadcast over many points; the landmark dead astern is -pi, never +pi
    behind = bearing(np.array([[1.0, 0.0], [2.0, 0.0]]), 0.0, (0.0, 0.0))
    assert np.all(behind == -PI)


def test_landmark_directions_stay_within_pi_of_the_reference():
    from visiwalk.pg.orientation import landmark_directions

    generator = np.random.default_rng(3)
    positions = generator.uniform(-3.0, 3.0, size=(200, 2))
    for reference in (-40.0, -PI, 0.0, 2.5, PI, 17.0):
        directions = landmark_directions(positions, (0.5, 0.5), reference)
        assert np.all(np.abs(directions - reference) <= PI)
        expected = np.arctan2(0.5 - positions[:, 1], 0.5 - positions[:, 0])
        assert np.abs(wrap_angles(directions - expected)).max() < 1e-12


def test_bearing_takes_one_landmark_per_point():
    from visiwalk.maps.types import bearing

    generator = np.random.default_rng(11)
    points = generator.uniform(-4.0, 4.0, size=(60, 2))
    headings = generator.uniform(-PI, PI, size=60)
    landmarks = generator.uniform(-4.0, 4.0, size=(60, 2))
    alpha = bearing(points, headings, landmarks)
    expected = [bearing(point, heading, landmark)
                for point, heading, landmark in zip(points, headings, landmarks, strict=True)]
    assert alpha.shape == (60,) and np.array_equal(alpha, np.array(expected))
    assert np.abs(wrap_angles(alpha - _body_frame_bearing(points, headings, landmarks.T))).max() < 1e-9
