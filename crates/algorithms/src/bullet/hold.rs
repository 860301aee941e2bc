//! The efforts that hold a robot still in AMBF's world: the fixed point of one step from
//! rest. With an unconverged solver the joints do not meet their rows exactly, so the pose
//! that stays put is not the exact one and its efforts are not `g(q)`. Unknowns: a small
//! pose change of every moving body (position and rotation vector, world axes) and the
//! driven joints' efforts; equations: one step from rest at that pose with those efforts
//! leaves every body's velocity zero, and the driven joints read their given positions.
//! Solved by Newton's method with a finite-difference Jacobian, started from the last call's
//! solution and reusing its factorisation while it converges, so a controller calling it
//! every step evaluates a step or two per call and allocates nothing.
use super::body::RigidBody;
use super::{BulletError, BulletWorld};
use crate::linalg::{lu_in_place, lu_solve};
use ambf_spatial::Vec3;
use nalgebra::{DMatrix, DVector, Rotation3};

/// The residual (m/s, rad/s, rad) below which a pose holds.
const TOLERANCE: f64 = 1e-13;
/// Where Newton's method stalls below this residual it has met round-off: the pose holds.
const ROUND_OFF: f64 = 1e-9;
/// Finite-difference steps: poses (m, rad) and efforts (N·m, N).
const POSE_STEP: f64 = 1e-7;
const EFFORT_STEP: f64 = 1e-3;
/// Newton steps per call before giving up.
const MAX_STEPS: usize = 30;
/// Step halvings tried when a full Newton step does not lower the residual.
const MAX_HALVINGS: usize = 8;

/// The state kept between calls.
#[derive(Clone, Debug)]
pub(crate) struct Hold {
    driven: Vec<usize>,
    moving: Vec<usize>,
    /// The unknowns: 6 per moving body, then one effort per driven joint.
    x: DVector<f64>,
    f: DVector<f64>,
    trial: DVector<f64>,
    step: DVector<f64>,
    f_trial: DVector<f64>,
    /// The finite-difference Jacobian, factorised in place; its row order; whether current.
    lu: DMatrix<f64>,
    perm: Vec<usize>,
    work: DVector<f64>,
    factored: bool,
    /// The poses the known joints give (before the unknown change).
    base: Vec<RigidBody>,
    angles: Vec<f64>,
    tau: Vec<f64>,
    efforts: Vec<f64>,
}

impl Hold {
    fn new(world: &BulletWorld, driven: &[usize]) -> Self {
        let moving: Vec<usize> = (0..world.bodies.len())
            .filter(|&i| !world.bodies[i].is_static())
            .collect();
        let n = 6 * moving.len() + driven.len();
        Hold {
            driven: driven.to_vec(),
            moving,
            x: DVector::zeros(n),
            f: DVector::zeros(n),
            trial: DVector::zeros(n),
            step: DVector::zeros(n),
            f_trial: DVector::zeros(n),
            lu: DMatrix::zeros(n, n),
            perm: vec![0; n],
            work: DVector::zeros(n),
            factored: false,
            base: world.bodies.clone(),
            angles: vec![0.0; world.joints.len()],
            tau: vec![0.0; world.joints.len()],
            efforts: vec![0.0; driven.len()],
        }
    }
}

/// Sets the world's bodies to `base` changed by the pose part of `x`, at rest.
fn apply_pose(bodies: &mut [RigidBody], base: &[RigidBody], moving: &[usize], x: &DVector<f64>) {
    bodies.clone_from_slice(base);
    for (k, &i) in moving.iter().enumerate() {
        let b = &mut bodies[i];
        b.pos += Vec3::new(x[6 * k], x[6 * k + 1], x[6 * k + 2]);
        let turn = Vec3::new(x[6 * k + 3], x[6 * k + 4], x[6 * k + 5]);
        b.rot = Rotation3::new(turn).into_inner() * b.rot;
        b.update_inertia_tensor();
    }
}

/// `f(x)`: the velocities after one step from rest at the pose of `x` with its efforts, and
/// the driven joints' angle errors.
fn residual(
    world: &mut BulletWorld,
    h: &mut Hold,
    q: &[f64],
    use_trial: bool,
) -> Result<(), BulletError> {
    let x = if use_trial { &h.trial } else { &h.x };
    apply_pose(&mut world.bodies, &h.base, &h.moving, x);
    world.current_positions(&mut h.angles);
    h.tau.fill(0.0);
    let nb = 6 * h.moving.len();
    for (k, &j) in h.driven.iter().enumerate() {
        h.tau[j] = x[nb + k];
    }
    world.step_with(&h.tau, false)?;
    let f = if use_trial { &mut h.f_trial } else { &mut h.f };
    for (k, &i) in h.moving.iter().enumerate() {
        let b = &world.bodies[i];
        for c in 0..3 {
            f[6 * k + c] = b.v[c];
            f[6 * k + 3 + c] = b.w[c];
        }
    }
    for (k, &j) in h.driven.iter().enumerate() {
        f[nb + k] = h.angles[j] - q[j];
    }
    Ok(())
}

