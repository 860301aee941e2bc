//! AMBF's own step, restated: the robot as Bullet 2.88 holds it in AMBF 2.0 — one rigid body
//! per ADF body at its centre of mass, one constraint per joint — stepped as
//! `btDiscreteDynamicsWorld::stepSimulation` steps it at a fixed 1 ms (docs/stepping.md §9):
//!
//! 1. the joint efforts of the coming step as AMBF applies them (`afJoint::commandEffort`:
//!    torques `±τ·â` for a hinge, central forces `±f·â` for a slider, `â` the parent axis in
//!    the world) and each body's weight;
//! 2. body damping of the velocities (`applyDamping`);
//! 3. the sequential-impulse solve of all joint rows from the damped velocities plus the
//!    step's external impulses and the implicit gyroscopic change (`solveConstraints`), for
//!    Bullet's 10 iterations by default;
//! 4. positions and orientations integrated with the new velocities (`integrateTransforms`).
//!
//! Unlike the reduced-coordinate simulator (`ambf_simulation::Simulator`), whose joints are
//! exact, the joints here are what Bullet makes of them: rows met only as far as the solver's
//! iterations and the Baumgarte correction get, so an arm sags and creeps under gravity as it
//! does in AMBF.
//! The world starts where AMBF starts a model: every body at its `location`.
mod body;
mod frame_offset;
mod hinge;
mod hold;
mod p2p;
mod slider;
mod solver;

use ambf_description::{AdfModel, JointType};
use ambf_spatial::{axis_angle, Mat3, Se3, Vec3};
use body::RigidBody;
use hinge::Hinge;
use p2p::P2p;
use slider::Slider;
use solver::Solver;

/// Why a [`BulletWorld`] refused a file or an input, or stopped.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BulletError {
    /// A joint type the restatement does not have yet, or a file that does not load.
    #[error("{0}")]
    Unsupported(String),
    /// Step options out of their domain.
    #[error("{0}")]
    Options(String),
    /// An input of the wrong length or not finite.
    #[error("{what} must be {expected} finite numbers, got {got} values")]
    Input {
        /// The argument's name.
        what: &'static str,
        /// The length needed.
        expected: usize,
        /// The length given (or the count of finite entries when some are not).
        got: usize,
    },
    /// A body's state stopped being finite.
    #[error("the Bullet world diverged at t = {t:.3} s (body '{body}')")]
    Diverged {
        /// The time at the end of the step (s).
        t: f64,
        /// The body.
        body: String,
    },
    /// The holding efforts could not be found (the driven joints do not determine the pose).
    #[error("no holding efforts: {0}")]
    NoHold(String),
}

fn check_len(what: &'static str, v: &[f64], expected: usize) -> Result<(), BulletError> {
    if v.len() != expected || v.iter().any(|x| !x.is_finite()) {
        return Err(BulletError::Input {
            what,
            expected,
            got: v.iter().filter(|x| x.is_finite()).count(),
        });
    }
    Ok(())
}

/// Bullet's solver iterations by default (`btContactSolverInfo::m_numIterations`); AMBF keeps it.
pub const BULLET_DEFAULT_ITERATIONS: usize = 10;

/// The most solver iterations a world takes per step (a bound on the cost of one step).
pub const MAX_SOLVER_ITERATIONS: usize = 100_000;

/// How a [`BulletWorld`] steps.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BulletOptions {
    /// The fixed step (s): AMBF's 1 ms.
    pub dt: f64,
    /// The solver's iterations per step.
    pub iterations: usize,
}

impl Default for BulletOptions {
    fn default() -> Self {
        BulletOptions {
            dt: 1e-3,
            iterations: BULLET_DEFAULT_ITERATIONS,
        }
    }
}

/// How a model's joints sit in its world ([`BulletWorld::for_model`]).
#[derive(Clone, Debug, PartialEq)]
pub struct ModelJoints {
    /// Per model joint (model order), its joint in the world (file order).
    pub index: Vec<usize>,
    /// Per world joint, whether the model's tree state gives its position (the loop closures'
    /// and the p2p's it does not).
    pub known: Vec<bool>,
    /// The world joints AMBF drives: the ADF's active (non-passive) joints, in AMBF's order.
    pub active: Vec<usize>,
}

