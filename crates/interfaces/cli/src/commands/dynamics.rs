//! `ambf-force dynamics`: the tree dynamics (loops cut) at one state.
use crate::args::ModelArgs;
use crate::values::joint_values;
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
}

pub fn run(a: &Args) -> Result<(), String> {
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
    let loops: Vec<&str> = model.loops.iter().map(|l| l.name.as_str()).collect();
    let rows: Vec<Vec<f64>> = (0..model.nv)
        .map(|r| m.row(r).iter().copied().collect())
        .collect();
    if a.json {
        let out = json!({"joints": names, "loops": loops, "tau": tau, "g": g, "M": rows, "qdd_aba": qdd_aba});
        println!("{out}");
        return Ok(());
    }
    println!(
        "{} — tree dynamics ({} joints; loops cut: {})",
        model.source.display(),
        model.nv,
        if loops.is_empty() {
            "none".into()
        } else {
            loops.join(", ")
        }
    );
    println!("gravity {:?} m/s²", model.gravity.as_slice());
    println!(
        "{:<36} {:>12} {:>12} {:>12} {:>12} {:>12}",
        "joint", "q", "tau(RNEA)", "g(q)", "tau(ABA in)", "qdd(ABA)"
    );
    for k in 0..model.nv {
        println!(
            "{:<36} {:>12.6} {:>12.6} {:>12.6} {:>12.6} {:>12.6}",
            names[k], q[k], tau[k], g[k], tau_in[k], qdd_aba[k]
        );
    }
    println!("M(q):");
    for r in rows {
        println!(
            "  {}",
            r.iter()
                .map(|x| format!("{x:>11.6}"))
                .collect::<Vec<_>>()
                .join(" ")
        );
    }
    Ok(())
}
