#!/usr/bin/env python3
"""Which logged command acted on each step of a lock-step run: the command latency a run
really had, measured from its log.

    .venv/bin/python scripts/ambf_lag.py out/real_ambf/kuka_impedance_line/log.csv \
        models/blender-kuka.yaml [--gravity 0,0,-9.81] [--window 50]

For every window of `--window` rows the built-in simulator (no latency of its own) starts
from the logged state of the window's first row and replays the logged efforts shifted by a
lag of 1, 2 or 3 rows (the effort logged on row k - lag acts from row k to k + 1); the lag
whose replay stays closest to the logged positions is the latency the window had. A window
whose best lag is not at least twice as close as the next is `?` (efforts that do not change
cannot tell lags apart). `run` logs on row k the effort computed from row k's state, so a
run with the built-in simulator's default latency shows lag 1 throughout.

A tree model only (the replay integrates every joint); the log's joint columns must be the
model's joints, in the model's order (`run`'s logs are).
"""
import argparse
import csv
import sys

import numpy as np

import ambf_force as af

LAGS = (1, 2, 3)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("log")
    ap.add_argument("model")
    ap.add_argument("--gravity", default="0,0,-9.81", help="GX,GY,GZ (m/s^2)")
    ap.add_argument("--window", type=int, default=50)
    args = ap.parse_args()

    with open(args.log) as f:
        rows = list(csv.reader(f))
    header, data = rows[0], np.array([[float(x) for x in r] for r in rows[1:]])
    cols = {kind: [i for i, n in enumerate(header) if n.startswith(kind + "[")] for kind in ("q", "qd", "tau")}
    gravity = [float(x) for x in args.gravity.split(",")]
    model = af.Model.from_adf(args.model, gravity=gravity)
    names = [header[i][2:-1] for i in cols["q"]]
    if names != list(model.joint_names):
        sys.exit(f"{args.log}: joints {names} are not the model's {list(model.joint_names)}")
    if model.loops:
        sys.exit(f"{args.model}: a closed model; the replay needs a tree")

    q, qd, tau = (data[:, cols[k]] for k in ("q", "qd", "tau"))
    w = args.window
    first = max(LAGS)
    windows = []
    for k0 in range(first, len(data) - w - 1, w):
        err = {}
        for lag in LAGS:
            sim = af.Simulator(model, latency_steps=0, q0=q[k0].tolist(), qd0=qd[k0].tolist())
            worst = 0.0
            for k in range(k0, k0 + w):
                sim.step(tau[k - lag].tolist())
                worst = max(worst, float(np.abs(np.array(sim.q) - q[k + 1]).max()))
            err[lag] = worst
        best = min(err, key=err.get)
        runner_up = min(v for lag, v in err.items() if lag != best)
        windows.append((k0, best if runner_up > 2 * err[best] else None, err))

    counts = {lag: sum(1 for _, b, _ in windows if b == lag) for lag in LAGS}
    undecided = sum(1 for _, b, _ in windows if b is None)
    print(f"{args.log}: {len(windows)} windows of {w} rows")
    for lag in LAGS:
        print(f"  lag {lag}: {counts[lag]} windows")
    print(f"  undecided: {undecided} windows")
    print("  by window (first row: lag):")
    print("  " + " ".join(f"{k0}:{b if b else '?'}" for k0, b, _ in windows))


if __name__ == "__main__":
    main()
