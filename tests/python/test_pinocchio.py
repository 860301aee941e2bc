"""Independent check of ambf-force's kinematics and dynamics against Pinocchio.

For each shipped AMBF model:
  1. `ambf-force export-urdf` writes the URDF of the spanning tree (loops cut) with one
     massless fixed child link `<body>__body` per ADF body, at that body's mesh frame;
  2. Pinocchio loads it (fixed base, gravity (0, 0, -9.81));
  3. N_STATES random states (fixed seed) are evaluated in one `ambf-force eval` batch and
     by Pinocchio; joints are matched by name.

Tolerance: every quantity must satisfy BOTH
  * elementwise  |a - b| <= 1e-9 * max(1, |b|)   (relative for entries >= 1, absolute below)
  * normwise     max|a - b| <= 1e-9 * max|b|     per state and quantity (scale-invariant, so a
                 robot whose masses/inertias are all << 1 is not checked only absolutely).
Pinocchio and ambf-force are both double precision, so agreement should be ~1e-13; 1e-9
leaves room for rounding amplified by ill-conditioning (ABA) but not for any modelling
difference (a wrong inertia, axis or frame changes results at >= 1e-6).
"""

from __future__ import annotations

import numpy as np
import pytest

import harness
from harness import (GRAVITY_ARG, MODELS, RTOL, elementwise_err, model_path, normwise_err,
                     run_cli, worst_state)

QUANTITIES = [
    "link_placements",
    "body_placements",
    "jacobians_local",
    "jacobians_world",
    "jacobians_local_world_aligned",
    "tau",
    "g",
    "nle",
    "M",
    "qdd_aba",
    "regressor",
]


@pytest.fixture(scope="module", params=MODELS)
def case(request, tmp_path_factory):
    name = request.param
    tmp = tmp_path_factory.mktemp(name)
    urdf = tmp / f"{name}.urdf"
    run_cli("export-urdf", model_path(name), "--gravity", GRAVITY_ARG, "-o", urdf)
    assert urdf.exists() and urdf.stat().st_size > 0, f"export-urdf wrote no {urdf}"

    pmodel = harness.load_pinocchio(urdf)
    states = harness.random_states(pmodel)
    states_file = tmp / "states.json"
    harness.write_json(states_file, {"states": states})
    proc = run_cli("eval", model_path(name), "--gravity", GRAVITY_ARG, "--input", states_file)
    import json

    try:
        out = json.loads(proc.stdout)
    except json.JSONDecodeError as e:
        raise AssertionError(f"eval stdout is not one JSON object ({e}): {proc.stdout[:500]!r}")
    for key in ("joints", "links", "bodies", "results"):
        assert key in out, f"eval output has no key {key!r} (keys: {sorted(out)})"
    assert len(out["results"]) == len(states), (
        f"eval returned {len(out['results'])} results for {len(states)} states")

    ours = harness.ours_arrays(out["results"], out["bodies"])
    ref = harness.pinocchio_reference(pmodel, states, out["joints"], out["links"], out["bodies"])
    return dict(name=name, urdf=urdf, pmodel=pmodel, states=states, out=out, ours=ours,
                ref=ref, states_file=states_file)


def _stack(d: dict, qty: str):
    if qty == "body_placements":
        bodies = sorted(d["body_placements"])
        if not bodies:
            return np.zeros((0,))
        return np.stack([d["body_placements"][b] for b in bodies], axis=1)
    return d[qty]


def _describe_worst(case, qty, a, b) -> str:
    s = worst_state(a, b)
    e = np.abs(a[s] - b[s]) / np.maximum(1.0, np.abs(b[s]))
    idx = np.unravel_index(int(np.argmax(e)), e.shape)
    st = case["states"][s]
    return (f"{case['name']} {qty}: worst state #{s}, entry {idx}: ours {a[s][idx]!r} vs "
            f"pinocchio {b[s][idx]!r}\n  joints (CLI order): {case['out']['joints']}\n"
            f"  q = {st['q']}\n  qd = {st['qd']}\n  qdd = {st['qdd']}\n  tau = {st['tau']}")


