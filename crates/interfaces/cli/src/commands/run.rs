//! `ambf-force run SCENARIO`: closed-loop simulation of a scenario file; log.csv, summary and
//! plots into a folder; optional parameter sweep; `--plant ambf` runs the scenario's
//! controller on a robot in AMBF over ROS 1 instead of the built-in simulator.
use ambf_control::VelocityFilter;
use ambf_force_ros::{check_gravity, AmbfOptions, AmbfPlant, CrtkOptions, CrtkPlant};
use ambf_model::Model;
use ambf_scenario::{
    execute, execute_variants, execute_with, parse_sweep, parse_variant, Prepared, RunOptions,
};
use ambf_simulation::{BulletPlant, Plant as _};
use ambf_spatial::Vec3;
use std::path::PathBuf;

#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlantArg {
    /// The built-in simulator.
    Builtin,
    /// A robot in a running AMBF 2.0 (or `ambf-force serve`) over ROS 1.
    Ambf,
    /// Any CRTK arm over ROS 1 (a dVRK arm, or `ambf-force serve MODEL --crtk NS`):
    /// measured_js in, servo_jf out; --ns names it.
    Crtk,
    /// AMBF's own step restated without AMBF: the robot file as AMBF's Bullet world holds it
    /// (a rigid body per body, its sequential-impulse solver at --solver-iterations), driven
    /// as AMBF is in lock-step.
    Bullet,
}

#[derive(clap::Args, Debug)]
pub struct Args {
    /// The scenario file (YAML; see scenarios/README.md).
    pub scenario: PathBuf,
    /// Output folder (default: out/SCENARIO_NAME).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Parameter sweep KEY=V1,V2,... (a dotted key of the scenario file, e.g.
    /// controller.stiffness_scale=0.3,0.5,0.7): one run per value in OUT/KEY=V, overlay plots
    /// in OUT.
    #[arg(long, conflicts_with = "compare")]
    pub sweep: Option<String>,
    /// A comparison: one run per variant, each a quoted set of KEY=VALUE pairs separated by
    /// spaces (repeat the option: --compare "latency_compensation=off" --compare
    /// "latency_compensation=predictor"), in OUT/LABEL, overlay plots in OUT.
    #[arg(long)]
    pub compare: Vec<String>,
    /// Replace a key of the scenario file for this run (and every run of a sweep or a
    /// comparison): KEY=VALUE, a dotted key, the value parsed as YAML; repeatable
    /// (--set latency_compensation=off --set controller.stiffness_scale=0.5).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Pace the loop to wall-clock time (default: as fast as possible).
    #[arg(long)]
    pub realtime: bool,
    /// Override the scenario's duration (s).
    #[arg(long)]
    pub duration: Option<f64>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// What the controller drives.
    #[arg(long, value_enum, default_value_t = PlantArg::Builtin)]
    pub plant: PlantArg,
    /// AMBF plant: the robot's namespace (default: the model file's, e.g. /ambf/env/mtm/).
    #[arg(long)]
    pub ns: Option<String>,
    /// AMBF plant: lock-step (one AMBF step per control period, clocked through AMBF's
    /// World; deterministic). Default: free-running at the control rate.
    #[arg(long)]
    pub lockstep: bool,
    /// AMBF plant: the command latency (periods) the loop's latency compensation assumes:
    /// 1 in lock-step (the default); give a measured one free-running.
    #[arg(long, value_name = "STEPS")]
    pub latency_steps: Option<usize>,
    /// AMBF plant, lock-step: reset AMBF's world (the robot to its ADF pose) first.
    #[arg(long)]
    pub reset: bool,
    /// What the law sees of the measured joint velocities (AMBF's are float32 backward
    /// differences): `raw` or `lowpass:HZ` (first order); replaces the scenario's
    /// `velocity_filter`.
    #[arg(long, value_parser = VelocityFilter::parse)]
    pub velocity_filter: Option<VelocityFilter>,
    /// AMBF plant: the gravity AMBF applies to the robot (GX,GY,GZ), when it is not the
    /// robot file's; the run is refused if the controller's model uses another.
    #[arg(long, value_parser = crate::args::parse_gravity, allow_hyphen_values = true)]
    pub plant_gravity: Option<Vec3>,
    /// AMBF plant: first bring the robot to the scenario's initial state, along a
    /// computed-torque quintic of this many seconds (not logged).
    #[arg(long)]
    pub approach: Option<f64>,
    /// Refuse to run when the scenario's latency is beyond its law's latency margin at the
    /// initial state and compensation is off (see `ambf-force check`).
    #[arg(long)]
    pub strict: bool,
    /// Bullet plant: the solver's iterations per step (AMBF's default: 10).
    #[arg(long, value_name = "N")]
    pub solver_iterations: Option<usize>,
    /// AMBF plant: the ROS master (default: $ROS_MASTER_URI, else http://localhost:11311).
    #[arg(long)]
    pub master: Option<String>,
}

