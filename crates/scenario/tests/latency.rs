//! Command latency: the linearised margin against the simulated loop, and the predictor
//! against the zero-latency loop (docs/latency.md).
use ambf_control::RobotState;
use ambf_scenario::{build_controller, run_scenario, RunOptions, RunResult, Scenario};
use ambf_simulation::{Disturbance, Simulator};
use std::path::{Path, PathBuf};

fn scenario(name: &str, overrides: &[(&str, &str)]) -> Scenario {
    let path: PathBuf = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios")
        .join(format!("{name}.yaml"));
    let o: Vec<(String, String)> = overrides
        .iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect();
    Scenario::load_with(&path, &o).unwrap()
}

fn run(s: Scenario) -> RunResult {
    run_scenario(s, &RunOptions::default()).unwrap()
}

fn last_state(r: &RunResult) -> (Vec<f64>, Vec<f64>, f64) {
    let (t, q, qd) = r.log.state(r.log.rows() - 1);
    (q, qd, t)
}

/// The uncompensated law with `latency` steps from (q, q̇) + a 1e-7 rad nudge of the last
/// joint, the reference frozen at t and the disturbances active at t held: the largest
/// joint deviation from (q, q̇) at every step.
fn perturbed(
    s: &Scenario,
    q: &[f64],
    qd: &[f64],
    t: f64,
    latency: usize,
    steps: usize,
) -> Vec<f64> {
    let n = s.model.nv;
    let mut opts = s.sim;
    opts.latency_steps = latency;
    let mut sim = Simulator::new((*s.model).clone(), opts);
    for d in s.disturbances.iter().filter(|d| d.is_active(t)) {
        sim.add_disturbance(Disturbance {
            t_start: 0.0,
            t_end: f64::INFINITY,
            ..*d
        })
        .unwrap();
    }
    let mut law = build_controller(s).unwrap();
    let mut tau = vec![0.0; n];
    law.update(
        &RobotState {
            t,
            q,
            qd,
            wrench_ext: None,
        },
        &mut tau,
    )
    .unwrap();
    let mut q1 = q.to_vec();
    q1[n - 1] += 1e-7;
    sim.reset(&q1, qd).unwrap();
    sim.hold_command(&tau).unwrap();
    let mut dev = Vec::with_capacity(steps);
    for _ in 0..steps {
        let (qs, qds) = (sim.q().to_vec(), sim.qd().to_vec());
        law.update(
            &RobotState {
                t,
                q: &qs,
                qd: &qds,
                wrench_ext: None,
            },
            &mut tau,
        )
        .unwrap();
        sim.step(&tau).unwrap();
        let d = sim
            .q()
            .iter()
            .zip(q)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        dev.push(d);
    }
    dev
}

/// Growth per step of the envelope (max over 20-step blocks) between two steps.
fn growth(dev: &[f64], from: usize, to: usize) -> f64 {
    let env = |k: usize| dev[k - 10..k + 10].iter().copied().fold(0.0, f64::max);
    (env(to).ln() - env(from).ln()) / (to - from) as f64
}

