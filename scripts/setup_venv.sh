#!/usr/bin/env bash
# Create (if missing) the Python virtual environment .venv in the repository root and
# install requirements-test.txt into it. Idempotent: when the installed set matches the
# requirements file (checked by a hash stamp and an import test) it does nothing.
#
# Environment:
#   PYTHON   interpreter used to create the venv (default: python3)
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="$ROOT/.venv"
REQ="$ROOT/requirements-test.txt"
STAMP="$VENV/.requirements-test.sha256"
PYTHON="${PYTHON:-python3}"

log() { echo "[setup_venv] $*" >&2; }

if [[ ! -x "$VENV/bin/python" ]]; then
    log "creating $VENV with $("$PYTHON" --version 2>&1)"
    rm -rf "$VENV"
    if ! "$PYTHON" -m venv "$VENV"; then
        log "ERROR: '$PYTHON -m venv' failed (on Debian: apt-get install python3-venv)"
        exit 1
    fi
fi

want="$(sha256sum "$REQ" | cut -d' ' -f1)"
have="$(cat "$STAMP" 2>/dev/null || true)"
if [[ "$want" == "$have" ]] && "$VENV/bin/python" -c 'import pinocchio, numpy, yaml, pytest' 2>/dev/null; then
    log "up to date ($VENV)"
    exit 0
fi

log "installing $(basename "$REQ") into $VENV"
export PIP_DISABLE_PIP_VERSION_CHECK=1 PIP_NO_INPUT=1
"$VENV/bin/python" -m pip install -q -r "$REQ"
"$VENV/bin/python" -c 'import pinocchio, numpy, yaml, pytest; print("[setup_venv] pinocchio", pinocchio.__version__, "numpy", numpy.__version__, "pytest", pytest.__version__)' >&2
echo "$want" >"$STAMP"
