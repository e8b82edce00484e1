"""Global planning with visibility constraints (Garcia et al. 2013, Sec. II).

The planner of Hayet et al. (reference [6] of the paper) for a disk-shaped
differential-drive robot (DDR) that must keep a landmark inside its field of
view ``|alpha| <= phi`` among obstacles. For landmark l, ``F_l`` is the set of
robot-centre positions that are collision-free for the disk, in line of sight
and in range of l, and outside its keep-out disk (:mod:`visiwalk.maps`).

Recursion, for a pair of poses (p, q):

1. For every landmark l that both p and q may use (see *Headings*), compute
   the optimal FOV-constrained path p -> q of :mod:`visiwalk.planner.synthesis`
   and **accept** the shortest one that lies entirely in ``F_l``: it becomes a
   sub-segment (p_s, q_s, l, path). Words ``"S(O)S"`` (through the landmark)
   are never accepted.
2. Otherwise take the shortest roadmap path between p and q
   (:mod:`visiwalk.planner.roadmap`), split it at its arc-length middle m
   (with a heading at m that keeps the landmark of m's roadmap leg in view)
   and recurse on (p, m) and (m, q).

The roadmap path is computed once, for (start, goal); the sub-problems
recurse on its two halves (each half is the shortest roadmap path between its
ends, so re-querying would return it again). The roadmap is
landmark-layered: every leg of the path carries a landmark l with the leg
inside ``F_l``, and the landmark may change only at a roadmap vertex where one
heading sees both landmarks. A path piece whose legs carry several landmarks
is split at the landmark change closest to its middle instead of at the
middle, so that both sides of the switch can be accepted.

Headings. The synthesis leaves the start and goal headings free (turning in
place costs nothing). During the recursion a split point m gets a heading
that keeps its leg's landmark in view (at a landmark change, both landmarks
when one heading can see both), as close as possible to the direction of
travel; the halves meeting at m may use every landmark l such that m is in
``F_l`` and that heading sees l (plus the landmarks of the legs at m). Once
the chain is known, each sub-goal q_s = p_{s+1} gets its final yaw: the
arrival heading of sub-segment s when it also sees the landmark of s + 1,
else the heading nearest to it that sees both. The in-place rotations at a
sub-goal (arrival heading -> q_s.yaw -> departure heading) then stay inside
the FOV of the landmarks involved.

Landmark switches (``landmark_switch``). With ``"fov"``, the roadmap path may
change landmark only at a vertex where one heading sees both landmarks
(their directions are at most 2 phi apart), so some landmark is in view at
every instant: the roadmap search never chains two switches at one vertex
(a -> c -> b would pass from a to b where only c was checked against each),
and the landmarks a split point allows are pairwise coviewable there, so two
sub-segments meeting at a sub-goal always share a heading that sees both
(:attr:`PlanStats.blind_switches` is 0). With ``"rotate"`` (default), it may change at any vertex in
both free spaces; where no heading sees both, the robot turns in place from
one landmark to the other and sight is lost during that turn. Such
sub-goals are counted in :attr:`PlanStats.blind_switches`. (Two landmarks
at opposite ends of a corridor can only be chained this way.)

Start and goal yaws are the user's: by default (``strict_headings=False``)
every landmark whose free space contains the start (goal) may be used, and
the initial and final in-place rotations keep the landmark in view only if
the given yaws do (:attr:`PlanStats.start_heading_sees_landmark` tells);
with ``strict_headings=True`` the first and last landmark must be in view at
the given yaws, or the start/goal is reported invalid.

What is exact. Straight primitives (S) are checked exactly: the segment is
tested against the polygon ``F_l`` with one ``covers`` predicate. Spirals (T)
are checked along an inscribed polyline with vertices on the spiral every
``s`` metres of arc and verified exactly the same way; the arc leaves that
polyline by at most ``ε = κ_max s² / 8`` with ``κ_max = sin(phi) / rho_min``
the largest curvature on the arc, and the polyline must keep at least ε away
from the boundary of ``F_l`` (``s`` is chosen so that ε <= 1e-4 m). In-place
rotations are checked at their position. Every sample is also checked for
``|bearing| <= phi`` (on a line at constant heading the bearing is monotone,
so checking its two ends is exact; spirals hold ``|alpha| = phi`` by
construction, rotations are sampled every 5°). ``F_l`` itself is conservative (polygonised disks err on
the safe side, see :mod:`visiwalk.maps.model`).

Termination. Each split halves the arc length of the piece (or cuts at a
landmark change, of which a piece has finitely many), so after d levels every
piece is at most ``L / 2^d`` long and carries one landmark l. Its points are
in ``F_l`` and, generically, at positive distance c from the boundary of
``F_l`` (roadmap milestones are random interior points and every leg is a
segment inside ``F_l``). Far from the keep-out disk, the optimal path between
two points at distance ε is at most ``ε / sin(phi)`` long up to higher-order
terms, so it stays inside the disk of radius ``~ε / sin(phi)`` around them,
hence in ``F_l`` as soon as ``ε / sin(phi) < c``; the piece is then accepted.
Only non-generic pieces (a start or goal on the boundary of ``F_l``, a leg
grazing it) can defeat this, so the recursion is guarded by a depth limit
(:data:`MAX_DEPTH`), a shortest splittable piece (:data:`MIN_SPLIT_LENGTH`)
and a sub-problem count (:data:`MAX_SUBPROBLEMS`) and reports
:class:`NoPathError` ``"recursion limit"`` instead of looping.
Note that a straight roadmap leg is *not* a DDR path in general: a DDR
moving on a line keeps the landmark in view only where
``rho >= h / sin(phi)`` (h the distance from the landmark to the line); the
recursion never executes legs directly but replaces them by optimal paths,
which bend around that band, on pieces short enough to fit in ``F_l``.
"""

