# The scene of Garcia et al., Humanoids 2013, Section V: one landmark at the
# origin, start (0.5, 2.5), goal (-3, 0), no obstacles (the paper's figures show
# none). The paper gives no FOV, bounds or robot values; we pick:
#   - FOV half-angle 45 deg (a 90 deg horizontal camera FOV, HRP-2 head camera class);
#   - robot disk radius 0.3 m (HRP-2 shoulder half-width), HRP-2 soles 0.2172 x 0.138 m;
#   - landmark range 0.5 .. 8 m; bounds wide enough for every region of Fig. 3.
schema_version: 1
name: garcia2013
description: Garcia et al. 2013, Section V experiments
bounds: [-5.0, -2.5, 3.0, 5.0]
robot:
  radius: 0.3
  foot_length: 0.2172
  foot_width: 0.138
  foot_separation: 0.2
sensor:
  fov_half_angle_deg: 45
landmarks:
  - {name: L, position: [0.0, 0.0], range_min: 0.5, range_max: 8.0}
obstacles: []
queries:
  - {name: paper, start: [0.5, 2.5, -1.7], goal: [-3.0, 0.0, 0.0]}
