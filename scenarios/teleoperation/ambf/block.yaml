# A static box for AMBF 2.0 under the PSM tool of block_contact.yaml (its top 15 mm below the
# tool at the scenario's initial pose), for the teleoperation contact over the bridge:
#   ambf_simulator -g false -t true -p 1000 -a blender-psm.yaml,block.yaml
#   ambf-force run scenarios/teleoperation/block_contact.yaml --plant ambf --lockstep --reset \
#       --approach 1.0 --plant-gravity 0,0,-9.81
# (blender-psm.yaml: a copy of models/blender-psm.yaml without its `gravity` line, so that the
# world's gravity acts.) AMBF reads it; ambf-force does not (it is not a scenario).
bodies:
- BODY block
joints: []
namespace: /ambf/env/
BODY block:
  name: block
  mass: 0.0
  inertia: {ix: 0.0, iy: 0.0, iz: 0.0}
  collision margin: 0.001
  scale: 1.0
  collision shape: BOX
  collision geometry: {x: 0.1, y: 0.1, z: 0.05}
  shape: BOX
  geometry: {x: 0.1, y: 0.1, z: 0.05}
  location:
    position: {x: 0.4697, y: 0.5378, z: -0.8389}
    orientation: {r: 0.0, p: 0.0, y: 0.0}
  passive: false
  friction: {rolling: 0.01, static: 0.5}
  restitution: 0.0
  damping: {angular: 0.9, linear: 0.9}
  collision groups: [0]
