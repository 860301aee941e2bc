//! Closed loops as constraints on the tree coordinates (Featherstone 2008, ch. 8): each loop
//! closure gives residual rows φ(q) and their Jacobian K = ∂φ/∂q, in two priority levels.
//! The primary rows are the pivot coincidence across the joint's own axis (a hinge's pivots
//! must meet in the plane normal to its axis; a slider's across its slide; a fixed joint's in
//! all three directions). The secondary rows — the pivot offset along a hinge axis, the axis
//! alignment, the orientation of sliders and fixed joints, and p2p pivots — act only in the
//! null space of the primary rows (least squares). A planar loop (2 independent rows of a
//! hinge's 5) thus closes exactly in its plane, the slightly inconsistent axes of real files
//! (the MTM's differ by ~6 mrad) cannot lock it, and a redundant p2p (the PSM's and ECM's RCM
//! point, implied by their parallelograms) is satisfied as far as the file allows; what
//! cannot be satisfied is reported as the secondary residual.
//!
//! With the actuated coordinates q_a (the ADF's non-passive tree joints by default) and the
//! passive q_p, the closure solves q_p from q_a; the velocity map is `q̇ = G q̇_a`,
//! `G = [1; −K_p⁺ K_a]` (rows in model order), and the actuated gravity torques are
//! `u_g = Gᵀ g_tree(q)` (virtual work).
use crate::error::DynamicsError;
use crate::jacobian::{frame_jacobian_from_kinematics, ReferenceFrame};
use crate::kinematics::forward_kinematics;
use crate::{gravity, Data};
use ambf_model::{ClosureKind, Model};
use ambf_spatial::Vec3;
use nalgebra::{DMatrix, DVector};

/// The workspace of the loop algorithms for one model.
#[derive(Clone, Debug)]
pub struct LoopData {
    /// Coordinates held fixed by the closure (actuated) and solved for (passive).
    pub actuated: Vec<usize>,
    pub passive: Vec<usize>,
    /// Primary rows: residual and Jacobian (m₁ × n).
    pub phi_pos: DVector<f64>,
    pub k_pos: DMatrix<f64>,
    /// Secondary rows (m₂ × n).
    pub phi_rot: DVector<f64>,
    pub k_rot: DMatrix<f64>,
    /// Velocity map G (n × n_a) and the actuated gravity torques from the last calls.
    pub g_map: DMatrix<f64>,
    pub gravity_actuated: DVector<f64>,
}

/// Rows per closure: (primary, secondary).
fn rows(kind: ClosureKind) -> (usize, usize) {
    match kind {
        ClosureKind::Point => (0, 3),
        ClosureKind::Revolute => (2, 3),
        ClosureKind::Prismatic => (2, 3),
        ClosureKind::Fixed => (3, 3),
    }
}

/// Outcome of the position-level closure.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClosureReport {
    pub iterations: usize,
    /// Largest primary residual (m) after solving.
    pub pivot_residual: f64,
    /// Largest secondary residual (m or rad) after solving: what the file's geometry does not
    /// allow to close (inconsistent axes, a redundant p2p off its place).
    pub secondary_residual: f64,
}

#[derive(Debug, Clone, PartialEq)]
pub enum LoopError {
    Dynamics(DynamicsError),
    /// Newton did not close the loops: the start is too far, or the loop cannot close.
    NotClosed {
        iterations: usize,
        pivot_residual: f64,
    },
    /// A coordinate index in the actuated set is out of range or repeated.
    BadActuation(String),
}

impl From<DynamicsError> for LoopError {
    fn from(e: DynamicsError) -> Self {
        Self::Dynamics(e)
    }
}

impl std::fmt::Display for LoopError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Dynamics(e) => write!(f, "{e}"),
            Self::NotClosed { iterations, pivot_residual } => write!(
                f,
                "the loops did not close: pivot residual {pivot_residual:.3e} m after {iterations} iterations (start too far from a closed configuration, or the loop cannot close)"
            ),
            Self::BadActuation(m) => write!(f, "{m}"),
        }
    }
}

impl std::error::Error for LoopError {}

impl LoopData {
    /// Workspace with the ADF's non-passive tree joints as the actuated coordinates.
    pub fn new(model: &Model) -> Self {
        let actuated: Vec<usize> = (0..model.nv)
            .filter(|&k| !model.joints[k + 1].passive)
            .collect();
        Self::with_actuated(model, &actuated)
            .unwrap_or_else(|_| Self::with_actuated(model, &[]).expect("empty set is valid"))
    }

