"""A probabilistic roadmap (OMPL PRM) over the visibility-constrained free space.

The robot centre lives in the plane; landmark ``l`` defines a free space
``F_l`` (collision-free for the robot disk, in line of sight and in range of
``l``, outside its keep-out disk; see :mod:`visiwalk.maps.model`). The
roadmap's milestones are points of ``F = ∪_l F_l`` and its edges are segments
that lie entirely inside *one* ``F_l``:

    edge (a, b) valid  ⇔  ∃ l : [a, b] ⊂ F_l

checked **exactly** (one shapely ``covers`` test of the segment against the
polygon per landmark, no discretisation). For every edge the roadmap records
the set of landmarks it is valid for.

Edge checks are vectorised outside OMPL: PRM tries to connect each new
milestone to its k nearest earlier milestones whatever the answers are, so
OMPL is asked to accept every motion in C++ (an all-valid state checker, no
Python callback per edge) and the candidate edges it returns are checked
afterwards in one shapely pass; invalid ones are dropped and the vertices
numbered as OMPL numbers them, which reproduces the graph of an exact
per-edge ``MotionValidator`` bit for bit (components are recomputed with
scipy, the same partition).

Reproducibility: OMPL's global seed is set first (``ou.RNG.setSeed``), but
OMPL lets a process seed itself only once, so the milestones themselves come
from a ``ValidStateSampler`` driven by a seeded numpy generator (uniform
samples of ``F``, rejection by a vectorised point-in-polygon test). The
milestone count is fixed by ``growRoadmapPtc`` with a termination condition on
``milestoneCount()``. PRM connects each new milestone to its k nearest
neighbours (exact k-NN, so the graph does not depend on OMPL's internal
randomness). The graph is copied out of ``PlannerData`` into numpy arrays at
once, and all queries (attachment of off-roadmap points, Dijkstra) are done
on that fixed graph in numpy/scipy (:mod:`visiwalk.planner.roadmap_query`):
OMPL's own ``solve`` would add the query points as milestones and grow the
roadmap by a timing-dependent amount.

This is the only module of visiwalk that imports OMPL. See
``docs/ompl.md`` for the binding's pitfalls this code avoids (exceptions in
callbacks abort the process; no Python termination condition in ``solve``;
``PlannerData`` must be decoupled before the planner goes away).

Signals: a ``KeyboardInterrupt`` raised inside one of the Python callbacks
OMPL calls would cross C++ frames and abort the process, so the roadmap
growth runs inside :func:`visiwalk.signals.deferred_signals`: SIGINT and
SIGTERM are recorded, the termination condition then stops the growth at
once, and the signal is re-raised (to the previous handler) when OMPL has
returned.
"""

from __future__ import annotations

import functools
import logging
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import shapely
from scipy import sparse
from scipy.sparse import csgraph

from visiwalk.signals import deferred_signals

logger = logging.getLogger(__name__)

#: Default number of nearest neighbours PRM tries to connect a milestone to.
DEFAULT_NEIGHBORS = 10

#: Largest number of uniform draws per requested milestone before giving up
#: (a free space covering less than 1/200 of the bounds is degenerate).
MAX_DRAWS_PER_MILESTONE = 200

#: Points drawn beyond the milestone count, for samples OMPL draws but drops.
SPARE_SAMPLES = 16


@dataclass(frozen=True, eq=False)
class Roadmap:
    """A fixed roadmap graph, copied out of OMPL.

    Attributes:
        vertices: ``(n, 2)`` milestone positions, world frame, m.
        edges: ``(m, 2)`` vertex indices ``i < j`` of the undirected edges.
        edge_lengths: ``(m,)`` Euclidean edge lengths, m.
        edge_landmarks: ``(m, k)`` bool, ``[e, l]`` True iff edge e lies in ``F_l``.
        vertex_landmarks: ``(n, k)`` bool, ``[v, l]`` True iff vertex v lies in ``F_l``.
        components: ``(n,)`` connected-component label of each vertex
            (connectivity ignoring landmark switches).
        seed: Seed the roadmap was built with.
        build_time: Wall time of construction, s.
        checked_motions: Number of candidate edges checked (PRM's connection attempts).
        milestones: PRM's milestone count. OMPL 2.0.1's ``PlannerData`` omits
            milestones without any edge, so ``size`` may be smaller; an
            edge-less milestone cannot lie on any path.

    """

    vertices: np.ndarray
    edges: np.ndarray
    edge_lengths: np.ndarray
    edge_landmarks: np.ndarray
    vertex_landmarks: np.ndarray
    components: np.ndarray
    seed: int
    build_time: float
    checked_motions: int
    milestones: int

    @property
    def size(self) -> int:
        """Number of vertices of the extracted graph."""
        return int(len(self.vertices))

    @property
    def landmark_count(self) -> int:
        """Number of landmarks the edge masks refer to."""
        return int(self.vertex_landmarks.shape[1])


