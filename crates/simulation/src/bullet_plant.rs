//! AMBF's own step as a plant ([`ambf_algorithms::bullet::BulletWorld`]): the robot as AMBF's
//! Bullet world holds it, driven as AMBF is in lock-step — one step of command latency, the
//! efforts and the joint state in float32 as AMBF's messages carry them, the joint velocities
//! AMBF publishes (backward differences of its positions) and, on a closed arm, only the
//! non-passive joints measured. It starts as AMBF does after a reset (the
//! bridge's `--reset`): the bodies at the file's pose, at rest, then one step without efforts
//! (a reset clears AMBF's forces, and a command acts only from the step after it is read),
//! after which the loop's commands act. A run on it reproduces what AMBF does with the same
//! law, without AMBF.
use crate::error::SimError;
use crate::plant::{Freshness, Measurement, Plant, PlantError};
use ambf_algorithms::bullet::{BulletOptions, BulletWorld};
use ambf_model::Model;

/// The robot of a model's ADF file in AMBF's Bullet world.
pub struct BulletPlant {
    world: BulletWorld,
    model: Model,
    /// Per model joint, its joint in the world.
    world_joint: Vec<usize>,
    actuated: Vec<usize>,
    unmeasured: Vec<usize>,
    q_world: Vec<f64>,
    q: Vec<f64>,
    q_prev: Vec<f64>,
    qd: Vec<f64>,
    /// What AMBF publishes of `q` and `qd`.
    q_published: Vec<f64>,
    qd_published: Vec<f64>,
    /// The efforts (world order) that act over the coming step: the last command.
    pending: Vec<f64>,
    iterations: usize,
    /// Whether the step after the reset has been taken.
    started: bool,
}

impl BulletPlant {
    /// The model's robot at its file pose, at rest, with `iterations` solver iterations.
    pub fn new(model: Model, iterations: usize) -> Result<Self, SimError> {
        let options = BulletOptions {
            iterations,
            ..Default::default()
        };
        let (world, joints) = BulletWorld::for_model(&model, options)
            .map_err(|e| SimError::InvalidValue(e.to_string()))?;
        let names = joints.known.len();
        let world_joint = joints.index;
        let passive = |k: &usize| !joints.active.contains(&world_joint[*k]);
        let unmeasured: Vec<usize> = (0..model.nv).filter(passive).collect();
        let actuated = (0..model.nv).filter(|k| !passive(k)).collect();
        let mut plant = BulletPlant {
            q: vec![0.0; model.nv],
            q_prev: vec![0.0; model.nv],
            q_published: vec![0.0; model.nv],
            qd_published: vec![0.0; model.nv],
            qd: vec![0.0; model.nv],
            q_world: vec![0.0; names],
            pending: vec![0.0; names],
            world,
            model,
            world_joint,
            actuated,
            unmeasured,
            iterations,
            started: false,
        };
        plant.read();
        plant.publish();
        Ok(plant)
    }

    /// One step of the world under the pending efforts; the measurement after it.
    fn advance(&mut self) -> Result<(), PlantError> {
        self.world
            .step(&self.pending)
            .map_err(|e| SimError::InvalidValue(e.to_string()))?;
        self.started = true;
        self.q_prev.copy_from_slice(&self.q);
        self.read();
        let dt = BulletOptions::default().dt;
        for k in 0..self.model.nv {
            self.qd[k] = (self.q[k] - self.q_prev[k]) / dt;
        }
        self.publish();
        Ok(())
    }

    /// `RigidBodyState.joint_positions` and `joint_velocities` are float32 (AMBF takes the
    /// difference in double precision).
    fn publish(&mut self) {
        for k in 0..self.model.nv {
            self.q_published[k] = f64::from(self.q[k] as f32);
            self.qd_published[k] = f64::from(self.qd[k] as f32);
        }
    }

    fn read(&mut self) {
        self.world.positions(&mut self.q_world);
        for (k, &w) in self.world_joint.iter().enumerate() {
            self.q[k] = self.q_world[w];
        }
    }
}

impl Plant for BulletPlant {
    fn describe(&self) -> String {
        format!(
            "restated AMBF world (Bullet, {} solver iterations)",
            self.iterations
        )
    }
    fn model(&self) -> &Model {
        &self.model
    }
    fn period(&self) -> f64 {
        BulletOptions::default().dt
    }
    fn latency_steps(&self) -> usize {
        1
    }
    fn actuated(&self) -> &[usize] {
        &self.actuated
    }
    fn measure(&mut self) -> Result<Measurement<'_>, PlantError> {
        Ok(Measurement {
            t: self.world.time(),
            q: &self.q_published,
            qd: &self.qd_published,
            unmeasured: &self.unmeasured,
            freshness: Freshness::Fresh,
        })
    }
    fn hold(&mut self, tau: &[f64]) -> Result<(), PlantError> {
        crate::error::check_len("tau", tau, self.model.nv)?;
        if !self.started {
            self.pending.fill(0.0);
            self.advance()?;
        }
        self.pending.fill(0.0);
        for &k in &self.actuated {
            // `RigidBodyCmd.joint_cmds` is float32.
            self.pending[self.world_joint[k]] = f64::from(tau[k] as f32);
        }
        Ok(())
    }
    fn step(&mut self, tau: &[f64]) -> Result<(), PlantError> {
        crate::error::check_len("tau", tau, self.model.nv)?;
        if !self.started {
            self.hold(tau)?;
        }
        self.advance()?;
        self.hold(tau)
    }
}
