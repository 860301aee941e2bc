#!/usr/bin/env bash
# Runs the shipped scenarios' controllers on the real AMBF 2.0 over ROS 1, lock-step at 1 ms:
#   1. the full MTM's closed-loop gravity compensation from its ADF pose (2 s), lock-step, and
#      again through CRTK (the MTM served by `serve --crtk /MTMR --plant ambf`, free-running);
#   2. the KUKA's gravity compensation at the scenario's bent pose (approached first, 2 s);
#   3. the poster's Cartesian impedance line on the KUKA (approached first);
#   4. the PSM's and the ECM's closed-loop gravity compensation at their scenarios' poses
#      (approached first, 2 s): their insertion sliders are driven as AMBF applies a slider's
#      effort (central forces at the two bodies' COMs), so the law's efforts go out as B(q)⁻¹;
# and beside each the same scenario in the built-in simulator. CI does not run this; it needs
# an AMBF 2.0 build (WPI-AIM/ambf, branch ambf-2.0; see the ROS bridge docs).
#
#   scripts/check_real_ambf.sh /path/to/ambf_simulator [OUT_DIR]
#   ROBOTS="psm ecm" scripts/check_real_ambf.sh ...   (a subset of: mtm kuka psm ecm)
#   SELF_COLLISION=off scripts/check_real_ambf.sh ...  (every body in a collision group of its
#       own, so that no two links of the robot collide: AMBF otherwise makes every pair of
#       bodies that no joint connects collide)
#   VARIANT=consistent scripts/check_real_ambf.sh ...  (the robots that have one run on
#       models/blender-<robot>-consistent.yaml instead, in AMBF and in the controller: the MTM
#       and the PSM with their loops made consistent, the PSM and the ECM without their
#       remote-centre p2p; the MTM is then approached to its pose first, as the others are,
#       since the copy's bodies do not start on its joints; docs/loops.md §11)
#   AMBF_ARGS="--plugins $PWD/ambf_plugins/solver_iterations/build/libambf_force_solver_iterations.so" \
#       scripts/check_real_ambf.sh ...  (more arguments for ambf_simulator, split at spaces: here the plugin that
#       gives Bullet's solver AMBF_SOLVER_ITERATIONS iterations, 200 by default, instead of
#       AMBF's 10; see ambf_plugins/solver_iterations/README.md and docs/stepping.md §8)
#   RUN_ARGS="--set controller.ambf_solver_iterations=10" scripts/check_real_ambf.sh ...
#       (more arguments for every `ambf-force run`, split at spaces: here the laws compensate
#       gravity as AMBF's solver needs it at its default 10 iterations; docs/stepping.md §9)
#
# AMBF runs headless with a fixed 1 ms step (-g false -t true -p 1000) on a copy of each robot
# file without its `gravity: {0,0,0}` line, so that AMBF's world gravity (-9.81 z) applies as
# in the scenarios. A rosmaster on a free loopback port, and AMBF, are stopped by their PIDs.
# Without an executable it says so and exits 0 (nothing to check).
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
AMBF="${1:-}"
OUT="${2:-$ROOT/out/real_ambf}"
if [[ -z "$AMBF" ]]; then
    echo "check_real_ambf.sh: no AMBF executable given; skipped (usage: $0 AMBF_SIMULATOR [OUT_DIR])"
    exit 0
fi
[[ -x "$AMBF" ]] || { echo "check_real_ambf.sh: $AMBF is not an executable" >&2; exit 1; }

"$ROOT/scripts/setup_ros.sh"
cargo build --release -p ambf-force --manifest-path "$ROOT/Cargo.toml"
BIN="$ROOT/target/release/ambf-force"

mkdir -p "$OUT"
failed=() # the runs that failed (the others still run)
WORK="$(mktemp -d)"
ln -s "$ROOT/models/meshes" "$WORK/meshes"
ROBOTS="${ROBOTS:-mtm kuka psm ecm}"
want() { [[ " $ROBOTS " == *" $1 "* ]]; }
run_args=() # RUN_ARGS, for every run
read -r -a run_args <<< "${RUN_ARGS:-}"
declare -A model_set # per robot: the --set that points the scenarios at the variant's file
for robot in kuka mtm psm ecm; do
    src="$ROOT/models/blender-$robot.yaml"
    model_set[$robot]=""
    if [[ "${VARIANT:-}" == consistent && -f "$ROOT/models/blender-$robot-consistent.yaml" ]]; then
        src="$ROOT/models/blender-$robot-consistent.yaml"
        model_set[$robot]="model=../models/blender-$robot-consistent.yaml"
    fi
    sed '/^gravity:/d' "$src" > "$WORK/$robot.yaml"
    if [[ "${SELF_COLLISION:-on}" == off ]]; then
        # `collision groups: [g]` or `collision groups:` + `- g` (one group per body, as in the
        # shipped files): group 100 + the body's index.
        awk '/^  collision groups:/ { n++; if ($0 ~ /\[/) print "  collision groups: [" 100 + n "]";
             else { print; getline; print "  - " 100 + n } next } { print }' \
            "$WORK/$robot.yaml" > "$WORK/$robot.tmp" && mv "$WORK/$robot.tmp" "$WORK/$robot.yaml"
    fi
