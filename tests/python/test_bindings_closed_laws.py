"""The closed-loop control laws of the `ambf_force` package (``loops="closed"`` on
`JointPd`, `JointImpedance`, `ComputedTorque`, `CartesianImpedance`, `GravityCompensation`)
on the full MTM and PSM:

- against the Rust controller run by the CLI (`ambf-force run` of a `loops: closed`
  scenario): every logged state replayed through the Python controller gives the logged
  effort;
- in the Python simulator's exact closed plant (`Simulator(loops="exact", ideal=True)`),
  against physics: PD + Gᵀg settles at its set-point, computed torque tracks a quintic,
  Cartesian impedance under a constant tool force yields the analytic K⁻¹F — each with the
  tree law (``loops="cut"``, its passive efforts dropped as on the real arm) as the
  negative control that misses;
- bad input (lengths, unknown ``loops=``), and a model without loops (``"closed"`` is the
  tree law there, as the Rust constructor gives).

Mirrors crates/control/tests/closed_laws.rs.
"""

from __future__ import annotations

import subprocess
import sys
import textwrap

import numpy as np
import pytest

import harness
from test_bindings import load, record

import ambf_force as af

ARMS = ["blender-mtm", "blender-psm"]
DT = 1e-3


def pose(m, act, frac: float):
    """Every actuated joint at `frac` of the way from the middle of its range to its upper
    limit (ranges capped at ±1.5); passive entries 0."""
    q = np.zeros(m.nv)
    for k in act:
        lo, hi = max(m.lower[k], -1.5), min(m.upper[k], 1.5)
        q[k] = 0.5 * (lo + hi) + frac * 0.5 * (hi - lo)
    return q


def plant(m, q0):
    """The exact closed-loop plant at rest at q0 (closed by the simulator)."""
    return af.Simulator(m, dt=DT, loops="exact", ideal=True, q0=q0)


def run(sim, ctl, seconds: float, passive=(), each=None):
    """Steps `ctl` on `sim`; the efforts on `passive` are dropped (a tree law on the real arm,
    which has no motors there). Asserts a closed law never fell back to its safe output and
    returns the largest effort a closed law wrote on a passive joint."""
    tau = np.zeros(len(sim.q))
    passive = list(passive)
    on_passive = 0.0
    for _ in range(round(seconds / DT)):
        ctl.update(sim.q, sim.qd, sim.t, out=tau)
        # (A tree law may leave the joint limits on the closed plant: its safe output then.)
        assert passive or ctl.status["safe"] is None, f"{ctl.name}: safe output at t = {sim.t}"
        if passive:
            tau[passive] = 0.0
        elif ctl.loops == "closed":
            on_passive = max(on_passive, float(np.max(np.abs(np.delete(tau, ctl.actuated_indices)),
                                                      initial=0.0)))
        sim.step(tau)
        if each is not None:
            each(sim.t, sim.q)
    return on_passive


def ma_gains(cl, q, w: float):
    """Per-joint gains (model order) from the diagonal of M_a: ω²·M_a,ii and 2ω·M_a,ii on the
    actuated joints, 0 on the passive ones."""
    d = np.diag(cl.mass_matrix(q))
    kp, kd = np.zeros(cl.nv), np.zeros(cl.nv)
    kp[cl.actuated_indices] = w * w * d
    kd[cl.actuated_indices] = 2 * w * d
    return kp, kd


