"""The Python package `ambf_force` (crates/interfaces/python) against the Rust core (the
`ambf-force dynamics --json` CLI) and against Pinocchio's Python bindings, at random states
on the five shipped models; plus the package's surface (names, orders, exports).

Bad input and memory checks are in test_bindings_errors.py.
"""

from __future__ import annotations

import json
import tempfile
from pathlib import Path

import numpy as np
import pytest

import harness

import ambf_force as af  # installed into .venv by scripts/setup_venv.sh

N_CLI_STATES = 12
TOL = 1e-9
TOL_CLI = 1e-12

# Max differences found, printed at the end of the session (quantity -> (model, error)).
REPORT: dict[str, dict[str, float]] = {}


def record(section: str, model: str, qty: str, err: float) -> None:
    key = f"{section}: {qty}"
    REPORT.setdefault(key, {})
    REPORT[key][model] = max(err, REPORT[key].get(model, 0.0))


class _ReportPlugin:
    """Prints REPORT in the terminal summary (registered once per session)."""

    def pytest_terminal_summary(self, terminalreporter):
        if not REPORT:
            return
        tr = terminalreporter
        tr.section("ambf_force bindings: max difference  max|a-b| / max(1, |b|)")
        models = harness.MODELS
        tr.write_line(f"{'quantity':<40}" + "".join(f"{m.replace('blender-', ''):>13}" for m in models))
        for key in sorted(REPORT):
            row = REPORT[key]
            tr.write_line(f"{key:<40}" + "".join(
                f"{row[m]:13.2e}" if m in row else f"{'-':>13}" for m in models))


@pytest.fixture(scope="session", autouse=True)
def _bindings_report(pytestconfig):
    if not pytestconfig.pluginmanager.has_plugin("ambf_force_bindings_report"):
        pytestconfig.pluginmanager.register(_ReportPlugin(), "ambf_force_bindings_report")
    yield


def load(name: str):
    return af.Model.from_adf(str(harness.model_path(name)), gravity=harness.GRAVITY)


def rel_err(a, b) -> float:
    return harness.elementwise_err(a, b)


def random_model_states(m, n: int, seed: int):
    """(q, qd, qdd, tau) in model order; q uniform in the limits (±π where unlimited)."""
    rng = np.random.default_rng(seed)
    lo = np.where(np.isfinite(m.lower) & (m.lower > -1e3), m.lower, -np.pi)
    hi = np.where(np.isfinite(m.upper) & (m.upper < 1e3), m.upper, np.pi)
    for _ in range(n):
        yield (rng.uniform(lo, hi), rng.uniform(-1, 1, m.nv), rng.uniform(-1, 1, m.nv),
               rng.uniform(-1, 1, m.nv))


# ------------------------------------------------------------------------------------------
# Surface
# ------------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", harness.MODELS)
def test_names_orders_and_exports(name):
    m = load(name)
    assert m.nv == len(m.joint_names) == len(m.joint_kinds) == len(m.lower) == len(m.upper)
    assert m.link_names[0] == "world" and len(m.link_names) == m.nv + 1
    assert len(m.parents) == m.nv + 1
    assert all(m.parents[i] < i for i in range(1, m.nv + 1))
    for k, j in enumerate(m.joint_names):
        assert m.joint_index(j) == k
    assert set(m.body_names) >= set(m.link_names[1:])
    np.testing.assert_array_equal(m.gravity_vector, harness.GRAVITY)
    # AMBF order round trip: every active tree joint keeps its value.
    x = np.arange(m.nv, dtype=float) + 1.0
    y = m.to_ambf_order(x, fill=np.nan)
    assert y.shape == (len(m.ambf_active_joints),)
    for k, jn in enumerate(m.ambf_active_joints):
        if jn in m.joint_names:
            assert y[k] == x[m.joint_index(jn)]
        else:  # a loop-closure joint
            assert np.isnan(y[k])
    back = m.from_ambf_order(y, fill=-1.0)
    for i, jn in enumerate(m.joint_names):
        assert back[i] == (x[i] if jn in m.ambf_active_joints else -1.0)
    text = m.inspect()
    assert "AMBF active joints" in text and all(j in text for j in m.joint_names)
    assert m.to_urdf().startswith("<?xml") and "<robot" in m.to_urdf("r")
    mj = m.to_mjcf()
    assert mj.startswith("<mujoco") and mj.count("type=\"hinge\"") + mj.count("type=\"slide\"") == m.nv
    assert len(m.loops) == mj.count("<connect ") + mj.count("<weld ") + mj.count("TODO")


