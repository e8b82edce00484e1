# Talos (PAL Robotics) from the optional example-robot-data package, loaded at run time.
# The URDF gives the kinematics, joint limits and the half-sitting posture (SRDF); the
# sole rectangle is the bounding box of the foot's collision mesh
# (meshes/v2/ankle_X_collision.stl: 0.2208 x 0.1344 m). CoM height, feet separation
# and the hip-yaw range are measured on the model in half-sitting.
name: talos
urdf: example-robot-data:talos_data/robots/talos_reduced.urdf
reference_posture: example-robot-data:talos_data/srdf/talos.srdf#half_sitting
frames:
  base: base_link
  left_sole: left_sole_link
  right_sole: right_sole_link
  camera: rgbd_rgb_optical_frame
hip_yaw_joints: [leg_left_1_joint, leg_right_1_joint]
walking:
  foot_length: 0.2208
  foot_width: 0.1344
