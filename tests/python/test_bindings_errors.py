"""Bad input to the `ambf_force` package raises clear Python exceptions (never a crash), and
a long loop of calls does not grow the process's memory."""

from __future__ import annotations

import gc
import subprocess
import sys
import textwrap

import numpy as np
import pytest

import harness
from test_bindings import record  # the bindings' summary table

import ambf_force as af  # installed into .venv by scripts/setup_venv.sh


@pytest.fixture(scope="module")
def kuka():
    return af.Model.from_adf(str(harness.model_path("blender-kuka")), gravity=harness.GRAVITY)


def test_load_errors(tmp_path):
    with pytest.raises(FileNotFoundError, match="no such model file"):
        af.Model.from_adf(str(tmp_path / "missing.yaml"))
    with pytest.raises(ValueError, match="inertia must be 'ambf' or 'mesh'"):
        af.Model.from_adf(str(harness.model_path("blender-kuka")), inertia="box")
    with pytest.raises(ValueError, match="gravity has 2 entries"):
        af.Model.from_adf(str(harness.model_path("blender-kuka")), gravity=(0, 0))
    with pytest.raises(TypeError):
        af.Model.from_adf(3.5)
    bad = tmp_path / "bad.yaml"
    bad.write_text("bodies: [BODY a]\njoints: []\nBODY a: {name: a, mass: 0}\n")
    with pytest.raises(ValueError):
        af.Model.from_adf(str(bad))
    broken = tmp_path / "broken.yaml"
    broken.write_text("bodies: [\n")
    with pytest.raises(ValueError, match="broken.yaml"):
        af.Model.from_adf(str(broken))
    # os.PathLike works, and the mesh inertia option.
    m = af.Model.from_adf(harness.model_path("blender-kuka"), inertia="mesh")
    assert m.nv == 7


def test_wrong_shapes_dtypes_values(kuka):
    m = kuka
    q = np.zeros(7)
    with pytest.raises(ValueError, match="q has 6 entries, expected 7"):
        m.gravity(np.zeros(6))
    with pytest.raises(ValueError, match=r"q must be a 1-D array of 7 entries, got shape \(7, 1\)"):
        m.gravity(np.zeros((7, 1)))
    with pytest.raises(ValueError, match="1-D"):
        m.gravity(np.array(1.0))
    with pytest.raises(TypeError, match="q must be a float64 array, got dtype int64"):
        m.gravity(np.zeros(7, dtype=np.int64))
    with pytest.raises(TypeError, match="float32"):
        m.rnea(q, np.zeros(7, dtype=np.float32), q)
    with pytest.raises(TypeError, match="got str"):
        m.gravity("0000000")
    with pytest.raises(TypeError):
        m.gravity(None)
    with pytest.raises(TypeError):
        m.gravity([0.0] * 6 + ["x"])
    with pytest.raises(ValueError, match=r"q\[3\] is NaN"):
        m.gravity(np.array([0, 0, 0, np.nan, 0, 0, 0.0]))
    with pytest.raises(ValueError, match=r"qd\[0\] is inf"):
        m.nle(q, np.array([np.inf, 0, 0, 0, 0, 0, 0.0]))
    with pytest.raises(ValueError, match="qdd"):
        m.rnea(q, q, np.full(7, np.nan))
    with pytest.raises(ValueError, match="tau has 8"):
        m.aba(q, q, np.zeros(8))
    # out=
    with pytest.raises(ValueError, match=r"out must have shape \(7,\), got \(6,\)"):
        m.gravity(q, out=np.zeros(6))
    with pytest.raises(TypeError, match="out must be a float64 array"):
        m.gravity(q, out=np.zeros(7, dtype=np.float32))
    with pytest.raises(TypeError, match="out must be a float64 numpy array"):
        m.gravity(q, out=[0.0] * 7)
    ro = np.zeros(7)
    ro.flags.writeable = False
    with pytest.raises(ValueError, match="not writable"):
        m.gravity(q, out=ro)
    with pytest.raises(ValueError, match="C-contiguous"):
        m.gravity(q, out=np.zeros(14)[::2])
    with pytest.raises(ValueError, match=r"out must have shape \(7, 7\)"):
        m.crba(q, out=np.zeros((6, 7)))


