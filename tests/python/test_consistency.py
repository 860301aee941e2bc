"""The same input gets the same answer everywhere: scenario files (through `run_scenario`),
the Python classes and the CLI go through one library check for each concept, so a start
outside the joint limits, a disturbance window that ends before it starts, a closed law on a
model without loops, a body's name as the file spells it and a model file's format are all
answered alike.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

import ambf_force as af
import harness
from harness import GRAVITY, GRAVITY_ARG, model_path, run_cli

KUKA_SCENARIO = """\
model: {model}
gravity: [0, 0, -9.81]
duration: 0.02
initial:
  q: {{link1-link2: 0.5, link3-link4: {q3}}}
controller:
  type: gravity_compensation
{extra}"""


def _scenario(tmp_path, q3=-1.2, extra=""):
    p = tmp_path / "s.yaml"
    p.write_text(KUKA_SCENARIO.format(model=model_path("blender-kuka"), q3=q3, extra=extra))
    return p


def test_a_start_outside_the_limits_is_refused_by_scenarios_and_the_simulator(tmp_path):
    m = af.Model.from_adf(model_path("blender-kuka"), gravity=GRAVITY)
    k = m.joint_names.index("link3-link4")
    q = np.zeros(m.nv)
    q[k] = -2.5
    assert q[k] < m.lower[k]  # beyond the joint's lower limit
    with pytest.raises(ValueError) as py:
        af.Simulator(m, q0=q)
    with pytest.raises(ValueError) as sc:
        af.run_scenario(_scenario(tmp_path, q3=-2.5))
    for e in (py.value, sc.value):
        assert "outside its limits" in str(e) and "link3-link4" in str(e), str(e)
    # The same text from both: "the initial position of joint `link3-link4` = -2.5 ...".
    core = str(py.value)
    assert core in str(sc.value), (core, str(sc.value))
    # Without joint limits there are no stops to start outside of, in both.
    af.Simulator(m, q0=q, joint_limits=False)
    af.run_scenario(_scenario(tmp_path, q3=-2.5, extra="joint_limits: false\n"))


def test_a_disturbance_window_must_end_after_it_starts(tmp_path):
    m = af.Model.from_adf(model_path("blender-kuka"), gravity=GRAVITY)
    sim = af.Simulator(m)
    w = [1.0, 0, 0, 0, 0, 0]
    with pytest.raises(ValueError) as py:
        sim.add_disturbance("link7", w, t_start=0.5, t_end=0.2)
    extra = "disturbances:\n  - force: [1, 0, 0]\n    start: 0.5\n    end: 0.2\n"
    with pytest.raises(ValueError) as sc:
        af.run_scenario(_scenario(tmp_path, extra=extra))
    for e in (py.value, sc.value):
        assert "must be after" in str(e), str(e)
    assert str(py.value) in str(sc.value)
    sim.add_disturbance("link7", w, t_start=0.2, t_end=0.5)  # the right order is fine


def test_closed_on_a_model_without_loops_is_the_tree_everywhere(tmp_path):
    kuka = model_path("blender-kuka")
    q = {"link1-link2": 0.5, "link3-link4": -1.0}
    tree = json.loads(run_cli("dynamics", kuka, "--gravity", GRAVITY_ARG,
                              "--q", json.dumps(q), "--json").stdout)
    closed = run_cli("dynamics", kuka, "--gravity", GRAVITY_ARG, "--q", json.dumps(q),
                     "--closed", "--json")
    assert "no loop closures" in closed.stderr
    g_closed = json.loads(closed.stdout)["g"]
    g_tree = tree["g"]
    g_closed = list(g_closed.values()) if isinstance(g_closed, dict) else g_closed
    g_tree = list(g_tree.values()) if isinstance(g_tree, dict) else g_tree
    np.testing.assert_allclose(g_closed, g_tree, rtol=0, atol=1e-12)
    assert np.max(np.abs(g_tree)) > 1.0
    ik = run_cli("ik", kuka, "--frame", "link7", "--pose", "0,0.45,-0.75", "--closed")
    assert "no loop closures" in ik.stderr and json.loads(ik.stdout)["converged"]
    r = af.run_scenario(_scenario(tmp_path, extra="loops: closed\n"))
    assert any("no loop closures" in w for w in r["summary"]["warnings"]), r["summary"]


def test_a_body_by_the_files_spelling_everywhere():
    psm = model_path("blender-psm")
    m = af.Model.from_adf(psm, gravity=GRAVITY)
    cli = json.loads(run_cli("ik", psm, "--frame", "tool roll link", "--pose", "0.5,0.5,-0.5",
                             "--closed", check=False).stdout or "{}")
    assert "q" in cli, "the CLI did not accept the file's spelling of the body"
    # Python accepts both spellings, and they name the same frame.
    a = af.CartesianImpedance(m, "tool roll link", np.eye(4), 100.0)
    b = af.CartesianImpedance(m, "toolrolllink", np.eye(4), 100.0)
    assert a.tool[0] == b.tool[0]
    np.testing.assert_array_equal(a.tool[1], b.tool[1])


def test_model_files_load_by_their_type_alike():
    urdf = harness.REPO / "models" / "rbd-benchmarks" / "iiwa.urdf"
    a, b = af.Model.load(urdf), af.Model.from_urdf(urdf)
    assert a.joint_names == b.joint_names
    q = np.linspace(-0.5, 0.5, a.nv)
    np.testing.assert_array_equal(a.gravity(q), b.gravity(q))
    c, d = af.Model.load(model_path("blender-mtm"), gravity=GRAVITY), af.Model.from_adf(
        model_path("blender-mtm"), gravity=GRAVITY)
    np.testing.assert_array_equal(c.crba(np.zeros(c.nv)), d.crba(np.zeros(d.nv)))
    with pytest.raises(ValueError, match="ADF files only"):
        af.Model.load(urdf, inertia="mesh")
    cli = run_cli("inspect", urdf, "--inertia", "mesh", check=False)
    assert cli.returncode != 0 and "ADF files only" in cli.stderr
