"""Closed loops in MuJoCo: our closed-loop gravity compensation holds the MTM, PSM and ECM
(all loops closed, gravity on) in MuJoCo, simulating the MJCF export with its equality
constraints, MuJoCo being the independent simulator.

Per arm and pose:
- `ambf-force dynamics --closed --json` solves the closure (the passive joints from the
  actuated ones) and gives the closed configuration `q` and the actuated gravity torques `g`
  (Gᵀ g_tree); `ambf-force export-urdf --mjcf --q` writes the MJCF anchored at that closed
  configuration (equalities exact there; redundant p2p closures written inactive);
- the equality residual at the start is < 1e-4 m;
- with our gravity torques on the actuated joints (zero on the passive ones, no damping) every
  joint moves < 1e-3 rad (m) in 2 s; with zero torque the arm falls (> 1e-2): not vacuous.

The torques applied are our closed-loop gravity at the current actuated coordinates, to first
order: g(q_a0) + ∂g/∂q_a (q_a − q_a0), the derivative by central differences of the CLI's
closed `g` (also ours, not MuJoCo's). Constant torques cannot hold these arms for 2 s: the
light instrument links (PSM tool pitch, I ≈ 4e-4 kg m², k ≈ 0.09 N m/rad) are an unstable
equilibrium under a constant torque, and any 1e-6 rad perturbation grows by e^(rate·t), rate
≈ 15 /s. The constant-torque drift is printed for reference.

MuJoCo options (from the export): 1 ms step, Euler. The creep we first saw did not depend on
the integrator (Euler, implicitfast, RK4) or the step (1e-3 vs 2e-4 s): it came from the soft
equality constraints, whose default impedance (solimp 0.9) lets 10% of the falling
acceleration through; the export uses solimp 0.9999 and solref 0.002 (2 steps).
"""

from __future__ import annotations

import json

import numpy as np
import pytest

import harness

import mujoco  # requirements-test.txt

try:
    from test_bindings import record  # the bindings' summary table
except Exception:  # pragma: no cover - the summary table is optional here
    def record(*_a):
        pass

SECONDS = 2.0
DRIFT_TOL = 1e-3
FALL_MIN = 1e-2
RESIDUAL_TOL = 1e-4
FD_STEP = 1e-5

# Actuated coordinates of the test poses (rad, m), by AMBF joint name; the passive joints
# are solved by the closure (from 0).
POSES = {
    "blender-mtm": [
        {"OutPitchShoulder-ArmParallel": 0.3, "ArmParallel-BottomArm": -0.2},
        {"TopPanel-OutPitchShoulder": 0.5, "OutPitchShoulder-ArmParallel": -0.2,
         "ArmParallel-BottomArm": 0.4, "WristPlatform-WristPitch": 0.5},
    ],
    "blender-psm": [
        {"yawlink-pitchbacklink": 0.3, "pitchendlink-maininsertionlink": 0.1},
        {"baselink-yawlink": -0.4, "yawlink-pitchbacklink": -0.3,
         "pitchendlink-maininsertionlink": 0.15, "toolrolllink-toolpitchlink": 0.3},
    ],
    "blender-ecm": [
        {"yawlink-pitchbacklink": 0.3, "pitchendlink-maininsertionlink": 0.05},
        {"baselink-yawlink": 0.5, "yawlink-pitchbacklink": -0.4,
         "pitchendlink-maininsertionlink": 0.1},
    ],
}
CASES = [(n, i) for n, ps in POSES.items() for i in range(len(ps))]
RESULTS: dict = {}


def closed_dynamics(name: str, q: dict) -> dict:
    out = harness.run_cli("dynamics", harness.model_path(name), "--closed", "--json",
                          "--gravity", harness.GRAVITY_ARG, "--q", json.dumps(q)).stdout
    return json.loads(out)


def closed_mjcf(name: str, q: dict) -> str:
    return harness.run_cli("export-urdf", harness.model_path(name), "--mjcf",
                           "--gravity", harness.GRAVITY_ARG, "--q", json.dumps(q)).stdout