@pytest.mark.parametrize("qty", QUANTITIES)
def test_matches_pinocchio(case, qty):
    a = _stack(case["ours"], qty)
    b = _stack(case["ref"], qty)
    assert a.shape == b.shape, f"{qty}: shape ours {a.shape} vs pinocchio {b.shape}"
    e1 = elementwise_err(a, b)
    e2 = normwise_err(a, b)
    harness.ERRORS[(case["name"], qty)] = (e1, e2, worst_state(a, b) if a.size else -1)
    assert e1 <= RTOL and e2 <= RTOL, (
        f"elementwise {e1:.3e}, normwise {e2:.3e} > {RTOL:.0e}\n" + _describe_worst(case, qty, a, b))


def test_structure(case):
    """Joint/link/body names of the eval output match the exported URDF."""
    pm, out = case["pmodel"], case["out"]
    joints, links, bodies = out["joints"], out["links"], out["bodies"]
    assert sorted(joints) == sorted(harness.joint_names(pm)), (
        f"eval joints {joints} vs URDF joints {harness.joint_names(pm)}")
    assert len(set(joints)) == len(joints)
    assert len(links) == len(joints), f"{len(links)} links for {len(joints)} joints"
    import pinocchio as pin

    for j, l in zip(joints, links):
        assert pm.existFrame(l, pin.BODY), f"URDF has no link {l!r}"
        f = pm.frames[pm.getFrameId(l, pin.BODY)]
        assert pm.names[f.parentJoint] == j, (
            f"link {l!r} is attached to joint {pm.names[f.parentJoint]!r}, not {j!r}")
        assert np.allclose(f.placement.homogeneous, np.eye(4), atol=1e-12), (
            f"link {l!r} frame is not the frame of joint {j!r}:\n{f.placement}")
    assert len(set(bodies)) == len(bodies)
    for b in bodies:
        assert pm.existFrame(harness.body_frame_name(b, pm)), f"no frame for body {b!r}"
    for r in out["results"][:1]:
        assert sorted(r["body_placements"]) == sorted(bodies)
    n = len(joints)
    o = case["ours"]
    assert o["M"].shape[1:] == (n, n)
    for key in ("jacobians_local", "jacobians_world", "jacobians_local_world_aligned"):
        assert o[key].shape[1:] == (n, 6, n), f"{key} shape {o[key].shape[1:]}"


def test_own_identities(case):
    """Identities on ambf-force's output alone: M symmetric positive definite,
    tau = M qdd + nle, M qdd_aba + nle = tau_in, rigid placements."""
    o = case["ours"]
    order = case["out"]["joints"]
    M, tau, nle, qdd_aba = o["M"], o["tau"], o["nle"], o["qdd_aba"]
    qdd = np.array([[st["qdd"][j] for j in order] for st in case["states"]])
    tau_in = np.array([[st["tau"][j] for j in order] for st in case["states"]])
    for s in range(len(M)):
        Ms = M[s]
        scale = np.max(np.abs(Ms))
        asym = np.max(np.abs(Ms - Ms.T))
        assert asym <= 1e-12 * scale, f"state {s}: M not symmetric ({asym:.3e})"
        w = np.linalg.eigvalsh(0.5 * (Ms + Ms.T))
        assert w[0] > 0, f"state {s}: M not positive definite (eigenvalues {w})"
        r1 = Ms @ qdd[s] + nle[s] - tau[s]
        sc1 = max(np.max(np.abs(Ms) @ np.abs(qdd[s])), np.max(np.abs(nle[s])), 1e-300)
        assert np.max(np.abs(r1)) <= RTOL * sc1, f"state {s}: tau != M qdd + nle ({r1})"
        r2 = Ms @ qdd_aba[s] + nle[s] - tau_in[s]
        sc2 = max(np.max(np.abs(Ms) @ np.abs(qdd_aba[s])), np.max(np.abs(nle[s])),
                  np.max(np.abs(tau_in[s])))
        assert np.max(np.abs(r2)) <= RTOL * sc2, f"state {s}: M qdd_aba + nle != tau ({r2})"
    T = np.concatenate([o["link_placements"].reshape(-1, 4, 4)]
                       + [v.reshape(-1, 4, 4) for v in o["body_placements"].values()])
    R = T[:, :3, :3]
    assert np.allclose(T[:, 3, :], [0, 0, 0, 1], atol=0), "last row of a placement != [0 0 0 1]"
    orth = np.max(np.abs(np.einsum("kij,kil->kjl", R, R) - np.eye(3)))
    assert orth <= 1e-12, f"placement rotation not orthonormal ({orth:.3e})"
    assert np.all(np.linalg.det(R) > 0)


