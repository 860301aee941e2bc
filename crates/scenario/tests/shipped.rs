//! Every shipped scenario loads and runs a short prefix; the CLI-level pieces (execute,
//! sweep, CSV, plots) write what they promise.
use ambf_scenario::{execute, execute_sweep, parse_sweep, RunOptions, Scenario};
use std::path::{Path, PathBuf};

fn scenarios_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios")
}

fn shipped() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(scenarios_dir())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "yaml"))
        .collect();
    v.sort();
    v
}

fn short() -> Vec<(String, String)> {
    vec![("duration".into(), "0.2".into())]
}

#[test]
fn there_are_shipped_scenarios() {
    let names: Vec<String> = shipped()
        .iter()
        .map(|p| p.file_stem().unwrap().to_string_lossy().into_owned())
        .collect();
    for expected in [
        "kuka_gravity_hold",
        "lbr_med_gravity_hold",
        "mtm_gravity_hold",
        "kuka_computed_torque_quintic",
        "kuka_impedance_line",
        "kuka_impedance_line_disturbance",
        "kuka_impedance_constant_force",
        "mtm_impedance_line",
        "mtm_line_compliant_z",
        "kuka_press_plane_impedance",
        "kuka_press_plane_pd",
        "mtm_full_gravity_hold",
        "psm_gravity_hold",
        "ecm_gravity_hold",
        "mtm_full_line_compliant_z",
        "mtm_serial_vs_full_gravity",
    ] {
        assert!(
            names.iter().any(|n| n == expected),
            "missing {expected}: {names:?}"
        );
    }
}

#[test]
fn every_shipped_scenario_parses_and_runs_a_prefix() {
    for path in shipped() {
        let s = Scenario::load_with(&path, &short())
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert!((s.duration - 0.2).abs() < 1e-12);
        let r = ambf_scenario::run_scenario(s, &RunOptions::default())
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert_eq!(r.log.rows(), 200, "{}", path.display());
        assert_eq!(
            r.summary.safe_steps,
            0,
            "{}: safe output used",
            path.display()
        );
        for row in 0..r.log.rows() {
            assert!(
                r.log.row(row).iter().all(|x| x.is_finite()),
                "{}",
                path.display()
            );
        }
    }
}

