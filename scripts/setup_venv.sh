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
if [[ "$want" == "$have" ]] && "$VENV/bin/python" -c 'import pinocchio, numpy, yaml, pytest, mujoco' 2>/dev/null; then
    log "requirements up to date ($VENV)"
else
    log "installing $(basename "$REQ") into $VENV"
    export PIP_DISABLE_PIP_VERSION_CHECK=1 PIP_NO_INPUT=1
    "$VENV/bin/python" -m pip install -q -r "$REQ"
    "$VENV/bin/python" -c 'import pinocchio, numpy, yaml, pytest, mujoco; print("[setup_venv] pinocchio", pinocchio.__version__, "numpy", numpy.__version__, "pytest", pytest.__version__, "mujoco", mujoco.__version__)' >&2
    echo "$want" >"$STAMP"
fi

# The Python package ambf_force (crates/interfaces/python, PyO3 + maturin): rebuilt and
# reinstalled when any Rust source, manifest or the stub changed (stamp: hash of them all).
# SKIP_PYTHON_PACKAGE=1 skips it.
PKG="$ROOT/crates/interfaces/python"
PKG_STAMP="$VENV/.ambf-force-python.sha256"
pkg_hash() {
    (cd "$ROOT" && find crates \( -name '*.rs' -o -name Cargo.toml -o -name pyproject.toml -o -name '*.pyi' \) -not -path '*/target/*' -print0 | sort -z | xargs -0 sha256sum | cat - Cargo.toml Cargo.lock | sha256sum | cut -d' ' -f1)
}
if [[ "${SKIP_PYTHON_PACKAGE:-0}" != 1 && -f "$PKG/pyproject.toml" ]]; then
    # MATURIN_PEP517_ARGS (e.g. "--profile dev", as scripts/test.sh builds it) is part of
    # what was built.
    pkg_want="$(pkg_hash)${MATURIN_PEP517_ARGS:+ $MATURIN_PEP517_ARGS}"
    if [[ "$pkg_want" == "$(cat "$PKG_STAMP" 2>/dev/null || true)" ]] && "$VENV/bin/python" -c 'import ambf_force' 2>/dev/null; then
        log "ambf_force up to date"
    else
        log "building and installing ambf_force (crates/interfaces/python; ${MATURIN_PEP517_ARGS:-release build})"
        t0=$SECONDS
        PATH="$VENV/bin:$PATH" PIP_DISABLE_PIP_VERSION_CHECK=1 PIP_NO_INPUT=1 \
            "$VENV/bin/python" -m pip install -q --no-build-isolation --no-deps --force-reinstall "$PKG"
        "$VENV/bin/python" -c 'import ambf_force; print("[setup_venv] ambf_force", ambf_force.__version__)' >&2
        log "ambf_force built in $((SECONDS - t0)) s"
        # After the build: cargo may have updated Cargo.lock.
        echo "$(pkg_hash)${MATURIN_PEP517_ARGS:+ $MATURIN_PEP517_ARGS}" >"$PKG_STAMP"
    fi
fi
