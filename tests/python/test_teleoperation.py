"""`ambf_force.run_teleoperation`: the closed MTM driving the closed PSM from Python.

The binding's pair log equals the CLI's teleop.csv (a separate process); from the returned
arrays alone, the force felt at the MTM handle in steady contact is the block's force on the
PSM tool times the force scale (0.5) within 2 %, and the PSM's tool moves 0.4 x the MTM's in
free motion; rendered instead of a sensor, the wrench estimated from the PSM's joint efforts
equals the simulator's contact force in every sample of the steady contact; a bad file
raises ValueError naming its line.
"""
import csv

import numpy as np
import pytest

import ambf_force as af
from harness import REPO as ROOT, run_cli

TELE = ROOT / "scenarios" / "teleoperation"


def column(r, name):
    return r["pair"][:, r["columns"].index(name)]


def test_the_binding_equals_the_cli_and_the_handle_feels_the_block(tmp_path):
    path = TELE / "block_contact.yaml"
    r = af.run_teleoperation(str(path))
    run_cli("run", str(path), "--out", str(tmp_path), "--quiet")
    with open(tmp_path / "teleop.csv") as f:
        rows = list(csv.reader(f))
    assert rows[0] == r["columns"]
    np.testing.assert_allclose(r["pair"], np.array(rows[1:], dtype=float), rtol=1e-9, atol=1e-12)
    # Steady contact, the last 0.3 s: felt = 0.5 x contact, component by component.
    tail = slice(-300, None)
    felt = np.array([column(r, f"felt_{a}")[tail].mean() for a in "xyz"])
    contact = np.array([column(r, f"contact_{a}")[tail].mean() for a in "xyz"])
    assert np.linalg.norm(contact) > 1.0
    assert np.linalg.norm(felt - 0.5 * contact) < 0.02 * 0.5 * np.linalg.norm(contact)
    assert r["master"]["log"].shape[0] == r["slave"]["log"].shape[0] == r["pair"].shape[0]


def test_the_estimate_from_the_psm_efforts_is_the_contact_force():
    overrides = {
        "teleoperation.architecture": "force_reflecting",
        "teleoperation.environment_wrench": "estimated",
        "teleoperation.passivity": "off",
    }
    r = af.run_teleoperation(str(TELE / "block_contact.yaml"), overrides)
    tail = slice(-300, None)
    contact = np.stack([column(r, f"contact_{a}")[tail] for a in "xyz"], axis=1)
    estimate = np.stack([column(r, f"estimate_{a}")[tail] for a in "xyz"], axis=1)
    assert np.linalg.norm(contact, axis=1).min() > 1.0
    np.testing.assert_allclose(estimate, contact, rtol=0, atol=1e-6 * np.abs(contact).max())
    assert abs(r["summary"]["estimated_force"] - r["summary"]["contact_force"]) < 1e-6
    assert r["summary"]["contact_measured"] is True


def test_free_motion_scales_the_motion_by_0_4():
    r = af.run_teleoperation(str(TELE / "free_motion.yaml"))
    # The slave's tool positions from its own log; the camera is the slave's world frame.
    slave = r["slave"]
    xyz = np.stack([slave["log"][:, slave["columns"].index(c)] for c in ("x", "y", "z")], axis=1)
    travel = xyz[-1] - xyz[0]
    # The hand moved the master 5 cm along the camera's y.
    assert abs(travel[1] - 0.4 * 0.05) < 1e-3, travel
    assert np.linalg.norm(travel[[0, 2]]) < 1e-3, travel
    assert r["summary"]["worst_net_output"] <= 1e-9 * r["summary"]["exchanged"]


def test_the_stiff_wall_with_the_tanks_gives_out_no_energy_and_stays_on_the_wall():
    r = af.run_teleoperation(str(TELE / "stiff_wall.yaml"))
    s = r["summary"]
    assert s["worst_net_output"] <= 1e-9 * s["exchanged"], s["worst_net_output"]
    assert s["contact_force"] > 1.0, s["contact_force"]
    # The tanks held back what the delayed coupling asked for (predicted work, J).
    assert s["withheld"] > 0.0


def test_a_bad_teleoperation_file_raises_naming_the_line(tmp_path):
    text = (TELE / "free_motion.yaml").read_text().replace("  slave: psm", "  slave: ecm")
    bad = tmp_path / "bad.yaml"
    bad.write_text(text.replace("../../models/", str(ROOT / "models") + "/"))
    with pytest.raises(ValueError, match=r"bad\.yaml:\d+:\d+.*'ecm', which is not one of `robots`"):
        af.run_teleoperation(str(bad), duration=0.01)