# ------------------------------------------------------------------------------------------
# Physics in the exact closed plant
# ------------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", ARMS)
def test_closed_pd_settles_at_its_set_point_and_the_tree_pd_does_not(name):
    m = load(name)
    cl = af.ClosedLoops(m)
    act = cl.actuated_indices
    target = pose(m, act, 0.3)
    q_start = cl.close(pose(m, act, 0.1))
    kp, kd = ma_gains(cl, q_start, 20.0)
    err = lambda q: float(np.max(np.abs(q[act] - target[act])))  # noqa: E731
    e0 = err(q_start)

    sim = plant(m, q_start)
    ctl = af.JointPd(m, target, kp, kd, loops="closed")
    assert ctl.loops == "closed" and ctl.actuated_indices == act and ctl.actuated == cl.actuated
    on_passive = run(sim, ctl, 4.0)
    e = err(sim.q)

    tree_sim = plant(m, q_start)
    tree = af.JointPd(m, target, kp, kd)
    assert tree.loops == "cut" and tree.actuated_indices == list(range(m.nv))
    run(tree_sim, tree, 4.0, passive=cl.passive_indices)
    es = err(tree_sim.q)
    print(f"\n{name}: PD + g error {e0:.2e} -> closed {e:.2e}, cut {es:.2e} after 4 s")
    record("closed laws in the exact plant", name, "PD + g set-point error, closed", e)
    record("closed laws in the exact plant", name, "PD + g set-point error, cut (neg.)", es)
    assert e0 > 0.05
    assert on_passive == 0.0, f"{name}: closed PD drove a passive joint ({on_passive})"
    assert e < 1e-6, f"{name}: closed PD error {e:.2e}"
    assert es > 1e-4 and es > 1e3 * max(e, 1e-9), f"{name}: the tree PD should miss ({es:.2e})"


@pytest.mark.parametrize("name", ARMS)
def test_closed_computed_torque_tracks_a_quintic(name):
    m = load(name)
    cl = af.ClosedLoops(m)
    act = cl.actuated_indices
    q_start, q_end = pose(m, act, 0.1), pose(m, act, 0.5)
    q0 = q_start.copy()
    q0[act] += 0.02  # start 0.02 rad (m) off the reference
    traj = af.JointQuintic(q_start, q_end, 1.2, t0=0.3)
    w = 50.0

    def track(loops, passive=()):
        sim = plant(m, cl.close(q0))
        ctl = af.ComputedTorque(m, traj, w * w, 2 * w, loops=loops)
        e = {"start": 0.0, "moving": 0.0, "final": 0.0}

        def each(t, q):
            qdes = traj.sample(t)[0]
            x = float(np.max(np.abs(q[act] - qdes[act])))
            if t < 0.002:
                e["start"] = x
            if 0.3 <= t < 1.5:
                e["moving"] = max(e["moving"], x)
            if t > 1.8:
                e["final"] = max(e["final"], x)

        try:
            run(sim, ctl, 2.0, passive=passive, each=each)
        except (ValueError, ArithmeticError) as exc:
            # Only the negative control may drive the plant to a singular state.
            assert passive, exc
            e["final"] = float("inf")
        return e

    e = track("closed")
    es = track("cut", passive=cl.passive_indices)
    travel = float(np.max(np.abs(q_end[act] - q_start[act])))
    print(f"\n{name}: computed torque error {e['start']:.1e} at start, <= {e['moving']:.2e} "
          f"while moving ({travel:.2f} travel), <= {e['final']:.2e} after; cut law: "
          f"{es['moving']:.2e} moving, {es['final']:.2e} after")
    record("closed laws in the exact plant", name, "computed torque final error, closed",
           e["final"])
    record("closed laws in the exact plant", name, "computed torque final error, cut (neg.)",
           es["final"])
    assert e["start"] > 0.01 and travel > 0.3
    assert e["moving"] < 1e-4, f"{name}: {e['moving']:.2e}"
    assert e["final"] < 1e-6, f"{name}: {e['final']:.2e}"
    assert es["final"] > 1e-4, f"{name}: the tree computed torque should miss ({es['final']:.2e})"


