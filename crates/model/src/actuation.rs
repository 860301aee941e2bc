//! How a joint's effort command acts on the robot's bodies: the one home of the actuation
//! semantics that the simulator applies and the controllers invert.
//!
//! A URDF transmission, or AMBF's hinge, makes the effort the joint's generalized force:
//! AMBF's `afJoint::commandEffort` applies the torque `+τ·â` to the child body and `−τ·â` to
//! the parent (â the joint axis), a pair that does no work on any other joint. AMBF's slider
//! is different: it applies the central forces `+f·â` at the child body's centre of mass and
//! `−f·â` at the parent body's (Bullet's `applyForce` with a zero offset). Where the line
//! through the two COMs is not along â, the pair is also a couple `(c_child − c_parent) × f·â`
//! that acts on every revolute joint supporting both bodies (the PSM's insertion effort turns
//! its pitch). `ambf_algorithms::ActuationMap` turns these into the matrix B(q) of
//! `τ_generalized = B(q) u`.
use crate::{JointKind, Model};
use ambf_spatial::Vec3;

/// A point fixed on a link: where a force acts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinkPoint {
    /// The link (0 = the world: a force there does nothing).
    pub link: usize,
    /// The point in the link frame (m).
    pub point: Vec3,
}

/// How the effort command of one joint is applied.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum EffortApplication {
    /// The command is the joint's generalized force (a hinge's torque pair, any URDF joint).
    #[default]
    Generalized,
    /// AMBF's slider: `+f·â` at `child` (the ADF child body's COM), `−f·â` at `parent` (the
    /// ADF parent body's COM), â the joint's axis in the world.
    CentralForces {
        /// The ADF parent body's COM.
        parent: LinkPoint,
        /// The ADF child body's COM.
        child: LinkPoint,
    },
}

/// AMBF's effort semantics for every coordinate of an ADF model: central forces at the two
/// bodies' COMs on a prismatic joint, the generalized force on a revolute one. A slider whose
/// bodies cannot be found (a model edited by hand) keeps the generalized force.
pub(crate) fn ambf_effort_application(model: &Model) -> Vec<EffortApplication> {
    let com = |name: &str| {
        model
            .bodies
            .iter()
            .find(|b| b.name == name)
            .map(|b| LinkPoint {
                link: b.link,
                point: b.com_placement.trans,
            })
    };
    (1..=model.nv)
        .map(|i| {
            let j = &model.joints[i];
            match (model.kinds[i], com(&j.parent_body), com(&j.child_body)) {
                (JointKind::Prismatic, Some(parent), Some(child)) => {
                    EffortApplication::CentralForces { parent, child }
                }
                _ => EffortApplication::Generalized,
            }
        })
        .collect()
}

impl Model {
    /// Whether every joint's effort command is its generalized force (B(q) = I).
    pub fn efforts_are_generalized(&self) -> bool {
        self.effort_application
            .iter()
            .all(|e| *e == EffortApplication::Generalized)
    }

    /// The same model with every joint's effort taken as its generalized force: an ideal
    /// actuator, for comparisons with Pinocchio or MuJoCo and for plants that are not AMBF.
    pub fn with_generalized_efforts(&self) -> Model {
        let mut m = self.clone();
        m.effort_application.fill(EffortApplication::Generalized);
        m
    }
}
