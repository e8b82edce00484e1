"""A walk as a ROS 2 bag (MCAP storage, standard messages only), written with ``rosbags``.

No ROS installation is needed: ``rosbags`` serialises the messages (CDR) from
its bundled ROS 2 Humble definitions. Every message is stamped (header and
bag log time) with the walk's own time ``t`` (s) as ROS time ``t`` s after
the epoch, in the ``map`` frame; angles become quaternions about z.

=========================  =================================  ====================================
topic                      type                               messages
=========================  =================================  ====================================
/visiwalk/com              geometry_msgs/PoseStamped          one per CoM sample (yaw: trunk yaw)
/visiwalk/com_path         nav_msgs/Path                      one, at the first sample: the CoM
/visiwalk/cop              geometry_msgs/PointStamped         one per CoP sample
/visiwalk/footsteps        geometry_msgs/PoseArray            one, at the first sample: every step
/visiwalk/soles            visualization_msgs/MarkerArray     one per footstep, when it lands
/visiwalk/fov              visualization_msgs/MarkerArray     one per CoM sample: FOV cone, and
                                                              the active landmark (green in view)
/visiwalk/plan/path        nav_msgs/Path                      one: the planned DDR path (walk)
/visiwalk/plan/subgoals    nav_msgs/Path                      one, start, sub-goals, goal (walk)
/visiwalk/map/markers      visualization_msgs/MarkerArray     one, with the map: obstacles,
                                                              landmarks and their names
/map                       nav_msgs/OccupancyGrid             one per occupancy grid of the map
=========================  =================================  ====================================

Soles are red (left) and blue (right) ``CUBE`` markers of the robot's sole
size, ``id`` = footstep index, never deleted. Topics with one message are
offered latched (:data:`LATCHED_QOS`).
"""

from __future__ import annotations

import math
import os
import shutil
import tempfile
from collections import Counter
from pathlib import Path

import numpy as np

from visiwalk.cli.walk_source import WalkData, foot_size, map_grids, planned_path
from visiwalk.errors import InputError

FRAME = "map"

#: Marker colours (r, g, b, a).
LEFT_COLOUR = (0.85, 0.15, 0.15, 0.8)
RIGHT_COLOUR = (0.15, 0.3, 0.85, 0.8)
IN_VIEW_COLOUR = (0.1, 0.75, 0.2, 1.0)
OUT_OF_VIEW_COLOUR = (0.9, 0.1, 0.1, 1.0)
OBSTACLE_COLOUR = (0.3, 0.3, 0.3, 1.0)

#: Length of the FOV cone's rays when the landmark has no finite range, m.
FOV_RAY = 3.0

#: Topic names (see the module docstring).
TOPICS = {
    "com": "/visiwalk/com", "com_path": "/visiwalk/com_path", "cop": "/visiwalk/cop",
    "footsteps": "/visiwalk/footsteps", "soles": "/visiwalk/soles", "fov": "/visiwalk/fov",
    "plan_path": "/visiwalk/plan/path", "subgoals": "/visiwalk/plan/subgoals",
    "map_markers": "/visiwalk/map/markers", "grid": "/map",
}


def _latched_qos():
    from rosbags.rosbag2.metadata import (
        Qos,
        QosDurability,
        QosHistory,
        QosLiveliness,
        QosReliability,
        QosTime,
    )

    never = QosTime(sec=0, nsec=0)
    return Qos(history=QosHistory.KEEP_LAST, depth=1, reliability=QosReliability.RELIABLE,
               durability=QosDurability.TRANSIENT_LOCAL, deadline=never, lifespan=never,
               liveliness=QosLiveliness.AUTOMATIC, liveliness_lease_duration=never,
               avoid_ros_namespace_conventions=False)


#: Topics published once (map, whole paths) are offered "latched" (transient local, reliable,
#: depth 1), as map_server offers /map, so RViz's default map subscription matches on replay.
LATCHED_TOPICS = ("/map", "/visiwalk/map/markers", "/visiwalk/com_path", "/visiwalk/footsteps",
                  "/visiwalk/plan/path", "/visiwalk/plan/subgoals")
LATCHED_QOS = _latched_qos()


def nanoseconds(t: float) -> int:
    """Walk time (s) as integer nanoseconds, rounded."""
    return int(round(float(t) * 1e9))


