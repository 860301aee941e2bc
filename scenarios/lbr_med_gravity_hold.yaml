# Gravity compensation holds the KUKA LBR Med still at a non-trivial pose for 10 s.
name: lbr_med_gravity_hold
description: KUKA LBR Med, gravity compensation tau = g(q), bent pose, 10 s
model: ../models/blender-kuka-lbr-med.yaml
gravity: [0, 0, -9.81]
duration: 10.0
dt: 0.001
body_damping: true
latency_steps: 1
initial:
  q: {base-Link1: -0.4, Link1-Link2: 0.7, Link2-Link3: 0.3, Link3-Link4: -1.1,
      Link4-Link5: -0.6, Link5-Link6: 0.9, Link6-Link7: 0.5}
tool:
  body: Link7
  offset: [0, 0, 0.05]
controller:
  type: gravity_compensation
plots: [position, efforts, joints]