def test_closed_cartesian_impedance_yields_k_inverse_f_under_a_constant_tool_force():
    m = load("blender-mtm")
    cl = af.ClosedLoops(m)
    q0 = cl.close(pose(m, cl.actuated_indices, 0.2))
    tool = "WristRoll"
    x0 = m.body_placement(q0, tool)
    k = np.array([500.0, 500.0, 20.0, 0.0, 0.0, 0.0])
    f = np.array([0.5, 0.0, -0.5])
    expected = f / k[:3]  # K⁻¹F: 1 mm along x, 0 along y, 25 mm along z (the compliant axis)
    ps, pd = ma_gains(cl, q0, 10.0)

    def displacement(loops, passive=()):
        sim = plant(m, q0)
        # The external force at the tool origin, world axes, for the whole run.
        sim.add_disturbance(tool, np.r_[f, 0.0, 0.0, 0.0])
        # Exact Λ_a (no damped least squares): the posture torque is exactly in the null
        # space and the equilibrium is exactly K⁻¹F.
        ctl = af.CartesianImpedance(m, tool, af.CartesianHold(x0), k, mode="position",
                                    singularity_damping=0.0, posture=q0, posture_stiffness=ps,
                                    posture_damping=pd, loops=loops)
        run(sim, ctl, 4.0, passive=passive)
        return m.body_placement(sim.q, tool)[:3, 3] - x0[:3, 3]

    d = displacement("closed")
    ds = displacement("cut", passive=cl.passive_indices)
    err, err_s = float(np.max(np.abs(d - expected))), float(np.max(np.abs(ds - expected)))
    rel_z = abs(d[2] - expected[2]) / abs(expected[2])
    print(f"\nclosed: displacement {d} m, K⁻¹F {expected} m, error {err:.2e} m "
          f"(z {rel_z:.1e} relative); cut law: {ds}, error {err_s:.2e} m")
    record("closed laws in the exact plant", "blender-mtm", "K⁻¹F error (m), closed", err)
    record("closed laws in the exact plant", "blender-mtm", "K⁻¹F error (m), cut (neg.)", err_s)
    assert rel_z < 1e-2, f"compliant axis: {d[2]:.6f} m vs F/K = {expected[2]} m"
    assert err < 1e-6, f"closed: {err:.2e} m off K⁻¹F"
    assert err_s > 1e-4, f"the tree law should miss K⁻¹F ({err_s:.2e})"


# ------------------------------------------------------------------------------------------
# The Python controller equals the Rust one (the CLI's scenario runner)
# ------------------------------------------------------------------------------------------

MTM_Q = {"TopPanel-OutPitchShoulder": -0.3, "OutPitchShoulder-ArmParallel": 0.3,
         "ArmParallel-BottomArm": -0.3, "BottomArm-WristPlatform": 0.5,
         "WristPlatform-WristPitch": 0.4, "WristPitch-WristYaw": 0.2, "WristYaw-WristRoll": 0.3}
MTM_TO = {"TopPanel-OutPitchShoulder": -0.1, "OutPitchShoulder-ArmParallel": 0.5,
          "ArmParallel-BottomArm": -0.1, "BottomArm-WristPlatform": 0.7,
          "WristPlatform-WristPitch": 0.2, "WristPitch-WristYaw": 0.4, "WristYaw-WristRoll": 0.1}
QUINTIC = dict(start=0.05, duration=0.2)
DURATION = 0.3

def _mtm_gains():
    """Per-joint gains of the CLI runs from M_a at the initial pose (stable on the MTM's light
    wrist): joint PD / impedance at ω = 20 rad/s, the Cartesian posture at ω = 10 rad/s."""
    m = load("blender-mtm")
    cl = af.ClosedLoops(m)
    q = m.neutral()
    for j, v in MTM_Q.items():
        q[m.joint_index(j)] = v
    q = cl.close(q)
    kp, kd = ma_gains(cl, q, 20.0)
    ps, pd = ma_gains(cl, q, 10.0)
    return dict(kp=kp, kd=kd, ps=ps, pd=pd)


def _yaml_map(m, v) -> str:
    """Per-joint values as a YAML map by joint name (full precision)."""
    return "{" + ", ".join(f"{j}: {x!r}" for j, x in zip(m.joint_names, map(float, v))) + "}"


def _quintic(q0, q1):
    return af.JointQuintic(q0, q1, QUINTIC["duration"], t0=QUINTIC["start"])