def test_inspect_matches_cli():
    name = "blender-mtm"
    proc = harness.run_cli("inspect", harness.model_path(name), "--gravity", harness.GRAVITY_ARG)
    # The CLI may report more (it grows with the closed-loop work); every line of ours is
    # in it, in the same order.
    cli = proc.stdout.splitlines()
    pos = 0
    for line in load(name).inspect().splitlines():
        assert line in cli[pos:], f"inspect line not in the CLI's output: {line!r}"
        pos = cli.index(line, pos) + 1


def test_urdf_matches_cli(tmp_path):
    name = "blender-psm"
    out = tmp_path / "psm.urdf"
    harness.run_cli("export-urdf", harness.model_path(name), "--gravity", harness.GRAVITY_ARG,
                    "-o", out)
    ours = load(name).to_urdf()
    # Same tree, same numbers; the robot name may differ.
    strip = lambda s: [ln for ln in s.splitlines() if "<robot" not in ln]  # noqa: E731
    assert strip(ours) == strip(out.read_text())


# ------------------------------------------------------------------------------------------
# Bindings vs the Rust core through the CLI
# ------------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", harness.MODELS)
def test_dynamics_match_cli(name):
    m = load(name)
    for k, (q, qd, qdd, tau) in enumerate(random_model_states(m, N_CLI_STATES, 7 + harness.MODELS.index(name))):
        arr = lambda v: json.dumps([float(x) for x in v])  # noqa: E731
        proc = harness.run_cli("dynamics", harness.model_path(name), "--gravity",
                               harness.GRAVITY_ARG, "--q", arr(q), "--qd", arr(qd), "--qdd",
                               arr(qdd), "--tau", arr(tau), "--json")
        ref = json.loads(proc.stdout)
        assert ref["joints"] == m.joint_names
        for qty, ours in (("tau", m.rnea(q, qd, qdd)), ("g", m.gravity(q)),
                          ("M", m.crba(q)), ("qdd_aba", m.aba(q, qd, tau))):
            e = rel_err(ours, np.array(ref[qty]))
            record("vs CLI", name, qty, e)
            assert e <= TOL_CLI, f"{name} state {k}: {qty} differs from the CLI by {e:.2e}"


# ------------------------------------------------------------------------------------------
# Bindings vs Pinocchio's Python bindings
# ------------------------------------------------------------------------------------------


@pytest.fixture(scope="module", params=harness.MODELS)
def pin_case(request):
    import pinocchio as pin

    name = request.param
    m = load(name)
    with tempfile.TemporaryDirectory() as d:
        urdf = Path(d) / f"{name}.urdf"
        urdf.write_text(m.to_urdf())
        pm = harness.load_pinocchio(urdf)
    return name, m, pm, pin


def _pin_state(pm, m, q, qd, qdd, tau):
    st = {key: dict(zip(m.joint_names, map(float, v)))
          for key, v in (("q", q), ("qd", qd), ("qdd", qdd), ("tau", tau))}
    return harness.to_pin_vectors(pm, st)


