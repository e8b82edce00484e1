"""The result of the global planner: :class:`GlobalPlan` and its parts.

:func:`visiwalk.planner.global_planner.plan` returns a :class:`GlobalPlan`: the
chain of :class:`SubSegment` (each a locally optimal FOV-constrained path with
the landmark it keeps in view), the sampled DDR path with its in-place
rotations (:mod:`visiwalk.planner.plan_path`), the footprints and the
:class:`PlanStats`.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field

import numpy as np

from visiwalk.maps.model import Map
from visiwalk.maps.types import Footstep, Pose2D
from visiwalk.planner.optimal_path import OptimalPath
from visiwalk.planner.roadmap import Roadmap
from visiwalk.planner.roadmap_query import LabelledPath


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
        planning_time: Wall time of :func:`visiwalk.planner.global_planner.plan`, s.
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
    roadmap: Roadmap | None = None
    roadmap_path: LabelledPath | None = None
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
        from visiwalk.planner.roadmap_search import DEFAULT_ROADMAP_SIZE, build_map_roadmap

        drawn = None
        if roadmap:
            drawn = self.roadmap or build_map_roadmap(self.map, self.parameters.get("roadmap_size",
                                                                                    DEFAULT_ROADMAP_SIZE),
                                                      seed=self.parameters.get("seed", 0))
        write_file(path, figure_bytes(plan_figure(self.map, self, roadmap=drawn), path))