pub fn run(a: &Args, out: &mut String) -> Result<(), String> {
    if let Some(d) = a.duration {
        if !(d.is_finite() && d > 0.0) {
            return Err(format!(
                "--duration must be a positive number of seconds, got {d}"
            ));
        }
    }
    let mut overrides: Vec<(String, String)> = a
        .duration
        .map(|d| ("duration".to_string(), d.to_string()))
        .into_iter()
        .chain(
            a.velocity_filter
                .map(|f| ("velocity_filter".to_string(), f.keyword())),
        )
        .collect();
    for kv in &a.set {
        overrides.extend(parse_variant(kv)?.overrides);
    }
    let opts = RunOptions {
        realtime: a.realtime,
        progress: !a.quiet,
        strict: a.strict,
        ..RunOptions::default()
    };
    let stem = a
        .scenario
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "run".into());
    let out_dir = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out").join(stem));
    if ambf_scenario::is_teleoperation(&a.scenario).map_err(|e| e.to_string())? {
        return run_teleoperation(a, &overrides, &out_dir, &opts, out);
    }
    if a.plant == PlantArg::Crtk {
        check_crtk_options(a)?;
    }
    check_plant_options(a)?;
    match variants(a)? {
        Some(_) if a.plant != PlantArg::Builtin => Err(ONE_ROBOT_ONE_RUN.to_string()),
        None => {
            let o = match a.plant {
                PlantArg::Builtin => execute(&a.scenario, &overrides, &out_dir, &opts),
                PlantArg::Ambf => execute_with(&a.scenario, &overrides, &out_dir, |s| {
                    let plant = ambf_plant(a, &s)
                        .map_err(|e| ambf_scenario::ScenarioError::file(&s.path, e))?;
                    run_on(a, s, plant, &opts)
                }),
                PlantArg::Crtk => execute_with(&a.scenario, &overrides, &out_dir, |s| {
                    let plant = crtk_plant(a, &s)
                        .map_err(|e| ambf_scenario::ScenarioError::file(&s.path, e))?;
                    run_on(a, s, plant, &opts)
                }),
                PlantArg::Bullet => execute_with(&a.scenario, &overrides, &out_dir, |s| {
                    let plant = bullet_plant(a, &s.model)
                        .map_err(|e| ambf_scenario::ScenarioError::file(&s.path, e))?;
                    run_on(a, s, plant, &opts)
                }),
            }
            .map_err(|e| e.to_string())?;
            out!(out, "{}", o.result.summary);
            outln!(
                out,
                "  wall-clock                 {:.3} s ({:.2} µs/step)",
                o.result.elapsed.as_secs_f64(),
                o.result.elapsed.as_secs_f64() * 1e6 / o.result.summary.steps.max(1) as f64
            );
            outln!(out, "wrote {}", files(&o.files));
            replaced(out, &o);
            Ok(())
        }
        Some(variants) => {
            let (outcomes, overlay) =
                execute_variants(&a.scenario, &overrides, &variants, &out_dir, &opts)
                    .map_err(|e| e.to_string())?;
            for o in &outcomes {
                outln!(out, "[{}]", o.label);
                out!(out, "{}", o.result.summary);
                outln!(out, "  wrote {}", o.dir.display());
                replaced(out, o);
            }
            outln!(out, "overlays: {}", files(&overlay));
            Ok(())
        }
    }
}

