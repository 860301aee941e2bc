"""URDF import (`ambf_force.Model.from_urdf`) checked against Pinocchio's own URDF parser.

For iiwa, hyq and atlas (models/rbd-benchmarks) and for a synthetic URDF written here that
exercises what those files do not (fixed joints carrying mass and carrying moving joints,
continuous and prismatic joints, unnormalised and oblique axes, negative axes, inertial
origins with rpy, full inertia tensors, a branch): both load the file with a fixed base and
evaluate N_STATES random states (q within the limits, qd, qdd, tau in [-1, 1]); joints are
matched by name. Compared: the world placement of every URDF link frame, RNEA, CRBA, ABA and
g, each to RTOL (1e-9) both elementwise and normwise (see harness.py).
"""

from __future__ import annotations

import numpy as np
import pytest

import harness
from harness import RTOL, elementwise_err, normwise_err, worst_state

import ambf_force as af  # installed into .venv by scripts/setup_venv.sh

BENCHMARKS = harness.REPO / "models" / "rbd-benchmarks"

FEATURES_URDF = """<?xml version="1.0"?>
<robot name="features">
  <link name="base">
    <inertial><origin xyz="0.1 0 0"/><mass value="7"/>
      <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
  </link>
  <link name="upper">
    <inertial>
      <origin xyz="0.05 -0.02 0.3" rpy="0.4 -0.7 1.1"/>
      <mass value="2.5"/>
      <inertia ixx="0.09" ixy="0.004" ixz="-0.003" iyy="0.07" iyz="0.002" izz="0.02"/>
    </inertial>
  </link>
  <link name="bracket">
    <inertial>
      <origin xyz="0.02 0.01 -0.04" rpy="-0.3 0.2 0.9"/>
      <mass value="0.8"/>
      <inertia ixx="0.004" ixy="-0.0002" ixz="0.0001" iyy="0.003" iyz="0.0003" izz="0.002"/>
    </inertial>
  </link>
  <link name="slider">
    <inertial>
      <origin xyz="0 0.03 0.01" rpy="0.1 0.2 0.3"/>
      <mass value="1.2"/>
      <inertia ixx="0.006" ixy="0.0005" ixz="0" iyy="0.005" iyz="-0.0004" izz="0.004"/>
    </inertial>
  </link>
  <link name="wrist">
    <inertial>
      <origin xyz="0.01 0 0.05" rpy="1.2 0 -0.4"/>
      <mass value="0.6"/>
      <inertia ixx="0.002" ixy="0" ixz="0.0001" iyy="0.0025" iyz="0" izz="0.001"/>
    </inertial>
  </link>
  <link name="tool_frame"/>
  <link name="finger">
    <inertial>
      <origin xyz="0.03 0.0 0.0"/>
      <mass value="0.2"/>
      <inertia ixx="0.0002" ixy="0" ixz="0" iyy="0.0003" iyz="0" izz="0.0003"/>
    </inertial>
  </link>
  <link name="side_arm">
    <inertial>
      <origin xyz="0.2 0.1 0" rpy="0 0.5 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.01" ixy="0.001" ixz="0.002" iyy="0.03" iyz="0" izz="0.025"/>
    </inertial>
  </link>
  <joint name="shoulder" type="revolute">
    <parent link="base"/><child link="upper"/>
    <origin xyz="0 0 0.4" rpy="0.1 0.2 -0.3"/>
    <axis xyz="0 2 0"/>
    <limit lower="-2" upper="2" effort="50" velocity="3"/>
  </joint>
  <joint name="bracket_fix" type="fixed">
    <parent link="upper"/><child link="bracket"/>
    <origin xyz="0.01 0.02 0.5" rpy="0.5 -0.25 0.75"/>
    <axis xyz="0 0 0"/>
  </joint>
  <joint name="extend" type="prismatic">
    <parent link="bracket"/><child link="slider"/>
    <origin xyz="0 0.05 0.1" rpy="0 0.3 0"/>
    <axis xyz="0.3 -0.5 0.8"/>
    <limit lower="-0.1" upper="0.3" effort="100" velocity="1"/>
    <dynamics damping="0.5"/>
  </joint>
  <joint name="wrist_roll" type="continuous">
    <parent link="slider"/><child link="wrist"/>
    <origin xyz="0 0 0.2" rpy="-0.2 0 0.6"/>
    <axis xyz="0 0 -1"/>
  </joint>
  <joint name="tool_fix" type="fixed">
    <parent link="wrist"/><child link="tool_frame"/>
    <origin xyz="0 0 0.1" rpy="3.14159 0 0"/>
  </joint>
  <joint name="finger_joint" type="revolute">
    <parent link="tool_frame"/><child link="finger"/>
    <origin xyz="0.02 0 0.01"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-0.5" upper="1.0" effort="5" velocity="2"/>
  </joint>
  <joint name="side" type="revolute">
    <parent link="base"/><child link="side_arm"/>
    <origin xyz="0.1 -0.2 0.1" rpy="0 0 1.0"/>
    <axis xyz="0.2 0.9 -0.1"/>
    <limit lower="-1.5" upper="1.5" effort="20" velocity="2"/>
  </joint>
</robot>
"""

