#!/usr/bin/env bash
# The main job: the poster's experiment on the shipped KUKA LWR — Cartesian impedance tracking
# the line along X (−0.4 m → +0.35 m at 0.5 m/s) in the built-in simulator, stiffness sweep
# 0.3 / 0.5 / 0.7 (× 1000 N/m), with plots (PNG + SVG), the CSV logs and a summary in out/.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
# The CLI links the ROS 1 layer (`run --plant ambf`, `serve`), whose XML-RPC client needs
# OpenSSL's headers: the Debian packages come first (idempotent; does nothing when present).
./scripts/setup_ros.sh
cargo build --release -p ambf-force
target/release/ambf-force run scenarios/kuka_impedance_line.yaml \
    --sweep controller.stiffness_scale=0.3,0.5,0.7 --out out/kuka_impedance_line "$@"
echo
echo "plots: out/kuka_impedance_line/sweep_{position,velocity,force,errors_efforts}.png"
