# The poster's line experiment on the MTM. The MTM's workspace is about 0.3 m across, so the
# KUKA's 0.75 m line is scaled by 0.2: X from -0.08 m to +0.07 m at 0.1 m/s relative to C.
# Position task (the wrist orientation is left to the null-space posture).
name: mtm_impedance_line
description: MTM (tree part), Cartesian impedance (position task), line along X at 0.1 m/s
model: ../models/blender-mtm.yaml
gravity: [0, 0, -9.81]
duration: 2.5
dt: 0.001
body_damping: true
latency_steps: 1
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
  stiffness_scale: 0.5
  damping_ratio: 1.0
  # Null-space posture: the wrist links are light (~1e-5 kg m^2), so joint damping above
  # ~0.01 N·m·s/rad makes the 1 ms explicit loop unstable there.
  posture_stiffness: 0.2
  posture_damping: 0.005
trajectory:
  type: line
  from: [-0.08, 0, 0]
  to: [0.07, 0, 0]
  speed: 0.1
  start: 0.25
plots: [position, velocity, efforts, force]
