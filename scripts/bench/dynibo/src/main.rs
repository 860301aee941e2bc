//! dynibo peer benchmark, same protocol as scripts/bench/pinocchio_bench.cpp.
//!
//! Usage: dynibo_bench MODEL.urdf [N_CALLS] [--cpu-clock]
//!
//! `--cpu-clock` times with this thread's CPU clock instead of the wall clock (as
//! `ambf-force bench --cpu-clock`).
//!
//! Fixed base. Pool of 1024 random states (fixed seed; q uniform within the joint limits, or
//! [-pi, pi] where a limit is missing; v, a, tau uniform in [-1, 1]); per operation 10 000
//! warm-up calls and 3 timed runs of N calls; prints the median ns per call as one JSON object:
//!   {"engine": "dynibo 0.5.3", "model": PATH, "nv": n, "ns_per_call": {...}}
//!
//! Operations and the dynibo call that is timed:
//!   fk        Robot::forward_kinematics_all(q)          world poses of all links
//!   jacobian  Robot::jacobian(q, child link of the last movable joint)  world-aligned 6 x n,
//!             point = link origin (= Pinocchio LOCAL_WORLD_ALIGNED), includes its own FK
//!   rnea      Robot::inverse_dynamics(q, v, a, no loads)
//!   gravity   Robot::gravity(q, no loads)
//!   nle       Robot::inverse_dynamics(q, v, 0, no loads)   (dynibo has no separate NLE call;
//!             velocity_product_forces gives C v without g)
//!   crba      Robot::mass_matrix(q)                     full n x n, column-major
//!   aba       Robot::forward_dynamics(q, v, tau, no loads)
//! dynibo has no Coriolis-matrix or M^-1 call; those keys are absent.
//! Note: dynibo's gravity constant is 9.80665 (Pinocchio: 9.81); irrelevant for timing.

use std::hint::black_box;
use std::time::Instant;

use dynibo::{Frame, Robot};

struct SplitMix(u64);
impl SplitMix {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        let u = (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
        lo + (hi - lo) * u
    }
}

const POOL: usize = 1024;
static mut SINK: f64 = 0.0;

#[inline(always)]
fn sink(x: f64) {
    // SAFETY: single-threaded benchmark; volatile write so the result is not optimised away.
    unsafe { std::ptr::write_volatile(std::ptr::addr_of_mut!(SINK), x) }
}

/// Nanoseconds on the wall clock, or on this thread's CPU clock.
fn now_ns(cpu_clock: bool) -> f64 {
    if cpu_clock {
        // POSIX clock_gettime (64-bit Linux layout), without a libc dependency.
        #[repr(C)]
        struct Timespec {
            tv_sec: i64,
            tv_nsec: i64,
        }
        extern "C" {
            fn clock_gettime(clock: i32, ts: *mut Timespec) -> i32;
        }
        const CLOCK_THREAD_CPUTIME_ID: i32 = 3;
        let mut ts = Timespec {
            tv_sec: 0,
            tv_nsec: 0,
        };
        // SAFETY: clock_gettime writes into the timespec we own; the clock id is a constant.
        unsafe { clock_gettime(CLOCK_THREAD_CPUTIME_ID, &mut ts) };
        ts.tv_sec as f64 * 1e9 + ts.tv_nsec as f64
    } else {
        static START: std::sync::OnceLock<Instant> = std::sync::OnceLock::new();
        START.get_or_init(Instant::now).elapsed().as_nanos() as f64
    }
}

fn time_op(name: &str, n: u64, cpu_clock: bool, mut f: impl FnMut(usize)) -> f64 {
    for i in 0..10_000u64 {
        f(black_box(i as usize & (POOL - 1)));
    }
    let mut runs = [0.0f64; 3];
    for r in &mut runs {
        let t0 = now_ns(cpu_clock);
        for i in 0..n {
            f(black_box(i as usize & (POOL - 1)));
        }
        *r = (now_ns(cpu_clock) - t0) / n as f64;
    }
    eprintln!("  {name:<16} runs {:9.1} {:9.1} {:9.1} ns", runs[0], runs[1], runs[2]);
    runs.sort_by(|a, b| a.partial_cmp(b).unwrap());
    runs[1]
}

fn json_escape(s: &str) -> String {
    let mut o = String::new();
    for c in s.chars() {
        match c {
            '"' | '\\' => {
                o.push('\\');
                o.push(c)
            }
            c if (c as u32) < 0x20 => o.push_str(&format!("\\u{:04x}", c as u32)),
            c => o.push(c),
        }
    }
    o
}

