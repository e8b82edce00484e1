"""The sampled DDR path of a plan: its sub-segments chained with in-place rotations.

Each sub-segment of a :class:`visiwalk.planner.plan_result.GlobalPlan` is an
optimal path whose primitives are sampled every :data:`PATH_STEP` metres
(rotations every :data:`PATH_ANGLE_STEP`); between them, at the start, at
every sub-goal and at the goal, the robot turns in place from its current
heading to the next one. Headings are kept continuous (no wrap to
``[-pi, pi)``) along the whole path.
"""

from __future__ import annotations

import math

import numpy as np

from visiwalk.maps.types import Pose2D, wrap_angle

#: Spacing of the sampled DDR path of a plan, m and rad.
PATH_STEP = 0.02
PATH_ANGLE_STEP = math.radians(5.0)


def sample_plan(start: Pose2D, subsegments) -> tuple[np.ndarray, np.ndarray]:
    """The DDR path of the plan with the in-place rotations at the poses.

    Args:
        start: The plan's start pose.
        subsegments: The chained :class:`visiwalk.planner.plan_result.SubSegment`.

    Returns:
        ``(n, 3)`` rows ``[x, y, theta]`` (theta continuous) and the ``(n,)``
        index of the sub-segment each row belongs to.
    """
    rows: list[np.ndarray] = []
    owners: list[np.ndarray] = []
    heading = start.yaw
    for index, segment in enumerate(subsegments):
        samples = segment.path.sample(PATH_STEP, PATH_ANGLE_STEP)
        samples[:, 2] += heading_offset(heading, samples[0, 2])
        turn = _rotation_rows(segment.start.xy, heading, samples[0, 2])
        piece = np.vstack([turn[:-1], samples])
        arrival = samples[-1, 2]
        target = arrival + wrap_angle(segment.goal.yaw - arrival)
        piece = np.vstack([piece, _rotation_rows(segment.goal.xy, arrival, target)[1:]])
        heading = target
        if rows:
            piece = piece[1:]
        rows.append(piece)
        owners.append(np.full(len(piece), index, dtype=np.int64))
    return np.vstack(rows), np.concatenate(owners)


def heading_offset(reference: float, heading: float) -> float:
    """Multiple of 2π to add to ``heading`` to bring it within π of ``reference``."""
    return 2.0 * math.pi * round((reference - heading) / (2.0 * math.pi))


def _rotation_rows(xy, heading_from: float, heading_to: float) -> np.ndarray:
    """Rows turning in place from one continuous heading to another (both ends)."""
    heading_to = heading_from + wrap_angle(heading_to - heading_from)
    count = max(1, math.ceil(abs(heading_to - heading_from) / PATH_ANGLE_STEP - 1e-12))
    headings = np.linspace(heading_from, heading_to, count + 1)
    return np.column_stack([np.full(count + 1, xy[0]), np.full(count + 1, xy[1]), headings])
