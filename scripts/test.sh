#!/usr/bin/env bash
# THE test command: Rust unit/integration tests plus the independent Python check of the
# dynamics against Pinocchio (tests/python). Works from a fresh clone with only the Rust
# toolchain and python3 (no stdin needed); exits non-zero on any failure.
#
# Steps (every step runs even if an earlier one failed, except pytest, which needs the
# venv and the CLI binary):
#   1. scripts/setup_venv.sh                 .venv with requirements-test.txt
#      scripts/setup_ros.sh                  Debian's ROS 1 packages (rospy, genmsg, rosmaster)
#                                            for the ROS layer's tests, which then must run
#                                            (AMBF_REQUIRE_ROS=1) instead of skipping
#   2. cargo test --workspace --no-run       the Rust tests and the CLI that tests/python
#                                            shell out to (target/debug/ambf-force: the CLI's
#                                            own tests need it built)
#   3. cargo test --workspace                Rust tests
#   4. .venv/bin/python -m pytest tests/python -q   (exit 5, "no tests collected", fails)
#
# Everything builds in the debug (test) profile by default, the Python package included
# (MATURIN_PEP517_ARGS="--profile dev"): the release profile has fat LTO and one codegen
# unit, which made `cargo test --workspace --release` take 5m40s from scratch vs 3m10s for
# the debug build on the 2-core machine, and each release build (the CLI, the Python
# package) cost another 5 to 8 minutes, while the tests run in seconds either way (the dev
# profile optimises every dependency at -O3 and our crates at -O1). TEST_PROFILE=release
# switches all of it to release.
#
# Extra arguments go to pytest, e.g. scripts/test.sh -k psm
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"

t0=$SECONDS
step() { echo; echo "==> [$((SECONDS - t0))s] $*"; }
failed=()

release=0
[[ "${TEST_PROFILE:-debug}" == "release" ]] && release=1
if ((!release)); then
    export MATURIN_PEP517_ARGS="${MATURIN_PEP517_ARGS---profile dev}"
fi

step "python venv (scripts/setup_venv.sh)"
venv_ok=1
./scripts/setup_venv.sh || { venv_ok=0; failed+=("setup_venv.sh"); }

step "ROS 1 packages (scripts/setup_ros.sh)"
if ./scripts/setup_ros.sh; then
    export AMBF_REQUIRE_ROS="${AMBF_REQUIRE_ROS:-1}"
else
    failed+=("setup_ros.sh")
fi

profile=()
bin_dir=debug
if ((release)); then
    profile=(--release)
    bin_dir=release
fi

step "cargo test --workspace ${profile[*]} --no-run (the tests and the CLI)"
build_ok=1
cargo test --workspace "${profile[@]}" --no-run || { build_ok=0; failed+=("cargo test --no-run"); }
[[ -x "target/$bin_dir/ambf-force" ]] || { build_ok=0; failed+=("target/$bin_dir/ambf-force missing"); }

step "cargo test --workspace ${profile[*]}"
cargo test --workspace "${profile[@]}" || failed+=("cargo test")

step "pytest tests/python"
if ((venv_ok && build_ok)); then
    export AMBF_FORCE_BIN="${AMBF_FORCE_BIN:-$ROOT/target/$bin_dir/ambf-force}"
    rc=0
    .venv/bin/python -m pytest tests/python -q "$@" || rc=$?
    if [[ $rc -eq 5 ]]; then
        echo "ERROR: pytest collected no tests (exit code 5)" >&2
        failed+=("pytest: no tests")
    elif [[ $rc -ne 0 ]]; then
        failed+=("pytest (exit code $rc)")
    fi
else
    echo "skipped: the venv or the CLI build failed" >&2
    failed+=("pytest not run")
fi

if ((${#failed[@]})); then
    step "FAILED: $(IFS=';'; echo "${failed[*]}")"
    exit 1
fi
step "all tests passed (total $((SECONDS - t0))s)"