from __future__ import annotations

import logging
import math
import os
import time
from dataclasses import dataclass, field

import numpy as np
import shapely

from visiwalk.errors import InputError, NoPathError
from visiwalk.maps.io import as_map
from visiwalk.maps.model import Map
from visiwalk.maps.types import FOV, Footstep, Pose2D, bearing, wrap_angle, wrap_angles
from visiwalk.planner import roadmap as roadmaps
from visiwalk.planner.footprints import (
    STEP_YAW_MAX,
    footprint_reach,
    footstep_poses,
    footsteps_along,
)
from visiwalk.planner.optimal_path import OptimalPath, optimal_path

logger = logging.getLogger(__name__)

#: Default number of roadmap milestones.
DEFAULT_ROADMAP_SIZE = 2000
#: Largest roadmap the pipeline and the command line accept.
ROADMAP_SIZE_MAX = 200_000

#: Deepest recursion level before giving up (pieces shrink by 2 per level).
MAX_DEPTH = 30

#: Largest number of sub-problems before giving up.
MAX_SUBPROBLEMS = 5000

#: Pieces shorter than this (m) are not split further.
MIN_SPLIT_LENGTH = 1e-6

#: Largest distance between the spiral sample points that are checked, m.
CHECK_STEP = 0.05

#: Bound on the distance between a spiral and its checked polyline, m.
CHORD_TOLERANCE = 1e-4

#: Tolerance on ``|bearing| <= phi`` for samples, rad.
BEARING_TOLERANCE = 1e-9

#: Spacing of the sampled DDR path of a plan, m and rad.
PATH_STEP = 0.02
PATH_ANGLE_STEP = math.radians(5.0)

#: Split headings keep the landmark this far (relative) inside the FOV border.
HEADING_MARGIN = 1e-6


@dataclass(frozen=True)
class SubSegment:
    """One locally optimal piece of a plan.

    Attributes:
        start: p_s, world frame.
        goal: q_s, world frame (the next sub-segment's start).
        landmark: Name of the landmark kept in view.
        path: The optimal FOV-constrained path from p_s to q_s.
    """

    start: Pose2D
    goal: Pose2D
    landmark: str
    path: OptimalPath

    @property
    def length(self) -> float:
        """Path length, m."""
        return float(self.path.length)

    @property
    def word(self) -> str:
        """Primitive word of the path (``"S T*T S"``, ...)."""
        return self.path.word