def sample_free_points(
    free_spaces: Sequence,
    bounds: tuple[float, float, float, float],
    count: int,
    rng: np.random.Generator,
    validity: Callable[[np.ndarray], np.ndarray] | None = None,
) -> np.ndarray:
    """Draw ``count`` uniform samples of ``∪_l F_l`` (and of ``validity``).

    Args:
        free_spaces: One (prepared) shapely geometry per landmark.
        bounds: ``(xmin, ymin, xmax, ymax)`` of the sampling box, m.
        count: Number of samples wanted.
        rng: Seeded generator.
        validity: Optional extra predicate on ``(n, 2)`` arrays.

    Returns:
        ``(c, 2)`` array with ``c <= count`` (fewer only if the free space is
        too small to hit within ``MAX_DRAWS_PER_MILESTONE * count`` draws).

    """
    xmin, ymin, xmax, ymax = bounds
    accepted: list[np.ndarray] = []
    have, drawn = 0, 0
    batch = max(256, 2 * count)
    while have < count and drawn < MAX_DRAWS_PER_MILESTONE * max(count, 1):
        points = np.column_stack(
            [rng.uniform(xmin, xmax, batch), rng.uniform(ymin, ymax, batch)]
        )
        drawn += batch
        inside = np.zeros(batch, dtype=bool)
        for free in free_spaces:
            inside |= shapely.contains_xy(free, points[:, 0], points[:, 1])
        if validity is not None:
            inside &= np.asarray(validity(points), dtype=bool)
        accepted.append(points[inside])
        have += int(inside.sum())
    if not accepted:
        return np.zeros((0, 2))
    return np.concatenate(accepted)[:count]


