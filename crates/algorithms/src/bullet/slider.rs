//! Bullet's slider (`btSliderConstraint` as AMBF builds it: frames A and B given, linear
//! reference frame A, the frame-offset formulation, AMBF's limits, the angular limits at
//! Bullet's default [0, 0], the global ERP 0.2 on every row — AMBF's `joint erp` does not
//! reach a slider — and no CFM unless powered).
//!
//! Rows, with `trA = T_A·F_A`, `trB = T_B·F_B` and the weights of the hinge
//! (`hinge.rs`): the axis `a = normalise(f_A·x_A + f_B·x_B)` (the frames' x columns);
//! two angular rows along Bullet's plane space of `a`, correction `erp/dt·(x_A × x_B)`; two
//! linear rows along `p` (the weighted direction from the axis to the COMs) and `q = a × p`
//! at lever arms moved onto the axis, correction `erp/dt·(trB.origin − trA.origin)`; beyond a
//! linear limit a row along `a` that only pushes back; and, whenever B has turned about the
//! axis relative to A (its angular limits are [0, 0]), an angular row along `a` correcting
//! the turn.
use super::body::RigidBody;
use super::frame_offset::{lever_arms, world_frame, LeverArms, Weights};
use super::solver::{RowSpec, Solver};
use ambf_spatial::{Mat3, Se3, Vec3};

/// A slider between the COM frames of bodies `a` (parent) and `b` (child).
#[derive(Clone, Debug)]
pub(crate) struct Slider {
    pub a: usize,
    pub b: usize,
    /// Frame A in A's COM frame; its x axis is the slider axis.
    pub frame_a: Se3,
    /// Frame B in B's COM frame.
    pub frame_b: Se3,
    /// `(lower, upper)`; Bullet's "free" `(1, −1)` without limits.
    pub limits: (f64, f64),
    /// The position Bullet computed when it last wrote the rows (`m_linPos`, what AMBF
    /// publishes: the position at the start of the last step).
    pub reported: f64,
}

/// Bullet's global ERP (`btContactSolverInfo::m_erp`), the one a slider's rows use.
const GLOBAL_ERP: f64 = 0.2;

/// Two unit vectors completing `n` (`btPlaneSpace1`).
fn plane_space(n: &Vec3) -> (Vec3, Vec3) {
    if n.z.abs() > std::f64::consts::FRAC_1_SQRT_2 {
        let a = n.y * n.y + n.z * n.z;
        let k = 1.0 / a.sqrt();
        let p = Vec3::new(0.0, -n.z * k, n.y * k);
        (p, Vec3::new(a * k, -n.x * p.z, n.x * p.y))
    } else {
        let a = n.x * n.x + n.y * n.y;
        let k = 1.0 / a.sqrt();
        let p = Vec3::new(-n.y * k, n.x * k, 0.0);
        (p, Vec3::new(-n.z * p.y, n.z * p.x, a * k))
    }
}

impl Slider {
    /// A slider with AMBF's limits, if any.
    pub fn new(a: usize, b: usize, frame_a: Se3, frame_b: Se3, limits: Option<(f64, f64)>) -> Self {
        Slider {
            a,
            b,
            frame_a,
            frame_b,
            limits: limits.unwrap_or((1.0, -1.0)),
            reported: 0.0,
        }
    }

    fn world_frames(&self, bodies: &[RigidBody]) -> ((Mat3, Vec3), (Mat3, Vec3)) {
        (
            world_frame(&bodies[self.a], &self.frame_a),
            world_frame(&bodies[self.b], &self.frame_b),
        )
    }

    /// The slider's position now: frame B's origin from frame A's along A's x axis.
    pub fn position(&self, bodies: &[RigidBody]) -> f64 {
        let ((ra, oa), (_, ob)) = self.world_frames(bodies);
        (ob - oa).dot(&ra.column(0))
    }

