//! Dynamics of closed-loop mechanisms in actuated coordinates (Featherstone 2008, §8.3, the
//! "tree + loop constraints" method with the velocity map G):
//!
//! `q̇ = G q̇_a`, `q̈ = G q̈_a + c` with `K_p c = −(K̇ q̇)` (prioritised as the closure),
//! `M_a = Gᵀ M G`, `τ_a = Gᵀ RNEA(q, q̇, q̈)`, and forward dynamics
//! `q̈_a = M_a⁻¹ (τ_a − Gᵀ RNEA(q, q̇, c))`. Call at closed configurations.
use crate::error::DynamicsError;
use crate::jacobian::frame_acceleration_bias;
use crate::linalg::{cholesky_in_place, cholesky_solve};
use crate::loops::{pivot_axes, prepare, solve_closure, velocity_map, LoopData, LoopError};
use crate::{crba, rnea, Data};
use ambf_model::{ClosureKind, Model};
use ambf_spatial::{Se3, Vec3};
use nalgebra::{DMatrix, DVector, DVectorView};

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

/// K̇(q, q̇) q̇ of the primary and secondary rows (see [`crate::loop_constraints`] for the rows), the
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
        let axis = |c: usize| -> Vec3 { fa.x.rot.column(c).into_owned() };
        let (prim, sec) = pivot_axes(l.kind);
        for &c in prim {
            b1[r1] = body_row(axis(c));
            r1 += 1;
        }
        for &c in sec {
            b2[r2] = body_row(axis(c));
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
                let f: Vec3 = fb.x.rot.column(2).into_owned();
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

/// Tree velocities and the acceleration offset of a closed motion: `q̇ = G q̇_a` into
/// `ld.qd`, and `c` with `q̈ = G q̈_a + c`, `K_p c = −K̇ q̇` (prioritised), into `ld.c`.
pub fn closed_motion<'l>(
    model: &Model,
    data: &mut Data,
    ld: &'l mut LoopData,
    q: &[f64],
    qd_a: &[f64],
) -> Result<(&'l DVector<f64>, &'l DVector<f64>), DynamicsError> {
    crate::error::check("qd_a", qd_a, ld.actuated.len())?;
    prepare(model, data, ld, q)?;
    let qd_a = DVectorView::from_slice(qd_a, qd_a.len());
    ld.qd.gemv(1.0, &ld.g_map, &qd_a, 0.0);
    loop_bias(
        model,
        data,
        q,
        ld.qd.as_slice(),
        &mut ld.bias_pos,
        &mut ld.bias_rot,
    )?;
    for r in 0..ld.rhs1.len() {
        ld.rhs1[r] = -ld.bias_pos[r];
    }
    for r in 0..ld.rhs2.len() {
        ld.rhs2[r] = -ld.bias_rot[r];
    }
    let (r1, r2, x) = (&ld.rhs1, &ld.rhs2, &mut ld.x);
    ld.solver.solve(r1, r2, x);
    ld.c.fill(0.0);
    for (r, &k) in ld.passive.iter().enumerate() {
        ld.c[k] = ld.x[r];
    }
    Ok((&ld.qd, &ld.c))
}

/// Joint-space inertia in actuated coordinates, `M_a = Gᵀ M G`, into `ld.mass_actuated`.
pub fn closed_mass_matrix<'l>(
    model: &Model,
    data: &mut Data,
    ld: &'l mut LoopData,
    q: &[f64],
) -> Result<&'l DMatrix<f64>, DynamicsError> {
    prepare(model, data, ld, q)?;
    let m = crba(model, data, q)?;
    // By hand (nalgebra's dynamic gemm packs through allocated buffers), with G's actuated
    // rows the unit vectors: M G = M[:, a] + M[:, p] G_p, M_a = (MG)[a, :] + G_pᵀ (MG)[p, :].
    let (n, g) = (model.nv, &ld.g_map);
    let (act, pas) = (&ld.actuated, &ld.passive);
    let (ms, gs) = (m.as_slice(), g.as_slice());
    let mg = ld.mg.as_mut_slice();
    for (c, &a) in act.iter().enumerate() {
        let col = &mut mg[c * n..(c + 1) * n];
        col.copy_from_slice(&ms[a * n..(a + 1) * n]);
        for &p in pas {
            let gpc = gs[p + c * n];
            if gpc != 0.0 {
                for (o, mv) in col.iter_mut().zip(&ms[p * n..(p + 1) * n]) {
                    *o += mv * gpc;
                }
            }
        }
    }
    for c in 0..act.len() {
        let col = &mg[c * n..(c + 1) * n];
        for (r, &ar) in act.iter().enumerate().take(c + 1) {
            let mut v = col[ar];
            for &p in pas {
                v += gs[p + r * n] * col[p];
            }
            ld.mass_actuated[(r, c)] = v;
            ld.mass_actuated[(c, r)] = v;
        }
    }
    Ok(&ld.mass_actuated)
}