def build_roadmap(
    free_spaces: Sequence,
    bounds: tuple[float, float, float, float],
    milestones: int,
    *,
    seed: int = 0,
    neighbors: int = DEFAULT_NEIGHBORS,
    validity: Callable[[np.ndarray], np.ndarray] | None = None,
) -> Roadmap:
    """Grow an OMPL PRM with exactly ``milestones`` milestones.

    Args:
        free_spaces: One shapely geometry ``F_l`` per landmark (prepared or not).
        bounds: ``(xmin, ymin, xmax, ymax)``, m.
        milestones: Number of milestones (fewer only when the free space is
            empty or degenerate, see :func:`sample_free_points`).
        seed: Seed of the milestone sampler (and of OMPL's RNG, see the module
            docstring).
        neighbors: k of PRM's k-nearest connection strategy.
        validity: Optional extra predicate on ``(n, 2)`` point arrays.

    Returns:
        The roadmap, with per-edge landmark masks.

    """
    from ompl import base as ob
    from ompl import geometric as og
    from ompl import util as ou

    started = time.perf_counter()
    free_spaces = list(free_spaces)
    for free in free_spaces:
        shapely.prepare(free)
    rng = np.random.default_rng(seed)
    # A few spare points: OMPL may draw a sample it does not keep as a milestone.
    points = sample_free_points(free_spaces, bounds, milestones + SPARE_SAMPLES, rng, validity)
    target = min(milestones, len(points))
    landmark_count = len(free_spaces)
    if target == 0:
        return _empty_roadmap(landmark_count, seed, time.perf_counter() - started)

    ou.setLogLevel(ou.LOG_NONE)
    ou.RNG.setSeed(max(1, int(seed) % (2**31 - 1)))
    xmin, ymin, xmax, ymax = (float(value) for value in bounds)
    space = ob.RealVectorStateSpace(2)
    box = ob.RealVectorBounds(2)
    box.setLow(0, xmin)
    box.setHigh(0, xmax)
    box.setLow(1, ymin)
    box.setHigh(1, ymax)
    space.setBounds(box)
    information = ob.SpaceInformation(space)
    errors: list[BaseException] = []
    # Every motion OMPL asks about is accepted in C++ (all-valid checker, one step per
    # motion): PRM's candidate edges do not depend on the answers (each new milestone
    # tries its k nearest earlier ones, and the neighbour structure holds every
    # milestone), so they are checked afterwards in one vectorised shapely pass and
    # the invalid ones dropped, which gives the graph a per-edge check would have built.
    information.setStateValidityChecker(ob.AllValidStateValidityChecker(information))
    information.setStateValidityCheckingResolution(0.999)
    supplier = _SampleSupplier(points)
    samplers: list = []

    def allocate_sampler(space_information):
        sampler = _ListSampler(space_information, supplier, errors)
        samplers.append(sampler)
        return sampler

    information.setValidStateSamplerAllocator(allocate_sampler)
    information.setup()
    planner = og.PRM(information)
    planner.setMaxNearestNeighbors(int(neighbors))
    problem = ob.ProblemDefinition(information)
    problem.setOptimizationObjective(ob.PathLengthOptimizationObjective(information))
    planner.setProblemDefinition(problem)
    planner.setup()
    logger.debug("roadmap: growing %d milestones (%d landmarks)", target, landmark_count)
    with deferred_signals() as interrupted:
        condition = ob.PlannerTerminationCondition(
            lambda: interrupted() or planner.milestoneCount() >= target or supplier.exhausted
        )
        planner.growRoadmapPtc(condition)
        data = ob.PlannerData(information)
        planner.getPlannerData(data)
        data.decoupleFromPlanner()
    if errors:
        raise errors[0]
    milestone_count = planner.milestoneCount()
    candidate_count = data.numVertices()
    positions = np.empty((candidate_count, 2))
    pairs: list[tuple[int, int]] = []
    for index in range(candidate_count):
        state = data.getVertex(index).getState()
        positions[index, 0] = state[0]
        positions[index, 1] = state[1]
        pairs.extend((index, other) for other in data.getEdges(index) if other > index)
    candidates = np.array(pairs, dtype=np.int64).reshape(-1, 2)
    vertices, edges, vertex_landmarks, edge_landmarks = _valid_graph(
        points, positions, candidates, free_spaces)
    _, components = csgraph.connected_components(
        sparse.coo_matrix((np.ones(len(edges)), (edges[:, 0], edges[:, 1])),
                          shape=(len(vertices), len(vertices))), directed=False)
    edge_lengths = np.hypot(*(vertices[edges[:, 1]] - vertices[edges[:, 0]]).T)
    logger.info("roadmap: %d milestones, %d edges, %d motions checked, %.2f s (seed %d)",
                milestone_count, len(edges), len(candidates), time.perf_counter() - started, seed)
    return Roadmap(
        vertices=vertices,
        edges=edges,
        edge_lengths=edge_lengths,
        edge_landmarks=edge_landmarks,
        vertex_landmarks=vertex_landmarks,
        components=components.astype(np.int64),
        seed=int(seed),
        build_time=time.perf_counter() - started,
        checked_motions=int(len(candidates)),
        milestones=int(milestone_count),
    )


