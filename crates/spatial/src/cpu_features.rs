//! The instruction-set extensions this build was compiled for, checked against the CPU it
//! runs on, so that a binary or a Python module built for x86-64-v3 (AVX2, FMA, BMI2, …; the
//! default, see the README, "Building") refuses to start with a message on an older CPU
//! instead of crashing with an illegal instruction.
//!
//! Each executable or shared library that links this crate calls
//! [`refuse_unsupported_cpu!`](crate::refuse_unsupported_cpu) once: it installs an ELF
//! constructor that runs before `main` (or before Python's module init), reads CPUID and
//! XGETBV, and on a missing feature writes the list to stderr and `_exit(1)`s. The check
//! itself, [`missing_features`], is a pure function of the CPUID words, testable with the
//! words of any CPU.

/// Where CPUID reports a feature.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CpuidWord {
    /// Leaf 1, register ECX.
    Leaf1Ecx,
    /// Leaf 7 (sub-leaf 0), register EBX.
    Leaf7Ebx,
    /// Leaf 0x8000_0001, register ECX.
    Ext1Ecx,
}

/// The CPUID words the check reads, and XCR0 (the register state the OS saves).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct CpuidWords {
    /// Leaf 1 ECX.
    pub leaf1_ecx: u32,
    /// Leaf 7 EBX (0 if the CPU has no leaf 7).
    pub leaf7_ebx: u32,
    /// Leaf 0x8000_0001 ECX (0 if the CPU has no such leaf).
    pub ext1_ecx: u32,
    /// XCR0 (0 if the OS has not enabled XSAVE).
    pub xcr0: u64,
}

impl CpuidWords {
    fn word(&self, w: CpuidWord) -> u32 {
        match w {
            CpuidWord::Leaf1Ecx => self.leaf1_ecx,
            CpuidWord::Leaf7Ebx => self.leaf7_ebx,
            CpuidWord::Ext1Ecx => self.ext1_ecx,
        }
    }
}

/// One instruction-set extension: its name (as rustc's `target_feature` spells it), whether
/// this build uses it, its CPUID word and bit, and the XCR0 bits the OS must set for it.
#[derive(Clone, Copy, Debug)]
pub struct CpuFeature {
    /// The `target_feature` name.
    pub name: &'static str,
    /// Whether this build was compiled with it.
    pub used: bool,
    /// The CPUID word that reports it.
    pub word: CpuidWord,
    /// Its bit in that word.
    pub bit: u32,
    /// XCR0 bits it needs: none, XMM + YMM (0x6), also opmask + ZMM (0xe6).
    pub os_state: u64,
}

const NONE: u64 = 0;
const YMM: u64 = 0x6;
const ZMM: u64 = 0xe6;

const fn feature(name: &'static str, used: bool, word: CpuidWord, bit: u32, os: u64) -> CpuFeature {
    CpuFeature {
        name,
        used,
        word,
        bit,
        os_state: os,
    }
}

use CpuidWord::{Ext1Ecx, Leaf1Ecx, Leaf7Ebx};

/// A [`CpuFeature`] whose `used` is whether this crate is compiled with it.
macro_rules! used {
    ($name:literal, $word:ident, $bit:literal, $os:ident) => {
        feature($name, cfg!(target_feature = $name), $word, $bit, $os)
    };
}

