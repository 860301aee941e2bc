//! Identification on data with a known answer: efforts computed from a "true" robot whose
//! masses, centres of mass, inertias and joint friction differ from the nominal file's, by
//! the tree's RNEA or, on the closed MTM, the closed inverse dynamics (not by the regressor
//! under test). Noise-free, the base parameters come back to 1e-8 and a held-out set is
//! predicted to round-off; with noise, the errors fall inside the reported intervals at the
//! rate their confidence says.
use ambf_algorithms::{
    base_parameters_of, closed_inverse_dynamics, rnea, solve_closure, Data, LoopData,
};
use ambf_identification::*;
use ambf_model::Model;
use ambf_spatial::{Inertia, Mat3, Vec3};
use ambf_test_support::rng::Lcg;

/// The true robot: every link's mass ×(0.7..1.3), its COM moved up to 2 cm, its inertia
/// scaled and given products of inertia (kept physical).
fn perturbed(m: &Model, r: &mut Lcg) -> Model {
    let mut t = m.clone();
    for i in t.inertias.iter_mut().skip(1) {
        let mass = i.mass * (1.0 + r.sym(0.3));
        let com = i.com() + Vec3::new(r.sym(0.02), r.sym(0.02), r.sym(0.02));
        let ic = i.inertia_at_com() * (1.0 + r.sym(0.3));
        let off = 0.1 * ic.diagonal().min();
        let ic = ic + Mat3::new(0.0, off, 0.0, off, 0.0, 0.0, 0.0, 0.0, 0.0);
        *i = Inertia::from_com(mass, com, ic);
    }
    t
}

fn friction(n: usize, r: &mut Lcg) -> JointFriction {
    JointFriction {
        viscous: (0..n).map(|_| 0.1 + r.u()).collect(),
        coulomb: (0..n).map(|_| 0.05 + 0.3 * r.u()).collect(),
        offset: (0..n).map(|_| r.sym(0.2)).collect(),
        spring: (0..n).map(|_| r.sym(0.5)).collect(),
    }
}

type Sample = (Vec<f64>, Vec<f64>, Vec<f64>);

/// Random states within the joint ranges (closed arms: closed), and their true efforts on
/// the driven joints.
fn data(
    truth: &Model,
    f: &JointFriction,
    driven: &[usize],
    closed: bool,
    count: usize,
    r: &mut Lcg,
) -> (Vec<Sample>, Vec<f64>) {
    let n = truth.nv;
    let mut d = Data::new(truth);
    let mut ld = closed.then(|| LoopData::new(truth));
    let mut samples = Vec::new();
    let mut tau = Vec::new();
    for _ in 0..count {
        let mut q = vec![0.0; n];
        for &k in driven {
            let (lo, hi) = (truth.lower[k].max(-1.5), truth.upper[k].min(1.5));
            q[k] = 0.5 * (lo + hi) + 0.4 * (hi - lo) * r.sym(1.0);
        }
        let qd: Vec<f64> = (0..n).map(|_| r.sym(1.5)).collect();
        let qdd: Vec<f64> = (0..n).map(|_| r.sym(3.0)).collect();
        let t: Vec<f64> = match &mut ld {
            Some(ld) => {
                solve_closure(truth, &mut d, ld, &mut q, 1e-13, 50).unwrap();
                let va: Vec<f64> = driven.iter().map(|&k| qd[k]).collect();
                let aa: Vec<f64> = driven.iter().map(|&k| qdd[k]).collect();
                closed_inverse_dynamics(truth, &mut d, ld, &q, &va, &aa)
                    .unwrap()
                    .iter()
                    .copied()
                    .collect()
            }
            None => rnea(truth, &mut d, &q, &qd, &qdd)
                .unwrap()
                .iter()
                .copied()
                .collect(),
        };
        for (c, &k) in driven.iter().enumerate() {
            tau.push(t[c] + f.effort(k, q[k], qd[k]));
        }
        samples.push((q, qd, qdd));
    }
    (samples, tau)
}

