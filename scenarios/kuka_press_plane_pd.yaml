# Joint PD + gravity compensation pressing the KUKA's tool against the same compliant
# table as kuka_press_plane_impedance.yaml: the Cartesian target (3 cm down, 2 cm into the
# table) is turned into a joint quintic by IK. The contact force now depends on the
# configuration through J K_q^-1 J^T. Compare gains with
#   --sweep controller.stiffness_scale=0.3,0.5,0.7,1.0
name: kuka_press_plane_pd
description: KUKA LWR, joint PD + gravity pressing a compliant plane
model: ../models/blender-kuka.yaml
gravity: [0, 0, -9.81]
duration: 3.0
dt: 0.001
body_damping: true
latency_steps: 1
initial:
  q: {link1-link2: 0.5, link3-link4: -1.2, link5-link6: 0.6}
  tool_pose:
    position: [0.0, 0.45, -0.75]
    orientation: [-1.5708, 0, 0]
tool:
  body: link7
  offset: [0, 0, 0.05]
controller:
  type: joint_pd
  kp: 200               # N·m/rad, all joints (x stiffness_scale)
  kd: {default: 4, link6-link7: 0.5}
  stiffness_scale: 1.0
trajectory:
  type: min_jerk
  to: [0, 0, -0.03]
  duration: 1.0
  start: 0.2
obstacles:
  - type: plane
    point: [0, 0, -0.76]
    normal: [0, 0, 1]
    stiffness: 5000
    damping: 50
plots: [position, efforts, force, joints]