/// A Bullet constraint of one of the kinds AMBF builds.
#[derive(Clone, Debug)]
enum Constraint {
    Hinge(Hinge),
    Slider(Slider),
    P2p(P2p),
}

/// A joint of the world and the ADF joint it stands for.
#[derive(Clone, Debug)]
struct WorldJoint {
    name: String,
    constraint: Constraint,
    /// The parent axis in the parent's COM frame (`m_axisA`): efforts act about or along it.
    axis_a: Vec3,
}

impl WorldJoint {
    /// The parent's and the child's body.
    fn bodies(&self) -> (usize, usize) {
        match &self.constraint {
            Constraint::Hinge(h) => (h.a, h.b),
            Constraint::Slider(s) => (s.a, s.b),
            Constraint::P2p(p) => (p.a, p.b),
        }
    }

    /// The joint's position from the bodies' poses now (a p2p has none).
    fn position(&self, bodies: &[RigidBody]) -> Option<f64> {
        match &self.constraint {
            Constraint::Hinge(h) => Some(h.angle(bodies)),
            Constraint::Slider(s) => Some(s.position(bodies)),
            Constraint::P2p(_) => None,
        }
    }

    /// The position AMBF publishes: a hinge's angle now, a slider's at the start of the last
    /// step (`btSliderConstraint::getLinearPos` returns what the last solve computed).
    fn reported(&self, bodies: &[RigidBody]) -> f64 {
        match &self.constraint {
            Constraint::Slider(s) => s.reported,
            _ => self.position(bodies).unwrap_or(0.0),
        }
    }

    /// Frames A and B and whether the joint turns (about z) or slides (along x) between them.
    fn frames(&self) -> Option<(&Se3, &Se3, bool)> {
        match &self.constraint {
            Constraint::Hinge(h) => Some((&h.frame_a, &h.frame_b, true)),
            Constraint::Slider(s) => Some((&s.frame_a, &s.frame_b, false)),
            Constraint::P2p(_) => None,
        }
    }

    /// Writes the joint's rows; `limits`: with its stops (else as if it had none).
    fn add_rows(&mut self, bodies: &[RigidBody], solver: &mut Solver, dt: f64, limits: bool) {
        match &mut self.constraint {
            Constraint::Hinge(h) => h.add_rows(bodies, solver, dt, limits),
            Constraint::Slider(s) => s.add_rows(bodies, solver, dt, limits),
            Constraint::P2p(p) => p.add_rows(bodies, solver, dt),
        }
    }

    /// The effort `tau` as AMBF applies it (`afJoint::commandEffort`): a hinge's as torques
    /// `∓τ·â` on parent and child, a slider's as central forces `∓f·â`, `â` the parent axis
    /// in the world.
    fn apply_effort(&self, bodies: &mut [RigidBody], tau: f64) {
        let (a, b) = self.bodies();
        let push = bodies[a].rot * self.axis_a * tau;
        match &self.constraint {
            Constraint::Hinge(_) => {
                bodies[a].torque -= push;
                bodies[b].torque += push;
            }
            Constraint::Slider(_) => {
                bodies[a].force -= push;
                bodies[b].force += push;
            }
            Constraint::P2p(_) => {}
        }
    }
}

/// The robot of an ADF file as AMBF's Bullet world holds it.
#[derive(Clone, Debug)]
pub struct BulletWorld {
    bodies: Vec<RigidBody>,
    joints: Vec<WorldJoint>,
    /// The order Bullet solves the joints in (its island sort's permutation of the file order).
    order: Vec<usize>,
    body_names: Vec<String>,
    /// Scratch of [`Self::set_configuration`]: per body its placing joint, and whether placed.
    placing: Vec<Option<usize>>,
    placed: Vec<bool>,
    solver: Solver,
    /// The last holding pose and efforts, and the Newton matrix ([`Self::hold_efforts`]).
    hold: Option<hold::Hold>,
    options: BulletOptions,
    t: f64,
}

