"""``check_walk``: can a humanoid model execute a visiwalk walk, and what does its camera see?

Per sample of the walk (every CoM row, 0.1 s by default): the stance IK of
:mod:`visiwalk.wholebody.ik` (both soles, CoM at the planned height, base
yaw = trunk yaw), warm-started from the previous sample's solution moved by
the last change of configuration (a constant-velocity prediction); then the joint-limit
margins of the leg joints and, when the walk names its map, the camera's view of
the active landmark (:mod:`visiwalk.wholebody.camera`). A sample is infeasible
when the IK does not reach the targets (residual above ``reach_tolerance``:
out of reach) or a joint is beyond a limit by more than ``limit_tolerance``.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from visiwalk.errors import InputError
from visiwalk.walk_file import read_walk_document
from visiwalk.wholebody import camera as camera_model
from visiwalk.wholebody.ik import TASKS, IKSettings, StanceTarget, sole_placement, solve_stance, yaw_rotation
from visiwalk.wholebody.motion import LIFT_HEIGHT, walk_samples
from visiwalk.wholebody.profiles import RobotProfile, biped_profile, load_profile
from visiwalk.wholebody.report import CameraSummary, Infeasibility, WholeBodyReport


@dataclass(frozen=True)
class CheckSettings:
    """Settings of :func:`check_walk` (SI units).

    Attributes:
        sample_period: Check CoM rows about this far apart, s; None: every row.
        lift_height: Swing-foot height at mid-swing, m.
        reach_tolerance: Largest task residual (m or rad) of a reachable sample.
        limit_tolerance: Joint-limit excess (rad) still counted as within the limits.
        landmark_height: Landmark height, m, when the map gives none; None: the
            camera's height in the reference posture (eye level).
        vertical_half_angle: Vertical half-FOV, rad, when the map gives none;
            None: a 4:3 image (:func:`visiwalk.wholebody.camera.default_vertical_half_angle`).
        com_height: Planned CoM height override, m; None: the walk's own.
        rows: Keep per-sample rows in the report's JSON.
        ik: IK settings.

    """

    sample_period: float | None = None
    lift_height: float = LIFT_HEIGHT
    reach_tolerance: float = 1e-6
    limit_tolerance: float = 1e-6
    landmark_height: float | None = None
    vertical_half_angle: float | None = None
    com_height: float | None = None
    rows: bool = False
    ik: IKSettings = field(default_factory=IKSettings)

    def as_dict(self) -> dict:
        """JSON-ready settings (``ik`` nested)."""
        values = asdict(self)
        values.pop("rows")
        return values


def _resolve_robot(robot, document: dict) -> RobotProfile:
    """The profile to check with: given, named, or the built-in biped sized from the walk."""
    if isinstance(robot, RobotProfile):
        return robot
    parameters = document.get("parameters") or {}
    if robot is None or robot == "biped":
        return biped_profile(parameters)
    return load_profile(robot, parameters)


def _resolve_world(world, document: dict, walk_name: str):
    """The map of the walk: given, or loaded from ``map.source`` (None when the walk has no map)."""
    if world is not None:
        return world
    source = (document.get("map") or {}).get("source")
    if not source or source == "<memory>":
        return None
    from visiwalk.maps import load_map

    candidates = [Path(source)]
    if walk_name != "<walk>":
        candidates.append(Path(walk_name).parent / source)
    for candidate in candidates:
        if candidate.is_file():
            return load_map(candidate)
    raise InputError(f"{walk_name}: the walk's map {source} is not found (give the map explicitly)")


def _initial_guess(robot, com: np.ndarray, yaw: float) -> np.ndarray:
    """The reference posture turned to ``yaw`` and shifted so its CoM is at ``com`` (x, y)."""
    q = robot.q_reference.copy()
    rotation = yaw_rotation(yaw)
    reference_com = robot.com(robot.q_reference)
    offset = rotation @ (q[:3] - reference_com)
    q[0], q[1] = com[0] + offset[0], com[1] + offset[1]
    q[3:7] = pin.Quaternion(rotation @ pin.Quaternion(robot.q_reference[3:7]).toRotationMatrix()).coeffs()
    return q


def check_walk(walk, robot=None, *, world=None, settings: CheckSettings = CheckSettings()) -> WholeBodyReport:
    """Check a walk on a whole-body model.

    Args:
        walk: The walk document (dict) or the path of its JSON file.
        robot: A :class:`RobotProfile`, a profile name (``biped``, ``talos``),
            a profile YAML or URDF path; None: the robot the walk was made for
            (``settings.robot``), else the profile of the walk's map
            (``robot.profile``), else the built-in biped sized from the walk's
            parameters.
        world: The :class:`visiwalk.maps.Map` of the walk (landmarks, sensor);
            None: the walk's ``map.source`` if any (no camera check without a map).
        settings: Tolerances, swing height, camera defaults.

    Returns:
        The report (``feasible``, first infeasible sample, margins, residuals,
        camera, timings).

    Raises:
        InputError: The walk document is unreadable or malformed.
        WholeBodyError: The robot cannot be loaded.

    """
    start = time.perf_counter()
    document, walk_name = read_walk_document(walk)
    world = _resolve_world(world, document, walk_name)
    if robot is None:
        robot = (document.get("settings") or {}).get("robot")
    if robot is None and world is not None and getattr(world.robot, "profile", ""):
        robot = world.robot.profile
    profile = _resolve_robot(robot, document)
    model_start = time.perf_counter()
    model = profile.model()
    model_time = time.perf_counter() - model_start
    samples = walk_samples(document, walk_name, settings.sample_period, settings.lift_height,
                           settings.com_height)
    landmarks = _landmarks(world, document, samples, model, settings)

    n = len(samples.t)
    joints = model.joints
    indices = model.joint_indices
    lower, upper = model.lower, model.upper
    margins = np.zeros((n, len(joints)))
    angles = np.zeros((n, len(joints)))
    residuals = np.zeros((n, len(TASKS)))
    iterations = np.zeros(n, dtype=int)
    status = []
    solve_times = np.zeros(n)
    views = []
    camera_track = []
    q_previous = _initial_guess(model, samples.com[0], samples.trunk_yaw[0])
    velocity = np.zeros(model.model.nv)  # configuration change over the last sample (warm-start prediction)
    restarts = 0
    for k in range(n):
        left, right = samples.left[k], samples.right[k]
        target = StanceTarget(sole_placement(*left[:3], left[3]), sole_placement(*right[:3], right[3]),
                              samples.com[k], float(samples.trunk_yaw[k]))
        tic = time.perf_counter()
        guess = pin.integrate(model.model, q_previous, velocity)
        solution, restarted = _solve_sample(model, target, guess, settings)
        solve_times[k] = time.perf_counter() - tic
        restarts += restarted
        residuals[k] = solution.residuals
        iterations[k] = solution.iterations
        q = solution.q
        margins[k] = np.minimum(q[indices] - lower, upper - q[indices])
        angles[k] = q[indices]
        if solution.residual > settings.reach_tolerance:
            status.append("unreachable")
        else:
            status.append("limits" if margins[k].min() < -settings.limit_tolerance else "ok")
            moved = k > 0 and not restarted
            velocity = pin.difference(model.model, q_previous, q) if moved else np.zeros_like(velocity)
            q_previous = q
        if landmarks is not None:
            placement = model.data.oMf[model.camera]  # the kinematics of q (see _solve_sample)
            axis = placement.rotation[:, 2]
            camera_track.append((*placement.translation[:2], float(np.arctan2(axis[1], axis[0]))))
            views.append(camera_model.view_of(placement.rotation, placement.translation, landmarks["xyz"][k],
                                              landmarks["horizontal"], landmarks["vertical"]))
    reachable = np.array([item != "unreachable" for item in status])
    velocities = _peak_velocities(samples.t[reachable], angles[reachable])
    return _report(profile, model, settings, walk_name, samples, margins, residuals, iterations, status,
                   solve_times, views, camera_track, landmarks, model_time, time.perf_counter() - start,
                   velocities, restarts)


def _margin(model, q: np.ndarray) -> float:
    indices = model.joint_indices
    return float(np.min(np.minimum(q[indices] - model.lower, model.upper - q[indices])))


def _solve_sample(model, target: StanceTarget, guess: np.ndarray, settings: CheckSettings):
    """The IK of one sample, restarted from the reference posture when the warm start fails.

    A warm start can sit on another branch of the IK (a knee bent backwards
    after the leg passed near its stretched singularity) or fail to converge;
    the reference posture turned to the trunk yaw and placed under the CoM is
    then tried too, and the better solution kept (reachable first, then the
    larger smallest joint margin). ``model.data`` holds the kinematics of the
    returned configuration.

    Returns:
        The solution and whether the restart was tried (1) or not (0).
    """
    solution = solve_stance(model, target, guess, settings.ik)
    reachable = solution.residual <= settings.reach_tolerance
    margin = _margin(model, solution.q)
    if reachable and margin >= -settings.limit_tolerance:
        return solution, 0
    retry = solve_stance(model, target, _initial_guess(model, target.com, target.base_yaw), settings.ik)
    retry_reachable = retry.residual <= settings.reach_tolerance
    if retry_reachable and (not reachable or _margin(model, retry.q) > margin):
        pin.framesForwardKinematics(model.model, model.data, retry.q)
        return retry, 1
    pin.framesForwardKinematics(model.model, model.data, solution.q)
    return solution, 1


def _peak_velocities(t: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """Largest |finite-difference joint rate| per joint over consecutive samples, rad/s."""
    if len(t) < 2:
        return np.zeros(angles.shape[1])
    return np.max(np.abs(np.diff(angles, axis=0)) / np.diff(t)[:, None], axis=0)


def _landmarks(world, document: dict, samples, model, settings: CheckSettings) -> dict | None:
    """Per-sample landmark positions (x, y, z) and the FOV half-angles, or None without a map."""
    if world is None:
        return None
    segments = document.get("segments") or []
    names = [segment.get("landmark") for segment in segments if isinstance(segment, dict)]
    if not names:
        names = [world.landmarks[0].name]
    camera_height = model.frame_placement(model.q_reference, model.camera).translation[2]
    xyz = np.zeros((len(samples.t), 3))
    heights = set()
    for k, segment in enumerate(samples.segment):
        name = names[min(max(int(segment), 0), len(names) - 1)]
        try:
            landmark = world.landmark(name)
        except (KeyError, IndexError, ValueError) as error:
            raise InputError(f"the walk's landmark {name!r} is not in map {world.name}") from error
        height = getattr(landmark, "height", None)
        if height is None:
            height = settings.landmark_height if settings.landmark_height is not None else camera_height
        heights.add(float(height))
        xyz[k] = (landmark.position[0], landmark.position[1], height)
    horizontal = float(world.sensor.fov_half_angle)
    vertical = getattr(world.sensor, "fov_vertical_half_angle", None) or settings.vertical_half_angle
    if vertical is None:
        vertical = camera_model.default_vertical_half_angle(horizontal)
    return {"xyz": xyz, "horizontal": horizontal, "vertical": float(vertical), "heights": sorted(heights),
            "eye_level": settings.landmark_height is None and all(
                getattr(world.landmark(name), "height", None) is None for name in set(names))}


def _report(profile, model, settings, walk_name, samples, margins, residuals, iterations, status, solve_times,
            views, camera_track, landmarks, model_time, total_time, velocities, restarts) -> WholeBodyReport:
    names = [info.name for info in model.joints]
    status_array = np.array(status)
    bad = status_array != "ok"
    first = None
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        if status[k] == "unreachable":
            task = int(np.argmax(residuals[k]))
            first = Infeasibility(float(samples.t[k]), "unreachable", TASKS[task], float(residuals[k, task]))
        else:
            j = int(np.argmin(margins[k]))
            first = Infeasibility(float(samples.t[k]), "joint limit", names[j], float(-margins[k, j]))
    reachable = status_array != "unreachable"
    worst_excess = {}
    for j, name in enumerate(names):
        excess = -margins[reachable, j].min() if reachable.any() else 0.0
        if excess > settings.limit_tolerance:
            worst_excess[name] = float(excess)
    if reachable.any():
        masked = np.where(reachable[:, None], margins, np.inf)
        k, j = np.unravel_index(int(np.argmin(masked)), masked.shape)
        smallest = {"joint": names[j], "t": float(samples.t[k]), "margin": float(margins[k, j])}
    else:
        smallest = None
    feasible_rows = ~bad
    max_residual = {task: float(residuals[feasible_rows, i].max()) if feasible_rows.any() else None
                    for i, task in enumerate(TASKS)}
    camera = None
    if landmarks is not None:
        in_view = np.array([view.in_view for view in views])
        camera = CameraSummary(
            in_view_fraction=float(in_view.mean()),
            max_off_axis=float(max(view.off_axis for view in views)),
            max_horizontal=float(max(abs(view.horizontal) for view in views)),
            max_vertical=float(max(abs(view.vertical) for view in views)),
            horizontal_half_angle=landmarks["horizontal"], vertical_half_angle=landmarks["vertical"],
            landmark_heights=tuple(landmarks["heights"]), eye_level=bool(landmarks["eye_level"]),
        )
    timings = {
        "total_s": float(total_time), "model_s": float(model_time), "ik_s": float(solve_times.sum()),
        "per_sample_median_s": float(np.median(solve_times)), "per_sample_max_s": float(solve_times.max()),
        "iterations_mean": float(iterations.mean()), "iterations_max": int(iterations.max()),
        "reference_restarts": int(restarts),
    }
    return WholeBodyReport(
        robot=profile.name, model_source=profile.source, urdf=profile.urdf_path, dof=model.dof,
        joints=tuple(names), walk=walk_name, settings=settings.as_dict(), samples=len(samples.t),
        feasible=not bad.any(), infeasible_samples=int(bad.sum()),
        unreachable_samples=int((status_array == "unreachable").sum()),
        limit_samples=int((status_array == "limits").sum()), first_infeasible=first,
        worst_excess=worst_excess, smallest_margin=smallest, max_residual=max_residual, camera=camera,
        timings=timings, t=samples.t, status=tuple(status), margins=margins, residuals=residuals,
        iterations=iterations, views=tuple(views), swing=samples.swing, include_rows=settings.rows,
        camera_track=np.array(camera_track).reshape(-1, 3),
        peak_velocity={name: float(value) for name, value in zip(names, velocities, strict=True)},
        velocity_limit={info.name: info.velocity for info in model.joints},
        landmarks=np.zeros((0, 3)) if landmarks is None else landmarks["xyz"],
        walking_values=profile.walking_values(), com_height=samples.com_height,
        lower=tuple(float(value) for value in model.lower),
        upper=tuple(float(value) for value in model.upper),
    )

