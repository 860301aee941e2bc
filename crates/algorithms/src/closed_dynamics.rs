//! Dynamics of closed-loop mechanisms in actuated coordinates (Featherstone 2008, §8.3, the
//! "tree + loop constraints" method with the velocity map G):
//!
//! `q̇ = G q̇_a`, `q̈ = G q̈_a + c` with `K_p c = −(K̇ q̇)` (prioritised as the closure),
//! `M_a = Gᵀ M G`, `τ_a = Gᵀ RNEA(q, q̇, q̈)`, and forward dynamics
//! `q̈_a = M_a⁻¹ (τ_a − Gᵀ RNEA(q, q̇, c))`. Call at closed configurations.
use crate::error::DynamicsError;
use crate::jacobian::frame_acceleration_bias;
use crate::loops::{columns, hierarchical_solve, loop_constraints, velocity_map, LoopData};
use crate::{crba, rnea, Data};
use ambf_model::{ClosureKind, Model};
use ambf_spatial::{Se3, Vec3};
use nalgebra::{DMatrix, DVector};

/// World position, orientation, velocity, angular velocity, classical acceleration at q̈ = 0
/// and angular acceleration at q̈ = 0 of a frame (after the bias pass in `data`).
struct FrameMotion {
    x: Se3,
    v: Vec3,
    w: Vec3,
    a: Vec3,
    alpha: Vec3,
}

fn frame_motion(data: &Data, link: usize, placement: &Se3) -> FrameMotion {
    if link == 0 {
        return FrameMotion {
            x: *placement,
            v: Vec3::zeros(),
            w: Vec3::zeros(),
            a: Vec3::zeros(),
            alpha: Vec3::zeros(),
        };
    }
    let v = placement.inv_act_motion(&data.v[link]);
    let a = placement.inv_act_motion(&data.a[link]);
    let x = data.o_m_i[link] * *placement;
    FrameMotion {
        v: x.rot * v.lin,
        w: x.rot * v.ang,
        a: x.rot * (a.lin + v.ang.cross(&v.lin)),
        alpha: x.rot * a.ang,
        x,
    }
}

/// K̇(q, q̇) q̇ of the primary and secondary rows (see [`loop_constraints`] for the rows), the
/// second time derivative of each row at q̈ = 0: for a row e·d with e fixed in A,
/// `ë·d + 2 ė·ḋ + e·d̈` with `ė = ω_A × e`, `ë = α_A × e + ω_A × (ω_A × e)`; for a hinge
/// axis row e·f (f = z_B) `ë·f + 2 ė·ḟ + e·f̈`; for the rotation rows
/// `ė·(ω_B − ω_A) + e·(α_B − α_A)`.
pub fn loop_bias(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    b1: &mut DVector<f64>,
    b2: &mut DVector<f64>,
) -> Result<(), DynamicsError> {
    frame_acceleration_bias(
        model,
        data,
        q,
        qd,
        0,
        &Se3::identity(),
        crate::ReferenceFrame::World,
    )?;
    let (mut r1, mut r2) = (0, 0);
    for l in &model.loops {
        let fa = frame_motion(data, l.parent_link, &l.frame_a);
        let fb = frame_motion(data, l.child_link, &l.frame_b);
        let d = fb.x.trans - fa.x.trans;
        let dd = fb.v - fa.v;
        let ddd = fb.a - fa.a;
        let body_row = |e: Vec3| {
            let ed = fa.w.cross(&e);
            let edd = fa.alpha.cross(&e) + fa.w.cross(&fa.w.cross(&e));
            edd.dot(&d) + 2.0 * ed.dot(&dd) + e.dot(&ddd)
        };
        let axis = |c: usize| fa.x.rot.column(c).into_owned();
        let (prim, sec): (Vec<Vec3>, Vec<Vec3>) = match l.kind {
            ClosureKind::Revolute | ClosureKind::Prismatic => {
                (vec![axis(0), axis(1)], vec![axis(2)])
            }
            ClosureKind::Fixed => (vec![axis(0), axis(1), axis(2)], vec![]),
            ClosureKind::Point => (vec![], vec![]),
        };
        for e in prim {
            b1[r1] = body_row(e);
            r1 += 1;
        }
        for e in sec {
            b2[r2] = body_row(e);
            r2 += 1;
        }
        match l.kind {
            ClosureKind::Point => {
                for c in 0..3 {
                    b2[r2] = ddd[c];
                    r2 += 1;
                }
            }
            ClosureKind::Revolute => {
                let f = fb.x.rot.column(2).into_owned();
                let fd = fb.w.cross(&f);
                let fdd = fb.alpha.cross(&f) + fb.w.cross(&fb.w.cross(&f));
                for c in 0..2 {
                    let e = axis(c);
                    let ed = fa.w.cross(&e);
                    let edd = fa.alpha.cross(&e) + fa.w.cross(&fa.w.cross(&e));
                    b2[r2] = edd.dot(&f) + 2.0 * ed.dot(&fd) + e.dot(&fdd);
                    r2 += 1;
                }
            }
            ClosureKind::Prismatic | ClosureKind::Fixed => {
                for c in 0..3 {
                    let e = axis(c);
                    b2[r2] = fa.w.cross(&e).dot(&(fb.w - fa.w)) + e.dot(&(fb.alpha - fa.alpha));
                    r2 += 1;
                }
            }
        }
    }
    Ok(())
}

