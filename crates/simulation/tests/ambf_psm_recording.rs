//! Agreement with AMBF itself on a closed arm with a slider: the PSM under the closed model's
//! actuated gravity torques, commanded as plain joint efforts (tests/data/
//! psm_gravity_compensation_hold.csv, recorded by AMBF 2.0 in lock-step at 1 ms; see
//! tests/data/README.md). AMBF applies the insertion effort (−58.9 N) as central forces at the
//! two bodies' COMs, a couple on the pitch that the torques did not expect: the pitch falls to
//! its limit in about 1.5 s. The built-in simulator applies efforts the same way
//! (`ambf_algorithms::ActuationMap`), so it must fall with it; with every effort taken as its
//! joint's generalized force (the semantics the torques were computed for) it holds.
mod common;
use ambf_simulation::{LoopMode, SimOptions, Simulator};

struct Recording {
    names: Vec<String>,
    q: Vec<Vec<f64>>,
    tau: Vec<Vec<f64>>,
}

fn recording() -> Recording {
    let text = std::fs::read_to_string(
        common::manifest().join("tests/data/psm_gravity_compensation_hold.csv"),
    )
    .expect("recording");
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let names: Vec<String> = header
        .iter()
        .filter_map(|h| h.strip_prefix("q_"))
        .map(str::to_string)
        .collect();
    let col = |p: &str, n: &str| header.iter().position(|h| *h == format!("{p}{n}")).unwrap();
    let (qc, tc): (Vec<usize>, Vec<usize>) =
        names.iter().map(|n| (col("q_", n), col("tau_", n))).unzip();
    let (mut q, mut tau) = (Vec::new(), Vec::new());
    for l in lines {
        let f: Vec<&str> = l.split(',').collect();
        q.push(qc.iter().map(|&c| f[c].parse().unwrap()).collect());
        tau.push(tc.iter().map(|&c| f[c].parse().unwrap()).collect());
    }
    Recording { names, q, tau }
}

/// Runs the recording's efforts from the ADF pose (row k's effort acts during step k + 1; the
/// first step has none) and returns, per step, |q − q_AMBF| of the pitch and the pitch itself.
fn replay(efforts_as_ambf: bool, steps: usize) -> Vec<(f64, f64)> {
    let rec = recording();
    let model = common::arm("psm");
    let model = if efforts_as_ambf {
        model
    } else {
        model.with_generalized_efforts()
    };
    let idx: Vec<usize> = rec
        .names
        .iter()
        .map(|n| model.joint_index(n).unwrap_or_else(|| panic!("joint {n}")))
        .collect();
    let pitch = rec
        .names
        .iter()
        .position(|n| n == "yawlink-pitchbacklink")
        .unwrap();
    let n = model.nv;
    let opts = SimOptions {
        latency_steps: 0,
        loops: "soft".parse::<LoopMode>().unwrap(),
        ..SimOptions::default()
    };
    let mut sim = Simulator::new(model, opts);
    sim.reset(&vec![0.0; n], &vec![0.0; n]).unwrap();
    let mut tau = vec![0.0; n];
    let mut out = Vec::new();
    for k in 0..steps {
        sim.step(&tau).unwrap();
        let q = sim.q()[idx[pitch]];
        out.push(((q - rec.q[k][pitch]).abs(), q));
        for (c, &j) in idx.iter().enumerate() {
            tau[j] = rec.tau[k][c];
        }
    }
    out
}

#[test]
fn psm_pitch_falls_as_in_ambf_under_ambfs_slider_forces() {
    let steps = 1250;
    let ambf = replay(true, steps);
    let generalized = replay(false, steps);
    let max_to = |r: &[(f64, f64)], t: usize| r[..t].iter().map(|x| x.0).fold(0.0, f64::max);
    for t in [100, 250, 500, 1000, 1250] {
        let e = ambf[..t].iter().map(|x| x.0).fold(0.0, f64::max);
        let g = generalized[..t].iter().map(|x| x.0).fold(0.0, f64::max);
        println!(
            "up to {t} ms: max |pitch − AMBF| {e:.3e} rad with AMBF's slider forces (pitch {:.4}), {g:.3e} with generalized efforts (pitch {:.4})",
            ambf[t - 1].1,
            generalized[t - 1].1
        );
    }
    // Measured: 2.7e-4 rad up to 100 ms, 3.4e-4 up to 250 ms, 5.7e-3 up to 1 s (pitch at
    // −0.35 rad), 1.1e-2 up to 1.25 s; with generalized efforts 4.0e-2, 1.1 and 1.2 rad. (The
    // recording reaches the pitch's lower limit near 1.5 s.)
    assert!(max_to(&ambf, 250) < 1e-3, "{}", max_to(&ambf, 250));
    assert!(max_to(&ambf, 1000) < 1.5e-2, "{}", max_to(&ambf, 1000));
    assert!(ambf[999].1 < -0.3, "the pitch falls: {}", ambf[999].1);
    assert!(max_to(&generalized, 1000) > 20.0 * max_to(&ambf, 1000));
}
