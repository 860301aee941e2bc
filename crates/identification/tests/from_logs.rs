//! Identification from logs of the built-in simulator in its AMBF mode (1 ms semi-implicit
//! Euler, body damping, one step of command latency, AMBF's slider forces), of a "true"
//! robot whose masses, COMs and inertias differ from the file's: the log is written as CSV
//! and read back, the nominal model identifies the truth's base parameters, and a held-out
//! log is predicted. The simulator (ABA, the closed dynamics) is the reference, not the
//! regressor under test; the log carries only q and the commands, so velocities and
//! accelerations come from the preprocessing's differences.
use ambf_algorithms::{closed_inverse_dynamics, rnea, Data, LoopData};
use ambf_identification::*;
use ambf_model::Model;
use ambf_simulation::{LoopMode, SimOptions, Simulator};
use ambf_spatial::{Inertia, Mat3, Vec3};
use ambf_test_support::rng::Lcg;
use std::path::Path;

/// Every link's mass ×(0.8..1.2), its COM moved up to 1 cm, its inertia scaled (kept
/// physical); the bodies (damping, slider force points) as in the file.
fn perturbed(m: &Model, r: &mut Lcg) -> Model {
    let mut t = m.clone();
    for i in t.inertias.iter_mut().skip(1) {
        let mass = i.mass * (1.0 + r.sym(0.2));
        let com = i.com() + Vec3::new(r.sym(0.01), r.sym(0.01), r.sym(0.01));
        let ic = i.inertia_at_com() * (1.0 + r.sym(0.2));
        let off = 0.05 * ic.diagonal().min();
        let ic = ic + Mat3::new(0.0, off, 0.0, off, 0.0, 0.0, 0.0, 0.0, 0.0);
        *i = Inertia::from_com(mass, com, ic);
    }
    t
}

/// `seconds` of the truth in the simulator, tracking a sum of sines inside the joint ranges; the log as `ambf-force run` writes it (a row: the
/// state and the command computed from it).
fn simulate(truth: &Model, nominal: &Model, loops: LoopMode, seconds: f64, seed: u64) -> String {
    let n = truth.nv;
    let mut sim = Simulator::new(
        truth.clone(),
        SimOptions {
            loops,
            ..SimOptions::default()
        },
    );
    let driven: Vec<usize> = if loops == LoopMode::Exact {
        LoopData::new(truth).actuated.clone()
    } else {
        (0..n).collect()
    };
    let mut r = Lcg(seed);
    let mid: Vec<f64> = (0..n)
        .map(|k| 0.5 * (truth.lower[k].max(-1.0) + truth.upper[k].min(1.0)))
        .collect();
    let amp: Vec<f64> = (0..n)
        .map(|k| 0.3 * (truth.upper[k].min(1.0) - truth.lower[k].max(-1.0)))
        .collect();
    let freqs: Vec<[f64; 3]> = (0..n)
        .map(|_| [0.3 + r.u(), 0.7 + 1.5 * r.u(), 1.5 + 2.0 * r.u()])
        .collect();
    let reference = |k: usize, t: f64| -> f64 {
        let f = freqs[k];
        mid[k]
            + amp[k]
                * (0.5 * (2.0 * std::f64::consts::PI * f[0] * t).sin()
                    + 0.3 * (2.0 * std::f64::consts::PI * f[1] * t).sin()
                    + 0.2 * (2.0 * std::f64::consts::PI * f[2] * t).sin())
    };
    let mut q0 = sim.q().to_vec();
    for &k in &driven {
        q0[k] = reference(k, 0.0);
    }
    sim.reset(&q0, &vec![0.0; n]).unwrap();
    // The excitation: computed torque with the truth's own dynamics (it only generates the
    // data; the PSM's light tool links couple too strongly to the arm for a plain servo),
    // q̈_d = q̈_ref + ω²(q_ref − q) + 2ω(q̇_ref − q̇) at 4 Hz.
    let mut d = Data::new(truth);
    let mut ld = (loops == LoopMode::Exact).then(|| LoopData::new(truth));
    let w = 2.0 * std::f64::consts::PI * 4.0;
    let derivative = |k: usize, t: f64, order: i32| -> f64 {
        let f = freqs[k];
        [(0.5, f[0]), (0.3, f[1]), (0.2, f[2])]
            .iter()
            .map(|&(a, fi)| {
                let om = 2.0 * std::f64::consts::PI * fi;
                let phase = om * t + 0.5 * std::f64::consts::PI * order as f64;
                amp[k] * a * om.powi(order) * phase.sin()
            })
            .sum()
    };
    let names: Vec<&str> = driven
        .iter()
        .map(|&k| nominal.joints[k + 1].name.as_str())
        .collect();
    let mut csv = String::from("t");
    for g in ["q", "tau"] {
        for j in &names {
            csv += &format!(",{g}[{j}]");
        }
    }
    csv.push('\n');
    let steps = (seconds / 1e-3) as usize;
    let mut tau = vec![0.0; n];
    for _ in 0..steps {
        let (q, qd, t) = (sim.q().to_vec(), sim.qd().to_vec(), sim.t());
        let acc: Vec<f64> = driven
            .iter()
            .map(|&k| {
                derivative(k, t, 2)
                    + w * w * (reference(k, t) - q[k])
                    + 2.0 * w * (derivative(k, t, 1) - qd[k])
            })
            .collect();
        tau.fill(0.0);
        match ld.as_mut() {
            Some(ld) => {
                let qd_a: Vec<f64> = driven.iter().map(|&k| qd[k]).collect();
                let t_a = closed_inverse_dynamics(truth, &mut d, ld, &q, &qd_a, &acc).unwrap();
                for (c, &k) in driven.iter().enumerate() {
                    tau[k] = t_a[c];
                }
            }
            None => tau.copy_from_slice(rnea(truth, &mut d, &q, &qd, &acc).unwrap().as_slice()),
        }
        csv += &format!("{t}");
        for &k in &driven {
            csv += &format!(",{:e}", q[k]);
        }
        for &k in &driven {
            csv += &format!(",{:e}", tau[k]);
        }
        csv.push('\n');
        let report = sim.step(&tau).unwrap();
        let hit: Vec<usize> = (0..n).filter(|&k| report.limits_hit[k]).collect();
        assert!(
            hit.is_empty(),
            "the excitation reached a joint limit at t = {t}: {hit:?} q {:?}",
            sim.q()
        );
    }
    csv
}

