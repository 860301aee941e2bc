# Gravity compensation holds the full MTM still for 10 s: the parallelogram is closed (the
# simulator's exact loop mode integrates the 7 actuated joints and solves the 2 passive ones
# from the loop at every stage; AMBF stepping: body damping, 1 step of latency), and the law
# drives the actuated joints only, with the virtual-work projection of the tree's gravity
# torques, tau_a = G^T g(q).
name: mtm_full_gravity_hold
description: full MTM (loop closed), closed-loop gravity compensation tau_a = G^T g(q), bent pose, 10 s
model: ../models/blender-mtm.yaml
gravity: [0, 0, -9.81]
loops: closed
duration: 10.0
dt: 0.001
initial:
  # The actuated joints; the passive ones (ArmParallel-ArmParallel1, ArmParallel1-ArmFront)
  # follow from the closure.
  q: {TopPanel-OutPitchShoulder: -0.3, OutPitchShoulder-ArmParallel: 0.3,
      ArmParallel-BottomArm: -0.3, BottomArm-WristPlatform: 0.5,
      WristPlatform-WristPitch: 0.4, WristPitch-WristYaw: 0.2, WristYaw-WristRoll: 0.3}
tool:
  body: WristRoll
controller:
  type: gravity_compensation
plots: [position, efforts, joints]
