//! `ambf-force dynamics`: the tree dynamics (loops cut) at one state.
use crate::args::ModelArgs;
use crate::values::{ensure_finite, joint_values};
use ambf_algorithms::{aba, crba, gravity, rnea, Data};
use serde_json::json;

#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub model: ModelArgs,
    /// Joint positions: JSON object {"AMBF joint name": rad or m} (absent joints are 0), or an
    /// array in model order.
    #[arg(long)]
    pub q: Option<String>,
    /// Joint velocities (same form).
    #[arg(long)]
    pub qd: Option<String>,
    /// Joint accelerations (same form).
    #[arg(long)]
    pub qdd: Option<String>,
    /// Joint efforts for ABA (same form); default: the RNEA torques, so `qdd_aba` gives q̈ back.
    #[arg(long)]
    pub tau: Option<String>,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Closed-loop dynamics in actuated coordinates: the passive joints are solved from the
    /// actuated ones (given values of passive joints are the closure's starting guess) and
    /// `tau`, `g`, `M` are the actuated efforts, gravity torques and inertia (loop models);
    /// the JSON also holds the closed configuration `q` (every joint by name).
    #[arg(long)]
    pub closed: bool,
}

pub fn run(a: &Args, out: &mut String) -> Result<(), String> {
    if a.closed {
        return run_closed(a, out);
    }
    let model = a.model.load()?;
    let q = joint_values(&model, a.q.as_deref(), "q")?;
    let qd = joint_values(&model, a.qd.as_deref(), "qd")?;
    let qdd = joint_values(&model, a.qdd.as_deref(), "qdd")?;
    let mut data = Data::new(&model);
    let e = |e: ambf_algorithms::DynamicsError| e.to_string();
    let tau: Vec<f64> = rnea(&model, &mut data, &q, &qd, &qdd)
        .map_err(e)?
        .iter()
        .copied()
        .collect();
    let g: Vec<f64> = gravity(&model, &mut data, &q)
        .map_err(e)?
        .iter()
        .copied()
        .collect();
    let m = crba(&model, &mut data, &q).map_err(e)?.clone();
    let tau_in = match &a.tau {
        Some(t) => joint_values(&model, Some(t), "tau")?,
        None => tau.clone(),
    };
    let qdd_aba: Vec<f64> = aba(&model, &mut data, &q, &qd, &tau_in)
        .map_err(e)?
        .iter()
        .copied()
        .collect();
    let names: Vec<&str> = model.joint_names().collect();
    let inputs = [
        ("q", &q[..]),
        ("qd", &qd[..]),
        ("qdd", &qdd[..]),
        ("tau", &tau_in[..]),
    ];
    ensure_finite(&model, "tau", &tau, &names, &inputs)?;
    ensure_finite(&model, "g", &g, &names, &inputs)?;
    ensure_finite(&model, "M", m.as_slice(), &names, &inputs)?;
    ensure_finite(&model, "qdd_aba", &qdd_aba, &names, &inputs)?;
    let loops: Vec<&str> = model.loops.iter().map(|l| l.name.as_str()).collect();
    let rows: Vec<Vec<f64>> = (0..model.nv)
        .map(|r| m.row(r).iter().copied().collect())
        .collect();
    if a.json {
        let report = json!({"joints": names, "loops": loops, "tau": tau, "g": g, "M": rows, "qdd_aba": qdd_aba});
        outln!(out, "{report}");
        return Ok(());
    }
    outln!(
        out,
        "{} — tree dynamics ({} joints; loops cut: {})",
        model.source.display(),
        model.nv,
        if loops.is_empty() {
            "none".into()
        } else {
            loops.join(", ")
        }
    );
    outln!(out, "gravity {:?} m/s²", model.gravity.as_slice());
    outln!(
        out,
        "{:<36} {:>12} {:>12} {:>12} {:>12} {:>12}",
        "joint",
        "q",
        "tau(RNEA)",
        "g(q)",
        "tau(ABA in)",
        "qdd(ABA)"
    );
    for k in 0..model.nv {
        outln!(
            out,
            "{:<36} {:>12.6} {:>12.6} {:>12.6} {:>12.6} {:>12.6}",
            names[k],
            q[k],
            tau[k],
            g[k],
            tau_in[k],
            qdd_aba[k]
        );
    }
    outln!(out, "M(q):");
    for r in rows {
        outln!(
            out,
            "  {}",
            r.iter()
                .map(|x| format!("{x:>11.6}"))
                .collect::<Vec<_>>()
                .join(" ")
        );
    }
    Ok(())
}

