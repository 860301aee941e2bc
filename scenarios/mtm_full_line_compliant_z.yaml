# mtm_line_compliant_z on the full MTM: the parallelogram closed, Cartesian impedance in
# actuated coordinates (J_a = J G, Lambda_a = (J_a M_a^-1 J_a^T)^-1, null-space posture
# projected with N_a). The tool tracks the line along X while compliant along Z: K_x = K_y =
# 500 N/m, K_z = 20 N/m; a constant (0.5, 0, -0.5) N acts on the tool point for the whole
# run: Z yields F/K_z = 2.5 cm while X holds F/K_x = 1 mm. No IK with loops closed yet: the
# initial actuated joints are the IK solution of mtm_line_compliant_z.yaml (tool at
# C + from = (-0.186, -0.146, -0.323) m; the passive joints move only the parallelogram's
# side links, not the tool), and the line runs from there to C + to, 15 cm along +X.
name: mtm_full_line_compliant_z
description: full MTM (loop closed), Cartesian impedance, line along X, compliant along Z under a constant force
model: ../models/blender-mtm.yaml
gravity: [0, 0, -9.81]
loops: closed
duration: 4.0
dt: 0.001
initial:
  q: {TopPanel-OutPitchShoulder: -0.3732, OutPitchShoulder-ArmParallel: 0.0573,
      ArmParallel-BottomArm: -0.0225, BottomArm-WristPlatform: 0.4606,
      WristPlatform-WristPitch: 0.3728, WristPitch-WristYaw: 0.1594, WristYaw-WristRoll: 0.3}
tool:
  body: WristRoll
controller:
  type: cartesian_impedance
  mode: position
  stiffness_reference: {translational: 1000, rotational: 50}
  stiffness_scale: {x: 0.5, y: 0.5, z: 0.02}
  damping_ratio: 1.0
  posture_stiffness: 0.2
  posture_damping: 0.005
trajectory:
  type: line
  from: [-0.08, 0, 0]
  to: [0.07, 0, 0]
  speed: 0.1
  start: 1.0
disturbances:
  - force: [0.5, 0, -0.5]
    start: 0.0
plots: [position, velocity, efforts, force]
