"""Maps: obstacles, landmarks with their shadows, free space and collision queries.

Entry point::

    from visiwalk.maps import load_map
    world = load_map("maps/examples/garcia2013.yaml")
    world.is_free("L", (0.5, 2.5))
"""

from visiwalk.maps.io import as_map, load_map, map_schema, save_map
from visiwalk.maps.model import (
    Landmark,
    LandmarkGeometry,
    Map,
    Obstacle,
    Query,
    RobotSpec,
    SensorSpec,
)
from visiwalk.maps.types import Pose2D, wrap_angle, wrap_angles

__all__ = [
    "Landmark",
    "LandmarkGeometry",
    "Map",
    "Obstacle",
    "Pose2D",
    "Query",
    "RobotSpec",
    "SensorSpec",
    "as_map",
    "load_map",
    "map_schema",
    "save_map",
    "wrap_angle",
    "wrap_angles",
]
