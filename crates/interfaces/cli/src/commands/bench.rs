//! `ambf-force bench`: nanoseconds per call of each algorithm, as the median of several runs
//! over a pool of random states within the joint limits (the method of the anchors note:
//! warm-up, then runs of N calls cycling through 1024 states).
use crate::args::ModelArgs;
use ambf_algorithms::*;
use ambf_model::Model;
use ambf_spatial::Se3;
use serde_json::json;
use std::hint::black_box;
use std::time::Instant;

#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub model: ModelArgs,
    /// Calls per run (default: 200 000 for ≤ 12 joints, fewer for larger models).
    #[arg(long)]
    pub calls: Option<usize>,
    /// Number of runs; the median is reported.
    #[arg(long, default_value_t = 5)]
    pub runs: usize,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Time with this thread's CPU clock instead of the wall clock (robust to other processes
    /// competing for the cores; it does not see cache or frequency effects of the competition).
    #[arg(long)]
    pub cpu_clock: bool,
    /// Run only these operations (comma-separated names, e.g. `rnea,crba`).
    #[arg(long, value_delimiter = ',')]
    pub only: Vec<String>,
}

struct Pool {
    q: Vec<Vec<f64>>,
    v: Vec<Vec<f64>>,
    a: Vec<Vec<f64>>,
}

/// 1024 states: q uniform within the limits (±π where a joint has none), v, a in [−1, 1].
fn pool(model: &Model) -> Pool {
    let mut s: u64 = 0x2545_F491_4F6C_DD1D;
    let mut u = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    let n = model.nv;
    let mut p = Pool {
        q: vec![],
        v: vec![],
        a: vec![],
    };
    for _ in 0..1024 {
        p.q.push(
            (0..n)
                .map(|k| {
                    let lo = if model.lower[k].is_finite() {
                        model.lower[k]
                    } else {
                        -std::f64::consts::PI
                    };
                    let hi = if model.upper[k].is_finite() {
                        model.upper[k]
                    } else {
                        std::f64::consts::PI
                    };
                    lo + (hi - lo) * u()
                })
                .collect(),
        );
        p.v.push((0..n).map(|_| 2.0 * u() - 1.0).collect());
        p.a.push((0..n).map(|_| 2.0 * u() - 1.0).collect());
    }
    p
}

/// This thread's CPU time in nanoseconds.
fn thread_cpu_ns() -> f64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: clock_gettime writes into the timespec we own; the clock id is a constant.
    unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    ts.tv_sec as f64 * 1e9 + ts.tv_nsec as f64
}

fn median_ns(runs: usize, calls: usize, cpu_clock: bool, mut f: impl FnMut(usize)) -> f64 {
    for k in 0..calls.min(10_000) {
        f(k);
    }
    let mut t: Vec<f64> = (0..runs.max(1))
        .map(|_| {
            let (wall, cpu) = (Instant::now(), thread_cpu_ns());
            for k in 0..calls {
                f(k);
            }
            let ns = if cpu_clock {
                thread_cpu_ns() - cpu
            } else {
                wall.elapsed().as_nanos() as f64
            };
            ns / calls as f64
        })
        .collect();
    t.sort_by(|a, b| a.total_cmp(b));
    t[t.len() / 2]
}