QUANTITIES = ["link_placements", "tau", "M", "qdd_aba", "g"]


def _urdf_path(name: str, tmp_path_factory):
    if name == "features":
        p = tmp_path_factory.mktemp("urdf") / "features.urdf"
        p.write_text(FEATURES_URDF)
        return p
    return BENCHMARKS / f"{name}.urdf"


def _pin_link_frames(pmodel, links):
    import pinocchio as pin

    fids = []
    for l in links:
        assert pmodel.existFrame(l, pin.BODY), f"Pinocchio has no body frame for link {l!r}"
        fids.append(pmodel.getFrameId(l, pin.BODY))
    return fids


@pytest.fixture(scope="module", params=["iiwa", "hyq", "atlas", "features"])
def case(request, tmp_path_factory):
    import pinocchio as pin

    name = request.param
    path = _urdf_path(name, tmp_path_factory)
    pmodel = harness.load_pinocchio(path)
    ours = af.Model.from_urdf(str(path))
    states = harness.random_states(pmodel)
    order = ours.joint_names
    assert sorted(order) == sorted(harness.joint_names(pmodel)), (
        f"joints: ours {order} vs Pinocchio {harness.joint_names(pmodel)}")
    perm = np.array([pmodel.joints[pmodel.getJointId(n)].idx_v for n in order])
    links = ours.body_names  # every URDF link
    fids = _pin_link_frames(pmodel, links)

    pdata = pmodel.createData()
    o = {k: [] for k in QUANTITIES}
    r = {k: [] for k in QUANTITIES}
    for st in states:
        q = np.array([st["q"][n] for n in order])
        qd = np.array([st["qd"][n] for n in order])
        qdd = np.array([st["qdd"][n] for n in order])
        tau = np.array([st["tau"][n] for n in order])
        placements = ours.body_placements(q)
        o["link_placements"].append([placements[l] for l in links])
        o["tau"].append(ours.rnea(q, qd, qdd))
        o["M"].append(ours.crba(q))
        o["qdd_aba"].append(ours.aba(q, qd, tau))
        o["g"].append(ours.gravity(q))

        pq, pv, pa, ptau = harness.to_pin_vectors(pmodel, st)
        pin.forwardKinematics(pmodel, pdata, pq)
        pin.updateFramePlacements(pmodel, pdata)
        r["link_placements"].append([pdata.oMf[f].homogeneous.copy() for f in fids])
        r["tau"].append(pin.rnea(pmodel, pdata, pq, pv, pa)[perm].copy())
        M = pin.crba(pmodel, pdata, pq).copy()
        M = np.triu(M) + np.triu(M, 1).T
        r["M"].append(M[np.ix_(perm, perm)])
        r["qdd_aba"].append(pin.aba(pmodel, pdata, pq, pv, ptau)[perm].copy())
        r["g"].append(pin.computeGeneralizedGravity(pmodel, pdata, pq)[perm].copy())
    return dict(
        name=name, path=path, pmodel=pmodel, ours=ours, states=states, order=order,
        o={k: np.array(v, dtype=float) for k, v in o.items()},
        r={k: np.array(v, dtype=float) for k, v in r.items()},
    )


