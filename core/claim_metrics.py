"""Metrics that measure the claim of Section V: in-place rotations and fast foot rotations.

The paper claims that lateral motion near the locus of in-place rotations
removes the in-site rotations and the high foot rotation speeds that noise
causes with purely non-holonomic tracking. Every function here is pure (numpy
arrays in, numbers out) and ignores the lateral sway of the CoM, which
oscillates with the step period and would otherwise look like motion or
rotation. Inputs follow the walk JSON: ``com`` rows ``[t, x, y]`` and
``trunk_yaw`` rows ``[t, yaw]`` every ``T``, footsteps with ``side``, ``yaw``,
``t_start``, ``t_end``, ``heading_reference`` rows ``[t, θ_ref]`` (the trunk
yaw target of each MPC iteration) and ``locus_distance`` rows ``[t, d]``
(distance of the true CoM to the locus of in-place rotations).

Definitions (thresholds are the module constants):

* **stride-window in-place rotation**: over a window of one stride
  (:data:`STRIDE_S`, two steps, so the sway cancels), the trunk turns by
  ``|Δθ| ≥`` :data:`ROTATION_MIN_RAD` while the CoM moves at most
  :data:`ROTATION_RADIUS_M` ``· |Δθ|`` (a turning radius below 0.5 m). An
  *episode* is a maximal run of overlapping such windows; its *yaw* is the
  trunk yaw travel ``Σ |dθ|`` over the episode;
* **trunk yaw rate** (Fig. 5's θ velocity): forward differences of the
  trunk yaw; p95, p99, time above :data:`YAW_RATE_HIGH` and the fraction of
  time at the rate limit (a saturation flag);
* **yaw travel** ``Σ |dθ_trunk|`` split by the distance of the CoM to the
  locus (near: ``≤`` :data:`LOCUS_NEAR_M`);
* **turn-backs**: reversals of the trunk's turning direction by at least
  :data:`TURN_BACK_RAD` from the last extremum (hysteresis: wobbles smaller
  than that never count);
* **heading-reference jumps**: changes of ``θ_ref`` between consecutive
  iterations larger than :data:`REFERENCE_JUMP_RAD` (the 2φ jump at the
  locus); **heading error** ``|θ_ref − θ_trunk|``: its mean and the time it
  exceeds :data:`HEADING_ERROR_HIGH`;
* **feet**: a *swing* is the yaw change of one foot between two of its
  consecutive placements; swings above :data:`SWING_LARGE_RAD`, the fraction
  of swings at the cap of the orientation stage (a saturation flag: a metric
  at its cap cannot compare anything), and sign reversals of successive
  swing increments larger than :data:`INCREMENT_MIN_RAD`.

All counts and times are taken *en route* when ``span`` is given: from the
first lift-off to the landing of the final stance (the alignment turns
standing at the start and at the goal are the same task in every experiment).
"""

from __future__ import annotations

import math

import numpy as np

from visiwalk.maps.types import wrap_angles

STRIDE_S = 1.6
ROTATION_MIN_RAD = 0.2
ROTATION_RADIUS_M = 0.5
YAW_RATE_HIGH = 0.3
RATE_LIMIT_TOLERANCE = 0.01
LOCUS_NEAR_M = 0.4
TURN_BACK_RAD = 0.15
REFERENCE_JUMP_RAD = math.radians(60.0)
HEADING_ERROR_HIGH = math.radians(30.0)
SWING_LARGE_RAD = 0.1
CAP_TOLERANCE_RAD = 0.005
INCREMENT_MIN_RAD = 0.02


def _within(times: np.ndarray, span) -> np.ndarray:
    if span is None:
        return np.ones(len(times), dtype=bool)
    return (times >= span[0] - 1e-9) & (times <= span[1] + 1e-9)


def en_route_span(footsteps) -> tuple[float, float]:
    """``(first lift-off, landing of the final stance)`` in s; footsteps as dicts or objects.

    The first two footsteps are the initial stance.
    """
    steps = [_step(step) for step in footsteps]
    first_liftoff = min(step["t_end"] for step in steps[:2])
    final_landing = max(step["t_start"] for step in steps[-2:])
    return float(first_liftoff), float(max(final_landing, first_liftoff))


