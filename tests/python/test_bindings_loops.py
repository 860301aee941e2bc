"""The closed-loop (actuated-coordinate) algorithms of the `ambf_force` package
(`ClosedLoops`, `ClosedGravityCompensation`, the simulator's loop modes) on the full MTM, PSM
and ECM:

- against the Rust core run as a separate process (`ambf-force dynamics --closed --json`),
  at random closed poses, to 1e-12;
- against references that do not use the closed-loop code: finite differences along the
  constraint manifold (of the potential energy for the gravity torques, of the closed
  configuration for G and for the acceleration offset c), Pinocchio's tree dynamics of the
  exported URDF projected with the finite-difference G, the tree kinetic energy, and the
  identities K G = 0 and forward(inverse) = identity;
- bad input, a model without loops, a 1e6-call loop without memory growth, and the
  simulator holding each arm with closed gravity compensation (exact and soft loops) while
  the uncompensated arm falls.
"""

from __future__ import annotations

import gc
import json
import subprocess
import sys
import tempfile
import textwrap
from pathlib import Path

import numpy as np
import pytest

import harness
from test_bindings import load, record
from test_bindings_errors import MEMORY_MAX_GROWTH_KIB, _rss_kib

import ambf_force as af

LOOP_MODELS = ["blender-mtm", "blender-psm", "blender-ecm"]
N_POSES = 20
TOL_CLI = 1e-12
TOL_FD = 1e-6


def closed_poses(m, cl, n: int, seed: int):
    """n closed configurations: actuated joints uniform in the middle 80 % of their range
    (±π where unlimited), passive ones closed from the neutral pose. Yields
    (q_closed, qd, qdd, tau) with qd, qdd, tau uniform in [-1, 1] (model order)."""
    rng = np.random.default_rng(seed)
    lo = np.where(np.isfinite(m.lower) & (m.lower > -1e3), m.lower, -np.pi)
    hi = np.where(np.isfinite(m.upper) & (m.upper < 1e3), m.upper, np.pi)
    mid, half = 0.5 * (lo + hi), 0.4 * (hi - lo)
    act = cl.actuated_indices
    found = tries = 0
    while found < n:
        tries += 1
        assert tries <= 5 * n, f"only {found} of {tries} random poses could be closed"
        q = m.neutral()
        q[act] = rng.uniform(mid[act] - half[act], mid[act] + half[act])
        try:
            qc = cl.close(q)
        except ValueError:
            continue
        found += 1
        yield qc, rng.uniform(-1, 1, m.nv), rng.uniform(-1, 1, m.nv), rng.uniform(-1, 1, m.nv)


