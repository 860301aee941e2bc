"""MuJoCo cross-checks of the MJCF export (`Model.to_mjcf`) and of our gravity compensation:

- MuJoCo's joint-space inertia qM and bias forces qfrc_bias (= C q̇ + g) at random states
  equal our crba / nle, joints mapped by name, on the five shipped models;
- the KUKA in MuJoCo under gravity (0, 0, −9.81), stepped at 1 ms for 2 s from a
  non-trivial pose with the torques of OUR GravityCompensation controller (through the
  bindings, as applied generalized forces and as motor actuators), stays put (< 1e-3 rad).
"""

from __future__ import annotations

import numpy as np
import pytest

import harness

import ambf_force as af  # installed into .venv by scripts/setup_venv.sh
import mujoco  # requirements-test.txt
from test_bindings import record  # the bindings' summary table

N_STATES = 100
TOL = 1e-9
DRIFT_TOL = 1e-3
POSE = {  # a non-trivial KUKA pose (rad), by joint name
    "base-link1": 0.4, "link1-link2": 0.7, "link2-link3": -0.5, "link3-link4": -1.1,
    "link4-link5": 0.6, "link5-link6": 0.9, "link6-link7": -0.3,
}

RESULTS: dict = {}


def load(name: str):
    return af.Model.from_adf(str(harness.model_path(name)), gravity=harness.GRAVITY)


def mj_maps(mm, m):
    """(qpos addresses, dof addresses) of our joints, in model order, by name."""
    qadr, dadr = [], []
    for jn in m.joint_names:
        jid = mujoco.mj_name2id(mm, mujoco.mjtObj.mjOBJ_JOINT, jn)
        assert jid >= 0, f"joint {jn!r} missing from the MJCF"
        qadr.append(mm.jnt_qposadr[jid])
        dadr.append(mm.jnt_dofadr[jid])
    return np.array(qadr), np.array(dadr)


@pytest.mark.parametrize("name", harness.MODELS)
def test_mjcf_mass_matrix_and_bias_match(name):
    m = load(name)
    mm = mujoco.MjModel.from_xml_string(m.to_mjcf())
    md = mujoco.MjData(mm)
    assert mm.nv == m.nv and mm.opt.timestep == 0.001
    np.testing.assert_array_equal(mm.opt.gravity, harness.GRAVITY)
    assert mm.neq == sum(1 for lp in m.loops if lp["kind"] != "prismatic")
    qadr, dadr = mj_maps(mm, m)
    rng = np.random.default_rng(harness.MODELS.index(name))
    lo = np.where(np.isfinite(m.lower) & (m.lower > -1e3), m.lower, -np.pi)
    hi = np.where(np.isfinite(m.upper) & (m.upper < 1e3), m.upper, np.pi)
    e_m = e_h = e_fk = 0.0
    Mfull = np.zeros((mm.nv, mm.nv))
    for _ in range(N_STATES):
        q, qd = rng.uniform(lo, hi), rng.uniform(-1, 1, m.nv)
        md.qpos[qadr] = q
        md.qvel[dadr] = qd
        mujoco.mj_forward(mm, md)
        mujoco.mj_fullM(mm, md, Mfull)  # MuJoCo >= 4 signature
        e_m = max(e_m, harness.elementwise_err(m.crba(q), Mfull[np.ix_(dadr, dadr)]))
        e_h = max(e_h, harness.elementwise_err(m.nle(q, qd), md.qfrc_bias[dadr]))
        # Body frames as MuJoCo sites.
        bp = m.body_placements(q)
        for b, X in bp.items():
            sid = mujoco.mj_name2id(mm, mujoco.mjtObj.mjOBJ_SITE, f"{b}__body")
            T = np.eye(4)
            T[:3, :3] = md.site_xmat[sid].reshape(3, 3)
            T[:3, 3] = md.site_xpos[sid]
            e_fk = max(e_fk, harness.elementwise_err(X, T))
    RESULTS[name] = (e_m, e_h, e_fk)
    record("vs MuJoCo", name, "qM", e_m)
    record("vs MuJoCo", name, "qfrc_bias", e_h)
    record("vs MuJoCo", name, "sites (body frames)", e_fk)
    print(f"\n{name}: MuJoCo vs ours: qM {e_m:.2e}, qfrc_bias {e_h:.2e}, sites {e_fk:.2e}")
    assert e_m <= TOL, f"qM differs by {e_m:.2e}"
    assert e_h <= TOL, f"qfrc_bias differs by {e_h:.2e}"
    assert e_fk <= TOL, f"site placements differ by {e_fk:.2e}"


