#!/usr/bin/env python3
"""Cross-check ours against Pinocchio on the benchmarked model (same state, same torques?).

Usage: crosscheck.py CLI MODEL PINOCCHIO_LOG PINMODEL_DUMP > NAME.crosscheck.json

Takes pool state 0 (q0, v0, a0) and Pinocchio's RNEA torques and g(q0) from the harness's
stderr log, the joint names in Pinocchio's order from the model dump, runs
`CLI dynamics MODEL --gravity 0,0,-9.81 --q {...} --qd {...} --qdd {...} --json` (joints by
name) and prints max |Δτ| and max |Δg| as JSON. Standard library only.
"""
import json
import re
import subprocess
import sys


def vec(text, key):
    m = re.search(r"check: " + re.escape(key) + r" = \[([^\]]*)\]", text)
    return [float(x) for x in m.group(1).split()] if m else None


def dump_joint_names(path):
    with open(path) as f:
        lines = f.read().splitlines()
    n = int(lines[1])
    # per joint: name, type line, translation, rotation, axis, inertia, limits = 7 lines
    names, types = [], []
    for k in range(n):
        names.append(lines[2 + 7 * k].strip())
        types.append(lines[3 + 7 * k].split()[0])
    return names, types


def main():
    cli, model, log, dump = sys.argv[1:5]
    out = {"ok": False}
    try:
        text = open(log).read()
        q0, v0, a0 = vec(text, "q0"), vec(text, "v0"), vec(text, "a0")
        tau_pin, g_pin = vec(text, "rnea(q0,v0,a0)"), vec(text, "g(q0)")
        names, types = dump_joint_names(dump)
        if not (q0 and v0 and a0 and tau_pin and g_pin):
            raise ValueError("check values missing from the Pinocchio log")
        if not (len(q0) == len(v0) == len(names)):
            raise ValueError("nq != nv or joint count mismatch (continuous joints?): cross-check skipped")
        as_obj = lambda xs: json.dumps({n: x for n, x in zip(names, xs)})
        cmd = [cli, "dynamics", model, "--gravity", "0,0,-9.81",
               "--q", as_obj(q0), "--qd", as_obj(v0), "--qdd", as_obj(a0), "--json"]
        res = subprocess.run(cmd, capture_output=True, text=True, check=True)
        ours = json.loads(res.stdout)
        idx = {n: i for i, n in enumerate(ours["joints"])}
        missing = [n for n in names if n not in idx]
        if missing:
            raise ValueError(f"joints not in ours: {missing}")
        tau = [ours["tau"][idx[n]] for n in names]
        g = [ours["g"][idx[n]] for n in names]
        out = {
            "ok": True,
            "joints": names,
            "max_abs_dtau": max(abs(a - b) for a, b in zip(tau, tau_pin)),
            "max_abs_dg": max(abs(a - b) for a, b in zip(g, g_pin)),
            "max_abs_tau": max(abs(x) for x in tau_pin),
            "tau_ours": tau,
            "tau_pinocchio": tau_pin,
        }
    except (OSError, ValueError, KeyError, IndexError, subprocess.CalledProcessError) as e:
        msg = str(e)
        if isinstance(e, subprocess.CalledProcessError):
            msg += ": " + (e.stderr or "").strip()[:300]
        out = {"ok": False, "error": msg}
    print(json.dumps(out))


if __name__ == "__main__":
    main()
