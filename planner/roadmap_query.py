"""Queries on a built roadmap: attaching off-roadmap points, the landmark-layered Dijkstra.

The roadmap itself (milestones, edges and the landmarks each edge is valid
for) comes from :func:`visiwalk.planner.roadmap.build_roadmap` (OMPL PRM);
everything here runs on that fixed graph in numpy, shapely and scipy, never
through OMPL's ``solve`` (which would add the query points as milestones and
grow the roadmap by a timing-dependent amount, see ``docs/ompl.md``):

* :func:`attach` links a point (the start or the goal) to the roadmap
  vertices it reaches by a straight segment inside one ``F_l``;
* :func:`shortest_labelled_path` is Dijkstra on the graph of (vertex,
  landmark) nodes, with landmark switches only where the caller allows them,
  and returns the polyline with the landmark of each leg.

The global planner's use of both is :mod:`visiwalk.planner.roadmap_search`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import shapely
from scipy import sparse
from scipy.sparse import csgraph
from scipy.spatial import cKDTree

from visiwalk.planner.roadmap import Roadmap

#: Cost (m) of switching landmark at a roadmap vertex: tiny, so that among
#: equally long paths the one with fewer switches wins, and never zero
#: (scipy's csgraph drops explicit zeros of sparse matrices).
SWITCH_COST = 1e-6


@dataclass(frozen=True)
class Attachment:
    """Links from an off-roadmap point to roadmap vertices.

    Attributes:
        vertices: ``(a,)`` vertex indices.
        landmarks: ``(a,)`` landmark index each link is valid for.
        lengths: ``(a,)`` link lengths, m.

    """

    vertices: np.ndarray
    landmarks: np.ndarray
    lengths: np.ndarray

    def __len__(self) -> int:
        return int(len(self.vertices))


@dataclass(frozen=True)
class LabelledPath:
    """A polyline of the roadmap with the landmark each leg is valid for.

    Attributes:
        points: ``(p + 1, 2)`` polyline vertices, world frame, m.
        labels: ``(p,)`` landmark index of each leg (leg i joins points i, i + 1).
        length: Total length, m.

    """

    points: np.ndarray
    labels: np.ndarray
    length: float


def attach(
    roadmap: Roadmap,
    point,
    free_spaces: Sequence,
    landmarks: Sequence[int],
    *,
    nearest: int = 15,
) -> Attachment:
    """Link an off-roadmap point to its nearest visible roadmap vertices.

    The ``nearest`` closest vertices are tried first; if none of them can be
    reached by a straight segment inside ``F_l`` for an allowed landmark
    ``l``, every vertex is tried (vectorised, exact ``covers`` tests).

    Args:
        roadmap: The roadmap.
        point: ``(x, y)``, m.
        free_spaces: ``F_l`` per landmark (the ones the roadmap was built on).
        landmarks: Landmark indices the links may use.
        nearest: Number of nearest vertices tried first.

    Returns:
        All valid links among the vertices tried (possibly none).

    """
    point = np.asarray(point, dtype=float)
    empty = Attachment(np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(0))
    if roadmap.size == 0 or not len(landmarks):
        return empty
    tree = cKDTree(roadmap.vertices)
    tried: np.ndarray | None = None
    for count in (min(nearest, roadmap.size), roadmap.size):
        _, candidates = tree.query(point, k=count)
        candidates = np.atleast_1d(candidates)
        if tried is not None:
            candidates = np.setdiff1d(candidates, tried)
        tried = candidates if tried is None else np.union1d(tried, candidates)
        links = _links(roadmap, point, candidates, free_spaces, landmarks)
        if len(links):
            return links
        if count == roadmap.size:
            break
    return empty


def shortest_labelled_path(
    roadmap: Roadmap,
    start,
    goal,
    start_links: Attachment,
    goal_links: Attachment,
    *,
    direct_landmarks: Sequence[int] = (),
    switches: np.ndarray | None = None,
) -> LabelledPath | None:
    """Dijkstra on the landmark-layered roadmap graph.

    Nodes are pairs (vertex v, landmark l) with v in ``F_l``, in two layers:
    ``N(v, l)`` (travelling with l at v) and ``S(v, l)`` (just switched to l
    at v). An edge (u, v) valid for l leads from ``N(u, l)`` and ``S(u, l)``
    to ``N(v, l)`` (and back) with its length; a switch (v, a, b) leads from
    ``N(v, a)`` to ``S(v, b)`` and from ``N(v, b)`` to ``S(v, a)`` with cost
    :data:`SWITCH_COST`. A switched node can only be left by an edge (or to
    the goal), so a path never chains two switches at one vertex: a -> c -> b
    at v would hand the robot from a to b where only c was checked against
    both (with the ``"fov"`` policy a and b may be more than 2 phi apart
    there). When the switches are transitive at every vertex (a -> c and
    c -> b allowed imply a -> b allowed, e.g. every pair, as with the
    ``"rotate"`` policy), a chain costs more than the direct switch and is
    never chosen: the graph then has the one layer N, undirected. The start
    and the goal are extra nodes joined through their attachments (and
    directly if ``direct_landmarks`` says the segment start-goal is valid
    for some l).

    Args:
        roadmap: The roadmap.
        start: ``(x, y)`` of the start, m.
        goal: ``(x, y)`` of the goal, m.
        start_links: Attachment of the start.
        goal_links: Attachment of the goal.
        direct_landmarks: Landmarks for which the segment start-goal is valid.
        switches: ``(s, 3)`` int rows (vertex, landmark a, landmark b) where
            the robot may switch landmark.

    Returns:
        The shortest labelled polyline from start to goal, or None when the
        goal node is unreachable.

    """
    start = np.asarray(start, dtype=float)
    goal = np.asarray(goal, dtype=float)
    vertex_count, landmark_count = roadmap.size, roadmap.landmark_count
    switches = np.zeros((0, 3), np.int64) if switches is None else np.asarray(switches, np.int64)
    layered = not _switches_transitive(switches)
    layer = landmark_count * vertex_count  # offset of the switched layer S
    start_node = 2 * layer if layered else layer
    goal_node = start_node + 1
    rows: list[np.ndarray] = []
    columns: list[np.ndarray] = []
    weights: list[np.ndarray] = []
    for landmark in range(landmark_count):
        mask = roadmap.edge_landmarks[:, landmark]
        offset = landmark * vertex_count
        first, second = roadmap.edges[mask, 0] + offset, roadmap.edges[mask, 1] + offset
        lengths = roadmap.edge_lengths[mask]
        if not layered:
            rows.append(first)
            columns.append(second)
            weights.append(lengths)
            continue
        for source, target in ((first, second), (second, first)):
            rows += [source, source + layer]
            columns += [target, target]
            weights += [lengths, lengths]
    if len(switches):
        a_nodes = switches[:, 1] * vertex_count + switches[:, 0]
        b_nodes = switches[:, 2] * vertex_count + switches[:, 0]
        if layered:
            rows += [a_nodes, b_nodes]
            columns += [b_nodes + layer, a_nodes + layer]
            weights += [np.full(len(switches), SWITCH_COST)] * 2
        else:
            rows.append(a_nodes)
            columns.append(b_nodes)
            weights.append(np.full(len(switches), SWITCH_COST))
    rows.append(np.full(len(start_links), start_node))
    columns.append(start_links.landmarks * vertex_count + start_links.vertices)
    weights.append(np.maximum(start_links.lengths, SWITCH_COST))
    goal_sources = goal_links.landmarks * vertex_count + goal_links.vertices
    goal_weights = np.maximum(goal_links.lengths, SWITCH_COST)
    for sources in (goal_sources, goal_sources + layer) if layered else (goal_sources,):
        rows.append(sources)
        columns.append(np.full(len(goal_links), goal_node))
        weights.append(goal_weights)
    direct_length = float(np.hypot(*(goal - start)))
    direct = list(direct_landmarks)
    if direct:
        rows.append(np.array([start_node]))
        columns.append(np.array([goal_node]))
        weights.append(np.array([max(direct_length, SWITCH_COST)]))
    node_count = goal_node + 1
    graph = sparse.coo_matrix(
        (np.concatenate(weights), (np.concatenate(rows), np.concatenate(columns))),
        shape=(node_count, node_count),
    ).tocsr()
    distances, predecessors = csgraph.dijkstra(
        graph, directed=layered, indices=start_node, return_predecessors=True
    )
    if not np.isfinite(distances[goal_node]):
        return None
    chain = [goal_node]
    while chain[-1] != start_node:
        chain.append(int(predecessors[chain[-1]]))
    chain.reverse()
    if len(chain) == 2:
        return LabelledPath(np.array([start, goal]), np.array([direct[0]]), direct_length)
    inner = np.array(chain[1:-1]) % layer
    inner_vertices, inner_landmarks = inner % vertex_count, inner // vertex_count
    points = [start]
    labels = [int(inner_landmarks[0])]
    for position in range(1, len(inner)):
        if inner_vertices[position] == inner_vertices[position - 1]:
            continue  # a landmark switch: same point, new label for the next leg
        points.append(roadmap.vertices[inner_vertices[position - 1]])
        labels.append(int(inner_landmarks[position]))
    points.append(roadmap.vertices[inner_vertices[-1]])
    labels.append(int(inner_landmarks[-1]))
    points.append(goal)
    points_array = np.array(points)
    length = float(np.hypot(*np.diff(points_array, axis=0).T).sum())
    return LabelledPath(points_array, np.array(labels, dtype=np.int64), length)


# ----------------------------------------------------------------- internals
def _switches_transitive(switches: np.ndarray) -> bool:
    """Whether at every vertex the switch pairs join all its switchable landmarks."""
    if not len(switches):
        return True
    pairs = np.unique(np.column_stack([switches[:, 0], np.sort(switches[:, 1:], axis=1)]), axis=0)
    _, pair_counts = np.unique(pairs[:, 0], return_counts=True)
    ends = np.unique(np.concatenate([pairs[:, [0, 1]], pairs[:, [0, 2]]]), axis=0)
    _, end_counts = np.unique(ends[:, 0], return_counts=True)
    return bool(np.all(pair_counts == end_counts * (end_counts - 1) // 2))


def _links(roadmap, point, candidates, free_spaces, landmarks) -> Attachment:
    found_vertices, found_landmarks, found_lengths = [], [], []
    if len(candidates) == 0:
        return Attachment(np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(0))
    targets = roadmap.vertices[candidates]
    lengths = np.hypot(*(targets - point).T)
    for landmark in landmarks:
        usable = roadmap.vertex_landmarks[candidates, landmark]
        if not usable.any():
            continue
        segments = shapely.linestrings(
            np.stack([np.broadcast_to(point, targets[usable].shape), targets[usable]], axis=1)
        )
        inside = shapely.covers(free_spaces[landmark], segments)
        chosen = candidates[usable][inside]
        found_vertices.append(chosen)
        found_landmarks.append(np.full(len(chosen), landmark, dtype=np.int64))
        found_lengths.append(lengths[usable][inside])
    if not found_vertices:
        return Attachment(np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(0))
    return Attachment(
        np.concatenate(found_vertices).astype(np.int64),
        np.concatenate(found_landmarks),
        np.concatenate(found_lengths),
    )
