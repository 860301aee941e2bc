# mtm_line_compliant_z on the full MTM: the parallelogram closed, Cartesian impedance in
# actuated coordinates (J_a = J G, Lambda_a = (J_a M_a^-1 J_a^T)^-1, null-space posture
# projected with N_a). The tool tracks the line along X while compliant along Z: K_x = K_y =
# 500 N/m, K_z = 20 N/m; a constant (0.5, 0, -0.5) N acts on the tool point for the whole
# run: Z yields F/K_z = 2.5 cm while X holds F/K_x = 1 mm. The start is the same tool point
# as mtm_line_compliant_z.yaml (C + from, C = (-0.106, -0.146, -0.323) m), found by the
# closed-loop IK (actuated coordinates, the parallelogram closed at every iterate) from the
# same seed; the line runs from there to C + to, 15 cm along +X.
name: mtm_full_line_compliant_z
description: full MTM (loop closed), Cartesian impedance, line along X, compliant along Z under a constant force
model: ../models/blender-mtm.yaml
gravity: [0, 0, -9.81]
loops: closed
duration: 4.0
dt: 0.001
initial:
  q: {TopPanel-OutPitchShoulder: -0.3, OutPitchShoulder-ArmParallel: 0.3,
      ArmParallel-BottomArm: -0.3, ArmParallel1-ArmFront: 0.2,
      BottomArm-WristPlatform: 0.5, WristPlatform-WristPitch: 0.4,
      WristPitch-WristYaw: 0.2, WristYaw-WristRoll: 0.3}
  tool_pose:
    position: [-0.106, -0.146, -0.323]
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