def normwise(a, b) -> float:
    """max|a - b| / max|b| (absolute when b is all zero)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    den = np.max(np.abs(b)) if b.size else 0.0
    return float(np.max(np.abs(a - b)) / (den if den > 0 else 1.0)) if a.size else 0.0


@pytest.fixture(scope="module", params=LOOP_MODELS)
def case(request):
    name = request.param
    m = load(name)
    cl = af.ClosedLoops(m)
    poses = list(closed_poses(m, cl, N_POSES, 101 + LOOP_MODELS.index(name)))
    return name, m, cl, poses


def test_surface(case):
    name, m, cl, poses = case
    assert cl.nv == m.nv and cl.model.nv == m.nv
    assert cl.loops == [l["name"] for l in m.loops] and len(cl.loops) > 0
    assert sorted(cl.actuated_indices + cl.passive_indices) == list(range(m.nv))
    assert cl.actuated == [m.joint_names[k] for k in cl.actuated_indices]
    assert cl.passive == [m.joint_names[k] for k in cl.passive_indices]
    assert cl.na == len(cl.actuated) > 0 and len(cl.passive) > 0
    m1, m2 = cl.rows
    q = poses[0][0]
    phi, K = cl.constraints(q)
    assert phi.shape == (m1 + m2,) and K.shape == (m1 + m2, m.nv)
    # The default actuated set is a proper one: the mechanism has na degrees of freedom.
    for q, *_ in poses:
        assert m.nv - cl.rank(q) == cl.na, f"{name}: rank {cl.rank(q)}, nv {m.nv}, na {cl.na}"
    # Names or indices give the same view.
    cl2 = af.ClosedLoops(m, actuated=cl.actuated)
    cl3 = af.ClosedLoops(m, actuated=cl.actuated_indices)
    assert cl2.actuated_indices == cl3.actuated_indices == cl.actuated_indices
    # Conversions between model order and actuated order.
    x = np.arange(m.nv, dtype=float)
    xa = cl.to_actuated(x)
    np.testing.assert_array_equal(xa, x[cl.actuated_indices])
    back = cl.from_actuated(xa, fill=-1.0)
    np.testing.assert_array_equal(back[cl.actuated_indices], xa)
    np.testing.assert_array_equal(back[cl.passive_indices], -1.0)


def test_close(case):
    name, m, cl, poses = case
    for q, *_ in poses:
        r = cl.residual(q)
        assert r < 1e-12, f"{name}: closed pose has residual {r:.2e}"
    # close keeps the actuated entries, solves the passive ones, reports it.
    q = m.neutral()
    q[cl.actuated_indices] = poses[0][0][cl.actuated_indices]
    out = np.empty(m.nv)
    qc = cl.close(q, out=out)
    assert qc is out
    np.testing.assert_array_equal(qc[cl.actuated_indices], q[cl.actuated_indices])
    rep = cl.last_report
    assert rep["converged"] and rep["pivot_residual"] < 1e-12 and rep["iterations"] >= 1
    assert np.isfinite(rep["secondary_residual"])
    # Closing a closed q changes it by no more than the tolerance allows.
    assert np.max(np.abs(cl.close(qc) - qc)) < 1e-10


def _cli_closed(name, q, qd, qdd, tau) -> dict:
    arr = lambda v: json.dumps([float(x) for x in v])  # noqa: E731
    proc = harness.run_cli("dynamics", harness.model_path(name), "--closed", "--json",
                           "--gravity", harness.GRAVITY_ARG, "--q", arr(q), "--qd", arr(qd),
                           "--qdd", arr(qdd), "--tau", arr(tau))
    return json.loads(proc.stdout)


def test_matches_cli(case):
    """Same closed q into the CLI (which re-closes it): every quantity equal to 1e-12."""
    name, m, cl, poses = case
    errs: dict[str, float] = {}
    for k, (q, qd, qdd, tau) in enumerate(poses):
        ref = _cli_closed(name, q, qd, qdd, tau)
        assert ref["joints"] == cl.actuated and ref["loops"] == cl.loops
        assert sorted(ref["passive"]) == sorted(cl.passive)
        assert ref["closure_residual"] < 1e-12
        qc = np.array([ref["q"][j] for j in m.joint_names])
        qd_a, qdd_a, tau_a = cl.to_actuated(qd), cl.to_actuated(qdd), cl.to_actuated(tau)
        ours = {
            "q (closed)": q,
            "tau": cl.inverse_dynamics(qc, qd_a, qdd_a),
            "g": cl.gravity(qc),
            "M": cl.mass_matrix(qc),
            "qdd_fd": cl.forward_dynamics(qc, qd_a, tau_a),
        }
        refs = {"q (closed)": qc, "tau": ref["tau"], "g": ref["g"], "M": ref["M"],
                "qdd_fd": ref["qdd_fd"]}
        for qty, a in ours.items():
            e = harness.elementwise_err(a, np.array(refs[qty]))
            errs[qty] = max(errs.get(qty, 0.0), e)
            assert e <= TOL_CLI, f"{name} pose {k}: {qty} differs from the CLI by {e:.2e}"
    for qty, e in errs.items():
        record("closed vs CLI", name, qty, e)


# Finite differences divide closure errors by h or h²: close them tighter than the default.
FD_CLOSE = dict(tol=1e-14, max_iter=100)


def _close_at(cl, q, i, h):
    """The closed configuration with actuated coordinate i moved by h (from q's passives)."""
    qq = q.copy()
    qq[cl.actuated_indices[i]] += h
    return cl.close(qq, **FD_CLOSE)


def test_gravity_and_velocity_map_match_finite_differences(case):
    """u_g = ∂V/∂q_a along the loops, and G = ∂q/∂q_a, by 5-point central differences of
    closed configurations (V: the Model's potential energy, which knows nothing of loops)."""
    name, m, cl, poses = case
    h = 1e-4
    e_g = e_G = 0.0
    for q, *_ in poses:
        u = cl.gravity(q)
        G = cl.velocity_map(q)
        fd_u = np.empty(cl.na)
        fd_G = np.empty((m.nv, cl.na))
        for i in range(cl.na):
            qs = [_close_at(cl, q, i, s * h) for s in (2, 1, -1, -2)]
            V = [m.potential_energy(x) for x in qs]
            fd_u[i] = (-V[0] + 8 * V[1] - 8 * V[2] + V[3]) / (12 * h)
            fd_G[:, i] = (-qs[0] + 8 * qs[1] - 8 * qs[2] + qs[3]) / (12 * h)
        e_g = max(e_g, normwise(u, fd_u))
        e_G = max(e_G, normwise(G, fd_G))
    record("closed vs FD", name, "gravity = dV/dq_a", e_g)
    record("closed vs FD", name, "velocity map G", e_G)
    assert e_g <= TOL_FD, f"{name}: closed gravity vs FD of V: {e_g:.2e}"
    assert e_G <= TOL_FD, f"{name}: G vs FD of the closure: {e_G:.2e}"


def test_motion_offset_matches_finite_differences(case):
    """Along the closed path with q_a(t) = q_a + t qd_a: q̇(0) = G qd_a and q̈(0) = c."""
    name, m, cl, poses = case
    h = 1e-2  # 5-point stencils: truncation O(h⁴)
    e_v = e_c = 0.0
    for q, qd, *_ in poses[:8]:
        qd_a = cl.to_actuated(qd)
        v, c = cl.motion(q, qd_a)
        np.testing.assert_array_equal(c[cl.actuated_indices], 0.0)
        path = {}
        for s in (-2, -1, 0, 1, 2):
            qq = q.copy()
            qq[cl.actuated_indices] += s * h * qd_a
            path[s] = cl.close(qq, **FD_CLOSE)
        fd_v = (-path[2] + 8 * path[1] - 8 * path[-1] + path[-2]) / (12 * h)
        fd_c = (-path[2] + 16 * path[1] - 30 * path[0] + 16 * path[-1] - path[-2]) / (12 * h * h)
        e_v = max(e_v, normwise(v, fd_v))
        # c ~ (curvature of the loops) · |q̇|² can nearly vanish at some poses (parallelograms):
        # relative to max(|c|, 1e-2 |q̇_a|²) so that FD noise (~1e-10) does not dominate.
        scale = max(np.max(np.abs(fd_c)), 1e-2 * np.max(np.abs(qd_a)) ** 2)
        e_c = max(e_c, float(np.max(np.abs(c - fd_c))) / scale)
    record("closed vs FD", name, "motion qd = G qd_a", e_v)
    record("closed vs FD", name, "motion offset c", e_c)
    assert e_v <= TOL_FD, f"{name}: qd vs FD: {e_v:.2e}"
    assert e_c <= TOL_FD, f"{name}: c vs FD: {e_c:.2e}"


def test_identities(case):
    """K G = 0 (primary rows), G identity on the actuated rows, M_a symmetric positive
    definite with ½ qd_aᵀ M_a qd_a the tree kinetic energy, forward(inverse) = identity, and
    gravity = inverse dynamics at rest."""
    name, m, cl, poses = case
    m1, _ = cl.rows
    e_kg = e_rt = e_ke = 0.0
    for q, qd, qdd, _ in poses:
        G = cl.velocity_map(q)
        _, K = cl.constraints(q)
        np.testing.assert_array_equal(G[cl.actuated_indices], np.eye(cl.na))
        e_kg = max(e_kg, np.max(np.abs(K[:m1] @ G)) / max(1.0, np.max(np.abs(K[:m1]))))
        Ma = cl.mass_matrix(q)
        np.testing.assert_array_equal(Ma, Ma.T)
        assert np.min(np.linalg.eigvalsh(Ma)) > 0
        qd_a, qdd_a = cl.to_actuated(qd), cl.to_actuated(qdd)
        e_ke = max(e_ke, abs(0.5 * qd_a @ Ma @ qd_a - m.kinetic_energy(q, G @ qd_a))
                   / max(1e-12, m.kinetic_energy(q, G @ qd_a)))
        tau_a = cl.inverse_dynamics(q, qd_a, qdd_a)
        e_rt = max(e_rt, harness.elementwise_err(cl.forward_dynamics(q, qd_a, tau_a), qdd_a))
        zero = np.zeros(cl.na)
        np.testing.assert_allclose(cl.inverse_dynamics(q, zero, zero), cl.gravity(q),
                                   rtol=0, atol=1e-12)
        np.testing.assert_allclose(cl.gravity(q), G.T @ m.gravity(q), rtol=0, atol=1e-12)
    record("closed identities", name, "|K1 G|", e_kg)
    record("closed identities", name, "kinetic energy", e_ke)
    record("closed identities", name, "forward(inverse)", e_rt)
    assert e_kg < 1e-12, f"{name}: K G = {e_kg:.2e}"
    assert e_ke < 1e-12, f"{name}: kinetic energy {e_ke:.2e}"
    assert e_rt < 1e-9, f"{name}: forward(inverse) {e_rt:.2e}"


def test_projected_pinocchio_dynamics(case):
    """Gᵀ g and Gᵀ M G with Pinocchio's tree g and M (exported URDF) and the
    finite-difference G: no ambf-force dynamics in the reference."""
    pin = pytest.importorskip("pinocchio")
    name, m, cl, poses = case
    with tempfile.TemporaryDirectory() as d:
        urdf = Path(d) / f"{name}.urdf"
        urdf.write_text(m.to_urdf())
        pm = harness.load_pinocchio(urdf)
    pd = pm.createData()
    perm = np.array([pm.joints[pm.getJointId(n)].idx_v for n in m.joint_names])
    h = 1e-4
    e_g = e_m = 0.0
    for q, qd, qdd, tau in poses[:8]:
        st = {key: dict(zip(m.joint_names, map(float, v)))
              for key, v in (("q", q), ("qd", qd), ("qdd", qdd), ("tau", tau))}
        pq, *_ = harness.to_pin_vectors(pm, st)
        g_pin = pin.computeGeneralizedGravity(pm, pd, pq)[perm]
        M_pin = pin.crba(pm, pd, pq).copy()
        M_pin = (np.triu(M_pin) + np.triu(M_pin, 1).T)[np.ix_(perm, perm)]
        G_fd = np.empty((m.nv, cl.na))
        for i in range(cl.na):
            qs = [_close_at(cl, q, i, s * h) for s in (2, 1, -1, -2)]
            G_fd[:, i] = (-qs[0] + 8 * qs[1] - 8 * qs[2] + qs[3]) / (12 * h)
        e_g = max(e_g, normwise(cl.gravity(q), G_fd.T @ g_pin))
        e_m = max(e_m, normwise(cl.mass_matrix(q), G_fd.T @ M_pin @ G_fd))
    record("closed vs Pinocchio+FD", name, "gravity", e_g)
    record("closed vs Pinocchio+FD", name, "mass matrix", e_m)
    assert e_g <= TOL_FD and e_m <= TOL_FD, f"{name}: gravity {e_g:.2e}, M_a {e_m:.2e}"


def test_out_arguments(case):
    name, m, cl, poses = case
    q, qd, qdd, _ = poses[1]
    na = cl.na
    qd_a, qdd_a = cl.to_actuated(qd), cl.to_actuated(qdd)
    for f, args, shape in ((cl.gravity, (q,), (na,)), (cl.velocity_map, (q,), (m.nv, na)),
                           (cl.mass_matrix, (q,), (na, na)),
                           (cl.inverse_dynamics, (q, qd_a, qdd_a), (na,)),
                           (cl.forward_dynamics, (q, qd_a, qdd_a), (na,)),
                           (cl.to_actuated, (q,), (na,)), (cl.from_actuated, (qd_a,), (m.nv,))):
        out = np.full(shape, np.nan)
        assert f(*args, out=out) is out
        np.testing.assert_array_equal(out, f(*args))
        with pytest.raises(ValueError, match="out must have shape"):
            f(*args, out=np.empty(shape[:-1] + (shape[-1] + 1,)))
    # Lists are accepted as inputs, and out may alias an input.
    np.testing.assert_array_equal(cl.gravity(list(q)), cl.gravity(q))
    u = cl.gravity(q)
    a = qd_a.copy()
    cl.inverse_dynamics(q, a, np.zeros(na), out=a)
    np.testing.assert_array_equal(a, cl.inverse_dynamics(q, qd_a, np.zeros(na)))
    assert np.max(np.abs(cl.inverse_dynamics(q, np.zeros(na), np.zeros(na)) - u)) < 1e-12


# ------------------------------------------------------------------------------------------
# Bad input, a model without loops
# ------------------------------------------------------------------------------------------


def test_bad_input():
    m = load("blender-mtm")
    cl = af.ClosedLoops(m)
    n, na = m.nv, cl.na
    q = cl.close(m.neutral())
    z = np.zeros(na)
    with pytest.raises(ValueError, match=f"q has {n - 1} entries, expected {n}"):
        cl.gravity(np.zeros(n - 1))
    with pytest.raises(ValueError, match=f"qd_a has {n} entries, expected {na}"):
        cl.inverse_dynamics(q, np.zeros(n), z)
    with pytest.raises(ValueError, match=f"qdd_a has {na + 1} entries, expected {na}"):
        cl.inverse_dynamics(q, z, np.zeros(na + 1))
    with pytest.raises(ValueError, match=f"tau_a has 1 entries, expected {na}"):
        cl.forward_dynamics(q, z, [0.0])
    with pytest.raises(ValueError, match=f"x has 3 entries, expected {n}"):
        cl.to_actuated(np.zeros(3))
    bad = q.copy()
    bad[2] = np.nan
    for f in (cl.gravity, cl.mass_matrix, cl.velocity_map, cl.close, cl.residual, cl.rank,
              cl.constraints):
        with pytest.raises(ValueError, match=r"q\[2\] is NaN"):
            f(bad)
    with pytest.raises(ValueError, match=r"tau_a\[0\] is inf"):
        cl.forward_dynamics(q, z, np.r_[np.inf, z[1:]])
    with pytest.raises(ValueError, match=r"qd_a\[1\] is NaN"):
        cl.motion(q, np.r_[0.0, np.nan, z[2:]])
    with pytest.raises(TypeError, match="float64"):
        cl.gravity(np.zeros(n, dtype=np.float32))
    with pytest.raises(TypeError):
        cl.gravity({"a": 1.0})
    # The actuated set.
    with pytest.raises(ValueError, match="unknown joint .nope."):
        af.ClosedLoops(m, actuated=["nope"])
    with pytest.raises(ValueError, match="index 99 is out of range"):
        af.ClosedLoops(m, actuated=[99])
    with pytest.raises(ValueError, match="listed twice"):
        af.ClosedLoops(m, actuated=[0, 0])
    with pytest.raises(TypeError, match="not a single string"):
        af.ClosedLoops(m, actuated=m.joint_names[0])
    with pytest.raises(TypeError, match="names .str. or indices"):
        af.ClosedLoops(m, actuated=[1.5])
    wrist = cl.actuated[-1]  # the roll joint: no closure depends on it
    with pytest.raises(ValueError, match=f"{wrist}.*no loop closure constrains it"):
        af.ClosedLoops(m, actuated=cl.actuated[:-1])
    # Closing that cannot succeed: a clear error, and the report says how far it got.
    far = m.neutral()
    far[cl.actuated_indices] = q[cl.actuated_indices]
    with pytest.raises(ValueError, match="did not close.*after 0 iterations"):
        cl.close(far, max_iter=0)
    assert cl.last_report["converged"] is False and cl.last_report["pivot_residual"] > 1e-12
    with pytest.raises(ValueError, match="tol must be positive"):
        cl.close(q, tol=0.0)
    with pytest.raises(ValueError, match="tol must be positive"):
        cl.close(q, tol=float("nan"))
    with pytest.raises(OverflowError):
        cl.close(q, max_iter=-1)
    # The controller.
    ctl = af.ClosedGravityCompensation(m)
    with pytest.raises(ValueError, match=f"q has 3 entries, expected {n}"):
        ctl.update(np.zeros(3), np.zeros(n), 0.0)
    tau = ctl.update(np.full(n, np.nan), np.zeros(n), 0.0)
    assert ctl.status["safe"] == "non_finite_state" and np.all(tau == 0.0)


def test_no_crash_on_abuse_in_subprocess():
    """Hostile calls in a child interpreter: it must end normally (no abort/segfault)."""
    code = textwrap.dedent(f"""
        import numpy as np, ambf_force as af
        m = af.Model.from_adf({str(harness.model_path('blender-psm'))!r})
        cl = af.ClosedLoops(m)
        bad = [None, 1, "x", b"x", [1, 2], np.zeros((2, 2)), np.zeros(0), object(),
               np.zeros(m.nv, dtype=complex), np.full(m.nv, np.nan), [np.inf] * m.nv,
               np.zeros(m.nv)[::-1], np.zeros(cl.na), np.full(m.nv, 1e300), {{"a": 1.0}}]
        names = ["close", "residual", "constraints", "rank", "velocity_map", "gravity",
                 "mass_matrix", "motion", "inverse_dynamics", "forward_dynamics",
                 "to_actuated", "from_actuated"]
        n_err = 0
        for name in names:
            f = getattr(cl, name)
            for b in bad:
                for nargs in range(1, 5):
                    try:
                        f(*([b] * nargs))
                    except (TypeError, ValueError, OverflowError):
                        n_err += 1
        for b in bad:
            try:
                af.ClosedLoops(m, actuated=b)
            except (TypeError, ValueError, OverflowError):
                n_err += 1
        ctl = af.ClosedGravityCompensation(m)
        for b in bad:
            try:
                ctl.update(b, b, 0.0)
            except (TypeError, ValueError, OverflowError):
                n_err += 1
        print("ok", n_err)
    """)
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr[-3000:]
    assert p.stdout.startswith("ok"), p.stdout


def test_model_without_loops_reduces_to_the_tree():
    """KUKA (no closures): every joint actuated, G = I, the tree algorithms, no rows."""
    m = load("blender-kuka")
    cl = af.ClosedLoops(m)
    assert cl.loops == [] and cl.passive == [] and cl.rows == (0, 0) and cl.na == m.nv
    rng = np.random.default_rng(3)
    q, qd, qdd = (rng.uniform(-1, 1, m.nv) for _ in range(3))
    np.testing.assert_array_equal(cl.close(q), q)
    assert cl.residual(q) == 0.0 and cl.rank(q) == 0
    phi, K = cl.constraints(q)
    assert phi.shape == (0,) and K.shape == (0, m.nv)
    np.testing.assert_array_equal(cl.velocity_map(q), np.eye(m.nv))
    np.testing.assert_allclose(cl.gravity(q), m.gravity(q), rtol=0, atol=1e-12)
    np.testing.assert_allclose(cl.mass_matrix(q), m.crba(q), rtol=0, atol=1e-12)
    np.testing.assert_allclose(cl.inverse_dynamics(q, qd, qdd), m.rnea(q, qd, qdd), rtol=0,
                               atol=1e-12)
    np.testing.assert_allclose(cl.forward_dynamics(q, qd, qdd), m.aba(q, qd, qdd), rtol=0,
                               atol=1e-10)
    with pytest.raises(ValueError, match="no loop closure constrains it .the model has no loop"):
        af.ClosedLoops(m, actuated=[0, 1, 2])
    # Closed gravity compensation is plain gravity compensation there.
    np.testing.assert_allclose(af.ClosedGravityCompensation(m).update(q, qd, 0.0),
                               af.GravityCompensation(m).update(q, qd, 0.0), rtol=0, atol=1e-12)


# ------------------------------------------------------------------------------------------
# Memory
# ------------------------------------------------------------------------------------------

MEMORY_CALLS = 1_000_000


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc/self/status")
def test_no_memory_growth_over_a_million_closed_gravity_calls():
    m = load("blender-mtm")
    cl = af.ClosedLoops(m)
    qa = cl.close(m.neutral())
    qb = qa.copy()
    qb[cl.actuated_indices[1]] += 0.2
    qb = cl.close(qb)
    out = np.empty(cl.na)
    gravity = cl.gravity
    for _ in range(20_000):
        gravity(qa, out=out)
        gravity(qb)
    gc.collect()
    before = _rss_kib()
    # Same q: the cached factorisation; alternating q: a new one every call.
    for _ in range(MEMORY_CALLS // 2):
        gravity(qa, out=out)
    for _ in range(MEMORY_CALLS // 4):
        gravity(qa, out=out)
        gravity(qb, out=out)
    gc.collect()
    after = _rss_kib()
    growth = after - before
    print(f"\nclosed gravity: RSS before {before} KiB, after {MEMORY_CALLS} calls {after} KiB "
          f"(growth {growth} KiB)")
    record("RSS KiB, 1e6 closed gravity(out=)", "blender-mtm", "growth", growth)
    assert growth < MEMORY_MAX_GROWTH_KIB, f"RSS grew by {growth} KiB over {MEMORY_CALLS} calls"
    np.testing.assert_array_equal(out, cl.gravity(qb))


# ------------------------------------------------------------------------------------------
# Simulation: the arms held by closed gravity compensation
# ------------------------------------------------------------------------------------------


def _pose(m, cl):
    """Every actuated joint a quarter of the way to its upper limit (±1.5), closed."""
    q = m.neutral()
    for k in cl.actuated_indices:
        lo, hi = max(m.lower[k], -1.5), min(m.upper[k], 1.5)
        q[k] = 0.5 * (lo + hi) + 0.125 * (hi - lo)
    return cl.close(q)


def _hold(sim, ctl, steps):
    residual = 0.0
    tau = np.zeros(len(sim.q))
    for _ in range(steps):
        if ctl is not None:
            ctl.update(sim.q, sim.qd, sim.t, out=tau)
        sim.step(tau)
        residual = max(residual, sim.closure_residual())
    return residual


@pytest.mark.parametrize("loops", ["exact", "soft"])
@pytest.mark.parametrize("name", LOOP_MODELS)
def test_simulator_holds_the_arm_with_closed_gravity_compensation(name, loops):
    m = load(name)
    cl = af.ClosedLoops(m)
    q0 = _pose(m, cl)
    opts = (dict(ideal=True) if loops == "exact"
            else dict(latency_steps=0, joint_limits=False))  # soft: AMBF's body damping on

    def make():
        return af.Simulator(m, dt=0.001, loops=loops, q0=q0, **opts)

    sim = make()
    if loops == "exact":
        assert sim.independent == cl.actuated_indices
    else:
        assert sim.independent == list(range(m.nv))
    ctl = af.ClosedGravityCompensation(m)
    assert ctl.actuated == cl.actuated
    # The controller's output is the bound closed gravity, in model order, sent as the
    # commands AMBF turns into those torques (its sliders push at their bodies' COMs).
    np.testing.assert_allclose(ctl.update(q0, np.zeros(m.nv), 0.0),
                               cl.from_actuated(cl.commands_for(q0, cl.gravity(q0))),
                               rtol=0, atol=1e-12)
    residual = _hold(sim, ctl, 2000)
    drift = float(np.max(np.abs(sim.q - q0)))
    assert abs(sim.t - 2.0) < 1e-9
    record(f"sim loops={loops}: drift in 2 s (rad, m)", name, "compensated", drift)
    assert drift < 1e-6, f"{name} loops={loops}: drift {drift:.2e} in 2 s"
    assert residual < 1e-9, f"{name} loops={loops}: closure residual {residual:.2e}"
    # Without compensation the same arm falls: the check above can fail.
    free = make()
    _hold(free, None, 200)
    fall = float(np.max(np.abs(free.q - q0)))
    record(f"sim loops={loops}: drift in 2 s (rad, m)", name, "uncompensated 0.2 s", fall)
    assert fall > 1e-3, f"{name} loops={loops}: the uncompensated arm did not move ({fall:.2e})"
