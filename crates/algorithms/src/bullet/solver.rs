//! Bullet's sequential-impulse solver (`btSequentialImpulseConstraintSolver`, Bullet 2.88):
//! projected Gauss–Seidel over the constraint rows of one step, each row a velocity-level
//! equation `J₁·(v₁, ω₁) + J₂·(v₂, ω₂) = rhs` on two bodies' velocities with its impulse
//! bounded to `[lower, upper]`. Joint rows start every step from zero impulse (joints are not
//! warm-started) and are solved in a fixed order for a fixed number of iterations, so an
//! unconverged solve is part of the step's result.
use super::body::RigidBody;
use ambf_spatial::Vec3;

/// A row's Jacobian and bounds as a constraint writes it (`btConstraintInfo2`): `rhs` here is
/// the positional correction velocity (`erp/dt · error`) before the solver adds the velocity
/// error.
#[derive(Clone, Copy, Debug)]
pub(crate) struct RowSpec {
    /// The linear part on body A (`m_contactNormal1`).
    pub lin_a: Vec3,
    /// The angular part on body A (`m_relpos1CrossNormal`).
    pub ang_a: Vec3,
    /// The linear part on body B (`m_contactNormal2`).
    pub lin_b: Vec3,
    /// The angular part on body B (`m_relpos2CrossNormal`).
    pub ang_b: Vec3,
    /// `erp/dt · error` (m/s or rad/s).
    pub correction: f64,
    /// Constraint force mixing (0 for the joint rows AMBF builds, except softened ones).
    pub cfm: f64,
    /// Impulse bounds.
    pub lower: f64,
    /// See `lower`.
    pub upper: f64,
}

impl RowSpec {
    /// An unbounded row with no correction and no mixing.
    pub fn new(lin_a: Vec3, ang_a: Vec3, lin_b: Vec3, ang_b: Vec3) -> Self {
        RowSpec {
            lin_a,
            ang_a,
            lin_b,
            ang_b,
            correction: 0.0,
            cfm: 0.0,
            lower: f64::NEG_INFINITY,
            upper: f64::INFINITY,
        }
    }
}

/// A row ready to solve (`btSolverConstraint`).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Row {
    a: usize,
    b: usize,
    spec: RowSpec,
    /// `I⁻¹_A · ang_a` and `I⁻¹_B · ang_b` (world).
    inv_i_ang_a: Vec3,
    inv_i_ang_b: Vec3,
    /// `1 / (J M⁻¹ Jᵀ)`.
    jac_diag_inv: f64,
    /// The impulse that meets the row from the step's unconstrained velocities.
    rhs: f64,
    /// The row's force mixing, as the constraint wrote it (Bullet does not scale a joint row's).
    cfm: f64,
    applied: f64,
}

/// A body's velocities during the solve (`btSolverBody`): the damped velocities, the step's
/// external impulses per unit mass (forces, torques and the gyroscopic change) and the change
/// the rows have made so far.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct SolverBody {
    ext_v: Vec3,
    ext_w: Vec3,
    dv: Vec3,
    dw: Vec3,
}

/// The rows of one step and the bodies' solver state, kept between steps so that a step
/// allocates nothing once the first has sized them.
#[derive(Clone, Debug, Default)]
pub(crate) struct Solver {
    rows: Vec<Row>,
    bodies: Vec<SolverBody>,
}

impl Solver {
    /// Starts a step: the bodies' external impulses `F·dt/m` and `I⁻¹·τ·dt` plus the
    /// gyroscopic change of ω, and no rows.
    pub fn begin(&mut self, bodies: &[RigidBody], dt: f64) {
        self.rows.clear();
        self.bodies.clear();
        for b in bodies {
            let mut s = SolverBody::default();
            if !b.is_static() {
                s.ext_v = b.force * b.inv_mass * dt;
                s.ext_w = b.inv_inertia_world * b.torque * dt + b.gyroscopic_delta_omega(dt);
            }
            self.bodies.push(s);
        }
    }

