"""Obstacle avoidance in the position QP: footsteps and CoM kept in convex free regions.

At every MPC iteration the two previewed footsteps ``F_j`` and the ``N``
predicted CoM positions ``c_i`` are constrained to convex regions of the
free space (:mod:`visiwalk.maps.regions`), ``K`` half-plane rows each::

    a_r · F_j <= b_r − max(0, a_r · d_j)      r = 0 .. K_f − 1, j = 0, 1   (block "foot_region")
    a_r · c_i <= b_r                          r = 0 .. K_c − 1, i = 1 .. N (block "com_region")

The foot region is grown from the current support foot against the
obstacles inflated by the sole's half-diagonal (every sole rectangle lies in
the disk of that radius around its centre, whatever its yaw); the CoM region
from the current CoM against the obstacles inflated by the robot radius.
``d_j`` is the offset of the closing foot when step ``j`` is the last free
one before the stop (the closing foot lands at ``F_j + d_j``, beside it):
subtracting ``max(0, a · d_j)`` keeps both ``F_j`` and ``F_j + d_j`` in the
region. Unused slots get the padding row ``0 · F <= 1``. ``(a, b)`` are QP
parameters, so the compiled QP's structure does not change; the regions are
recomputed when the support foot changes and whenever the CoM leaves its
region.

Localisation noise. The regions are computed where the robot *believes* it
is: seeds are the estimated support foot and CoM (true + ``o``, ``o`` the
estimate offset of the iteration), and the rows act on the estimated
positions ``F + o``: ``a · (F + o) <= b``, i.e. ``a · F <= b − a · o`` on the
generator's (true) variables. The true pose is covered only when the
obstacles are inflated by a margin ``m >= |a · o|`` too; with a Gaussian
``o`` of standard deviation ``σ`` per axis, ``a · o`` is ``N(0, σ²)`` for a
unit ``a``, so ``m = k σ`` covers one row with probability ``Φ(k)``
(``k = 2``: 97.7 %, ``k = 3``: 99.87 %) at each iteration. See
``docs/regions.md`` for the measured collision counts.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import casadi as ca
import numpy as np

from visiwalk.maps.regions import DEFAULT_REACH, PADDING_OFFSET, ConvexRegion, RegionBuilder
from visiwalk.pg.feet import rotation, side_sign
from visiwalk.pg.parameters import DEFAULT_MARGIN_SIGMAS  # noqa: F401 (its default k, kept under this name)
from visiwalk.pg.qp import INFINITY, ConstraintBlock

if TYPE_CHECKING:
    from visiwalk.pg.formulation import PositionTerms
    from visiwalk.pg.parameters import WalkingParameters

#: Half-plane rows of the footstep region ``K_f`` (4 box rows + 6 obstacle rows).
FOOT_ROWS = 10

#: Half-plane rows of the CoM region ``K_c`` (one region for every predicted sample).
COM_ROWS = 8


#: Extra inflation of the CoM region (m): the CoM is constrained at the
#: samples only; between two samples (0.1 s at 0.2 m/s) it leaves the chord by
#: far less than this.
COM_SAMPLE_MARGIN = 0.005


def region_blocks(horizon: int) -> list[tuple[str, int]]:
    """Parameter blocks of the region rows (appended to the position QP's layout)."""
    return [("foot_region_ax", 2 * FOOT_ROWS), ("foot_region_ay", 2 * FOOT_ROWS),
            ("foot_region_b", 2 * FOOT_ROWS), ("com_region_ax", COM_ROWS),
            ("com_region_ay", COM_ROWS), ("com_region_b", COM_ROWS)]


def region_rows(terms: PositionTerms, parameters: WalkingParameters) -> ConstraintBlock:
    """``2 K_f`` footstep rows then ``N K_c`` CoM rows (see the module docstring)."""
    block = terms.block
    rows = []
    for slot in range(2):
        part = slice(slot * FOOT_ROWS, (slot + 1) * FOOT_ROWS)
        rows.append(block["foot_region_ax"][part] * terms.foot_x[slot]
                    + block["foot_region_ay"][part] * terms.foot_y[slot])
    upper = [block["foot_region_b"]]
    for sample in range(parameters.horizon):
        rows.append(block["com_region_ax"] * terms.position_x[sample]
                    + block["com_region_ay"] * terms.position_y[sample])
        upper.append(block["com_region_b"])
    count = 2 * FOOT_ROWS + parameters.horizon * COM_ROWS
    return ConstraintBlock("regions", ca.vertcat(*rows), ca.DM.zeros(count) - INFINITY,
                           ca.vertcat(*upper))


@dataclass(frozen=True, eq=False)
class ObstacleAvoidance:
    """The obstacles a walk avoids and the margins it uses (a value; no per-walk state).

    Attributes:
        feet: Region builder for foot centres (obstacles inflated by the sole half-diagonal + margin).
        com: Region builder for the CoM (obstacles inflated by the robot radius + margin).
        margin: Localisation margin added to both inflations, m.
    """

    feet: RegionBuilder
    com: RegionBuilder
    margin: float = 0.0

    @classmethod
    def for_map(cls, world, parameters: WalkingParameters, *, margin: float = 0.0,
                radius: float | None = None, reach: float = DEFAULT_REACH) -> ObstacleAvoidance:
        """Avoid the obstacles and borders of a :class:`visiwalk.maps.Map`.

        Args:
            world: The map.
            parameters: Walking parameters (their sole size; the map's sole if larger).
            margin: Localisation margin, m (see the module docstring).
            radius: Robot radius for the CoM, m (default the map's ``robot.radius``).
            reach: Half-size of the box around each seed, m.
        """
        # the larger of the generator's and the map's soles (they agree once the
        # walk takes its robot from the map)
        half_diagonal = max(math.hypot(parameters.foot_length, parameters.foot_width),
                            math.hypot(world.robot.foot_length, world.robot.foot_width)) / 2.0
        radius = world.robot.radius if radius is None else float(radius)
        feet = RegionBuilder.for_map(world, half_diagonal, margin=margin, rows=FOOT_ROWS, reach=reach)
        com = RegionBuilder.for_map(world, radius, margin=margin + COM_SAMPLE_MARGIN, rows=COM_ROWS,
                                    reach=reach)
        return cls(feet, com, float(margin))

    def start(self) -> RegionTracker:
        """The per-walk state (current regions)."""
        return RegionTracker(self)


@dataclass
class RegionTracker:
    """Current regions of one walk and how they fill the position QP's parameters.

    Attributes:
        avoidance: The obstacles and margins.
        key: Step index of the first footstep slot the regions were computed for.
        foot_region: Foot region, world (estimated) frame.
        com_region: CoM region, world (estimated) frame.
        updates: Number of region computations so far.
    """

    avoidance: ObstacleAvoidance
    key: int | None = None
    foot_region: ConvexRegion | None = None
    com_region: ConvexRegion | None = None
    updates: int = 0

    def update(self, first_slot: int, support_xy, com_xy) -> None:
        """Recompute the regions on a new support foot or when the CoM left its region.

        Args:
            first_slot: Step index of the first footstep slot.
            support_xy: Estimated position of the support foot (m).
            com_xy: Estimated CoM position (m).
        """
        com_xy = np.asarray(com_xy, dtype=float)
        if (self.key == first_slot and self.com_region is not None
                and bool(self.com_region.contains(com_xy))):
            return
        self.key = first_slot
        self.foot_region = self.avoidance.feet.region(support_xy)
        self.com_region = self.avoidance.com.region(com_xy)
        self.updates += 1

    def fill(self, views: dict[str, np.ndarray], offset, used, closing_offsets) -> None:
        """Write the region rows for the generator's (true-frame) variables.

        Args:
            views: The position QP's parameter views.
            offset: Estimate offset ``o`` (estimated − true), m (first two used).
            used: (2,) whether each footstep slot is free.
            closing_offsets: Per slot, the closing foot's offset ``d_j`` (m) or None.
        """
        shift = np.asarray(offset, dtype=float)[:2]
        foot = self.foot_region
        com = self.com_region
        ax, ay, b = views["foot_region_ax"], views["foot_region_ay"], views["foot_region_b"]
        foot_b = foot.offsets - foot.normals @ shift
        for slot in range(2):
            part = slice(slot * FOOT_ROWS, (slot + 1) * FOOT_ROWS)
            if not used[slot]:
                ax[part], ay[part], b[part] = 0.0, 0.0, PADDING_OFFSET
                continue
            ax[part] = foot.normals[:, 0]
            ay[part] = foot.normals[:, 1]
            b[part] = foot_b
            if closing_offsets[slot] is not None:
                b[part] -= np.maximum(0.0, foot.normals @ closing_offsets[slot])
        views["com_region_ax"][:] = com.normals[:, 0]
        views["com_region_ay"][:] = com.normals[:, 1]
        views["com_region_b"][:] = com.offsets - com.normals @ shift


def fill_padding(views: dict[str, np.ndarray]) -> None:
    """Every region row ``0 · p <= 1`` (no obstacle)."""
    for name in ("foot_region", "com_region"):
        views[f"{name}_ax"][:] = 0.0
        views[f"{name}_ay"][:] = 0.0
        views[f"{name}_b"][:] = PADDING_OFFSET


def closing_offset(parameters: WalkingParameters, slot_yaw: float, closing_side: str) -> np.ndarray:
    """Offset ``d`` (m) of the closing foot from the last free footstep.

    The closing foot lands at ``F + d`` (:func:`visiwalk.pg.feet.closing_foot`).
    """
    return rotation(slot_yaw) @ np.array([0.0, side_sign(closing_side) * parameters.foot_separation])
