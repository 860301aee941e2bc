"""`ambf-force ik --closed`: the closed-loop IK reaches the target with the loops closed.

Checked through other commands: `dynamics --closed` re-solves the closure from the IK's
actuated joints and must return the IK's configuration (passive joints included), and
`eval` (forward kinematics) must put the tool body on the target. The tree IK from the same
start (the negative control) leaves the parallelogram open.
"""
import json

from harness import model_path, run_cli

TARGET = [-0.186, -0.146, -0.323]
START = json.dumps({"OutPitchShoulder-ArmParallel": 0.3, "ArmParallel-BottomArm": -0.2})


def closed_q(path, q):
    d = json.loads(run_cli("dynamics", str(path), "--gravity", "0,0,-9.81", "--closed", "--json",
                           "--q", json.dumps(q)).stdout)
    return d


def test_closed_ik_answer_is_closed_and_on_target(tmp_path):
    path = model_path("blender-mtm")
    r = json.loads(run_cli("ik", str(path), "--frame", "WristRoll", "--pose",
                           ",".join(map(str, TARGET)), "--closed", "--q0", START).stdout)
    assert r["converged"] and r["residual"]["position"] < 1e-8
    d = closed_q(path, r["q"])
    assert d["closure_residual"] < 1e-9
    for name, v in r["q"].items():
        assert abs(d["q"][name] - v) < 1e-9, name
    states = tmp_path / "states.json"
    states.write_text(json.dumps({"states": [{"q": r["q"]}]}))
    ev = json.loads(run_cli("eval", str(path), "--input", str(states)).stdout)
    x = ev["results"][0]["body_placements"]["WristRoll"]
    p = [x[0][3], x[1][3], x[2][3]]
    assert max(abs(a - b) for a, b in zip(p, TARGET)) < 1e-8, p
    # Negative control: the tree IK moves the parallelogram's joints without closing it.
    t = json.loads(run_cli("ik", str(path), "--frame", "WristRoll", "--pose",
                           ",".join(map(str, TARGET)), "--q0", START).stdout)
    d2 = closed_q(path, t["q"])
    assert max(abs(d2["q"][n] - v) for n, v in t["q"].items()) > 1e-6
