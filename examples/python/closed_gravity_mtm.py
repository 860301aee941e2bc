#!/usr/bin/env python3
"""The full da Vinci MTM — its parallelogram loop closed — held still by closed-loop gravity
compensation in ambf_force's built-in simulator with rigid loops (loops="exact"):

    .venv/bin/python examples/python/closed_gravity_mtm.py
    .venv/bin/python examples/python/closed_gravity_mtm.py --seconds 5 --model blender-psm
    .venv/bin/python examples/python/closed_gravity_mtm.py --ambf   # AMBF's damping + latency

`ClosedLoops` closes the loop at a non-trivial pose (the passive parallelogram joints solved
from the actuated ones); `ClosedGravityCompensation` commands u = Gᵀ g(q) on the actuated
joints (zero on the passive ones), which holds every link, the loop links included. The
script prints the drift of the pose, the closure residual, and — for comparison — how far the
same arm falls in the same time without compensation.

By default the simulator is ideal (no body damping, no command latency, no joint limits),
so the drift is the controller's error alone. `--ambf` steps AMBF's way instead (body
damping, one step of command latency): the first step acts with zero effort, so the arm
starts to move and coasts until AMBF's body damping stops it (a drift of order 1e-2 rad).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

import ambf_force as af

REPO = Path(__file__).resolve().parents[2]


def pose(m: af.Model, cl: af.ClosedLoops) -> np.ndarray:
    """Every actuated joint a quarter of the way to its upper limit (±1.5), loops closed."""
    q = m.neutral()
    for k in cl.actuated_indices:
        lo, hi = max(m.lower[k], -1.5), min(m.upper[k], 1.5)
        q[k] = 0.5 * (lo + hi) + 0.125 * (hi - lo)
    return cl.close(q)


def run(m, q0, seconds, ambf, controller):
    opts = dict(body_damping=True, latency_steps=1, joint_limits=True) if ambf else dict(ideal=True)
    sim = af.Simulator(m, dt=0.001, loops="exact", q0=q0, **opts)
    tau = np.zeros(m.nv)
    residual = 0.0
    steps = int(round(seconds / sim.dt))
    for _ in range(steps):
        if controller is not None:
            controller.update(sim.q, sim.qd, sim.t, out=tau)
        sim.step(tau)
        residual = max(residual, sim.closure_residual())
    return sim, residual


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--model", default="blender-mtm", help="blender-mtm, blender-psm or blender-ecm")
    ap.add_argument("--seconds", type=float, default=2.0)
    ap.add_argument("--ambf", action="store_true", help="AMBF's body damping and 1-step latency")
    a = ap.parse_args()

    m = af.Model.from_adf(REPO / "models" / f"{a.model}.yaml", gravity=(0.0, 0.0, -9.81))
    cl = af.ClosedLoops(m)
    q0 = pose(m, cl)
    rep = cl.last_report
    print(f"{a.model}: {m.nv} tree joints, loops {cl.loops}")
    print(f"  actuated: {cl.actuated}")
    print(f"  passive (solved): {cl.passive}")
    print(f"  closed in {rep['iterations']} Newton iterations, pivot residual "
          f"{rep['pivot_residual']:.1e} m (secondary {rep['secondary_residual']:.1e})")
    u = cl.gravity(q0)
    print("  holding torques Gᵀg (N·m or N): "
          + ", ".join(f"{n} {x:+.4f}" for n, x in zip(cl.actuated, u)))

    ctl = af.ClosedGravityCompensation(m)
    t0 = time.perf_counter()
    sim, residual = run(m, q0, a.seconds, a.ambf, ctl)
    wall = time.perf_counter() - t0
    drift = float(np.max(np.abs(sim.q - q0)))
    free, _ = run(m, q0, min(a.seconds, 0.2), a.ambf, None)
    fall = float(np.max(np.abs(free.q - q0)))
    mode = "AMBF semantics (damping, 1-step latency)" if a.ambf else "ideal"
    print(f"simulated {sim.t:.3f} s, loops='exact', {mode}, {wall / (sim.t / sim.dt) * 1e6:.1f} us "
          f"per control step")
    print(f"  compensated:   drift {drift:.3e} (rad or m), closure residual <= {residual:.1e} m, "
          f"status {ctl.status}")
    print(f"  uncompensated: moves {fall:.3e} (rad or m) in {free.t:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
