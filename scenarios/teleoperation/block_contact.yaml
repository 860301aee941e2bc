# Teleoperation in contact: the hand pushes the MTM handle 5 cm down the camera's z; the PSM
# tool meets a compliant block 5 mm below it (300 N/m) and presses on it; the force felt at
# the handle is the block force x the force scale (0.5). 5 steps of delay, passivity on.
# The camera is the PSM's world frame; the console is turned so that the two tools are
# aligned in it at the start (as the dVRK aligns the MTM before it engages).
name: teleop_block_contact
description: closed MTM drives the closed PSM onto a 300 N/m block, force reflected x 0.5
gravity: [0, 0, -9.81]
duration: 4.0
dt: 0.001
latency_steps: 1
robots:
  mtm:
    model: ../../models/blender-mtm.yaml
    loops: closed
    initial:
      q: {TopPanel-OutPitchShoulder: -0.3, OutPitchShoulder-ArmParallel: 0.3,
          ArmParallel-BottomArm: -0.3, BottomArm-WristPlatform: 0.5,
          WristPlatform-WristPitch: 0.4, WristPitch-WristYaw: 0.2, WristYaw-WristRoll: 0.3}
  psm:
    model: ../../models/blender-psm.yaml
    loops: closed
    initial:
      q: {baselink-yawlink: 0.3, yawlink-pitchbacklink: 0.2,
          pitchendlink-maininsertionlink: 0.12, maininsertionlink-toolrolllink: 0.3,
          toolrolllink-toolpitchlink: 0.2}
    obstacles:
      # The block's top, 5 mm below the PSM tool's start (world frame).
      - type: plane
        point: [0.4697, 0.5378, -0.8039]
        normal: [0, 0, 1]
        stiffness: 300
        damping: 5
teleoperation:
  master: mtm
  slave: psm
  architecture: position_position
  motion_scale: 0.4
  force_scale: 0.5
  # The PSM tool's task inertia has masses of 6 to 95 kg: per-axis gains, damped for the
  # lightest direction (x, y, z in N/m and N.s/m; rx, ry, rz in N.m/rad and N.m.s/rad).
  coupling:
    stiffness: [2000, 2000, 2000, 0.05, 0.05, 0.05]
    damping: [200, 200, 200, 0.003, 0.003, 0.003]
  delay_steps: 5
  passivity: {cap: 0.05, share: 0.1}
  # The PSM's contact wrench estimated from its joint efforts, as a PSM without a force sensor
  # (in AMBF) offers it: logged beside the block's force; a force-reflecting master renders it.
  environment_wrench: estimated
hand:
  # A spring-damper from the handle to a pose moving 5 cm down over 2 s.
  stiffness: [300, 2]
  damping: [15, 0.05]
  offset: [0, 0, -0.05]
  duration: 2.0
plots: [position, force, energy]
