# Teleoperation in free motion: the operator's hand moves the closed MTM's handle 5 cm along
# the camera's y; the closed PSM follows 0.4 x that motion in the camera frame
# (position-position coupling, 5 steps of channel delay each way, passivity tanks on).
# The camera is the PSM's world frame; the console is turned so that the two tools are
# aligned in it at the start (as the dVRK aligns the MTM before it engages).
name: teleop_free_motion
description: closed MTM drives the closed PSM, free motion, motion scale 0.4, 5 steps of delay
gravity: [0, 0, -9.81]
duration: 3.0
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
  # The common frame: the camera's axes in the PSM's world (rad; here the world's own), or
  # {ecm: {model: ../../models/blender-ecm.yaml, loops: closed, initial: {q: {...}}}}, the
  # ECM's tool frame at that pose.
  camera: {rpy: [0, 0, 0]}
hand:
  # A spring-damper from the handle to a pose moving 5 cm in the camera frame over 1.5 s.
  stiffness: [300, 2]
  damping: [15, 0.05]
  offset: [0, 0.05, 0]
  duration: 1.5
plots: [position, force, energy]
