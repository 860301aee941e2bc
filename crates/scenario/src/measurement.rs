//! Reading a plant's measurement into the state a law acts on — one home for the single-robot
//! loop and each robot of a teleoperation pair: the measured joints copied, the scenario's
//! velocity filter applied to fresh samples (held over stale ones), and the joints the plant
//! does not measure (a closed arm's passive joints over AMBF's topics) completed from the loop
//! closure, warm-started at their last values. Nothing allocates after [`StateReader::new`].
use ambf_algorithms::{close_state, Data, LoopData};
use ambf_control::{VelocityFilter, VelocityFilterState};
use ambf_model::Model;
use ambf_simulation::{Freshness, Plant, PlantError};

/// Tolerance (m) and iteration cap of the loop closures the runners solve (the desired
/// configuration's and an unmeasured passive joint's).
pub(crate) const CLOSURE_TOL: f64 = 1e-12;
pub(crate) const CLOSURE_ITER: usize = 50;

/// The state a law acts on, read from a plant.
pub struct StateReader {
    /// Joint positions (model order), after the last read.
    pub q: Vec<f64>,
    /// Joint velocities (model order, filtered), after the last read.
    pub qd: Vec<f64>,
    /// The joints the last measurement did not hold.
    pub unmeasured: Vec<usize>,
    filter: VelocityFilterState,
    data: Data,
    loops: Option<LoopData>,
}

impl StateReader {
    /// A reader for `model`, starting from (q0, q̇0) (the warm start of a first closure).
    pub fn new(model: &Model, q0: &[f64], qd0: &[f64], filter: VelocityFilter) -> StateReader {
        StateReader {
            q: q0.to_vec(),
            qd: qd0.to_vec(),
            unmeasured: Vec::with_capacity(model.nv),
            filter: VelocityFilterState::new(filter, model.nv),
            data: Data::new(model),
            loops: (!model.loops.is_empty()).then(|| LoopData::new(model)),
        }
    }

    /// Reads the plant's latest measurement; returns its time and whether a law may act on
    /// it: fresh, or stale by at most `max_age` s, and complete (every unmeasured joint a
    /// passive joint whose closure converged).
    pub fn read<P: Plant + ?Sized>(
        &mut self,
        plant: &mut P,
        max_age: f64,
    ) -> Result<(f64, bool), PlantError> {
        let period = plant.period();
        let m = plant.measure()?;
        let t = m.t;
        let usable = match m.freshness {
            Freshness::Fresh => true,
            Freshness::Stale { age } => age <= max_age,
            Freshness::Missing => return Ok((t, false)),
        };
        let fresh = m.freshness == Freshness::Fresh;
        self.unmeasured.clear();
        self.unmeasured.extend_from_slice(m.unmeasured);
        for k in 0..self.q.len() {
            if !self.unmeasured.contains(&k) {
                self.q[k] = m.q[k];
                self.qd[k] = m.qd[k];
            }
        }
        // Before the closure: the passive velocities follow from the filtered ones. A stale
        // sample is not a new one: the filter's last output stands.
        if fresh {
            self.filter.apply(&mut self.qd, period);
        } else {
            self.filter.hold(&mut self.qd);
        }
        if self.unmeasured.is_empty() {
            return Ok((t, usable));
        }
        let model = plant.model();
        let completed = match &mut self.loops {
            // The closure solves the passive joints; any other unmeasured joint is unknown.
            Some(ld) if self.unmeasured.iter().all(|k| ld.passive.contains(k)) => close_state(
                model,
                &mut self.data,
                ld,
                &mut self.q,
                &mut self.qd,
                CLOSURE_TOL,
                CLOSURE_ITER,
            )
            .is_ok(),
            _ => false,
        };
        Ok((t, usable && completed))
    }
}