def _rpy(o: dict) -> np.ndarray:
    import pinocchio as pin

    return pin.rpy.rpyToMatrix(float(o.get("r", 0)), float(o.get("p", 0)), float(o.get("y", 0)))


def test_link_inertias_match_adf(case):
    """Mass, COM and (where the ADF gives it) rotational inertia of every URDF link, from the
    ADF YAML read here with PyYAML, independently of the Rust loader: each link's inertia
    is the sum of its ADF bodies' inertias placed at their `<body>__body` frames. (The
    placements come from the export; AMBF's mesh-derived inertia, used when the ADF gives
    none, is not recomputed here, so such links are checked for mass and COM only.)"""
    import pinocchio as pin
    import yaml

    pm = case["pmodel"]
    adf = yaml.safe_load(model_path(case["name"]).read_text())
    by_name = {}
    for key in adf["bodies"]:
        b = adf[key]
        by_name[str(b.get("name", key.removeprefix("BODY "))).replace(" ", "")] = b
    per_link: dict[int, list] = {}
    for b in case["out"]["bodies"]:
        key = b.replace(" ", "")
        assert key in by_name, f"body {b!r} is not in the ADF ({sorted(by_name)})"
        f = pm.frames[pm.getFrameId(harness.body_frame_name(b, pm))]
        per_link.setdefault(f.parentJoint, []).append((b, by_name[key], f.placement))
    checked = 0
    for jid, members in per_link.items():
        if jid == 0:
            continue  # bodies fixed to the world carry no dynamics
        mass = sum(float(b["mass"]) for _, b, _ in members)
        com = sum(float(b["mass"]) * (X * np.array([float(b.get("inertial offset", {})
                  .get("position", {}).get(k, 0.0)) for k in "xyz"])) for _, b, X in members)
        link = pm.inertias[jid]
        where = f"link of joint {pm.names[jid]!r} (bodies {[n for n, _, _ in members]})"
        assert abs(link.mass - mass) <= RTOL * max(1.0, mass), (
            f"{where}: URDF mass {link.mass} vs ADF {mass}")
        if mass > 0:
            com = com / mass
            assert np.max(np.abs(link.lever - com)) <= RTOL, (
                f"{where}: URDF COM {link.lever} vs ADF {com}")
        if all("inertia" in b and "inertial offset" in b for _, b, _ in members):
            total = pin.Inertia.Zero()
            for _, b, X in members:
                io = b["inertial offset"]
                R = _rpy(io.get("orientation", {}))
                c = np.array([float(io.get("position", {}).get(k, 0.0)) for k in "xyz"])
                d = np.diag([float(b["inertia"][k]) for k in ("ix", "iy", "iz")])
                total += X.act(pin.Inertia(float(b["mass"]), c, R @ d @ R.T))
            err = np.max(np.abs(link.inertia - total.inertia))
            assert err <= RTOL * max(1.0, np.max(np.abs(total.inertia))), (
                f"{where}: URDF inertia at COM\n{link.inertia}\nvs ADF\n{total.inertia}")
            checked += 1
    if case["name"] == "blender-kuka-lbr-med":  # the one model whose ADF gives all inertias
        assert checked == 7, f"expected 7 links with ADF inertias, checked {checked}"
