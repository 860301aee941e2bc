#!/usr/bin/env python3
"""Per-call cost of the ambf_force Python bindings vs Pinocchio's Python bindings for the
same calls on the same model (our URDF export loaded in Pinocchio), and the CPU share of a
1 kHz Cartesian-impedance loop in pure Python against our simulator.

    .venv/bin/python scripts/bench_python.py [--model blender-kuka] [--json]

Not a test: it prints a table (and the ratio ours / Pinocchio; target ≤ 1.5) and exits 0.
Timing: best of `--repeat` runs of `--number` calls each (timeit), in ns per call.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
import timeit
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
GRAVITY = (0.0, 0.0, -9.81)


def best_ns(fn, number: int, repeat: int) -> float:
    return min(timeit.repeat(fn, number=number, repeat=repeat)) / number * 1e9


def closed_loop_calls(model: str, number: int, repeat: int) -> dict:
    import ambf_force as af

    m = af.Model.from_adf(str(REPO / "models" / f"{model}.yaml"), gravity=GRAVITY)
    cl = af.ClosedLoops(m)
    qa = m.neutral()
    for k in cl.actuated_indices:
        lo, hi = max(m.lower[k], -1.5), min(m.upper[k], 1.5)
        qa[k] = 0.5 * (lo + hi) + 0.125 * (hi - lo)
    qa = cl.close(qa)
    qb = qa.copy()
    qb[cl.actuated_indices[1]] += 0.1
    qb = cl.close(qb)
    out = np.empty(cl.na)
    qout = np.empty(m.nv)
    qd = np.zeros(m.nv)
    ctl = af.ClosedGravityCompensation(m)
    tau = np.empty(m.nv)
    half = max(1, number // 2)

    def alternate():
        cl.gravity(qa, out=out)
        cl.gravity(qb, out=out)

    return {
        "model": model,
        "tree gravity (loops cut)": best_ns(lambda: m.gravity(qa), number, repeat),
        "closed gravity, same q": best_ns(lambda: cl.gravity(qa), number, repeat),
        "closed gravity(out=), same q": best_ns(lambda: cl.gravity(qa, out=out), number, repeat),
        "closed gravity(out=), new q each call": best_ns(alternate, half, repeat) / 2,
        "closed mass_matrix, new q each call": best_ns(
            lambda: (cl.mass_matrix(qa), cl.mass_matrix(qb)), half, repeat) / 2,
        "close(q, out=) of a closed q": best_ns(lambda: cl.close(qa, out=qout), half, repeat),
        "ClosedGravityCompensation.update(out=)": best_ns(
            lambda: ctl.update(qa, qd, 0.0, out=tau), number, repeat),
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--model", default="blender-kuka")
    ap.add_argument("--number", type=int, default=20000)
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--loop-seconds", type=float, default=5.0,
                    help="simulated seconds of the 1 kHz impedance loop")
    ap.add_argument("--loop-model", default="blender-mtm",
                    help="closed-loop model for the ClosedLoops calls")
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args()

    import ambf_force as af
    import pinocchio as pin

    m = af.Model.from_adf(str(REPO / "models" / f"{a.model}.yaml"), gravity=GRAVITY)
    with tempfile.TemporaryDirectory() as d:
        urdf = Path(d) / "m.urdf"
        urdf.write_text(m.to_urdf())
        pm = pin.buildModelFromUrdf(str(urdf))
    pm.gravity = pin.Motion(np.array(GRAVITY), np.zeros(3))
    pd = pm.createData()
    n = m.nv
    rng = np.random.default_rng(0)
    q, qd, qdd, tau = (rng.uniform(-1, 1, n) for _ in range(4))
    # Pinocchio's vectors (continuous joints take (cos, sin)); same values for timing.
    pq = pin.neutral(pm)
    for jid in range(1, pm.njoints):
        j = pm.joints[jid]
        th = q[m.joint_index(pm.names[jid])]
        if j.nq == 1:
            pq[j.idx_q] = th
        else:
            pq[j.idx_q:j.idx_q + 2] = (np.cos(th), np.sin(th))
    pv, pa, pt = qd.copy(), qdd.copy(), tau.copy()
    out = np.empty(n)
    outM = np.empty((n, n))

    calls = {
        "rnea": (lambda: m.rnea(q, qd, qdd), lambda: pin.rnea(pm, pd, pq, pv, pa)),
        "crba": (lambda: m.crba(q), lambda: pin.crba(pm, pd, pq)),
        "aba": (lambda: m.aba(q, qd, tau), lambda: pin.aba(pm, pd, pq, pv, pt)),
        "gravity": (lambda: m.gravity(q),
                    lambda: pin.computeGeneralizedGravity(pm, pd, pq)),
        "fk": (lambda: m.fk(q), lambda: pin.forwardKinematics(pm, pd, pq)),
    }
    rows = []
    for name, (ours, theirs) in calls.items():
        ours(), theirs()
        t_o = best_ns(ours, a.number, a.repeat)
        t_p = best_ns(theirs, a.number, a.repeat)
        rows.append({"call": name, "ours_ns": t_o, "pinocchio_ns": t_p, "ratio": t_o / t_p})
    extra = {
        "rnea(out=)": best_ns(lambda: m.rnea(q, qd, qdd, out=out), a.number, a.repeat),
        "crba(out=)": best_ns(lambda: m.crba(q, out=outM), a.number, a.repeat),
        "gravity(out=)": best_ns(lambda: m.gravity(q, out=out), a.number, a.repeat),
        "python call floor (len(q))": best_ns(lambda: len(q), a.number, a.repeat),
    }

    # Closed-loop (actuated-coordinate) calls on a loop model (no Pinocchio counterpart):
    # the same q again reuses the factorisation and G; alternating two poses recomputes them.
    closed = closed_loop_calls(a.loop_model, a.number, a.repeat)

    # A 1 kHz Cartesian-impedance loop in pure Python against our simulator.
    q0 = np.array([0.3, 0.5, -0.2, -1.0, 0.4, 0.6, 0.1]) if n == 7 else m.neutral()
    tool = m.link_names[-1]
    start = m.body_placement(q0, tool)
    end = start[:3, 3] + np.array([0.05, 0.0, 0.0])
    ci = af.CartesianImpedance(m, tool, af.CartesianLine(start, end, speed=0.05),
                               stiffness=[400, 400, 400, 20, 20, 20])
    sim = af.Simulator(m, dt=0.001, q0=q0)
    steps = int(round(a.loop_seconds / sim.dt))
    c0, w0 = time.process_time(), time.perf_counter()
    for _ in range(steps):
        sim.step(ci.update(sim.q, sim.qd, sim.t))
    cpu, wall = time.process_time() - c0, time.perf_counter() - w0
    loop = {
        "simulated_s": steps * sim.dt,
        "cpu_s_per_simulated_s": cpu / (steps * sim.dt),
        "wall_s_per_simulated_s": wall / (steps * sim.dt),
        "us_per_step": wall / steps * 1e6,
        "tracking_error_m": float(np.linalg.norm(m.body_placement(sim.q, tool)[:3, 3] - end)),
    }

    if a.json:
        print(json.dumps({"model": a.model, "nv": n, "calls": rows, "ours_extra_ns": extra,
                          "closed_loops_ns": closed, "impedance_loop": loop}, indent=2))
        return 0
    print(f"model {a.model} ({n} joints); ns per call, best of {a.repeat} x {a.number}")
    print(f"{'call':<12}{'ambf_force':>12}{'pinocchio':>12}{'ratio':>8}")
    for r in rows:
        flag = "" if r["ratio"] <= 1.5 else "   (> 1.5x)"
        print(f"{r['call']:<12}{r['ours_ns']:12.0f}{r['pinocchio_ns']:12.0f}"
              f"{r['ratio']:8.2f}{flag}")
    for k, v in extra.items():
        print(f"  ours {k:<28}{v:8.0f} ns")
    print(f"closed-loop calls on {closed['model']} (ns per call):")
    for k, v in closed.items():
        if k != "model":
            print(f"  {k:<42}{v:8.0f} ns")
    print(f"1 kHz Cartesian impedance + simulator in Python, {loop['simulated_s']:.1f} s "
          f"simulated: {loop['us_per_step']:.1f} us per step, "
          f"{100 * loop['cpu_s_per_simulated_s']:.1f} % of one core "
          f"(target < 10 %); final tracking error {loop['tracking_error_m'] * 1e3:.2f} mm"
          + ("" if n == 7 else " (from the neutral pose, loops cut: timing only)"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
