"""The Python examples (examples/python) run: the AMBF-client-style loop with each
controller against the built-in simulator, and the matplotlib example when matplotlib is
installed (it is not a test requirement)."""

from __future__ import annotations

import importlib.util
import subprocess
import sys

import pytest

import harness

EXAMPLES = harness.REPO / "examples" / "python"


def run(*args, timeout=300):
    p = subprocess.run([sys.executable, *map(str, args)], capture_output=True, text=True,
                       timeout=timeout, stdin=subprocess.DEVNULL)
    assert p.returncode == 0, f"{args}\n{p.stdout[-2000:]}\n{p.stderr[-3000:]}"
    return p.stdout


@pytest.mark.parametrize("controller", ["gravity", "pd", "impedance"])
def test_ambf_client_loop(controller):
    out = run(EXAMPLES / "ambf_client_loop.py", "--controller", controller, "--seconds", "0.5")
    assert "cycles" in out and "'safe': None" in out


def test_ambf_client_loop_closed_chain_model():
    out = run(EXAMPLES / "ambf_client_loop.py", "--model", "blender-psm", "--seconds", "0.2")
    assert "cycles" in out


def test_closed_gravity_mtm():
    out = run(EXAMPLES / "closed_gravity_mtm.py", "--seconds", "0.5")
    drift = float(out.split("drift ")[1].split()[0])
    fall = float(out.split("moves ")[1].split()[0])
    assert drift < 1e-6 < 1e-3 < fall, out


def test_closed_pd_mtm():
    out = run(EXAMPLES / "closed_pd_mtm.py", "--seconds", "3")
    closed = float(out.split("loops='closed'")[1].split("s: ")[1].split()[0])
    cut = float(out.split("loops='cut'")[1].split("s: ")[1].split()[0])
    assert closed < 1e-6 < 1e-4 < cut, out


@pytest.mark.skipif(importlib.util.find_spec("matplotlib") is None,
                    reason="matplotlib is only needed by the plotting example")
def test_plot_example(tmp_path):
    png = tmp_path / "impedance.png"
    run(EXAMPLES / "plot_impedance.py", "-o", png, "--seconds", "1.0")
    assert png.stat().st_size > 10_000
