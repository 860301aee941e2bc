#!/usr/bin/env bash
# Regenerates the figures of docs/latency.md (docs/figures/latency_*.png) with the CLI:
#   1. the poster's line (scenarios/kuka_impedance_line.yaml) swept over latency_steps
#      0,1,2,3,5 without compensation and with the predictor (the default);
#   2. the push case of the latency issue (scenarios/kuka_impedance_push_latency.yaml) at
#      1 step: no compensation, a velocity low pass, gain scaling, the predictor.
# Usage: scripts/latency_figures.sh [CLI]   (default target/release/ambf-force)
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BIN="${1:-$ROOT/target/release/ambf-force}"
OUT="${OUT:-$ROOT/out/latency_figures}"
FIG="$ROOT/docs/figures"
mkdir -p "$FIG"
rm -rf "$OUT"
mkdir -p "$(dirname "$OUT")"

for comp in off predictor; do
    "$BIN" run "$ROOT/scenarios/kuka_impedance_line.yaml" --quiet \
        --set "latency_compensation=$comp" --sweep latency_steps=0,1,2,3,5 \
        --out "$OUT/line_$comp" >"$OUT.line_$comp.txt"
    cp "$OUT/line_$comp/sweep_position.png" "$FIG/latency_line_$comp.png"
done

"$BIN" run "$ROOT/scenarios/kuka_impedance_push_latency.yaml" --quiet --set latency_steps=1 \
    --compare "latency_compensation=off" \
    --compare "latency_compensation=off velocity_filter=lowpass:50" \
    --compare "latency_compensation=gain_scaling" \
    --compare "latency_compensation=predictor" \
    --out "$OUT/push" >"$OUT.push.txt"
cp "$OUT/push/sweep_position.png" "$FIG/latency_push_compare.png"
echo "figures in $FIG; run summaries in $OUT.*.txt"