def test_algorithms_match_pinocchio(pin_case):
    name, m, pm, pin = pin_case
    jids = [pm.getJointId(n) for n in m.joint_names]
    perm = np.array([pm.joints[j].idx_v for j in jids])
    P = np.ix_(perm, perm)
    bodies = list(m.body_names)
    fids = {b: pm.getFrameId(harness.body_frame_name(b, pm)) for b in bodies}
    # One extra frame per body at a random point of it (for point Jacobians and J̇q̇).
    rng = np.random.default_rng(5)
    points = {b: rng.uniform(-0.1, 0.1, 3) for b in bodies}
    pts = {}
    for b in bodies:
        f = pm.frames[fids[b]]
        pts[b] = pm.addFrame(pin.Frame(f"pt_{b}", f.parentJoint, f.placement
                                       * pin.SE3(np.eye(3), points[b]), pin.FrameType.OP_FRAME))
    pd = pm.createData()
    errs: dict[str, float] = {}

    def cmp(qty, ours, ref):
        errs[qty] = max(errs.get(qty, 0.0), rel_err(ours, ref))

    frames = (("local", pin.LOCAL), ("world", pin.WORLD),
              ("local_world_aligned", pin.LOCAL_WORLD_ALIGNED))
    for q, qd, qdd, tau in random_model_states(m, harness.N_STATES, 11):
        pq, pv, pa, ptau = _pin_state(pm, m, q, qd, qdd, tau)
        cmp("rnea", m.rnea(q, qd, qdd), pin.rnea(pm, pd, pq, pv, pa)[perm])
        cmp("gravity", m.gravity(q), pin.computeGeneralizedGravity(pm, pd, pq)[perm])
        cmp("nle", m.nle(q, qd), pin.nonLinearEffects(pm, pd, pq, pv)[perm])
        M = pin.crba(pm, pd, pq).copy()
        M = np.triu(M) + np.triu(M, 1).T
        cmp("crba", m.crba(q), M[P])
        cmp("aba", m.aba(q, qd, tau), pin.aba(pm, pd, pq, pv, ptau)[perm])
        # The joint-torque regressor: rows and the ten-column blocks in model order.
        cols = np.concatenate([np.arange(10 * (j - 1), 10 * j) for j in jids])
        Y = m.joint_torque_regressor(q, qd, qdd)
        cmp("regressor", Y, pin.computeJointTorqueRegressor(pm, pd, pq, pv, pa)[np.ix_(perm, cols)])
        cmp("regressor_times_parameters", Y @ m.parameters(), m.rnea(q, qd, qdd))
        # C(q, q̇) is not unique (ours: Ṁ − 2C skew, like Pinocchio's, but another split):
        # compare C q̇ = h − g, and the skew property through Ṁ = C + Cᵀ.
        C = m.coriolis(q, qd)
        cmp("coriolis C qd", C @ qd, (pin.nonLinearEffects(pm, pd, pq, pv)
                                      - pin.computeGeneralizedGravity(pm, pd, pq))[perm])
        pin.computeCoriolisMatrix(pm, pd, pq, pv)
        Cp = pd.C.copy()[P]
        cmp("coriolis C + C^T (= Mdot)", C + C.T, Cp + Cp.T)
        # Kinematics: link placements (joint frames) and body frames.
        pin.forwardKinematics(pm, pd, pq, pv, 0 * pv)
        pin.updateFramePlacements(pm, pd)
        oMi = m.fk(q)
        cmp("fk links", oMi[1:], np.array([pd.oMi[j].homogeneous for j in jids]))
        bp = m.body_placements(q)
        cmp("fk bodies", np.array([bp[b] for b in bodies]),
            np.array([pd.oMf[fids[b]].homogeneous for b in bodies]))
        # Jacobians, J̇q̇ and Λ of one random body (and a point on it).
        b = bodies[rng.integers(len(bodies))]
        pin.computeJointJacobians(pm, pd, pq)
        pin.updateFramePlacements(pm, pd)
        for fname, rf in frames:
            J = pin.getFrameJacobian(pm, pd, fids[b], rf)[:, perm]
            cmp(f"jacobian {fname}", m.frame_jacobian(q, b, frame=fname), J)
        point, fpt, pd2 = points[b], pts[b], pd
        Jp = pin.getFrameJacobian(pm, pd2, fpt, pin.LOCAL_WORLD_ALIGNED)[:, perm]
        cmp("jacobian point lwa", m.frame_jacobian(q, b, point=point,
                                                   frame="local_world_aligned"), Jp)
        pin.forwardKinematics(pm, pd2, pq, pv, 0 * pv)
        pin.updateFramePlacements(pm, pd2)
        cmp("jdot_qd local", m.jdot_qd(q, qd, b, point=point, frame="local"),
            pin.getFrameAcceleration(pm, pd2, fpt, pin.LOCAL).vector)
        cmp("jdot_qd world", m.jdot_qd(q, qd, b, point=point, frame="world"),
            pin.getFrameAcceleration(pm, pd2, fpt, pin.WORLD).vector)
        cmp("jdot_qd lwa", m.jdot_qd(q, qd, b, point=point, frame="local_world_aligned"),
            pin.getFrameClassicalAcceleration(pm, pd2, fpt, pin.LOCAL_WORLD_ALIGNED).vector)
        # Λ of the point's position (3 rows) when 6 rows are singular for this arm.
        Minv = np.linalg.inv(M[P])
        lam_inv = Jp @ Minv @ Jp.T
        if np.linalg.cond(lam_inv) < 1e8:
            cmp("task_space_inertia", m.task_space_inertia(q, b, point=point),
                np.linalg.inv(lam_inv))
    for qty, e in errs.items():
        record("vs Pinocchio", name, qty, e)
    bad = {k: v for k, v in errs.items() if v > TOL}
    assert not bad, f"{name}: bindings vs Pinocchio above {TOL:.0e}: {bad}"


