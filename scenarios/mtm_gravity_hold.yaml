# Gravity compensation holds the MTM still for 10 s. The parallelogram's closing joint
# (ArmFront-BottomArm) is cut: the simulated robot is the spanning tree of 9 joints, the
# passive ones included (each gets its g(q) torque, as if actuated).
name: mtm_gravity_hold
description: MTM (tree part), gravity compensation tau = g(q), bent pose, 10 s
model: ../models/blender-mtm.yaml
gravity: [0, 0, -9.81]
duration: 10.0
dt: 0.001
body_damping: true
latency_steps: 1
initial:
  q: {TopPanel-OutPitchShoulder: -0.3, OutPitchShoulder-ArmParallel: 0.3,
      ArmParallel-BottomArm: -0.3, ArmParallel1-ArmFront: 0.2,
      BottomArm-WristPlatform: 0.5, WristPlatform-WristPitch: 0.4,
      WristPitch-WristYaw: 0.2, WristYaw-WristRoll: 0.3}
tool:
  body: WristRoll
controller:
  type: gravity_compensation
plots: [position, efforts, joints]
