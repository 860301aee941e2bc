#!/usr/bin/env python3
"""Write BENCHMARKS.md (to stdout) from the JSON results of scripts/bench_pinocchio.sh.

Inputs come from environment variables set by the shell script (BENCH_RES = results folder,
with runlist.txt and NAME.ENGINE.PASS.json files). Standard library only.
"""
import datetime
import glob
import json
import os
import re
import statistics
import subprocess

OPS = [
    ("fk", "FK (placements of all joints)"),
    ("jacobian", "Jacobian (one frame incl. its FK, LOCAL_WORLD_ALIGNED)"),
    ("rnea", "RNEA τ(q, v, a)"),
    ("gravity", "gravity g(q)"),
    ("nle", "nonlinear effects C(q,v)v + g"),
    ("crba", "CRBA M(q)"),
    ("aba", "ABA q̈(q, v, τ)"),
    ("coriolis_matrix", "Coriolis matrix C(q, v)"),
    ("regressor", "joint-torque regressor Y(q, v, a)"),
    ("minverse", "M⁻¹(q)"),
]

# The peers measured earlier: 7-DoF rbd-benchmarks iiwa, best of Pinocchio 4.1 / RBDL 3.3.1 / MuJoCo 4.0.1 /
# dynibo 0.5.3, µs per call, measured 2026-12-13 on an AMD EPYC "Naples" (Zen 1) KVM guest.
REFERENCE = {
    "fk": (0.47, "RBDL"),
    "jacobian": (0.48, "dynibo"),
    "rnea": (0.80, "dynibo"),
    "gravity": (0.57, "dynibo"),
    "crba": (0.77, "Pinocchio"),
    "aba": (1.85, "MuJoCo (CRB + LDL + rne + solve)"),
}
TARGET = 0.7

# Issue 4's absolute targets for the loop algorithms of the full MTM (µs per call; no peer runs
# them: RBDL needs 3.7 µs for constrained inverse dynamics of a bare 3-DOF parallelogram and
# 2.9 µs for its constrained forward dynamics on the reference machine).
LOOP_OPS = {
    "closure_warm": ("position closure from a warm start (1 mrad away)", 1.0),
    "actuated_gravity": ("actuated gravity Gᵀ g of the closed mechanism", 1.5),
    "closed_mass_matrix": ("closed inertia M_a = Gᵀ M G", None),
    "closed_fd": ("constrained forward dynamics q̈_a at a closed q", 4.0),
    "closed_fd_step": ("one simulator evaluation: warm closure + constrained forward dynamics", 4.0),
}

PEERS = [
    ("pinocchio", "Pinocchio generic"),
    ("pinocchio_native", "Pinocchio native"),
    ("dynibo", "dynibo"),
]


def env(name, default=""):
    return os.environ.get(name, default)


def sh(cmd):
    try:
        return subprocess.run(cmd, shell=True, capture_output=True, text=True, check=False).stdout.strip()
    except OSError:
        return ""


def load_passes(res, name, engine):
    out = []
    for path in sorted(glob.glob(os.path.join(res, f"{name}.{engine}.*.json"))):
        try:
            with open(path) as f:
                text = f.read().strip()
            # tolerate log lines before the JSON object: take the last line that parses
            obj = None
            for line in reversed(text.splitlines()):
                line = line.strip()
                if line.startswith("{"):
                    try:
                        obj = json.loads(line)
                        break
                    except ValueError:
                        pass
            if obj is None:
                obj = json.loads(text)
            out.append(obj)
        except (OSError, ValueError):
            pass
    return out


def median_ns(passes):
    """key -> (median ns over passes, list of per-pass ns)"""
    per = {}
    for p in passes:
        for k, v in (p.get("ns_per_call") or {}).items():
            if isinstance(v, (int, float)) and v > 0:
                per.setdefault(k, []).append(float(v))
    return {k: (statistics.median(v), v) for k, v in per.items()}


def us(ns):
    return "–" if ns is None else f"{ns / 1000.0:.3f}"


def ratio(a, b):
    return "–" if a is None or b is None else f"{a / b:.2f}×"