def _step(step) -> dict:
    if isinstance(step, dict):
        return step
    return {"side": step.side, "yaw": step.pose.yaw, "t_start": step.t_start, "t_end": step.t_end}


# ---------------------------------------------------------------------- trunk


def true_runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """Maximal runs of True in a boolean array, as ``(first, last)`` index pairs (inclusive)."""
    padded = np.concatenate([[False], np.asarray(mask, dtype=bool), [False]])
    edges = np.flatnonzero(np.diff(padded.astype(np.int8)))
    return [(int(begin), int(end) - 1) for begin, end in zip(edges[::2], edges[1::2], strict=True)]


def stride_rotations(com: np.ndarray, trunk_yaw: np.ndarray, span=None, *, window: float = STRIDE_S,
                     min_turn: float = ROTATION_MIN_RAD, radius: float = ROTATION_RADIUS_M
                     ) -> tuple[int, float]:
    """Stride-window in-place rotations: ``(episodes, total yaw in rad)``.

    Args:
        com: Rows ``[t, x, y]`` (s, m, m), uniformly sampled.
        trunk_yaw: Rows ``[t, yaw]`` at the same times.
        span: ``(t0, t1)``: only windows inside it; None: all.
        window: Window length, s (one stride cancels the sway).
        min_turn: Smallest ``|Δθ|`` over a window, rad.
        radius: Largest CoM displacement per radian turned, m.
    """
    times = com[:, 0]
    if len(times) < 2:
        return 0, 0.0
    period = float(np.median(np.diff(times)))
    lag = max(1, round(window / period))
    yaw = np.unwrap(trunk_yaw[:, 1])
    if len(times) <= lag:
        return 0, 0.0
    turn = np.abs(yaw[lag:] - yaw[:-lag])
    moved = np.hypot(com[lag:, 1] - com[:-lag, 1], com[lag:, 2] - com[:-lag, 2])
    inside = _within(times[:-lag], span) & _within(times[lag:], span)
    rotating = inside & (turn >= min_turn) & (moved <= radius * turn)
    travel = np.abs(np.diff(yaw))
    runs = true_runs(rotating)
    # an episode spans its first window's start to its last window's end
    total = sum(float(np.sum(travel[begin:end + lag])) for begin, end in runs)
    episodes = len(runs)
    return episodes, total