/// The margin the analysis predicts is where the simulated (nonlinear) loop goes unstable,
/// at two operating points of the push scenario: at rest before the push, and at the
/// pushed steady state (where the margin is smaller), with the simulated growth rate of a
/// small perturbation equal to ln |λ| of the critical eigenvalue.
#[test]
fn margin_matches_where_the_simulated_loop_goes_unstable() {
    let s = scenario(
        "kuka_impedance_push_latency",
        &[("latency_compensation", "off"), ("latency_steps", "0")],
    );
    // At rest (t = 0, no push yet).
    let m0 = s.latency_margin(4).unwrap();
    assert_eq!(m0.max_stable, Some(1), "{m0}");
    let c0 = m0.critical.clone().unwrap();
    assert_eq!(c0.latency_steps, 2);
    assert_eq!(c0.label(), "joint link6-link7", "{c0}");
    let (q0, qd0) = (s.q0.clone(), s.qd0.clone());
    let stable = perturbed(&s, &q0, &qd0, 0.0, 1, 3000);
    assert!(
        stable[2990..].iter().all(|&d| d < 3e-8),
        "latency 1 at rest: the perturbation of 1e-7 rad should decay, is {:e}",
        stable[2999]
    );
    let unstable = perturbed(&s, &q0, &qd0, 0.0, 2, 120);
    let g = growth(&unstable, 40, 90);
    let predicted = c0.modulus.ln();
    assert!(
        (g - predicted).abs() < 0.05 * predicted,
        "latency 2 at rest: simulated growth {g:.5}/step vs ln|λ| = {predicted:.5}"
    );

    // At the pushed steady state (the end of a zero-latency run).
    let (q, qd, t) = last_state(&run(s.clone()));
    let m1 = s.latency_margin_at(&q, &qd, t, 4).unwrap();
    assert_eq!(m1.max_stable, Some(0), "{m1}");
    let c1 = m1.critical.clone().unwrap();
    assert_eq!(c1.latency_steps, 1);
    let at0 = perturbed(&s, &q, &qd, t, 0, 3000);
    assert!(
        at0[2990..].iter().all(|&d| d < 3e-8),
        "latency 0 pushed: should decay, is {:e}",
        at0[2999]
    );
    let at1 = perturbed(&s, &q, &qd, t, 1, 700);
    let g = growth(&at1, 300, 600);
    let predicted = c1.modulus.ln();
    assert!(
        (g - predicted).abs() < 0.05 * predicted,
        "latency 1 pushed: simulated growth {g:.5}/step vs ln|λ| = {predicted:.5}"
    );
}

/// The loader warns about a latency beyond the margin only when compensation is off.
#[test]
fn loader_warns_beyond_the_margin_without_compensation() {
    let warned = |s: &Scenario| s.warnings.iter().any(|w| w.contains("latency margin"));
    let off = scenario(
        "kuka_impedance_push_latency",
        &[("latency_compensation", "off")],
    );
    assert!(warned(&off), "{:?}", off.warnings);
    let within = scenario(
        "kuka_impedance_push_latency",
        &[("latency_compensation", "off"), ("latency_steps", "1")],
    );
    assert!(!warned(&within), "{:?}", within.warnings);
    let on = scenario("kuka_impedance_push_latency", &[]);
    assert!(!warned(&on), "{:?}", on.warnings);
}

fn push_displacement(r: &RunResult) -> f64 {
    r.summary.steady[0].measured
}

/// With the model exact the predictor restores the zero-latency loop: F/K holds at 1–5
/// steps where the plain loop diverges from 2 steps on.
#[test]
fn predictor_holds_f_over_k_at_one_to_five_steps() {
    let base = run(scenario(
        "kuka_impedance_push_latency",
        &[("latency_steps", "0")],
    ));
    let d0 = push_displacement(&base);
    assert!((d0 + 0.02).abs() < 1e-4 * 0.02, "latency 0: {d0}");
    for l in ["1", "2", "3", "5"] {
        let r = run(scenario(
            "kuka_impedance_push_latency",
            &[("latency_steps", l)],
        ));
        let s = &r.summary.steady[0];
        assert!(s.error_percent < 1.0, "latency {l}: {s:?}");
        assert!((push_displacement(&r) - d0).abs() < 1e-6, "latency {l}");
        assert_eq!(r.summary.latency_steps, l.parse::<usize>().unwrap());
        assert!(r.summary.latency_compensation.is_some());
    }
    // Negative control: without it, 2 steps throw the tool away.
    let off = run(scenario(
        "kuka_impedance_push_latency",
        &[("latency_steps", "2"), ("latency_compensation", "off")],
    ));
    assert!(off.summary.cartesian_max > 0.2, "{}", off.summary);
}

