# Two rooms separated by a wall with a 0.4 m slot: the landmark sees through the
# slot into the east room, but the robot (0.6 m wide) cannot pass it, so the goal
# is visible and collision-free yet unreachable while keeping the landmark in view.
schema_version: 1
name: blocked
description: goal visible through a slot too narrow for the robot
bounds: [0.0, 0.0, 10.0, 6.0]
robot: {radius: 0.3}
sensor: {fov_half_angle_deg: 45}
landmarks:
  - {name: beacon, position: [2.0, 3.0], range_min: 0.5, range_max: 9.0}
obstacles:
  - {type: rectangle, name: wall_south, rect: [5.0, 1.4, 0.15, 1.4]}
  - {type: rectangle, name: wall_north, rect: [5.0, 4.6, 0.15, 1.4]}
queries:
  - {name: through_slot, start: [3.0, 3.0, 3.1], goal: [7.5, 3.0, 3.1], reachable: false}