/// Why a sweep needs the built-in simulator.
const ONE_ROBOT_ONE_RUN: &str = "--sweep and --compare run in the built-in simulator only (one \
     robot cannot run several variants at once)";

/// The variants of `--sweep` or `--compare`, if any.
fn variants(a: &Args) -> Result<Option<Vec<ambf_scenario::Variant>>, String> {
    Ok(match &a.sweep {
        Some(s) => Some(parse_sweep(s)?.variants()),
        None if !a.compare.is_empty() => Some(
            a.compare
                .iter()
                .map(|v| parse_variant(v))
                .collect::<Result<Vec<_>, _>>()?,
        ),
        None => None,
    })
}

/// A teleoperation scenario (two robots): the master in the built-in simulator, the slave in
/// it too, or on `--plant ambf|crtk` (the options of those plants then apply to the slave).
fn run_teleoperation(
    a: &Args,
    overrides: &[(String, String)],
    out_dir: &std::path::Path,
    opts: &RunOptions,
    out: &mut String,
) -> Result<(), String> {
    let unsupported = [
        (a.realtime, "--realtime"),
        (a.strict, "--strict"),
        (a.velocity_filter.is_some(), "--velocity-filter"),
    ];
    if let Some((_, flag)) = unsupported.iter().find(|(given, _)| *given) {
        return Err(format!(
            "{}: a teleoperation scenario runs with --out, --set, --duration, --quiet, --sweep, \
             --compare and, for its slave, --plant and that plant's options; {flag} is not \
             supported for it (set a robot's velocity filter with --set \
             robots.NAME.velocity_filter=...)",
            a.scenario.display()
        ));
    }
    check_plant_options(a)?;
    if let Some(variants) = variants(a)? {
        if a.plant != PlantArg::Builtin {
            return Err(ONE_ROBOT_ONE_RUN.to_string());
        }
        let (outcomes, overlay) = ambf_scenario::execute_teleoperation_variants(
            &a.scenario,
            overrides,
            &variants,
            out_dir,
            opts,
        )
        .map_err(|e| e.to_string())?;
        for (o, v) in outcomes.iter().zip(&variants) {
            outln!(out, "[{}]", v.label);
            out!(out, "{}", o.result.summary);
            outln!(out, "  wrote {}", o.dir.display());
        }
        outln!(out, "overlays: {}", files(&overlay));
        return Ok(());
    }
    let fail = |t: &ambf_scenario::TeleopScenario, e: String| {
        ambf_scenario::ScenarioError::file(&t.slave.path, e)
    };
    let o = match a.plant {
        PlantArg::Builtin => {
            ambf_scenario::execute_teleoperation(&a.scenario, overrides, out_dir, opts)
        }
        PlantArg::Ambf => {
            ambf_scenario::execute_teleoperation_with(&a.scenario, overrides, out_dir, |t| {
                let plant = ambf_plant(a, &t.slave).map_err(|e| fail(t, e))?;
                teleoperation_on(a, t, plant, opts)
            })
        }
        PlantArg::Crtk => {
            check_crtk_options(a)?;
            ambf_scenario::execute_teleoperation_with(&a.scenario, overrides, out_dir, |t| {
                let plant = crtk_plant(a, &t.slave).map_err(|e| fail(t, e))?;
                teleoperation_on(a, t, plant, opts)
            })
        }
        PlantArg::Bullet => {
            ambf_scenario::execute_teleoperation_with(&a.scenario, overrides, out_dir, |t| {
                let plant = bullet_plant(a, &t.slave.model).map_err(|e| fail(t, e))?;
                teleoperation_on(a, t, plant, opts)
            })
        }
    }
    .map_err(|e| e.to_string())?;
    out!(out, "{}", o.result.summary);
    outln!(
        out,
        "  wall-clock                 {:.3} s ({:.2} µs/step for the pair)",
        o.result.elapsed.as_secs_f64(),
        o.result.elapsed.as_secs_f64() * 1e6 / o.result.summary.steps.max(1) as f64
    );
    outln!(out, "wrote {}", files(&o.files));
    if !o.replaced.is_empty() {
        outln!(out, "replaced {}", files(&o.replaced));
    }
    Ok(())
}

