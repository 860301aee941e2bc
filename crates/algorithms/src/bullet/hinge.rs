//! Bullet's hinge (`btHingeConstraint` as AMBF builds it: frames A and B given, reference
//! frame A, the frame-offset formulation, a limit row only beyond a limit).
//!
//! Rows, with `trA = T_A·F_A`, `trB = T_B·F_B` in the world and the weights
//! `f_A = m_B⁻¹/(m_A⁻¹ + m_B⁻¹)`, `f_B = 1 − f_A`:
//! - the axis `a = normalise(f_A·z_A + f_B·z_B)` (the frames' z columns);
//! - three linear rows along `p`, `q = a × p` and `a`, where `p` is the weighted direction from
//!   the axis to the two COMs, each at the lever arms `r_A`, `r_B` Bullet moves onto the
//!   axis; their correction is `erp/dt · (trB.origin − trA.origin)` along the row;
//! - two angular rows along `p` and `q`, correction `erp/dt · (z_A × z_B)` along them;
//! - beyond a limit, an angular row along `a` that only pushes back (impulse ≥ 0 at the lower
//!   stop, ≤ 0 at the upper), correction `0.3 · erp/dt · overshoot`, or the bounce
//!   `−relative speed` if that is larger.
//!
//! Where one body is static the third linear row, and at a limit the second, act on the
//! moving body's rotation scaled by its weight (Bullet's rule for a stiffer attachment to a
//! static body).
use super::body::RigidBody;
use super::frame_offset::{lever_arms, world_frame, LeverArms, Weights};
use super::solver::{RowSpec, Solver};
use ambf_spatial::{Mat3, Se3, Vec3};

/// The limit's bias factor and relaxation (`btHingeConstraint::setLimit` defaults).
const LIMIT_BIAS: f64 = 0.3;
const LIMIT_RELAXATION: f64 = 1.0;

/// A hinge between the COM frames of bodies `a` (parent) and `b` (child).
#[derive(Clone, Debug)]
pub(crate) struct Hinge {
    pub a: usize,
    pub b: usize,
    /// Frame A in A's COM frame; its z axis is the hinge axis.
    pub frame_a: Se3,
    /// Frame B in B's COM frame.
    pub frame_b: Se3,
    /// The joint's Baumgarte factor (`joint erp`).
    pub erp: f64,
    /// `(center, half range)` of the limits (`btAngularLimit`), if any.
    pub limit: Option<(f64, f64)>,
}

/// `atan2`-style wrap of an angle to (−π, π] (`btNormalizeAngle`).
fn normalize_angle(a: f64) -> f64 {
    use std::f64::consts::PI;
    let a = a % (2.0 * PI);
    if a < -PI {
        a + 2.0 * PI
    } else if a > PI {
        a - 2.0 * PI
    } else {
        a
    }
}

impl Hinge {
    /// A hinge with limits `(low, high)` as `btAngularLimit::set` stores them.
    pub fn new(
        a: usize,
        b: usize,
        frame_a: Se3,
        frame_b: Se3,
        erp: f64,
        limits: Option<(f64, f64)>,
    ) -> Self {
        let limit = limits.map(|(low, high)| {
            let half = (high - low) / 2.0;
            (normalize_angle(low + half), half)
        });
        Hinge {
            a,
            b,
            frame_a,
            frame_b,
            erp,
            limit,
        }
    }

    fn world_frames(&self, bodies: &[RigidBody]) -> ((Mat3, Vec3), (Mat3, Vec3)) {
        (
            world_frame(&bodies[self.a], &self.frame_a),
            world_frame(&bodies[self.b], &self.frame_b),
        )
    }

    /// The joint angle: `−atan2(y_B·x_A, y_B·y_A)` of the frames in the world
    /// (`btHingeConstraint::getHingeAngle`, reference frame A), which is +φ when
    /// `W_B = W_A·Rz(φ)`.
    pub fn angle(&self, bodies: &[RigidBody]) -> f64 {
        let ((ra, _), (rb, _)) = self.world_frames(bodies);
        let swing = rb.column(1);
        -swing.dot(&ra.column(0)).atan2(swing.dot(&ra.column(1)))
    }

