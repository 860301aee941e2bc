# Computed torque tau = M(q)(qdd_d + Kd e_dot + Kp e) + C(q, qd) qd + g(q) tracking a 2 s
# rest-to-rest quintic of all seven KUKA joints. Kp = w^2, Kd = 2w with w = 50 rad/s.
# Exact model: body damping off (the controller's model has none). With AMBF's body damping
# on, the unmodelled damping dominates the error: try --sweep body_damping=false,true.
# One step of command latency is kept.
name: kuka_computed_torque_quintic
description: KUKA LWR, computed torque tracking a 2 s joint quintic
model: ../models/blender-kuka.yaml
gravity: [0, 0, -9.81]
duration: 2.5
dt: 0.001
body_damping: false
latency_steps: 1
initial:
  q: {base-link1: 0.0, link1-link2: 0.3, link2-link3: 0.0, link3-link4: -0.8,
      link4-link5: 0.0, link5-link6: 0.5, link6-link7: 0.0}
tool:
  body: link7
  offset: [0, 0, 0.05]
controller:
  type: computed_torque
  kp: 2500
  kd: 100
trajectory:
  type: joint_quintic
  start: 0.25
  duration: 2.0
  to: {base-link1: 0.8, link1-link2: 0.9, link2-link3: -0.6, link3-link4: -1.5,
       link4-link5: 0.7, link5-link6: -0.4, link6-link7: 1.0}
plots: [position, velocity, efforts, joints]