/// The tree motion of the closed motion (q̇_a, q̈_a): `q̇ = G q̇_a` into `ld.qd`,
/// `q̈ = G q̈_a + c` into `ld.qdd`.
fn closed_tree_motion(
    model: &Model,
    data: &mut Data,
    ld: &mut LoopData,
    q: &[f64],
    qd_a: &[f64],
    qdd_a: &[f64],
) -> Result<(), DynamicsError> {
    crate::error::check("qdd_a", qdd_a, ld.actuated.len())?;
    closed_motion(model, data, ld, q, qd_a)?;
    ld.qdd.copy_from(&ld.c);
    let qdd_a = DVectorView::from_slice(qdd_a, qdd_a.len());
    ld.qdd.gemv(1.0, &ld.g_map, &qdd_a, 1.0);
    Ok(())
}

/// The joint-torque regressor in actuated coordinates: `τ_a = Y_a π` with
/// `Y_a = Gᵀ Y(q, G q̇_a, G q̈_a + c)` (virtual work carries every link's parameters, the loop
/// links' included, to the actuated joints), into `ld.regressor_actuated` (n_a × 10 nv).
/// `Y_a π` is [`closed_inverse_dynamics`] for the model's π and for any other.
pub fn closed_torque_regressor<'l>(
    model: &Model,
    data: &mut Data,
    ld: &'l mut LoopData,
    q: &[f64],
    qd_a: &[f64],
    qdd_a: &[f64],
) -> Result<&'l DMatrix<f64>, DynamicsError> {
    closed_tree_motion(model, data, ld, q, qd_a, qdd_a)?;
    let y = crate::joint_torque_regressor(model, data, q, ld.qd.as_slice(), ld.qdd.as_slice())?;
    ld.regressor_actuated.gemm_tr(1.0, &ld.g_map, y, 0.0);
    Ok(&ld.regressor_actuated)
}

/// Inverse dynamics in actuated coordinates: the actuated efforts that produce the closed
/// motion (q̇_a, q̈_a) with the loops in equilibrium, `τ_a = Gᵀ RNEA(q, G q̇_a, G q̈_a + c)`,
/// into `ld.tau_actuated`.
pub fn closed_inverse_dynamics<'l>(
    model: &Model,
    data: &mut Data,
    ld: &'l mut LoopData,
    q: &[f64],
    qd_a: &[f64],
    qdd_a: &[f64],
) -> Result<&'l DVector<f64>, DynamicsError> {
    closed_tree_motion(model, data, ld, q, qd_a, qdd_a)?;
    let tau = rnea(model, data, q, ld.qd.as_slice(), ld.qdd.as_slice())?;
    ld.tau_actuated.gemv_tr(1.0, &ld.g_map, tau, 0.0);
    // Constraint forces: λ = Xᵀ RNEA_p for the closure's prioritised solve X, so that
    // K_aᵀ λ = −G_pᵀ RNEA_p and τ_a = RNEA_a − K_aᵀ λ.
    for (r, &k) in ld.passive.iter().enumerate() {
        ld.x[r] = tau[k];
    }
    let m1 = ld.rows().0;
    let (l1, l2) = ld.constraint_forces.as_mut_slice().split_at_mut(m1);
    ld.solver.solve_transpose(&mut ld.x, l1, l2);
    Ok(&ld.tau_actuated)
}

/// Forward dynamics in actuated coordinates, `q̈_a = M_a⁻¹ (τ_a − h_a)` with
/// `h_a = Gᵀ RNEA(q, q̇, c)` (Cholesky), into `ld.qdd_actuated`.
pub fn closed_forward_dynamics<'l>(
    model: &Model,
    data: &mut Data,
    ld: &'l mut LoopData,
    q: &[f64],
    qd_a: &[f64],
    tau_a: &[f64],
) -> Result<&'l DVector<f64>, DynamicsError> {
    crate::error::check("tau_a", tau_a, ld.actuated.len())?;
    closed_motion(model, data, ld, q, qd_a)?;
    let h = rnea(model, data, q, ld.qd.as_slice(), ld.c.as_slice())?;
    ld.bias_actuated.gemv_tr(1.0, &ld.g_map, h, 0.0);
    closed_mass_matrix(model, data, ld, q)?;
    ld.chol.copy_from(&ld.mass_actuated);
    if !cholesky_in_place(&mut ld.chol) {
        return Err(DynamicsError::NotPositiveDefinite);
    }
    for (k, t) in tau_a.iter().enumerate() {
        ld.qdd_actuated[k] = t - ld.bias_actuated[k];
    }
    cholesky_solve(&ld.chol, &mut ld.qdd_actuated);
    Ok(&ld.qdd_actuated)
}

/// A closed mechanism's tree state from its actuated coordinates (what a robot link measures:
/// AMBF does not publish the passive joints): the passive entries of `q` — their values are
/// the closure's starting guess — solved from the loop closure, and the passive entries of
/// `qd` from `q̇ = G q̇_a` (the actuated rows of G are the identity, so the actuated entries of
/// `q` and `qd` are kept). Allocation-free.
pub fn close_state(
    model: &Model,
    data: &mut Data,
    ld: &mut LoopData,
    q: &mut [f64],
    qd: &mut [f64],
    tol: f64,
    max_iter: usize,
) -> Result<(), LoopError> {
    crate::error::check("qd", qd, model.nv)?;
    solve_closure(model, data, ld, q, tol, max_iter)?;
    velocity_map(model, data, ld, q)?;
    let g = &ld.g_map;
    for &k in &ld.passive {
        qd[k] = ld
            .actuated
            .iter()
            .enumerate()
            .map(|(c, &a)| g[(k, c)] * qd[a])
            .sum();
    }
    Ok(())
}
