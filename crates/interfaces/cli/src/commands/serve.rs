//! `ambf-force serve MODEL`: the built-in simulator under AMBF 2.0's ROS 1 topics, so that
//! AMBF clients (AMBF's Python client, `run --plant ambf`) drive it as they drive AMBF; with
//! `--crtk NS`, an arm under CRTK's topics (the dVRK's), simulated or, with `--plant ambf`,
//! in AMBF.
use crate::args::ModelArgs;
use ambf_control::{Loops, ServoArm, ServoGains, ToolFrame};
use ambf_force_ros::{serve, serve_crtk, AmbfOptions, AmbfPlant, CrtkServeOptions, ServeOptions};
use ambf_model::Model;
use ambf_simulation::{LoopMode, Paced, Plant, SimOptions, Simulator};
use std::sync::Arc;
use std::time::Duration;

/// What a CRTK arm drives.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum CrtkPlantArg {
    /// The built-in simulator, paced to wall-clock time.
    Builtin,
    /// The robot in a running AMBF 2.0 (free-running, commanded every 1 ms).
    Ambf,
}

#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    pub model: ModelArgs,
    /// The robot's namespace (default: the model file's, e.g. /ambf/env/mtm/).
    #[arg(long)]
    pub ns: Option<String>,
    /// Initial (and reset) joint positions: JSON by AMBF joint name, or a list in model
    /// order (default: q = 0 clamped into the limits).
    #[arg(long, allow_hyphen_values = true)]
    pub q0: Option<String>,
    /// The loop closures of a closed arm: `exact` (coordinate partitioning), `soft` (AMBF's
    /// Baumgarte-stabilised point constraints) or `cut` (the spanning tree).
    #[arg(long, default_value = "exact")]
    pub loops: String,
    /// No AMBF body damping (default: on, as AMBF).
    #[arg(long)]
    pub no_body_damping: bool,
    /// Stop after this many seconds of wall-clock time (default: until Ctrl-C).
    #[arg(long)]
    pub duration: Option<f64>,
    /// The ROS master (default: $ROS_MASTER_URI, else http://localhost:11311).
    #[arg(long)]
    pub master: Option<String>,
    /// Serve the arm under CRTK's topics in this namespace (e.g. /MTMR: measured_js,
    /// servo_jf, servo_cp, body/servo_cf, state_command, …) instead of AMBF's.
    #[arg(long, value_name = "NS")]
    pub crtk: Option<String>,
    /// CRTK: what the arm is (the built-in simulator, or the robot in AMBF).
    #[arg(long, value_enum, default_value_t = CrtkPlantArg::Builtin)]
    pub plant: CrtkPlantArg,
    /// CRTK: the body the Cartesian commands and measured_cp refer to (default: the last
    /// link's).
    #[arg(long)]
    pub tool: Option<String>,
    /// CRTK: the bandwidth (Hz) of servo_jp and servo_cp, critically damped at the home
    /// configuration.
    #[arg(long, default_value_t = 5.0)]
    pub servo_bandwidth: f64,
}

pub fn run(a: &Args, out: &mut String) -> Result<(), String> {
    let model = a.model.load()?;
    let loops: LoopMode = a
        .loops
        .parse()
        .map_err(|e| format!("--loops {}: {e}", a.loops))?;
    let duration = match a.duration {
        Some(d) if d.is_finite() && d > 0.0 => Some(Duration::from_secs_f64(d)),
        Some(d) => {
            return Err(format!(
                "--duration must be a positive number of seconds, got {d}"
            ))
        }
        None => None,
    };
    let q0 = match &a.q0 {
        Some(text) => Some(crate::values::joint_values(&model, Some(text), "--q0")?),
        None => None,
    };
    if let Some(ns) = &a.crtk {
        return crtk(a, model, ns, loops, q0, duration, out);
    }
    if a.plant != CrtkPlantArg::Builtin || a.tool.is_some() {
        return Err("--plant and --tool are options of --crtk".to_string());
    }
    let opts = ServeOptions {
        namespace: a.ns.clone(),
        sim: SimOptions {
            body_damping: !a.no_body_damping,
            loops,
            ..SimOptions::default()
        },
        q0,
        duration,
        ..ServeOptions::default()
    };
    let (ros, master) = super::ros_node(a.master.as_deref(), "ambf_force_serve")?;
    let source = model.source.display().to_string();
    let joints = model.ambf_active_joints.join(", ");
    let report = serve(&ros, model, &opts, |topic| {
        errln!("serving {source} on {topic} ({joints}) at {master}; Ctrl-C stops");
    })
    .map_err(|e| e.to_string())?;
    outln!(out, "served {source}: {report}");
    Ok(())
}

