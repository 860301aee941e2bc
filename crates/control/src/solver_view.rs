//! A view whose gravity is the one AMBF's own solver needs: the efforts that hold the robot
//! still in AMBF's Bullet world ([`ambf_algorithms::bullet`]) at the measured pose, instead of
//! the exact `g(q)`. With Bullet's default 10 solver iterations the joints of a chain are not
//! rigid, and the exact gravity torques let an arm creep (docs/stepping.md §8); these
//! efforts are the fixed point of AMBF's unconverged step. Everything else is the inner
//! view's.
use crate::safety::Safety;
use crate::status::{ControlStatus, SafeReason};
use crate::view::{DynamicsView, TaskTerms};
use crate::{ControlError, ToolFrame};
use ambf_algorithms::bullet::{BulletOptions, BulletWorld};
use ambf_algorithms::LoopError;
use ambf_model::Model;
use ambf_spatial::Se3;
use nalgebra::{DVector, Matrix6xX};

/// The inner view, with [`DynamicsView::gravity`] replaced by AMBF's holding efforts.
pub struct SolverView<V: DynamicsView> {
    inner: V,
    world: BulletWorld,
    /// Per model joint, its joint in the world (file order).
    world_joint: Vec<usize>,
    /// The world's joints whose positions the tree state gives.
    known: Vec<bool>,
    /// The world joints of the view's coordinates, the efforts found.
    driven: Vec<usize>,
    q_world: Vec<f64>,
    g: DVector<f64>,
}

impl<V: DynamicsView> SolverView<V> {
    /// `inner` with the gravity of AMBF's world of the model's ADF file (its gravity), solved
    /// with `iterations` sequential-impulse iterations per step (Bullet's default: 10).
    pub fn new(inner: V, iterations: usize) -> Result<Self, ControlError> {
        let options = BulletOptions {
            iterations,
            ..Default::default()
        };
        let (world, joints) = BulletWorld::for_model(inner.model(), options)
            .map_err(|e| ControlError::Config(format!("AMBF's solver gravity: {e}")))?;
        let names = joints.known.len();
        let (world_joint, known) = (joints.index, joints.known);
        let driven = inner
            .coordinates()
            .iter()
            .map(|&k| world_joint[k])
            .collect();
        Ok(SolverView {
            g: DVector::zeros(inner.coordinates().len()),
            q_world: vec![0.0; names],
            inner,
            world,
            world_joint,
            known,
            driven,
        })
    }
}

impl<V: DynamicsView> DynamicsView for SolverView<V> {
    fn model(&self) -> &Model {
        self.inner.model()
    }
    fn coordinates(&self) -> &[usize] {
        self.inner.coordinates()
    }
    fn check_state(&self, safety: &Safety, q: &[f64], qd: &[f64]) -> Option<SafeReason> {
        self.inner.check_state(safety, q, qd)
    }
    fn set_state(&mut self, q: &[f64], qd: &[f64]) -> Result<(), LoopError> {
        for (k, &w) in self.world_joint.iter().enumerate() {
            self.q_world[w] = q[k];
        }
        self.inner.set_state(q, qd)
    }
    fn q(&self) -> &[f64] {
        self.inner.q()
    }
    fn qd(&self) -> &[f64] {
        self.inner.qd()
    }
    fn gravity(&mut self) -> Result<&DVector<f64>, LoopError> {
        let u = self
            .world
            .hold_efforts(&self.q_world, &self.known, &self.driven)?;
        self.g.copy_from_slice(u);
        Ok(&self.g)
    }
    fn inverse_dynamics(&mut self, qdd: &[f64]) -> Result<&DVector<f64>, LoopError> {
        self.inner.inverse_dynamics(qdd)
    }
    fn task(&mut self, tool: &ToolFrame, coriolis: bool) -> Result<TaskTerms<'_>, LoopError> {
        self.inner.task(tool, coriolis)
    }
    fn tool_jacobian(
        &mut self,
        tool: &ToolFrame,
    ) -> Result<(Se3, &Matrix6xX<f64>, &[f64]), LoopError> {
        self.inner.tool_jacobian(tool)
    }
    fn commands(&mut self, u: &[f64], tau: &mut [f64]) -> Result<(), LoopError> {
        // The world applies efforts as AMBF does: its holding efforts are joint commands.
        tau.fill(0.0);
        for (&k, &x) in self.inner.coordinates().iter().zip(u) {
            tau[k] = x;
        }
        Ok(())
    }
    fn generalized_forces(&mut self, tau: &[f64], u: &mut [f64]) -> Result<(), LoopError> {
        self.inner.generalized_forces(tau, u)
    }
    fn safe_output(
        &mut self,
        safety: &Safety,
        q: &[f64],
        tau: &mut [f64],
        reason: SafeReason,
    ) -> ControlStatus {
        self.inner.safe_output(safety, q, tau, reason)
    }
}