done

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

rosmaster --core -p "$PORT" > "$OUT/rosmaster.log" 2>&1 &
pids+=($!)
sleep 2

variant=() # the current robot's --set model=…, if any
start_ambf() { # ROBOT: AMBF on the robot's copy; `variant` set for its runs
    variant=()
    [[ -n "${model_set[$1]}" ]] && variant=(--set "${model_set[$1]}")
    local extra=()
    read -r -a extra <<< "${AMBF_ARGS:-}"
    "$AMBF" -g false -t true -p 1000 "${extra[@]}" -a "$WORK/$1.yaml" > "$OUT/ambf_$1.log" 2>&1 &
    AMBF_PID=$!
    pids+=("$AMBF_PID")
    sleep 8 # AMBF loads the meshes and advertises its topics
}
stop_ambf() {
    kill "$AMBF_PID" 2>/dev/null || true
    wait "$AMBF_PID" 2>/dev/null || true
}

run_both() { # NAME SCENARIO ARGS...
    local name=$1 scenario=$2
    shift 2
    set -- "$@" "${variant[@]}" "${run_args[@]}"
    echo
    echo "==> $name on the real AMBF"
    "$BIN" run "$ROOT/scenarios/$scenario" --plant ambf --lockstep --reset \
        --plant-gravity 0,0,-9.81 --quiet --out "$OUT/$name" "$@" || failed+=("$name")
    echo "==> $name in the built-in simulator"
    local dur=()
    for a in "$@"; do [[ "$a" == --duration ]] && dur=(--duration 2); done
    "$BIN" run "$ROOT/scenarios/$scenario" --quiet --out "$OUT/${name}_builtin" "${dur[@]}" \
        "${variant[@]}" "${run_args[@]}" ||
        failed+=("${name}_builtin")
}

if want mtm; then
start_ambf mtm
mtm_args=(--duration 2)
((${#variant[@]})) && mtm_args=(--approach 2 --duration 2)
run_both mtm_full_gravity_hold mtm_full_gravity_hold.yaml "${mtm_args[@]}"
# The same MTM as a CRTK arm (serve --crtk through the AMBF plant, free-running), driven by
# the scenario's law through the CRTK plant: enable, home, at rest, then 2 s of servo_jf.
echo
echo "==> mtm_full_gravity_hold over CRTK, the arm in the real AMBF"
"$BIN" serve "$WORK/mtm.yaml" --crtk /MTMR --plant ambf --duration 60 > "$OUT/serve_crtk.log" 2>&1 &
CRTK_PID=$!
pids+=("$CRTK_PID")
sleep 3
"$BIN" run "$ROOT/scenarios/mtm_full_gravity_hold.yaml" --plant crtk --ns /MTMR --duration 2 \
    --quiet --out "$OUT/mtm_full_gravity_hold_crtk" "${variant[@]}" "${run_args[@]}" || failed+=(mtm_full_gravity_hold_crtk)
kill "$CRTK_PID" 2>/dev/null || true
wait "$CRTK_PID" 2>/dev/null || true
stop_ambf
fi

if want kuka; then
start_ambf kuka
run_both kuka_gravity_hold kuka_gravity_hold.yaml --approach 2 --duration 2
run_both kuka_impedance_line kuka_impedance_line.yaml --approach 2
stop_ambf
fi

for robot in psm ecm; do
    want "$robot" || continue
    start_ambf "$robot"
    run_both "${robot}_gravity_hold" "${robot}_gravity_hold.yaml" --approach 2 --duration 2
    stop_ambf
done
echo
echo "check_real_ambf.sh: outputs in $OUT"
if ((${#failed[@]})); then
    echo "check_real_ambf.sh: failed: ${failed[*]}" >&2
    exit 1
fi