#[test]
fn execute_writes_csv_summary_and_plots() {
    let dir = std::env::temp_dir().join(format!("ambf-scenario-exec-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let o = execute(
        &scenarios_dir().join("kuka_impedance_constant_force.yaml"),
        &[("duration".into(), "0.1".into())],
        &dir,
        &RunOptions::default(),
    )
    .unwrap();
    let csv = std::fs::read_to_string(dir.join("log.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    for col in [
        "t",
        "q[base-link1]",
        "qd[link6-link7]",
        "tau[link3-link4]",
        "x_des",
        "x",
        "vz",
        "pos_err",
        "orient_err",
        "fext_x",
        "fcontact_z",
        "sensor_fx",
        "ftask_x",
        "safe",
        "saturated",
    ] {
        assert!(header.contains(&col), "no column {col} in {header:?}");
    }
    assert_eq!(lines.count(), 100);
    assert!(dir.join("summary.txt").exists());
    for p in ["position", "velocity", "efforts", "force"] {
        for ext in ["png", "svg"] {
            let f = dir.join(format!("{p}.{ext}"));
            assert!(f.metadata().unwrap().len() > 1000, "{}", f.display());
            assert!(o.files.contains(&f));
        }
    }
    let png = std::fs::read(dir.join("position.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    let svg = std::fs::read_to_string(dir.join("position.svg")).unwrap();
    assert!(svg.contains("<svg") && svg.contains("desired"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn sweep_writes_one_folder_per_value_and_overlays() {
    let dir = std::env::temp_dir().join(format!("ambf-scenario-sweep-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let sweep = parse_sweep("controller.stiffness_scale=0.3,0.7").unwrap();
    let (runs, files) = execute_sweep(
        &scenarios_dir().join("kuka_impedance_line.yaml"),
        &[("duration".into(), "0.4".into())],
        &sweep,
        &dir,
        &RunOptions::default(),
    )
    .unwrap();
    assert_eq!(runs.len(), 2);
    assert!(dir.join("controller.stiffness_scale=0.3/log.csv").exists());
    assert!(dir.join("controller.stiffness_scale=0.7/log.csv").exists());
    for f in [
        "sweep_position",
        "sweep_velocity",
        "sweep_force",
        "sweep_errors_efforts",
    ] {
        assert!(dir.join(format!("{f}.png")).exists(), "{f}");
        assert!(files.contains(&dir.join(format!("{f}.svg"))));
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn sweep_values_split_outside_brackets() {
    let s = parse_sweep("initial.tool_pose.position=[0, 0.5, -0.8],[0,0.6,-0.8]").unwrap();
    assert_eq!(s.values, vec!["[0, 0.5, -0.8]", "[0,0.6,-0.8]"]);
    assert!(parse_sweep("controller.stiffness_scale").is_err());
    assert!(parse_sweep("=1,2").is_err());
    assert!(parse_sweep("a..b=1").is_err());
    assert!(parse_sweep("a=1,,2").is_err());
}

#[test]
fn a_bad_variant_stops_the_sweep_before_anything_runs() {
    let dir = std::env::temp_dir().join(format!("ambf-scenario-bad-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let sweep = parse_sweep("controller.stiffness_scale=0.3,-1").unwrap();
    let e = execute_sweep(
        &scenarios_dir().join("kuka_impedance_line.yaml"),
        &short(),
        &sweep,
        &dir,
        &RunOptions::default(),
    )
    .err()
    .expect("a negative stiffness is an error");
    assert!(e.to_string().contains("must not be negative"), "{e}");
    assert!(
        !dir.exists(),
        "nothing is written before every variant is checked"
    );
}

/// A sweep runs its values in parallel and returns them in the order given, each one the run
/// the value gives alone (the same log to the bit); an error names the value that failed.
#[test]
fn a_parallel_sweep_equals_its_runs_one_by_one() {
    let dir = std::env::temp_dir().join(format!("ambf-scenario-psweep-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let path = scenarios_dir().join("kuka_impedance_line.yaml");
    let base = vec![("duration".to_string(), "0.3".to_string())];
    let values = ["0.7", "0.3", "0.5"];
    let sweep = parse_sweep(&format!("controller.stiffness_scale={}", values.join(","))).unwrap();
    let (runs, _) = execute_sweep(&path, &base, &sweep, &dir, &RunOptions::default()).unwrap();
    assert_eq!(runs.len(), values.len());
    for (run, v) in runs.iter().zip(values) {
        assert_eq!(
            run.label,
            format!("duration=0.3 controller.stiffness_scale={v}")
        );
        let mut o = base.clone();
        o.push(("controller.stiffness_scale".into(), v.into()));
        let alone = execute(
            &path,
            &o,
            &dir.join(format!("alone-{v}")),
            &RunOptions::default(),
        )
        .unwrap();
        let (a, b) = (&run.result.log, &alone.result.log);
        assert_eq!(a.rows(), b.rows());
        for r in 0..a.rows() {
            assert_eq!(a.row(r), b.row(r), "value {v}, row {r}");
        }
    }
    // Stiffer is different: the runs are not all the same run.
    assert_ne!(runs[0].result.log.row(299), runs[1].result.log.row(299));
    let bad = parse_sweep("controller.stiffness_scale=0.5,-1").unwrap();
    let e = execute_sweep(&path, &base, &bad, &dir, &RunOptions::default())
        .err()
        .expect("a negative stiffness scale");
    assert!(
        e.to_string()
            .contains("sweep value controller.stiffness_scale=-1"),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// A comparison (`run --compare`): each variant sets several keys, runs into its own folder
/// named by its label, and is the run those keys give when loaded directly.
#[test]
fn compare_runs_each_variant_with_all_its_keys() {
    use ambf_scenario::{execute_variants, parse_variant, run_scenario};
    let dir = std::env::temp_dir().join(format!("ambf-scenario-compare-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let path = scenarios_dir().join("kuka_impedance_push_latency.yaml");
    let variants = vec![
        parse_variant("latency_compensation=off latency_steps=1").unwrap(),
        parse_variant("latency_compensation=predictor  latency_steps=2").unwrap(),
    ];
    assert_eq!(
        variants[1].label,
        "latency_compensation=predictor latency_steps=2"
    );
    let base = [("duration".to_string(), "0.7".to_string())];
    let (runs, _) =
        execute_variants(&path, &base, &variants, &dir, &RunOptions::default()).unwrap();
    assert!(dir
        .join("latency_compensation=off_latency_steps=1/log.csv")
        .exists());
    for (run, v) in runs.iter().zip(&variants) {
        let mut o = base.to_vec();
        o.extend(v.overrides.iter().cloned());
        let direct = run_scenario(
            Scenario::load_with(&path, &o).unwrap(),
            &RunOptions::default(),
        )
        .unwrap();
        assert_eq!(
            run.result.summary.latency_steps,
            direct.summary.latency_steps
        );
        assert_eq!(
            run.result.summary.cartesian_rms,
            direct.summary.cartesian_rms
        );
    }
    assert_eq!(runs[0].result.summary.latency_steps, 1);
    assert!(runs[0].result.summary.latency_compensation.is_none());
    assert_eq!(runs[1].result.summary.latency_steps, 2);
    for bad in ["", "latency_steps", "=1", "a..b=1", "k="] {
        assert!(parse_variant(bad).is_err(), "{bad:?}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
