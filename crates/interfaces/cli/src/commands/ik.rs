//! `ambf-force ik MODEL --frame BODY --pose x,y,z[,r,p,y]`: inverse kinematics of a body
//! frame (with an optional offset) by damped least squares within the joint limits.
use crate::args::ModelArgs;
use crate::values::joint_values;
use ambf_algorithms::Data;
use ambf_control::{solve_ik, solve_ik_closed, IkMode, IkOptions, ToolFrame};
use ambf_spatial::{rpy_to_matrix, Se3, Vec3};

#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    pub model: ModelArgs,
    /// The body whose frame (AMBF body frame, plus --offset) reaches the pose.
    #[arg(long)]
    pub frame: String,
    /// Offset X,Y,Z (m) of the point in the body frame.
    #[arg(long, allow_hyphen_values = true)]
    pub offset: Option<String>,
    /// Target X,Y,Z (m) in the world, optionally followed by roll,pitch,yaw (rad, AMBF rpy).
    #[arg(long, allow_hyphen_values = true)]
    pub pose: String,
    /// Start configuration: JSON object by AMBF joint name (absent joints 0) or array.
    #[arg(long)]
    pub q0: Option<String>,
    /// Reach the position only (orientation free), even when an orientation is given.
    #[arg(long)]
    pub position_only: bool,
    /// Convergence tolerance (m and rad).
    #[arg(long, default_value_t = 1e-9)]
    pub tolerance: f64,
    /// Solve on the closed mechanism: the actuated joints move, the passive ones follow from
    /// the loop closures (for the MTM, PSM, ECM).
    #[arg(long)]
    pub closed: bool,
}

fn numbers(s: &str) -> Result<Vec<f64>, String> {
    s.split(',')
        .map(|p| {
            p.trim()
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| format!("'{p}' is not a finite number"))
        })
        .collect()
}

pub fn run(a: &Args, out: &mut String) -> Result<(), String> {
    let model = a.model.load()?;
    let bi = model.body_index(&a.frame).ok_or_else(|| {
        format!(
            "unknown body '{}'; the model's bodies are: {}",
            a.frame,
            model
                .bodies
                .iter()
                .map(|b| b.name.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        )
    })?;
    let body = &model.bodies[bi];
    if body.link == 0 {
        return Err(format!("body '{}' is fixed to the world", a.frame));
    }
    let offset = match &a.offset {
        None => vec![0.0; 3],
        Some(o) => {
            let v = numbers(o).map_err(|e| format!("--offset: {e}"))?;
            if v.len() != 3 {
                return Err(format!("--offset expects x,y,z, got '{o}'"));
            }
            v
        }
    };
    let tool = ToolFrame {
        link: body.link,
        placement: body.body_placement
            * Se3::from_translation(Vec3::new(offset[0], offset[1], offset[2])),
    };
    let p = numbers(&a.pose).map_err(|e| format!("--pose: {e}"))?;
    if p.len() != 3 && p.len() != 6 {
        return Err(format!(
            "--pose expects x,y,z or x,y,z,r,p,y, got {} numbers",
            p.len()
        ));
    }
    let rot = if p.len() == 6 {
        rpy_to_matrix(p[3], p[4], p[5])
    } else {
        ambf_spatial::Mat3::identity()
    };
    let target = Se3::new(rot, Vec3::new(p[0], p[1], p[2]));
    let mode = if a.position_only || p.len() == 3 {
        IkMode::Position
    } else {
        IkMode::Pose
    };
    let q0 = joint_values(&model, a.q0.as_deref(), "q0")?;
    let mut data = Data::new(&model);
    let opts = IkOptions {
        tolerance: a.tolerance,
        max_iterations: 2000,
        ..IkOptions::default()
    };
    let r = if a.closed {
        if let Some(note) = ambf_control::Loops::Closed.note(&model) {
            errln!("note: {note}");
        }
        let mut ld = ambf_algorithms::LoopData::new(&model);
        solve_ik_closed(&model, &mut data, &mut ld, tool, &target, mode, &q0, &opts)?
    } else {
        solve_ik(&model, &mut data, tool, &target, mode, &q0, &opts)?
    };
    let q: serde_json::Map<String, serde_json::Value> = model
        .joint_names()
        .zip(&r.q)
        .map(|(n, v)| (n.to_string(), serde_json::json!(v)))
        .collect();
    let report = serde_json::json!({
        "q": q,
        "converged": r.converged,
        "iterations": r.iterations,
        "residual": {"position": r.position_error, "orientation": r.orientation_error},
        "mode": if mode == IkMode::Pose { "pose" } else { "position" },
    });
    outln!(
        out,
        "{}",
        serde_json::to_string_pretty(&report).map_err(|e| e.to_string())?
    );
    if !r.converged {
        return Err(format!(
            "IK did not converge: {:.3e} m / {:.3e} rad from the target",
            r.position_error, r.orientation_error
        ));
    }
    Ok(())
}