impl BulletWorld {
    /// The bodies at their `location`s, at rest, and the file's joints. Fixed joints are
    /// refused (not yet restated).
    pub fn from_adf(adf: &AdfModel, options: BulletOptions) -> Result<Self, BulletError> {
        let iterations_ok = (1..=MAX_SOLVER_ITERATIONS).contains(&options.iterations);
        let dt_ok = options.dt.is_finite() && options.dt > 0.0;
        if !(iterations_ok && dt_ok) {
            return Err(BulletError::Options(format!(
                "the step must be positive and the solver iterations 1 to \
                 {MAX_SOLVER_ITERATIONS}; got dt = {} s, {} iterations",
                options.dt, options.iterations
            )));
        }
        let bodies: Vec<RigidBody> = adf
            .bodies
            .iter()
            .map(|b| {
                let com = b.com_pose();
                let moments = Vec3::new(b.inertia[(0, 0)], b.inertia[(1, 1)], b.inertia[(2, 2)]);
                RigidBody::new(
                    com.rot,
                    com.trans,
                    b.mass,
                    moments,
                    b.gravity,
                    (b.damping_linear, b.damping_angular),
                )
            })
            .collect();
        let mut joints = Vec::with_capacity(adf.joints.len());
        for j in &adf.joints {
            let (a, b) = (j.parent, j.child);
            let constraint = match j.joint_type {
                JointType::Revolute => {
                    Constraint::Hinge(Hinge::new(a, b, j.frame_a, j.frame_b, j.erp, j.limits))
                }
                JointType::Prismatic => {
                    Constraint::Slider(Slider::new(a, b, j.frame_a, j.frame_b, j.limits))
                }
                JointType::P2p => Constraint::P2p(P2p {
                    a,
                    b,
                    pivot_a: j.parent_pivot,
                    pivot_b: j.child_pivot,
                    erp: j.erp,
                    cfm: j.cfm,
                }),
                JointType::Fixed => {
                    return Err(BulletError::Unsupported(format!(
                        "{}: joint '{}': the Bullet restatement has no fixed joint yet",
                        j.loc, j.name
                    )))
                }
            };
            joints.push(WorldJoint {
                name: j.name.clone(),
                constraint,
                axis_a: j.parent_axis,
            });
        }
        let order = island_sort_order(joints.len());
        let mut world = BulletWorld {
            bodies,
            joints,
            order,
            body_names: adf.bodies.iter().map(|b| b.name.clone()).collect(),
            placing: vec![None; adf.bodies.len()],
            placed: vec![false; adf.bodies.len()],
            solver: Solver::default(),
            hold: None,
            options,
            t: 0.0,
        };
        world.report_current_positions();
        Ok(world)
    }

    /// The world of the ADF file a model was loaded from, with the model's gravity, and how the
    /// model's joints sit in it.
    pub fn for_model(
        model: &ambf_model::Model,
        options: BulletOptions,
    ) -> Result<(Self, ModelJoints), BulletError> {
        let opts = ambf_description::LoadOptions {
            gravity: Some(model.gravity),
            ..Default::default()
        };
        let adf = ambf_description::load_adf(&model.source, &opts)
            .map_err(|e| BulletError::Unsupported(e.to_string()))?;
        let world = Self::from_adf(&adf, options)?;
        let find = |n: &str| {
            world.joint_names().position(|w| w == n).ok_or_else(|| {
                BulletError::Unsupported(format!(
                    "joint '{n}' of the model is not a joint of {}",
                    model.source.display()
                ))
            })
        };
        let index = model
            .joint_names()
            .map(find)
            .collect::<Result<Vec<_>, _>>()?;
        let active = model
            .ambf_active_joints
            .iter()
            .map(|n| find(n))
            .collect::<Result<Vec<_>, _>>()?;
        let mut known = vec![false; world.joints.len()];
        for &j in &index {
            known[j] = true;
        }
        Ok((
            world,
            ModelJoints {
                index,
                known,
                active,
            },
        ))
    }

    /// The joints' names, in file order (the order of [`Self::positions`] and of the efforts).
    pub fn joint_names(&self) -> impl Iterator<Item = &str> {
        self.joints.iter().map(|j| j.name.as_str())
    }

