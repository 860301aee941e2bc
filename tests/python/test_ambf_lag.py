"""scripts/ambf_lag.py finds the command latency a run had: built-in runs of the KUKA's
impedance line with one and with two steps of latency (the simulator's own delay line) are
told apart from their logs alone."""

import subprocess
import sys

import pytest

from harness import REPO, run_cli


@pytest.mark.parametrize("latency", [1, 2])
def test_the_lag_of_a_builtin_run_is_found(tmp_path, latency):
    out = tmp_path / f"lag{latency}"
    run_cli(
        "run", str(REPO / "scenarios" / "kuka_impedance_line.yaml"), "--quiet",
        "--duration", "0.8", "--set", f"latency_steps={latency}", "--out", str(out),
    )
    proc = subprocess.run(
        [sys.executable, str(REPO / "scripts" / "ambf_lag.py"), str(out / "log.csv"),
         str(REPO / "models" / "blender-kuka.yaml")],
        capture_output=True, text=True, timeout=600, check=True,
    )
    counts = {}
    for line in proc.stdout.splitlines():
        line = line.strip()
        if line.startswith("lag "):
            lag, n = line[4:].split(": ")
            counts[int(lag)] = int(n.split()[0])
    decided = sum(counts.values())
    assert decided >= 8, proc.stdout  # the motion starts at 0.25 s: 11 of 15 windows move
    assert counts[latency] == decided, proc.stdout