# name: (controller YAML from (model, gains), joint trajectory "hold" | "quintic", the
# Python controller from (model, gains, q0, q1, x0, loops))
CLI_CASES = {
    "joint_pd": (
        lambda m, g: f"{{type: joint_pd, kp: {_yaml_map(m, g['kp'])}, kd: {_yaml_map(m, g['kd'])}}}",
        "hold",
        lambda m, g, q0, q1, x0, loops: af.JointPd(m, q0, g["kp"], g["kd"], loops=loops),
    ),
    "joint_pd_quintic": (
        lambda m, g: f"{{type: joint_pd, kp: {_yaml_map(m, g['kp'])}, kd: {_yaml_map(m, g['kd'])}}}",
        "quintic",
        lambda m, g, q0, q1, x0, loops: af.JointPd(m, _quintic(q0, q1), g["kp"], g["kd"],
                                                   loops=loops),
    ),
    "joint_impedance": (
        lambda m, g: (f"{{type: joint_impedance, stiffness: {_yaml_map(m, g['kp'])}, "
                      f"damping: {_yaml_map(m, g['kd'])}}}"),
        "quintic",
        lambda m, g, q0, q1, x0, loops: af.JointImpedance(m, _quintic(q0, q1), g["kp"], g["kd"],
                                                          loops=loops),
    ),
    "computed_torque": (
        lambda m, g: "{type: computed_torque, kp: 900, kd: 60}",
        "quintic",
        lambda m, g, q0, q1, x0, loops: af.ComputedTorque(m, _quintic(q0, q1), 900.0, 60.0,
                                                          loops=loops),
    ),
    "gravity_compensation": (
        lambda m, g: ("{type: gravity_compensation, friction: {viscous: 0.01, coulomb: 0.02, "
                      "epsilon: 0.05}}"),
        "hold",
        lambda m, g, q0, q1, x0, loops: af.GravityCompensation(m, 0.01, 0.02, 0.05,
                                                               loops=loops),
    ),
    "cartesian_impedance": (
        # The position task, as the shipped mtm_full_line_compliant_z.yaml: at these gains
        # the 6-D pose task drives this run's MTM tens of cm off its hold (|τ| ~ 1e4), a
        # poor state sequence to compare on.
        lambda m, g: ("{type: cartesian_impedance, mode: position, stiffness: {x: 500, y: 500, "
                      "z: 20, rx: 2, ry: 2, rz: 2}, damping_ratio: 0.8, singularity_damping: "
                      f"0.001, posture_stiffness: {_yaml_map(m, g['ps'])}, "
                      f"posture_damping: {_yaml_map(m, g['pd'])}}}"),
        "hold",
        lambda m, g, q0, q1, x0, loops: af.CartesianImpedance(
            m, "WristRoll", x0, [500, 500, 20, 2, 2, 2], mode="position", damping_ratio=0.8,
            singularity_damping=1e-3, posture=q0, posture_stiffness=g["ps"],
            posture_damping=g["pd"], loops=loops),
    ),
}


def _scenario(tmp_path, key: str, m, gains) -> dict:
    """Runs a `loops: closed` MTM scenario with the CLI (body damping, latency and a tool
    force on, so the states are those of a realistic run) and returns its log columns. The
    latency compensation is off: the logged efforts are then the bare law's on the logged
    states (with the predictor they are the law's on predicted states)."""
    controller, traj, _ = CLI_CASES[key]
    q = ", ".join(f"{j}: {v}" for j, v in MTM_Q.items())
    to = ", ".join(f"{j}: {v}" for j, v in MTM_TO.items())
    trajectory = ("" if traj == "hold" else
                  f"trajectory: {{type: joint_quintic, start: {QUINTIC['start']}, "
                  f"duration: {QUINTIC['duration']}, to: {{{to}}}}}\n")
    text = textwrap.dedent(f"""\
        name: {key}
        model: {harness.model_path('blender-mtm')}
        gravity: [0, 0, -9.81]
        loops: closed
        latency_compensation: off
        duration: {DURATION}
        dt: 0.001
        initial:
          q: {{{q}}}
        tool:
          body: WristRoll
        disturbances:
          - force: [0.3, -0.2, -0.4]
            start: 0.1
        plots: none
        """) + f"controller: {controller(m, gains)}\n" + trajectory
    path = tmp_path / f"{key}.yaml"
    path.write_text(text)
    out = tmp_path / key
    harness.run_cli("run", str(path), "--out", str(out), "--quiet")
    with open(out / "log.csv") as fh:
        header = fh.readline().strip().split(",")
    data = np.loadtxt(out / "log.csv", delimiter=",", skiprows=1, ndmin=2)
    return {h: data[:, i] for i, h in enumerate(header)}


