"""AMBF's actuation semantics in the `ambf_force` package: `Model.actuation_map`,
`Model.commands_for` and `ClosedLoops.commands_for` on the PSM and ECM, whose insertion
sliders AMBF drives with central forces at the parent's and the child's centres of mass
(`afJoint::commandEffort`).

The reference for B's slider column is built from the robot file itself (PyYAML): the two
bodies' `inertial offset` points and the slider's `parent axis`, placed in the world by
`body_placement` and differentiated by central differences (virtual work of the force pair);
no part of the actuation code is involved. The inverses are checked against B and G.
"""

from __future__ import annotations

import numpy as np
import pytest
import yaml

import harness
from test_bindings import load

import ambf_force as af

SLIDERS = {
    "blender-psm": "JOINT pitch end link-main insertion link",
    "blender-ecm": None,  # found below: the file's one prismatic joint
}


def _spec(name: str):
    with open(harness.model_path(name)) as f:
        return yaml.safe_load(f)


def _slider(spec: dict, key: str | None):
    if key is None:
        key = next(k for k, v in spec.items() if k.startswith("JOINT ") and isinstance(v, dict)
                   and v.get("type") == "prismatic")
    return spec[key]


def _vec(d: dict) -> np.ndarray:
    return np.array([d["x"], d["y"], d["z"]], dtype=float)


@pytest.mark.parametrize("name", list(SLIDERS))
def test_slider_column_is_the_virtual_work_of_ambfs_force_pair(name):
    spec = _spec(name)
    joint = _slider(spec, SLIDERS[name])
    parent, child = spec[joint["parent"]], spec[joint["child"]]
    m = load(name)
    k = m.joint_index(joint["name"].replace(" ", ""))
    rng = np.random.default_rng(3)
    lo = np.where(np.isfinite(m.lower), m.lower, -np.pi)
    hi = np.where(np.isfinite(m.upper), m.upper, np.pi)

    def com(body: dict, q) -> np.ndarray:
        off = _vec(body["inertial offset"]["position"])
        return m.body_placement(q, body["name"].replace(" ", ""), point=off)[:3, 3]

    h = 1e-6
    worst_couple = 0.0
    for _ in range(10):
        q = rng.uniform(0.8 * lo + 0.2 * hi, 0.2 * lo + 0.8 * hi)
        rot = m.body_placement(q, parent["name"].replace(" ", ""))[:3, :3]
        axis = rot @ _vec(joint["parent axis"])
        axis /= np.linalg.norm(axis)
        ref = np.zeros(m.nv)
        for j in range(m.nv):
            qp, qm = q.copy(), q.copy()
            qp[j] += h
            qm[j] -= h
            d = (com(child, qp) - com(parent, qp)) - (com(child, qm) - com(parent, qm))
            ref[j] = axis @ d / (2 * h)
        b = m.actuation_map(q)
        assert b.shape == (m.nv, m.nv)
        assert np.max(np.abs(b[:, k] - ref)) < 1e-6, (b[:, k], ref)
        others = [c for c in range(m.nv) if c != k]
        assert np.max(np.abs(b[:, others] - np.eye(m.nv)[:, others])) == 0.0
        worst_couple = max(worst_couple, float(np.max(np.abs(np.delete(ref, k)))))
        tau = rng.uniform(-1, 1, m.nv)
        u = m.commands_for(q, tau)
        assert np.max(np.abs(b @ u - tau)) < 1e-12
    assert worst_couple > 5e-3, f"{name}: the pair's couple ({worst_couple} m) is real"


@pytest.mark.parametrize("name", list(SLIDERS))
def test_closed_commands_give_the_actuated_forces(name):
    m = load(name)
    cl = af.ClosedLoops(m)
    q = cl.close(m.neutral())
    act = cl.actuated_indices
    g = cl.velocity_map(q)
    b = m.actuation_map(q)
    tau_a = cl.gravity(q)
    u_a = cl.commands_for(q, tau_a)
    s = np.zeros((m.nv, len(act)))
    s[act, np.arange(len(act))] = 1.0
    assert np.max(np.abs(g.T @ b @ s @ u_a - tau_a)) < 1e-12
    # Where AMBF's couple acts, the commands are not the torques themselves.
    assert np.max(np.abs(u_a - tau_a)) > 1e-3


def test_hinge_robots_take_their_torques_as_they_are():
    for name in ["blender-kuka", "blender-mtm"]:
        m = load(name)
        q = m.neutral()
        assert np.array_equal(m.actuation_map(q), np.eye(m.nv))
        tau = np.linspace(-1, 1, m.nv)
        assert np.array_equal(m.commands_for(q, tau), tau)
