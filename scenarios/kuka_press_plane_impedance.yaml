# Cartesian impedance pressing the KUKA's tool against a compliant table (plane z = -0.76 m,
# 5000 N/m, 50 N·s/m), 1 cm below the start. The target moves 3 cm down (minimum jerk, 1 s),
# i.e. 2 cm into the table: at rest K (0.02 - d) = k_env d, so the contact force is
# F = 0.02 K k_env / (K + k_env) (9.09 N for K = 500 N/m). Compare stiffnesses with
#   --sweep controller.stiffness_scale=0.3,0.5,0.7,1.0
# and the joint PD of kuka_press_plane_pd.yaml.
name: kuka_press_plane_impedance
description: KUKA LWR, Cartesian impedance pressing a compliant plane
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
  type: cartesian_impedance
  mode: pose
  stiffness_reference: {translational: 1000, rotational: 50}
  stiffness_scale: 0.5
  damping_ratio: 1.0
  posture_stiffness: 5.0
  posture_damping: 1.0
trajectory:
  type: min_jerk
  to: [0, 0, -0.03]       # relative to the start pose
  duration: 1.0
  start: 0.2
obstacles:
  - type: plane
    point: [0, 0, -0.76]
    normal: [0, 0, 1]
    stiffness: 5000
    damping: 50
    # probes: the tool point by default
force_sensor: false
plots: [position, efforts, force]