@pytest.mark.parametrize("key", list(CLI_CASES))
def test_python_closed_law_equals_the_rust_controller(tmp_path, key):
    """Every logged (t, q, qd) of the Rust run replayed, in order, through the Python
    controller gives the logged effort τ; the tree law on the same states differs."""
    m = load("blender-mtm")
    cl = af.ClosedLoops(m)
    gains = _mtm_gains()
    log = _scenario(tmp_path, key, m, gains)
    names = m.joint_names
    t = log["t"]
    q = np.stack([log[f"q[{j}]"] for j in names], axis=1)
    qd = np.stack([log[f"qd[{j}]"] for j in names], axis=1)
    tau = np.stack([log[f"tau[{j}]"] for j in names], axis=1)
    assert len(t) == round(DURATION / DT) and np.all(log["safe"] == 0)
    q0 = q[0]
    q1 = q0.copy()
    for j, v in MTM_TO.items():
        q1[m.joint_index(j)] = v
    x0 = m.body_placement(q0, "WristRoll")
    # The run's hold pose is its tool pose at q0 (the logged x_des).
    assert np.max(np.abs(x0[:3, 3] - [log["x_des"][0], log["y_des"][0], log["z_des"][0]])) < 1e-12
    make = CLI_CASES[key][2]
    ctl, tree = make(m, gains, q0, q1, x0, "closed"), make(m, gains, q0, q1, x0, "cut")
    ours, theirs = np.empty_like(tau), np.empty_like(tau)
    for i in range(len(t)):
        ours[i] = ctl.update(q[i], qd[i], t[i])
        assert ctl.status["safe"] is None
        theirs[i] = tree.update(q[i], qd[i], t[i])
    err = float(np.max(np.abs(ours - tau)) / max(1.0, np.max(np.abs(tau))))
    tree_diff = float(np.max(np.abs(theirs - tau)))
    print(f"\n{key}: |Python − Rust| = {err:.1e} over {len(t)} steps (|τ| ≤ "
          f"{np.max(np.abs(tau)):.2f}); tree law differs by {tree_diff:.2e}")
    record("closed law vs the CLI's Rust controller", "blender-mtm", key, err)
    assert np.all(ours[:, cl.passive_indices] == 0.0)
    assert np.max(np.abs(tau[:, cl.actuated_indices])) > 1e-2, "a trivial run compares nothing"
    assert err <= 1e-12, f"{key}: the Python law differs from the Rust one by {err:.2e}"
    assert tree_diff > 1e-3, f"{key}: the tree law should differ ({tree_diff:.2e})"


# ------------------------------------------------------------------------------------------
# Bad input, a model without loops, out=
# ------------------------------------------------------------------------------------------


def _laws(m, loops, q=None):
    q = m.neutral() if q is None else q
    x0 = m.body_placement(q, m.body_names[-1])
    return [
        af.JointPd(m, q, 10.0, 1.0, loops=loops),
        af.JointImpedance(m, q, 10.0, 1.0, loops=loops),
        af.ComputedTorque(m, q, 100.0, 20.0, loops=loops),
        af.GravityCompensation(m, loops=loops),
        af.CartesianImpedance(m, m.body_names[-1], x0, 200.0, posture=q, posture_stiffness=1.0,
                              loops=loops),
    ]