    /// Workspace with an explicit actuated set (coordinate indices).
    pub fn with_actuated(model: &Model, actuated: &[usize]) -> Result<Self, LoopError> {
        let n = model.nv;
        let mut seen = vec![false; n];
        for &k in actuated {
            if k >= n || seen[k] {
                return Err(LoopError::BadActuation(format!(
                    "actuated coordinate {k} is out of range or repeated"
                )));
            }
            seen[k] = true;
        }
        let passive: Vec<usize> = (0..n).filter(|k| !seen[*k]).collect();
        let (m1, m2) = model
            .loops
            .iter()
            .map(|l| rows(l.kind))
            .fold((0, 0), |a, r| (a.0 + r.0, a.1 + r.1));
        Ok(Self {
            actuated: actuated.to_vec(),
            passive,
            phi_pos: DVector::zeros(m1),
            k_pos: DMatrix::zeros(m1, n),
            phi_rot: DVector::zeros(m2),
            k_rot: DMatrix::zeros(m2, n),
            g_map: DMatrix::zeros(n, actuated.len()),
            gravity_actuated: DVector::zeros(actuated.len()),
        })
    }
}

/// φ(q) and K(q) of every closure into `ld`, with d = p_B − p_A and frame A's axes
/// (x_A, y_A, z_A): primary rows `x_A·d`, `y_A·d` (hinge, slider) or `d` (fixed); secondary
/// rows `z_A·d`, `x_A·z_B`, `y_A·z_B` (hinge), the rotation vector of `R_Aᵀ R_B` (slider,
/// fixed) or `d` (p2p). Exact derivatives: d/dt(e·d) = eᵀ(v_B − v_A) + (e × d)ᵀ ω_A for e
/// fixed in A; d/dt(x_A·z_B) = (z_B × x_A)ᵀ(ω_B − ω_A); the rotation vector's derivative at
/// the closed configuration is `R_Aᵀ(ω_B − ω_A)`.
pub fn loop_constraints(
    model: &Model,
    data: &mut Data,
    ld: &mut LoopData,
    q: &[f64],
) -> Result<(), DynamicsError> {
    forward_kinematics(model, data, q)?;
    let n = model.nv;
    let (mut r1, mut r2) = (0, 0);
    for l in &model.loops {
        let a = data.o_m_i[l.parent_link] * l.frame_a;
        let b = data.o_m_i[l.child_link] * l.frame_b;
        let jacobian = |data: &mut Data,
                        link: usize,
                        placement|
         -> Result<nalgebra::Matrix6xX<f64>, DynamicsError> {
            if link == 0 {
                return Ok(nalgebra::Matrix6xX::zeros(n));
            }
            Ok(frame_jacobian_from_kinematics(
                model,
                data,
                link,
                placement,
                ReferenceFrame::LocalWorldAligned,
            )?
            .clone())
        };
        let ja = jacobian(data, l.parent_link, &l.frame_a)?;
        let jb = jacobian(data, l.child_link, &l.frame_b)?;
        let d = b.trans - a.trans;
        let axis = |c: usize| a.rot.column(c).into_owned();
        let zb = b.rot.column(2).into_owned();
        let lin =
            |j: &nalgebra::Matrix6xX<f64>, k: usize| Vec3::new(j[(0, k)], j[(1, k)], j[(2, k)]);
        let ang =
            |j: &nalgebra::Matrix6xX<f64>, k: usize| Vec3::new(j[(3, k)], j[(4, k)], j[(5, k)]);
        // A pivot row along e (fixed in frame A): value e·d, derivative row.
        let pivot_row = |e: &Vec3, phi: &mut f64, row: &mut dyn FnMut(usize, f64)| {
            *phi = e.dot(&d);
            let exd = e.cross(&d);
            for k in 0..n {
                row(
                    k,
                    e.dot(&(lin(&jb, k) - lin(&ja, k))) + exd.dot(&ang(&ja, k)),
                );
            }
        };
        let world = [Vec3::x(), Vec3::y(), Vec3::z()];
        let (prim, sec): (Vec<Vec3>, Vec<Vec3>) = match l.kind {
            ClosureKind::Revolute | ClosureKind::Prismatic => {
                (vec![axis(0), axis(1)], vec![axis(2)])
            }
            ClosureKind::Fixed => (vec![axis(0), axis(1), axis(2)], vec![]),
            ClosureKind::Point => (vec![], world.to_vec()),
        };
        for e in &prim {
            let mut phi = 0.0;
            pivot_row(e, &mut phi, &mut |k, v| ld.k_pos[(r1, k)] = v);
            ld.phi_pos[r1] = phi;
            r1 += 1;
        }
        for e in &sec {
            // p2p pivots are world-axis rows: e fixed in the world, no ω_A term.
            let mut phi = 0.0;
            if l.kind == ClosureKind::Point {
                phi = e.dot(&d);
                for k in 0..n {
                    ld.k_rot[(r2, k)] = e.dot(&(lin(&jb, k) - lin(&ja, k)));
                }
            } else {
                pivot_row(e, &mut phi, &mut |k, v| ld.k_rot[(r2, k)] = v);
            }
            ld.phi_rot[r2] = phi;
            r2 += 1;
        }
        match l.kind {
            ClosureKind::Point => {}
            ClosureKind::Revolute => {
                for c in 0..2 {
                    let e = axis(c);
                    ld.phi_rot[r2] = e.dot(&zb);
                    let nrm = zb.cross(&e);
                    for k in 0..n {
                        ld.k_rot[(r2, k)] = nrm.dot(&(ang(&jb, k) - ang(&ja, k)));
                    }
                    r2 += 1;
                }
            }
            ClosureKind::Prismatic | ClosureKind::Fixed => {
                let rel = a.rot.transpose() * b.rot;
                let w = Vec3::new(
                    rel[(2, 1)] - rel[(1, 2)],
                    rel[(0, 2)] - rel[(2, 0)],
                    rel[(1, 0)] - rel[(0, 1)],
                ) * 0.5;
                for c in 0..3 {
                    ld.phi_rot[r2] = w[c];
                    let e = axis(c);
                    for k in 0..n {
                        ld.k_rot[(r2, k)] = e.dot(&(ang(&jb, k) - ang(&ja, k)));
                    }
                    r2 += 1;
                }
            }
        }
    }
    Ok(())
}