def _hold_in_mujoco(m, controller, actuated: bool, seconds: float = 2.0):
    xml = m.to_mjcf("kuka")
    if actuated:
        motors = "".join(f'<motor name="m_{j}" joint="{j}" gear="1"/>' for j in m.joint_names)
        xml = xml.replace("</mujoco>", f"  <actuator>{motors}</actuator>\n</mujoco>")
    mm = mujoco.MjModel.from_xml_string(xml)
    md = mujoco.MjData(mm)
    qadr, dadr = mj_maps(mm, m)
    if actuated:
        act = np.array([mujoco.mj_name2id(mm, mujoco.mjtObj.mjOBJ_ACTUATOR, f"m_{j}")
                        for j in m.joint_names])
    q0 = np.array([POSE[j] for j in m.joint_names])
    md.qpos[qadr] = q0
    mujoco.mj_forward(mm, md)
    steps = int(round(seconds / mm.opt.timestep))
    drift = 0.0
    for _ in range(steps):
        q, qd = md.qpos[qadr].copy(), md.qvel[dadr].copy()
        tau = controller(q, qd, md.time) if controller else np.zeros(m.nv)
        if actuated:
            md.ctrl[act] = tau
        else:
            md.qfrc_applied[dadr] = tau
        mujoco.mj_step(mm, md)
        drift = max(drift, float(np.max(np.abs(md.qpos[qadr] - q0))))
    assert abs(md.time - seconds) < 1e-9
    return drift


@pytest.mark.parametrize("actuated", [False, True], ids=["qfrc_applied", "motors"])
def test_gravity_compensation_holds_kuka_in_mujoco(actuated):
    m = load("blender-kuka")
    gc = af.GravityCompensation(m)
    drift = _hold_in_mujoco(m, lambda q, qd, t: gc.update(q, qd, t), actuated)
    RESULTS[f"drift {'motors' if actuated else 'qfrc_applied'}"] = drift
    record("MuJoCo 2 s hold, rad", "blender-kuka",
           f"drift ({'motors' if actuated else 'qfrc_applied'})", drift)
    print(f"\nKUKA in MuJoCo, 2 s at 1 ms under our gravity compensation "
          f"({'motors' if actuated else 'qfrc_applied'}): max |q - q0| = {drift:.3e} rad")
    assert gc.status["safe"] is None
    assert drift < DRIFT_TOL, f"drift {drift:.2e} rad"


def test_without_compensation_the_kuka_falls():
    """The check above is not vacuous: with zero torque the arm moves far."""
    m = load("blender-kuka")
    drift = _hold_in_mujoco(m, None, False, seconds=0.5)
    assert drift > 0.05, drift


@pytest.mark.parametrize("name", ["blender-mtm", "blender-psm", "blender-ecm"])
def test_mjcf_loop_closures(name):
    """The loop closures as MuJoCo equalities: at q = 0 their residual is the files' own
    geometry (≈1e-4 m; the ECM's 7.5 mrad offset insertion stage leaves ≈2 mm), and they
    keep the parallelograms closed while the arm falls under gravity for 0.5 s."""
    m = load(name)
    mm = mujoco.MjModel.from_xml_string(m.to_mjcf())
    md = mujoco.MjData(mm)
    assert mm.neq == len(m.loops)
    mujoco.mj_forward(mm, md)
    eq = md.efc_type == mujoco.mjtConstraint.mjCNSTR_EQUALITY
    assert eq.sum() == 3 * mm.neq  # connect: 3 rows each
    gap0 = float(np.max(np.abs(md.efc_pos[eq])))
    for _ in range(500):
        mujoco.mj_step(mm, md)
    mujoco.mj_forward(mm, md)
    gap = float(np.max(np.abs(md.efc_pos[md.efc_type == mujoco.mjtConstraint.mjCNSTR_EQUALITY])))
    record("MuJoCo loops, m", name, "residual q=0", gap0)
    record("MuJoCo loops, m", name, "residual after 0.5 s", gap)
    print(f"\n{name}: loop residual at q = 0 {gap0:.1e} m, after 0.5 s under gravity {gap:.1e} m")
    assert gap0 < 3e-3 and gap < 3e-3