    /// Writes the slider's rows (`getInfo1` then `getInfo2NonVirtual`) and records the
    /// position Bullet reports until the next step; `limits`: with the linear limit row.
    pub fn add_rows(&mut self, bodies: &[RigidBody], solver: &mut Solver, dt: f64, limits: bool) {
        let ((ra, oa), (rb, ob)) = self.world_frames(bodies);
        let (ba, bb) = (&bodies[self.a], &bodies[self.b]);
        let lin_pos = (ob - oa).dot(&ra.column(0));
        self.reported = lin_pos;
        let (lower, upper) = if limits { self.limits } else { (1.0, -1.0) };
        // testLinLimits: the overshoot past a limit, 0 inside.
        let lin_depth = if lower <= upper && lin_pos > upper {
            Some(lin_pos - upper)
        } else if lower <= upper && lin_pos < lower {
            Some(lin_pos - lower)
        } else {
            None
        };
        // testAngLimits with Bullet's default limits [0, 0]: any turn of B about the axis.
        let y_b = rb.column(1);
        let rot = y_b.dot(&ra.column(2)).atan2(y_b.dot(&ra.column(1)));
        let ang_depth = (rot != 0.0).then_some(rot);

        let ofs = ob - oa;
        let w = Weights::of(ba, bb);
        let ax_a: Vec3 = ra.column(0).into_owned();
        let ax_b: Vec3 = rb.column(0).into_owned();
        let ax = (ax_a * w.a + ax_b * w.b).normalize();
        let k = GLOBAL_ERP / dt;

        let (p, q) = plane_space(&ax);
        let u = ax_a.cross(&ax_b);
        for dir in [p, q] {
            let mut row = RowSpec::new(Vec3::zeros(), dir, Vec3::zeros(), -dir);
            row.correction = k * u.dot(&dir);
            solver.add_row(bodies, self.a, self.b, row);
        }

        let slide = lin_pos - lin_depth.unwrap_or(0.0);
        let fallback = ra.column(1).into_owned();
        let LeverArms { rel_a, rel_b, p, q } =
            lever_arms(ba, bb, &oa, &ob, &ax, &w, slide, fallback);
        let (sa, sb) = if w.has_static && ang_depth.is_some() {
            (w.a, w.b)
        } else {
            (1.0, 1.0)
        };
        for (dir, sa, sb) in [(p, 1.0, 1.0), (q, sa, sb)] {
            let mut row =
                RowSpec::new(dir, rel_a.cross(&dir) * sa, -dir, -(rel_b.cross(&dir) * sb));
            row.correction = k * dir.dot(&ofs);
            solver.add_row(bodies, self.a, self.b, row);
        }

        if let Some(depth) = lin_depth {
            let (ang_a, ang_b) = if w.has_static {
                (Vec3::zeros(), Vec3::zeros())
            } else {
                (rel_a.cross(&ax), -rel_b.cross(&ax))
            };
            let mut row = RowSpec::new(ax, ang_a, -ax, ang_b);
            row.correction = k * depth;
            if lower == upper {
                // both stops at once: unbounded
            } else if depth > 0.0 {
                row.lower = 0.0;
            } else {
                row.upper = 0.0;
            }
            solver.add_row(bodies, self.a, self.b, row);
        }
        if let Some(depth) = ang_depth {
            // lower = upper = 0: an unbounded row.
            let mut row = RowSpec::new(Vec3::zeros(), ax, Vec3::zeros(), -ax);
            row.correction = k * depth;
            solver.add_row(bodies, self.a, self.b, row);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::plane_space;
    use ambf_spatial::Vec3;

    #[test]
    fn the_plane_space_completes_an_orthonormal_right_handed_frame() {
        for n in [
            Vec3::new(0.1, 0.2, 0.97),
            Vec3::new(0.8, -0.6, 0.0),
            Vec3::new(-0.3, 0.1, -0.9),
        ] {
            let n = n.normalize();
            let (p, q) = plane_space(&n);
            assert!(p.dot(&n).abs() < 1e-15 && q.dot(&n).abs() < 1e-15 && p.dot(&q).abs() < 1e-15);
            assert!((p.norm() - 1.0).abs() < 1e-15 && (n.cross(&p) - q).norm() < 1e-15);
        }
    }
}
