"""Which landmarks a pose sees, headings that see two at once, and landmark switches.

Part of the global planner (:mod:`visiwalk.planner.global_planner`). A pose
``(x, y, theta)`` *sees* landmark l when ``|bearing| <= phi``; two landmarks
are *coviewable* at a point when their directions seen from it are at most
``2 phi`` apart (less a relative margin :data:`HEADING_MARGIN`), i.e. when one
heading keeps both inside the FOV.

Headings. The synthesis leaves the start and goal headings free (turning in
place costs nothing). During the recursion a split point m gets a heading
that keeps its leg's landmark in view (at a landmark change, both landmarks
when one heading can see both), as close as possible to the direction of
travel (:meth:`LandmarkViews.split_heading`); the halves meeting at m may use
every landmark l such that m is in ``F_l`` and that heading sees l (plus the
landmarks of the legs at m). Once the chain is known, each sub-goal
q_s = p_{s+1} gets its final yaw (:meth:`LandmarkViews.chain`): the arrival
heading of sub-segment s when it also sees the landmark of s + 1, else the
heading nearest to it that sees both. The in-place rotations at a sub-goal
(arrival heading -> q_s.yaw -> departure heading) then stay inside the FOV of
the landmarks involved.

Landmark switches (``landmark_switch``). With ``"fov"``, the roadmap path may
change landmark only at a vertex where one heading sees both landmarks
(:meth:`LandmarkViews.switches`), so some landmark is in view at every
instant: the roadmap search never chains two switches at one vertex
(a -> c -> b would pass from a to b where only c was checked against each),
and the landmarks a split point allows are pairwise coviewable there
(:meth:`LandmarkViews.coviewable_subset`), so two sub-segments meeting at a
sub-goal always share a heading that sees both
(:attr:`visiwalk.planner.plan_result.PlanStats.blind_switches` is 0). With
``"rotate"`` (default), it may change at any vertex in both free spaces;
where no heading sees both, the robot turns in place from one landmark to the
other and sight is lost during that turn. Such sub-goals are counted in
``blind_switches``. (Two landmarks at opposite ends of a corridor can only be
chained this way.)
"""

from __future__ import annotations

import math

import numpy as np
import shapely

from visiwalk.maps.types import Pose2D, bearing, wrap_angle, wrap_angles
from visiwalk.planner import roadmap as roadmaps
from visiwalk.planner.path_check import BEARING_TOLERANCE
from visiwalk.planner.plan_result import SubSegment

#: Split headings keep the landmark this far (relative) inside the FOV border.
HEADING_MARGIN = 1e-6

#: The landmark switch policies of :func:`visiwalk.planner.global_planner.plan`.
SWITCH_POLICIES = ("rotate", "fov")


