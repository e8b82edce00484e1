"""Pattern-generator scenes shared by the pg test files."""

from __future__ import annotations

from visiwalk.maps.io import load_map
from visiwalk.maps.types import Pose2D
from visiwalk.pg.generator import PatternGenerator
from visiwalk.pg.obstacles import ObstacleAvoidance
from visiwalk.pg.parameters import WalkingParameters
from visiwalk.pg.reference import ConstantReference


def region_walker(parameters: WalkingParameters) -> tuple[PatternGenerator, ConstantReference]:
    """A daqp generator on the paper's scene with its map's regions (borders), 20 iterations in.

    Returns the generator and the reference it walked with (0.1 m/s forward);
    no QP of those iterations was softened.
    """
    world = load_map("maps/examples/garcia2013.yaml")
    walker = PatternGenerator(parameters, Pose2D(0.5, 2.5, -1.7), "daqp",
                              obstacles=ObstacleAvoidance.for_map(world, parameters))
    reference = ConstantReference(0.1, 0.0, 0.0, parameters)
    for _ in range(20):
        walker.step(reference)
    assert not walker.log.record().position.softened  # a regular walk so far
    return walker, reference