/// The poster's line (the shipped KUKA line, scale 0.5): with the predictor the tool path
/// at 1–5 steps is the zero-latency one (to 1e-9 m), far inside RMS + 10 %.
#[test]
fn predictor_restores_the_zero_latency_line() {
    let x = |r: &RunResult| -> Vec<[f64; 3]> {
        let log = &r.log;
        (0..log.rows())
            .map(|k| [0, 1, 2].map(|a| log.get(k, log.cols.x(a))))
            .collect()
    };
    let base = run(scenario("kuka_impedance_line", &[("latency_steps", "0")]));
    let x0 = x(&base);
    for l in ["1", "3", "5"] {
        let r = run(scenario("kuka_impedance_line", &[("latency_steps", l)]));
        let worst = x(&r)
            .iter()
            .zip(&x0)
            .flat_map(|(a, b)| (0..3).map(move |i| (a[i] - b[i]).abs()))
            .fold(0.0, f64::max);
        assert!(
            worst < 1e-9,
            "latency {l}: tool path differs by {worst:e} m"
        );
        assert!(r.summary.cartesian_rms <= 1.1 * base.summary.cartesian_rms);
    }
}

/// ±10 % mass error in the controller's model (masses and inertias): the predictor, now
/// with a wrong model, still gives at 1–5 steps the hold the same law gives without latency
/// (the mass error itself moves the hold: its gravity error acts as a force on the spring).
#[test]
fn predictor_with_a_mass_error_keeps_the_zero_latency_result() {
    for scale in ["0.9", "1.1"] {
        let base = run(scenario(
            "kuka_impedance_push_latency",
            &[("latency_steps", "0"), ("controller_mass_scale", scale)],
        ));
        let d0 = push_displacement(&base);
        for l in ["1", "5"] {
            let r = run(scenario(
                "kuka_impedance_push_latency",
                &[("latency_steps", l), ("controller_mass_scale", scale)],
            ));
            let d = push_displacement(&r);
            assert!(
                (d - d0).abs() < 0.01 * 0.02,
                "mass × {scale}, latency {l}: {d} vs {d0} without latency"
            );
        }
    }
}

/// The closed MTM (exact loops, closed-loop law) tracks its compliant line at 1–5 steps with
/// the predictor as without latency.
#[test]
fn predictor_on_the_closed_mtm() {
    let base = run(scenario(
        "mtm_full_line_compliant_z",
        &[("latency_steps", "0")],
    ));
    for l in ["1", "5"] {
        let r = run(scenario(
            "mtm_full_line_compliant_z",
            &[("latency_steps", l)],
        ));
        assert!(
            r.summary.cartesian_rms <= 1.1 * base.summary.cartesian_rms + 1e-6,
            "latency {l}: RMS {} vs {} without latency",
            r.summary.cartesian_rms,
            base.summary.cartesian_rms
        );
    }
}

/// Gain scaling at 2 steps: the scale is half the critical one, the critical one is where
/// the linearised loop of the wrapped law itself (an independent linearisation of
/// `FeedbackScaled`, not the interpolated gains) loses stability; the run holds where the
/// unscaled law diverged, and its deflection is F / (s K), the static balance s K e = F of
/// the scaled task feedback (gravity is carried in full).
#[test]
fn gain_scaling_is_stable_and_softer_by_its_scale() {
    use ambf_control::FeedbackScaled;
    let s = scenario(
        "kuka_impedance_push_latency",
        &[("latency_compensation", "gain_scaling")],
    );
    let (scale, critical) = s.feedback_scale_for_latency(2).unwrap();
    assert!(
        critical > 0.05 && critical < 1.0,
        "critical scale {critical}"
    );
    assert!((scale - critical / ambf_simulation::GAIN_SCALING_MARGIN).abs() < 1e-12);
    let radius = |k: f64| {
        let mut law = FeedbackScaled::new(
            build_controller(&s).unwrap(),
            s.gravity_law().unwrap(),
            k,
            s.model.nv,
        )
        .unwrap();
        ambf_simulation::linearise(&mut law, &s.model, s.sim, &[], &s.q0, &s.qd0, 0.0)
            .unwrap()
            .spectral_radius(2)
    };
    assert!(
        radius(0.97 * critical) <= 1.0 + 1e-5,
        "below the critical scale"
    );
    assert!(
        radius(1.03 * critical) > 1.0 + 1e-5,
        "above the critical scale"
    );
    let r = run(s);
    assert!(r.summary.cartesian_max < 0.2, "{}", r.summary);
    let d = push_displacement(&r);
    let expected = -0.02 / scale;
    assert!(
        (d - expected).abs() < 0.03 * expected.abs(),
        "deflection {d} m vs F/(sK) = {expected} m at s = {scale}"
    );
    assert!(r
        .summary
        .latency_compensation
        .as_deref()
        .is_some_and(|c| c.contains("gain scaling")));
}