@dataclass(frozen=True)
class PlanStats:
    """Where the planning time went and how hard the problem was.

    Attributes:
        planning_time: Wall time of :func:`plan`, s.
        roadmap_time: Wall time spent building the roadmap, s (0 if unused).
        roadmap_size: Vertices of the roadmap (0 if it was not needed).
        roadmap_edges: Edges of the roadmap.
        roadmap_path_length: Length of the roadmap path, m (0 if unused).
        recursion_depth: Deepest recursion level reached (0: direct path).
        subproblems: Number of (p, q) pairs examined.
        optimal_paths: Number of optimal paths synthesised and checked.
        seed: Roadmap seed.
        start_heading_sees_landmark: The start yaw keeps the first
            sub-segment's landmark in view.
        goal_heading_sees_landmark: The goal yaw keeps the last
            sub-segment's landmark in view.
        blind_switches: Sub-goals where the landmark changes and no heading
            sees both (the robot turns in place from one to the other).
    """

    planning_time: float
    roadmap_time: float
    roadmap_size: int
    roadmap_edges: int
    roadmap_path_length: float
    recursion_depth: int
    subproblems: int
    optimal_paths: int
    seed: int
    start_heading_sees_landmark: bool
    goal_heading_sees_landmark: bool
    blind_switches: int


@dataclass(frozen=True, eq=False)
class GlobalPlan:
    """A visibility-constrained plan from start to goal.

    Attributes:
        start: Start pose.
        goal: Goal pose.
        subsegments: The sub-segments (p_s, q_s, landmark, path), chained:
            ``subsegments[0].start == start``, ``subsegments[s].goal ==
            subsegments[s + 1].start``, ``subsegments[-1].goal == goal``.
        length: Total path length, m.
        path: ``(n, 3)`` sampled DDR path ``[x, y, theta]`` (world frame, theta
            the body heading, continuous), including the in-place rotations
            at the start, at the sub-goals and at the goal.
        path_segment: ``(n,)`` index of the sub-segment each row belongs to.
        footprints: Footsteps along the path (:mod:`visiwalk.planner.footprints`).
        stats: Timing and effort.
        roadmap: The roadmap used (None if the direct path was accepted).
        roadmap_path: The labelled roadmap polyline (None if unused).
        map: The map it was planned on (recorded in the JSON document).
        parameters: The planner options: ``seed``, ``roadmap_size``,
            ``switch`` and ``strict_headings``.
    """

    start: Pose2D
    goal: Pose2D
    subsegments: tuple[SubSegment, ...]
    length: float
    path: np.ndarray
    path_segment: np.ndarray
    footprints: tuple[Footstep, ...]
    stats: PlanStats
    roadmap: roadmaps.Roadmap | None = None
    roadmap_path: roadmaps.LabelledPath | None = None
    map: Map | None = field(default=None, repr=False)
    parameters: dict = field(default_factory=dict)

    @property
    def subgoals(self) -> tuple[Pose2D, ...]:
        """The poses q_s of every sub-segment but the last (the intermediate goals)."""
        return tuple(segment.goal for segment in self.subsegments[:-1])

    def to_json(self) -> dict:
        """The JSON document ``visiwalk plan`` writes (:func:`visiwalk.results.plan_document`)."""
        from visiwalk.results import plan_document

        return plan_document(self)

    def save(self, path: str | os.PathLike) -> None:
        """Write :meth:`to_json` to a ``.json`` file atomically (:mod:`visiwalk.output`)."""
        from visiwalk.output import json_bytes, write_file

        write_file(path, json_bytes(self.to_json()))

    def plot(self, path: str | os.PathLike, *, roadmap: bool = False) -> None:
        """Write the top-view figure of ``visiwalk plan --plot`` (``.png``, ``.svg`` or ``.pdf``).

        Args:
            path: The figure file; the format follows the suffix.
            roadmap: Draw the roadmap too (built with the plan's seed and size if
                the plan did not need one).
        """
        from visiwalk.cli.plan_plot import plan_figure
        from visiwalk.output import figure_bytes, write_file

        drawn = None
        if roadmap:
            drawn = self.roadmap or build_map_roadmap(self.map, self.parameters.get("roadmap_size",
                                                                                    DEFAULT_ROADMAP_SIZE),
                                                      seed=self.parameters.get("seed", 0))
        write_file(path, figure_bytes(plan_figure(self.map, self, roadmap=drawn), path))


