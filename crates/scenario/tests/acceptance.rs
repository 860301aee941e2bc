//! The acceptance checks, measured in the built-in simulator on the shipped scenarios.
use ambf_scenario::{run_scenario, RunOptions, RunResult, Scenario};
use std::path::{Path, PathBuf};

fn scenario(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../../scenarios/{name}.yaml"))
}

fn run(name: &str, overrides: &[(&str, &str)]) -> RunResult {
    let o: Vec<(String, String)> = overrides
        .iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect();
    let s = Scenario::load_with(&scenario(name), &o).unwrap_or_else(|e| panic!("{e}"));
    run_scenario(s, &RunOptions::default()).unwrap_or_else(|e| panic!("{e}"))
}

/// Gravity compensation holds each robot to < 1e-6 rad per joint over 10 s at 1 ms, with
/// AMBF's stepping (body damping, one step of latency).
#[test]
fn gravity_compensation_drift_below_1e_6_rad_over_10_s() {
    for name in [
        "kuka_gravity_hold",
        "lbr_med_gravity_hold",
        "mtm_gravity_hold",
    ] {
        let r = run(name, &[]);
        let s = &r.summary;
        assert_eq!(s.steps, 10_000, "{name}");
        println!("{name}: drift per joint {:?}", s.drift_per_joint);
        for (k, d) in s.drift_per_joint.iter().enumerate() {
            assert!(*d < 1e-6, "{name}: joint {k} drifted {d:e} rad");
        }
        // Gravity is on: the held efforts are far from zero.
        let c = &r.log.cols;
        let peak = (0..c.n)
            .map(|k| r.log.get(0, c.tau(k)).abs())
            .fold(0.0, f64::max);
        assert!(peak > 0.1, "{name}: gravity torques {peak}");
    }
}

/// Computed torque tracks the 2 s quintic with an RMS error below 1e-4 rad on every joint.
#[test]
fn computed_torque_rms_below_1e_4_rad_on_the_2_s_quintic() {
    let r = run("kuka_computed_torque_quintic", &[]);
    let s = &r.summary;
    println!(
        "computed torque: RMS {:e} rad, max {:e} rad",
        s.joint_rms, s.joint_max
    );
    assert!(s.joint_rms < 1e-4, "RMS {:e}", s.joint_rms);
    // The reference really moves (≥ 0.5 rad on some joint).
    let c = &r.log.cols;
    let last = r.log.rows() - 1;
    let travel = (0..c.n)
        .map(|k| (r.log.get(last, c.q_des(k)) - r.log.get(0, c.q_des(k))).abs())
        .fold(0.0, f64::max);
    assert!(travel > 0.5, "travel {travel}");
}

/// A constant force F along each axis gives a steady displacement F/K within 1 %.
#[test]
fn impedance_steady_displacement_is_f_over_k_within_1_percent() {
    for (force, axis) in [
        ("[10, 0, 0]", 0),
        ("[-10, 0, 0]", 0),
        ("[0, 10, 0]", 1),
        ("[0, -10, 0]", 1),
        ("[0, 0, 10]", 2),
        ("[0, 0, -10]", 2),
    ] {
        let d = format!("[{{force: {force}, start: 0.5}}]");
        let r = run("kuka_impedance_constant_force", &[("disturbances", &d)]);
        let st = &r.summary.steady;
        assert_eq!(st.len(), 1, "{force}");
        println!(
            "F = {force}: measured {:e} m, F/K {:e} m, error {:.4} %",
            st[0].measured, st[0].predicted, st[0].error_percent
        );
        assert_eq!(st[0].axis, axis);
        assert!(st[0].error_percent < 1.0, "{force}: {:?}", st[0]);
        // The other axes hold.
        let c = &r.log.cols;
        let last = r.log.rows() - 1;
        for a in (0..3).filter(|a| *a != axis) {
            let e = (r.log.get(last, c.x(a)) - r.log.get(last, c.x_des(a))).abs();
            assert!(
                e < 0.01 * st[0].predicted.abs(),
                "{force}: axis {a} moved {e:e}"
            );
        }
    }
}

