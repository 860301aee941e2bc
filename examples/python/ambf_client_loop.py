#!/usr/bin/env python3
"""An AMBF-client-style control loop: read q, q̇ from a robot handle, compute τ with an
ambf_force controller, send τ back — at 1 kHz.

The handle has the shape of an AMBF Python client object handle (`get_joint_names`,
`get_all_joint_pos`, `get_all_joint_vel`, `set_joint_effort`), in AMBF's active-joint
order. By default it is backed by ambf_force's built-in simulator (which steps AMBF's way:
body damping, 1 ms, one step of command latency), so the script runs anywhere:

    .venv/bin/python examples/python/ambf_client_loop.py                       # KUKA, gravity comp
    .venv/bin/python examples/python/ambf_client_loop.py --model blender-psm --controller pd
    .venv/bin/python examples/python/ambf_client_loop.py --controller impedance --seconds 3

With a running AMBF and its Python client installed, `--ambf /ambf/env/base` drives the real
simulation through the same loop (the handle name is the root body of the robot). The
shipped ADF files set gravity to zero, as AMBF's copies do; the model is loaded with
gravity (0, 0, −9.81) here to match an AMBF world with gravity on.

The da Vinci arms (MTM, PSM, ECM) are closed-loop mechanisms: until the closed-loop
dynamics land, the simulator and the controllers use the tree with the loops cut, and AMBF
takes no command for the passive tree joints, so those links sag in the simulated handle.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

import ambf_force as af

REPO = Path(__file__).resolve().parents[2]


class SimulatedHandle:
    """An AMBF-client-like handle on ambf_force's Simulator, in AMBF's active-joint order."""

    def __init__(self, model: af.Model, q0=None):
        self._m = model
        self._sim = af.Simulator(model, dt=0.001, q0=q0)
        self._tau_ambf = np.zeros(len(model.ambf_active_joints))

    def get_joint_names(self) -> list[str]:
        return list(self._m.ambf_active_joints)

    def get_all_joint_pos(self) -> list[float]:
        # Loop-closure joints (not tree coordinates) read as 0 here; AMBF reports them.
        return list(self._m.to_ambf_order(self._sim.q))

    def get_all_joint_vel(self) -> list[float]:
        return list(self._m.to_ambf_order(self._sim.qd))

    def set_joint_effort(self, idx: int, effort: float) -> None:
        self._tau_ambf[idx] = effort

    # What AMBF's world does between two client updates: one 1 ms step.
    def wait_for_next_step(self) -> float:
        self._sim.step(self._m.from_ambf_order(self._tau_ambf))
        return self._sim.t


class AmbfHandle:
    """The real thing: AMBF's Python client (ambf_client), when installed and running."""

    def __init__(self, name: str, rate_hz: float):
        from ambf_client import Client  # type: ignore[import-not-found]

        self._client = Client("ambf_force_example")
        self._client.connect()
        time.sleep(0.5)
        self._h = self._client.get_obj_handle(name)
        self._period = 1.0 / rate_hz
        self._t0 = self._next = time.perf_counter()

    def get_joint_names(self):
        return self._h.get_joint_names()

    def get_all_joint_pos(self):
        return self._h.get_all_joint_pos()

    def get_all_joint_vel(self):
        return self._h.get_all_joint_vel()

    def set_joint_effort(self, idx, effort):
        self._h.set_joint_effort(idx, effort)

    def wait_for_next_step(self) -> float:
        self._next += self._period
        time.sleep(max(0.0, self._next - time.perf_counter()))
        return time.perf_counter() - self._t0


def make_controller(kind: str, m: af.Model, q0: np.ndarray):
    if kind == "gravity":
        return af.GravityCompensation(m)
    if kind == "pd":
        q1 = np.clip(q0 + 0.2, m.lower, m.upper)
        return af.JointPd(m, af.JointQuintic(q0, q1, duration=1.0), kp=5.0, kd=0.2)
    if kind == "impedance":
        tool = m.link_names[-1]
        start = m.body_placement(q0, tool)
        end = start[:3, 3] + np.array([0.05, 0.0, 0.0])
        return af.CartesianImpedance(m, tool, af.CartesianLine(start, end, speed=0.05),
                                     stiffness=[400, 400, 400, 20, 20, 20],
                                     posture=q0, posture_stiffness=0.5,
                                     posture_damping=0.05)
    raise SystemExit(f"unknown controller {kind!r}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--model", default="blender-kuka", help="a file of models/ (no .yaml)")
    ap.add_argument("--controller", default="gravity", choices=["gravity", "pd", "impedance"])
    ap.add_argument("--seconds", type=float, default=2.0)
    ap.add_argument("--ambf", metavar="ROOT_BODY", help="drive a running AMBF instead")
    a = ap.parse_args()

    m = af.Model.from_adf(REPO / "models" / f"{a.model}.yaml", gravity=(0.0, 0.0, -9.81))
    # A non-trivial start pose (the KUKA's is away from its singularities).
    kuka = np.array([0.3, 0.5, -0.2, -1.0, 0.4, 0.6, 0.1])
    q0 = kuka if m.nv == 7 else np.clip(np.full(m.nv, 0.3), m.lower, m.upper)
    handle = AmbfHandle(a.ambf, 1000.0) if a.ambf else SimulatedHandle(m, q0)
    # AMBF's order vs ours, resolved once by name.
    names = handle.get_joint_names()
    assert names == m.ambf_active_joints, f"the handle's joints {names} are not the model's"
    ctrl = make_controller(a.controller, m, q0)

    t, n, cpu = 0.0, 0, 0.0
    tau = np.zeros(m.nv)
    while t < a.seconds:
        c0 = time.perf_counter()
        q = m.from_ambf_order(handle.get_all_joint_pos())
        qd = m.from_ambf_order(handle.get_all_joint_vel())
        ctrl.update(q, qd, t, out=tau)
        for i, effort in enumerate(m.to_ambf_order(tau)):
            handle.set_joint_effort(i, float(effort))
        cpu += time.perf_counter() - c0
        t = handle.wait_for_next_step()
        n += 1
    q = m.from_ambf_order(handle.get_all_joint_pos())
    print(f"{a.model}, {ctrl.name}: {n} cycles, {1e6 * cpu / n:.1f} us of Python per cycle")
    print(f"  q(0) = {np.round(q0, 4)}")
    print(f"  q(T) = {np.round(q, 4)}   status {ctrl.status}")


if __name__ == "__main__":
    main()