/// Pseudo-inverse by SVD (rank-revealing): singular values below `1e-9 · scale` are dropped,
/// with `scale` the size of the matrix the rows come from (so that a projected block that is
/// numerically zero stays zero instead of having its round-off inverted).
fn pinv(a: &DMatrix<f64>, scale: f64) -> DMatrix<f64> {
    if a.nrows() == 0 || a.ncols() == 0 {
        return DMatrix::zeros(a.ncols(), a.nrows());
    }
    let svd = a.clone().svd(true, true);
    svd.pseudo_inverse(1e-9 * scale.max(1e-300))
        .unwrap_or_else(|_| DMatrix::zeros(a.ncols(), a.nrows()))
}

/// Largest singular value (0 for an empty matrix).
fn norm2(a: &DMatrix<f64>) -> f64 {
    if a.nrows() == 0 || a.ncols() == 0 {
        return 0.0;
    }
    a.clone().svd(false, false).singular_values.max()
}

/// Columns of `k` for the coordinates in `cols`.
pub(crate) fn columns(k: &DMatrix<f64>, cols: &[usize]) -> DMatrix<f64> {
    DMatrix::from_fn(k.nrows(), cols.len(), |r, c| k[(r, cols[c])])
}

/// The prioritised least-squares solution of `K₁ x = r₁` (first) and `K₂ x = r₂` (in the
/// null space of the first): `x₁ = K₁⁺ r₁`, `x = x₁ + N₁ (K₂ N₁)⁺ (r₂ − K₂ x₁)`,
/// `N₁ = 1 − K₁⁺ K₁` (K restricted to the passive columns). `r₁`, `r₂` may have several
/// columns.
pub(crate) fn hierarchical_solve(
    k1: &DMatrix<f64>,
    k2: &DMatrix<f64>,
    r1: &DMatrix<f64>,
    r2: &DMatrix<f64>,
) -> DMatrix<f64> {
    let k1p = pinv(k1, norm2(k1));
    let x1 = &k1p * r1;
    let np = k1.ncols();
    let n1 = DMatrix::identity(np, np) - &k1p * k1;
    let k2n = k2 * &n1;
    let x2 = &n1 * pinv(&k2n, norm2(k2)) * (r2 - k2 * &x1);
    x1 + x2
}

/// Newton step for the passive coordinates: the prioritised solution of `K_p Δ = −φ`.
fn passive_step(
    k1: &DMatrix<f64>,
    phi1: &DVector<f64>,
    k2: &DMatrix<f64>,
    phi2: &DVector<f64>,
) -> DVector<f64> {
    let r1 = DMatrix::from_column_slice(phi1.len(), 1, (-phi1).as_slice());
    let r2 = DMatrix::from_column_slice(phi2.len(), 1, (-phi2).as_slice());
    let x = hierarchical_solve(k1, k2, &r1, &r2);
    DVector::from_column_slice(x.as_slice())
}

