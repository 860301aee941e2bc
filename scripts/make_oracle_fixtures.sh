#!/usr/bin/env bash
# Regenerates crates/description/tests/fixtures/oracle.json, the test oracle for the ADF loader,
# from the independent Python re-implementation of AMBF's frame and inertia math.
# Needs a venv with PyYAML and numpy:
#   python3 -m venv /tmp/oracle-venv && /tmp/oracle-venv/bin/pip install pyyaml numpy
set -euo pipefail
cd "$(dirname "$0")/.."
# The oracle (adf_oracle.py) is not part of this repository: give its path in ORACLE.
ORACLE="${ORACLE:?set ORACLE to the path of the oracle script, adf_oracle.py}"
/tmp/oracle-venv/bin/python "$ORACLE" --json models/*.yaml > crates/description/tests/fixtures/oracle.json
