"""The landmark-layered roadmap query of the global planner.

When the direct optimal path start -> goal is not valid, the global planner
(:mod:`visiwalk.planner.global_planner`) builds a roadmap over
``F = ∪_l F_l`` (:mod:`visiwalk.planner.roadmap`, OMPL PRM) and takes the
shortest path on it between the start and the goal
(:mod:`visiwalk.planner.roadmap_query`). The roadmap is
landmark-layered: every leg of the path carries a landmark l with the leg
inside ``F_l``, and the landmark may change only at a roadmap vertex allowed by
the switch policy (:meth:`visiwalk.planner.coviewability.LandmarkViews.switches`).
The path is computed once, for (start, goal); the recursion splits it
(:mod:`visiwalk.planner.path_split`) and never re-queries the roadmap.
"""

from __future__ import annotations

from visiwalk.errors import NoPathError
from visiwalk.maps.types import Pose2D
from visiwalk.planner import roadmap as roadmaps
from visiwalk.planner.coviewability import LandmarkViews
from visiwalk.planner.limits import DEFAULT_ROADMAP_SIZE
from visiwalk.planner.roadmap_query import LabelledPath, attach, shortest_labelled_path


def build_map_roadmap(world, size: int = DEFAULT_ROADMAP_SIZE, *, seed: int = 0,
                      neighbors: int = roadmaps.DEFAULT_NEIGHBORS) -> roadmaps.Roadmap:
    """The roadmap :func:`visiwalk.planner.global_planner.plan` builds for ``world`` (e.g. to draw it)."""
    free_spaces = [world.free_space(index) for index in range(len(world.landmarks))]
    return roadmaps.build_roadmap(free_spaces, world.bounds, size, seed=seed, neighbors=neighbors)


def shortest_roadmap_path(
    world,
    views: LandmarkViews,
    start: Pose2D,
    start_allowed: list[int],
    goal: Pose2D,
    goal_allowed: list[int],
    *,
    size: int,
    seed: int,
    neighbors: int,
) -> tuple[roadmaps.Roadmap, LabelledPath]:
    """Build the roadmap and find the shortest labelled path from start to goal on it.

    Args:
        world: The map.
        views: The landmarks' views of ``world`` (free spaces and switch policy).
        start: Start pose.
        start_allowed: Landmarks the first leg may carry.
        goal: Goal pose.
        goal_allowed: Landmarks the last leg may carry.
        size: Roadmap milestones.
        seed: Roadmap seed.
        neighbors: k of the k-nearest connection strategy.

    Returns:
        The roadmap and the path.

    Raises:
        NoPathError: ``"no roadmap connection"``: the start or the goal sees no
            roadmap vertex, or no path joins them.
    """
    built = roadmaps.build_roadmap(
        views.free_spaces,
        world.bounds,
        size,
        seed=seed,
        neighbors=neighbors,
    )
    start_links = _attached(built, start, "start", views.free_spaces, start_allowed)
    goal_links = _attached(built, goal, "goal", views.free_spaces, goal_allowed)
    direct = [
        index
        for index in sorted(set(start_allowed) & set(goal_allowed))
        if world.segment_free(index, start.xy, goal.xy)
    ]
    found = shortest_labelled_path(
        built,
        start.xy,
        goal.xy,
        start_links,
        goal_links,
        direct_landmarks=direct,
        switches=views.switches(built),
    )
    if found is None:
        raise NoPathError(
            "no roadmap connection",
            f"no path from start ({start.x:.3f}, {start.y:.3f}) to goal ({goal.x:.3f},"
            f" {goal.y:.3f}) on the {built.size}-milestone roadmap with landmark switches"
            f" '{views.switch}'",
        )
    return built, found


def _attached(built, pose, name: str, free_spaces, allowed):
    """``attach`` of ``pose`` (the ``name`` end of the query); NoPathError when nothing is reachable."""
    links = attach(built, pose.xy, free_spaces, allowed)
    if not len(links):
        raise NoPathError(
            "no roadmap connection",
            f"no roadmap vertex ({built.size} milestones) is reachable from the {name}"
            f" ({pose.x:.3f}, {pose.y:.3f}) by a free straight segment",
        )
    return links
