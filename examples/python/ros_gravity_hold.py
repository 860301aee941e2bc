#!/usr/bin/env python3
"""A Python control loop on a robot in AMBF (or in `ambf-force serve`) over ROS 1: gravity
compensation τ = g(q) computed in Python with ambf_force, sent every period through
`ambf_force.AmbfPlant`.

    roscore &
    target/release/ambf-force serve models/blender-kuka.yaml --gravity 0,0,-9.81 \\
        --q0 '{"link1-link2": 0.6, "link3-link4": -1.0, "link5-link6": 0.5}' &
    .venv/bin/python examples/python/ros_gravity_hold.py --lockstep

Against the real AMBF, run it on a copy of the robot file without its `gravity` line (AMBF's
world gravity then applies) and give the same model here. With `--crtk NS` the same loop runs
on any CRTK arm through `ambf_force.CrtkPlant` (a dVRK arm, or the served one):

    target/release/ambf-force serve models/blender-kuka.yaml --gravity 0,0,-9.81 --crtk /KUKA &
    .venv/bin/python examples/python/ros_gravity_hold.py --crtk /KUKA
 Prints one JSON line: the steps
run, the drift max |q − q₁| from the first state after start-up, and the link's report.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

import ambf_force as af

REPO = Path(__file__).resolve().parents[2]


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--model", default=str(REPO / "models" / "blender-kuka.yaml"))
    p.add_argument("--gravity", default="0,0,-9.81", help="the gravity AMBF applies (GX,GY,GZ)")
    p.add_argument("--master", default=None, help="ROS master URI (default $ROS_MASTER_URI)")
    p.add_argument("--steps", type=int, default=2000)
    p.add_argument("--lockstep", action="store_true", help="one AMBF step per period")
    p.add_argument("--reset", action="store_true", help="lock-step: reset AMBF's world first")
    p.add_argument("--crtk", default=None, metavar="NS",
                   help="drive the CRTK arm under this namespace instead of AMBF's topics")
    a = p.parse_args()

    model = af.Model.from_adf(a.model, gravity=[float(g) for g in a.gravity.split(",")])
    if a.crtk:
        plant = af.CrtkPlant(model, a.crtk, master=a.master)
    else:
        plant = af.AmbfPlant(model, master=a.master, lockstep=a.lockstep, reset=a.reset)
    tau = np.zeros(model.nv)
    first = None
    drift = 0.0
    safe = 0
    try:
        for k in range(a.steps):
            m = plant.measure()
            if m["freshness"] == "missing":
                safe += 1  # keep the last command
            else:
                tau = model.gravity(m["q"])
                if not a.crtk:
                    # AMBF pushes a slider at its two bodies' COMs: send the efforts whose
                    # generalized forces are g(q) (a CRTK arm takes generalized efforts).
                    tau = model.commands_for(m["q"], tau)
            if k == 0:
                plant.hold(tau)
            plant.step(tau)
            if k == 1:
                first = np.array(m["q"])
            elif k > 1:
                drift = max(drift, float(np.max(np.abs(np.array(m["q"]) - first))))
    finally:
        report = plant.report()
        plant.close()  # AMBF: zero efforts, throttle released; CRTK: holds its position
    print(json.dumps({"steps": a.steps, "drift": drift, "missing": safe, "report": report}))


if __name__ == "__main__":
    main()