def test_bad_input():
    m = load("blender-psm")
    n = m.nv
    q = m.neutral()
    for ctor in (af.JointPd, af.JointImpedance, af.ComputedTorque):
        with pytest.raises(ValueError, match="loops must be 'cut' or 'closed', got \"exact\""):
            ctor(m, q, 1.0, 0.1, loops="exact")
        with pytest.raises(ValueError, match=f"has {n - 1} entries, expected {n}"):
            ctor(m, q[:-1], 1.0, 0.1, loops="closed")
        with pytest.raises(ValueError, match=f"has 2 entries, expected {n}"):
            ctor(m, q, [1.0, 2.0], 0.1, loops="closed")
        with pytest.raises(ValueError, match="must be finite and non-negative"):
            ctor(m, q, -np.ones(n), 0.1, loops="closed")
        with pytest.raises(TypeError):
            ctor(m, q, 1.0, 0.1, loops=None)
    with pytest.raises(ValueError, match="loops must be 'cut' or 'closed', got \"Closed\""):
        af.GravityCompensation(m, loops="Closed")
    with pytest.raises(ValueError, match=f"has 3 entries, expected {n}"):
        af.GravityCompensation(m, viscous=[1.0, 2.0, 3.0], loops="closed")
    x0 = m.body_placement(q, "toolpitchlink")
    with pytest.raises(ValueError, match="loops must be 'cut' or 'closed', got \"\""):
        af.CartesianImpedance(m, "toolpitchlink", x0, 100.0, loops="")
    with pytest.raises(ValueError, match=f"has 4 entries, expected {n}"):
        af.CartesianImpedance(m, "toolpitchlink", x0, 100.0, posture=np.zeros(4), loops="closed")
    with pytest.raises(ValueError, match="stiffness has 5 entries, expected 6"):
        af.CartesianImpedance(m, "toolpitchlink", x0, np.ones(5), loops="closed")
    # Per update: wrong lengths, a wrong out=, NaN → safe output (Gᵀg, zero on passive).
    cl = af.ClosedLoops(m)
    qc = cl.close(pose(m, cl.actuated_indices, 0.2))
    g = cl.from_actuated(cl.commands_for(qc, cl.gravity(qc)))  # as AMBF commands
    for ctl in _laws(m, "closed", qc):
        with pytest.raises(ValueError, match=f"q has {n + 1} entries, expected {n}"):
            ctl.update(np.zeros(n + 1), np.zeros(n), 0.0)
        with pytest.raises(ValueError, match=f"qd has 1 entries, expected {n}"):
            ctl.update(qc, [0.0], 0.0)
        with pytest.raises(ValueError):
            ctl.update(qc, np.zeros(n), 0.0, out=np.zeros(n - 1))
        with pytest.raises(ValueError, match="wrench"):
            ctl.update(qc, np.zeros(n), 0.0, wrench=np.zeros(5))
        qd = np.zeros(n)
        qd[cl.actuated_indices[0]] = np.nan
        tau = ctl.update(qc, qd, 0.0)
        assert ctl.status["safe"] == "non_finite_state", ctl.name
        np.testing.assert_allclose(tau, g, rtol=0, atol=1e-12)
        assert np.any(np.abs(g) > 0.1) and np.all(tau[cl.passive_indices] == 0.0)
        # A NaN in an unmeasured passive entry is not an error: the closure ignores it.
        qn = qc.copy()
        qn[cl.passive_indices[0]] = np.nan
        tau = ctl.update(qn, np.zeros(n), 0.0)
        assert ctl.status["safe"] is None and np.all(np.isfinite(tau)), ctl.name


def test_hostile_input_does_not_crash_in_a_subprocess():
    code = textwrap.dedent(f"""
        import numpy as np, ambf_force as af
        m = af.Model.from_adf({str(harness.model_path('blender-mtm'))!r}, gravity=(0, 0, -9.81))
        q = m.neutral()
        x0 = m.body_placement(q, "WristRoll")
        ctls = [af.JointPd(m, q, 1.0, 0.1, loops="closed"),
                af.JointImpedance(m, q, 1.0, 0.1, loops="closed"),
                af.ComputedTorque(m, q, 1.0, 0.1, loops="closed"),
                af.GravityCompensation(m, loops="closed"),
                af.CartesianImpedance(m, "WristRoll", x0, 100.0, loops="closed")]
        bad = [None, 1, "x", [1, 2], np.zeros((2, 2)), np.zeros(0), np.full(m.nv, np.nan),
               [np.inf] * m.nv, np.full(m.nv, 1e300), np.full(m.nv, -1e300), {{"a": 1.0}}]
        n_err = 0
        for c in ctls:
            for b in bad:
                for args in ((b, b, 0.0), (b, q, 0.0), (q, b, 0.0), (q, q, float("nan"))):
                    try:
                        c.update(*args)
                    except (TypeError, ValueError, OverflowError):
                        n_err += 1
            for b in bad:
                try:
                    getattr(c, "set_target", lambda b: None)(b)
                except (TypeError, ValueError, OverflowError):
                    n_err += 1
        print("ok", n_err)
    """)
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       timeout=300)
    assert p.returncode == 0, p.stderr[-3000:]
    assert p.stdout.startswith("ok"), p.stdout


