# A 16 m corridor, 3 m wide, with pillars and a door recess; landmarks at both ends.
schema_version: 1
name: corridor
description: long corridor with pillars, landmarks at both ends
bounds: [0.0, 0.0, 16.0, 3.0]
robot: {radius: 0.3}
sensor: {fov_half_angle_deg: 45}
landmarks:
  - {name: west_end, position: [0.2, 1.5], range_min: 0.5, range_max: 12.0}
  - {name: east_end, position: [15.8, 1.5], range_min: 0.5, range_max: 12.0}
obstacles:
  - {type: rectangle, name: pillar_1, rect: [4.0, 0.25, 0.25, 0.25]}
  - {type: rectangle, name: pillar_2, rect: [8.0, 2.75, 0.25, 0.25]}
  - {type: rectangle, name: pillar_3, rect: [12.0, 0.25, 0.25, 0.25]}
  - {type: circle, name: bin, center: [6.0, 2.6], radius: 0.2}
queries:
  - {name: end_to_end, start: [1.5, 1.5, 3.1], goal: [14.5, 1.5, 0.0]}
