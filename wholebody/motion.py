"""What a walk JSON asks of the robot at each sample: soles, CoM, trunk yaw.

The walk document (``visiwalk walk`` / ``visiwalk pg`` output, the interchange
format) is read by key names only: ``footsteps`` ``{index, side, x, y, yaw,
t_start, t_end}`` (the foot is on the ground at that pose from ``t_start``,
landing, to ``t_end``, lift-off), ``com`` rows ``[t, x, y]``, ``trunk_yaw``
rows ``[t, yaw]`` and ``parameters.com_height``. Optional keys are tolerated.

The swing foot is not in the document. Between the lift-off of one footstep
and the landing of the next footstep of the same side, with
``tau = (t - t_lift) / (t_land - t_lift)`` in [0, 1] (``docs/wholebody.md``):

- x and y blend with the quintic ``s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5``
  (zero velocity and acceleration at lift-off and landing);
- the yaw *relative to the trunk* (the hip-yaw angle) blends with the same
  ``s``: ``yaw(t) = trunk(t) + (1 - s) (yaw_lift - trunk(t_lift)) + s (yaw_land -
  trunk(t_land))`` (differences wrapped to the shorter arc). Both end values
  are within the pattern generator's hip window, so every swing sample is too;
  a blend of the world yaws instead lags a turning trunk at the start of the
  swing and leaves the window transiently;
- the sole rises by ``z(tau) = 16 h tau^2 (1 - tau)^2`` (height ``h`` at mid-swing,
  zero vertical velocity at both ends), flat (no roll or pitch).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from visiwalk.errors import InputError
from visiwalk.walk_file import walk_footsteps, walk_rows

#: Default height of the swing foot at mid-swing, m.
LIFT_HEIGHT = 0.05

#: CoM height used when the walk document names none, m (the pattern generator's default).
DEFAULT_COM_HEIGHT = 0.814


def blend(tau):
    """Quintic blend ``10 tau^3 - 15 tau^4 + 6 tau^5`` (0 at 0, 1 at 1, flat ends); tau clipped to [0, 1]."""
    tau = np.minimum(np.maximum(tau, 0.0), 1.0)
    return tau**3 * (10.0 - 15.0 * tau + 6.0 * tau**2)


def lift(tau, height: float = LIFT_HEIGHT):
    """Swing-foot height ``16 h tau^2 (1 - tau)^2`` in m (``height`` at ``tau = 0.5``, tau clipped)."""
    tau = np.minimum(np.maximum(tau, 0.0), 1.0)
    return 16.0 * height * tau**2 * (1.0 - tau) ** 2


@dataclass(frozen=True)
class Step:
    """One footstep of the walk document (world frame, SI)."""

    side: str
    x: float
    y: float
    yaw: float
    t_start: float
    t_end: float


@dataclass(frozen=True)
class WalkSamples:
    """The targets of every checked sample.

    Attributes:
        t: Sample times, s, shape (n,).
        com: CoM targets (x, y, z), shape (n, 3), m.
        trunk_yaw: Trunk yaw, rad, shape (n,).
        left: Left sole (x, y, z, yaw), shape (n, 4).
        right: Right sole (x, y, z, yaw), shape (n, 4).
        swing: ``"left"``, ``"right"`` or ``""`` (double support) per sample.
        segment: Index of the active plan segment per sample (0 without one).
        com_height: The planned CoM height, m.

    """

    t: np.ndarray
    com: np.ndarray
    trunk_yaw: np.ndarray
    left: np.ndarray
    right: np.ndarray
    swing: tuple[str, ...]
    segment: np.ndarray
    com_height: float


def _steps(document: dict, name: str) -> list[Step]:
    steps = [Step(str(item["side"]), float(item["x"]), float(item["y"]), float(item["yaw"]),
                  float(item["t_start"]), float(item["t_end"])) for item in walk_footsteps(document, name)]
    for side in ("left", "right"):
        if not any(step.side == side for step in steps):
            raise InputError(f"{name}: $.footsteps: no {side} footstep")
    return steps


def foot_at(steps: list[Step], t: float, lift_height: float, trunk=None) -> tuple[np.ndarray, bool]:
    """Pose (x, y, z, yaw) of one side's sole at time ``t`` and whether it is swinging.

    Args:
        steps: The footsteps of one side, by ``t_start``.
        t: Time, s.
        lift_height: Swing height at mid-swing, m.
        trunk: Trunk yaw as a function of time (rad); the swing yaw blends
            relative to it. None: the world yaws blend.

    """
    if t <= steps[0].t_end or len(steps) == 1:
        first = steps[0] if t <= steps[0].t_end else steps[-1]
        return np.array([first.x, first.y, 0.0, first.yaw]), False
    for previous, following in zip(steps[:-1], steps[1:], strict=True):
        if t < following.t_start:
            duration = following.t_start - previous.t_end
            tau = (t - previous.t_end) / duration if duration > 0 else 1.0
            s = float(blend(tau))
            if trunk is None:
                yaw = previous.yaw + s * math.remainder(following.yaw - previous.yaw, 2.0 * math.pi)
            else:
                at_lift = math.remainder(previous.yaw - trunk(previous.t_end), 2.0 * math.pi)
                at_land = math.remainder(following.yaw - trunk(following.t_start), 2.0 * math.pi)
                yaw = trunk(t) + (1.0 - s) * at_lift + s * at_land
            pose = np.array([previous.x + s * (following.x - previous.x),
                             previous.y + s * (following.y - previous.y),
                             float(lift(tau, lift_height)), yaw])
            return pose, True
        if t <= following.t_end:
            return np.array([following.x, following.y, 0.0, following.yaw]), False
    last = steps[-1]
    return np.array([last.x, last.y, 0.0, last.yaw]), False


def walk_samples(document: dict, name: str = "<walk>", sample_period: float | None = None,
                 lift_height: float = LIFT_HEIGHT, com_height: float | None = None) -> WalkSamples:
    """The per-sample targets of a walk document.

    Args:
        document: The walk JSON (see the module docstring).
        name: Name for error messages.
        sample_period: Check every CoM row spaced by about this (s); None: every row.
        lift_height: Swing height at mid-swing, m.
        com_height: Override of the planned CoM height, m (None: ``parameters.com_height``).

    Raises:
        InputError: A missing or malformed key.

    """
    steps = _steps(document, name)
    com = walk_rows(document, "com", 3, name)
    trunk = walk_rows(document, "trunk_yaw", 2, name)
    if sample_period is not None:
        if not sample_period > 0:
            raise InputError(f"sample period must be > 0 s, got {sample_period}")
        spacing = float(np.median(np.diff(com[:, 0]))) if len(com) > 1 else sample_period
        stride = max(1, round(sample_period / spacing))
        keep = np.arange(0, len(com), stride)
        if keep[-1] != len(com) - 1:
            keep = np.append(keep, len(com) - 1)
        chosen = keep
    else:
        chosen = np.arange(len(com))
    height = com_height
    if height is None:
        parameters = document.get("parameters") or {}
        height = float(parameters.get("com_height", DEFAULT_COM_HEIGHT))
    times = com[chosen, 0]
    unwrapped = np.unwrap(trunk[:, 1])

    def trunk_at(t: float) -> float:
        return float(np.interp(t, trunk[:, 0], unwrapped))

    yaw = np.interp(times, trunk[:, 0], unwrapped)
    by_side = {side: sorted((s for s in steps if s.side == side), key=lambda s: s.t_start)
               for side in ("left", "right")}
    feet = {side: [] for side in by_side}
    swing = []
    for t in times:
        swinging = ""
        for side, side_steps in by_side.items():
            pose, moving = foot_at(side_steps, float(t), lift_height, trunk_at)
            feet[side].append(pose)
            if moving:
                swinging = side
        swing.append(swinging)
    segments = document.get("com_segment")
    if isinstance(segments, list) and len(segments) == len(com):
        segment = np.asarray(segments, dtype=int)[chosen]
    else:
        segment = np.zeros(len(chosen), dtype=int)
    return WalkSamples(
        t=times, com=np.column_stack([com[chosen, 1:3], np.full(len(chosen), height)]), trunk_yaw=yaw,
        left=np.array(feet["left"]), right=np.array(feet["right"]), swing=tuple(swing),
        segment=segment, com_height=height,
    )
