# Cartesian impedance holding the tool at C while a constant 10 N force pushes the tool
# point along X from t = 0.5 s: the steady displacement must be F/K = 10/500 = 2 cm
# (the target dynamics Λ ë + D ė + K e = F_ext at rest). Change the axis with e.g.
#   --sweep 'disturbances=[{force: [0, 10, 0], start: 0.5}]'
name: kuka_impedance_constant_force
description: KUKA LWR, Cartesian impedance hold, constant 10 N along X, steady state vs F/K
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
  type: hold
disturbances:
  - force: [10, 0, 0]     # world axes, N; at the tool point (no `body` given)
    start: 0.5
plots: [position, velocity, efforts, force]
