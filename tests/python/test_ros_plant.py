"""The Python AmbfPlant and CrtkPlant against `ambf-force serve` (AMBF's topics, and CRTK's
with --crtk) through a real rosmaster on loopback: the example
examples/python/ros_gravity_hold.py holds the KUKA with τ = g(q) computed in Python.

Reference: the same robot's zero-effort fall (the built-in simulator), which the hold must
beat by orders of magnitude; the bound on the drift is the float32 state AMBF publishes and
one step of latency. Skipped without Debian's rosmaster, unless AMBF_REQUIRE_ROS is set.
"""

import json
import os
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import ambf_force as af
import harness

REPO = Path(__file__).resolve().parents[2]
ROSMASTER = "/usr/bin/rosmaster"
Q0 = {"base-link1": 0.3, "link1-link2": 0.6, "link2-link3": -0.4, "link3-link4": -1.0,
      "link4-link5": 0.5, "link5-link6": 0.8, "link6-link7": 0.2}


def _require_ros():
    if not Path(ROSMASTER).is_file():
        if os.environ.get("AMBF_REQUIRE_ROS", "0") not in ("", "0"):
            pytest.fail(f"AMBF_REQUIRE_ROS is set but {ROSMASTER} is missing (scripts/setup_ros.sh)")
        pytest.skip(f"{ROSMASTER} is not installed (scripts/setup_ros.sh)")


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _serve(tmp_path, extra):
    _require_ros()
    port = _free_port()
    env = dict(os.environ, ROS_MASTER_URI=f"http://127.0.0.1:{port}", ROS_IP="127.0.0.1",
               ROS_HOME=str(tmp_path))
    env.pop("ROS_HOSTNAME", None)
    procs = []
    try:
        procs.append(subprocess.Popen([ROSMASTER, "--core", "-p", str(port)], env=env,
                                      stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        deadline = time.time() + 30
        while True:
            try:
                socket.create_connection(("127.0.0.1", port), timeout=0.2).close()
                break
            except OSError:
                assert time.time() < deadline, "rosmaster did not start"
                time.sleep(0.1)
        procs.append(subprocess.Popen(
            [str(harness.ambf_bin()), "serve", str(REPO / "models" / "blender-kuka.yaml"),
             "--gravity", "0,0,-9.81", "--q0", json.dumps(Q0)] + extra,
            env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True))
        line = procs[-1].stderr.readline()
        assert "serving" in line, line
        yield env
    finally:
        for p in reversed(procs):
            p.kill()
            p.wait()


@pytest.fixture
def served_kuka(tmp_path):
    yield from _serve(tmp_path, [])


@pytest.fixture
def served_crtk_kuka(tmp_path):
    yield from _serve(tmp_path, ["--crtk", "/KUKA"])


def _fall():
    """What the hold prevents: the zero-effort fall of the same robot in 0.2 s."""
    m = af.Model.from_adf(str(REPO / "models" / "blender-kuka.yaml"), gravity=[0, 0, -9.81])
    q0 = np.array([Q0[n] for n in m.joint_names])
    sim = af.Simulator(m, q0=q0)
    for _ in range(200):
        sim.step(np.zeros(m.nv))
    return float(np.max(np.abs(sim.q - q0)))


def test_python_loop_holds_the_served_kuka(served_kuka):
    out = subprocess.run(
        [sys.executable, str(REPO / "examples" / "python" / "ros_gravity_hold.py"),
         "--lockstep", "--reset", "--steps", "1500"],
        env=served_kuka, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    r = json.loads(out.stdout.strip().splitlines()[-1])
    print(r["report"])
    assert _fall() > 1e-2
    assert r["steps"] == 1500 and r["missing"] == 0
    assert r["drift"] < 1e-4, r
    assert "1500 periods" in r["report"]


def test_python_loop_holds_the_served_kuka_over_crtk(served_crtk_kuka):
    """The same loop on the CRTK arm `serve --crtk` makes of the KUKA: enabled, homed and
    at rest first (CrtkPlant), then τ = g(q) from Python on servo_jf, free-running at 1 kHz."""
    out = subprocess.run(
        [sys.executable, str(REPO / "examples" / "python" / "ros_gravity_hold.py"),
         "--crtk", "/KUKA", "--steps", "1500"],
        env=served_crtk_kuka, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    r = json.loads(out.stdout.strip().splitlines()[-1])
    print(r["report"])
    assert _fall() > 1e-2
    assert r["steps"] == 1500 and r["missing"] <= 15, r
    # Free-running: the state is one to two periods old when its command acts.
    assert r["drift"] < 1e-3, r
    assert "1500 periods" in r["report"]


def test_cli_run_plant_crtk_holds_the_served_kuka(served_crtk_kuka, tmp_path):
    """`ambf-force run SCENARIO --plant crtk --ns /KUKA`: the scenario's gravity compensation
    on the CRTK arm `serve --crtk` makes of the KUKA (homed at the scenario's pose), with the
    built-in run's outputs and the link's report in the summary."""
    out_dir = tmp_path / "run"
    proc = subprocess.run(
        [str(harness.ambf_bin()), "run", str(REPO / "scenarios" / "kuka_gravity_hold.yaml"),
         "--plant", "crtk", "--ns", "/KUKA", "--duration", "1", "--quiet", "--out", str(out_dir)],
        env=served_crtk_kuka, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert "enabled and homed" in proc.stderr, proc.stderr
    assert "on the CRTK arm at /KUKA" in proc.stdout, proc.stdout
    drift = [line for line in proc.stdout.splitlines() if line.strip().startswith("drift")]
    assert drift, proc.stdout
    value = float(drift[0].split()[-2])
    assert _fall() > 1e-2
    assert value < 1e-3, drift[0]
    assert (out_dir / "log.csv").is_file() and (out_dir / "summary.txt").is_file()


def test_connecting_without_a_robot_is_a_clear_error(tmp_path):
    _require_ros()
    port = _free_port()
    env = dict(os.environ, ROS_MASTER_URI=f"http://127.0.0.1:{port}", ROS_IP="127.0.0.1",
               ROS_HOME=str(tmp_path))
    master = subprocess.Popen([ROSMASTER, "--core", "-p", str(port)], env=env,
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        time.sleep(1.5)
        os.environ["ROS_IP"] = "127.0.0.1"
        m = af.Model.from_adf(str(REPO / "models" / "blender-kuka.yaml"))
        with pytest.raises(ConnectionError, match="no message on /ambf/env/base/State"):
            af.AmbfPlant(m, master=f"http://127.0.0.1:{port}", connect_timeout=1.0)
        with pytest.raises(ConnectionError, match="ROS master"):
            af.AmbfPlant(m, master=f"http://127.0.0.1:{_free_port()}", connect_timeout=1.0)
    finally:
        master.kill()
        master.wait()