def plan(
    world,
    start: Pose2D,
    goal: Pose2D,
    *,
    seed: int = 0,
    roadmap_size: int = DEFAULT_ROADMAP_SIZE,
    neighbors: int = roadmaps.DEFAULT_NEIGHBORS,
    strict_headings: bool = False,
    landmark_switch: str = "rotate",
    step_yaw_max: float = STEP_YAW_MAX,
) -> GlobalPlan:
    """Plan a visibility-constrained path and its footprints.

    Args:
        world: The :class:`visiwalk.maps.Map`, or the path of a map file.
        start: Start pose (world frame).
        goal: Goal pose (world frame).
        seed: Roadmap seed (same seed, same plan).
        roadmap_size: Milestones of the roadmap, built only if the direct
            optimal path start -> goal is not valid.
        neighbors: k of the roadmap's k-nearest connection strategy.
        strict_headings: Require the start and goal yaws to keep the first
            and last landmark in view (see the module docstring).
        landmark_switch: ``"rotate"`` (switch landmarks at any roadmap vertex
            in both free spaces, turning in place; sight may be lost during
            that turn, counted in :attr:`PlanStats.blind_switches`) or
            ``"fov"`` (switch only where one heading sees both landmarks: a
            landmark is in view at every instant).
        step_yaw_max: Largest heading change per footstep, rad.

    Returns:
        The plan.

    Raises:
        InputError: The robot disk does not fit at the start or the goal
            (outside the map bounds, on an obstacle, across the border).
        NoPathError: ``"start invalid"``, ``"goal invalid"`` (in no
            landmark's free space, or, with ``strict_headings``, no landmark
            in view), ``"no roadmap connection"``, ``"recursion limit"`` or
            ``"footstep collision"``, with the numbers in ``detail``.
    """
    started = time.perf_counter()
    world = as_map(world)
    start = _as_pose(start)
    goal = _as_pose(goal)
    if landmark_switch not in ("rotate", "fov"):
        raise ValueError(f"landmark_switch must be 'rotate' or 'fov', got {landmark_switch!r}")
    solver = _Recursion(world, seed, roadmap_size, neighbors, landmark_switch)
    start_allowed = solver.allowed_at_endpoint(start, "start", strict_headings)
    goal_allowed = solver.allowed_at_endpoint(goal, "goal", strict_headings)
    pieces = solver.solve_root(start, start_allowed, goal, goal_allowed)
    subsegments, blind_switches = solver.chain(start, goal, pieces)
    path, path_segment = _sample_plan(start, subsegments)
    footprints = footsteps_along(
        path,
        world.robot.foot_separation,
        world.robot.step_length_max,
        world.robot.step_period,
        step_yaw_max=step_yaw_max,
        start_yaw=start.yaw,
    )
    collisions = world.feet_collide(footstep_poses(footprints))
    if collisions.any():
        first = int(np.flatnonzero(collisions)[0])
        reach = footprint_reach(
            world.robot.foot_length, world.robot.foot_width, world.robot.foot_separation
        )
        raise NoPathError(
            "footstep collision",
            f"footstep {first} at {footprints[first].pose.xy} touches an obstacle or leaves the"
            f" map (soles reach {reach:.3f} m from the path, robot radius {world.robot.radius} m)",
        )
    first_landmark = world.landmark_index(subsegments[0].landmark)
    last_landmark = world.landmark_index(subsegments[-1].landmark)
    built = solver.roadmap
    stats = PlanStats(
        planning_time=time.perf_counter() - started,
        roadmap_time=built.build_time if built is not None else 0.0,
        roadmap_size=built.size if built is not None else 0,
        roadmap_edges=int(len(built.edges)) if built is not None else 0,
        roadmap_path_length=solver.roadmap_path.length if solver.roadmap_path else 0.0,
        recursion_depth=solver.max_depth,
        subproblems=solver.subproblems,
        optimal_paths=solver.optimal_paths,
        seed=int(seed),
        start_heading_sees_landmark=solver.sees(first_landmark, start),
        goal_heading_sees_landmark=solver.sees(last_landmark, goal),
        blind_switches=blind_switches,
    )
    logger.info(
        "plan: %d sub-segments (%s), %.3f m, %d footsteps, roadmap %d milestones in %.2f s, depth %d, "
        "%d optimal paths, %.2f s",
        len(subsegments), ", ".join(segment.word for segment in subsegments),
        sum(segment.length for segment in subsegments), len(footprints), stats.roadmap_size,
        stats.roadmap_time, stats.recursion_depth, stats.optimal_paths, stats.planning_time,
    )
    return GlobalPlan(
        start=start,
        goal=goal,
        subsegments=tuple(subsegments),
        length=float(sum(segment.length for segment in subsegments)),
        path=path,
        path_segment=path_segment,
        footprints=footprints,
        stats=stats,
        roadmap=built,
        roadmap_path=solver.roadmap_path,
        map=world,
        parameters={"seed": int(seed), "roadmap_size": int(roadmap_size), "switch": landmark_switch,
                    "strict_headings": bool(strict_headings)},
    )