    /// Adds a row between bodies `a` and `b` (`convertJoint`): its effective mass and the
    /// impulse that meets it from the damped velocities plus the external impulses.
    pub fn add_row(&mut self, bodies: &[RigidBody], a: usize, b: usize, spec: RowSpec) {
        let (ba, bb) = (&bodies[a], &bodies[b]);
        let inv_i_ang_a = ba.inv_inertia_world * spec.ang_a;
        let inv_i_ang_b = bb.inv_inertia_world * spec.ang_b;
        let sum = spec.lin_a.dot(&(spec.lin_a * ba.inv_mass))
            + spec.ang_a.dot(&inv_i_ang_a)
            + spec.lin_b.dot(&(spec.lin_b * bb.inv_mass))
            + spec.ang_b.dot(&inv_i_ang_b);
        let jac_diag_inv = if sum.abs() > f64::EPSILON {
            1.0 / sum
        } else {
            0.0
        };
        let (sa, sb) = (&self.bodies[a], &self.bodies[b]);
        let rel_vel = spec.lin_a.dot(&(ba.v + sa.ext_v))
            + spec.ang_a.dot(&(ba.w + sa.ext_w))
            + spec.lin_b.dot(&(bb.v + sb.ext_v))
            + spec.ang_b.dot(&(bb.w + sb.ext_w));
        self.rows.push(Row {
            a,
            b,
            spec,
            inv_i_ang_a,
            inv_i_ang_b,
            jac_diag_inv,
            rhs: (spec.correction - rel_vel) * jac_diag_inv,
            cfm: spec.cfm,
            applied: 0.0,
        });
    }

    /// `iterations` Gauss–Seidel sweeps over the rows in the order they were added, each row's
    /// accumulated impulse clamped to its bounds (`resolveSingleConstraintRowGeneric`).
    pub fn solve(&mut self, bodies: &[RigidBody], iterations: usize) {
        for _ in 0..iterations {
            let mut residual2 = 0.0f64;
            for row in self.rows.iter_mut() {
                let (sa, sb) = (&self.bodies[row.a], &self.bodies[row.b]);
                let s = &row.spec;
                let mut delta = row.rhs - row.applied * row.cfm;
                delta -= (s.lin_a.dot(&sa.dv) + s.ang_a.dot(&sa.dw)) * row.jac_diag_inv;
                delta -= (s.lin_b.dot(&sb.dv) + s.ang_b.dot(&sb.dw)) * row.jac_diag_inv;
                let sum = row.applied + delta;
                if sum < s.lower {
                    delta = s.lower - row.applied;
                    row.applied = s.lower;
                } else if sum > s.upper {
                    delta = s.upper - row.applied;
                    row.applied = s.upper;
                } else {
                    row.applied = sum;
                }
                let (ba, bb) = (&bodies[row.a], &bodies[row.b]);
                if !ba.is_static() {
                    let sa = &mut self.bodies[row.a];
                    sa.dv += s.lin_a * (ba.inv_mass * delta);
                    sa.dw += row.inv_i_ang_a * delta;
                }
                if !bb.is_static() {
                    let sb = &mut self.bodies[row.b];
                    sb.dv += s.lin_b * (bb.inv_mass * delta);
                    sb.dw += row.inv_i_ang_b * delta;
                }
                if row.jac_diag_inv != 0.0 {
                    residual2 = residual2.max((delta / row.jac_diag_inv).powi(2));
                }
            }
            // Bullet stops early only when no row changed (its residual threshold is 0).
            if residual2 <= 0.0 {
                break;
            }
        }
    }

    /// Ends the step: every moving body's velocity is its damped velocity plus the external
    /// impulses plus the rows' change.
    pub fn finish(&self, bodies: &mut [RigidBody]) {
        for (b, s) in bodies.iter_mut().zip(&self.bodies) {
            if !b.is_static() {
                b.v += s.ext_v + s.dv;
                b.w += s.ext_w + s.dw;
            }
        }
    }
}