class Arm:
    """One arm at one closed pose: our closed configuration, gravity torques and their
    derivative, and the MuJoCo model anchored there."""

    def __init__(self, name: str, pose: dict):
        d = closed_dynamics(name, pose)
        assert d["closure_residual"] < 1e-10, d["closure_residual"]
        self.names = list(d["q"])
        self.loops = list(d["loops"])
        self.actuated = list(d["joints"])
        self.q0 = np.array([d["q"][n] for n in self.names])
        self.g0 = np.array(d["g"])
        # ∂g/∂q_a by central differences; each call re-solves the passive joints.
        self.dg = np.zeros((len(self.actuated), len(self.actuated)))
        for c, a in enumerate(self.actuated):
            qs = []
            for s in (1.0, -1.0):
                qp = dict(d["q"])
                qp[a] += s * FD_STEP
                qs.append(np.array(closed_dynamics(name, qp)["g"]))
            self.dg[:, c] = (qs[0] - qs[1]) / (2 * FD_STEP)
        self.xml = closed_mjcf(name, d["q"])
        self.mm = mujoco.MjModel.from_xml_string(self.xml)
        jid = [mujoco.mj_name2id(self.mm, mujoco.mjtObj.mjOBJ_JOINT, n) for n in self.names]
        assert min(jid) >= 0 and self.mm.nv == len(self.names)
        self.qadr = np.array([self.mm.jnt_qposadr[j] for j in jid])
        self.dadr = np.array([self.mm.jnt_dofadr[j] for j in jid])
        self.act = np.array([self.names.index(a) for a in self.actuated])

    def start(self):
        md = mujoco.MjData(self.mm)
        key = mujoco.mj_name2id(self.mm, mujoco.mjtObj.mjOBJ_KEY, "closed")
        assert key >= 0, "the export has no 'closed' keyframe"
        mujoco.mj_resetDataKeyframe(self.mm, md, key)
        np.testing.assert_allclose(md.qpos[self.qadr], self.q0, rtol=0, atol=1e-15)
        mujoco.mj_forward(self.mm, md)
        return md

    def equality_residual(self, md) -> float:
        eq = md.efc_type == mujoco.mjtConstraint.mjCNSTR_EQUALITY
        assert eq.any(), "no active equality constraint"
        return float(np.max(np.abs(md.efc_pos[eq])))

    def hold(self, mode: str) -> float:
        """Max |q − q0| over SECONDS with torques `gc` (our gravity at the current q_a, to
        first order), `const` (our gravity at q0) or `zero`."""
        md = self.start()
        drift = 0.0
        for _ in range(int(round(SECONDS / self.mm.opt.timestep))):
            tau = np.zeros(len(self.names))
            if mode == "gc":
                qa = md.qpos[self.qadr][self.act]
                tau[self.act] = self.g0 + self.dg @ (qa - self.q0[self.act])
            elif mode == "const":
                tau[self.act] = self.g0
            md.qfrc_applied[self.dadr] = tau
            mujoco.mj_step(self.mm, md)
            drift = max(drift, float(np.max(np.abs(md.qpos[self.qadr] - self.q0))))
            if not np.isfinite(drift):
                break
        assert abs(md.time - SECONDS) < 1e-9 or not np.isfinite(drift)
        return drift


@pytest.fixture(scope="module")
def arms():
    cache: dict = {}

    def get(name, i):
        if (name, i) not in cache:
            cache[(name, i)] = Arm(name, POSES[name][i])
        return cache[(name, i)]

    return get


@pytest.mark.parametrize("name,i", CASES)
def test_export_closed_equalities_and_options(arms, name, i):
    arm = arms(name, i)
    mm = arm.mm
    assert mm.opt.timestep == 0.001 and mm.opt.integrator == mujoco.mjtIntegrator.mjINT_EULER
    np.testing.assert_array_equal(mm.opt.gravity, harness.GRAVITY)
    assert np.all(mm.dof_damping == 0) and np.all(mm.dof_armature == 0)
    assert mm.neq == len(arm.loops), (mm.neq, arm.loops)
    # Every closure is an equality; only the redundant p2p (PSM, ECM) is inactive.
    inactive = [mujoco.mj_id2name(mm, mujoco.mjtObj.mjOBJ_EQUALITY, e)
                for e in range(mm.neq) if not mm.eq_active0[e]]
    assert inactive == {"blender-mtm": [], "blender-psm": ["yawlink-pitchendlink"],
                        "blender-ecm": ["baselink-pitchendlink"]}[name], inactive
    md = arm.start()
    res = arm.equality_residual(md)
    # The inactive p2p on its sites: anchored at the closed configuration too (so it could be
    # enabled without a jump there).
    gaps = []
    for e in range(mm.neq):
        if not mm.eq_active0[e]:
            s1, s2 = mm.eq_obj1id[e], mm.eq_obj2id[e]
            gaps.append(float(np.linalg.norm(md.site_xpos[s2] - md.site_xpos[s1])))
    RESULTS[(name, i, "residual")] = res
    record("MuJoCo closed loops, m", f"{name} pose {i}", "equality residual at start", res)
    print(f"\n{name} pose {i}: equality residual at start {res:.1e} m; inactive p2p gap "
          f"{', '.join(f'{g:.1e}' for g in gaps) or '-'} m")
    assert res < RESIDUAL_TOL, f"equality residual {res:.2e} m at the closed configuration"
    assert all(g < RESIDUAL_TOL for g in gaps), gaps


@pytest.mark.parametrize("name,i", CASES)
def test_closed_gravity_compensation_holds_in_mujoco(arms, name, i):
    arm = arms(name, i)
    drift = arm.hold("gc")
    const = arm.hold("const")
    RESULTS[(name, i, "gc")] = drift
    record("MuJoCo closed-loop hold 2 s, rad|m", f"{name} pose {i}", "drift (our GC)", drift)
    print(f"\n{name} pose {i}: 2 s in MuJoCo under our closed-loop gravity compensation: "
          f"max |q - q0| = {drift:.2e} (constant torques: {const:.2e})")
    assert drift < DRIFT_TOL, f"drift {drift:.2e} under gravity compensation"


@pytest.mark.parametrize("name,i", CASES)
def test_without_torques_the_arm_falls(arms, name, i):
    """The hold above is not vacuous: with zero torque the same MuJoCo model moves far."""
    arm = arms(name, i)
    drift = arm.hold("zero")
    RESULTS[(name, i, "zero")] = drift
    print(f"\n{name} pose {i}: 2 s in MuJoCo with zero torque: max |q - q0| = {drift:.2e}")
    assert drift > FALL_MIN, f"only {drift:.2e} without torques"
