"""The identification workflow from Python (`ambf_force.excite`, `run_scenario`,
`ambf_force.identify`): the excitation is run in the built-in simulator and identified back to
the model file's own base parameters (the simulator made the data, not the regressor); the
binding returns what the CLI's `identify --json` returns for the same log (a separate
process); bad input raises ValueError naming the file.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

import harness
from test_bindings import load

import ambf_force as af


@pytest.fixture(scope="module")
def kuka_log(tmp_path_factory):
    d = tmp_path_factory.mktemp("identify")
    m = load("blender-kuka")
    ex = af.excite(m, loops="cut", periods=1.0, iterations=40, out=str(d / "excite.yaml"))
    assert ex["base"] == 43 and ex["condition"] < ex["initial_condition"] * 1.0001
    assert len(ex["a"]) == 7 and all(abs(sum(a)) < 1e-12 for a in ex["a"])
    r = af.run_scenario(str(d / "excite.yaml"), out=str(d / "run"))
    assert r["summary"]["joint_max"] < 0.1
    return m, d / "run" / "log.csv"


def test_identify_returns_the_files_parameters(kuka_log):
    m, log = kuka_log
    res = af.identify(m, [str(log)], loops="cut")
    est = np.array([p["value"] for p in res["base_parameters"]])
    ref = np.array([p["file"] for p in res["base_parameters"]])
    assert res["samples"] > 4000 and len(est) == 43
    assert np.max(np.abs(est - ref) / (1e-3 + np.abs(ref))) < 1e-6
    assert res["residual_rms"] < 1e-8
    assert res["theta"].shape == (70,)
    con = af.identify(m, [str(log)], loops="cut", method="consistent")
    assert con["inconsistent_links"] == []
    est = np.array([p["value"] for p in con["base_parameters"]])
    assert np.max(np.abs(est - ref) / (1e-3 + np.abs(ref))) < 1e-6


def test_the_binding_returns_what_the_cli_returns(kuka_log):
    m, log = kuka_log
    res = af.identify(m, [str(log)], loops="cut", method="wls")
    cli = json.loads(harness.run_cli(
        "identify", str(harness.model_path("blender-kuka")), "--gravity", harness.GRAVITY_ARG,
        "--loops", "cut", "--method", "wls", "--json", str(log)).stdout)
    assert cli["samples"] == res["samples"]
    for a, b in zip(cli["base_parameters"], res["base_parameters"]):
        assert a["combination"] == b["combination"]
        assert a["value"] == pytest.approx(b["value"], rel=1e-12, abs=1e-15)
        assert a["std"] == pytest.approx(b["std"], rel=1e-9, abs=1e-15)
    assert cli["condition"] == pytest.approx(res["condition"], rel=1e-12)


def test_the_parameter_file_loads_back(kuka_log, tmp_path):
    m, log = kuka_log
    out = tmp_path / "params.yaml"
    af.identify(m, [str(log)], loops="cut", out=str(out))
    loaded = af.Model.from_adf(str(harness.model_path("blender-kuka")),
                               gravity=harness.GRAVITY, params=str(out))
    q = np.array([0.3, -0.4, 0.2, 0.5, -0.1, 0.2, 0.1])
    assert np.allclose(loaded.gravity(q), m.gravity(q), rtol=1e-8, atol=1e-10)
    bad = tmp_path / "bad.yaml"
    bad.write_text("links:\n  nolink:\n    mass: 1\n")
    with pytest.raises(ValueError, match=r"bad\.yaml:2:3.*nolink"):
        af.Model.from_adf(str(harness.model_path("blender-kuka")), params=str(bad))


def test_bad_logs_raise_value_error_naming_the_file(tmp_path):
    m = load("blender-kuka")
    bad = tmp_path / "bad.csv"
    bad.write_text("t,q[base-link1],tau[base-link1]\n0,0,0\n0.001,oops,0\n0.002,0,0\n")
    with pytest.raises(ValueError, match=r"bad\.csv:3:2"):
        af.identify(m, [str(bad)])
    with pytest.raises(ValueError, match="method"):
        af.identify(m, [str(bad)], method="magic")
    with pytest.raises(ValueError, match="loops"):
        af.excite(m, loops="sideways")
    with pytest.raises(ValueError, match="harmonics"):
        af.excite(m, harmonics=1)