class LandmarkViews:
    """Bearings, coviewability and switch points of one map's landmarks.

    Args:
        world: The map.
        free_spaces: ``F_l`` of every landmark, in landmark order.
        switch: The landmark switch policy, ``"rotate"`` or ``"fov"``.
    """

    def __init__(self, world, free_spaces, switch: str) -> None:
        self.free_spaces = free_spaces
        self.switch = switch
        self.phi = world.sensor.fov_half_angle
        #: Largest angle (rad) between two landmarks one heading still sees together.
        self.coview_gap = 2.0 * self.phi * (1.0 - HEADING_MARGIN)
        self.positions = np.array([landmark.position for landmark in world.landmarks], dtype=float)
        self.names = [landmark.name for landmark in world.landmarks]

    def bearing(self, landmark: int, pose: Pose2D) -> float:
        """Bearing of the landmark from ``pose``, rad (counter-clockwise positive)."""
        return float(bearing(pose.xy, pose.yaw, self.positions[landmark]))

    def sees(self, landmark: int, pose: Pose2D) -> bool:
        """Whether the landmark is inside the FOV at ``pose``."""
        return abs(self.bearing(landmark, pose)) <= self.phi + BEARING_TOLERANCE

    def free_landmarks(self, xy) -> list[int]:
        """The landmarks whose free space contains the point ``xy``."""
        x, y = float(xy[0]), float(xy[1])
        return [
            index
            for index, free in enumerate(self.free_spaces)
            if bool(shapely.contains_xy(free, x, y))
        ]

    def split_heading(
        self, point: np.ndarray, tangent: float, landmarks: list[int], reversible: bool = True
    ) -> float:
        """A heading at ``point`` seeing ``landmarks`` (one or two), nearest ``tangent``.

        With ``reversible`` the reversed tangent is a candidate too (walking
        backward along the path).
        """
        directions = [self.direction(index, point) for index in landmarks]
        centre = directions[0]
        half_width = self.phi * (1.0 - HEADING_MARGIN)
        if len(directions) == 2:
            gap = wrap_angle(directions[1] - directions[0])
            centre = wrap_angle(directions[0] + gap / 2.0)
            half_width = max(0.0, half_width - abs(gap) / 2.0)
        best = None
        for candidate in (tangent, tangent + math.pi) if reversible else (tangent,):
            offset = wrap_angle(candidate - centre)
            clipped = max(-half_width, min(half_width, offset))
            cost = abs(offset - clipped)
            if best is None or cost < best[0]:
                best = (cost, wrap_angle(centre + clipped))
        return best[1]

    def direction(self, landmark: int, xy) -> float:
        """World-frame direction from ``xy`` to the landmark, rad."""
        lx, ly = self.positions[landmark]
        return math.atan2(ly - xy[1], lx - xy[0])

    def coviewable(self, xy, first: int, second: int) -> bool:
        """Whether one heading at ``xy`` sees both landmarks."""
        gap = wrap_angle(self.direction(first, xy) - self.direction(second, xy))
        return abs(gap) <= self.coview_gap

    def coviewable_subset(self, xy, required: list[int], candidates: list[int]) -> list[int]:
        """``required`` plus the candidates coviewable at ``xy`` with every one kept.

        Any two landmarks of the result are at most 2 phi apart seen from
        ``xy`` (the test of :meth:`coviewable`), so the two halves meeting at
        a split point never hand the robot from one landmark to another that
        no heading sees together with it. ``required`` (the labels of the
        roadmap path at the point) is coviewable by construction of the
        ``"fov"`` switches.
        """
        kept = list(required)
        for index in candidates:
            if index not in kept and all(self.coviewable(xy, index, other) for other in kept):
                kept.append(index)
        return kept

    def chain(self, start: Pose2D, goal: Pose2D, pieces) -> tuple[list[SubSegment], int]:
        """Sub-segments with their poses: yaws at sub-goals from the arrival headings.

        At a sub-goal between landmarks a and b the yaw is the arrival
        heading if it sees b too, else the heading closest to it that sees
        both; if none does (a blind switch), the arrival heading.

        Args:
            start: The plan's start pose.
            goal: The plan's goal pose.
            pieces: ``(landmark index, optimal path)`` of every sub-segment, in order.

        Returns:
            The sub-segments and the number of blind switches.
        """
        subsegments: list[SubSegment] = []
        blind = 0
        begin = start
        for index, (landmark, path) in enumerate(pieces):
            if index == len(pieces) - 1:
                end = goal
            else:
                arrival = wrap_angle(path.goal_heading)
                following = pieces[index + 1][0]
                yaw = arrival
                probe = Pose2D(path.goal[0], path.goal[1], arrival)
                if following != landmark and not self.sees(following, probe):
                    if self.coviewable(path.goal, landmark, following):
                        yaw = self.split_heading(
                            np.asarray(path.goal), arrival, [landmark, following], reversible=False
                        )
                    else:
                        blind += 1
                end = Pose2D(path.goal[0], path.goal[1], yaw)
            subsegments.append(SubSegment(begin, end, self.names[landmark], path))
            begin = end
        return subsegments, blind

    def switches(self, built: roadmaps.Roadmap) -> np.ndarray:
        """Rows (vertex, a, b) where the switch policy lets the path change from landmark a to b.

        ``"fov"``: one heading sees both landmarks there; ``"rotate"``: the
        vertex is in both free spaces.
        """
        rows = []
        vertices = built.vertices
        count = len(self.names)
        directions = np.arctan2(
            self.positions[None, :, 1] - vertices[:, None, 1],
            self.positions[None, :, 0] - vertices[:, None, 0],
        )
        limit = self.coview_gap if self.switch == "fov" else math.inf
        for first in range(count):
            for second in range(first + 1, count):
                gap = np.abs(wrap_angles(directions[:, first] - directions[:, second]))
                usable = (
                    built.vertex_landmarks[:, first]
                    & built.vertex_landmarks[:, second]
                    & (gap <= limit)
                )
                here = np.flatnonzero(usable)
                rows.append(np.column_stack([here, np.full_like(here, first), np.full_like(here, second)]))
        return np.concatenate(rows, dtype=np.int64) if rows else np.empty((0, 3), dtype=np.int64)