/// The teleoperation with the slave on a real plant: the slave's approach to its initial
/// state when asked, then the run.
fn teleoperation_on<P: ambf_simulation::Plant>(
    a: &Args,
    t: &ambf_scenario::TeleopScenario,
    mut plant: P,
    opts: &RunOptions,
) -> Result<ambf_scenario::TeleopResult, ambf_scenario::ScenarioError> {
    if let Some(seconds) = a.approach {
        let s = &t.slave;
        let mut reader =
            ambf_scenario::StateReader::new(&s.model, &s.q0, &s.qd0, s.velocity_filter);
        let done = ambf_scenario::approach(s, &mut plant, &mut reader, seconds)?;
        errln!(
            "the slave approached its initial state in {} periods: max |q - q0| from {:.3e} to \
             {:.3e}",
            done.steps,
            done.start_error,
            done.end_error
        );
    }
    ambf_scenario::run_teleoperation_on(t, plant, opts)
}

/// Each plant's options are refused with the others.
fn check_plant_options(a: &Args) -> Result<(), String> {
    if a.solver_iterations.is_some() && a.plant != PlantArg::Bullet {
        return Err("--solver-iterations is an option of --plant bullet".to_string());
    }
    match a.plant {
        PlantArg::Builtin => check_builtin_options(a),
        PlantArg::Bullet => match ros_options(a).iter().find(|(given, _)| *given) {
            Some((_, flag)) => Err(format!(
                "{flag} is an option of --plant ambf and crtk (--plant bullet takes --approach \
                 and --solver-iterations)"
            )),
            None => Ok(()),
        },
        PlantArg::Ambf | PlantArg::Crtk => Ok(()),
    }
}

/// The restated AMBF world of the scenario's model.
fn bullet_plant(a: &Args, model: &Model) -> Result<BulletPlant, String> {
    let iterations = a
        .solver_iterations
        .unwrap_or(ambf_algorithms::bullet::BULLET_DEFAULT_ITERATIONS);
    let plant = BulletPlant::new(model.clone(), iterations).map_err(|e| e.to_string())?;
    errln!("{}", plant.describe());
    Ok(plant)
}

