//! How the plant steps and treats the model's loops: `dt`, `integrator`, `body_damping`,
//! `latency_steps`, `joint_limits`, and `loops` / `closure` / `controller_model` (which set
//! both the simulator's [`LoopMode`] and the control law's [`Loops`]).
use crate::error::ScenarioError;
use crate::tree::{Ctx, Node};
use ambf_control::Loops;
use ambf_model::Model;
use ambf_simulation::{Integrator, LatencyCompensation, LoopMode, SimOptions};

/// The simulator options, the law's loop treatment, and notes for the user.
pub(crate) fn read_stepping(
    top: &Ctx,
    root: &Node,
    model: &Model,
    duration: f64,
) -> Result<(SimOptions, Loops, Vec<String>), ScenarioError> {
    let mut sim = SimOptions::default();
    if let Some(d) = root.get("dt") {
        sim.dt = top.positive(d, "dt")?;
        if sim.dt > 0.1 {
            return Err(top.err(
                d,
                format!("`dt` = {} s is too large (at most 0.1 s)", sim.dt),
            ));
        }
    }
    if duration / sim.dt > 5e7 {
        return Err(top.err(root, "`duration / dt` is more than 50 million steps"));
    }
    if let Some(i) = root.get("integrator") {
        let name = top.choice(i, "integrator", &Integrator::NAMES)?;
        sim.integrator = name.parse().map_err(|e: String| top.err(i, e))?;
    }
    let (plant_loops, law_loops) = read_loops(top, root)?;
    sim.loops = plant_loops;
    sim.body_damping = top.bool_or(root, "body_damping", true)?;
    if let Some(l) = root.get("latency_steps") {
        sim.latency_steps = top.usize(l, "latency_steps")?;
        sim.check().map_err(|e| top.err(l, e.to_string()))?;
    }
    sim.joint_limits = top.bool_or(root, "joint_limits", true)?;
    // `loops: closed` on a model without closures closes nothing: the tree, said once.
    let notes = match sim.loops.is_closed() {
        true => Loops::Closed.note(model).into_iter().collect(),
        false => Vec::new(),
    };
    Ok((sim, law_loops, notes))
}

/// `loops: cut | closed`, `closure: exact | soft` and `controller_model: full | serial`:
/// the plant closes the loops (exactly by coordinate partitioning, or softly as AMBF does)
/// when `loops: closed`, and the law is the closed one unless `controller_model: serial`
/// applies the serial (loops cut) law to the closed mechanism — the poster's setup, a law
/// computed on the serial model driving the real arm (its passive joints have no motors).
fn read_loops(top: &Ctx, root: &Node) -> Result<(LoopMode, Loops), ScenarioError> {
    let closed = match root.get("loops") {
        None => false,
        Some(n) => top.choice(n, "loops", &Loops::NAMES)? == "closed",
    };
    let soft = match root.get("closure") {
        None => false,
        Some(n) => {
            let soft = top.choice(n, "closure", &["exact", "soft"])? == "soft";
            if !closed {
                return Err(top.err(
                    n,
                    "`closure` selects how `loops: closed` closes the loops: it needs `loops: closed`",
                ));
            }
            soft
        }
    };
    let serial = match root.get("controller_model") {
        None => false,
        Some(n) => {
            let serial = top.choice(n, "controller_model", &["full", "serial"])? == "serial";
            if serial && !closed {
                return Err(top.err(
                    n,
                    "`controller_model: serial` applies the serial (loops cut) law to the closed \
                     mechanism: it needs `loops: closed`",
                ));
            }
            serial
        }
    };
    let plant = match (closed, soft) {
        (false, _) => LoopMode::Cut,
        (true, false) => LoopMode::Exact,
        (true, true) => LoopMode::Soft(ambf_simulation::SoftClosure::default()),
    };
    let law = if closed && !serial {
        Loops::Closed
    } else {
        Loops::Cut
    };
    Ok((plant, law))
}

/// `latency_compensation: predictor | gain_scaling | off`, or `{type: predictor,
/// observer_hz: F}` (default:
/// the predictor with its default observer; it acts only when the plant has latency).
pub(crate) fn read_latency_compensation(
    top: &Ctx,
    root: &Node,
    dt: f64,
) -> Result<LatencyCompensation, ScenarioError> {
    let Some(n) = root.get("latency_compensation") else {
        return Ok(LatencyCompensation::default());
    };
    let c = top.with("latency_compensation");
    let (kind, observer) = if n.entries().is_some() {
        c.map(n, "latency_compensation", &["type", "observer_hz"])?;
        let t = c.require(n, "type", "latency_compensation")?;
        (
            c.choice(t, "type", &LatencyCompensation::NAMES)?,
            n.get("observer_hz"),
        )
    } else {
        (
            c.choice(n, "latency_compensation", &LatencyCompensation::NAMES)?,
            None,
        )
    };
    match kind {
        "off" | "gain_scaling" => {
            if let Some(o) = observer {
                return Err(c.err(o, "`observer_hz` belongs to `type: predictor`"));
            }
            Ok(if kind == "off" {
                LatencyCompensation::Off
            } else {
                LatencyCompensation::GainScaling
            })
        }
        _ => {
            let observer_hz = match observer {
                Some(o) => {
                    let f = c.nonneg(o, "observer_hz")?;
                    if f >= 0.5 / dt {
                        return Err(c.err(
                            o,
                            format!(
                                "`observer_hz` = {f} Hz must be below half the step rate ({} Hz)",
                                0.5 / dt
                            ),
                        ));
                    }
                    f
                }
                None => ambf_simulation::DEFAULT_OBSERVER_HZ,
            };
            Ok(LatencyCompensation::Predictor { observer_hz })
        }
    }
}
