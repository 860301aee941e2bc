# Gravity compensation holds the ECM still for 10 s: its parallelograms and the RCM point
# closed (3 loop closures, 4 passive joints), the 4 actuated joints driven by
# tau_a = G^T g(q).
name: ecm_gravity_hold
description: ECM (loops closed), closed-loop gravity compensation tau_a = G^T g(q), 10 s
model: ../models/blender-ecm.yaml
gravity: [0, 0, -9.81]
loops: closed
duration: 10.0
dt: 0.001
initial:
  q: {baselink-yawlink: 0.3, yawlink-pitchbacklink: 0.2,
      pitchendlink-maininsertionlink: 0.1, maininsertionlink-toollink: 0.3}
tool:
  body: toollink
controller:
  type: gravity_compensation
plots: [position, efforts, joints]
