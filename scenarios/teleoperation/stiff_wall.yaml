# A stiff wall with latency: the hand pushes the MTM handle 5 cm down; the PSM meets a
# 50 kN/m wall 5 mm below its tool. Force scale 1, a stiff, lightly damped coupling
# (20 kN/m, 20 N.s/m), a loosely held handle (5 N.s/m), 5 steps of delay each way. With the
# passivity tanks the two-port gives out no energy and the PSM stays on the wall
# (docs/teleoperation.md, section 3); without them it goes unstable:
#   ambf-force run scenarios/teleoperation/stiff_wall.yaml --set teleoperation.passivity=off
# and both, overlaid:
#   ambf-force run scenarios/teleoperation/stiff_wall.yaml --compare "teleoperation.passivity=off" \
#       --compare "teleoperation.passivity.share=0.1"
# The camera is the PSM's world frame (the tools aligned in it at the start).
name: teleop_stiff_wall
description: "the PSM pushed onto a 50 kN/m wall with 5 steps of delay each way; passivity tanks on (off: unstable)"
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
        stiffness: 50000
        damping: 5
teleoperation:
  master: mtm
  slave: psm
  architecture: position_position
  motion_scale: 0.4
  force_scale: 1.0
  # The PSM tool's task inertia has masses of 6 to 95 kg: per-axis gains, damped for the
  # lightest direction (x, y, z in N/m and N.s/m; rx, ry, rz in N.m/rad and N.m.s/rad).
  coupling:
    stiffness: [20000, 20000, 20000, 0.05, 0.05, 0.05]
    damping: [20, 20, 20, 0.003, 0.003, 0.003]
  delay_steps: 5
  passivity: {cap: 0.05, share: 0.1}
hand:
  # A spring-damper from the handle to a pose moving 5 cm down over 2 s.
  stiffness: [300, 2]
  damping: [5, 0.05]
  offset: [0, 0, -0.05]
  duration: 2.0
plots: [position, force, energy]