/// Tree velocities and the acceleration offset of a closed motion: `q̇ = G q̇_a`, and `c` with
/// `q̈ = G q̈_a + c`. Leaves G in `ld.g_map`.
pub fn closed_motion(
    model: &Model,
    data: &mut Data,
    ld: &mut LoopData,
    q: &[f64],
    qd_a: &[f64],
) -> Result<(DVector<f64>, DVector<f64>), DynamicsError> {
    crate::error::check("qd_a", qd_a, ld.actuated.len())?;
    velocity_map(model, data, ld, q)?;
    let qd = &ld.g_map * DVector::from_column_slice(qd_a);
    let (mut b1, mut b2) = (
        DVector::zeros(ld.k_pos.nrows()),
        DVector::zeros(ld.k_rot.nrows()),
    );
    loop_bias(model, data, q, qd.as_slice(), &mut b1, &mut b2)?;
    loop_constraints(model, data, ld, q)?;
    let k1p = columns(&ld.k_pos, &ld.passive);
    let k2p = columns(&ld.k_rot, &ld.passive);
    let cp = hierarchical_solve(
        &k1p,
        &k2p,
        &DMatrix::from_column_slice(b1.len(), 1, (-b1).as_slice()),
        &DMatrix::from_column_slice(b2.len(), 1, (-b2).as_slice()),
    );
    let mut c = DVector::zeros(model.nv);
    for (r, &k) in ld.passive.iter().enumerate() {
        c[k] = cp[(r, 0)];
    }
    Ok((qd, c))
}

/// Joint-space inertia in actuated coordinates, `M_a = Gᵀ M G`.
pub fn closed_mass_matrix(
    model: &Model,
    data: &mut Data,
    ld: &mut LoopData,
    q: &[f64],
) -> Result<DMatrix<f64>, DynamicsError> {
    velocity_map(model, data, ld, q)?;
    let m = crba(model, data, q)?;
    Ok(ld.g_map.transpose() * m * &ld.g_map)
}

/// Inverse dynamics in actuated coordinates: the actuated efforts that produce the closed
/// motion (q̇_a, q̈_a) with the loops in equilibrium, `τ_a = Gᵀ RNEA(q, G q̇_a, G q̈_a + c)`.
pub fn closed_inverse_dynamics(
    model: &Model,
    data: &mut Data,
    ld: &mut LoopData,
    q: &[f64],
    qd_a: &[f64],
    qdd_a: &[f64],
) -> Result<DVector<f64>, DynamicsError> {
    crate::error::check("qdd_a", qdd_a, ld.actuated.len())?;
    let (qd, c) = closed_motion(model, data, ld, q, qd_a)?;
    let qdd = &ld.g_map * DVector::from_column_slice(qdd_a) + c;
    let tau = rnea(model, data, q, qd.as_slice(), qdd.as_slice())?;
    Ok(ld.g_map.transpose() * tau)
}

/// Forward dynamics in actuated coordinates: `q̈_a = M_a⁻¹ (τ_a − Gᵀ RNEA(q, q̇, c))`.
pub fn closed_forward_dynamics(
    model: &Model,
    data: &mut Data,
    ld: &mut LoopData,
    q: &[f64],
    qd_a: &[f64],
    tau_a: &[f64],
) -> Result<DVector<f64>, DynamicsError> {
    crate::error::check("tau_a", tau_a, ld.actuated.len())?;
    let (qd, c) = closed_motion(model, data, ld, q, qd_a)?;
    let bias = ld.g_map.transpose() * rnea(model, data, q, qd.as_slice(), c.as_slice())?;
    let ma = ld.g_map.transpose() * crba(model, data, q)? * &ld.g_map;
    let rhs = DVector::from_column_slice(tau_a) - bias;
    ma.cholesky()
        .map(|ch| ch.solve(&rhs))
        .ok_or(DynamicsError::NotPositiveDefinite)
}
