"""Footstep lists in the conventions of other systems, and back (``visiwalk export --format steps``).

visiwalk footsteps are absolute world-frame poses with string sides and
per-step times ``t_start`` (the foot lands) and ``t_end`` (it lifts off).

* **ROS humanoid_nav_msgs/StepTarget** (relative): each footstep after the
  first is ``pose = (x, y, theta)``, its offset *in the frame of the footstep
  before it*, and ``leg`` (RIGHT = 0, LEFT = 1); the first footstep is the
  absolute reference. With ``(dx, dy)`` the world displacement and ``psi``
  the previous yaw: ``x = cos psi dx + sin psi dy``, ``y = -sin psi dx + cos psi dy``,
  ``theta = wrap(yaw - psi)``; the inverse rotates back and accumulates.
* **IHMC FootstepDataListMessage** (absolute): ``robot_side`` (LEFT = 0,
  RIGHT = 1), ``location``, ``orientation`` (a quaternion about z),
  ``swing_duration`` and ``transfer_duration`` for every step taken (the two
  initial footsteps are the stance, not steps). For step k with previous
  placement of the same foot s (lift-off ``s.t_end``) and previous footstep
  p (landed at ``p.t_start``): transfer = ``s.t_end - p.t_start``, swing =
  ``k.t_start - s.t_end``.

Converting back gives the same sides and poses (to rounding) and the same
``t_start``; IHMC does not carry when the last placement of each foot lifts
off, so those ``t_end`` are the latest landing.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from visiwalk.maps.types import wrap_angle

#: humanoid_nav_msgs/StepTarget leg values.
STEP_TARGET_LEG = {"right": 0, "left": 1}

#: IHMC robot_side values.
IHMC_SIDE = {"left": 0, "right": 1}


def to_step_targets(footsteps: Sequence[dict]) -> dict:
    """The relative StepTarget list of absolute footsteps (``{side, x, y, yaw, ...}`` dicts).

    Returns:
        ``{"reference": {side, x, y, yaw}, "steps": [{"leg", "pose": {x, y, theta}}, ...]}``.

    """
    first = footsteps[0]
    steps = []
    for previous, step in zip(footsteps, footsteps[1:], strict=False):
        dx, dy = step["x"] - previous["x"], step["y"] - previous["y"]
        c, s = math.cos(previous["yaw"]), math.sin(previous["yaw"])
        steps.append({"leg": STEP_TARGET_LEG[step["side"]],
                      "pose": {"x": c * dx + s * dy, "y": -s * dx + c * dy,
                               "theta": wrap_angle(step["yaw"] - previous["yaw"])}})
    return {"reference": {"side": first["side"], "x": first["x"], "y": first["y"], "yaw": first["yaw"]},
            "steps": steps}


def from_step_targets(targets: dict) -> list[dict]:
    """Absolute ``{side, x, y, yaw}`` footsteps of a StepTarget list (inverse of :func:`to_step_targets`)."""
    sides = {value: key for key, value in STEP_TARGET_LEG.items()}
    current = dict(targets["reference"])
    result = [dict(current)]
    for step in targets["steps"]:
        pose = step["pose"]
        c, s = math.cos(current["yaw"]), math.sin(current["yaw"])
        current = {"side": sides[step["leg"]], "x": current["x"] + c * pose["x"] - s * pose["y"],
                   "y": current["y"] + s * pose["x"] + c * pose["y"],
                   "yaw": wrap_angle(current["yaw"] + pose["theta"])}
        result.append(dict(current))
    return result


def _quaternion(yaw: float) -> dict:
    return {"x": 0.0, "y": 0.0, "z": math.sin(0.5 * yaw), "w": math.cos(0.5 * yaw)}


def _yaw(quaternion: dict) -> float:
    return wrap_angle(2.0 * math.atan2(quaternion["z"], quaternion["w"]))


def to_ihmc(footsteps: Sequence[dict]) -> dict:
    """The IHMC-style absolute footstep list (``FootstepDataListMessage`` fields) of visiwalk footsteps.

    Returns:
        ``{"initial_stance": [...], "footstep_data_list": [...]}``: the stance
        is the first placement of each foot (visiwalk dicts with their
        index), the list holds every step taken (a swing of a placed foot).

    """
    last_of_side: dict[str, dict] = {}
    stance, steps = [], []
    for number, step in enumerate(footsteps):
        same = last_of_side.get(step["side"])
        if same is None:
            stance.append(dict(step))
        else:
            previous = footsteps[number - 1]
            steps.append({
                "robot_side": IHMC_SIDE[step["side"]],
                "location": {"x": step["x"], "y": step["y"], "z": 0.0},
                "orientation": _quaternion(step["yaw"]),
                "swing_duration": step["t_start"] - same["t_end"],
                "transfer_duration": same["t_end"] - previous["t_start"],
            })
        last_of_side[step["side"]] = step
    return {"initial_stance": stance, "footstep_data_list": steps}


def from_ihmc(message: dict) -> list[dict]:
    """Footsteps ``{index, side, x, y, yaw, t_start, t_end}`` of :func:`to_ihmc`'s output (its inverse)."""
    sides = {value: key for key, value in IHMC_SIDE.items()}
    stance = {step["index"]: dict(step) for step in message["initial_stance"]}
    data_list = iter(message["footstep_data_list"])
    result: list[dict] = []
    last_of_side: dict[str, dict] = {}
    for index in range(len(stance) + len(message["footstep_data_list"])):
        if index in stance:
            step = stance[index]
        else:
            data = next(data_list)
            side = sides[data["robot_side"]]
            lift_off = result[-1]["t_start"] + data["transfer_duration"]
            last_of_side[side]["t_end"] = lift_off
            step = {"index": index, "side": side, "x": data["location"]["x"], "y": data["location"]["y"],
                    "yaw": _yaw(data["orientation"]), "t_start": lift_off + data["swing_duration"]}
        result.append(step)
        last_of_side[step["side"]] = step
    end = max(step["t_start"] for step in result)
    for step in last_of_side.values():
        step.setdefault("t_end", end)
    return result


def steps_document(footsteps: Sequence[dict]) -> dict:
    """The JSON of ``visiwalk export --format steps``: both lists and their conventions."""
    return {
        "schema_version": 1,
        "frame": "world",
        "units": {"length": "m", "angle": "rad", "time": "s"},
        "step_targets": {
            "convention": "humanoid_nav_msgs/StepTarget: pose = offset of each footstep in the frame of "
                          "the footstep before it; leg RIGHT=0, LEFT=1; reference = first footstep, absolute",
            **to_step_targets(footsteps),
        },
        "ihmc": {
            "convention": "IHMC FootstepDataListMessage: world-frame location and orientation (quaternion "
                          "x, y, z, w), robot_side LEFT=0, RIGHT=1, swing and transfer durations in s; "
                          "initial_stance: the footsteps the walk starts on",
            **to_ihmc(footsteps),
        },
    }
