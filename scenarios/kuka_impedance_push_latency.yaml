# A compliant hold under command latency (the case of docs/latency.md): the poster's middle
# stiffness (scale 0.3: 300 N/m, 15 N·m/rad), damping ratio 1, a light null-space posture, and a
# constant -6 N push along z from t = 0.5 s; the steady displacement must be F/K = -2 cm.
# Without compensation the loop tolerates no latency once pushed (a 167 Hz wrist mode); with
# the predictor (the default) it holds F/K at any latency. Compare:
#   ambf-force check scenarios/kuka_impedance_push_latency.yaml
#   ambf-force run scenarios/kuka_impedance_push_latency.yaml --sweep latency_steps=0,1,2,3,5
#   ambf-force run scenarios/kuka_impedance_push_latency.yaml --sweep latency_compensation=off,predictor,gain_scaling
name: kuka_impedance_push_latency
description: KUKA LWR, Cartesian impedance hold (scale 0.3), -6 N push along z, command latency
model: ../models/blender-kuka.yaml
gravity: [0, 0, -9.81]
duration: 4.0
dt: 0.001
body_damping: true
latency_steps: 2
latency_compensation: predictor
initial:
  q: {link1-link2: 0.6, link3-link4: -1.0, link5-link6: 0.5}
tool:
  body: link7
  offset: [0, 0, 0.03]
controller:
  type: cartesian_impedance
  mode: pose
  stiffness_reference: {translational: 1000, rotational: 50}
  stiffness_scale: 0.3
  damping_ratio: 1.0
  posture_stiffness: 5.0
  posture_damping: 1.0
trajectory:
  type: hold
disturbances:
  - force: [0, 0, -6]     # world axes, N, at the tool point
    start: 0.5
plots: [position, velocity, efforts, force]