/// With a low Z stiffness the MTM yields along Z (F/K_z) while X holds (F/K_x), while
/// tracking the line along X.
#[test]
fn compliant_axis_yields_while_the_stiff_one_holds() {
    let r = run("mtm_line_compliant_z", &[]);
    let st = &r.summary.steady;
    let x = st.iter().find(|s| s.axis == 0).expect("x");
    let z = st.iter().find(|s| s.axis == 2).expect("z");
    println!(
        "MTM: x {:e} m (F/K {:e}), z {:e} m (F/K {:e})",
        x.measured, x.predicted, z.measured, z.predicted
    );
    assert!(
        x.error_percent < 1.0 && z.error_percent < 1.0,
        "{x:?} {z:?}"
    );
    assert!(z.measured.abs() > 20.0 * x.measured.abs());
    assert!(z.measured < -0.02);
}

/// The stiffness sweep of the poster (0.3 / 0.5 / 0.7 × 1000 N/m): a higher stiffness gives a
/// larger feedback force, a smaller tracking error and a faster settling.
#[test]
fn stiffer_gives_larger_feedback_force_and_faster_response() {
    let runs: Vec<RunResult> = ["0.3", "0.5", "0.7"]
        .iter()
        .map(|k| run("kuka_impedance_line", &[("controller.stiffness_scale", k)]))
        .collect();
    for (k, r) in ["0.3", "0.5", "0.7"].iter().zip(&runs) {
        println!(
            "scale {k}: peak feedback {:.3} N, RMS {:e} m, max {:e} m, settling {:?} s",
            r.summary.peak_task_force,
            r.summary.cartesian_rms,
            r.summary.cartesian_max,
            r.summary.settling_time
        );
    }
    for w in runs.windows(2) {
        let (a, b) = (&w[0].summary, &w[1].summary);
        assert!(b.peak_task_force > a.peak_task_force, "peak force ordering");
        assert!(b.cartesian_rms < a.cartesian_rms, "RMS ordering");
        assert!(b.cartesian_max < a.cartesian_max, "max error ordering");
        assert!(
            b.settling_time.unwrap() <= a.settling_time.unwrap(),
            "settling ordering"
        );
    }
}

/// Pressing a compliant plane: the contact force grows with the stiffness, and under
/// impedance it is the series-spring value 0.02 K k_env / (K + k_env) within 1 %.
#[test]
fn contact_force_grows_with_stiffness_pd_and_impedance() {
    let k_env = 5000.0;
    let mut last = [0.0, 0.0];
    for scale in ["0.3", "0.5", "1.0"] {
        let imp = run(
            "kuka_press_plane_impedance",
            &[("controller.stiffness_scale", scale)],
        );
        let pd = run(
            "kuka_press_plane_pd",
            &[("controller.stiffness_scale", scale)],
        );
        let k = 1000.0 * scale.parse::<f64>().unwrap();
        let expected = 0.02 * k * k_env / (k + k_env);
        let f_imp = imp.summary.final_contact_force;
        let f_pd = pd.summary.final_contact_force;
        println!("scale {scale}: impedance {f_imp:.4} N (series springs {expected:.4} N), PD {f_pd:.4} N");
        assert!(
            (f_imp - expected).abs() < 0.01 * expected,
            "{f_imp} vs {expected}"
        );
        assert!(f_imp > last[0] && f_pd > last[1]);
        last = [f_imp, f_pd];
    }
}

/// With a desired inertia M_d ≠ Λ the law needs F_ext: fed by the simulated tool sensor the
/// steady contact force is again the series-spring value; without the sensor it is not.
#[test]
fn force_sensor_feeds_the_desired_inertia_law() {
    let m_d = ("controller.inertia", "{translational: 2, rotational: 0.05}");
    let with = run(
        "kuka_press_plane_impedance",
        &[m_d, ("force_sensor", "true")],
    );
    let without = run(
        "kuka_press_plane_impedance",
        &[m_d, ("force_sensor", "false")],
    );
    let expected = 0.02 * 500.0 * 5000.0 / 5500.0;
    let (fw, fo) = (
        with.summary.final_contact_force,
        without.summary.final_contact_force,
    );
    println!(
        "M_d = 2 kg: with sensor {fw:.4} N, without {fo:.4} N, series springs {expected:.4} N"
    );
    assert!((fw - expected).abs() < 0.01 * expected, "{fw}");
    assert!((fo - expected).abs() > 0.1 * expected, "{fo}");
    // The sensor reads the contact force (world axes, at the tool).
    let c = &with.log.cols;
    let last = with.log.rows() - 1;
    assert!((with.log.get(last, c.sensor(2)) - with.log.get(last, c.f_contact(2))).abs() < 1e-9);
}