/// The options of the plants over ROS, and whether each was given.
fn ros_options(a: &Args) -> [(bool, &'static str); 6] {
    [
        (a.ns.is_some(), "--ns"),
        (a.lockstep, "--lockstep"),
        (a.reset, "--reset"),
        (a.latency_steps.is_some(), "--latency-steps"),
        (a.plant_gravity.is_some(), "--plant-gravity"),
        (a.master.is_some(), "--master"),
    ]
}

/// The options of the real plants are refused without one.
fn check_builtin_options(a: &Args) -> Result<(), String> {
    let ros = ros_options(a);
    let approach = [(a.approach.is_some(), "--approach")];
    match ros.iter().chain(&approach).find(|(given, _)| *given) {
        Some((_, flag)) => Err(format!("{flag} is an option of --plant ambf and crtk")),
        None => Ok(()),
    }
}

/// A CRTK arm has no lock-step or reset, and needs its namespace.
fn check_crtk_options(a: &Args) -> Result<(), String> {
    let ambf_only = [(a.lockstep, "--lockstep"), (a.reset, "--reset")];
    if let Some((_, flag)) = ambf_only.iter().find(|(given, _)| *given) {
        return Err(format!("{flag} is an option of --plant ambf"));
    }
    if a.ns.is_none() {
        return Err("--plant crtk needs --ns, the arm's namespace (e.g. /MTMR)".to_string());
    }
    Ok(())
}

/// The scenario on a real plant: the approach to its initial state when asked, then the run.
fn run_on<P: ambf_simulation::Plant>(
    a: &Args,
    s: ambf_scenario::Scenario,
    plant: P,
    opts: &RunOptions,
) -> Result<ambf_scenario::RunResult, ambf_scenario::ScenarioError> {
    let mut prepared = Prepared::with_plant(s, plant, opts)?;
    if let Some(seconds) = a.approach {
        let done = prepared.approach(seconds)?;
        errln!(
            "approached the initial state in {} periods: max |q - q0| from {:.3e} to {:.3e}",
            done.steps,
            done.start_error,
            done.end_error
        );
    }
    prepared.run(opts)
}

/// Connects to the scenario's arm over CRTK (enabled, homed, its gravity compensation off).
fn crtk_plant(a: &Args, s: &ambf_scenario::Scenario) -> Result<CrtkPlant, String> {
    if let Some(p) = a.plant_gravity {
        check_gravity(s.model.gravity, s.model.gravity, Some(p))?;
    }
    let (ros, _) = super::ros_node(a.master.as_deref(), "ambf_force_run")?;
    let opts = CrtkOptions {
        namespace: a.ns.clone().unwrap_or_default(),
        period: s.sim.dt,
        latency_steps: a.latency_steps.unwrap_or(1),
        ..CrtkOptions::default()
    };
    let plant = CrtkPlant::connect(ros, (*s.model).clone(), opts).map_err(|e| e.to_string())?;
    errln!(
        "connected: {} ({} joints: {}), enabled and homed",
        plant.describe(),
        plant.joints().len(),
        plant.joints().join(", ")
    );
    Ok(plant)
}

/// Connects to the scenario's robot in AMBF, after the gravity check.
fn ambf_plant(a: &Args, s: &ambf_scenario::Scenario) -> Result<AmbfPlant, String> {
    // The gravity AMBF applies: the robot file's (as loaded, without the scenario's override).
    let file = Model::from_file(&s.model_path, &Default::default()).map_err(|e| e.to_string())?;
    if let Some(warning) = check_gravity(s.model.gravity, file.gravity, a.plant_gravity)? {
        errln!("warning: {warning}");
    }
    let (ros, _) = super::ros_node(a.master.as_deref(), "ambf_force_run")?;
    let opts = AmbfOptions {
        namespace: a.ns.clone(),
        lockstep: a.lockstep,
        reset: a.reset,
        period: s.sim.dt,
        // The loop filters (the scenario's `velocity_filter`); the plant passes AMBF's values.
        velocity_filter: VelocityFilter::Raw,
        latency_steps: a.latency_steps.unwrap_or(1),
        ..AmbfOptions::default()
    };
    let plant = AmbfPlant::connect(ros, (*s.model).clone(), opts).map_err(|e| e.to_string())?;
    errln!(
        "connected: {} ({} joints in AMBF's order: {})",
        plant.describe(),
        plant.ambf_joints().len(),
        plant.ambf_joints().join(", ")
    );
    Ok(plant)
}

fn files(f: &[PathBuf]) -> String {
    f.iter()
        .map(|p| p.display().to_string())
        .collect::<Vec<_>>()
        .join(", ")
}

/// Says what an earlier run in the same folder lost: the files overwritten, the plots removed.
fn replaced(out: &mut String, o: &ambf_scenario::Outcome) {
    if !o.replaced.is_empty() {
        outln!(out, "replaced the earlier run's {}", files(&o.replaced));
    }
    if !o.removed.is_empty() {
        outln!(out, "removed the earlier run's {}", files(&o.removed));
    }
}
