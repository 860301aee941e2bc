"""Shared helpers for the Python tests: locating and running the `ambf-force` CLI,
drawing random states, computing the Pinocchio reference and comparing arrays.

Nothing here reads anything outside the repository except temporary files.
"""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[2]
MODELS_DIR = REPO / "models"
MODELS = ["blender-kuka", "blender-kuka-lbr-med", "blender-mtm", "blender-psm", "blender-ecm"]
GRAVITY = (0.0, 0.0, -9.81)
GRAVITY_ARG = "0,0,-9.81"
N_STATES = 200
SEED = 20240613
CLI_TIMEOUT_S = 600


def model_path(name: str) -> Path:
    return MODELS_DIR / f"{name}.yaml"


def ambf_bin() -> Path:
    """Path of the CLI binary (env AMBF_FORCE_BIN overrides target/release/ambf-force)."""
    env = os.environ.get("AMBF_FORCE_BIN")
    return Path(env) if env else REPO / "target" / "release" / "ambf-force"


def run_cli(*args: str, check: bool = True) -> subprocess.CompletedProcess:
    exe = ambf_bin()
    if not exe.exists():
        raise AssertionError(
            f"CLI binary {exe} does not exist; build it with `cargo build --release -p ambf-force`"
        )
    cmd = [str(exe), *map(str, args)]
    proc = subprocess.run(
        cmd, capture_output=True, text=True, timeout=CLI_TIMEOUT_S, stdin=subprocess.DEVNULL
    )
    if check and proc.returncode != 0:
        raise AssertionError(
            f"command failed with exit code {proc.returncode}: {' '.join(cmd)}\n"
            f"--- stdout ---\n{proc.stdout[-4000:]}\n--- stderr ---\n{proc.stderr[-4000:]}"
        )
    return proc


# --------------------------------------------------------------------------------------
# Comparison metrics
# --------------------------------------------------------------------------------------

RTOL = 1e-9


def elementwise_err(ours, ref) -> float:
    """max_i |a_i - b_i| / max(1, |b_i|): relative for entries >= 1, absolute below."""
    a = np.asarray(ours, dtype=float)
    b = np.asarray(ref, dtype=float)
    assert a.shape == b.shape, f"shape mismatch: ours {a.shape} vs reference {b.shape}"
    if a.size == 0:
        return 0.0
    return float(np.max(np.abs(a - b) / np.maximum(1.0, np.abs(b))))


def normwise_err(ours, ref, axis_from: int = 1) -> float:
    """Scale-invariant check, per state: max|a - b| / max|b| over each state's array
    (axes >= axis_from are reduced; axis 0 is the state).  Catches errors that the
    elementwise metric hides when all entries are << 1 (small robots, small inertias).
    An all-zero reference array is compared absolutely (denominator 1)."""
    a = np.asarray(ours, dtype=float)
    b = np.asarray(ref, dtype=float)
    assert a.shape == b.shape, f"shape mismatch: ours {a.shape} vs reference {b.shape}"
    if a.size == 0:
        return 0.0
    axes = tuple(range(axis_from, a.ndim))
    num = np.max(np.abs(a - b), axis=axes) if axes else np.abs(a - b)
    den = np.max(np.abs(b), axis=axes) if axes else np.abs(b)
    den = np.where(den > 0, den, 1.0)
    return float(np.max(num / den))


def worst_state(ours, ref) -> int:
    a = np.asarray(ours, dtype=float)
    b = np.asarray(ref, dtype=float)
    e = np.abs(a - b) / np.maximum(1.0, np.abs(b))
    return int(np.argmax(e.reshape(e.shape[0], -1).max(axis=1)))


# --------------------------------------------------------------------------------------
# Pinocchio side
# --------------------------------------------------------------------------------------


def load_pinocchio(urdf: Path):
    import pinocchio as pin

    model = pin.buildModelFromUrdf(str(urdf))
    model.gravity = pin.Motion(np.array(GRAVITY), np.zeros(3))
    return model


def joint_names(pmodel) -> list[str]:
    return [pmodel.names[j] for j in range(1, pmodel.njoints)]


def _position_bounds(pmodel, jid: int) -> tuple[float, float]:
    """Bounds of the joint coordinate of a 1-DoF joint, clipped to +-pi where infinite (or the +-1000 placeholder)."""
    jm = pmodel.joints[jid]
    if jm.nq == 1:
        lo = float(pmodel.lowerPositionLimit[jm.idx_q])
        hi = float(pmodel.upperPositionLimit[jm.idx_q])
    else:  # continuous (unbounded revolute, nq=2: cos, sin)
        lo, hi = -np.inf, np.inf
    # export-urdf writes +-1000 for an unlimited prismatic joint (URDF needs a limit)
    if not np.isfinite(lo) or lo <= -1e3:
        lo = -np.pi
    if not np.isfinite(hi) or hi >= 1e3:
        hi = np.pi
    assert lo <= hi, f"joint {pmodel.names[jid]}: lower limit {lo} > upper limit {hi}"
    return lo, hi


def check_supported(pmodel) -> None:
    for jid in range(1, pmodel.njoints):
        jm = pmodel.joints[jid]
        assert jm.nv == 1 and jm.nq in (1, 2), (
            f"joint {pmodel.names[jid]} ({jm.shortname()}) has nq={jm.nq}, nv={jm.nv}; "
            "only 1-DoF joints are expected in the exported URDF"
        )