/// `--crtk NS`: the arm (simulated, or in AMBF) under CRTK's topics.
fn crtk(
    a: &Args,
    model: Model,
    ns: &str,
    loops: LoopMode,
    q0: Option<Vec<f64>>,
    duration: Option<Duration>,
    out: &mut String,
) -> Result<(), String> {
    let body = match &a.tool {
        Some(name) => model
            .body_index(name)
            .ok_or_else(|| format!("--tool {name}: no body of that name in the model"))?,
        None => model.default_tool_body(),
    };
    let b = &model.bodies[body];
    if b.link == 0 {
        return Err(format!("--tool {}: the body is fixed to the world", b.name));
    }
    let tool = ToolFrame {
        link: b.link,
        placement: b.body_placement,
    };
    let tool_name = b.name.clone();
    let source = model.source.display().to_string();
    let (ros, master) = super::ros_node(a.master.as_deref(), "ambf_force_crtk")?;
    let mut plant: Box<dyn Plant> = match a.plant {
        CrtkPlantArg::Builtin => {
            let sim_opts = SimOptions {
                body_damping: !a.no_body_damping,
                loops,
                // The arm's own servo loop acts on the state it measured.
                latency_steps: 0,
                ..SimOptions::default()
            };
            let mut sim = Simulator::new(model.clone(), sim_opts);
            let q0 = q0.unwrap_or_else(|| model.neutral());
            sim.reset(&q0, &vec![0.0; model.nv])
                .map_err(|e| format!("--q0: {e}"))?;
            Box::new(Paced::new(sim))
        }
        CrtkPlantArg::Ambf => {
            if q0.is_some() {
                return Err("--q0 is the built-in simulator's: AMBF starts at the ADF pose".into());
            }
            let (ambf, _) = super::ros_node(a.master.as_deref(), "ambf_force_crtk_ambf")?;
            let opts = AmbfOptions {
                namespace: a.ns.clone(),
                ..AmbfOptions::default()
            };
            Box::new(AmbfPlant::connect(ambf, model.clone(), opts).map_err(|e| e.to_string())?)
        }
    };
    // Home: where the arm is now (the simulator's closed initial state, AMBF's pose).
    let home = plant.measure().map_err(|e| e.to_string())?.q.to_vec();
    let closed = !model.loops.is_empty() && loops == LoopMode::Exact;
    let model = Arc::new(model);
    let treatment = if closed { Loops::Closed } else { Loops::Cut };
    let gains = ServoGains::for_loops(&model, treatment, &tool, &home, a.servo_bandwidth)
        .map_err(|e| e.to_string())?;
    let arm =
        ServoArm::new(model.clone(), treatment, tool, gains, home).map_err(|e| e.to_string())?;
    let opts = CrtkServeOptions {
        namespace: ns.to_string(),
        duration,
        ..CrtkServeOptions::default()
    };
    let describe = plant.describe();
    let report = serve_crtk(&ros, &mut *plant, arm, &opts, |ns| {
        errln!(
            "serving {source} ({describe}) as a CRTK arm at {ns} (tool: {tool_name}) at \
             {master}; DISABLED until enabled and homed; Ctrl-C stops"
        );
    })
    .map_err(|e| e.to_string())?;
    outln!(out, "served {source} over CRTK: {report}");
    Ok(())
}