fn run(name: &str, loops: LoopMode) {
    let nominal = ambf_test_support::models::shipped(name);
    let truth = perturbed(&nominal, &mut Lcg(3));
    let fit = MotionLog::parse(
        &simulate(&truth, &nominal, loops, 6.0, 11),
        Path::new("fit.csv"),
    )
    .unwrap();
    let closed = loops == LoopMode::Exact;
    let pre = Preprocessing {
        cutoff_hz: None,
        effort_delay: 1,
        damping_factor: nominal.uniform_body_damping_factor(fit.dt).unwrap(),
        trim: 0,
    };
    let opts = IdentifyOptions {
        terms: JointTerms::NONE,
        closed,
        method: Method::Ordinary,
        preprocessing: pre,
    };
    let mut ident = identify(nominal.clone(), std::slice::from_ref(&fit), &opts).unwrap();
    // The truth's base parameters: its θ folded by the same combination.
    let truth_id = IdentificationModel::new(truth.clone(), JointTerms::NONE, closed);
    let beta_true = ident.base.of(&truth_id.parameters_of(&Default::default()));
    let beta_nominal = ident.base.of(&ident.prior);
    let rel = |a: &[f64]| {
        a.iter()
            .zip(&beta_true)
            .map(|(x, t)| (x - t).abs() / (1e-3 + t.abs()))
            .fold(0.0, f64::max)
    };
    let (worst, nominal_gap) = (rel(&ident.estimate.beta), rel(&beta_nominal));
    let e = &ident.estimate;
    let effort_rms = (e.joint_effort_rms.iter().map(|x| x * x).sum::<f64>()
        / e.joint_effort_rms.len() as f64)
        .sqrt();
    println!(
        "{name}: {} base parameters from {} samples, condition {:.3e}; residual RMS {:.2e} of {effort_rms:.2e}; worst relative error {worst:.2e} (the file's own values: {nominal_gap:.2e})",
        ident.base.len(),
        ident.samples,
        e.condition,
        e.residual_rms
    );
    assert!(nominal_gap > 1e-2, "the truth differs from the file");
    // The rows are exact: the preprocessing's conventions are the simulator's step.
    assert!(
        e.residual_rms < 1e-9 * effort_rms,
        "{name}: residual {:.2e}",
        e.residual_rms
    );
    // A slider's efforts read as generalized forces (not as AMBF applies them) leave a
    // residual that no parameters explain: the identification sees the actuation.
    if !nominal.efforts_are_generalized() {
        let wrong = identify(nominal.with_generalized_efforts(), &[fit], &opts).unwrap();
        println!(
            "{name}: with the efforts taken as generalized forces the residual is {:.2e}",
            wrong.estimate.residual_rms
        );
        assert!(wrong.estimate.residual_rms > 1e4 * e.residual_rms.max(1e-12));
    }
    // Each base parameter, where the motion determines them all (the PSM's light tool links
    // leave its regressor's condition at 2e10: there the prediction below is the check).
    if e.condition < 1e6 {
        assert!(
            worst < 1e-6,
            "{name}: base parameters recovered to {worst:.2e}"
        );
    }
    // θ̂ has the estimated base parameters.
    let folded = ident.base.of(&ident.theta);
    for (a, b) in folded.iter().zip(&ident.estimate.beta) {
        assert!((a - b).abs() < 1e-9 * (1.0 + b.abs()));
    }
    // A held-out log: another excitation.
    let test = MotionLog::parse(
        &simulate(&truth, &nominal, loops, 2.0, 29),
        Path::new("test.csv"),
    )
    .unwrap();
    let (fits, _) = ident.predict(&test, &pre).unwrap();
    for (j, f) in fits.iter().enumerate() {
        println!(
            "  {}: held-out RMS error {:.2e} of {:.2e}",
            ident.model.model().joints[ident.model.driven()[j] + 1].name,
            f.error_rms,
            f.effort_rms
        );
        assert!(f.error_rms < 1e-6 * f.effort_rms.max(1e-3), "{f:?}");
    }
}