pub fn run(a: &Args, out: &mut String) -> Result<(), String> {
    let model = a.model.load()?;
    let n = model.nv;
    if n == 0 {
        return Err("the model has no joints to benchmark".into());
    }
    let calls = a
        .calls
        .unwrap_or(if n <= 12 { 200_000 } else { 2_400_000 / n });
    if calls == 0 || a.runs == 0 {
        return Err(format!(
            "--calls and --runs must be at least 1 (got {calls} calls, {} runs)",
            a.runs
        ));
    }
    let p = pool(&model);
    let mut d = Data::new(&model);
    let tip = n;
    let frame = Se3::identity();
    let at = |k: usize| k % 1024;
    let mut results: Vec<(&str, f64)> = Vec::new();
    let runs = a.runs;
    // Every operation this model offers, as it is asked about: to name an unknown `--only`.
    let offered = std::cell::RefCell::new(Vec::<String>::new());
    let wanted = |name: &str| {
        offered.borrow_mut().push(name.to_string());
        a.only.is_empty() || a.only.iter().any(|o| o == name)
    };
    // Each entry: name, calls per run, and the call (its result goes through black_box).
    macro_rules! bench {
        ($name:literal, $calls:expr, |$k:ident| $call:expr) => {
            if wanted($name) {
                results.push((
                    $name,
                    median_ns(runs, $calls, a.cpu_clock, |$k| {
                        let _ = black_box($call);
                    }),
                ));
            }
        };
    }
    bench!("fk", calls, |k| forward_kinematics(
        &model,
        &mut d,
        &p.q[at(k)]
    ));
    bench!("jacobian", calls, |k| {
        frame_jacobian(
            &model,
            &mut d,
            &p.q[at(k)],
            tip,
            &frame,
            ReferenceFrame::LocalWorldAligned,
        )
        .map(|j| j[(0, 0)])
    });
    bench!("rnea", calls, |k| rnea(
        &model,
        &mut d,
        &p.q[at(k)],
        &p.v[at(k)],
        &p.a[at(k)]
    )
    .map(|t| t[0]));
    bench!("gravity", calls, |k| gravity(&model, &mut d, &p.q[at(k)])
        .map(|t| t[0]));
    bench!("nle", calls, |k| nonlinear_effects(
        &model,
        &mut d,
        &p.q[at(k)],
        &p.v[at(k)]
    )
    .map(|t| t[0]));
    bench!("crba", calls, |k| crba(&model, &mut d, &p.q[at(k)])
        .map(|m| m[(0, 0)]));
    bench!("aba", calls, |k| aba(
        &model,
        &mut d,
        &p.q[at(k)],
        &p.v[at(k)],
        &p.a[at(k)]
    )
    .map(|t| t[0]));
    bench!("aba_world", calls, |k| aba_world(
        &model,
        &mut d,
        &p.q[at(k)],
        &p.v[at(k)],
        &p.a[at(k)]
    )
    .map(|t| t[0]));
    bench!("regressor", calls / 4, |k| {
        joint_torque_regressor(&model, &mut d, &p.q[at(k)], &p.v[at(k)], &p.a[at(k)])
            .map(|y| y[(0, 0)])
    });
    bench!("coriolis_matrix", calls / 4, |k| {
        coriolis_matrix(&model, &mut d, &p.q[at(k)], &p.v[at(k)]).map(|c| c[(0, 0)])
    });
    bench!("task_space_inertia", calls / 4, |k| {
        task_space_inertia(
            &model,
            &mut d,
            &p.q[at(k)],
            tip,
            &frame,
            ReferenceFrame::LocalWorldAligned,
            0.0,
        )
        .map(|l| l[(0, 0)])
    });
    if !model.loops.is_empty() {
        closed_benches(&model, &p, runs, calls, a, &wanted, &mut results);
    }
    let offered = offered.into_inner();
    if let Some(unknown) = a.only.iter().find(|o| !offered.contains(o)) {
        return Err(format!(
            "--only: '{unknown}' is not an operation of this model; its operations: {}",
            offered.join(", ")
        ));
    }
    if a.json {
        let map: serde_json::Map<String, serde_json::Value> = results
            .iter()
            .map(|(k, v)| (k.to_string(), json!(v)))
            .collect();
        outln!(
            out,
            "{}",
            json!({"engine": "ambf-force", "model": a.model.model.display().to_string(), "nv": n, "calls": calls, "runs": runs, "ns_per_call": map})
        );
    } else {
        outln!(
            out,
            "{} ({} joints), median of {} runs × {} calls",
            a.model.model.display(),
            n,
            runs,
            calls
        );
        for (k, v) in results {
            outln!(out, "  {k:<20} {v:>10.1} ns");
        }
    }
    Ok(())
}

/// The loop algorithms at closed configurations (actuated coordinates at half of the pool's
/// values, passive ones solved; states that do not close are skipped): the closure from a warm
/// start (the previous closed pose, actuated joints moved by 1 mrad, as between two 1 kHz
/// steps at 1 rad/s), actuated gravity, M_a, forward dynamics, and one forward-dynamics step
/// of the simulator (warm closure + forward dynamics).
fn closed_benches<'n>(
    model: &Model,
    p: &Pool,
    runs: usize,
    calls: usize,
    a: &Args,
    wanted: &dyn Fn(&str) -> bool,
    results: &mut Vec<(&'n str, f64)>,
) {
    let mut d = Data::new(model);
    let mut ld = LoopData::new(model);
    let mut closed: Vec<Vec<f64>> = Vec::new();
    for q in &p.q {
        let mut c = model.neutral();
        for &k in &ld.actuated {
            c[k] = 0.5 * q[k];
        }
        if solve_closure(model, &mut d, &mut ld, &mut c, 1e-12, 50).is_ok() {
            closed.push(c);
        }
    }
    if closed.is_empty() {
        return;
    }
    let nc = closed.len();
    let na = ld.actuated.len();
    let starts: Vec<Vec<f64>> = closed
        .iter()
        .map(|c| {
            let mut s = c.clone();
            for &k in &ld.actuated {
                s[k] += 1e-3;
            }
            s
        })
        .collect();
    let at = |k: usize| k % nc;
    let mut scratch = vec![0.0; model.nv];
    let (va, ta): (Vec<f64>, Vec<f64>) = (
        (0..na).map(|c| p.v[0][c]).collect(),
        (0..na).map(|c| p.a[0][c]).collect(),
    );
    macro_rules! bench {
        ($name:literal, $calls:expr, |$k:ident| $call:expr) => {
            if wanted($name) {
                results.push((
                    $name,
                    median_ns(runs, $calls, a.cpu_clock, |$k| {
                        let _ = black_box($call);
                    }),
                ));
            }
        };
    }
    bench!("closure_warm", calls / 4, |k| {
        scratch.copy_from_slice(&starts[at(k)]);
        solve_closure(model, &mut d, &mut ld, &mut scratch, 1e-12, 50).map(|r| r.iterations)
    });
    bench!("actuated_gravity", calls / 4, |k| {
        actuated_gravity(model, &mut d, &mut ld, &closed[at(k)]).map(|g| g[0])
    });
    bench!("closed_mass_matrix", calls / 4, |k| {
        closed_mass_matrix(model, &mut d, &mut ld, &closed[at(k)]).map(|m| m[(0, 0)])
    });
    bench!("closed_fd", calls / 4, |k| {
        closed_forward_dynamics(model, &mut d, &mut ld, &closed[at(k)], &va, &ta).map(|x| x[0])
    });
    bench!("closed_fd_step", calls / 4, |k| {
        scratch.copy_from_slice(&starts[at(k)]);
        let _ = solve_closure(model, &mut d, &mut ld, &mut scratch, 1e-12, 50);
        closed_forward_dynamics(model, &mut d, &mut ld, &scratch, &va, &ta).map(|x| x[0])
    });
}