/// The scenario's velocity filter reaches the law: a first-order low pass at 5 Hz on the
/// measured velocities adds lag a damped hold does not survive unchanged (its response to
/// the push differs from the raw loop's), while `raw` is the unfiltered loop exactly.
#[test]
fn velocity_filter_reaches_the_law() {
    let rms = |r: &RunResult| r.summary.cartesian_rms;
    let base = run(scenario(
        "kuka_impedance_push_latency",
        &[("latency_steps", "0")],
    ));
    let raw = run(scenario(
        "kuka_impedance_push_latency",
        &[("latency_steps", "0"), ("velocity_filter", "raw")],
    ));
    assert_eq!(rms(&base), rms(&raw));
    let low = run(scenario(
        "kuka_impedance_push_latency",
        &[("latency_steps", "0"), ("velocity_filter", "lowpass:5")],
    ));
    assert!(
        (rms(&low) - rms(&base)).abs() > 1e-3 * rms(&base),
        "{} vs {}",
        rms(&low),
        rms(&base)
    );
    let bad = Scenario::load_with(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../scenarios/kuka_impedance_push_latency.yaml"),
        &[("velocity_filter".to_string(), "kalman".to_string())],
    );
    let e = bad.err().expect("an unknown filter is refused").to_string();
    assert!(
        e.contains("velocity_filter") || e.contains("velocity filter"),
        "{e}"
    );
}

/// Every shipped scenario, with the predictor (the default), at 1 and 5 steps of latency
/// keeps what it shows without latency: tracking RMS and drift within +10 % (and 1e-6),
/// every steady-state F/K displacement within 1 % of F/K, the final contact force within 1 %.
#[test]
fn every_shipped_scenario_keeps_its_zero_latency_result_with_the_predictor() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "yaml"))
        .collect();
    files.sort();
    assert!(files.len() >= 15);
    let load = |p: &Path, l: &str| {
        Scenario::load_with(
            p,
            &[
                ("latency_steps".to_string(), l.to_string()),
                ("latency_compensation".to_string(), "predictor".to_string()),
            ],
        )
        .unwrap()
    };
    for p in &files {
        let name = p.file_stem().unwrap().to_string_lossy().into_owned();
        let base = run(load(p, "0")).summary;
        for l in ["1", "5"] {
            let r = run(load(p, l)).summary;
            let within = |a: f64, b: f64| a <= 1.1 * b + 1e-6;
            assert!(
                within(r.cartesian_rms, base.cartesian_rms),
                "{name}, L = {l}: RMS {} vs {}",
                r.cartesian_rms,
                base.cartesian_rms
            );
            assert!(
                within(r.drift, base.drift),
                "{name}, L = {l}: drift {} vs {}",
                r.drift,
                base.drift
            );
            assert_eq!(r.steady.len(), base.steady.len(), "{name}");
            for (a, b) in r.steady.iter().zip(&base.steady) {
                assert!(
                    (a.measured - b.measured).abs() <= 0.01 * b.predicted.abs(),
                    "{name}, L = {l}: {a:?} vs {b:?}"
                );
            }
            assert!(
                (r.final_contact_force - base.final_contact_force).abs()
                    <= 0.01 * base.final_contact_force.abs() + 1e-9,
                "{name}, L = {l}: contact {} vs {}",
                r.final_contact_force,
                base.final_contact_force
            );
            assert_eq!(r.safe_steps, 0, "{name}, L = {l}");
        }
    }
}