class _Messages:
    """Builders of the standard messages from a ``rosbags`` type store."""

    def __init__(self, typestore) -> None:
        self.store = typestore
        self.types = typestore.types

    def time(self, t: float):
        ns = nanoseconds(t)
        return self.types["builtin_interfaces/msg/Time"](sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)

    def header(self, t: float):
        return self.types["std_msgs/msg/Header"](stamp=self.time(t), frame_id=FRAME)

    def point(self, x: float, y: float, z: float = 0.0):
        return self.types["geometry_msgs/msg/Point"](x=float(x), y=float(y), z=float(z))

    def pose(self, x: float, y: float, yaw: float = 0.0, z: float = 0.0):
        quaternion = self.types["geometry_msgs/msg/Quaternion"](
            x=0.0, y=0.0, z=math.sin(0.5 * yaw), w=math.cos(0.5 * yaw))
        return self.types["geometry_msgs/msg/Pose"](position=self.point(x, y, z), orientation=quaternion)

    def pose_stamped(self, t: float, x: float, y: float, yaw: float):
        return self.types["geometry_msgs/msg/PoseStamped"](header=self.header(t), pose=self.pose(x, y, yaw))

    def path(self, t: float, rows):
        """``rows``: ``(t, x, y, yaw)``."""
        poses = [self.pose_stamped(*row) for row in rows]
        return self.types["nav_msgs/msg/Path"](header=self.header(t), poses=poses)

    def colour(self, rgba):
        return self.types["std_msgs/msg/ColorRGBA"](r=rgba[0], g=rgba[1], b=rgba[2], a=rgba[3])

    def marker(self, t: float, namespace: str, identifier: int, kind: str, *, pose=None, scale=(1, 1, 1),
               colour=(1, 1, 1, 1), points=(), text: str = ""):
        types = self.types
        marker_type = types["visualization_msgs/msg/Marker"]
        return marker_type(
            header=self.header(t), ns=namespace, id=int(identifier), type=getattr(marker_type, kind),
            action=marker_type.ADD, pose=pose if pose is not None else self.pose(0.0, 0.0),
            scale=types["geometry_msgs/msg/Vector3"](x=float(scale[0]), y=float(scale[1]), z=float(scale[2])),
            color=self.colour(colour), lifetime=types["builtin_interfaces/msg/Duration"](sec=0, nanosec=0),
            frame_locked=False, points=[self.point(*p) for p in points], colors=[], texture_resource="",
            texture=types["sensor_msgs/msg/CompressedImage"](header=self.header(t), format="",
                                                               data=np.zeros(0, dtype=np.uint8)),
            uv_coordinates=[], text=text, mesh_resource="",
            mesh_file=types["visualization_msgs/msg/MeshFile"](filename="", data=np.zeros(0, dtype=np.uint8)),
            mesh_use_embedded_materials=False,
        )

    def markers(self, markers):
        return self.types["visualization_msgs/msg/MarkerArray"](markers=list(markers))

    def occupancy_grid(self, t: float, grid):
        types = self.types
        info = types["nav_msgs/msg/MapMetaData"](
            map_load_time=self.time(t), resolution=float(grid.resolution), width=grid.width,
            height=grid.height, origin=self.pose(grid.origin.x, grid.origin.y, grid.origin.yaw))
        data = np.ascontiguousarray(grid.data, dtype=np.int8).ravel()
        return types["nav_msgs/msg/OccupancyGrid"](header=self.header(t), info=info, data=data)


def bag_messages(walk: WalkData, typestore) -> list[tuple[str, str, int, object]]:
    """Every message of the bag as ``(topic, msgtype, log time ns, message)``, in time order.

    Args:
        walk: The walk (see :func:`visiwalk.cli.walk_source.read_walk`).
        typestore: A ``rosbags`` type store with the ROS 2 standard messages.

    """
    build = _Messages(typestore)
    document, world = walk.document, walk.world
    t0 = float(walk.com[0, 0])
    foot = foot_size(document, world)
    messages: list[tuple[str, str, float, object]] = []

    def add(key: str, msgtype: str, t: float, message) -> None:
        messages.append((TOPICS[key], msgtype, t, message))

    rows = [(t, x, y, yaw) for (t, x, y), (_, yaw) in zip(walk.com, walk.trunk_yaw, strict=True)]
    for row in rows:
        add("com", "geometry_msgs/msg/PoseStamped", row[0], build.pose_stamped(*row))
    add("com_path", "nav_msgs/msg/Path", t0, build.path(t0, rows))
    point_type = typestore.types["geometry_msgs/msg/PointStamped"]
    for t, x, y in walk.cop:
        message = point_type(header=build.header(t), point=build.point(x, y))
        add("cop", "geometry_msgs/msg/PointStamped", t, message)
    steps = walk.footsteps
    add("footsteps", "geometry_msgs/msg/PoseArray", t0, typestore.types["geometry_msgs/msg/PoseArray"](
        header=build.header(t0), poses=[build.pose(s["x"], s["y"], s["yaw"]) for s in steps]))
    for step in steps:
        sole = build.marker(step["t_start"], "soles", step["index"], "CUBE",
                            pose=build.pose(step["x"], step["y"], step["yaw"], 0.005),
                            scale=(foot[0], foot[1], 0.01),
                            colour=LEFT_COLOUR if step["side"] == "left" else RIGHT_COLOUR)
        add("soles", "visualization_msgs/msg/MarkerArray", step["t_start"], build.markers([sole]))
    fov = world.sensor.fov_half_angle if world is not None else math.radians(45.0)
    for index, (t, x, y, yaw) in enumerate(rows):
        add("fov", "visualization_msgs/msg/MarkerArray", t,
            build.markers(_fov_markers(build, walk, index, t, x, y, yaw, fov)))
    planned = planned_path(walk)
    if planned is not None:
        add("plan_path", "nav_msgs/msg/Path", t0, build.path(t0, [(t0, x, y, yaw) for x, y, yaw in planned]))
    if document.get("start") and document.get("goal"):
        poses = [document["start"], *document.get("subgoals", []), document["goal"]]
        add("subgoals", "nav_msgs/msg/Path", t0,
            build.path(t0, [(t0, pose["x"], pose["y"], pose["yaw"]) for pose in poses]))
    if world is not None:
        add("map_markers", "visualization_msgs/msg/MarkerArray", t0,
            build.markers(_map_markers(build, world, t0)))
        for grid in map_grids(world):
            add("grid", "nav_msgs/msg/OccupancyGrid", t0, build.occupancy_grid(t0, grid))
    order = sorted(range(len(messages)), key=lambda i: (nanoseconds(messages[i][2]), i))
    return [(messages[i][0], messages[i][1], nanoseconds(messages[i][2]), messages[i][3]) for i in order]