def test_unknown_names_and_frames(kuka):
    m = kuka
    q = np.zeros(7)
    with pytest.raises(ValueError, match="unknown body .nope.*link7"):
        m.frame_jacobian(q, "nope")
    with pytest.raises(ValueError, match="unknown frame .global."):
        m.frame_jacobian(q, "link7", frame="global")
    with pytest.raises(ValueError, match="out of range"):
        m.frame_jacobian(q, 99)
    with pytest.raises(TypeError, match="body must be"):
        m.frame_jacobian(q, 1.5)
    with pytest.raises(ValueError, match="point has 2 entries"):
        m.frame_jacobian(q, "link7", point=[0.0, 0.1])
    with pytest.raises(ValueError, match="unknown joint .j9."):
        m.joint_index("j9")
    with pytest.raises(ValueError, match="x has 3 entries"):
        m.to_ambf_order(np.zeros(3))
    with pytest.raises(ValueError, match="damping must be non-negative"):
        m.task_space_inertia(q, "link7", damping=-1.0)


def test_controller_and_simulator_errors(kuka):
    m = kuka
    q = np.zeros(7)
    with pytest.raises(ValueError, match="kp\\[2\\] = -1"):
        af.JointPd(m, q, kp=np.array([1, 1, -1, 1, 1, 1, 1.0]), kd=1.0)
    with pytest.raises(ValueError, match="target has 3 entries"):
        af.JointPd(m, np.zeros(3), kp=1.0, kd=1.0)
    with pytest.raises(ValueError, match="trajectory has 3 joints"):
        af.ComputedTorque(m, af.JointHold(np.zeros(3)), kp=1.0, kd=1.0)
    with pytest.raises(ValueError, match="duration must be positive"):
        af.JointQuintic(q, q, duration=0.0)
    with pytest.raises(ValueError, match="last row"):
        af.CartesianHold(np.ones((4, 4)))
    with pytest.raises(ValueError, match="not a rotation"):
        af.CartesianHold(np.diag([2.0, 1.0, 1.0, 1.0]))
    with pytest.raises(TypeError, match="target must be"):
        af.CartesianImpedance(m, "link7", "pose", stiffness=1.0)
    with pytest.raises(ValueError, match="mode must be"):
        af.CartesianImpedance(m, "link7", np.eye(4), stiffness=1.0, mode="twist")
    ci = af.CartesianImpedance(m, "link7", np.eye(4), stiffness=1.0)
    with pytest.raises(ValueError, match="stiffness"):
        ci.stiffness = [1, 1, 1, 1, 1, -1.0]
    np.testing.assert_array_equal(ci.stiffness, 1.0)  # unchanged after the failed set
    gc_ = af.GravityCompensation(m)
    with pytest.raises(ValueError, match="q has 3"):
        gc_.update(np.zeros(3), q, 0.0)
    with pytest.raises(ValueError, match="t is NaN"):
        gc_.update(q, q, float("nan"))
    with pytest.raises(ValueError, match="wrench has 3"):
        gc_.update(q, q, 0.0, wrench=np.zeros(3))
    with pytest.raises(ValueError, match="effort_limit"):
        gc_.effort_limit = 0.0
    with pytest.raises(ValueError, match="epsilon must be positive"):
        af.GravityCompensation(m, viscous=0.1, epsilon=0.0)
    with pytest.raises(ValueError, match="dt must be positive"):
        af.Simulator(m, dt=0.0)
    with pytest.raises(ValueError, match="integrator"):
        af.Simulator(m, integrator="verlet")
    sim = af.Simulator(m)
    with pytest.raises(ValueError, match="tau has 6"):
        sim.step(np.zeros(6))
    with pytest.raises(ValueError, match=r"tau\[0\] is NaN"):
        sim.step(np.array([np.nan] + [0.0] * 6))
    assert sim.t == 0.0  # nothing stepped
    with pytest.raises(OverflowError):
        sim.run(q, -1)