def build_map_roadmap(world, size: int = DEFAULT_ROADMAP_SIZE, *, seed: int = 0,
                      neighbors: int = roadmaps.DEFAULT_NEIGHBORS) -> roadmaps.Roadmap:
    """The roadmap :func:`plan` builds for ``world`` (e.g. to draw it)."""
    free_spaces = [world.free_space(index) for index in range(len(world.landmarks))]
    return roadmaps.build_roadmap(free_spaces, world.bounds, size, seed=seed, neighbors=neighbors)


def path_is_valid(world, landmark: int, path: OptimalPath) -> bool:
    """Whether an optimal path lies in ``F_l`` and keeps the landmark in view.

    See the module docstring for what is exact.

    Args:
        world: The map.
        landmark: Landmark index l.
        path: A path from :func:`visiwalk.planner.optimal_path.optimal_path` for
            that landmark.

    Returns:
        True if every point of the path is in ``F_l`` and every sample keeps
        ``|bearing| <= phi``.
    """
    return _PathChecker(world).valid(landmark, path)


# ----------------------------------------------------------------- internals
class _PathChecker:
    """Validity of optimal paths against a map's free spaces (cached geometry)."""

    def __init__(self, world) -> None:
        self.world = world
        self.free_spaces = [world.free_space(index) for index in range(len(world.landmarks))]
        self.phi = world.sensor.fov_half_angle
        self._boundaries: dict[int, object] = {}

    def boundary(self, landmark: int):
        if landmark not in self._boundaries:
            boundary = self.free_spaces[landmark].boundary
            shapely.prepare(boundary)
            self._boundaries[landmark] = boundary
        return self._boundaries[landmark]

    def valid(self, landmark: int, path: OptimalPath) -> bool:
        if "(O)" in path.word:
            return False
        free = self.free_spaces[landmark]
        position = self.world.landmarks[landmark].position
        if not path.segments:
            return bool(free.covers(shapely.Point(path.goal)))
        rows = []
        spirals = []
        for segment in path.segments:
            kind = segment.kind
            if kind == "S":
                end = segment.end
                piece = np.array([[segment.start.x, segment.start.y, segment.start.yaw],
                                  [end.x, end.y, end.yaw]])
            elif kind == "T":
                radius_min = min(segment.start_radius, _distance(segment.end.xy, position))
                if radius_min <= 0.0:
                    return False
                curvature = math.sin(abs(segment.alpha)) / radius_min
                step = min(CHECK_STEP, math.sqrt(8.0 * CHORD_TOLERANCE / curvature))
                piece = segment.sample(step)
                spirals.append(piece[:, :2])
            else:
                piece = segment.sample(1.0, math.radians(5.0))
            rows.append(piece)
        samples = np.concatenate(rows)
        bearings = bearing(samples[:, :2], samples[:, 2], position)
        if np.any(np.abs(bearings) > self.phi + BEARING_TOLERANCE):
            return False
        polyline = _dedupe(samples[:, :2])
        if len(polyline) == 1:
            if not free.covers(shapely.Point(polyline[0])):
                return False
        elif not free.covers(shapely.linestrings(polyline)):
            return False
        for spiral in spirals:
            spiral = _dedupe(spiral)
            if len(spiral) > 1 and shapely.dwithin(
                self.boundary(landmark), shapely.linestrings(spiral), CHORD_TOLERANCE
            ):
                return False
        return True