def yaw_rates(trunk_yaw: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Forward-difference trunk yaw rates: ``(interval start times, rates in rad/s)``."""
    times = trunk_yaw[:, 0]
    yaw = np.unwrap(trunk_yaw[:, 1])
    return times[:-1], np.diff(yaw) / np.diff(times)


def yaw_rate_statistics(trunk_yaw: np.ndarray, rate_limit: float, span=None) -> dict:
    """p95 and p99 of |trunk yaw rate| (rad/s), time above :data:`YAW_RATE_HIGH` (s), fraction at the limit.

    Args:
        trunk_yaw: Rows ``[t, yaw]``.
        rate_limit: The trunk yaw rate limit of the pattern generator, rad/s.
        span: Intervals starting inside ``(t0, t1)`` only; None: all.
    """
    starts, rates = yaw_rates(trunk_yaw)
    keep = _within(starts, span) & _within(trunk_yaw[1:, 0], span)
    rates = np.abs(rates[keep])
    durations = np.diff(trunk_yaw[:, 0])[keep]
    if len(rates) == 0:
        return {"yaw_rate_p95_rad_s": 0.0, "yaw_rate_p99_rad_s": 0.0, "time_yaw_rate_high_s": 0.0,
                "fraction_at_yaw_rate_limit": 0.0}
    return {
        "yaw_rate_p95_rad_s": float(np.percentile(rates, 95)),
        "yaw_rate_p99_rad_s": float(np.percentile(rates, 99)),
        "time_yaw_rate_high_s": float(np.sum(durations[rates > YAW_RATE_HIGH])),
        "fraction_at_yaw_rate_limit": float(np.mean(rates >= rate_limit - RATE_LIMIT_TOLERANCE)),
    }


def yaw_travel_by_locus(trunk_yaw: np.ndarray, locus_distance: np.ndarray, span=None,
                        near: float = LOCUS_NEAR_M) -> tuple[float, float]:
    """Trunk yaw travel ``Σ |dθ|`` (rad) ``(near the locus, elsewhere)``.

    Args:
        trunk_yaw: Rows ``[t, yaw]``.
        locus_distance: Rows ``[t, d]`` at the same times (m); an interval is
            near when the CoM at its start is within ``near``.
        span: Intervals inside ``(t0, t1)`` only.
        near: Distance threshold, m.
    """
    starts, _ = yaw_rates(trunk_yaw)
    travel = np.abs(np.diff(np.unwrap(trunk_yaw[:, 1])))
    keep = _within(starts, span) & _within(trunk_yaw[1:, 0], span)
    is_near = np.asarray(locus_distance, dtype=float)[:-1, 1] <= near
    return float(np.sum(travel[keep & is_near])), float(np.sum(travel[keep & ~is_near]))


def turn_backs(trunk_yaw: np.ndarray, span=None, threshold: float = TURN_BACK_RAD) -> int:
    """Reversals of the trunk's turning direction by at least ``threshold`` rad (hysteresis).

    The trunk yaw (unwrapped) must retreat ``threshold`` from its last extremum
    for a reversal to count; the first direction taken is not a turn-back.
    """
    keep = _within(trunk_yaw[:, 0], span)
    yaw = np.unwrap(trunk_yaw[:, 1])[keep]
    if len(yaw) < 2:
        return 0
    direction = 0
    extremum = low = high = yaw[0]
    count = 0
    for value in yaw[1:]:
        if direction == 0:
            low, high = min(low, value), max(high, value)
            if high - value >= threshold:
                direction, extremum = -1, value
            elif value - low >= threshold:
                direction, extremum = 1, value
        elif direction > 0:
            if value > extremum:
                extremum = value
            elif extremum - value >= threshold:
                direction, extremum, count = -1, value, count + 1
        else:
            if value < extremum:
                extremum = value
            elif value - extremum >= threshold:
                direction, extremum, count = 1, value, count + 1
    return count


def reference_statistics(heading_reference: np.ndarray, trunk_yaw: np.ndarray, span=None) -> dict:
    """Heading-reference jumps and the heading error ``|θ_ref − θ_trunk|``.

    Args:
        heading_reference: Rows ``[t, θ_ref]`` (rad), one per MPC iteration
            (the target for the sample after ``t``).
        trunk_yaw: Rows ``[t, yaw]``; the trunk at ``t + T`` is compared with
            the target set at ``t``.
        span: Rows inside ``(t0, t1)`` only.

    Returns:
        ``reference_jumps`` (count of steps above :data:`REFERENCE_JUMP_RAD`),
        ``mean_heading_error_rad`` and ``time_heading_error_high_s``.
    """
    reference = np.asarray(heading_reference, dtype=float)
    if len(reference) < 2:
        return {"reference_jumps": 0, "mean_heading_error_rad": 0.0, "time_heading_error_high_s": 0.0}
    keep = _within(reference[:, 0], span)
    jumps = np.abs(wrap_angles(np.diff(reference[:, 1])))
    jump_keep = keep[:-1] & keep[1:]
    count = min(len(reference), len(trunk_yaw) - 1)
    error = np.abs(wrap_angles(reference[:count, 1] - trunk_yaw[1:count + 1, 1]))
    period = np.diff(trunk_yaw[:count + 1, 0])
    keep = keep[:count]
    return {
        "reference_jumps": int(np.sum(jumps[jump_keep] > REFERENCE_JUMP_RAD)),
        "mean_heading_error_rad": float(np.mean(error[keep])) if np.any(keep) else 0.0,
        "time_heading_error_high_s": float(np.sum(period[keep & (error > HEADING_ERROR_HIGH)])),
    }


# ---------------------------------------------------------------------- feet


def same_foot_pairs(footsteps):
    """Each placement with the previous placement of the same foot, ``(earlier, later)``, in placement order.

    The one definition of a swing: a foot swings from the lift-off of one of
    its placements to the touch-down of its next one (the other foot's
    placements in between do not count). Footsteps are dicts (``side``) or
    :class:`visiwalk.maps.types.Footstep`-like objects (``.side``), yielded as given.
    """
    last: dict[str, object] = {}
    for step in footsteps:
        side = step["side"] if isinstance(step, dict) else step.side
        earlier = last.get(side)
        if earlier is not None:
            yield earlier, step
        last[side] = step


def swing_increments(footsteps) -> dict[str, list[float]]:
    """Per side, the signed yaw change (rad) of each swing, in order (initial stance included)."""
    increments: dict[str, list[float]] = {"left": [], "right": []}
    for earlier, step in same_foot_pairs(_step(item) for item in footsteps):
        increments[step["side"]].append(float(wrap_angles(step["yaw"] - earlier["yaw"])))
    return increments


def feet_statistics(footsteps, swing_cap: float) -> dict:
    """Swings above :data:`SWING_LARGE_RAD` (count and fraction), fraction at the cap, increment reversals.

    Args:
        footsteps: Footsteps in placement order (dicts with ``side`` and
            ``yaw`` or :class:`visiwalk.maps.types.Footstep`-like objects).
        swing_cap: Largest |yaw change| of one swing allowed by the
            orientation stage, rad (:func:`swing_cap`).
    """
    increments = swing_increments(footsteps)
    swings = np.abs(np.array(increments["left"] + increments["right"], dtype=float))
    reversals = 0
    for values in increments.values():
        signs = [math.copysign(1.0, value) for value in values if abs(value) > INCREMENT_MIN_RAD]
        reversals += sum(a != b for a, b in zip(signs, signs[1:], strict=False))
    at_cap = float(np.mean(swings >= swing_cap - CAP_TOLERANCE_RAD)) if len(swings) else 0.0
    return {
        "swings_large": int(np.sum(swings > SWING_LARGE_RAD)),
        "fraction_swings_large": float(np.mean(swings > SWING_LARGE_RAD)) if len(swings) else 0.0,
        "fraction_swings_at_cap": at_cap,
        "increment_reversals": int(reversals),
    }


# ---------------------------------------------------------------------- all


def swing_cap(parameters) -> float:
    """Largest |yaw change| of one swing the orientation stage allows, rad.

    Each footstep's yaw relative to the other foot is bounded by the crossing
    limit one way and the opening limit the other way, so a foot turns at most
    ``feet_opening_max + feet_crossing_max`` between two of its placements.
    """
    return float(parameters.feet_opening_max) + float(parameters.feet_crossing_max)


def claim_metrics(com, trunk_yaw, footsteps, *, heading_reference, locus_distance, rate_limit: float,
                  swing_cap: float) -> dict:
    """Every metric of this module for one walk, en route (see the module docstring).

    Args:
        com: Rows ``[t, x, y]``.
        trunk_yaw: Rows ``[t, yaw]``.
        footsteps: Footsteps in order, the initial stance first.
        heading_reference: Rows ``[t, θ_ref]``, one per iteration.
        locus_distance: Rows ``[t, d]`` at the CoM times, or None (the yaw
            travel near / away from the locus is then None).
        rate_limit: Trunk yaw rate limit, rad/s.
        swing_cap: Largest swing yaw change allowed, rad.

    Returns:
        A JSON-ready dict (names carry their units).
    """
    com = np.asarray(com, dtype=float)
    trunk_yaw = np.asarray(trunk_yaw, dtype=float)
    span = en_route_span(footsteps)
    episodes, rotation_yaw = stride_rotations(com, trunk_yaw, span)
    if locus_distance is None:
        near = away = None
    else:
        near, away = yaw_travel_by_locus(trunk_yaw, np.asarray(locus_distance, dtype=float), span)
    metrics = {
        "stride_rotations": episodes,
        "stride_rotation_yaw_rad": rotation_yaw,
        **yaw_rate_statistics(trunk_yaw, rate_limit, span),
        "yaw_travel_near_locus_rad": near,
        "yaw_travel_away_rad": away,
        "turn_backs": turn_backs(trunk_yaw, span),
        **reference_statistics(np.asarray(heading_reference, dtype=float), trunk_yaw, span),
        **feet_statistics(footsteps, swing_cap),
    }
    return metrics
