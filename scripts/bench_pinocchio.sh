#!/usr/bin/env bash
# Benchmark ambf-force against Pinocchio (C++) on the same models, same machine, same run,
# and write BENCHMARKS.md in the repository root.
#
# Usage:
#   scripts/bench_pinocchio.sh [options] [EXTRA_MODEL ...]
#
#   EXTRA_MODEL      an AMBF YAML model (exported to URDF with our CLI, then benchmarked by both
#                    engines) or a .urdf file (benchmarked as is; ours runs on it only if our
#                    CLI accepts a URDF). Default models: models/blender-kuka.yaml and
#                    models/blender-mtm.yaml; extra models are appended.
#   --only           run only the models given on the command line, not the default list
#   --passes K       independent passes per model (default 3); each pass runs ours, then each
#                    peer; the table shows the median over passes of each pass's median-of-3
#   --n N            calls per timed run, for ours (--calls N) and the peers (default: each
#                    tool's own: ours 200 000, the peers 1e6 for nv <= 12)
#   --build B        which build of ours to run: portable (the default build: .cargo/config.toml,
#                    x86-64-v3 on x86-64; target/release), native (RUSTFLAGS="-C
#                    target-cpu=native"; target/native/release) or both (default: both)
#   --cpu-clock      time every engine with its thread's CPU clock instead of the wall clock
#                    (robust to other processes on a shared machine)
#   --no-dynibo      skip the dynibo peer even if scripts/bench/dynibo/ exists
#   --no-native      skip the -march=native header-only Pinocchio build
#   --no-report      do not (re)write BENCHMARKS.md
#   --build-only     set up the venv and compile the harnesses, then stop
#   --report-only    rewrite BENCHMARKS.md from the results of the last run (no benchmarking)
#   -h, --help       this text
#
# Environment:
#   BENCH_VENV       venv to create/reuse (default: REPO/.venv-bench)
#   PIN_PIP_SPECS    pip specs (default: "pin==4.1.0 cmeel-eigen==3.4.1 cmeel-urdfdom-headers==3.0.0")
#   CXX              C++ compiler (default g++)
#
# What it does:
#   1. makes/reuses the venv with the `pin` wheel (ships Pinocchio's headers and
#      libpinocchio_*.so) plus Eigen and urdfdom headers (needed only to compile C++);
#   2. compiles scripts/bench/pinocchio_bench.cpp twice (generic with the wheel's URDF parser;
#      -march=native header-only), cached under target/bench-cpp/ by a hash of the source, the
#      flags and the Pinocchio version (a fresh compile: ~3.5 min per build on an idle machine,
#      up to ~12 min when the 2 cores are shared; the two builds run in parallel);
#   3. builds `cargo build --release -p ambf-force` (portable) and/or the same with
#      RUSTFLAGS="-C target-cpu=native" into target/native, and, if present, the dynibo peer;
#   4. for each model: exports a URDF with `ambf-force export-urdf` (spanning tree, loops cut),
#      runs `ambf-force bench MODEL --json` (each build), the Pinocchio harness (and dynibo);
#      raw JSON goes to target/bench-cpp/results/; then cross-checks that both engines see the
#      same model (`ambf-force dynamics` against Pinocchio's RNEA and g at one random state);
#   5. writes BENCHMARKS.md.
#
# Pitfall: code compiled with -march=native (32/64-byte Eigen alignment) that shares Model/Data
# with the wheel's URDF parser (libpinocchio_parsers.so, generic x86-64, 16 bytes) segfaults.
# So the generic build parses the URDF and dumps the model as text for the native build.
set -euo pipefail

ORIG_ARGS="$*"
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"

PASSES=3
NCALLS=""
ONLY=0
WITH_DYNIBO=1
WITH_NATIVE=1
REPORT=1
BUILD_ONLY=0
REPORT_ONLY=0
BUILD=both
CPU_CLOCK=0
EXTRA=()
while [ $# -gt 0 ]; do
  case "$1" in
    --passes) PASSES="$2"; shift 2 ;;
    --n) NCALLS="$2"; shift 2 ;;
    --only) ONLY=1; shift ;;
    --build) BUILD="$2"; shift 2 ;;
    --cpu-clock) CPU_CLOCK=1; shift ;;
    --no-dynibo) WITH_DYNIBO=0; shift ;;
    --no-native) WITH_NATIVE=0; shift ;;
    --no-report) REPORT=0; shift ;;
    --build-only) BUILD_ONLY=1; shift ;;
    --report-only) REPORT_ONLY=1; shift ;;
    -h|--help) sed -n '2,/^set -euo/p' "$0" | sed '$d' | sed 's/^# \{0,1\}//'; exit 0 ;;
    -*) echo "unknown option $1" >&2; exit 2 ;;
    *) EXTRA+=("$1"); shift ;;
  esac