class _Recursion:
    """State of one planning query: map geometry, lazy roadmap, counters."""

    def __init__(self, world, seed: int, roadmap_size: int, neighbors: int, switch: str) -> None:
        self.world = world
        self.switch = switch
        self.seed = int(seed)
        self.roadmap_size = int(roadmap_size)
        self.neighbors = int(neighbors)
        self.checker = _PathChecker(world)
        self.free_spaces = self.checker.free_spaces
        self.phi = world.sensor.fov_half_angle
        self.fov = FOV.symmetric(self.phi)
        #: Largest angle (rad) between two landmarks one heading still sees together.
        self.coview_gap = 2.0 * self.phi * (1.0 - HEADING_MARGIN)
        self.positions = np.array([landmark.position for landmark in world.landmarks], dtype=float)
        self.names = [landmark.name for landmark in world.landmarks]
        self.roadmap: roadmaps.Roadmap | None = None
        self.roadmap_path: roadmaps.LabelledPath | None = None
        self.max_depth = 0
        self.subproblems = 0
        self.optimal_paths = 0

    # ------------------------------------------------------------ headings
    def bearing(self, landmark: int, pose: Pose2D) -> float:
        return float(bearing(pose.xy, pose.yaw, self.positions[landmark]))

    def sees(self, landmark: int, pose: Pose2D) -> bool:
        return abs(self.bearing(landmark, pose)) <= self.phi + BEARING_TOLERANCE

    def free_landmarks(self, xy) -> list[int]:
        x, y = float(xy[0]), float(xy[1])
        return [
            index
            for index, free in enumerate(self.free_spaces)
            if bool(shapely.contains_xy(free, x, y))
        ]

    def allowed_at_endpoint(self, pose: Pose2D, role: str, strict: bool) -> list[int]:
        free = self.free_landmarks(pose.xy)
        if not free:
            problem = self._pose_problem(pose, role)
            if problem is not None:
                raise InputError(f"bad {role} pose: {problem}")
            raise NoPathError(f"{role} invalid", self._explain_not_free(pose))
        if not strict:
            return free
        seen = [index for index in free if self.sees(index, pose)]
        if not seen:
            bearings = ", ".join(
                f"{self.names[index]} at bearing {self.bearing(index, pose):+.3f} rad"
                for index in free
            )
            raise NoPathError(
                f"{role} invalid",
                f"{role} yaw {pose.yaw:.3f} rad keeps no landmark within the FOV"
                f" ±{self.phi:.3f} rad ({bearings})",
            )
        return seen

    def _pose_problem(self, pose: Pose2D, role: str) -> str | None:
        """Why the robot disk cannot stand at ``pose`` (outside the bounds, on an obstacle), or None."""
        world = self.world
        xmin, ymin, xmax, ymax = world.bounds
        if not (xmin <= pose.x <= xmax and ymin <= pose.y <= ymax):
            return f"{role} ({pose.x:.6g}, {pose.y:.6g}) is outside the map bounds {world.bounds}"
        clearance = float(world.clearance(pose.xy))
        if clearance < world.robot.radius:
            return (
                f"{role} ({pose.x:.3f}, {pose.y:.3f}) is {clearance:.3f} m from an obstacle,"
                f" closer than the robot radius {world.robot.radius} m"
            )
        edge = min(pose.x - xmin, xmax - pose.x, pose.y - ymin, ymax - pose.y)
        if edge < world.robot.radius:
            return (
                f"{role} ({pose.x:.3f}, {pose.y:.3f}) is {edge:.3f} m from the map border,"
                f" closer than the robot radius {world.robot.radius} m"
            )
        return None

    def _explain_not_free(self, pose: Pose2D) -> str:
        """Why a pose where the robot fits is in no landmark's free space."""
        world = self.world
        reasons = []
        for index, landmark in enumerate(world.landmarks):
            distance = _distance(pose.xy, landmark.position)
            if not world.sees(index, pose.xy):
                reasons.append(f"{landmark.name} hidden or out of range ({distance:.2f} m)")
            else:
                reasons.append(
                    f"{landmark.name} closer than its keep-out radius"
                    f" {world.keep_out_radius(index):.2f} m ({distance:.2f} m)"
                )
        return f"({pose.x:.3f}, {pose.y:.3f}) is in no landmark's free space: " + "; ".join(
            reasons
        )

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
        lx, ly = self.positions[landmark]
        return math.atan2(ly - xy[1], lx - xy[0])

    def coviewable(self, xy, first: int, second: int) -> bool:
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
        """Rows (vertex, a, b) where one heading sees both landmarks a and b."""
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

    # ----------------------------------------------------------- recursion
    def try_direct(self, p, p_allowed, q, q_allowed) -> tuple[int, OptimalPath] | None:
        best: tuple[float, int, OptimalPath] | None = None
        for landmark in sorted(set(p_allowed) & set(q_allowed)):
            path = optimal_path(p.xy, q.xy, self.fov, tuple(self.positions[landmark]))
            self.optimal_paths += 1
            if (best is None or path.length < best[0]) and self.checker.valid(landmark, path):
                best = (path.length, landmark, path)
        if best is None:
            return None
        return best[1], best[2]

    def solve_root(self, start: Pose2D, start_allowed, goal: Pose2D, goal_allowed):
        self.subproblems += 1
        direct = self.try_direct(start, start_allowed, goal, goal_allowed)
        if direct is not None:
            return [direct]
        piece = self.shortest_roadmap_path(start, start_allowed, goal, goal_allowed)
        return self.split_and_solve(start, start_allowed, goal, goal_allowed, piece, 1)

    def solve(self, p, p_allowed, q, q_allowed, piece, depth: int):
        self.subproblems += 1
        self.max_depth = max(self.max_depth, depth)
        if self.subproblems > MAX_SUBPROBLEMS:
            raise NoPathError(
                "recursion limit",
                f"more than {MAX_SUBPROBLEMS} sub-problems; last one from ({p.x:.4f}, {p.y:.4f})"
                f" to ({q.x:.4f}, {q.y:.4f})",
            )
        direct = self.try_direct(p, p_allowed, q, q_allowed)
        if direct is not None:
            return [direct]
        if depth >= MAX_DEPTH or piece.length < MIN_SPLIT_LENGTH:
            raise NoPathError(
                "recursion limit",
                f"no valid optimal path between ({p.x:.4f}, {p.y:.4f}) and ({q.x:.4f}, {q.y:.4f})"
                f" after {depth} splits (a piece grazing the free-space boundary?)",
            )
        return self.split_and_solve(p, p_allowed, q, q_allowed, piece, depth + 1)

    def split_and_solve(self, p, p_allowed, q, q_allowed, piece, depth: int):
        point, labels_here, tangent, left, right = _split(piece)
        viewed = labels_here
        if len(labels_here) == 2 and not self.coviewable(point, *labels_here):
            viewed = labels_here[1:]  # "rotate" policy: a blind switch, look ahead
        heading = self.split_heading(point, tangent, viewed)
        middle = Pose2D(point[0], point[1], heading)
        seen = [index for index in self.free_landmarks(point) if self.sees(index, middle)]
        if self.switch == "fov":
            middle_allowed = self.coviewable_subset(point, labels_here, seen)
        else:
            middle_allowed = seen + [label for label in labels_here if label not in seen]
        first = self.solve(p, p_allowed, middle, middle_allowed, left, depth)
        second = self.solve(middle, middle_allowed, q, q_allowed, right, depth)
        return first + second

    def shortest_roadmap_path(self, start, start_allowed, goal, goal_allowed):
        built = roadmaps.build_roadmap(
            self.free_spaces,
            self.world.bounds,
            self.roadmap_size,
            seed=self.seed,
            neighbors=self.neighbors,
        )
        self.roadmap = built
        start_links = roadmaps.attach(built, start.xy, self.free_spaces, start_allowed)
        if not len(start_links):
            raise NoPathError(
                "no roadmap connection",
                f"no roadmap vertex ({built.size} milestones) is reachable from the start"
                f" ({start.x:.3f}, {start.y:.3f}) by a free straight segment",
            )
        goal_links = roadmaps.attach(built, goal.xy, self.free_spaces, goal_allowed)
        if not len(goal_links):
            raise NoPathError(
                "no roadmap connection",
                f"no roadmap vertex ({built.size} milestones) is reachable from the goal"
                f" ({goal.x:.3f}, {goal.y:.3f}) by a free straight segment",
            )
        direct = [
            index
            for index in sorted(set(start_allowed) & set(goal_allowed))
            if self.world.segment_free(index, start.xy, goal.xy)
        ]
        found = roadmaps.shortest_labelled_path(
            built,
            start.xy,
            goal.xy,
            start_links,
            goal_links,
            direct_landmarks=direct,
            switches=self.switches(built),
        )
        if found is None:
            raise NoPathError(
                "no roadmap connection",
                f"no path from start ({start.x:.3f}, {start.y:.3f}) to goal ({goal.x:.3f},"
                f" {goal.y:.3f}) on the {built.size}-milestone roadmap with landmark switches"
                f" '{self.switch}'",
            )
        self.roadmap_path = found
        return found


