#!/usr/bin/env bash
# THE test command: Rust unit/integration tests plus the independent Python check of the
# dynamics against Pinocchio (tests/python). Works from a fresh clone with only the Rust
# toolchain and python3; exits non-zero on any failure.
#
# Steps:
#   1. scripts/setup_venv.sh           (.venv with requirements-test.txt)
#   2. cargo build --release -p ambf-force   (the CLI the Python tests shell out to)
#   3. cargo test --workspace --release
#   4. .venv/bin/python -m pytest tests/python -q   (exit code 5, "no tests ran", is a failure)
#
# Extra arguments are passed to pytest, e.g. scripts/test.sh -k psm
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"

t0=$SECONDS
step() { echo; echo "==> [$((SECONDS - t0))s] $*"; }

step "python venv"
./scripts/setup_venv.sh

step "cargo build --release -p ambf-force"
cargo build --release -p ambf-force

step "cargo test --workspace --release"
cargo test --workspace --release

step "pytest tests/python"
export AMBF_FORCE_BIN="${AMBF_FORCE_BIN:-$ROOT/target/release/ambf-force}"
rc=0
.venv/bin/python -m pytest tests/python -q "$@" || rc=$?
if [[ $rc -eq 5 ]]; then
    echo "ERROR: pytest collected no tests (exit code 5)" >&2
    exit 1
elif [[ $rc -ne 0 ]]; then
    echo "ERROR: pytest failed (exit code $rc)" >&2
    exit "$rc"
fi

step "all tests passed (total $((SECONDS - t0))s)"
