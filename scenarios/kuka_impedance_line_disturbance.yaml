# The poster's experiment with a disturbance: a 10 N force pushes the tool point down (-Z)
# from t = 0.6 s to 1.4 s while it moves; the tool yields by about F/K_z and recovers.
# Otherwise as kuka_impedance_line.yaml: Cartesian impedance control of the KUKA LWR tracking a straight
# line along world X, from -0.4 m to +0.35 m at 0.5 m/s, relative to a workspace point C.
# Stiffness = stiffness_scale x stiffness_reference (1000 N/m, 50 N·m/rad): the poster's
# 0.3 / 0.5 / 0.7 are scales (300 / 500 / 700 N/m). Sweep them with
#   ambf-force run scenarios/kuka_impedance_line_disturbance.yaml --sweep controller.stiffness_scale=0.3,0.5,0.7
name: kuka_impedance_line_disturbance
description: KUKA LWR, Cartesian impedance line along X with a 10 N push along -Z from 0.6 s to 1.4 s
model: ../models/blender-kuka.yaml
gravity: [0, 0, -9.81]
duration: 2.5
dt: 0.001
integrator: semi_implicit_euler
body_damping: true
latency_steps: 1
initial:
  # The seed of the IK (and the null-space posture).
  q: {link1-link2: 0.5, link3-link4: -1.2, link5-link6: 0.6}
  # C: the line runs from C + from to C + to; the robot starts at C + from.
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
  compensate_coriolis: true
  singularity_damping: 0.001
  posture_stiffness: 5.0
  posture_damping: 1.0
trajectory:
  type: line
  from: [-0.4, 0, 0]
  to: [0.35, 0, 0]
  speed: 0.5
  start: 0.25
disturbances:
  - force: [0, 0, -10]
    start: 0.6
    end: 1.4
plots: [position, velocity, efforts, force]
