//! Bullet's point-to-point joint (`btPoint2PointConstraint`): three linear rows along the
//! world axes that bring the pivots together, `v_A + ω_A × r_A = v_B + ω_B × r_B`, with the
//! joint's ERP and CFM (AMBF sets both from the file: `joint erp`, `joint cfm`, 0.1 by
//! default, so AMBF's remote-centre p2p closures are soft).
use super::body::RigidBody;
use super::solver::{RowSpec, Solver};
use ambf_spatial::Vec3;

/// A ball joint between the COM frames of bodies `a` and `b` at the given pivots.
#[derive(Clone, Debug)]
pub(crate) struct P2p {
    pub a: usize,
    pub b: usize,
    /// The pivot in A's COM frame.
    pub pivot_a: Vec3,
    /// The pivot in B's COM frame.
    pub pivot_b: Vec3,
    pub erp: f64,
    pub cfm: f64,
}

impl P2p {
    /// Writes the three rows (`getInfo2NonVirtual`).
    pub fn add_rows(&self, bodies: &[RigidBody], solver: &mut Solver, dt: f64) {
        let (ba, bb) = (&bodies[self.a], &bodies[self.b]);
        let ra = ba.rot * self.pivot_a;
        let rb = bb.rot * self.pivot_b;
        let gap = (bb.pos + rb) - (ba.pos + ra);
        for j in 0..3 {
            let e = Vec3::ith(j, 1.0);
            // (ω × r)·e_j = (r × e_j)·ω
            let mut row = RowSpec::new(e, ra.cross(&e), -e, -rb.cross(&e));
            row.correction = self.erp / dt * gap[j];
            row.cfm = self.cfm;
            solver.add_row(bodies, self.a, self.b, row);
        }
    }
}