    /// Time since the start (s).
    pub fn time(&self) -> f64 {
        self.t
    }

    /// The joint positions AMBF publishes, file order, into `out`: a hinge's angle
    /// (`getHingeAngle`), a slider's position at the start of the last step
    /// (`getLinearPos`), 0 for a p2p.
    pub fn positions(&self, out: &mut [f64]) {
        for (o, j) in out.iter_mut().zip(&self.joints) {
            *o = j.reported(&self.bodies);
        }
    }

    /// The joint positions from the bodies' poses now (file order; 0 for a p2p).
    pub fn current_positions(&self, out: &mut [f64]) {
        for (o, j) in out.iter_mut().zip(&self.joints) {
            *o = j.position(&self.bodies).unwrap_or(0.0);
        }
    }

    /// Puts every body at rest where the joints whose positions are `known` place it from
    /// the static bodies, at positions `q` (file order; the other entries are ignored): the
    /// first such joint in file order that reaches a body places it.
    pub fn set_configuration(&mut self, q: &[f64], known: &[bool]) -> Result<(), BulletError> {
        let n = self.joints.len();
        if known.len() != n || q.len() != n || (0..n).any(|j| known[j] && !q[j].is_finite()) {
            return Err(BulletError::Input {
                what: "q",
                expected: n,
                got: q.len(),
            });
        }
        let (mut placing, mut placed) = (
            std::mem::take(&mut self.placing),
            std::mem::take(&mut self.placed),
        );
        spanning_tree(&self.bodies, &self.joints, known, &mut placing, &mut placed);
        // `placed` now marks the bodies reached; start again from the static ones.
        for (p, b) in placed.iter_mut().zip(&self.bodies) {
            *p = b.is_static();
        }
        // Breadth-first: place any body whose placing joint's other body is placed.
        let mut progress = true;
        while progress {
            progress = false;
            for i in 0..self.bodies.len() {
                let Some(j) = placing[i] else { continue };
                if placed[i] {
                    continue;
                }
                let joint = &self.joints[j];
                let Some((frame_a, frame_b, turns)) = joint.frames() else {
                    continue;
                };
                let (ia, ib) = joint.bodies();
                // World frames: W_B = W_A · M(q), with W_A = T_a · F_A, W_B = T_b · F_B and M
                // a turn about z or a slide along x.
                let m = if turns {
                    Se3::new(axis_angle(&Vec3::z(), q[j]), Vec3::zeros())
                } else {
                    Se3::new(Mat3::identity(), Vec3::new(q[j], 0.0, 0.0))
                };
                let pose = |b: &RigidBody| Se3::new(b.rot, b.pos);
                let com = if ib == i && placed[ia] {
                    pose(&self.bodies[ia]) * *frame_a * m * frame_b.inverse()
                } else if ia == i && placed[ib] {
                    pose(&self.bodies[ib]) * *frame_b * m.inverse() * frame_a.inverse()
                } else {
                    continue;
                };
                let (rot, pos) = (com.rot, com.trans);
                let body = &mut self.bodies[i];
                body.rot = rot;
                body.pos = pos;
                body.update_inertia_tensor();
                placed[i] = true;
                progress = true;
            }
        }
        self.placing = placing;
        self.placed = placed;
        for b in self.bodies.iter_mut() {
            b.v = Vec3::zeros();
            b.w = Vec3::zeros();
        }
        self.report_current_positions();
        Ok(())
    }

    /// After the bodies were placed rather than stepped: what a slider reports is its
    /// position now (until the next step).
    fn report_current_positions(&mut self) {
        for j in self.joints.iter_mut() {
            if let Constraint::Slider(s) = &mut j.constraint {
                s.reported = s.position(&self.bodies);
            }
        }
    }

    /// One step with joint efforts `tau` (file order; N·m) held over it.
    pub fn step(&mut self, tau: &[f64]) -> Result<(), BulletError> {
        self.step_with(tau, true)
    }