def _fov_markers(build: _Messages, walk: WalkData, index: int, t, x, y, yaw, fov: float) -> list:
    landmark = walk.landmark[index]
    visible = bool(walk.in_view[index])
    colour = IN_VIEW_COLOUR if visible else OUT_OF_VIEW_COLOUR
    reach = FOV_RAY
    if np.isfinite(landmark[0]):
        reach = max(FOV_RAY, 1.1 * math.hypot(landmark[0] - x, landmark[1] - y))
    left = (x + reach * math.cos(yaw + fov), y + reach * math.sin(yaw + fov))
    right = (x + reach * math.cos(yaw - fov), y + reach * math.sin(yaw - fov))
    markers = [build.marker(t, "fov", 0, "LINE_STRIP", scale=(0.02, 0, 0), colour=colour,
                            points=[left, (x, y), right])]
    if np.isfinite(landmark[0]):
        markers.append(build.marker(t, "fov_landmark", 0, "SPHERE", pose=build.pose(*landmark, z=0.3),
                                    scale=(0.25, 0.25, 0.25), colour=colour))
    return markers


def _map_markers(build: _Messages, world, t: float) -> list:
    markers = []
    rings = []
    for obstacle in world.obstacles:
        for polygon in getattr(obstacle.polygon, "geoms", [obstacle.polygon]):
            rings.extend([polygon.exterior, *polygon.interiors])
    for identifier, ring in enumerate(rings):
        markers.append(build.marker(t, "obstacles", identifier, "LINE_STRIP", scale=(0.03, 0, 0),
                                    colour=OBSTACLE_COLOUR, points=list(ring.coords)))
    for identifier, landmark in enumerate(world.landmarks):
        markers.append(build.marker(t, "landmarks", identifier, "SPHERE", pose=build.pose(*landmark.position),
                                    scale=(0.2, 0.2, 0.2), colour=(1.0, 0.75, 0.0, 1.0)))
        markers.append(build.marker(t, "landmark_names", identifier, "TEXT_VIEW_FACING",
                                    pose=build.pose(*landmark.position, z=0.4), scale=(0, 0, 0.25),
                                    colour=(1, 1, 1, 1), text=landmark.name))
    return markers


def write_rosbag(walk: WalkData, output: str | os.PathLike) -> Counter:
    """Write the walk as a ROS 2 bag folder (MCAP storage), all or nothing.

    The bag is written in a temporary folder next to ``output`` and renamed
    onto it; an existing ``output`` is refused (ROS bags are folders).

    Args:
        walk: The walk.
        output: The bag folder to create.

    Returns:
        Messages per topic.

    Raises:
        InputError: ``output`` exists or its parent folder does not.

    """
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    output = Path(output)
    parent = output.parent if str(output.parent) else Path(".")
    if output.exists():
        raise InputError(f"{output}: already exists (a bag is a new folder; remove it first)")
    if not parent.is_dir():
        raise InputError(f"{output}: output folder {parent} does not exist")
    typestore = get_typestore(Stores.ROS2_HUMBLE)
    messages = bag_messages(walk, typestore)
    staging = Path(tempfile.mkdtemp(prefix=f".{output.name}.", dir=parent))
    bag = staging / output.name
    try:
        with Writer(bag, version=8, storage_plugin=StoragePlugin.MCAP) as writer:
            connections = {}
            counts = Counter(topic for topic, _, _, _ in messages)
            for topic, msgtype, _, _ in messages:
                if topic not in connections:
                    qos = [LATCHED_QOS] if topic in LATCHED_TOPICS else []
                    connections[topic] = writer.add_connection(topic, msgtype, typestore=typestore,
                                                               offered_qos_profiles=qos)
            for topic, msgtype, stamp, message in messages:
                writer.write(connections[topic], stamp, typestore.serialize_cdr(message, msgtype))
        os.replace(bag, output)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    return counts
