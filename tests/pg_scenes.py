"""Pattern-generator scenes shared by the pg test files."""

from __future__ import annotations

import numpy as np
import quadprog

from visiwalk.maps.io import load_map
from visiwalk.maps.types import Pose2D
from visiwalk.pg.generator import PatternGenerator
from visiwalk.pg.obstacles import ObstacleAvoidance
from visiwalk.pg.parameters import WalkingParameters
from visiwalk.pg.qp import INFINITY
from visiwalk.pg.reference import ConstantReference


def walked(parameters: WalkingParameters, start: Pose2D, steps: int, reference=None,
           **keywords) -> tuple[PatternGenerator, ConstantReference]:
    """A daqp generator from ``start`` after ``steps`` iterations with ``reference``.

    ``reference`` defaults to 0.1 m/s forward; ``keywords`` go to the generator.
    Returns the generator and the reference it walked with.
    """
    walker = PatternGenerator(parameters, start, "daqp", **keywords)
    reference = reference or ConstantReference(0.1, 0.0, 0.0, parameters)
    for _ in range(steps):
        walker.step(reference)
    return walker, reference


def region_walker(parameters: WalkingParameters) -> tuple[PatternGenerator, ConstantReference]:
    """A daqp generator on the paper's scene with its map's regions (borders), 20 iterations in.

    Returns the generator and the reference it walked with (0.1 m/s forward);
    no QP of those iterations was softened.
    """
    world = load_map("maps/examples/garcia2013.yaml")
    walker, reference = walked(parameters, Pose2D(0.5, 2.5, -1.7), 20,
                               obstacles=ObstacleAvoidance.for_map(world, parameters))
    assert not walker.log.record().position.softened  # a regular walk so far
    return walker, reference


def normal_draws(rng: np.random.Generator, count: int, sigma_xy: float, sigma_yaw: float) -> np.ndarray:
    """The oracle of pg/noise.py's draws: ``count`` rows of three scalar normal draws x, y, yaw.

    Drawn in that order from ``rng`` (a ``numpy.random.default_rng`` on the stream key of the
    component); returns an array of shape ``(count, 3)``.
    """
    return np.array([[rng.normal(0.0, sigma_xy), rng.normal(0.0, sigma_xy), rng.normal(0.0, sigma_yaw)]
                     for _ in range(count)]).reshape(count, 3)


def quadprog_minimiser(H: np.ndarray, g: np.ndarray, A: np.ndarray, lower: np.ndarray,
                       upper: np.ndarray) -> np.ndarray:
    """quadprog's minimiser of ``½uᵀHu + gᵀu`` s.t. ``lower ≤ A u ≤ upper`` (±INFINITY: no bound).

    Each finite bound becomes one ``C u ≥ b`` column of quadprog's form.

    Raises:
        ValueError: quadprog finds the constraints inconsistent.
    """
    columns, bounds = [], []
    for row, low, high in zip(A, lower, upper, strict=True):
        if high < INFINITY:
            columns.append(-row)
            bounds.append(-high)
        if low > -INFINITY:
            columns.append(row)
            bounds.append(low)
    C = np.array(columns).T if columns else np.zeros((len(g), 0))
    return quadprog.solve_qp(H, -g, C, np.array(bounds))[0]