def log_info(res, name, engine="pinocchio"):
    """nq/nv/frame line and RNEA check vector from the first Pinocchio log."""
    logs = sorted(glob.glob(os.path.join(res, f"{name}.{engine}.*.log")))
    info = {}
    if not logs:
        return info
    try:
        text = open(logs[0]).read()
    except OSError:
        return info
    m = re.search(r"nq (\d+), nv (\d+), njoints (\d+), (\d+) calls x 3 runs, jacobian frame '([^']*)'", text)
    if m:
        info.update(nq=m.group(1), nv=m.group(2), njoints=m.group(3), calls=m.group(4), frame=m.group(5))
    for key in ("q0", "rnea(q0,v0,a0)", "g(q0)"):
        m = re.search(r"check: " + re.escape(key) + r" = \[([^\]]*)\]", text)
        if m:
            info[key] = " ".join(m.group(1).split())
    return info


def main():
    res = env("BENCH_RES")
    passes = env("BENCH_PASSES", "1")
    have_dynibo = env("BENCH_HAVE_DYNIBO") == "1"
    runlist = []
    try:
        with open(os.path.join(res, "runlist.txt")) as f:
            for line in f:
                parts = line.rstrip("\n").split("\t")
                if len(parts) == 3:
                    runlist.append(parts)
    except OSError:
        pass

    cpu = sh("lscpu | sed -n 's/^Model name:[[:space:]]*//p' | head -1") or "unknown"
    cores = sh("nproc")
    cps = sh("lscpu | sed -n 's/^Core(s) per socket:[[:space:]]*//p' | head -1")
    tpc = sh("lscpu | sed -n 's/^Thread(s) per core:[[:space:]]*//p' | head -1")
    hyp = sh("lscpu | sed -n 's/^Hypervisor vendor:[[:space:]]*//p' | head -1")
    mhz = sh("grep -m1 'cpu MHz' /proc/cpuinfo | sed 's/.*: *//'")
    caches = sh("lscpu | grep -E '^L[123][di ]* cache' | sed 's/  */ /g' | paste -sd ';' -")
    kernel = sh("uname -r")
    flags = set(sh("grep -m1 '^flags' /proc/cpuinfo").split())
    isa = ", ".join(f for f in ("sse4_2", "avx", "avx2", "fma", "avx512f") if f in flags)
    avx512 = "avx512f" in flags
    commit = sh("git rev-parse --short HEAD")
    dirty = sh("git status --porcelain --untracked-files=no | head -1")
    now = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")

    w = []
    p = w.append
    p("# Benchmarks: ambf-force against Pinocchio (and peers), same machine, same run")
    p("")
    p("Generated by `scripts/bench_pinocchio.sh`; do not edit by hand, re-run the script. The sections")
    p("from \"The ROS bridge on loopback\" to \"Teleoperation\" are measured with their own commands")
    p("and kept in `scripts/bench/loop_sections.md`, which the script copies in.")
    p("")
    p("## Machine and run")
    p("")
    run_date = env("BENCH_RUN_DATE")
    p(f"* Date: measured {run_date or now}, report written {now}; commit `{commit}`{' (work tree had uncommitted changes)' if dirty else ''}")
    p(f"* CPU (lscpu): {cpu}; {cores} logical CPUs ({cps} cores per socket, {tpc} threads per core)"
      + (f", hypervisor {hyp}" if hyp else "") + (f", cpuinfo {float(mhz):.0f} MHz" if mhz else ""))
    if caches:
        p(f"* Caches: {caches}")
    p(f"* Instruction sets (cpuinfo): {isa or 'unknown'}; "
      + ("the machine has AVX-512." if avx512 else "**AVX2-only machine** (AVX2 and FMA, no AVX-512)."))
    p(f"* Kernel {kernel}; {env('BENCH_CXX_VERSION')}; {env('BENCH_RUSTC_VERSION')}")
    p(f"* Pinocchio {env('BENCH_PIN_VERSION')} from the `pin` wheel, C++ harness "
      f"`scripts/bench/pinocchio_bench.cpp` ({env('BENCH_COMPILE_NOTE')})")
    p("* Command: `" + env("BENCH_CMDLINE", "scripts/bench_pinocchio.sh") + "`")
    pflags = env("BENCH_PORTABLE_FLAGS") or "(none)"
    builds = env("BENCH_BUILD", "portable")
    p("* Our builds (same sources, `cargo build --release -p ambf-force`): "
      + ("*portable* = the default build, rustflags " + f"`{pflags}` from `.cargo/config.toml` (`target/release/ambf-force`)"
         if builds != "native" else "")
      + ("; " if builds == "both" else "")
      + ("*native* = `RUSTFLAGS=\"-C target-cpu=native\"` (`target/native/release/ambf-force`)" if builds != "portable" else "")
      + ". The main tables use " + ("the portable build." if builds != "native" else "the native build."))
    clock = "each engine's thread CPU clock (`--cpu-clock`)" if env("BENCH_CPU_CLOCK") == "1" else "the wall clock"
    p(f"* Clock: {clock}.")
    p("")
    p("Per model the script ran:")
    p("")
    p("```")
    p("target/release/ambf-force export-urdf MODEL --gravity 0,0,-9.81 -o target/bench-cpp/NAME.urdf")
    cc = " --cpu-clock" if env("BENCH_CPU_CLOCK") == "1" else ""
    ours_tail = " bench MODEL --gravity 0,0,-9.81 --json --runs 3" + (f" --calls {env('BENCH_NCALLS')}" if env("BENCH_NCALLS") else "") + cc
    if env("BENCH_BUILD", "portable") != "native":
        p("target/release/ambf-force" + ours_tail)
    if env("BENCH_BUILD", "portable") != "portable":
        p("target/native/release/ambf-force" + ours_tail)
    nc = (f" {env('BENCH_NCALLS')}" if env("BENCH_NCALLS") else "") + cc
    p("target/bench-cpp/pinocchio_bench target/bench-cpp/NAME.urdf" + nc)
    if env("BENCH_HAVE_NATIVE") == "1":
        p("target/bench-cpp/pinocchio_bench --dump target/bench-cpp/NAME.urdf > target/bench-cpp/NAME.pinmodel")
        p("target/bench-cpp/pinocchio_bench_native target/bench-cpp/NAME.pinmodel" + nc)
    if have_dynibo:
        p("target/bench-cpp/dynibo-target/release/dynibo_bench target/bench-cpp/NAME.urdf" + nc)
    p("```")
    p("")
    p("The Pinocchio harness was compiled with (P = `.venv-bench/lib/python3.*/site-packages/cmeel.prefix`):")
    p("")
    p("```")
    p(env("BENCH_PIN_COMPILE_CMD"))
    p("```")
    p("")
    p("## Method")
    p("")
    p("* Both sides: a pool of 1024 random states with a fixed seed (q uniform within the joint limits, "
      "v, a, τ uniform in [−1, 1]), 10 000 warm-up calls, then 3 timed runs of N calls "
      "(N = 1e6 for nv ≤ 12); a run's time per call is its elapsed time on the clock named above / N; an engine's number is the median of its 3 runs. "
      "Every result is written to a volatile sink.")
    p(f"* {passes} pass(es) per model, interleaved (ours, then each peer, then the next pass); the tables show "
      "the median over passes (all pass values are listed in the raw table at the end).")
    p("* Fixed base; the models' kinematic loops are cut (spanning tree) by `export-urdf`, so every engine "
      "runs the same open tree. Gravity (0, 0, −9.81).")
    p("* Our side: `ambf-force bench` (the CLI's own loop; its default calls per run are 200 000); "
      "in the raw table `ours` is the portable build, `ours_native` the native one.")
    p("* Pinocchio calls: `forwardKinematics(q)`; `computeFrameJacobian(q, f, LOCAL_WORLD_ALIGNED)` for the JOINT "
      "frame of the last joint (this overload does its own forward kinematics over the joint's support); `rnea`; "
      "`computeGeneralizedGravity`; `nonLinearEffects`; `crba` (fills only the upper triangle of M); "
      "`aba` (LOCAL convention, the default); `computeCoriolisMatrix`; `computeMinverse` (upper triangle).")
    p("* Pinocchio is built twice from the same source. *generic*: `-O3`, no `-march`, URDF parsed by the wheel's "
      "`libpinocchio_parsers.so`, algorithms header-only in the harness. *native*: `-O3 -march=native`, header-only, "
      "no URDF parser (mixing `-march=native` code with the wheel's generic parser `.so` segfaults: Eigen alignment "
      "differs); it loads a 17-digit text dump of the model parsed by the generic build, and both print the same "
      "cross-check torques. Our Rust code: the build(s) named above; dynibo is built with `-C target-cpu=native`.")
    p("* dynibo 0.5.3 (the published crate, `scripts/bench/dynibo/`, LTO fat, codegen-units 1): `forward_kinematics_all`, "
      "`jacobian` (world-aligned, child link of the last joint), `inverse_dynamics`, `gravity`, "
      "`inverse_dynamics(q, v, 0)` for nle, `mass_matrix` (full), `forward_dynamics` (ABA); it has no Coriolis-matrix "
      "or M⁻¹ call. Its gravity constant is 9.80665.")
    p("* Ratio = ours / peer: below 1 means ours is faster. **Only ratios measured in the same run count**; "
      "absolute numbers move with the machine and its load (this is a shared 2-vCPU VM; single runs can spike "
      "1.5–2×, medians absorb most of it).")
    p("")

    any_model = False
    for name, model, urdf in runlist:
        ours_portable = median_ns(load_passes(res, name, "ours"))
        ours_native = median_ns(load_passes(res, name, "ours_native"))
        ours = ours_portable or ours_native
        peers = {eng: median_ns(load_passes(res, name, eng)) for eng, _ in PEERS}
        peers_present = [(e, lbl) for e, lbl in PEERS if peers[e]]
        info = log_info(res, name)
        ours_raw = load_passes(res, name, "ours") or load_passes(res, name, "ours_native")
        nv = info.get("nv") or (ours_raw[0].get("nv") if ours_raw else "?")
        any_model = True
        p(f"## {name} (`{model}`), nv = {nv}")
        p("")
        if not ours and not peers_present:
            p("No results (see the warnings printed by the script).")
            p("")
            continue
        if info.get("frame"):
            p(f"URDF `{os.path.relpath(urdf) if os.path.isabs(urdf) else urdf}`; Pinocchio: nq {info.get('nq')}, "
              f"nv {info.get('nv')}, {info.get('calls')} calls per run, Jacobian frame `{info['frame']}`.")
            p("")
        head = ["operation", "ours (µs)"]
        for _, lbl in peers_present:
            head += [f"{lbl} (µs)", f"ours / {lbl}"]
        if len(peers_present) > 1:
            head += ["best peer, same run (µs)", "ours / best"]
        head += [f"target ≤ {TARGET}× best peer"]
        p("| " + " | ".join(head) + " |")
        p("|" + "---|" * len(head))
        keys = [k for k, _ in OPS] + sorted(set(ours) - {k for k, _ in OPS} - set(LOOP_OPS))
        keys += [k for k in LOOP_OPS if k in ours]
        labels = dict(OPS)
        labels.update({k: v[0] for k, v in LOOP_OPS.items()})
        for k in keys:
            o = ours.get(k, (None,))[0]
            row = [f"{labels.get(k, k)} `{k}`", us(o)]
            best = None
            for e, _ in peers_present:
                v = peers[e].get(k, (None,))[0]
                row += [us(v), ratio(o, v)]
                if v is not None and (best is None or v < best):
                    best = v
            if len(peers_present) > 1:
                row += [us(best), ratio(o, best)]
            if k in LOOP_OPS and o is not None:
                lim = LOOP_OPS[k][1]
                row.append("–" if lim is None else
                           (f"**met** (≤ {lim} µs)" if o <= lim * 1e3 else f"not met (≤ {lim} µs)"))
            elif o is None or best is None:
                row.append("–")
            else:
                row.append("**met**" if o <= TARGET * best else "not met")
            p("| " + " | ".join(row) + " |")
        p("")
        if ours_portable and ours_native:
            p(f"Our two builds, same run: *portable* (`{env('BENCH_PORTABLE_FLAGS') or 'default'}`) against *native* "
              "(`-C target-cpu=native`); native / portable below 1 means the native build is faster.")
            p("")
            p("| operation | portable (µs) | native (µs) | native / portable | native / best peer |")
            p("|---|---|---|---|---|")
            for k in keys:
                a, b = ours_portable.get(k, (None,))[0], ours_native.get(k, (None,))[0]
                if a is None and b is None:
                    continue
                best = None
                for e, _ in peers_present:
                    v = peers[e].get(k, (None,))[0]
                    if v is not None and (best is None or v < best):
                        best = v
                p(f"| `{k}` | {us(a)} | {us(b)} | {ratio(b, a)} | {ratio(b, best)} |")
            p("")
        try:
            with open(os.path.join(res, f"{name}.crosscheck.json")) as f:
                xc = json.load(f)
        except (OSError, ValueError):
            xc = None
        if xc and xc.get("ok"):
            p(f"**Same model?** `ambf-force dynamics` on the YAML model against Pinocchio on the exported URDF, at "
              f"Pinocchio's pool state 0 (joints matched by name, values printed with 12 digits): "
              f"max |Δτ| = {xc['max_abs_dtau']:.1e} (max |τ| = {xc['max_abs_tau']:.3g}), "
              f"max |Δg| = {xc['max_abs_dg']:.1e}.")
            p("")
        elif xc:
            p(f"Cross-check ours against Pinocchio: not done ({xc.get('error', 'unknown error')}).")
            p("")
        if info.get("rnea(q0,v0,a0)"):
            p("Pinocchio's check values (pool state 0): "
              f"q0 = [{info.get('q0', '')}], τ = RNEA(q0, v0, a0) = [{info['rnea(q0,v0,a0)']}], "
              f"g(q0) = [{info.get('g(q0)', '')}]; full values in `target/bench-cpp/results/{name}.pinocchio.1.log`.")
            p("")
            nat = log_info(res, name, "pinocchio_native")
            if nat.get("rnea(q0,v0,a0)"):
                try:
                    a = [float(x) for x in info["rnea(q0,v0,a0)"].split()]
                    b = [float(x) for x in nat["rnea(q0,v0,a0)"].split()]
                    qa = [float(x) for x in info.get("q0", "").split()]
                    qb = [float(x) for x in nat.get("q0", "").split()]
                    d = max(abs(x - y) for x, y in zip(a, b)) if len(a) == len(b) else float("nan")
                    dq = max(abs(x - y) for x, y in zip(qa, qb)) if qa and len(qa) == len(qb) else float("nan")
                    p(f"Native build on the model dump: max |Δq0| = {dq:.1e}, max |Δτ| = {d:.1e} against the generic build.")
                except ValueError:
                    pass
                p("")

    if not any_model:
        p("No model was run.")
        p("")

    # The sections measured with their own commands (the bridge, the latency compensator,
    # teleoperation), kept by hand beside this script.
    with open(os.path.join(os.path.dirname(os.path.abspath(__file__)), "loop_sections.md")) as f:
        p(f.read().rstrip("\n"))
        p("")

    p("## Reference: the peers measured earlier on the reference machine (not this run)")
    p("")
    p("Measured earlier, not in this run: 7-DoF rbd-benchmarks iiwa URDF, best of Pinocchio 4.1 / RBDL 3.3.1 / MuJoCo 4.0.1 / "
      "dynibo 0.5.3, µs per call, measured on an AMD EPYC \"Naples\" (Zen 1) 2-vCPU KVM guest at about 2.0 GHz. "
      f"The project target is ≤ {TARGET}× the best peer.")
    p("")
    p("| 7-DoF iiwa | " + " | ".join(k for k in REFERENCE) + " |")
    p("|---|" + "---|" * len(REFERENCE))
    p("| best peer (µs) | " + " | ".join(f"{v:.2f} ({who})" for v, who in REFERENCE.values()) + " |")
    p(f"| target ≤ {TARGET}× (µs) | " + " | ".join(f"{TARGET * v:.2f}" for v, _ in REFERENCE.values()) + " |")
    p("")
    p("Read this row with care:")
    p("")
    p("* The KUKA and MTM models here are not the iiwa URDF. They are in the same DoF class (7 revolute joints "
      "for the KUKA; the MTM's spanning tree), but joint axes, inertias and tree shape differ, so absolute times "
      "are not comparable one to one.")
    p(f"* The reference was measured on a different CPU than this run's ({cpu}). Only same-run ratios "
      "(the tables above) count; the reference row is context, not a pass/fail criterion.")
    p("* The reference 'forward dynamics' best is MuJoCo's CRB + LDL + rne + solve (1.85 µs), not an ABA; "
      "the best ABA there was RBDL's (2.09 µs).")
    p("")

    p("## Raw per-pass medians (ns per call)")
    p("")
    header = False
    for name, model, urdf in runlist:
        rows = []
        for eng in ["ours", "ours_native"] + [e for e, _ in PEERS]:
            med = median_ns(load_passes(res, name, eng))
            for k in [k for k, _ in OPS] + sorted(set(med) - {k for k, _ in OPS}):
                if k in med:
                    rows.append(f"| {name} | {eng} | `{k}` | " + ", ".join(f"{x:.1f}" for x in med[k][1]) + " |")
        if rows:
            if not header:
                p("| model | engine | operation | ns per pass |")
                p("|---|---|---|---|")
                header = True
            w.extend(rows)
    p("")
    print("\n".join(w))


if __name__ == "__main__":
    main()