def test_out_arguments_and_aliasing():
    m = load("blender-kuka")
    q, qd, qdd, tau = next(random_model_states(m, 1, 3))
    out = np.empty(m.nv)
    r = m.rnea(q, qd, qdd, out=out)
    assert r is out
    np.testing.assert_array_equal(out, m.rnea(q, qd, qdd))
    M = np.empty((m.nv, m.nv))
    assert m.crba(q, out=M) is M
    np.testing.assert_array_equal(M, m.crba(q))
    J = np.empty((6, m.nv))
    assert m.frame_jacobian(q, "link7", out=J) is J
    F = np.empty((m.nv + 1, 4, 4))
    assert m.fk(q, out=F) is F
    # out may alias an input: inputs are copied first.
    g_ref = m.gravity(q)
    qq = q.copy()
    m.gravity(qq, out=qq)
    np.testing.assert_array_equal(qq, g_ref)
    # Non-contiguous inputs and lists are accepted.
    q2 = np.zeros(2 * m.nv)
    q2[::2] = q
    np.testing.assert_array_equal(m.gravity(q2[::2]), g_ref)
    np.testing.assert_array_equal(m.gravity(list(q)), g_ref)


def test_simulator_and_controllers_consistent():
    m = load("blender-kuka")
    q0 = np.array([0.3, 0.5, -0.2, -1.0, 0.4, 0.6, 0.1])
    # Ideal simulator + gravity compensation: stays put.
    sim = af.Simulator(m, dt=0.001, ideal=True, q0=q0)
    gc = af.GravityCompensation(m)
    for _ in range(500):
        sim.step(gc.update(sim.q, sim.qd, sim.t))
    assert abs(sim.t - 0.5) < 1e-12
    assert np.max(np.abs(sim.q - q0)) < 1e-9
    # Computed torque along a quintic (AMBF semantics: damping, 1-step latency): reaches it.
    q1 = q0 + 0.2
    traj = af.JointQuintic(q0, q1, duration=0.5)
    ct = af.ComputedTorque(m, traj, kp=400.0, kd=40.0)
    sim = af.Simulator(m, q0=q0)
    for _ in range(1500):
        sim.step(ct.update(sim.q, sim.qd, sim.t))
    assert np.max(np.abs(sim.q - q1)) < 5e-3
    # Joint PD: the law, gains settable.
    pd = af.JointPd(m, traj, kp=2.0, kd=0.1)
    qt, qdt, _ = traj.sample(0.25)
    q, qd = q0 + 0.05, np.full(7, 0.1)
    np.testing.assert_allclose(pd.update(q, qd, 0.25),
                               2.0 * (qt - q) + 0.1 * (qdt - qd) + m.gravity(q), atol=1e-12)
    pd.set_gains(kp=np.full(m.nv, 3.0), kd=0.2)
    np.testing.assert_array_equal(pd.kp, 3.0)
    np.testing.assert_array_equal(pd.kd, 0.2)
    pd.set_target(q1)
    np.testing.assert_allclose(pd.update(q1, np.zeros(7), 9.0), m.gravity(q1), atol=1e-12)
    # Computed torque and impedance give RNEA at the target when on it.
    ct = af.ComputedTorque(m, q1, kp=100.0, kd=20.0)
    np.testing.assert_allclose(ct.update(q1, np.zeros(7), 0.0), m.gravity(q1), atol=1e-12)
    # Cartesian impedance holding the current pose: zero error -> g(q) at rest.
    pose = m.body_placement(q0, "link7")
    ci = af.CartesianImpedance(m, "link7", pose, stiffness=[500, 500, 500, 50, 50, 50])
    np.testing.assert_allclose(ci.update(q0, np.zeros(7), 0.0), m.gravity(q0), atol=1e-9)
    ci.stiffness = 100.0
    np.testing.assert_array_equal(ci.stiffness, 100.0)
    # The safety layer: NaN state -> safe output, flagged.
    tau = gc.update(np.full(7, np.nan), np.zeros(7), 0.0)
    assert gc.status["safe"] == "non_finite_state" and np.all(tau == 0.0)
    gc.effort_limit = 0.5
    tau = gc.update(q0, np.zeros(7), 0.0)
    assert np.max(np.abs(tau)) <= 0.5 and gc.status["saturated"]


def test_solve_ik_reaches_fk_pose():
    m = load("blender-kuka")
    q_true = np.array([0.3, 0.5, -0.2, -1.0, 0.4, 0.6, 0.1])
    target = m.body_placement(q_true, "link7")
    r = af.solve_ik(m, "link7", target, q_true + 0.1)
    assert r["converged"], r
    np.testing.assert_allclose(m.body_placement(r["q"], "link7"), target, atol=1e-7)


