#!/usr/bin/env bash
# The ROS bridge's latency on loopback: `ambf-force serve` plays AMBF, `ambf-force run
# --plant ambf` runs the KUKA's gravity compensation against it at 1 kHz for SECONDS
# (default 60) of simulated time, lock-step and then free-running, in the release build.
# Prints each run's link report: periods without a new state, state received -> command
# sent (controller and bridge), clock toggled -> new state (the peer's share, lock-step), the
# bridge's own share (fill, serialise, queue; decode into model order). A benchmark, not a
# test: numbers depend on the machine and its load.
#
#   scripts/bench_bridge.sh [SECONDS]
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
SECONDS_RUN="${1:-60}"
"$ROOT/scripts/setup_ros.sh" >/dev/null
cargo build --release -p ambf-force --manifest-path "$ROOT/Cargo.toml"
BIN="$ROOT/target/release/ambf-force"
WORK="$(mktemp -d)"
PORT="$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')"
export ROS_MASTER_URI="http://127.0.0.1:$PORT" ROS_IP=127.0.0.1 ROS_HOME="$WORK"
unset ROS_HOSTNAME
pids=()
cleanup() {
    for pid in "${pids[@]}"; do kill "$pid" 2>/dev/null || true; done
    wait 2>/dev/null || true
    rm -rf "$WORK"
}
trap cleanup EXIT
rosmaster --core -p "$PORT" > "$WORK/rosmaster.log" 2>&1 &
pids+=($!)
sleep 2
Q='{"base-link1": 0.3, "link1-link2": 0.6, "link2-link3": -0.4, "link3-link4": -1.0, "link4-link5": 0.5, "link5-link6": 0.8, "link6-link7": 0.2}'
"$BIN" serve "$ROOT/models/blender-kuka.yaml" --gravity 0,0,-9.81 --q0 "$Q" 2> "$WORK/serve.err" &
pids+=($!)
sleep 2
echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs); release build"
# Lock-step starts from a reset (the served robot's initial state is the scenario's); free-
# running first approaches the scenario's state (1 s, not logged) from wherever the robot is.
for mode in --lockstep ""; do
    echo
    echo "==> ${mode:-free-running}: ${SECONDS_RUN} s at 1 kHz"
    start=(--reset)
    [[ -z "$mode" ]] && start=(--approach 1)
    "$BIN" run "$ROOT/scenarios/kuka_gravity_hold.yaml" --plant ambf $mode "${start[@]}" \
        --plant-gravity 0,0,-9.81 --duration "$SECONDS_RUN" --quiet --out "$WORK/out" \
        | sed -n '/plant link/,/drift/p'
done