done

case "$BUILD" in portable|native|both) ;; *) echo "--build: portable, native or both" >&2; exit 2 ;; esac

MODELS=()
if [ "$ONLY" = 0 ]; then MODELS=(models/blender-kuka.yaml models/blender-mtm.yaml); fi
MODELS+=("${EXTRA[@]+"${EXTRA[@]}"}")
if [ "${#MODELS[@]}" = 0 ]; then echo "no models" >&2; exit 2; fi

OUT="$ROOT/target/bench-cpp"
RES="$OUT/results"
mkdir -p "$OUT" "$RES"
log() { echo "[bench] $*" >&2; }

# ---------------------------------------------------------------- 1. venv with the pin wheel
VENV="${BENCH_VENV:-$ROOT/.venv-bench}"
PIN_PIP_SPECS="${PIN_PIP_SPECS:-pin==4.1.0 cmeel-eigen==3.4.1 cmeel-urdfdom-headers==3.0.0}"
if [ ! -x "$VENV/bin/python" ]; then
  log "creating venv $VENV"
  python3 -m venv "$VENV"
fi
PY="$VENV/bin/python"
prefix() { "$PY" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"] + "/cmeel.prefix")'; }
P="$(prefix)"
if [ ! -f "$P/include/pinocchio/config.hpp" ] || [ ! -d "$P/include/eigen3/Eigen" ] \
   || [ ! -d "$P/include/urdfdom_headers" ] || [ ! -f "$P/lib/libpinocchio_parsers.so" ]; then
  log "pip install $PIN_PIP_SPECS (into $VENV)"
  # shellcheck disable=SC2086
  "$VENV/bin/pip" install -q $PIN_PIP_SPECS
  P="$(prefix)"
fi
PIN_VERSION="$(sed -n 's/^# *define PINOCCHIO_VERSION "\(.*\)"/\1/p' "$P/include/pinocchio/config.hpp")"
UH_VER="$("$PY" -c 'import importlib.metadata as m; print(m.version("cmeel-urdfdom-headers"))' 2>/dev/null || echo 3.0.0)"
IFS=. read -r UH_MAJ UH_MIN UH_PAT _ <<<"$UH_VER.0.0"
log "Pinocchio $PIN_VERSION, urdfdom_headers $UH_VER, prefix $P"

# ---------------------------------------------------------------- 2. compile the harness (cached)
# Two builds of the same source:
#   generic: -O3, no -march, URDF parser from the wheel (libpinocchio_parsers.so)
#   native:  -O3 -march=native, header-only, no URDF parser; it reads a text dump of the model
#            that the generic build writes (`--dump`), see the header of pinocchio_bench.cpp
CXX="${CXX:-g++}"
SRC="$ROOT/scripts/bench/pinocchio_bench.cpp"
BASEFLAGS=(-std=c++17 -O3 -DNDEBUG
  -DBOOST_MPL_LIMIT_LIST_SIZE=30 -DBOOST_MPL_LIMIT_VECTOR_SIZE=30
  -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS -DBOOST_FUSION_INVOKE_MAX_ARITY=12)
GEN_FLAGS=("${BASEFLAGS[@]}" -DPINOCCHIO_WITH_URDFDOM
  "-DPINOCCHIO_URDFDOM_HEADERS_MAJOR_VERSION=$UH_MAJ"
  "-DPINOCCHIO_URDFDOM_HEADERS_MINOR_VERSION=$UH_MIN"
  "-DPINOCCHIO_URDFDOM_HEADERS_PATCH_VERSION=$UH_PAT")
NAT_FLAGS=("${BASEFLAGS[@]}" -march=native)
INCS=(-I"$P/include" -I"$P/include/eigen3" -I"$P/include/pinocchio/deprecated")
GEN_INCS=("${INCS[@]}" -I"$P/include/urdfdom_headers" -I"$P/include/urdfdom")
GEN_LIBS=(-L"$P/lib" -Wl,-rpath,"$P/lib" -lpinocchio_parsers -lpinocchio_default
  -lpinocchio_collision -lcoal -lurdfdom_model -lboost_filesystem -lboost_serialization)
cachekey() { { cat "$SRC"; echo "$*"; echo "pin=$PIN_VERSION"; "$CXX" --version | head -1;
  if [ "${1:-}" = native ]; then grep -m1 '^flags' /proc/cpuinfo || true; fi; } | sha256sum | cut -c1-16; }
GEN_BIN="$OUT/pinocchio_bench-generic-$(cachekey generic "${GEN_FLAGS[*]} ${GEN_LIBS[*]}")"
NAT_BIN="$OUT/pinocchio_bench-native-$(cachekey native "${NAT_FLAGS[*]}")"
[ "$WITH_NATIVE" = 1 ] || NAT_BIN=""
COMPILE_NOTE="cached binaries"
if [ ! -x "$GEN_BIN" ] || { [ -n "$NAT_BIN" ] && [ ! -x "$NAT_BIN" ]; }; then
  log "compiling $SRC with $CXX (a few minutes per build; the two builds run in parallel) ..."
  t0=$(date +%s)
  pids=()
  if [ ! -x "$GEN_BIN" ]; then
    log "  generic -> $GEN_BIN (log $GEN_BIN.log)"
    ( "$CXX" "${GEN_FLAGS[@]}" "${GEN_INCS[@]}" "$SRC" -o "$GEN_BIN.tmp" "${GEN_LIBS[@]}" > "$GEN_BIN.log" 2>&1 \
      && mv "$GEN_BIN.tmp" "$GEN_BIN" || { tail -30 "$GEN_BIN.log" >&2; exit 1; } ) & pids+=($!)
  fi
  if [ -n "$NAT_BIN" ] && [ ! -x "$NAT_BIN" ]; then
    log "  native  -> $NAT_BIN (log $NAT_BIN.log)"
    ( "$CXX" "${NAT_FLAGS[@]}" "${INCS[@]}" "$SRC" -o "$NAT_BIN.tmp" > "$NAT_BIN.log" 2>&1 \
      && mv "$NAT_BIN.tmp" "$NAT_BIN" || { tail -30 "$NAT_BIN.log" >&2; exit 1; } ) & pids+=($!)
  fi
  fail=0
  for pid in "${pids[@]}"; do wait "$pid" || fail=1; done
  [ "$fail" = 0 ] || { log "ERROR: compiling the Pinocchio harness failed"; exit 1; }
  COMPILE_NOTE="compiled in $(( $(date +%s) - t0 )) s wall (generic and native builds in parallel)"
  log "$COMPILE_NOTE"
fi
ln -sf "$(basename "$GEN_BIN")" "$OUT/pinocchio_bench"
[ -n "$NAT_BIN" ] && ln -sf "$(basename "$NAT_BIN")" "$OUT/pinocchio_bench_native"
PIN_COMPILE_CMD="generic: $CXX ${GEN_FLAGS[*]} -I\$P/include -I\$P/include/eigen3 -I\$P/include/pinocchio/deprecated -I\$P/include/urdfdom_headers -I\$P/include/urdfdom scripts/bench/pinocchio_bench.cpp -L\$P/lib -Wl,-rpath,\$P/lib -lpinocchio_parsers -lpinocchio_default -lpinocchio_collision -lcoal -lurdfdom_model -lboost_filesystem -lboost_serialization
native:  $CXX ${NAT_FLAGS[*]} -I\$P/include -I\$P/include/eigen3 -I\$P/include/pinocchio/deprecated scripts/bench/pinocchio_bench.cpp"

if [ "$BUILD_ONLY" = 1 ]; then log "build only: done"; exit 0; fi

# ---------------------------------------------------------------- 3. our CLI and the dynibo peer
# Our builds: "portable" is the default build (.cargo/config.toml: x86-64-v3 on x86-64),
# "native" the same sources with RUSTFLAGS="-C target-cpu=native" (RUSTFLAGS replaces the
# config's flags) in its own target directory. The portable CLI also exports the URDFs and
# runs the cross-check.
portable_flags() { sed -n 's/^rustflags *= *//p' "$ROOT/.cargo/config.toml" | head -1; }
OURS_BUILDS=()
[ "$BUILD" = native ] || OURS_BUILDS+=(portable)
[ "$BUILD" = portable ] || OURS_BUILDS+=(native)
CLI="$ROOT/target/release/ambf-force"
CLI_NATIVE="$ROOT/target/native/release/ambf-force"
log "cargo build --release -p ambf-force (portable: $(portable_flags))"
if ! cargo build --release -p ambf-force >&2; then
  log "WARNING: cargo build --release -p ambf-force failed; using the existing binary if there is one"
fi
if [ "$BUILD" != portable ]; then
  log "RUSTFLAGS=\"-C target-cpu=native\" cargo build --release -p ambf-force (target/native)"
  if ! CARGO_TARGET_DIR="$ROOT/target/native" RUSTFLAGS="-C target-cpu=native" \
       cargo build --release -p ambf-force >&2; then
    log "WARNING: the native build failed; using the existing binary if there is one"
  fi
fi
cli_of() { if [ "$1" = native ]; then echo "$CLI_NATIVE"; else echo "$CLI"; fi; }
engine_of() { if [ "$1" = native ]; then echo ours_native; else echo ours; fi; }
HAVE_EXPORT=0; HAVE_BENCH=0
HELP=""
[ -x "$CLI" ] && HELP="$("$CLI" --help 2>&1 || true)"
grep -q 'export-urdf' <<<"$HELP" && HAVE_EXPORT=1
grep -qE '^\s+bench\b' <<<"$HELP" && HAVE_BENCH=1
[ "$HAVE_EXPORT" = 1 ] || log "WARNING: '$CLI' has no export-urdf subcommand; YAML models are skipped for the peers"
[ "$HAVE_BENCH" = 1 ] || log "WARNING: '$CLI' has no bench subcommand; the 'ours' column stays empty"

DYNIBO_BIN=""
DYNIBO_DIR="$ROOT/scripts/bench/dynibo"
if [ "$WITH_DYNIBO" = 1 ] && [ -f "$DYNIBO_DIR/Cargo.toml" ]; then
  log "building the dynibo peer (scripts/bench/dynibo)"
  if CARGO_TARGET_DIR="$OUT/dynibo-target" RUSTFLAGS="-C target-cpu=native" \
     cargo build --release --manifest-path "$DYNIBO_DIR/Cargo.toml" >&2; then
    DYNIBO_BIN="$OUT/dynibo-target/release/dynibo_bench"
  else
    log "WARNING: dynibo peer failed to build; skipped"
  fi
fi

# ---------------------------------------------------------------- 4. run
RUNLIST="$RES/runlist.txt"
if [ "$REPORT_ONLY" = 1 ]; then
  [ -f "$RUNLIST" ] || { log "no previous run in $RES"; exit 1; }
  if [ -f "$RES/run.env" ]; then . "$RES/run.env"; fi
  MODELS=()
fi
NARGS=()
OURS_ARGS=(--gravity 0,0,-9.81 --json --runs 3)
if [ -n "$NCALLS" ]; then NARGS=("$NCALLS"); OURS_ARGS+=(--calls "$NCALLS"); fi
if [ "$CPU_CLOCK" = 1 ]; then NARGS+=(--cpu-clock); OURS_ARGS+=(--cpu-clock); fi
if [ "$REPORT_ONLY" = 0 ]; then
  : > "$RUNLIST"
  RUN_DATE="$(date -u '+%Y-%m-%d %H:%M UTC')"
  printf 'ORIG_ARGS=%q\nPASSES=%q\nNCALLS=%q\nCOMPILE_NOTE=%q\nRUN_DATE=%q\nCPU_CLOCK=%q\nBUILD=%q\nPORTABLE_FLAGS=%q\n' \
    "$ORIG_ARGS" "$PASSES" "$NCALLS" "$COMPILE_NOTE" "$RUN_DATE" "$CPU_CLOCK" "$BUILD" "$(portable_flags)" > "$RES/run.env"
fi
for MODEL in "${MODELS[@]+"${MODELS[@]}"}"; do
  if [ ! -f "$MODEL" ]; then log "WARNING: $MODEL not found; skipped"; continue; fi
  NAME="$(basename "$MODEL")"; NAME="${NAME%.*}"
  case "$MODEL" in
    *.urdf|*.URDF) URDF="$MODEL" ;;
    *)
      URDF="$OUT/$NAME.urdf"
      if [ "$HAVE_EXPORT" = 1 ]; then
        log "$NAME: $CLI export-urdf $MODEL --gravity 0,0,-9.81 -o $URDF"
        "$CLI" export-urdf "$MODEL" --gravity 0,0,-9.81 -o "$URDF" >&2 || { log "WARNING: export failed"; rm -f "$URDF"; }
      else
        rm -f "$URDF"
      fi ;;
  esac
  rm -f "$RES/$NAME".*.json "$RES/$NAME".*.log
  PINMODEL="$OUT/$NAME.pinmodel"
  rm -f "$PINMODEL"
  if [ -f "$URDF" ]; then
    "$GEN_BIN" --dump "$URDF" > "$PINMODEL" 2> "$RES/$NAME.dump.log" \
      || { log "WARNING: model dump failed (see $RES/$NAME.dump.log); no native Pinocchio, no cross-check"; rm -f "$PINMODEL"; }
  fi
  for ((pass = 1; pass <= PASSES; pass++)); do
    if [ "$HAVE_BENCH" = 1 ]; then
      for B in "${OURS_BUILDS[@]}"; do
        E="$(engine_of "$B")"
        log "$NAME pass $pass/$PASSES: ours ($B build)"
        if ! "$(cli_of "$B")" bench "$MODEL" "${OURS_ARGS[@]}" > "$RES/$NAME.$E.$pass.json" 2> "$RES/$NAME.$E.$pass.log"; then
          log "WARNING: ours ($B) failed on $MODEL (see $RES/$NAME.$E.$pass.log)"; rm -f "$RES/$NAME.$E.$pass.json"
        fi
      done
    fi
    if [ -f "$URDF" ]; then
      log "$NAME pass $pass/$PASSES: pinocchio (generic)"
      if ! "$GEN_BIN" "$URDF" "${NARGS[@]+"${NARGS[@]}"}" > "$RES/$NAME.pinocchio.$pass.json" 2> "$RES/$NAME.pinocchio.$pass.log"; then
        log "WARNING: pinocchio failed on $URDF (see $RES/$NAME.pinocchio.$pass.log)"; rm -f "$RES/$NAME.pinocchio.$pass.json"
      fi
      if [ -n "$NAT_BIN" ] && [ -f "$PINMODEL" ]; then
        log "$NAME pass $pass/$PASSES: pinocchio (native)"
        if ! "$NAT_BIN" "$PINMODEL" "${NARGS[@]+"${NARGS[@]}"}" > "$RES/$NAME.pinocchio_native.$pass.json" 2> "$RES/$NAME.pinocchio_native.$pass.log"; then
          log "WARNING: native pinocchio failed on $PINMODEL (see $RES/$NAME.pinocchio_native.$pass.log)"; rm -f "$RES/$NAME.pinocchio_native.$pass.json"
        fi
      fi
      if [ -n "$DYNIBO_BIN" ]; then
        log "$NAME pass $pass/$PASSES: dynibo"
        if ! "$DYNIBO_BIN" "$URDF" "${NARGS[@]+"${NARGS[@]}"}" > "$RES/$NAME.dynibo.$pass.json" 2> "$RES/$NAME.dynibo.$pass.log"; then
          log "WARNING: dynibo failed on $URDF (see $RES/$NAME.dynibo.$pass.log)"; rm -f "$RES/$NAME.dynibo.$pass.json"
        fi
      fi
    fi
  done
  if [ "$HAVE_BENCH" = 1 ] && [ -f "$PINMODEL" ] && [ -f "$RES/$NAME.pinocchio.1.log" ]; then
    log "$NAME: cross-check ours against Pinocchio (RNEA and g at pool state 0)"
    "$PY" "$ROOT/scripts/bench/crosscheck.py" "$CLI" "$MODEL" "$RES/$NAME.pinocchio.1.log" "$PINMODEL" \
      > "$RES/$NAME.crosscheck.json" || true
    cat "$RES/$NAME.crosscheck.json" | cut -c1-200 >&2
  fi
  printf '%s\t%s\t%s\n' "$NAME" "$MODEL" "$URDF" >> "$RUNLIST"