/// Solves the passive coordinates of `q` (the actuated ones stay) so that the loops close,
/// by Newton's method on the prioritised rows. Fails, leaving `q` at the best iterate, when the
/// pivot residual does not fall below `tol` (m) within `max_iter` iterations.
pub fn solve_closure(
    model: &Model,
    data: &mut Data,
    ld: &mut LoopData,
    q: &mut [f64],
    tol: f64,
    max_iter: usize,
) -> Result<ClosureReport, LoopError> {
    let passive = ld.passive.clone();
    let mut it = 0;
    let mut last_step = f64::INFINITY;
    loop {
        loop_constraints(model, data, ld, q)?;
        let res = if ld.phi_pos.is_empty() {
            0.0
        } else {
            ld.phi_pos.amax()
        };
        if !res.is_finite() || q.iter().any(|x| !x.is_finite()) {
            return Err(LoopError::NotClosed {
                iterations: it,
                pivot_residual: res,
            });
        }
        let k1 = columns(&ld.k_pos, &passive);
        let k2 = columns(&ld.k_rot, &passive);
        let step = passive_step(&k1, &ld.phi_pos, &k2, &ld.phi_rot);
        // Closed when the primary rows hold and Newton no longer moves (the secondary rows
        // are then at their least-squares optimum).
        let converged =
            res < tol && (step.is_empty() || step.amax() < tol.max(1e-12) || last_step < tol);
        if converged || it >= max_iter {
            let sec = if ld.phi_rot.is_empty() {
                0.0
            } else {
                ld.phi_rot.amax()
            };
            let report = ClosureReport {
                iterations: it,
                pivot_residual: res,
                secondary_residual: sec,
            };
            return if converged {
                Ok(report)
            } else {
                Err(LoopError::NotClosed {
                    iterations: it,
                    pivot_residual: res.max(sec),
                })
            };
        }
        last_step = if step.is_empty() { 0.0 } else { step.amax() };
        // Limit the step so that a start far away does not jump across the workspace.
        let big = step.amax();
        let scale = if big > 0.5 { 0.5 / big } else { 1.0 };
        for (c, &k) in passive.iter().enumerate() {
            q[k] += scale * step[c];
        }
        it += 1;
    }
}

/// The velocity map G (n × n_a): `q̇ = G q̇_a` keeps `K q̇ = 0` (prioritised rows), into
/// `ld.g_map`. Call at a closed configuration.
pub fn velocity_map<'l>(
    model: &Model,
    data: &mut Data,
    ld: &'l mut LoopData,
    q: &[f64],
) -> Result<&'l DMatrix<f64>, DynamicsError> {
    loop_constraints(model, data, ld, q)?;
    let k1p = columns(&ld.k_pos, &ld.passive);
    let k2p = columns(&ld.k_rot, &ld.passive);
    // K_p q̇_p = −K_a q̇_a, prioritised.
    let gp = hierarchical_solve(
        &k1p,
        &k2p,
        &(-columns(&ld.k_pos, &ld.actuated)),
        &(-columns(&ld.k_rot, &ld.actuated)),
    );
    ld.g_map.fill(0.0);
    for (c, &k) in ld.actuated.iter().enumerate() {
        ld.g_map[(k, c)] = 1.0;
    }
    for (r, &k) in ld.passive.iter().enumerate() {
        for c in 0..ld.actuated.len() {
            ld.g_map[(k, c)] = gp[(r, c)];
        }
    }
    Ok(&ld.g_map)
}

/// Actuated gravity torques of the closed mechanism, `u_g = Gᵀ g_tree(q)`, into
/// `ld.gravity_actuated` (call at a closed configuration).
pub fn actuated_gravity<'l>(
    model: &Model,
    data: &mut Data,
    ld: &'l mut LoopData,
    q: &[f64],
) -> Result<&'l DVector<f64>, DynamicsError> {
    velocity_map(model, data, ld, q)?;
    let g = gravity(model, data, q)?;
    ld.gravity_actuated = ld.g_map.transpose() * g;
    Ok(&ld.gravity_actuated)
}

/// The number of constraints the closure enforces: the rank of the primary rows plus that of
/// the secondary rows within the passive null space of the primary ones (the same tolerances
/// as the solver). The mechanism then has `n − rank` degrees of freedom; rows the file's
/// geometry makes redundant (a planar loop's out-of-plane rows, the PSM/ECM RCM point) do
/// not count.
pub fn constraint_rank(
    model: &Model,
    data: &mut Data,
    ld: &mut LoopData,
    q: &[f64],
) -> Result<usize, DynamicsError> {
    loop_constraints(model, data, ld, q)?;
    let rank = |a: &DMatrix<f64>, scale: f64| -> usize {
        if a.nrows() == 0 || a.ncols() == 0 {
            return 0;
        }
        a.clone()
            .svd(false, false)
            .singular_values
            .iter()
            .filter(|s| **s > 1e-9 * scale.max(1e-300))
            .count()
    };
    let k1 = columns(&ld.k_pos, &ld.passive);
    let k2 = columns(&ld.k_rot, &ld.passive);
    let np = ld.passive.len();
    let n1 = DMatrix::identity(np, np) - pinv(&k1, norm2(&k1)) * &k1;
    Ok(rank(&ld.k_pos, norm2(&ld.k_pos)) + rank(&(&k2 * n1), norm2(&k2)))
}