fn recover(name: &str, closed: bool) {
    let nominal = ambf_test_support::models::shipped(name);
    let mut r = Lcg(7);
    let truth = perturbed(&nominal, &mut r);
    let mut id = IdentificationModel::new(nominal.clone(), JointTerms::ALL, closed);
    let driven = id.driven().to_vec();
    let f = friction(nominal.nv, &mut r);
    let (fit, tau) = data(&truth, &f, &driven, closed, 400, &mut r);
    let w = id.stack(&fit).unwrap();
    let base = base_parameters_of(w.clone(), 1e-8);
    // The truth's base parameters: its θ folded by the base combination.
    let truth_id = IdentificationModel::new(truth.clone(), JointTerms::ALL, closed);
    let beta_true = base.of(&truth_id.parameters_of(&f));
    let est = ordinary_least_squares(&w, &tau, &base).unwrap();
    let worst = est
        .beta
        .iter()
        .zip(&beta_true)
        .map(|(a, b)| (a - b).abs() / (1.0 + b.abs()))
        .fold(0.0, f64::max);
    println!(
        "{name}: {} base parameters of {}, condition {:.3e}, worst relative error {worst:.2e}",
        base.len(),
        id.parameters(),
        est.condition
    );
    assert!(
        worst < 1e-8,
        "{name}: base parameters recovered to {worst:.2e}"
    );
    // A held-out set, predicted by the base regressor and β̂.
    let (test, tau_test) = data(&truth, &f, &driven, closed, 50, &mut r);
    let wt = id.stack(&test).unwrap().select_columns(&base.independent);
    let pred = wt * nalgebra::DVector::from_vec(est.beta.clone());
    let scale = (tau_test.iter().map(|t| t * t).sum::<f64>() / tau_test.len() as f64).sqrt();
    let err = (pred
        .iter()
        .zip(&tau_test)
        .map(|(p, t)| (p - t).powi(2))
        .sum::<f64>()
        / tau_test.len() as f64)
        .sqrt();
    assert!(
        err < 1e-9 * scale,
        "{name}: held-out RMS error {err:.2e} of {scale:.2e}"
    );
    // With noise: σ = 0.05 N·m on every effort; |β̂ − β| ≤ 3σ̂ for (nearly) all.
    let noisy: Vec<f64> = tau.iter().map(|t| t + 0.05 * r.normal()).collect();
    let est = ordinary_least_squares(&w, &noisy, &base).unwrap();
    let inside = est
        .beta
        .iter()
        .zip(&beta_true)
        .zip(&est.std)
        .filter(|((b, t), s)| (*b - *t).abs() <= 3.0 * *s)
        .count();
    let share = inside as f64 / base.len() as f64;
    println!(
        "{name}: noisy: residual RMS {:.4} (σ 0.05), {inside} of {} within 3σ̂",
        est.residual_rms,
        base.len()
    );
    assert!(
        (est.residual_rms - 0.05).abs() < 0.01,
        "{name}: residual {}",
        est.residual_rms
    );
    assert!(
        share >= 0.95,
        "{name}: only {inside} of {} within 3σ̂",
        base.len()
    );
}

#[test]
fn the_kukas_base_parameters_and_friction_are_recovered() {
    recover("kuka", false);
}

#[test]
fn the_closed_mtms_base_parameters_are_recovered_through_its_actuated_joints() {
    recover("mtm", true);
}

#[test]
fn the_columns_are_named() {
    let m = ambf_test_support::models::shipped("kuka");
    let id = IdentificationModel::new(m, JointTerms::ALL, false);
    assert_eq!(id.parameter_name(0), "m[link1]");
    assert_eq!(id.parameter_name(9), "Izz[link1]");
    assert_eq!(id.parameter_name(70), "fv[base-link1]");
    assert_eq!(id.parameter_name(73), "ks[base-link1]");
    assert_eq!(id.parameters(), 70 + 4 * 7);
}

#[test]
fn weighted_least_squares_finds_each_joints_noise_and_stays_inside_its_intervals() {
    let nominal = ambf_test_support::models::shipped("kuka");
    let mut r = Lcg(11);
    let truth = perturbed(&nominal, &mut r);
    let mut id = IdentificationModel::new(nominal.clone(), JointTerms::ALL, false);
    let driven = id.driven().to_vec();
    let m = driven.len();
    let f = friction(nominal.nv, &mut r);
    let (fit, tau) = data(&truth, &f, &driven, false, 600, &mut r);
    let w = id.stack(&fit).unwrap();
    let base = base_parameters_of(w.clone(), 1e-8);
    let truth_id = IdentificationModel::new(truth, JointTerms::ALL, false);
    let beta_true = base.of(&truth_id.parameters_of(&f));
    // Each joint its own noise level, 0.01 to 0.3 N·m.
    let sigma: Vec<f64> = (0..m).map(|j| 0.01 * 3f64.powf(j as f64 / 2.0)).collect();
    let noisy: Vec<f64> = tau
        .iter()
        .enumerate()
        .map(|(row, t)| t + sigma[row % m] * r.normal())
        .collect();
    let ols = ordinary_least_squares(&w, &noisy, &base).unwrap();
    let wls = weighted_least_squares(&w, &noisy, &base, m).unwrap();
    for (j, (found, given)) in wls.joint_sigma.iter().zip(&sigma).enumerate() {
        let e = (found / given - 1.0).abs();
        assert!(e < 0.15, "joint {j}: σ̂ {found} vs σ {given}");
    }
    let inside = wls
        .beta
        .iter()
        .zip(&beta_true)
        .zip(&wls.std)
        .filter(|((b, t), s)| (*b - *t).abs() <= 3.0 * *s)
        .count();
    assert!(
        inside as f64 >= 0.95 * base.len() as f64,
        "{inside} of {} within 3σ̂",
        base.len()
    );
    // Weighing helps: the WLS intervals are narrower than OLS's on most parameters.
    let narrower = wls.std.iter().zip(&ols.std).filter(|(a, b)| a < b).count();
    println!(
        "WLS: σ̂ {:?}; {inside} of {} within 3σ̂; {narrower} intervals narrower than OLS's",
        wls.joint_sigma
            .iter()
            .map(|s| (s * 1e3).round() / 1e3)
            .collect::<Vec<_>>(),
        base.len()
    );
    assert!(
        narrower * 2 > base.len(),
        "only {narrower} of {} narrower",
        base.len()
    );
}
