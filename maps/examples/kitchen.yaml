# A kitchen whose furniture comes from a mesh (kitchen.obj: an L-shaped counter
# 0.9 m tall and a ring-shaped table 0.75 m tall), sliced at 0.5 m.
schema_version: 1
name: kitchen
description: obstacles sliced from a mesh file
bounds: [0.0, 0.0, 8.0, 6.0]
robot: {radius: 0.3}
sensor: {fov_half_angle_deg: 45}
landmarks:
  - {name: fridge_tag, position: [0.3, 5.5], range_min: 0.5, range_max: 10.0}
obstacles:
  - {type: mesh, name: furniture, file: kitchen.obj, height: 0.5}
  - {type: rectangle, name: island, rect: [3.5, 4.5, 0.5, 0.3]}
queries:
  - {name: to_window, start: [1.5, 4.0, 2.25], goal: [7.0, 1.0, 2.55]}
