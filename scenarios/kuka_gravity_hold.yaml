# Gravity compensation holds the KUKA LWR still at a non-trivial pose (AMBF stepping:
# 1 ms, body damping, one step of command latency). Drift should stay at round-off.
name: kuka_gravity_hold
description: KUKA LWR, gravity compensation tau = g(q), holding a bent pose for 10 s
model: ../models/blender-kuka.yaml
gravity: [0, 0, -9.81]
duration: 10.0
dt: 0.001
integrator: semi_implicit_euler
body_damping: true
latency_steps: 1
joint_limits: true
initial:
  q: {base-link1: 0.3, link1-link2: 0.6, link2-link3: -0.4, link3-link4: -1.0,
      link4-link5: 0.5, link5-link6: 0.8, link6-link7: 0.2}
tool:
  body: link7
  offset: [0, 0, 0.05]
controller:
  type: gravity_compensation
plots: [position, efforts, joints]
