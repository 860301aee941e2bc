//! The shipped teleoperation scenarios (the closed MTM driving the closed PSM) run as their
//! files say, and a malformed one is an error that names its line.
use ambf_scenario::{run_teleoperation, RunOptions, TeleopScenario};
use std::path::{Path, PathBuf};

fn shipped(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../../scenarios/teleoperation/{name}.yaml"))
}

fn run(name: &str, overrides: &[(&str, &str)]) -> ambf_scenario::TeleopSummary {
    let o: Vec<(String, String)> = overrides
        .iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect();
    let s = TeleopScenario::load_with(&shipped(name), &o).unwrap_or_else(|e| panic!("{e}"));
    let r = run_teleoperation(&s, &RunOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    eprintln!("{}", r.summary);
    assert_eq!(r.master_log.rows(), r.summary.steps);
    assert_eq!(r.slave_log.rows(), r.summary.steps);
    assert_eq!(r.pair.rows(), r.summary.steps);
    r.summary
}

#[test]
fn free_motion_tracks_the_scaled_master_and_stays_passive() {
    let s = run("free_motion", &[]);
    assert!(s.slave_travel > 0.019, "{}", s.slave_travel);
    assert!(s.tracking_rms < 2e-3, "{}", s.tracking_rms);
    assert!(
        s.worst_net_output <= 1e-9 * s.exchanged,
        "{}",
        s.worst_net_output
    );
    assert!(s.force_ratio.is_none(), "no contact in free motion");
}

#[test]
fn in_contact_the_handle_renders_the_block_force_times_the_force_scale() {
    let s = run("block_contact", &[]);
    assert!(s.contact_force > 1.0, "{}", s.contact_force);
    let ratio = s.force_ratio.expect("in contact");
    assert!((ratio - 1.0).abs() < 0.02, "{ratio}");
    // The file also estimates the contact from the PSM's efforts (logged: position–position
    // renders the coupling's reaction).
    let estimated = s.estimated_force.expect("the file estimates");
    assert!((estimated - s.contact_force).abs() < 1e-6 * s.contact_force);
    assert!(
        s.worst_net_output <= 1e-9 * s.exchanged,
        "{}",
        s.worst_net_output
    );
}

/// Force-reflecting with no force sensor: the master renders the wrench estimated from the
/// PSM's joint efforts, and in steady contact the handle still feels the block's force (the
/// simulator's contact force, an independent measurement) times the force scale. (Without
/// the passivity layer: force reflection is not passive in free motion, docs/teleoperation.md.)
#[test]
fn the_wrench_estimated_from_the_psm_efforts_is_the_block_force() {
    let s = run(
        "block_contact",
        &[
            ("teleoperation.architecture", "force_reflecting"),
            ("teleoperation.passivity", "off"),
        ],
    );
    assert!(s.contact_force > 1.0, "{}", s.contact_force);
    let estimated = s.estimated_force.expect("estimated");
    let err = (estimated - s.contact_force).abs() / s.contact_force;
    eprintln!(
        "estimated {estimated} N, contact {} N: {err:.2e}",
        s.contact_force
    );
    assert!(err < 1e-3, "{err}");
    let ratio = s.force_ratio.expect("in contact");
    assert!((ratio - 1.0).abs() < 0.02, "{ratio}");
}

/// The negative control: the stiff wall with 5 steps of delay and no passivity layer swings
/// and the two-port gives out joules; with the layer it gives out nothing (within round-off),
/// stays on the wall and is an order of magnitude stiller (measured: late swing 3.6e-3
/// without the layer, 3.7e-4 with it; 5.9 J given out without it, 3e-24 J with it).
#[test]
fn the_stiff_wall_goes_unstable_without_the_passivity_layer() {
    let plain = run("stiff_wall", &[("teleoperation.passivity", "off")]);
    assert!(plain.late_swing > 1e-3, "{}", plain.late_swing);
    assert!(plain.worst_net_output > 1.0, "{}", plain.worst_net_output);
    let layered = run("stiff_wall", &[]);
    assert!(
        layered.worst_net_output <= 1e-9 * layered.exchanged,
        "{}",
        layered.worst_net_output
    );
    assert!(layered.contact_force > 1.0, "{}", layered.contact_force);
    assert!(
        layered.late_swing < 0.15 * plain.late_swing,
        "{}",
        layered.late_swing
    );
}

/// Issue 14's passivity check: over every shipped scenario, with 0 to 5 periods of delay on
/// each link, the two-port never gives out more energy than it took in (the independent
/// meter's books, within round-off).
#[test]
fn every_shipped_scenario_is_passive_with_0_to_5_steps_of_delay() {
    for name in ["free_motion", "block_contact", "stiff_wall"] {
        for delay in 0..=5 {
            let d = delay.to_string();
            let s = run(name, &[("teleoperation.delay_steps", d.as_str())]);
            eprintln!(
                "{name}, {delay} steps: worst net output {:+.3e} J of {:.3e} J",
                s.worst_net_output, s.exchanged
            );
            assert!(s.exchanged > 1e-3, "{name}, {delay} steps: {}", s.exchanged);
            assert!(
                s.worst_net_output <= 1e-9 * s.exchanged,
                "{name}, {delay} steps: {:+.3e} J",
                s.worst_net_output
            );
        }
    }
}

fn load_err(replace: (&str, &str)) -> ambf_scenario::ScenarioError {
    let text = std::fs::read_to_string(shipped("free_motion")).unwrap();
    assert!(text.contains(replace.0), "{}", replace.0);
    let text = text.replacen(replace.0, replace.1, 1);
    match TeleopScenario::from_str_with(&text, &shipped("free_motion"), &[]) {
        Ok(_) => panic!("loaded with {replace:?}"),
        Err(e) => e,
    }
}

#[test]
fn a_malformed_teleoperation_file_names_the_line_and_the_key() {
    let e = load_err(("  slave: psm", "  slave: ecm"));
    assert!(
        e.line > 0
            && e.to_string()
                .contains("'ecm', which is not one of `robots` (mtm, psm)"),
        "{e}"
    );
    let e = load_err((
        "    loops: closed\n    initial:\n      q: {baselink",
        "    loops: closed\n    initail:\n      q: {baselink",
    ));
    assert!(e.line > 0 && e.to_string().contains("initail"), "{e}");
    let e = load_err(("  delay_steps: 5", "  delay_steps: 100000"));
    assert!(e.to_string().contains("more than 10000 steps"), "{e}");
    let e = load_err((
        "  passivity: {cap: 0.05, share: 0.1}",
        "  passivity: {cap: 0.05, share: 2}",
    ));
    assert!(e.to_string().contains("`share` must be at most 1"), "{e}");
    let e = load_err((
        "    damping: [200, 200, 200, 0.003, 0.003, 0.003]",
        "    damping: [200, 200]",
    ));
    assert!(
        e.to_string().contains("`damping` must have 6 numbers"),
        "{e}"
    );
    let e = load_err((
        "  architecture: position_position",
        "  architecture: position-position",
    ));
    assert!(
        e.to_string()
            .contains("valid values: position_position, force_reflecting"),
        "{e}"
    );
    // A teleoperation file is not a single-robot scenario.
    let e = ambf_scenario::Scenario::load(&shipped("free_motion"))
        .err()
        .expect("refused");
    assert!(e.to_string().contains("teleoperation scenario"), "{e}");
}

/// The PSM tool's displacement in the world over the run (its own log, world frame).
fn slave_world_travel(r: &ambf_scenario::TeleopResult) -> ambf_spatial::Vec3 {
    let log = &r.slave_log;
    let c = log.cols.clone();
    let last = log.rows() - 1;
    ambf_spatial::Vec3::from_fn(|a, _| log.get(last, c.x(a)) - log.get(0, c.x(a)))
}

/// The camera frame: the hand moves the MTM 5 cm along the camera's y; the PSM moves 0.4 × that
/// along the camera's y, which is the world's y by default, the world's −x for a camera turned
/// 90° about z, and the ECM's tool y axis for a camera on the ECM (its pose from the model's
/// forward kinematics, computed here).
#[test]
fn the_slave_moves_along_the_camera_axes() {
    let run_with = |overrides: &[(&str, &str)]| {
        let o: Vec<(String, String)> = overrides
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        let s = TeleopScenario::load_with(&shipped("free_motion"), &o)
            .unwrap_or_else(|e| panic!("{e}"));
        let r = run_teleoperation(&s, &RunOptions::default()).unwrap_or_else(|e| panic!("{e}"));
        (s.camera, slave_world_travel(&r))
    };
    let along = |travel: ambf_spatial::Vec3, axis: ambf_spatial::Vec3| {
        let cos = travel.dot(&axis) / travel.norm();
        eprintln!(
            "travel {travel:?} along {axis:?}: cos {cos:.5}, |travel| {:.5}",
            travel.norm()
        );
        assert!(cos > 0.99, "{cos}");
        assert!((travel.norm() - 0.02).abs() < 0.002, "{}", travel.norm());
    };
    let (_, plain) = run_with(&[]);
    along(plain, ambf_spatial::Vec3::y());
    let (_, turned) = run_with(&[("teleoperation.camera", "{rpy: [0, 0, 1.5707963267948966]}")]);
    along(turned, -ambf_spatial::Vec3::x());
    let ecm_q = "{baselink-yawlink: 0.3, yawlink-pitchbacklink: 0.4}";
    let ecm = format!(
        "{{ecm: {{model: ../../models/blender-ecm.yaml, loops: closed, initial: {{q: {ecm_q}}}}}}}"
    );
    let (camera, on_ecm) = run_with(&[("teleoperation.camera", ecm.as_str())]);
    // The ECM's tool frame, independently: the model at that pose, its loops closed.
    let model = ambf_test_support::models::shipped("ecm");
    let mut q = model.neutral();
    q[model.joint_index("baselink-yawlink").unwrap()] = 0.3;
    q[model.joint_index("yawlink-pitchbacklink").unwrap()] = 0.4;
    let mut data = ambf_algorithms::Data::new(&model);
    let mut ld = ambf_algorithms::LoopData::new(&model);
    ambf_algorithms::solve_closure(&model, &mut data, &mut ld, &mut q, 1e-12, 50).unwrap();
    ambf_algorithms::forward_kinematics(&model, &mut data, &q).unwrap();
    let b = &model.bodies[model.default_tool_body()];
    let r_wc = (data.o_m_i[b.link] * b.body_placement).rot;
    assert!((camera - r_wc).amax() < 1e-9, "{camera} vs {r_wc}");
    along(on_ecm, r_wc * ambf_spatial::Vec3::y());
}

/// `--compare` on a teleoperation file: each variant runs into its folder, in the order given,
/// with the file's own values replaced, and the overlay is drawn.
#[test]
fn a_comparison_runs_each_variant_and_overlays_them() {
    let out =
        std::env::temp_dir().join(format!("ambf-force-teleop-compare-{}", std::process::id()));
    let variants = [
        ambf_scenario::parse_variant("teleoperation.passivity=off").unwrap(),
        ambf_scenario::parse_variant("teleoperation.passivity.share=0.1").unwrap(),
    ];
    let opts = RunOptions {
        duration: Some(2.5),
        ..RunOptions::default()
    };
    let (outcomes, overlay) = ambf_scenario::execute_teleoperation_variants(
        &shipped("stiff_wall"),
        &[],
        &variants,
        &out,
        &opts,
    )
    .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(outcomes.len(), 2);
    let (plain, tanks) = (&outcomes[0].result.summary, &outcomes[1].result.summary);
    assert!(plain.setup.contains("passivity off"), "{}", plain.setup);
    assert!(tanks.setup.contains("tanks"), "{}", tanks.setup);
    assert!(plain.worst_net_output > 1.0, "{}", plain.worst_net_output);
    assert!(tanks.worst_net_output < 1e-2, "{}", tanks.worst_net_output);
    for o in &outcomes {
        assert!(o.dir.join("teleop.csv").is_file());
    }
    assert!(
        overlay.iter().any(|f| f.ends_with("compare.png")) && overlay.iter().all(|f| f.is_file())
    );
    std::fs::remove_dir_all(&out).unwrap();
}

/// The hand's own mass (0.3 kg at the handle, in the master's plant only; the operator carries
/// its weight): the handle still renders the block's force × the force scale in steady
/// contact (a hand whose weight hung on the handle would add m g = 2.9 N), and the mass
/// changes the motion (the hand–handle pair is heavier to move).
#[test]
fn the_hands_mass_moves_with_the_handle_and_its_weight_is_carried() {
    let light = run("block_contact", &[]);
    let heavy = run("block_contact", &[("hand.mass", "0.3")]);
    let ratio = heavy.force_ratio.expect("in contact");
    assert!((ratio - 1.0).abs() < 0.02, "{ratio}");
    assert!(
        (heavy.felt_force - light.felt_force).abs() < 0.01 * light.felt_force,
        "{} vs {}",
        heavy.felt_force,
        light.felt_force
    );
    let change = (heavy.exchanged - light.exchanged).abs() / light.exchanged;
    eprintln!(
        "hand mass 0.3 kg: {:.4e} J through the ports (massless {:.4e} J)",
        heavy.exchanged, light.exchanged
    );
    assert!(change > 1e-3, "{change}");
}