/// The x86-64 extensions beyond the baseline that a `-C target-cpu` may enable (x86-64-v2,
/// -v3 and -v4's sets), with CPUID bits from the Intel SDM, vol. 2A, table 3-8 and 3-10.
pub const FEATURES: [CpuFeature; 19] = [
    used!("sse3", Leaf1Ecx, 0, NONE),
    used!("ssse3", Leaf1Ecx, 9, NONE),
    used!("fma", Leaf1Ecx, 12, YMM),
    used!("cmpxchg16b", Leaf1Ecx, 13, NONE),
    used!("sse4.1", Leaf1Ecx, 19, NONE),
    used!("sse4.2", Leaf1Ecx, 20, NONE),
    used!("movbe", Leaf1Ecx, 22, NONE),
    used!("popcnt", Leaf1Ecx, 23, NONE),
    used!("avx", Leaf1Ecx, 28, YMM),
    used!("f16c", Leaf1Ecx, 29, YMM),
    used!("bmi1", Leaf7Ebx, 3, NONE),
    used!("avx2", Leaf7Ebx, 5, YMM),
    used!("bmi2", Leaf7Ebx, 8, NONE),
    used!("avx512f", Leaf7Ebx, 16, ZMM),
    used!("avx512dq", Leaf7Ebx, 17, ZMM),
    used!("avx512cd", Leaf7Ebx, 28, ZMM),
    used!("avx512bw", Leaf7Ebx, 30, ZMM),
    used!("avx512vl", Leaf7Ebx, 31, ZMM),
    used!("lzcnt", Ext1Ecx, 5, NONE),
];

