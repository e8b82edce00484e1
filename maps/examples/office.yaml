# Query yaws face a landmark, so the robot sees one from the first instant.
# An open-plan office, 12 x 8 m, with desks, columns, a cabinet, a planter
# (a polygon with a hole) and shelves; two landmarks on the walls.
schema_version: 1
name: office
description: open-plan office with 9 obstacles and 2 landmarks
bounds: [0.0, 0.0, 12.0, 8.0]
robot: {radius: 0.3}
sensor: {fov_half_angle_deg: 45}
landmarks:
  - {name: poster, position: [2.0, 6.5], range_min: 0.5, range_max: 9.0}
  - {name: door_sign, position: [10.0, 1.5], range_min: 0.5, range_max: 9.0}
obstacles:
  - {type: rectangle, name: desk_north, rect: [4.0, 6.0, 0.8, 0.4]}
  - {type: rectangle, name: desk_south, rect: [4.0, 2.0, 0.8, 0.4]}
  - {type: rectangle, name: desk_east, rect: [8.0, 5.5, 0.8, 0.4], yaw_deg: 30}
  - {type: circle, name: column_a, center: [6.0, 4.0], radius: 0.3}
  - {type: circle, name: column_b, center: [9.5, 3.5], radius: 0.25}
  - type: polygon
    name: cabinet
    points: [[0.5, 0.5], [2.0, 0.5], [2.0, 1.0], [1.0, 1.0], [1.0, 2.5], [0.5, 2.5]]
  - type: polygon
    name: planter
    points: [[6.8, 1.0], [8.2, 1.0], [8.2, 2.2], [6.8, 2.2]]
    holes: [[[7.2, 1.4], [7.8, 1.4], [7.8, 1.8], [7.2, 1.8]]]
  - {type: rectangle, name: shelf, rect: [11.5, 6.5, 0.3, 1.2]}
  - {type: rectangle, name: partition, rect: [6.0, 7.2, 0.1, 0.8]}
queries:
  - {name: across, start: [1.5, 4.0, 1.37], goal: [11.0, 4.0, -1.95]}
  - {name: diagonal, start: [3.0, 4.5, 0.0], goal: [10.5, 7.0, -1.66]}