def test_no_crash_on_abuse_in_subprocess():
    """Hostile calls in a child interpreter: it must end normally (no abort/segfault)."""
    code = textwrap.dedent(f"""
        import numpy as np, ambf_force as af
        m = af.Model.from_adf({str(harness.model_path('blender-psm'))!r})
        bad = [None, 1, "x", b"x", [1, 2], np.zeros((2, 2)), np.zeros(0), object(),
               np.zeros(m.nv, dtype=complex), np.full(m.nv, np.nan), [np.inf] * m.nv,
               np.zeros(m.nv)[::-1]]
        names = ["rnea", "crba", "aba", "gravity", "nle", "coriolis", "fk",
                 "frame_jacobian", "jdot_qd", "task_space_inertia", "body_placement"]
        n_err = 0
        for name in names:
            f = getattr(m, name)
            for b in bad:
                for nargs in range(1, 5):
                    try:
                        f(*([b] * nargs))
                    except (TypeError, ValueError, OverflowError):
                        n_err += 1
        print("ok", n_err)
    """)
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr[-3000:]
    assert p.stdout.startswith("ok"), p.stdout


def _rss_kib() -> int:
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    raise AssertionError("no VmRSS in /proc/self/status")


MEMORY_CALLS = 1_000_000
MEMORY_MAX_GROWTH_KIB = 2048


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc/self/status")
def test_no_memory_growth_over_a_million_calls(kuka):
    m = kuka
    rng = np.random.default_rng(1)
    q, qd, qdd = (rng.uniform(-1, 1, 7) for _ in range(3))
    out = np.empty(7)
    gravity, rnea = m.gravity, m.rnea
    # Warm up (numpy's allocator caches, interned objects), then measure.
    for _ in range(20_000):
        gravity(q)
        rnea(q, qd, qdd, out=out)
    gc.collect()
    before = _rss_kib()
    for _ in range(MEMORY_CALLS // 2):
        gravity(q)  # a new array per call
    for _ in range(MEMORY_CALLS // 2):
        rnea(q, qd, qdd, out=out)
    gc.collect()
    after = _rss_kib()
    growth = after - before
    print(f"\nRSS before {before} KiB, after {MEMORY_CALLS} calls {after} KiB "
          f"(growth {growth} KiB)")
    MEMORY_RESULT.update(before=before, after=after, growth=growth)
    record("RSS KiB, 1e6 calls", "blender-kuka", "growth", growth)
    record("RSS KiB, 1e6 calls", "blender-kuka", "before", before)
    assert growth < MEMORY_MAX_GROWTH_KIB, f"RSS grew by {growth} KiB over {MEMORY_CALLS} calls"
    # Errors do not leak either.
    for _ in range(20_000):
        try:
            gravity(q[:3])
        except ValueError:
            pass
    gc.collect()
    before = _rss_kib()
    for _ in range(100_000):
        try:
            gravity(q[:3])
        except ValueError:
            pass
    gc.collect()
    assert _rss_kib() - before < MEMORY_MAX_GROWTH_KIB


MEMORY_RESULT: dict = {}


def test_limits_low_above_high_load_as_ambf_does_and_never_panic(tmp_path):
    """`joint limits` with low > high: Bullet leaves the hinge free, so the model loads with a
    warning and the joint unlimited; neutral(), the IK and the simulator run (they used to
    raise PanicException "min > max")."""
    src = harness.model_path("blender-kuka").read_text()
    first = "joint limits: {high: 2.094, low: -2.094}"
    assert first in src
    bad = tmp_path / "kuka.yaml"
    bad.write_text(src.replace(first, "joint limits: {high: -2.094, low: 2.094}", 1))
    # The meshes are found relative to the file: link the folder beside the copy.
    (tmp_path / "meshes").symlink_to(harness.model_path("blender-kuka").parent / "meshes")
    m = af.Model.from_adf(str(bad), gravity=harness.GRAVITY)
    assert any("low 2.094 > high -2.094" in w for w in m.warnings), m.warnings
    q = m.neutral()
    assert np.all(np.isfinite(q))
    r = af.solve_ik(m, "link7", np.eye(4), q, mode="position", max_iterations=5)
    assert np.all(np.isfinite(r["q"]))
    af.Simulator(m, q0=q).step(np.zeros(m.nv))


def test_an_absurd_latency_is_refused_before_allocating(kuka):
    with pytest.raises(ValueError, match="latency_steps = 1000000000000 is more than 10000 steps"):
        af.Simulator(kuka, latency_steps=10**12)