def test_type_stub_matches_the_module():
    """ambf_force.pyi (shipped in the wheel) names every public class, method and
    property of the extension, and nothing that does not exist."""
    import ast
    import inspect

    stub = harness.REPO / "crates" / "interfaces" / "python" / "ambf_force.pyi"
    tree = ast.parse(stub.read_text())
    installed = Path(af.__file__).with_name("__init__.pyi")
    assert installed.exists(), "the wheel does not ship the type stub"
    assert installed.read_text() == stub.read_text(), "installed stub is stale"
    classes = {n.name: n for n in tree.body if isinstance(n, ast.ClassDef)}
    funcs = {n.name for n in tree.body if isinstance(n, ast.FunctionDef)}
    public = {k: v for k, v in vars(af).items() if not k.startswith("_")}
    for name, obj in public.items():
        if inspect.isclass(obj):
            assert name in classes, f"class {name} missing from the stub"
            members = set()
            node = classes[name]
            bases = [b.id for b in node.bases if isinstance(b, ast.Name)]
            for n in [node] + [classes[b] for b in bases if b in classes]:
                for item in n.body:
                    if isinstance(item, ast.FunctionDef):
                        members.add(item.name)
                    elif isinstance(item, ast.AnnAssign) and isinstance(item.target, ast.Name):
                        members.add(item.target.id)
            actual = {k for k in dir(obj) if not k.startswith("_")}
            assert actual == members - {"__init__"}, (
                f"{name}: in the module only {sorted(actual - members)}, "
                f"in the stub only {sorted(members - actual - {'__init__'})}")
        elif callable(obj):
            assert name in funcs, f"function {name} missing from the stub"
    # The stub's TypedDicts describe the dicts the module returns; they are not classes of it.
    typed_dicts = {n for n, node in classes.items()
                   if any(isinstance(b, ast.Name) and b.id == "TypedDict" for b in node.bases)}
    assert {"Status", "ScenarioSteady", "LatencyMarginInfo"} <= typed_dicts
    for name in classes:
        if not name.startswith("_") and name not in typed_dicts:
            assert name in public, f"the stub names {name}, which the module lacks"


def test_gravity_compensation_for_ambfs_solver():
    """ambf_solver_iterations: the efforts that hold the KUKA still in AMBF's Bullet world.
    With a converged solver (200 iterations) they are g(q) (the model's RNEA); with AMBF's 10
    they differ by a few tenths of a percent (link2-link3 -0.26 %, measured); out-of-range
    counts are refused."""
    m = load("blender-kuka")
    q = np.array([0.3, -0.5, 0.2, 0.8, -0.3, 0.4, 0.1])
    qd = np.zeros(7)
    g = m.gravity(q)
    converged = af.GravityCompensation(m, ambf_solver_iterations=200).update(q, qd, 0.0)
    np.testing.assert_allclose(converged, g, rtol=0, atol=1e-9 * np.max(np.abs(g)))
    default = af.GravityCompensation(m, ambf_solver_iterations=10).update(q, qd, 0.0)
    assert (default[2] - g[2]) / abs(g[2]) < -1e-3
    for bad in (0, 10**9):
        with pytest.raises(ValueError):
            af.GravityCompensation(m, ambf_solver_iterations=bad)


def test_bullet_plant_reproduces_ambfs_creep_and_the_solver_aware_hold():
    """BulletPlant: AMBF's own step restated, driven as in lock-step from AMBF's reset. On the
    full MTM from its file pose the exact closed-model gravity torques let it creep 3.7e-2 rad
    in 2 s (AMBF itself, same protocol: 3.7e-2), still 1.9e-2 over the second second; with the
    holding efforts of AMBF's solver the arm settles after the reset's unforced first step
    (1.0e-3 over the second second; measured). A bad iteration count is refused."""
    m = load("blender-mtm")
    total, late = {}, {}
    for iterations in (None, 10):
        law = af.GravityCompensation(m, loops="closed", ambf_solver_iterations=iterations)
        plant = af.BulletPlant(m)
        plant.hold(law.update(plant.q, plant.qd, plant.t))
        qs = []
        for _ in range(2000):
            plant.step(law.update(plant.q, plant.qd, plant.t))
            qs.append(plant.q.copy())
        qs = np.array(qs)
        total[iterations] = float(np.max(np.abs(qs - qs[0])))
        late[iterations] = float(np.max(np.abs(qs[1000:] - qs[999])))
    assert abs(plant.t - 2.001) < 1e-9
    assert 3e-2 < total[None] < 4.5e-2, total
    assert late[10] < 0.1 * late[None], late
    with pytest.raises(ValueError):
        af.BulletPlant(m, solver_iterations=0)
