"""Independent numpy model of the two Herdt QPs of ``pg/formulation.py`` (tests only).

Written from the formulas of ``docs`` and ``pg/formulation.py``'s module docstring, with the LIPM
integrated step by step (no prediction matrices) and the reachability polygon of the HRP-2
numbers written out: for a parameter vector ``p`` and a decision vector ``u`` it returns the
objective and the named constraint rows with their bounds, to be compared with the QP the
formulation builds (``0.5 u'Hu + g'u`` and ``A u`` between ``lba`` and ``uba``).
"""

from __future__ import annotations

import math

import numpy as np
from shapely.geometry import Point, Polygon

#: Right foot relative to a left support (mpc.md), the left one mirrored.
RIGHT_POLYGON = Polygon([(-0.28, -0.2), (-0.2, -0.3), (0.0, -0.4), (0.2, -0.3), (0.28, -0.2)])


def _views(layout, vector):
    return {name: np.asarray(vector)[part] for name, part in layout.slices.items()}


def lipm_predict(state, jerks, period: float):
    """Positions, velocities, accelerations at the N samples after ``state`` (step by step)."""
    c, v, a = (float(value) for value in state)
    rows = []
    for jerk in jerks:
        c, v, a = (c + v * period + a * period**2 / 2 + jerk * period**3 / 6,
                   v + a * period + jerk * period**2 / 2, a + jerk * period)
        rows.append((c, v, a))
    return np.array(rows).T


def position_model(parameters, layout, variables, p, u):
    """``(objective, rows)`` of the position QP; rows: name -> (values, lower, upper)."""
    n = parameters.horizon
    b, x = _views(layout, p), _views(variables, u)
    period, ratio = parameters.sampling_period, parameters.com_height / parameters.gravity
    cx, vx, ax = lipm_predict(b["com_x"], x["jerk_x"], period)
    cy, vy, ay = lipm_predict(b["com_y"], x["jerk_y"], period)
    a_x, b_x, a_y, b_y = b["linearization"]
    error_x = vx + a_x * cx + b_x * cy - b["reference_x"]
    error_y = vy + a_y * cx + b_y * cy - b["reference_y"]
    select = np.column_stack([b["select"][:n], b["select"][n:]])
    zx, zy = cx - ratio * ax, cy - ratio * ay
    offset_x = zx - b["fixed_x"] - select @ x["foot_x"]
    offset_y = zy - b["fixed_y"] - select @ x["foot_y"]
    regularisation = np.sum(b["slot_weight"] * ((x["foot_x"] - b["slot_nominal_x"]) ** 2
                                                + (x["foot_y"] - b["slot_nominal_y"]) ** 2))
    objective = 0.5 * parameters.objective_scale * (
        parameters.velocity_weight * (error_x @ error_x + error_y @ error_y)
        + parameters.average_velocity_weight * n * (error_x.mean() ** 2 + error_y.mean() ** 2)
        + b["cop_weight"] @ (offset_x**2 + offset_y**2)
        + parameters.jerk_weight * (x["jerk_x"] @ x["jerk_x"] + x["jerk_y"] @ x["jerk_y"])
        + regularisation)
    cos, sin = b["cos"], b["sin"]
    rows = {"cop": (np.concatenate([cos * offset_x + sin * offset_y, -sin * offset_x + cos * offset_y]),
                    np.concatenate([-b["half_length"], -b["half_width"]]),
                    np.concatenate([b["half_length"], b["half_width"]]))}
    omega = math.sqrt(parameters.gravity / parameters.com_height)
    capture = np.array([cx[-1] + vx[-1] / omega - b["fixed_x"][-1] - select[-1] @ x["foot_x"],
                        cy[-1] + vy[-1] / omega - b["fixed_y"][-1] - select[-1] @ x["foot_y"]])
    rotation = np.array([[cos[-1], sin[-1]], [-sin[-1], cos[-1]]])
    rows["capture"] = (rotation @ capture, -np.array([b["half_length"][-1], b["half_width"][-1]]),
                       np.array([b["half_length"][-1], b["half_width"][-1]]))
    return objective, rows


def reachable_slots(layout, variables, p, u):
    """Per footstep slot: (enabled, whether it lies in the polygon reachable from the foot before it)."""
    b, x = _views(layout, p), _views(variables, u)
    previous = [np.array(b["previous_xy"]), np.array([x["foot_x"][0], x["foot_y"][0]])]
    verdicts = []
    for slot in range(2):
        delta = np.array([x["foot_x"][slot], x["foot_y"][slot]]) - previous[slot]
        c, s = b["kin_cos"][slot], b["kin_sin"][slot]
        local = np.array([c * delta[0] + s * delta[1], -s * delta[0] + c * delta[1]])
        local[1] *= b["kin_mirror"][slot]  # a left foot: the mirror image of the right polygon
        verdicts.append((b["kin_enable"][slot] > 0.5, RIGHT_POLYGON.covers(Point(*local))))
    return verdicts


def orientation_model(parameters, layout, variables, p, u):
    """``(objective, rows)`` of the orientation QP; rows: name -> (values, lower, upper)."""
    n = parameters.horizon
    b, x = _views(layout, p), _views(variables, u)
    trunk, rate, acceleration = lipm_predict(b["state"], x["yaw_jerk"], parameters.sampling_period)
    select = np.column_stack([b["select"][:n], b["select"][n:]])
    support = b["fixed_yaw"] + select @ x["foot_yaw"]
    reference = b["reference"]
    objective = 0.5 * parameters.orientation_objective_scale * (
        parameters.trunk_yaw_weight * np.sum((trunk - reference) ** 2)
        + parameters.feet_yaw_weight * np.sum((support - reference) ** 2)
        + parameters.yaw_jerk_weight * np.sum(x["yaw_jerk"] ** 2)
        + np.sum(b["slot_weight"] * (x["foot_yaw"] - b["slot_nominal"]) ** 2))
    hip_select = np.column_stack([b["hip_select"][:n], b["hip_select"][n:]])
    blend = b["hip_fixed"] + hip_select @ x["foot_yaw"]
    rate_max, acceleration_max = parameters.trunk_yaw_rate_max, parameters.trunk_yaw_acceleration_max
    foot = x["foot_yaw"]
    rows = {
        "yaw_rate": (rate, np.full(n, -rate_max), np.full(n, rate_max)),
        "yaw_acceleration": (acceleration, np.full(n, -acceleration_max), np.full(n, acceleration_max)),
        "hip": (blend - trunk, b["hip_low"], b["hip_high"]),
        "feet_yaw": (np.array([foot[0] - b["previous_yaw"][0], foot[1] - foot[0]]), b["feet_low"],
                     b["feet_high"]),
        "fov": (trunk, b["fov_low"], b["fov_high"]),
    }
    return objective, rows
