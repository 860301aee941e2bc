#!/usr/bin/env python3
"""Joint PD + gravity on the full da Vinci MTM (parallelogram closed), in ambf_force's
simulator with rigid loops: the closed-loop law (loops="closed") against the tree law
(loops="cut") on the same arm.

    .venv/bin/python examples/python/closed_pd_mtm.py
    .venv/bin/python examples/python/closed_pd_mtm.py --model blender-psm --seconds 4

Both laws get the same gains and set-point, per joint in model order. The closed law works
in the actuated coordinates: it closes the loops from the measured actuated joints, adds the
closed-loop gravity Gᵀ g(q) and commands the actuated joints only (zero on the passive
ones), so it settles exactly at its set-point. The tree law computes g(q) of the spanning
tree and wants efforts on the passive joints too; the real arm has no motors there, so they
are dropped — and the arm settles off its set-point.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

import ambf_force as af

REPO = Path(__file__).resolve().parents[2]


def pose(m: af.Model, cl: af.ClosedLoops, frac: float) -> np.ndarray:
    """Every actuated joint `frac` of the way from mid-range to its upper limit (±1.5)."""
    q = m.neutral()
    for k in cl.actuated_indices:
        lo, hi = max(m.lower[k], -1.5), min(m.upper[k], 1.5)
        q[k] = 0.5 * (lo + hi) + frac * 0.5 * (hi - lo)
    return cl.close(q)


def settle(m, cl, ctl, q0, seconds):
    sim = af.Simulator(m, dt=0.001, loops="exact", ideal=True, q0=q0)
    tau = np.zeros(m.nv)
    for _ in range(int(round(seconds / sim.dt))):
        ctl.update(sim.q, sim.qd, sim.t, out=tau)
        tau[cl.passive_indices] = 0.0  # no motors on the passive joints (the closed law: 0)
        sim.step(tau)
    return sim.q


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--model", default="blender-mtm", help="blender-mtm, blender-psm or blender-ecm")
    ap.add_argument("--seconds", type=float, default=3.0)
    a = ap.parse_args()

    m = af.Model.from_adf(REPO / "models" / f"{a.model}.yaml", gravity=(0.0, 0.0, -9.81))
    cl = af.ClosedLoops(m)
    act = cl.actuated_indices
    q0, target = pose(m, cl, 0.1), pose(m, cl, 0.3)
    # Gains from the actuated inertia: ω = 20 rad/s, critically damped (passive entries 0;
    # the closed law ignores them anyway).
    d = np.diag(cl.mass_matrix(q0))
    kp, kd = np.zeros(m.nv), np.zeros(m.nv)
    kp[act], kd[act] = 400.0 * d, 40.0 * d
    print(f"{a.model}: actuated {cl.actuated}, passive {cl.passive}")
    for loops in ("closed", "cut"):
        ctl = af.JointPd(m, target, kp, kd, loops=loops)
        q = settle(m, cl, ctl, q0, a.seconds)
        err = float(np.max(np.abs(q[act] - target[act])))
        print(f"  loops={loops!r:9} set-point error after {a.seconds:.1f} s: {err:.3e} (rad or m)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