    /// The overshoot past a limit, signed towards the allowed range (`btAngularLimit::test`
    /// with Bullet's sign for reference frame A), or `None` inside the range.
    fn limit_error(&self, bodies: &[RigidBody]) -> Option<f64> {
        let (center, half) = self.limit?;
        if half < 0.0 {
            return None;
        }
        let deviation = normalize_angle(self.angle(bodies) - center);
        let correction = if deviation < -half {
            -(deviation + half)
        } else if deviation > half {
            half - deviation
        } else {
            return None;
        };
        Some(-correction)
    }

    /// Writes the hinge's rows (`getInfo2InternalUsingFrameOffset`); `limits`: with the limit
    /// row (else as if the hinge had no limits).
    pub fn add_rows(&self, bodies: &[RigidBody], solver: &mut Solver, dt: f64, limits: bool) {
        let ((ra, oa), (rb, ob)) = self.world_frames(bodies);
        let (ba, bb) = (&bodies[self.a], &bodies[self.b]);
        let ofs = ob - oa;
        let mut w = Weights::of(ba, bb);
        let ax_a: Vec3 = ra.column(2).into_owned();
        let ax_b: Vec3 = rb.column(2).into_owned();
        let mut ax = ax_a * w.a + ax_b * w.b;
        if ax.norm_squared() < f64::EPSILON {
            (w.a, w.b) = (0.0, 1.0);
            ax = ax_a * w.a + ax_b * w.b;
        }
        let ax = ax.normalize();
        let fallback = ra.column(1).into_owned();
        let LeverArms { rel_a, rel_b, p, q } = lever_arms(ba, bb, &oa, &ob, &ax, &w, 0.0, fallback);
        let limit = if limits {
            self.limit_error(bodies)
        } else {
            None
        };
        let k = self.erp / dt;

        let linear = |dir: Vec3, scale_a: f64, scale_b: f64| {
            let mut row = RowSpec::new(
                dir,
                rel_a.cross(&dir) * scale_a,
                -dir,
                -(rel_b.cross(&dir) * scale_b),
            );
            row.correction = k * dir.dot(&ofs);
            row
        };
        let (sa, sb) = if w.has_static { (w.a, w.b) } else { (1.0, 1.0) };
        let (sa_q, sb_q) = if w.has_static && limit.is_some() {
            (w.a, w.b)
        } else {
            (1.0, 1.0)
        };
        solver.add_row(bodies, self.a, self.b, linear(p, 1.0, 1.0));
        solver.add_row(bodies, self.a, self.b, linear(q, sa_q, sb_q));
        solver.add_row(bodies, self.a, self.b, linear(ax, sa, sb));

        let u = ax_a.cross(&ax_b);
        for dir in [p, q] {
            let mut row = RowSpec::new(Vec3::zeros(), dir, Vec3::zeros(), -dir);
            row.correction = k * u.dot(&dir);
            solver.add_row(bodies, self.a, self.b, row);
        }

        if let Some(err) = limit {
            let mut row = RowSpec::new(Vec3::zeros(), ax, Vec3::zeros(), -ax);
            let low = err > 0.0;
            let mut c = k * err;
            let vel = ba.w.dot(&ax) - bb.w.dot(&ax);
            if LIMIT_RELAXATION > 0.0 {
                let bounce = -LIMIT_RELAXATION * vel;
                if (low && vel < 0.0 && bounce > c) || (!low && vel > 0.0 && bounce < c) {
                    c = bounce;
                }
            }
            row.correction = c * LIMIT_BIAS;
            if low {
                row.lower = 0.0;
            } else {
                row.upper = 0.0;
            }
            solver.add_row(bodies, self.a, self.b, row);
        }
    }
}