def _split(piece: roadmaps.LabelledPath):
    """Split point, its landmarks, travel direction there, and the two halves."""
    points, labels = piece.points, piece.labels
    legs = np.hypot(*np.diff(points, axis=0).T)
    cumulative = np.concatenate([[0.0], np.cumsum(legs)])
    total = cumulative[-1]
    changes = np.flatnonzero(labels[1:] != labels[:-1]) + 1
    if len(changes):
        vertex = int(changes[np.argmin(np.abs(cumulative[changes] - total / 2.0))])
        point = points[vertex].copy()
        before, after = points[vertex] - points[vertex - 1], points[vertex + 1] - points[vertex]
        tangent = math.atan2(*(after if np.hypot(*after) > 0 else before)[::-1])
        left = _piece(points[: vertex + 1], labels[:vertex])
        right = _piece(points[vertex:], labels[vertex:])
        return point, [int(labels[vertex - 1]), int(labels[vertex])], tangent, left, right
    leg = int(min(np.searchsorted(cumulative, total / 2.0, "right") - 1, len(legs) - 1))
    fraction = (total / 2.0 - cumulative[leg]) / legs[leg] if legs[leg] > 0 else 0.0
    point = points[leg] + fraction * (points[leg + 1] - points[leg])
    direction = points[leg + 1] - points[leg]
    tangent = math.atan2(direction[1], direction[0])
    left = _piece(np.vstack([points[: leg + 1], point]), labels[: leg + 1])
    right = _piece(np.vstack([point, points[leg + 1 :]]), labels[leg:])
    return point, [int(labels[leg])], tangent, left, right


def _piece(points: np.ndarray, labels: np.ndarray) -> roadmaps.LabelledPath:
    length = float(np.hypot(*np.diff(points, axis=0).T).sum())
    return roadmaps.LabelledPath(points, labels, length)


def _sample_plan(start: Pose2D, subsegments: list[SubSegment]):
    """The DDR path of the plan with the in-place rotations at the poses."""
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


def _dedupe(points: np.ndarray) -> np.ndarray:
    keep = np.concatenate([[True], np.any(np.diff(points, axis=0) != 0.0, axis=1)])
    return points[keep]


def _distance(a, b) -> float:
    return math.hypot(a[0] - b[0], a[1] - b[1])


def _as_pose(value) -> Pose2D:
    if isinstance(value, Pose2D):
        return value
    return Pose2D.from_sequence(value)