@pytest.mark.parametrize("qty", QUANTITIES)
def test_matches_pinocchio(case, qty):
    a, b = case["o"][qty], case["r"][qty]
    assert a.shape == b.shape, f"{qty}: shape ours {a.shape} vs Pinocchio {b.shape}"
    assert len(a) == harness.N_STATES
    e1 = elementwise_err(a, b)
    e2 = normwise_err(a, b)
    s = worst_state(a, b)
    harness.ERRORS[("urdf:" + case["name"], qty)] = (e1, e2, s)
    assert e1 <= RTOL and e2 <= RTOL, (
        f"{case['name']} {qty}: elementwise {e1:.3e}, normwise {e2:.3e} > {RTOL:.0e} "
        f"(worst state #{s}: q = {case['states'][s]['q']})")


def test_structure(case):
    """Names, joint kinds and limits as Pinocchio reads them; the moving mass."""
    pm, ours = case["pmodel"], case["ours"]
    assert ours.nv == pm.nv
    assert ours.source_format == "URDF"
    assert "format     URDF" in ours.inspect()
    for k, n in enumerate(case["order"]):
        jm = pm.joints[pm.getJointId(n)]
        if jm.nq == 2:  # continuous
            assert ours.lower[k] == -np.inf and ours.upper[k] == np.inf, n
        else:
            assert ours.lower[k] == pm.lowerPositionLimit[jm.idx_q], n
            assert ours.upper[k] == pm.upperPositionLimit[jm.idx_q], n
        short = jm.shortname().removeprefix("JointModel")  # RY, RUBZ, PX, PrismaticUnaligned...
        kind = "prismatic" if short.startswith("P") else "revolute"
        assert ours.joint_kinds[k] == kind, f"{n}: {jm.shortname()}"
    moving = sum(pm.inertias[j].mass for j in range(1, pm.njoints))
    assert abs(ours.total_mass - moving) <= 1e-12 * moving


def test_gravity_override(case):
    import pinocchio as pin

    g = np.array([0.7, -1.3, -3.0])
    ours = af.Model.from_urdf(str(case["path"]), gravity=g)
    assert np.array_equal(ours.gravity_vector, g)
    pm = case["pmodel"].copy()
    pm.gravity = pin.Motion(g, np.zeros(3))
    pd = pm.createData()
    perm = np.array([pm.joints[pm.getJointId(n)].idx_v for n in case["order"]])
    for st in case["states"][:20]:
        q = np.array([st["q"][n] for n in case["order"]])
        pq, _, _, _ = harness.to_pin_vectors(pm, st)
        ref = pin.computeGeneralizedGravity(pm, pd, pq)[perm]
        assert elementwise_err(ours.gravity(q), ref) <= RTOL


def test_bad_urdf_raises_value_error_with_the_line(tmp_path):
    bad = tmp_path / "bad.urdf"
    text = FEATURES_URDF.replace('<child link="slider"/>', '<child link="slidr"/>')
    bad.write_text(text)
    line = next(i for i, l in enumerate(text.splitlines(), 1) if 'link="slidr"' in l)
    with pytest.raises(ValueError) as e:
        af.Model.from_urdf(str(bad))
    msg = str(e.value)
    assert f"bad.urdf:{line}:" in msg, msg
    assert "joint extend" in msg and "did you mean 'slider'?" in msg, msg

    floating = tmp_path / "floating.urdf"
    floating.write_text(FEATURES_URDF.replace('type="continuous"', 'type="floating"'))
    with pytest.raises(ValueError, match="joint wrist_roll: joint type 'floating' is not supported yet"):
        af.Model.from_urdf(floating)
    notxml = tmp_path / "notxml.urdf"
    notxml.write_text("<robot name='x'>\n<link name='a'>\n</robot>\n")
    with pytest.raises(ValueError, match=r"notxml\.urdf:3:.*not a valid XML file"):
        af.Model.from_urdf(str(notxml))
    with pytest.raises(FileNotFoundError, match="no such model file"):
        af.Model.from_urdf(str(tmp_path / "missing.urdf"))
    with pytest.raises(ValueError, match="gravity"):
        af.Model.from_urdf(str(BENCHMARKS / "iiwa.urdf"), gravity=(0, 0))