/// The finite-difference Jacobian at `h.x` (whose residual is `h.f`), factorised.
fn refactor(world: &mut BulletWorld, h: &mut Hold, q: &[f64]) -> Result<(), BulletError> {
    let nb = 6 * h.moving.len();
    for c in 0..h.x.len() {
        let step = if c < nb { POSE_STEP } else { EFFORT_STEP };
        h.trial.copy_from(&h.x);
        h.trial[c] += step;
        residual(world, h, q, true)?;
        for r in 0..h.x.len() {
            h.lu[(r, c)] = (h.f_trial[r] - h.f[r]) / step;
        }
    }
    h.factored = lu_in_place(&mut h.lu, &mut h.perm);
    if !h.factored {
        return Err(BulletError::NoHold(
            "the driven joints do not determine the pose".into(),
        ));
    }
    Ok(())
}

impl BulletWorld {
    /// The efforts on the joints `driven` (file indices) that hold the robot still at the
    /// pose the `known` joints' positions `q` give ([`Self::set_configuration`]), in driven
    /// order. Leaves the world at rest in the holding pose (its time unchanged).
    pub fn hold_efforts(
        &mut self,
        q: &[f64],
        known: &[bool],
        driven: &[usize],
    ) -> Result<&[f64], BulletError> {
        if driven.iter().any(|&j| j >= self.joints.len()) {
            return Err(BulletError::NoHold(
                "a driven joint is not in the world".into(),
            ));
        }
        self.set_configuration(q, known)?;
        let mut h = match self.hold.take() {
            Some(h) if h.driven == driven => h,
            _ => Hold::new(self, driven),
        };
        h.base.clone_from_slice(&self.bodies);
        let t = self.t;
        let result = self.newton(&mut h, q);
        apply_pose(&mut self.bodies, &h.base, &h.moving, &h.x);
        self.t = t;
        let nb = 6 * h.moving.len();
        for (k, e) in h.efforts.iter_mut().enumerate() {
            *e = h.x[nb + k];
        }
        if result.is_err() {
            // Start the next call afresh.
            h.x.fill(0.0);
            h.factored = false;
        }
        self.report_current_positions();
        let h = self.hold.insert(h);
        result?;
        Ok(&h.efforts)
    }

    fn newton(&mut self, h: &mut Hold, q: &[f64]) -> Result<(), BulletError> {
        residual(self, h, q, false)?;
        let mut norm = h.f.amax();
        let mut fresh = false;
        for _ in 0..MAX_STEPS {
            if norm < TOLERANCE {
                return Ok(());
            }
            if !h.factored {
                refactor(self, h, q)?;
                fresh = true;
            }
            h.step.copy_from(&h.f);
            lu_solve(&h.lu, &h.perm, &mut h.step, &mut h.work);
            // x − α J⁻¹ f, halving α while the residual does not fall (a fresh Jacobian's
            // step need only lower it, a kept one's must halve it).
            let before = norm;
            let mut accepted = false;
            let mut alpha = 1.0;
            for _ in 0..MAX_HALVINGS {
                h.trial.copy_from(&h.x);
                h.trial.axpy(-alpha, &h.step, 1.0);
                residual(self, h, q, true)?;
                let trial_norm = h.f_trial.amax();
                let enough = if fresh { 1.0 - 1e-4 * alpha } else { 0.5 };
                if trial_norm < enough * norm {
                    std::mem::swap(&mut h.x, &mut h.trial);
                    std::mem::swap(&mut h.f, &mut h.f_trial);
                    norm = trial_norm;
                    accepted = true;
                    break;
                }
                if !fresh {
                    break;
                }
                alpha *= 0.5;
            }
            if norm > 0.5 * before {
                // Little or no progress: round-off reached, or a stale Jacobian.
                if norm < ROUND_OFF {
                    return Ok(());
                }
                if fresh && accepted {
                    continue;
                }
                if fresh {
                    return Err(BulletError::NoHold(format!(
                        "Newton's method stalled at a residual of {norm:.1e}"
                    )));
                }
                h.factored = false;
            }
        }
        if norm < ROUND_OFF {
            Ok(())
        } else {
            Err(BulletError::NoHold(format!(
                "no holding pose after {MAX_STEPS} Newton steps (residual {norm:.1e})"
            )))
        }
    }
}