# ----------------------------------------------------------------- internals
def _valid_graph(points, positions, candidates, free_spaces):
    """The PRM graph a per-edge exact check would have built, from PRM's candidate edges.

    ``points`` are the milestones in insertion order, ``positions`` the
    vertices of OMPL's planner data and ``candidates`` its edges (``i < j``).
    Keeps the candidates that lie in some ``F_l`` (vectorised ``covers``) and
    numbers the vertices as OMPL's planner data does (first appearance over
    the kept edges in insertion order: milestone by milestone, each one's
    neighbours by increasing distance, older end first), so the result equals
    the one of the former per-edge Python validator.

    Returns:
        ``(vertices, edges, vertex_landmarks, edge_landmarks)``.
    """
    landmark_count = len(free_spaces)
    order = {(float(x), float(y)): index for index, (x, y) in enumerate(points)}
    milestone = np.array([order[(float(x), float(y))] for x, y in positions], dtype=np.int64)
    landmarks_at = np.column_stack(
        [shapely.contains_xy(free, positions[:, 0], positions[:, 1]) for free in free_spaces]
    ).reshape(len(positions), landmark_count)
    masks = _edge_landmark_masks(positions, candidates, landmarks_at, free_spaces)
    valid = masks.any(axis=1)
    kept, masks = candidates[valid], masks[valid]
    older = np.where(milestone[kept[:, 0]] < milestone[kept[:, 1]], kept[:, 0], kept[:, 1])
    newer = np.where(older == kept[:, 0], kept[:, 1], kept[:, 0])
    distance = np.hypot(*(positions[kept[:, 1]] - positions[kept[:, 0]]).T)
    sequence = np.lexsort((distance, milestone[newer]))
    appearance = np.column_stack([older[sequence], newer[sequence]]).ravel()
    _, first = np.unique(appearance, return_index=True)
    used = appearance[np.sort(first)]
    renumber = np.full(len(positions), -1, dtype=np.int64)
    renumber[used] = np.arange(len(used))
    edges = np.sort(renumber[kept], axis=1)
    edge_order = np.lexsort((edges[:, 1], edges[:, 0]))
    return (positions[used], edges[edge_order].reshape(-1, 2), landmarks_at[used],
            masks[edge_order].reshape(-1, landmark_count))


def _edge_landmark_masks(vertices, edges, vertex_landmarks, free_spaces) -> np.ndarray:
    masks = np.zeros((len(edges), len(free_spaces)), dtype=bool)
    if len(edges) == 0:
        return masks
    segments = shapely.linestrings(np.stack([vertices[edges[:, 0]], vertices[edges[:, 1]]], axis=1))
    for landmark, free in enumerate(free_spaces):
        candidates = np.flatnonzero(
            vertex_landmarks[edges[:, 0], landmark] & vertex_landmarks[edges[:, 1], landmark]
        )
        if len(candidates):
            masks[candidates, landmark] = shapely.covers(free, segments[candidates])
    return masks


def _empty_roadmap(landmark_count: int, seed: int, build_time: float) -> Roadmap:
    return Roadmap(
        vertices=np.zeros((0, 2)),
        edges=np.zeros((0, 2), dtype=np.int64),
        edge_lengths=np.zeros(0),
        edge_landmarks=np.zeros((0, landmark_count), dtype=bool),
        vertex_landmarks=np.zeros((0, landmark_count), dtype=bool),
        components=np.zeros(0, dtype=np.int64),
        seed=int(seed),
        build_time=build_time,
        checked_motions=0,
        milestones=0,
    )


class _SampleSupplier:
    """Hands out pre-drawn free points in order."""

    def __init__(self, points: np.ndarray) -> None:
        self.points = points
        self.next_index = 0

    @property
    def exhausted(self) -> bool:
        return self.next_index >= len(self.points)

    def take(self) -> tuple[float, float] | None:
        if self.exhausted:
            return None
        x, y = self.points[self.next_index]
        self.next_index += 1
        return float(x), float(y)


@functools.cache
def _make_list_sampler():
    from ompl import base as ob

    class ListSampler(ob.ValidStateSampler):
        """OMPL valid-state sampler returning the supplier's points in order."""

        def __init__(self, information, supplier: _SampleSupplier, errors: list) -> None:
            super().__init__(information)
            self.supplier = supplier
            self.errors = errors

        def sample(self, state) -> bool:
            try:
                point = self.supplier.take()
                if point is None:
                    return False
                state[0], state[1] = point
                return True
            except BaseException as error:  # an exception escaping aborts OMPL
                self.errors.append(error)
                return False

        def sampleNear(self, state, near, distance) -> bool:
            return self.sample(state)

    return ListSampler


def _ListSampler(information, supplier, errors):  # noqa: N802
    return _make_list_sampler()(information, supplier, errors)
