"""Global planning with visibility constraints (Garcia et al. 2013, Sec. II).

The planner of Hayet et al. (reference [6] of the paper) for a disk-shaped
differential-drive robot (DDR) that must keep a landmark inside its field of
view ``|alpha| <= phi`` among obstacles. For landmark l, ``F_l`` is the set of
robot-centre positions that are collision-free for the disk, in line of sight
and in range of l, and outside its keep-out disk (:mod:`visiwalk.maps`).

Recursion, for a pair of poses (p, q):

1. For every landmark l that both p and q may use (see *Headings* in
   :mod:`visiwalk.planner.coviewability`), compute the optimal FOV-constrained
   path p -> q of :mod:`visiwalk.planner.synthesis` and **accept** the
   shortest one that lies entirely in ``F_l`` (:mod:`visiwalk.planner.path_check`):
   it becomes a sub-segment (p_s, q_s, l, path). Words ``"S(O)S"`` (through
   the landmark) are never accepted.
2. Otherwise take the shortest roadmap path between p and q
   (:mod:`visiwalk.planner.roadmap_search`), split it at its arc-length middle m
   (with a heading at m that keeps the landmark of m's roadmap leg in view)
   and recurse on (p, m) and (m, q).

The roadmap path is computed once, for (start, goal); the sub-problems
recurse on its two halves (each half is the shortest roadmap path between its
ends, so re-querying would return it again). The roadmap is
landmark-layered: every leg of the path carries a landmark l with the leg
inside ``F_l``, and the landmark may change only at a roadmap vertex where the
switch policy allows it. A path piece whose legs carry several landmarks
is split at the landmark change closest to its middle instead of at the
middle, so that both sides of the switch can be accepted
(:mod:`visiwalk.planner.path_split`). The accepted pieces are chained with
their sub-goal yaws (:meth:`visiwalk.planner.coviewability.LandmarkViews.chain`)
and sampled with the in-place rotations (:mod:`visiwalk.planner.plan_path`)
into a :class:`visiwalk.planner.plan_result.GlobalPlan`.

Start and goal yaws are the user's: by default (``strict_headings=False``)
every landmark whose free space contains the start (goal) may be used, and
the initial and final in-place rotations keep the landmark in view only if
the given yaws do (:attr:`PlanStats.start_heading_sees_landmark` tells);
with ``strict_headings=True`` the first and last landmark must be in view at
the given yaws, or the start/goal is reported invalid
(:mod:`visiwalk.planner.endpoints`).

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

This module holds the recursion and :func:`plan`; it re-exports the public
names of the modules above that callers use (``GlobalPlan``, ``path_is_valid``,
``heading_offset``, ``build_map_roadmap``, the roadmap size constants), so
``visiwalk.planner.global_planner`` stays the one import for users.
"""

from __future__ import annotations

import logging
import time

import numpy as np

from visiwalk.errors import NoPathError
from visiwalk.maps.io import as_map
from visiwalk.maps.types import FOV, Pose2D
from visiwalk.planner import roadmap as roadmaps
from visiwalk.planner.coviewability import SWITCH_POLICIES, LandmarkViews
from visiwalk.planner.endpoints import allowed_at_endpoint
from visiwalk.planner.footprints import (
    STEP_YAW_MAX,
    footprint_reach,
    footstep_poses,
    footsteps_along,
)
from visiwalk.planner.limits import DEFAULT_ROADMAP_SIZE, ROADMAP_SIZE_MAX
from visiwalk.planner.optimal_path import OptimalPath, optimal_path
from visiwalk.planner.path_check import PathChecker, path_is_valid
from visiwalk.planner.path_split import split_piece
from visiwalk.planner.plan_path import heading_offset, sample_plan
from visiwalk.planner.plan_result import GlobalPlan, PlanStats
from visiwalk.planner.roadmap_query import LabelledPath
from visiwalk.planner.roadmap_search import build_map_roadmap, shortest_roadmap_path

__all__ = [
    "DEFAULT_ROADMAP_SIZE",
    "MAX_DEPTH",
    "MAX_SUBPROBLEMS",
    "MIN_SPLIT_LENGTH",
    "ROADMAP_SIZE_MAX",
    "GlobalPlan",
    "PlanStats",
    "build_map_roadmap",
    "heading_offset",
    "path_is_valid",
    "plan",
]

logger = logging.getLogger(__name__)

#: Deepest recursion level before giving up (pieces shrink by 2 per level).
MAX_DEPTH = 30

#: Largest number of sub-problems before giving up.
MAX_SUBPROBLEMS = 5000

#: Pieces shorter than this (m) are not split further.
MIN_SPLIT_LENGTH = 1e-6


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
    if landmark_switch not in SWITCH_POLICIES:
        raise ValueError(f"landmark_switch must be 'rotate' or 'fov', got {landmark_switch!r}")
    solver = _Recursion(world, seed, roadmap_size, neighbors, landmark_switch)
    views = solver.views
    start_allowed = allowed_at_endpoint(world, views, start, "start", strict_headings)
    goal_allowed = allowed_at_endpoint(world, views, goal, "goal", strict_headings)
    pieces = solver.solve_root(start, start_allowed, goal, goal_allowed)
    subsegments, blind_switches = views.chain(start, goal, pieces)
    path, path_segment = sample_plan(start, subsegments)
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
        start_heading_sees_landmark=views.sees(first_landmark, start),
        goal_heading_sees_landmark=views.sees(last_landmark, goal),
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


# ----------------------------------------------------------------- internals
class _Recursion:
    """State of one planning query: map geometry, lazy roadmap, counters."""

    def __init__(self, world, seed: int, roadmap_size: int, neighbors: int, switch: str) -> None:
        self.world = world
        self.switch = switch
        self.seed = int(seed)
        self.roadmap_size = int(roadmap_size)
        self.neighbors = int(neighbors)
        self.checker = PathChecker(world)
        self.views = LandmarkViews(world, self.checker.free_spaces, switch)
        self.phi = world.sensor.fov_half_angle
        self.fov = FOV.symmetric(self.phi)
        self.positions = self.views.positions
        self.roadmap: roadmaps.Roadmap | None = None
        self.roadmap_path: LabelledPath | None = None
        self.max_depth = 0
        self.subproblems = 0
        self.optimal_paths = 0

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
        self.roadmap, self.roadmap_path = shortest_roadmap_path(
            self.world, self.views, start, start_allowed, goal, goal_allowed,
            size=self.roadmap_size, seed=self.seed, neighbors=self.neighbors,
        )
        return self.split_and_solve(start, start_allowed, goal, goal_allowed, self.roadmap_path, 1)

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
        views = self.views
        point, labels_here, tangent, left, right = split_piece(piece)
        viewed = labels_here
        if len(labels_here) == 2 and not views.coviewable(point, *labels_here):
            viewed = labels_here[1:]  # "rotate" policy: a blind switch, look ahead
        heading = views.split_heading(point, tangent, viewed)
        middle = Pose2D(point[0], point[1], heading)
        seen = [index for index in views.free_landmarks(point) if views.sees(index, middle)]
        if self.switch == "fov":
            middle_allowed = views.coviewable_subset(point, labels_here, seen)
        else:
            middle_allowed = seen + [label for label in labels_here if label not in seen]
        first = self.solve(p, p_allowed, middle, middle_allowed, left, depth)
        second = self.solve(middle, middle_allowed, q, q_allowed, right, depth)
        return first + second


def _as_pose(value) -> Pose2D:
    if isinstance(value, Pose2D):
        return value
    return Pose2D.from_sequence(value)
