//! `ambf-force`: inspect AMBF robots, evaluate their dynamics, benchmark, export URDF.
mod args;
mod commands;
mod values;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "ambf-force",
    version,
    about = "Dynamics and force control for AMBF robots (dVRK MTM/PSM/ECM, KUKA LBR)"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Bodies (mass, inertia and its source, COM), joints (type, axis, limits, actuated or
    /// passive, tree or loop closure), loops and warnings of a model.
    Inspect(commands::inspect::Args),
    /// Tree dynamics (loops cut) at one state: RNEA τ, g(q), M(q), and ABA(q, q̇, τ).
    Dynamics(commands::dynamics::Args),
    /// Batch evaluation for cross-checks: placements, Jacobians and dynamics at many states.
    Eval(commands::eval::Args),
    /// The spanning tree (loops cut) as URDF.
    ExportUrdf(commands::export::Args),
    /// Nanoseconds per call of each algorithm (median of several runs).
    Bench(commands::bench::Args),
    /// Closed-loop simulation of a scenario file (controller + built-in simulator): log.csv,
    /// summary and plots; `--sweep KEY=V1,V2` overlays several runs.
    Run(commands::run::Args),
    /// Inverse kinematics of a body frame: q as JSON by AMBF joint name, converged, residual.
    Ik(commands::ik::Args),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Inspect(a) => commands::inspect::run(&a),
        Command::Dynamics(a) => commands::dynamics::run(&a),
        Command::Eval(a) => commands::eval::run(&a),
        Command::ExportUrdf(a) => commands::export::run(&a),
        Command::Bench(a) => commands::bench::run(&a),
        Command::Run(a) => commands::run::run(&a),
        Command::Ik(a) => commands::ik::run(&a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

/// Refuses to start, with a message instead of an illegal-instruction crash, on a CPU that
/// lacks an instruction-set extension this build was compiled for (the default build targets
/// x86-64-v3: AVX2, FMA, BMI2, …; see the README, "Building"). It runs before `main`, as an
/// ELF constructor, in code that needs no vector registers: CPUID and XGETBV, then `write`
/// and `_exit`.
#[cfg(all(target_arch = "x86_64", target_os = "linux"))]
mod cpu_check {
    use std::arch::x86_64::{__cpuid_count, _xgetbv};

    extern "C" {
        fn write(fd: i32, buf: *const u8, count: usize) -> isize;
        fn _exit(status: i32) -> !;
    }

    /// Where CPUID reports a feature: leaf 1 ECX, leaf 7 EBX, leaf 0x8000_0001 ECX.
    const L1C: u8 = 0;
    const L7B: u8 = 1;
    const X1C: u8 = 2;
    /// Register state the OS must save for it (XCR0): none, XMM + YMM, also opmask + ZMM.
    const NONE: u64 = 0;
    const YMM: u64 = 0x6;
    const ZMM: u64 = 0xe6;

    /// Name, whether this build uses it, CPUID word and bit, OS state.
    const FEATURES: [(&str, bool, u8, u32, u64); 19] = [
        ("sse3", cfg!(target_feature = "sse3"), L1C, 0, NONE),
        ("ssse3", cfg!(target_feature = "ssse3"), L1C, 9, NONE),
        ("fma", cfg!(target_feature = "fma"), L1C, 12, YMM),
        (
            "cmpxchg16b",
            cfg!(target_feature = "cmpxchg16b"),
            L1C,
            13,
            NONE,
        ),
        ("sse4.1", cfg!(target_feature = "sse4.1"), L1C, 19, NONE),
        ("sse4.2", cfg!(target_feature = "sse4.2"), L1C, 20, NONE),
        ("movbe", cfg!(target_feature = "movbe"), L1C, 22, NONE),
        ("popcnt", cfg!(target_feature = "popcnt"), L1C, 23, NONE),
        ("avx", cfg!(target_feature = "avx"), L1C, 28, YMM),
        ("f16c", cfg!(target_feature = "f16c"), L1C, 29, YMM),
        ("bmi1", cfg!(target_feature = "bmi1"), L7B, 3, NONE),
        ("avx2", cfg!(target_feature = "avx2"), L7B, 5, YMM),
        ("bmi2", cfg!(target_feature = "bmi2"), L7B, 8, NONE),
        ("avx512f", cfg!(target_feature = "avx512f"), L7B, 16, ZMM),
        ("avx512dq", cfg!(target_feature = "avx512dq"), L7B, 17, ZMM),
        ("avx512cd", cfg!(target_feature = "avx512cd"), L7B, 28, ZMM),
        ("avx512bw", cfg!(target_feature = "avx512bw"), L7B, 30, ZMM),
        ("avx512vl", cfg!(target_feature = "avx512vl"), L7B, 31, ZMM),
        ("lzcnt", cfg!(target_feature = "lzcnt"), X1C, 5, NONE),
    ];

    #[used]
    #[link_section = ".init_array"]
    static CHECK: extern "C" fn() = check;

    extern "C" fn check() {
        // SAFETY: CPUID exists on every x86-64 CPU, and a leaf is read only if the CPU
        // reports it; XGETBV only if CPUID says the OS enabled it (OSXSAVE, leaf 1 ECX 27).
        let (l1c, l7b, x1c, xcr0) = unsafe {
            let l1c = __cpuid_count(1, 0).ecx;
            let l7b = if __cpuid_count(0, 0).eax >= 7 {
                __cpuid_count(7, 0).ebx
            } else {
                0
            };
            let x1c = if __cpuid_count(0x8000_0000, 0).eax >= 0x8000_0001 {
                __cpuid_count(0x8000_0001, 0).ecx
            } else {
                0
            };
            (
                l1c,
                l7b,
                x1c,
                if (l1c >> 27) & 1 == 1 { _xgetbv(0) } else { 0 },
            )
        };
        let mut missing = false;
        for (name, used, word, bit, state) in FEATURES {
            let w = match word {
                L1C => l1c,
                L7B => l7b,
                _ => x1c,
            };
            if used && ((w >> bit) & 1 == 0 || xcr0 & state != state) {
                if !missing {
                    say(
                        "error: this build of the ambf-force CLI uses instructions this CPU lacks:",
                    );
                    missing = true;
                }
                say(" ");
                say(name);
            }
        }
        if missing {
            say(
                ".\nThe default build targets x86-64-v3 (AVX2 and FMA: x86-64 CPUs since about \
                 2015); build for this machine with RUSTFLAGS=\"-C target-cpu=native\" \
                 (README, Building).\n",
            );
            // SAFETY: ends the process before code compiled for those instructions runs.
            unsafe { _exit(1) }
        }
    }

    fn say(s: &str) {
        // SAFETY: `s` is valid for `s.len()` bytes; fd 2 is stderr (a failed write is ignored).
        unsafe { write(2, s.as_ptr(), s.len()) };
    }
}
