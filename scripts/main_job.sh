#!/usr/bin/env bash
# The main job: build the CLI, inspect the shipped MTM (tree, loop closure, AMBF joint order)
# and evaluate the KUKA LWR's dynamics under gravity at a non-trivial pose.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
cargo build --release -p ambf-force
bin=target/release/ambf-force
"$bin" inspect models/blender-mtm.yaml
echo
"$bin" dynamics models/blender-kuka.yaml --gravity 0,0,-9.81 \
    --q '{"link1-link2": 0.6, "link3-link4": -1.1, "link5-link6": 0.8}' \
    --qd '{"base-link1": 0.3, "link1-link2": -0.2}'
echo
"$bin" bench models/blender-kuka.yaml --gravity 0,0,-9.81
