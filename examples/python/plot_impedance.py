#!/usr/bin/env python3
"""Cartesian impedance on the KUKA in the built-in simulator, plotted with matplotlib:
the tool follows a 10 cm line at 5 cm/s, a 5 N push hits it at t = 3 s for 0.5 s, and the
plots show the tool position against the target, the pose error, the joint torques and
the energy.

    .venv/bin/pip install matplotlib        # only this example needs it
    .venv/bin/python examples/python/plot_impedance.py -o impedance.png

No notebook needed; without -o the figure opens in a window (if there is a display).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

import ambf_force as af

REPO = Path(__file__).resolve().parents[2]


def simulate(seconds: float, stiffness: float):
    m = af.Model.from_adf(REPO / "models" / "blender-kuka.yaml", gravity=(0.0, 0.0, -9.81))
    q0 = np.array([0.3, 0.5, -0.2, -1.0, 0.4, 0.6, 0.1])
    tool = "link7"
    start = m.body_placement(q0, tool)
    end = start[:3, 3] + np.array([0.10, 0.0, 0.0])
    line = af.CartesianLine(start, end, speed=0.05, t0=0.5)
    k = stiffness
    ctrl = af.CartesianImpedance(m, tool, line, stiffness=[k, k, k, k / 20, k / 20, k / 20],
                                 posture=q0, posture_stiffness=0.5, posture_damping=0.05)
    sim = af.Simulator(m, dt=0.001, q0=q0)
    sim.add_disturbance(tool, [0.0, 5.0, 0.0, 0.0, 0.0, 0.0], t_start=3.0, t_end=3.5)
    n = int(round(seconds / sim.dt))
    log = {key: [] for key in ("t", "x", "x_d", "err", "tau", "energy")}
    tau = np.zeros(m.nv)
    for _ in range(n):
        t = sim.t
        ctrl.update(sim.q, sim.qd, t, out=tau)
        sim.step(tau)
        log["t"].append(t)
        log["x"].append(m.body_placement(sim.q, tool)[:3, 3])
        log["x_d"].append(ctrl.target(t)[0][:3, 3])
        log["err"].append(ctrl.last_error.copy())
        log["tau"].append(tau.copy())
        log["energy"].append(sim.energy())
    return m, {key: np.array(v) for key, v in log.items()}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-o", "--output", help="save the figure (PNG, PDF, SVG ...)")
    ap.add_argument("--seconds", type=float, default=5.0)
    ap.add_argument("--stiffness", type=float, default=400.0, help="translational K (N/m)")
    a = ap.parse_args()

    import matplotlib

    if a.output:
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    m, log = simulate(a.seconds, a.stiffness)
    t = log["t"]
    fig, ax = plt.subplots(2, 2, figsize=(11, 7), sharex=True)
    for i, c in enumerate("xyz"):
        ax[0, 0].plot(t, log["x"][:, i], label=f"{c}", color=f"C{i}")
        ax[0, 0].plot(t, log["x_d"][:, i], "--", color=f"C{i}", lw=1)
    ax[0, 0].set(title="tool position (solid) vs target (dashed)", ylabel="m")
    ax[0, 0].legend(loc="best")
    ax[0, 1].plot(t, 1e3 * log["err"][:, :3])
    ax[0, 1].set(title="position error e = x - x_0 (5 N push at 3-3.5 s)", ylabel="mm")
    ax[0, 1].legend(["x", "y", "z"], loc="best")
    ax[1, 0].plot(t, log["tau"])
    ax[1, 0].set(title="joint torques", ylabel="N·m", xlabel="t (s)")
    ax[1, 0].legend(m.joint_names, fontsize=7, loc="best")
    ax[1, 1].plot(t, log["energy"])
    ax[1, 1].set(title="mechanical energy T + V", ylabel="J", xlabel="t (s)")
    fig.suptitle(f"KUKA, Cartesian impedance K = {a.stiffness:g} N/m, AMBF-like simulator "
                 "(1 ms, body damping, 1-step latency)")
    fig.tight_layout()
    if a.output:
        fig.savefig(a.output, dpi=110)
        print(f"wrote {a.output}")
    else:
        plt.show()


if __name__ == "__main__":
    main()