/// The full (closed-loop) MTM, PSM and ECM: the closed-loop compensation `Gᵀ g` on the
/// actuated joints holds each arm to < 1e-6 rad (m) per joint over 10 s in the closed-loop
/// simulator, with zero effort on the passive joints.
#[test]
fn closed_gravity_compensation_holds_the_full_arms_for_10_s() {
    for name in [
        "mtm_full_gravity_hold",
        "psm_gravity_hold",
        "ecm_gravity_hold",
    ] {
        let r = run(name, &[]);
        let s = &r.summary;
        assert_eq!(s.steps, 10_000, "{name}");
        println!("{name}: drift per joint {:?}", s.drift_per_joint);
        for (k, d) in s.drift_per_joint.iter().enumerate() {
            assert!(*d < 1e-6, "{name}: joint {k} drifted {d:e}");
        }
        assert_eq!(s.safe_steps, 0, "{name}");
        let c = &r.log.cols;
        let m = &run_model(name);
        let peak = (0..c.n)
            .map(|k| r.log.get(0, c.tau(k)).abs())
            .fold(0.0, f64::max);
        assert!(peak > 0.1, "{name}: gravity torques {peak}");
        for k in (0..c.n).filter(|&k| m.joints[k + 1].passive) {
            for row in [0, r.log.rows() - 1] {
                assert_eq!(r.log.get(row, c.tau(k)), 0.0, "{name}: passive joint {k}");
            }
        }
    }
}

fn run_model(name: &str) -> std::sync::Arc<ambf_model::Model> {
    Scenario::load(&scenario(name)).unwrap().model
}

/// The poster's comparison: the serial model's compensation (passive efforts dropped) lets
/// the full MTM fall, the full model's holds it.
#[test]
fn serial_model_compensation_does_not_hold_the_full_mtm() {
    let serial = run("mtm_serial_vs_full_gravity", &[]);
    let full = run(
        "mtm_serial_vs_full_gravity",
        &[("controller_model", "full")],
    );
    println!(
        "serial-model compensation: drift {:e} rad, tool {:e} m; full model: drift {:e} rad",
        serial.summary.drift, serial.summary.cartesian_max, full.summary.drift
    );
    assert!(full.summary.drift < 1e-6, "full: {:e}", full.summary.drift);
    assert!(
        serial.summary.drift > 0.1,
        "serial: {:e}",
        serial.summary.drift
    );
    assert!(serial.summary.cartesian_max > 0.01);
}

/// The compliant-Z line on the full MTM: Z yields F/K_z and X holds F/K_x within 1 %, as on
/// the serial model.
#[test]
fn full_mtm_compliant_axis_yields_while_the_stiff_one_holds() {
    let r = run("mtm_full_line_compliant_z", &[]);
    let st = &r.summary.steady;
    let x = st.iter().find(|s| s.axis == 0).expect("x");
    let z = st.iter().find(|s| s.axis == 2).expect("z");
    println!(
        "full MTM: x {:e} m (F/K {:e}), z {:e} m (F/K {:e}), tracking RMS {:e} m",
        x.measured, x.predicted, z.measured, z.predicted, r.summary.cartesian_rms
    );
    assert!(
        x.error_percent < 1.0 && z.error_percent < 1.0,
        "{x:?} {z:?}"
    );
    assert!(z.measured < -0.02);
    assert_eq!(r.summary.safe_steps, 0);
    // The line was tracked: the tool went 15 cm along +X.
    let c = &r.log.cols;
    let last = r.log.rows() - 1;
    assert!(r.log.get(last, c.x(0)) - r.log.get(0, c.x(0)) > 0.14);
}

/// The same holds with AMBF's soft closure (`closure: soft`): at equilibrium the impulse
/// carries the loop forces, so the closed-loop compensation holds the arms as well.
#[test]
fn closed_gravity_compensation_holds_with_the_soft_closure() {
    for name in ["mtm_full_gravity_hold", "psm_gravity_hold"] {
        let r = run(name, &[("closure", "soft"), ("duration", "2.0")]);
        println!("{name} (soft closure): drift {:e}", r.summary.drift);
        assert_eq!(r.summary.steps, 2_000, "{name}");
        assert!(
            r.summary.drift < 1e-6,
            "{name}: drift {:e}",
            r.summary.drift
        );
        assert_eq!(r.summary.safe_steps, 0, "{name}");
    }
}
