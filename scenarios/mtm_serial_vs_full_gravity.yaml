# The poster's point: gravity compensation computed on the serial MTM (the tree with the
# parallelogram cut) does not hold the real, closed arm. This file runs the serial law —
# tau = g_tree(q) on the actuated joints; its efforts on the passive joints dropped, as the
# arm has no motors there — on the full (closed) MTM, from the pose of
# mtm_full_gravity_hold.yaml. Compare with the full-model compensation tau_a = G^T g(q):
#   ambf-force run scenarios/mtm_serial_vs_full_gravity.yaml --sweep controller_model=serial,full
# (overlaid drift of the tool in sweep_position.png / sweep_errors_efforts.png). 0.4 s: the
# serial run reaches the joint stops soon after.
name: mtm_serial_vs_full_gravity
description: full MTM (loop closed) under the serial model's gravity compensation (passive efforts dropped); sweep controller_model=serial,full
model: ../models/blender-mtm.yaml
gravity: [0, 0, -9.81]
loops: closed
controller_model: serial
duration: 0.4
dt: 0.001
initial:
  q: {TopPanel-OutPitchShoulder: -0.3, OutPitchShoulder-ArmParallel: 0.3,
      ArmParallel-BottomArm: -0.3, BottomArm-WristPlatform: 0.5,
      WristPlatform-WristPitch: 0.4, WristPitch-WristYaw: 0.2, WristYaw-WristRoll: 0.3}
tool:
  body: WristRoll
controller:
  type: gravity_compensation
plots: [position, efforts, joints]
