"""Bad-input handling of the `ambf-force` CLI, and agreement of `dynamics --json` with `eval`.

A "clear error" here means: non-zero exit, not a Rust panic (exit code 101 / "panicked"),
and a message on stderr that names the offending thing.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

import harness
from harness import GRAVITY_ARG, model_path, run_cli

MODEL = "blender-psm"  # joint names with spaces and a loop: the least forgiving model


def _dynamics(*extra: str, model=None, check=False):
    m = model_path(MODEL) if model is None else model
    return run_cli("dynamics", m, "--gravity", GRAVITY_ARG, *extra, check=check)


def _assert_clean_failure(proc, *must_contain: str):
    out = proc.stderr + proc.stdout
    assert proc.returncode != 0, f"expected failure, got exit 0; stdout: {proc.stdout[:500]!r}"
    assert proc.returncode != 101 and "panicked" not in out, f"CLI panicked:\n{out[-2000:]}"
    assert proc.stderr.strip(), "no error message on stderr"
    for s in must_contain:
        assert s in out, f"error message does not mention {s!r}:\n{out[-2000:]}"


@pytest.fixture(scope="module")
def joint_names():
    proc = _dynamics("--json", check=True)
    out = json.loads(proc.stdout)
    assert out["joints"], "dynamics --json lists no joints"
    return out["joints"]


def test_dynamics_json_shape(joint_names):
    out = json.loads(_dynamics("--json", check=True).stdout)
    n = len(joint_names)
    for key in ("joints", "loops", "tau", "g", "M", "qdd_aba"):
        assert key in out, f"dynamics --json has no key {key!r}"
    assert len(out["tau"]) == len(out["g"]) == len(out["qdd_aba"]) == n
    assert np.array(out["M"]).shape == (n, n)


def test_unknown_joint_is_named_and_valid_names_listed(joint_names):
    proc = _dynamics("--q", json.dumps({"nonexistent": 1}), "--json")
    _assert_clean_failure(proc, "nonexistent")
    out = proc.stderr + proc.stdout
    missing = [j for j in joint_names if j not in out]
    assert not missing, f"error message does not list the valid joints {missing}:\n{out}"


@pytest.mark.parametrize("flag", ["--q", "--qd", "--qdd", "--tau"])
def test_unknown_joint_in_each_vector(flag, joint_names):
    proc = _dynamics(flag, json.dumps({"no such joint": 0.5}), "--json")
    _assert_clean_failure(proc, "no such joint")


# (an array is accepted in model order, but only with one value per joint)
@pytest.mark.parametrize("text", ["[1, 2, 3]", "1.5", '"abc"', "null", "{not json", ""])
def test_q_not_an_object(text):
    proc = _dynamics("--q", text, "--json")
    _assert_clean_failure(proc)


@pytest.mark.parametrize("value", ['"abc"', "null", "[1]", "{}", "true"])
def test_q_non_numeric_value(value, joint_names):
    j = joint_names[0]
    proc = _dynamics("--q", f'{{{json.dumps(j)}: {value}}}', "--json")
    _assert_clean_failure(proc, j)


def test_missing_model_path(tmp_path):
    missing = tmp_path / "no_such_dir" / "robot.yaml"
    proc = _dynamics("--json", model=missing)
    _assert_clean_failure(proc, str(missing))


def test_missing_model_path_eval(tmp_path):
    missing = tmp_path / "absent.yaml"
    states = tmp_path / "s.json"
    states.write_text('{"states": []}')
    proc = run_cli("eval", missing, "--gravity", GRAVITY_ARG, "--input", states, check=False)
    _assert_clean_failure(proc, str(missing))


def test_bad_gravity():
    proc = _dynamics("--json", "--gravity", "1,2")
    _assert_clean_failure(proc)


def test_dynamics_agrees_with_eval(tmp_path, joint_names):
    """`dynamics --json` and `eval` are two front ends of one core: same numbers."""
    rng = np.random.default_rng(7)
    # leave one joint out of q: absent joints are 0 in `dynamics`
    q = {j: float(rng.uniform(-0.5, 0.5)) for j in joint_names[1:]}
    qd = {j: float(rng.uniform(-1, 1)) for j in joint_names}
    qdd = {j: float(rng.uniform(-1, 1)) for j in joint_names}
    dyn = json.loads(_dynamics("--q", json.dumps(q), "--qd", json.dumps(qd), "--qdd",
                               json.dumps(qdd), "--json", check=True).stdout)

    q_full = {j: q.get(j, 0.0) for j in joint_names}
    tau_in = {j: float(t) for j, t in zip(dyn["joints"], dyn["tau"])}
    states = tmp_path / "one.json"
    harness.write_json(states, {"states": [
        {"q": q_full, "qd": qd, "qdd": qdd, "tau": tau_in},
        {"q": q_full, "qd": qd, "qdd": qdd, "tau": {j: 0.0 for j in joint_names}},
    ]})
    ev = json.loads(run_cli("eval", model_path(MODEL), "--gravity", GRAVITY_ARG, "--input",
                            states).stdout)
    assert dyn["joints"] == ev["joints"], "joint order differs between dynamics and eval"
    r = ev["results"][0]
    for key in ("tau", "g", "M"):
        a, b = np.array(dyn[key]), np.array(r[key])
        err = harness.elementwise_err(a, b)
        assert err <= 1e-12, f"{key}: dynamics vs eval differ by {err:.3e}\n{a}\n{b}"
    # without --tau, dynamics' qdd_aba is ABA at tau = RNEA(q, qd, qdd): it gives qdd back
    a = np.array(dyn["qdd_aba"])
    err = harness.elementwise_err(a, np.array(r["qdd_aba"]))
    assert err <= 1e-12, f"qdd_aba: dynamics vs eval (tau = RNEA) differ by {err:.3e}"
    err = harness.elementwise_err(a, np.array([qdd[j] for j in dyn["joints"]]))
    assert err <= 1e-9, f"qdd_aba(tau = RNEA(q, qd, qdd)) != qdd: {err:.3e}"
    # with --tau 0, it is eval's ABA at tau = 0
    dyn0 = json.loads(_dynamics("--q", json.dumps(q), "--qd", json.dumps(qd), "--tau",
                                json.dumps({j: 0.0 for j in joint_names}), "--json",
                                check=True).stdout)
    err = harness.elementwise_err(np.array(dyn0["qdd_aba"]),
                                  np.array(ev["results"][1]["qdd_aba"]))
    assert err <= 1e-12, f"qdd_aba: dynamics --tau 0 vs eval (tau = 0) differ by {err:.3e}"


def _eval(tmp_path, doc_text: str):
    f = tmp_path / "states.json"
    f.write_text(doc_text)
    return run_cli("eval", model_path(MODEL), "--gravity", GRAVITY_ARG, "--input", f,
                   check=False)


def test_eval_unknown_joint_names_state(tmp_path, joint_names):
    states = [{"q": {joint_names[0]: 0.1}} for _ in range(3)]
    states.append({"q": {"bogus joint": 0.1}})
    proc = _eval(tmp_path, json.dumps({"states": states}))
    _assert_clean_failure(proc, "bogus joint", "states[3]")


@pytest.mark.parametrize("doc", ["[]", '{"states": 3}', "{", '{"states": [{"q": [1]}]}',
                                 '{"states": [{"qd": {"x": 1}}]}'])
def test_eval_bad_document(tmp_path, doc):
    _assert_clean_failure(_eval(tmp_path, doc))


def test_eval_missing_input_file(tmp_path):
    missing = tmp_path / "nope.json"
    proc = run_cli("eval", model_path(MODEL), "--gravity", GRAVITY_ARG, "--input", missing,
                   check=False)
    _assert_clean_failure(proc, str(missing))


def test_eval_empty_batch(tmp_path):
    proc = _eval(tmp_path, '{"states": []}')
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout)["results"] == []