done

[ "$REPORT" = 1 ] || exit 0

# ---------------------------------------------------------------- 5. BENCHMARKS.md
export BENCH_RES="$RES" BENCH_PASSES="$PASSES" BENCH_PIN_VERSION="$PIN_VERSION" \
  BENCH_COMPILE_NOTE="$COMPILE_NOTE" BENCH_PIN_COMPILE_CMD="$PIN_COMPILE_CMD" \
  BENCH_CXX_VERSION="$("$CXX" --version | head -1)" BENCH_RUSTC_VERSION="$(rustc --version)" \
  BENCH_CMDLINE="scripts/bench_pinocchio.sh${ORIG_ARGS:+ $ORIG_ARGS}" BENCH_HAVE_DYNIBO="${DYNIBO_BIN:+1}" BENCH_HAVE_NATIVE="${NAT_BIN:+1}" \
  BENCH_NCALLS="$NCALLS" BENCH_RUN_DATE="${RUN_DATE:-}" BENCH_CPU_CLOCK="${CPU_CLOCK:-0}" \
  BENCH_BUILD="${BUILD:-portable}" BENCH_PORTABLE_FLAGS="${PORTABLE_FLAGS:-$(portable_flags)}"
"$PY" "$ROOT/scripts/bench/report.py" > "$ROOT/BENCHMARKS.md"
log "wrote $ROOT/BENCHMARKS.md"