    /// One step; `limits`: with the joints' stops (the holding efforts are found without
    /// them, so that a joint at its stop is held by its effort, not by the stop).
    fn step_with(&mut self, tau: &[f64], limits: bool) -> Result<(), BulletError> {
        check_len("tau", tau, self.joints.len())?;
        let dt = self.options.dt;
        for b in self.bodies.iter_mut() {
            b.force = b.weight;
            b.torque = Vec3::zeros();
        }
        for (j, &t) in self.joints.iter().zip(tau) {
            j.apply_effort(&mut self.bodies, t);
        }
        for b in self.bodies.iter_mut().filter(|b| !b.is_static()) {
            b.apply_damping(dt);
        }
        self.solver.begin(&self.bodies, dt);
        for &i in &self.order {
            self.joints[i].add_rows(&self.bodies, &mut self.solver, dt, limits);
        }
        self.solver.solve(&self.bodies, self.options.iterations);
        self.solver.finish(&mut self.bodies);
        for b in self.bodies.iter_mut().filter(|b| !b.is_static()) {
            b.integrate_transform(dt);
        }
        self.t += dt;
        if let Some(b) = self.bodies.iter().position(|b| {
            !(b.pos
                .iter()
                .chain(b.v.iter())
                .chain(b.w.iter())
                .all(|x| x.is_finite()))
        }) {
            return Err(BulletError::Diverged {
                t: self.t,
                body: self.body_names[b].clone(),
            });
        }
        Ok(())
    }
}

/// Per body into `placing`, the first joint (file order, breadth-first from the static
/// bodies) that connects it to a body already reached; `reached` marks the bodies reached.
fn spanning_tree(
    bodies: &[RigidBody],
    joints: &[WorldJoint],
    known: &[bool],
    placing: &mut [Option<usize>],
    reached: &mut [bool],
) {
    for ((p, r), b) in placing.iter_mut().zip(reached.iter_mut()).zip(bodies) {
        *p = None;
        *r = b.is_static();
    }
    let mut progress = true;
    while progress {
        progress = false;
        let placeable = |(j, joint): &(usize, &WorldJoint)| known[*j] && joint.frames().is_some();
        for (j, joint) in joints.iter().enumerate().filter(placeable) {
            let (a, b) = joint.bodies();
            let child = match (reached[a], reached[b]) {
                (true, false) => b,
                (false, true) => a,
                _ => continue,
            };
            reached[child] = true;
            placing[child] = Some(j);
            progress = true;
        }
    }
}

/// The order in which Bullet solves `n` joints of one island: `btDiscreteDynamicsWorld`
/// sorts its constraints by island with `btAlignedObjectArray::quickSort`, a Hoare
/// quicksort that is not stable, so constraints of equal island permute. This runs the same
/// partitioning with every key equal.
fn island_sort_order(n: usize) -> Vec<usize> {
    fn sort(v: &mut [usize], lo: isize, hi: isize) {
        let (mut i, mut j) = (lo, hi);
        // No element compares less than the pivot, so the scans never move.
        loop {
            if i <= j {
                v.swap(i as usize, j as usize);
                i += 1;
                j -= 1;
            }
            if i > j {
                break;
            }
        }
        if lo < j {
            sort(v, lo, j);
        }
        if i < hi {
            sort(v, i, hi);
        }
    }
    let mut v: Vec<usize> = (0..n).collect();
    if n > 1 {
        sort(&mut v, 0, n as isize - 1);
    }
    v
}

#[cfg(test)]
mod tests {
    use super::island_sort_order;

    /// Bullet's partition with all keys equal swaps the ends inwards, then recurses on both
    /// halves. Worked by hand for 7 constraints (the KUKA): the first pass reverses 0..6 and
    /// stops with i = 4, j = 2; the halves [6 5 4] and [2 1 0] are each reversed again.
    #[test]
    fn the_island_sort_permutes_equal_keys_as_hoare_partitioning() {
        assert_eq!(island_sort_order(1), vec![0]);
        assert_eq!(island_sort_order(2), vec![1, 0]);
        assert_eq!(island_sort_order(3), vec![2, 1, 0]);
        assert_eq!(island_sort_order(7), vec![4, 5, 6, 3, 0, 1, 2]);
    }
}