/// `--closed`: actuated-coordinate dynamics of a loop model.
fn run_closed(a: &Args, out: &mut String) -> Result<(), String> {
    use ambf_algorithms::{
        closed_forward_dynamics, closed_inverse_dynamics, closed_mass_matrix, solve_closure,
        LoopData,
    };
    let model = a.model.load()?;
    if let Some(note) = ambf_control::Loops::Closed.note(&model) {
        errln!("note: {note}");
    }
    let mut q = joint_values(&model, a.q.as_deref(), "q")?;
    let qd_all = joint_values(&model, a.qd.as_deref(), "qd")?;
    let qdd_all = joint_values(&model, a.qdd.as_deref(), "qdd")?;
    let mut data = Data::new(&model);
    let mut ld = LoopData::new(&model);
    let report =
        solve_closure(&model, &mut data, &mut ld, &mut q, 1e-12, 50).map_err(|e| e.to_string())?;
    let e = |e: ambf_algorithms::DynamicsError| e.to_string();
    let actuated = ld.actuated.clone();
    let pick = |v: &[f64]| actuated.iter().map(|&k| v[k]).collect::<Vec<f64>>();
    let (qd_a, qdd_a) = (pick(&qd_all), pick(&qdd_all));
    let tau: Vec<f64> = closed_inverse_dynamics(&model, &mut data, &mut ld, &q, &qd_a, &qdd_a)
        .map_err(e)?
        .iter()
        .copied()
        .collect();
    let constraint_forces: Vec<f64> = ld.constraint_forces.iter().copied().collect();
    let zero = vec![0.0; ld.actuated.len()];
    let g: Vec<f64> = closed_inverse_dynamics(&model, &mut data, &mut ld, &q, &zero, &zero)
        .map_err(e)?
        .iter()
        .copied()
        .collect();
    let m = closed_mass_matrix(&model, &mut data, &mut ld, &q)
        .map_err(e)?
        .clone();
    let tau_in = match &a.tau {
        Some(t) => pick(&joint_values(&model, Some(t), "tau")?),
        None => tau.clone(),
    };
    let qdd_fd: Vec<f64> = closed_forward_dynamics(&model, &mut data, &mut ld, &q, &qd_a, &tau_in)
        .map_err(e)?
        .iter()
        .copied()
        .collect();
    let names: Vec<&str> = ld
        .actuated
        .iter()
        .map(|&k| model.joints[k + 1].name.as_str())
        .collect();
    let tree_tau = joint_values(&model, a.tau.as_deref(), "tau")?;
    let inputs = [
        ("q", &q[..]),
        ("qd", &qd_all[..]),
        ("qdd", &qdd_all[..]),
        ("tau", &tree_tau[..]),
    ];
    ensure_finite(&model, "tau", &tau, &names, &inputs)?;
    ensure_finite(
        &model,
        "constraint forces",
        &constraint_forces,
        &[],
        &inputs,
    )?;
    ensure_finite(&model, "g", &g, &names, &inputs)?;
    ensure_finite(&model, "M_a", m.as_slice(), &names, &inputs)?;
    ensure_finite(&model, "qdd", &qdd_fd, &names, &inputs)?;
    let passive: serde_json::Map<String, serde_json::Value> = ld
        .passive
        .iter()
        .map(|&k| (model.joints[k + 1].name.clone(), json!(q[k])))
        .collect();
    // The closed configuration, every tree joint by name.
    let q_closed: serde_json::Map<String, serde_json::Value> = (0..model.nv)
        .map(|k| (model.joints[k + 1].name.clone(), json!(q[k])))
        .collect();
    let rows: Vec<Vec<f64>> = (0..m.nrows())
        .map(|r| m.row(r).iter().copied().collect())
        .collect();
    let loops: Vec<&str> = model.loops.iter().map(|l| l.name.as_str()).collect();
    if a.json {
        outln!(
            out,
            "{}",
            json!({"joints": names, "loops": loops, "passive": passive, "q": q_closed, "closure_residual": report.pivot_residual,
                   "tau": tau, "g": g, "M": rows, "qdd_fd": qdd_fd, "constraint_forces": constraint_forces})
        );
        return Ok(());
    }
    outln!(
        out,
        "{} — closed-loop dynamics in actuated coordinates ({} DOF; loops: {})",
        model.source.display(),
        names.len(),
        loops.join(", ")
    );
    outln!(
        out,
        "passive joints solved by the closure (residual {:.1e} m): {}",
        report.pivot_residual,
        ld.passive
            .iter()
            .map(|&k| format!("{} = {:.6}", model.joints[k + 1].name, q[k]))
            .collect::<Vec<_>>()
            .join(", ")
    );
    outln!(
        out,
        "{:<36} {:>12} {:>12} {:>12} {:>12}",
        "actuated joint",
        "q",
        "tau",
        "g(q)",
        "qdd(FD)"
    );
    for (c, &k) in ld.actuated.iter().enumerate() {
        outln!(
            out,
            "{:<36} {:>12.6} {:>12.6} {:>12.6} {:>12.6}",
            names[c],
            q[k],
            tau[c],
            g[c],
            qdd_fd[c]
        );
    }
    outln!(out, "M_a(q):");
    for r in rows {
        outln!(
            out,
            "  {}",
            r.iter()
                .map(|x| format!("{x:>11.6}"))
                .collect::<Vec<_>>()
                .join(" ")
        );
    }
    Ok(())
}
