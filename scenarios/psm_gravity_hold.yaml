# Gravity compensation holds the PSM still for 10 s: its pitch parallelograms and the RCM
# point closed (3 loop closures, 4 passive joints), the 7 actuated joints driven by
# tau_a = G^T g(q).
name: psm_gravity_hold
description: PSM (loops closed), closed-loop gravity compensation tau_a = G^T g(q), 10 s
model: ../models/blender-psm.yaml
gravity: [0, 0, -9.81]
loops: closed
duration: 10.0
dt: 0.001
initial:
  q: {baselink-yawlink: 0.3, yawlink-pitchbacklink: 0.2,
      pitchendlink-maininsertionlink: 0.1, maininsertionlink-toolrolllink: 0.3,
      toolrolllink-toolpitchlink: 0.2, toolpitchlink-toolgripper1link: 0.2,
      toolpitchlink-toolgripper2link: 0.2}
tool:
  body: toolpitchlink
controller:
  type: gravity_compensation
plots: [position, efforts, joints]