def random_states(pmodel, n: int = N_STATES, seed: int = SEED) -> list[dict]:
    """States keyed by joint name: q uniform within limits, qd, qdd, tau uniform in [-1, 1]."""
    check_supported(pmodel)
    rng = np.random.default_rng(seed)
    names = joint_names(pmodel)
    bounds = [_position_bounds(pmodel, j) for j in range(1, pmodel.njoints)]
    states = []
    for _ in range(n):
        st = {"q": {}, "qd": {}, "qdd": {}, "tau": {}}
        for name, (lo, hi) in zip(names, bounds):
            st["q"][name] = float(rng.uniform(lo, hi))
        for key in ("qd", "qdd", "tau"):
            for name in names:
                st[key][name] = float(rng.uniform(-1.0, 1.0))
        states.append(st)
    return states


def to_pin_vectors(pmodel, state: dict) -> tuple:
    """(q, v, a, tau) as Pinocchio vectors from a name-keyed state."""
    q = np.zeros(pmodel.nq)
    v = np.zeros(pmodel.nv)
    a = np.zeros(pmodel.nv)
    tau = np.zeros(pmodel.nv)
    for jid in range(1, pmodel.njoints):
        name = pmodel.names[jid]
        jm = pmodel.joints[jid]
        th = state["q"][name]
        if jm.nq == 1:
            q[jm.idx_q] = th
        else:
            q[jm.idx_q] = np.cos(th)
            q[jm.idx_q + 1] = np.sin(th)
        v[jm.idx_v] = state["qd"][name]
        a[jm.idx_v] = state["qdd"][name]
        tau[jm.idx_v] = state["tau"][name]
    return q, v, a, tau


def body_frame_name(body: str, pmodel=None) -> str:
    """Name of the URDF frame of an ADF body: `<body>__body`, with the body name as is or
    with spaces removed (whichever the URDF has; spaces removed if it has neither)."""
    candidates = [body + "__body", body.replace(" ", "") + "__body"]
    if pmodel is not None:
        for c in candidates:
            if pmodel.existFrame(c):
                return c
    return candidates[1]


def pinocchio_reference(pmodel, states: list[dict], order: list[str], links: list[str],
                        bodies: list[str]) -> dict:
    """Everything the `eval` command outputs, computed by Pinocchio, with all joint-indexed
    axes permuted to `order` (the CLI's joint order)."""
    import pinocchio as pin

    data = pmodel.createData()
    jids = [pmodel.getJointId(n) for n in order]
    for n, j in zip(order, jids):
        assert j < pmodel.njoints, f"joint {n!r} of the CLI output is not in the URDF"
    perm = np.array([pmodel.joints[j].idx_v for j in jids])
    fids = {}
    for b in bodies:
        fname = body_frame_name(b, pmodel)
        assert pmodel.existFrame(fname), f"URDF has no frame {fname!r} for body {b!r}"
        fids[b] = pmodel.getFrameId(fname)

    out = {k: [] for k in ("link_placements", "jacobians_local", "jacobians_world",
                           "jacobians_local_world_aligned", "tau", "g", "M", "nle",
                           "qdd_aba", "regressor")}
    # The regressor's columns: ten per joint, Pinocchio's joint ids in the CLI's order.
    cols = np.concatenate([np.arange(10 * (j - 1), 10 * j) for j in jids])
    out["body_placements"] = {b: [] for b in bodies}
    for st in states:
        q, v, a, tau_in = to_pin_vectors(pmodel, st)
        pin.forwardKinematics(pmodel, data, q)
        pin.updateFramePlacements(pmodel, data)
        out["link_placements"].append([data.oMi[j].homogeneous.copy() for j in jids])
        for b, f in fids.items():
            out["body_placements"][b].append(data.oMf[f].homogeneous.copy())
        pin.computeJointJacobians(pmodel, data, q)
        for key, rf in (("jacobians_local", pin.LOCAL), ("jacobians_world", pin.WORLD),
                        ("jacobians_local_world_aligned", pin.LOCAL_WORLD_ALIGNED)):
            out[key].append([pin.getJointJacobian(pmodel, data, j, rf)[:, perm] for j in jids])
        out["tau"].append(pin.rnea(pmodel, data, q, v, a)[perm].copy())
        out["g"].append(pin.computeGeneralizedGravity(pmodel, data, q)[perm].copy())
        out["nle"].append(pin.nonLinearEffects(pmodel, data, q, v)[perm].copy())
        M = pin.crba(pmodel, data, q).copy()
        M = np.triu(M) + np.triu(M, 1).T
        out["M"].append(M[np.ix_(perm, perm)])
        out["qdd_aba"].append(pin.aba(pmodel, data, q, v, tau_in)[perm].copy())
        Y = pin.computeJointTorqueRegressor(pmodel, data, q, v, a)
        out["regressor"].append(Y[np.ix_(perm, cols)].copy())
    res = {k: np.array(v) for k, v in out.items() if k != "body_placements"}
    res["body_placements"] = {b: np.array(v) for b, v in out["body_placements"].items()}
    res["perm"] = perm
    return res


def ours_arrays(results: list[dict], bodies: list[str]) -> dict:
    keys = ("link_placements", "jacobians_local", "jacobians_world",
            "jacobians_local_world_aligned", "tau", "g", "M", "nle", "qdd_aba", "regressor")
    res = {}
    for k in keys:
        missing = [i for i, r in enumerate(results) if k not in r]
        assert not missing, f"eval result {missing[0]} has no key {k!r}"
        res[k] = np.array([r[k] for r in results], dtype=float)
    res["body_placements"] = {
        b: np.array([r["body_placements"][b] for r in results], dtype=float) for b in bodies
    }
    return res


def write_json(path: Path, obj) -> None:
    path.write_text(json.dumps(obj))


# (model, quantity) -> (elementwise error, normwise error, worst state index); filled by the
# tests and printed by conftest.py at the end of the run.
ERRORS: dict = {}
