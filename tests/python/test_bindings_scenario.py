"""`ambf_force.run_scenario`: the Rust scenario runner from Python.

The same scenario run by the CLI (`ambf-force run`, a separate process writing log.csv) and
by the binding gives the same log; the summary's physics checks hold (closed-loop gravity
compensation holds the full MTM; the compliant axis yields F/K); overrides work as the
CLI's sweep keys; bad files raise ValueError naming the file and line.
"""
import csv

import numpy as np
import pytest

import ambf_force as af
from harness import REPO as ROOT, run_cli

SCEN = ROOT / "scenarios"


def test_run_scenario_equals_the_cli_log(tmp_path):
    path = SCEN / "mtm_full_gravity_hold.yaml"
    r = af.run_scenario(str(path), duration=0.2)
    run_cli("run", str(path), "--out", str(tmp_path), "--duration", "0.2", "--quiet")
    with open(tmp_path / "log.csv") as f:
        rows = list(csv.reader(f))
    header, data = rows[0], np.array(rows[1:], dtype=float)
    assert header == r["columns"]
    assert r["log"].shape == data.shape == (200, len(header))
    # The CSV prints the same numbers (to its precision).
    np.testing.assert_allclose(r["log"], data, rtol=1e-9, atol=1e-12)
    assert r["summary"]["steps"] == 200
    assert r["summary"]["drift"] < 1e-6
    assert r["summary"]["safe_steps"] == 0


def test_overrides_and_outputs(tmp_path):
    path = SCEN / "mtm_full_line_compliant_z.yaml"
    r = af.run_scenario(str(path), out=str(tmp_path))
    st = [s for s in r["summary"]["steady"] if s["axis"] == "z"]
    assert st and abs(st[0]["error_percent"]) < 1.0, st
    assert any(f.endswith("log.csv") for f in r["files"])
    assert (tmp_path / "summary.txt").exists()
    # A stiffer Z axis (override, as `--sweep`) yields less.
    stiff = af.run_scenario(str(path), {"controller.stiffness_scale.z": 0.04})
    zs = [s for s in stiff["summary"]["steady"] if s["axis"] == "z"][0]
    assert abs(zs["measured"]) < 0.6 * abs(st[0]["measured"])


def test_serial_vs_full_mtm():
    path = SCEN / "mtm_serial_vs_full_gravity.yaml"
    serial = af.run_scenario(str(path), {"controller_model": "serial"})
    full = af.run_scenario(str(path), {"controller_model": "full"})
    assert full["summary"]["drift"] < 1e-6
    assert serial["summary"]["drift"] > 0.1


def test_bad_scenarios_raise(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("model: ../models/blender-mtm.yaml\nduration: [1\n")
    with pytest.raises(ValueError, match="bad.yaml"):
        af.run_scenario(str(bad))
    with pytest.raises(ValueError):
        af.run_scenario(str(SCEN / "mtm_full_gravity_hold.yaml"), duration=-1.0)
    with pytest.raises(ValueError, match="loops"):
        af.run_scenario(str(SCEN / "mtm_full_gravity_hold.yaml"), {"loops": "sideways"})


def test_latency_margin_and_compensation_in_the_summary():
    """The summary carries the latency analysis (the Rust tests check it against simulated
    growth: at rest the push scenario's law tolerates one step, its light wrist joint fails
    first) and what wrapped the law."""
    path = SCEN / "kuka_impedance_push_latency.yaml"
    r = af.run_scenario(str(path), {"latency_steps": 1, "latency_compensation": "off"}, duration=0.3)
    s = r["summary"]
    assert s["latency_steps"] == 1
    assert s["latency_compensation"] is None
    m = s["latency_margin"]
    assert m["max_stable"] == 1 and not m["capped"], m
    assert m["spectral_radius"][2] > 1.0 >= m["spectral_radius"][1]
    assert m["critical"]["latency_steps"] == 2
    assert m["critical"]["dominant_joint"] == "link6-link7"
    assert "link6-link7" in m["text"]
    assert abs(s["latency_margin_final"]["t"] - 0.299) < 1e-9
    on = af.run_scenario(str(path), {"latency_steps": 3}, duration=0.3)
    assert "predictor" in on["summary"]["latency_compensation"]
