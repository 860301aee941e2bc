//! `ambf-force serve MODEL`: the built-in simulator under AMBF 2.0's ROS 1 topics, so that
//! AMBF clients (AMBF's Python client, `run --plant ambf`) drive it as they drive AMBF.
use crate::args::ModelArgs;
use ambf_force_ros::{serve, ServeOptions};
use ambf_simulation::{LoopMode, SimOptions};
use std::time::Duration;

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