/// The consistent estimate (log-Cholesky): on exact data it reaches the truth (which is a
/// rigid body, so the unconstrained optimum is consistent); on noisy efforts, where least
/// squares gives links no rigid body can have, it keeps every link physical for little more
/// residual.
#[test]
fn the_consistent_estimate_keeps_every_link_a_rigid_body() {
    let nominal = ambf_test_support::models::shipped("kuka");
    let truth = perturbed(&nominal, &mut Lcg(3));
    let text = simulate(&truth, &nominal, LoopMode::Cut, 4.0, 11);
    let pre = Preprocessing {
        cutoff_hz: None,
        effort_delay: 1,
        damping_factor: nominal.uniform_body_damping_factor(1e-3).unwrap(),
        trim: 0,
    };
    let opts = |method| IdentifyOptions {
        terms: JointTerms::NONE,
        closed: false,
        method,
        preprocessing: pre,
    };
    let exact = MotionLog::parse(&text, Path::new("exact.csv")).unwrap();
    let c = identify(
        nominal.clone(),
        std::slice::from_ref(&exact),
        &opts(Method::Consistent),
    )
    .unwrap();
    let truth_id = IdentificationModel::new(truth.clone(), JointTerms::NONE, false);
    let beta_true = c.base.of(&truth_id.parameters_of(&Default::default()));
    let worst = c
        .estimate
        .beta
        .iter()
        .zip(&beta_true)
        .map(|(x, t)| (x - t).abs() / (1e-3 + t.abs()))
        .fold(0.0, f64::max);
    println!("consistent on exact data: worst relative error {worst:.2e}");
    assert!(worst < 1e-6, "{worst:.2e}");
    assert!(inconsistent_links(&c).is_empty());
    // Noise on the logged efforts: 5 % of each joint's RMS effort, Gaussian (Box–Muller).
    let mut r = Lcg(17);
    let rms: Vec<f64> = (0..exact.joints.len())
        .map(|j| {
            (exact.tau.iter().map(|row| row[j] * row[j]).sum::<f64>() / exact.tau.len() as f64)
                .sqrt()
        })
        .collect();
    let mut noisy = exact.clone();
    for row in &mut noisy.tau {
        for (j, t) in row.iter_mut().enumerate() {
            *t += 0.05 * rms[j] * r.normal();
        }
    }
    let ols = identify(
        nominal.clone(),
        std::slice::from_ref(&noisy),
        &opts(Method::Ordinary),
    )
    .unwrap();
    let con = identify(
        nominal.clone(),
        std::slice::from_ref(&noisy),
        &opts(Method::Consistent),
    )
    .unwrap();
    let (bad_ols, bad_con) = (inconsistent_links(&ols), inconsistent_links(&con));
    println!(
        "noisy: OLS residual {:.4e} with {} inconsistent links, consistent {:.4e} with {}",
        ols.estimate.residual_rms,
        bad_ols.len(),
        con.estimate.residual_rms,
        bad_con.len()
    );
    assert!(
        !bad_ols.is_empty(),
        "the noise makes least squares unphysical (the check can fail)"
    );
    assert!(bad_con.is_empty(), "{bad_con:?}");
    assert!(con.estimate.residual_rms >= ols.estimate.residual_rms * (1.0 - 1e-9));
    assert!(con.estimate.residual_rms <= ols.estimate.residual_rms * 1.05);
}

#[test]
fn the_kukas_base_parameters_come_back_from_a_simulated_log() {
    run("kuka", LoopMode::Cut);
}

#[test]
fn the_closed_psms_base_parameters_come_back_through_its_slider_and_loops() {
    run("psm", LoopMode::Exact);
}