fn main() {
    let mut args: Vec<String> = std::env::args().collect();
    let cpu_clock = args.iter().any(|a| a == "--cpu-clock");
    args.retain(|a| a != "--cpu-clock");
    if args.len() < 2 {
        eprintln!("usage: {} MODEL.urdf [N_CALLS] [--cpu-clock]", args[0]);
        std::process::exit(2);
    }
    let path = &args[1];
    let mut robot = Robot::from_urdf(path).expect("dynibo could not load the URDF");
    let nv = robot.generalized_count();
    let mut n: u64 = if nv <= 12 {
        1_000_000
    } else {
        ((1e6 * (12.0 / nv as f64).powi(2)) as u64).max(20_000)
    };
    if let Some(s) = args.get(2) {
        n = s.parse().expect("bad N_CALLS");
    }

    // Child link of the last movable joint (same target as the Pinocchio harness).
    let last_joint = robot.joint_name(nv - 1).expect("no joints").to_string();
    let urdf = urdf_rs::read_file(path).expect("urdf-rs could not read the URDF");
    let child = urdf
        .joints
        .iter()
        .find(|j| j.name == last_joint)
        .map(|j| j.child.link.clone())
        .expect("last joint not in URDF");
    let target = robot.link_id(&child).expect("child link id");

    let mut rng = SplitMix(42);
    let limits: Vec<(f64, f64)> = (0..nv)
        .map(|i| {
            let mut lo = robot.joint_lower_limit(i).unwrap_or(f64::NEG_INFINITY);
            let mut hi = robot.joint_upper_limit(i).unwrap_or(f64::INFINITY);
            if !lo.is_finite() || lo < -1e10 {
                lo = -std::f64::consts::PI;
            }
            if !hi.is_finite() || hi > 1e10 {
                hi = std::f64::consts::PI;
            }
            if hi < lo {
                std::mem::swap(&mut lo, &mut hi);
            }
            (lo, hi)
        })
        .collect();
    let mut q = vec![0.0; POOL * nv];
    let mut v = vec![0.0; POOL * nv];
    let mut a = vec![0.0; POOL * nv];
    let mut tau = vec![0.0; POOL * nv];
    for k in 0..POOL {
        for i in 0..nv {
            q[k * nv + i] = rng.uniform(limits[i].0, limits[i].1);
        }
        for i in 0..nv {
            v[k * nv + i] = rng.uniform(-1.0, 1.0);
        }
        for i in 0..nv {
            a[k * nv + i] = rng.uniform(-1.0, 1.0);
        }
        for i in 0..nv {
            tau[k * nv + i] = rng.uniform(-1.0, 1.0);
        }
    }
    let s = |x: &[f64], k: usize| -> std::ops::Range<usize> {
        let _ = x;
        k * nv..(k + 1) * nv
    };
    let zeros = vec![0.0; nv];
    let mut out = vec![0.0; nv];
    let mut jac = vec![0.0; 6 * nv];
    let mut m = vec![0.0; nv * nv];
    let mut frames = vec![Frame::identity(); robot.link_count()];

    {
        let r = s(&q, 0);
        robot
            .inverse_dynamics(&q[r.clone()], &v[r.clone()], &a[r.clone()], &[], &mut out)
            .unwrap();
        eprintln!("check: q0 = {:?}", &q[r.clone()]);
        eprintln!("check: rnea(q0,v0,a0) = {:?} (g = 9.80665)", out);
    }
    eprintln!(
        "dynibo 0.5.3, {path}: nv {nv}, {} links, {n} calls x 3 runs, jacobian link '{child}'",
        robot.link_count()
    );

    let last = nv - 1;
    let mut res: Vec<(&str, f64)> = Vec::new();
    res.push(("fk", time_op("fk", n, cpu_clock, |k| {
        robot.forward_kinematics_all(&q[s(&q, k)], &mut frames).unwrap();
        sink(frames[frames.len() - 1].translation.vector[0]);
    })));
    res.push(("jacobian", time_op("jacobian", n, cpu_clock, |k| {
        robot.jacobian(&q[s(&q, k)], target, &mut jac).unwrap();
        sink(jac[6 * last]);
    })));
    res.push(("rnea", time_op("rnea", n, cpu_clock, |k| {
        let r = s(&q, k);
        robot
            .inverse_dynamics(&q[r.clone()], &v[r.clone()], &a[r], &[], &mut out)
            .unwrap();
        sink(out[last]);
    })));
    res.push(("gravity", time_op("gravity", n, cpu_clock, |k| {
        robot.gravity(&q[s(&q, k)], &[], &mut out).unwrap();
        sink(out[last]);
    })));
    res.push(("nle", time_op("nle", n, cpu_clock, |k| {
        let r = s(&q, k);
        robot
            .inverse_dynamics(&q[r.clone()], &v[r], &zeros, &[], &mut out)
            .unwrap();
        sink(out[last]);
    })));
    res.push(("crba", time_op("crba", n, cpu_clock, |k| {
        robot.mass_matrix(&q[s(&q, k)], &mut m).unwrap();
        sink(m[nv * last]);
    })));
    res.push(("aba", time_op("aba", n, cpu_clock, |k| {
        let r = s(&q, k);
        robot
            .forward_dynamics(&q[r.clone()], &v[r.clone()], &tau[r], &[], &mut out)
            .unwrap();
        sink(out[last]);
    })));

    let body: Vec<String> = res.iter().map(|(k, x)| format!("\"{k}\": {x:.2}")).collect();
    println!(
        "{{\"engine\": \"dynibo 0.5.3\", \"clock\": \"{}\", \"model\": \"{}\", \"nv\": {nv}, \"ns_per_call\": {{{}}}}}",
        if cpu_clock { "thread-cpu" } else { "wall" },
        json_escape(path),
        body.join(", ")
    );
}