/// Calls `each` with the name of every feature of `features` that is used but that the CPU
/// described by `cpu` lacks (its CPUID bit clear, or the OS not saving its registers), in
/// table order; returns how many. Allocates nothing (it runs before the allocator may be).
pub fn missing_features(
    cpu: &CpuidWords,
    features: &[CpuFeature],
    mut each: impl FnMut(&'static str),
) -> usize {
    let mut n = 0;
    for f in features {
        let has = (cpu.word(f.word) >> f.bit) & 1 == 1 && cpu.xcr0 & f.os_state == f.os_state;
        if f.used && !has {
            each(f.name);
            n += 1;
        }
    }
    n
}

/// The CPUID words of the CPU this runs on.
#[cfg(target_arch = "x86_64")]
pub fn this_cpu() -> CpuidWords {
    use std::arch::x86_64::{__cpuid_count, _xgetbv};
    // SAFETY: CPUID exists on every x86-64 CPU, and a leaf is read only if the CPU reports
    // it; XGETBV only if CPUID says the OS enabled it (OSXSAVE, leaf 1 ECX bit 27).
    unsafe {
        let leaf1_ecx = __cpuid_count(1, 0).ecx;
        let leaf7_ebx = if __cpuid_count(0, 0).eax >= 7 {
            __cpuid_count(7, 0).ebx
        } else {
            0
        };
        let ext1_ecx = if __cpuid_count(0x8000_0000, 0).eax >= 0x8000_0001 {
            __cpuid_count(0x8000_0001, 0).ecx
        } else {
            0
        };
        let xcr0 = if (leaf1_ecx >> 27) & 1 == 1 {
            _xgetbv(0)
        } else {
            0
        };
        CpuidWords {
            leaf1_ecx,
            leaf7_ebx,
            ext1_ecx,
            xcr0,
        }
    }
}

/// Writes to stderr with the `write` system call (no allocation, no std I/O state).
#[cfg(all(target_arch = "x86_64", target_os = "linux"))]
fn say(s: &str) {
    extern "C" {
        fn write(fd: i32, buf: *const u8, count: usize) -> isize;
    }
    // SAFETY: `s` is valid for `s.len()` bytes; fd 2 is stderr (a failed write is ignored).
    unsafe { write(2, s.as_ptr(), s.len()) };
}

/// The constructor's body: checks [`this_cpu`] against [`FEATURES`] and, on a missing
/// feature, says which ones (`what` names the program) and ends the process with status 1.
#[cfg(all(target_arch = "x86_64", target_os = "linux"))]
pub fn refuse_if_unsupported(what: &str) {
    extern "C" {
        fn _exit(status: i32) -> !;
    }
    let cpu = this_cpu();
    let mut first = true;
    let n = missing_features(&cpu, &FEATURES, |name| {
        if first {
            say("error: this build of ");
            say(what);
            say(" uses instructions this CPU lacks:");
            first = false;
        }
        say(" ");
        say(name);
    });
    if n > 0 {
        say(
            ".\nThe default build targets x86-64-v3 (AVX2 and FMA: x86-64 CPUs since about \
             2015); build for this machine with RUSTFLAGS=\"-C target-cpu=native\" \
             (README, Building).\n",
        );
        // SAFETY: ends the process before code compiled for those instructions runs.
        unsafe { _exit(1) }
    }
}

/// Installs, in the crate that invokes it (a binary or a cdylib), an ELF constructor that
/// runs [`refuse_if_unsupported`](crate::cpu_features::refuse_if_unsupported) before `main`;
/// `$what` names the program in the message. A no-op off x86-64 Linux.
#[macro_export]
macro_rules! refuse_unsupported_cpu {
    ($what:expr) => {
        #[cfg(all(target_arch = "x86_64", target_os = "linux"))]
        const _: () = {
            extern "C" fn ambf_cpu_check() {
                $crate::cpu_features::refuse_if_unsupported($what);
            }
            #[used]
            #[link_section = ".init_array"]
            static AMBF_CPU_CHECK: extern "C" fn() = ambf_cpu_check;
        };
    };
}

#[cfg(test)]
mod tests {
    use super::*;

    fn all_used() -> Vec<CpuFeature> {
        FEATURES
            .iter()
            .map(|f| CpuFeature { used: true, ..*f })
            .collect()
    }

    fn missing(cpu: &CpuidWords, features: &[CpuFeature]) -> Vec<&'static str> {
        let mut v = Vec::new();
        let n = missing_features(cpu, features, |f| v.push(f));
        assert_eq!(n, v.len());
        v
    }

    /// CPUID words of an Intel Core i7-2600 (Sandy Bridge: AVX, no AVX2/FMA/BMI), as in
    /// published CPUID dumps: leaf 1 ECX 0x1fbae3ff, leaf 7 EBX 0, ext ECX 0x1, XCR0 0x7.
    const SANDY_BRIDGE: CpuidWords = CpuidWords {
        leaf1_ecx: 0x1fba_e3ff,
        leaf7_ebx: 0,
        ext1_ecx: 0x1,
        xcr0: 0x7,
    };

    #[test]
    fn sandy_bridge_lacks_the_v3_set() {
        let v3: Vec<CpuFeature> = FEATURES
            .iter()
            .map(|f| CpuFeature {
                used: !f.name.starts_with("avx512"),
                ..*f
            })
            .collect();
        assert_eq!(
            missing(&SANDY_BRIDGE, &v3),
            ["fma", "movbe", "f16c", "bmi1", "avx2", "bmi2", "lzcnt"]
        );
    }

    #[test]
    fn an_unused_feature_is_never_missing() {
        let none: Vec<CpuFeature> = FEATURES
            .iter()
            .map(|f| CpuFeature { used: false, ..*f })
            .collect();
        assert!(missing(&CpuidWords::default(), &none).is_empty());
    }

    #[test]
    fn avx_needs_the_os_to_save_ymm() {
        // Every CPUID bit set, but the OS saves only x87 + SSE state (XCR0 = 0x3).
        let cpu = CpuidWords {
            leaf1_ecx: u32::MAX,
            leaf7_ebx: u32::MAX,
            ext1_ecx: u32::MAX,
            xcr0: 0x3,
        };
        let m = missing(&cpu, &all_used());
        assert!(m.contains(&"avx") && m.contains(&"fma") && m.contains(&"avx512f"));
        assert!(!m.contains(&"bmi2") && !m.contains(&"popcnt"));
    }

    #[test]
    fn the_table_reads_this_build_s_flags() {
        let used = |name: &str| FEATURES.iter().find(|f| f.name == name).unwrap().used;
        assert_eq!(used("avx2"), cfg!(target_feature = "avx2"));
        assert_eq!(used("fma"), cfg!(target_feature = "fma"));
        assert_eq!(used("avx512f"), cfg!(target_feature = "avx512f"));
        assert_eq!(used("sse4.1"), cfg!(target_feature = "sse4.1"));
    }

    #[cfg(target_arch = "x86_64")]
    #[test]
    fn this_build_runs_on_this_cpu() {
        // The test binary itself was compiled with FEATURES' `used` set; it runs, so none
        // can be missing (a wrong bit in the table would show here).
        assert!(missing(&this_cpu(), &FEATURES).is_empty());
    }
}