def test_model_without_loops_closed_is_the_tree_law():
    """KUKA (no closures): the Rust `::closed` constructors build the law with every joint
    actuated (G = I), so ``loops="closed"`` gives the tree law's efforts."""
    m = load("blender-kuka")
    rng = np.random.default_rng(7)
    q0 = rng.uniform(-0.5, 0.5, m.nv)
    closed, cut = _laws(m, "closed", q0), _laws(m, "cut", q0)
    worst = 0.0
    for a, b in zip(closed, cut):
        assert a.actuated_indices == b.actuated_indices == list(range(m.nv))
        for _ in range(5):
            q, qd = q0 + rng.uniform(-0.3, 0.3, m.nv), rng.uniform(-1, 1, m.nv)
            ta, tb = a.update(q, qd, 0.1), b.update(q, qd, 0.1)
            assert a.status["safe"] is None and b.status["safe"] is None
            assert np.max(np.abs(tb)) > 1e-2
            np.testing.assert_allclose(ta, tb, rtol=0, atol=1e-10 * max(1.0, np.max(np.abs(tb))))
            worst = max(worst, float(np.max(np.abs(ta - tb))))
    record("no-loop model: closed vs cut law", "blender-kuka", "max |Δτ|", worst)


@pytest.mark.parametrize("name", ARMS)
def test_out_setters_and_rebuilds_keep_the_closed_law(name):
    m = load(name)
    cl = af.ClosedLoops(m)
    act, pas = cl.actuated_indices, cl.passive_indices
    qc = cl.close(pose(m, act, 0.2))
    qd = np.zeros(m.nv)
    qd[act] = 0.1
    target = pose(m, act, 0.3)
    pd = af.JointPd(m, target, 5.0, 0.5, loops="closed")
    out = np.full(m.nv, 7.0)
    r = pd.update(qc, qd, 0.0, out=out)
    assert r is out and np.all(out[pas] == 0.0)
    # The closed PD: kp (q_d,a − q_a) + kd (q̇_d,a − q̇_a) + Gᵀ g, from the bound algorithms.
    # Sent as the commands whose generalized forces these are (AMBF's slider forces).
    expect = cl.from_actuated(cl.commands_for(
        qc, 5.0 * (target[act] - qc[act]) - 0.5 * qd[act] + cl.gravity(qc)))
    np.testing.assert_allclose(out, expect, rtol=0, atol=1e-10)
    # Passive gains are ignored: changing them changes nothing.
    kp = np.full(m.nv, 5.0)
    kp[pas] = 1e6
    pd.set_gains(kp, 0.5)
    assert pd.loops == "closed"
    np.testing.assert_allclose(pd.update(qc, qd, 0.0), expect, rtol=0, atol=1e-10)
    np.testing.assert_array_equal(pd.kp, kp)
    # A new target, the effort limit kept across the rebuild.
    pd.effort_limit = 0.5
    pd.set_target(qc)
    tau = pd.update(qc, np.zeros(m.nv), 0.0)
    g = cl.from_actuated(cl.commands_for(qc, cl.gravity(qc)))  # as AMBF commands
    np.testing.assert_allclose(tau, np.clip(g, -0.5, 0.5), rtol=0, atol=1e-10)
    assert pd.status["saturated"] == bool(np.any(np.abs(g) > 0.5))
    # Closed computed torque at rest on its target: the closed inverse dynamics at q̈_a = 0.
    ct = af.ComputedTorque(m, qc, 100.0, 20.0, loops="closed")
    np.testing.assert_allclose(ct.update(qc, np.zeros(m.nv), 0.0), g, rtol=0, atol=1e-10)
    # Closed gravity compensation equals ClosedGravityCompensation.
    np.testing.assert_array_equal(af.GravityCompensation(m, loops="closed").update(qc, qd, 0.0),
                                  af.ClosedGravityCompensation(m).update(qc, qd, 0.0))
