//! Soft loop closure at the velocity level, as AMBF's Bullet solver closes a loop joint: one
//! constraint impulse per step with Baumgarte stabilisation (ERP) and constraint-force mixing
//! (CFM).
//!
//! With the rows φ(q), K(q) of [`crate::loop_constraints`] and the unconstrained velocity v*,
//! the impulse λ solves `(K M⁻¹ Kᵀ + C) λ = −(ERP/dt) φ − K v*` and `v⁺ = v* + M⁻¹ Kᵀ λ`.
//! Bullet's sequential-impulse row update `Δλ = D⁻¹(b − K v) − cfm·λ` (D the row's
//! effective-mass denominator, `btSequentialImpulseConstraintSolver`) has this as its fixed
//! point with `C = diag(cfm_i · D_ii)`, `D_ii = (K M⁻¹ Kᵀ)_ii`: a CFM of 0.1 leaves a row
//! 1/1.1 of its correction. AMBF 2.0 sets ERP 0.1 on hinge and p2p joints and CFM 0.1 on the
//! p2p rows only (docs/loops.md §7, §10); sliders keep Bullet's global ERP 0.2.
//!
//! The solve is the minimum-norm least-squares solution in the mass metric — with
//! `M = L Lᵀ`, `K_w = K L⁻ᵀ`: `z = [K_w  C^½]⁺ b`, `v⁺ = v* + L⁻ᵀ z₁…ₙ` — so redundant rows
//! (a planar loop's out-of-plane rows) and the slightly inconsistent axes of real files give a
//! bounded impulse, where Bullet's 10 Gauss–Seidel sweeps stop short instead. The rows are
//! solved exactly here (no iteration limit).
//!
//! The rows are those the exact closure enforces: the primary rows, and the secondary ones
//! only where they constrain the mechanism beyond them. AMBF also pushes on the redundant
//! rows (a planar hinge loop's out-of-plane rows, the PSM/ECM RCM p2p); in reduced
//! coordinates those rows can only be met by moving the mechanism along its free motions, and
//! the files' slightly inconsistent axes (~6 mrad on the MTM) would drive that motion hard.
use crate::error::{check, DynamicsError};
use crate::least_squares::MinNormLsq;
use crate::linalg::{backward_substitute, cholesky_in_place, forward_substitute};
use crate::loops::{factored, LoopData};
use crate::{crba, Data};
use ambf_model::{ClosureKind, Model};
use nalgebra::{DMatrix, DVector};

/// Baumgarte and mixing parameters of the soft closure, per closure kind.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SoftClosure {
    /// ERP of hinge, p2p and fixed closures (AMBF `joint erp`, default 0.1).
    pub erp: f64,
    /// ERP of slider closures (Bullet's global ERP 0.2: the slider ignores `joint erp`).
    pub erp_slider: f64,
    /// CFM of the p2p rows (AMBF `joint cfm`, default 0.1); hinge, slider and fixed rows have
    /// none.
    pub cfm_point: f64,
}

impl Default for SoftClosure {
    /// AMBF 2.0's values.
    fn default() -> Self {
        Self {
            erp: 0.1,
            erp_slider: 0.2,
            cfm_point: 0.1,
        }
    }
}

/// Workspace of the soft closure for one model.
#[derive(Clone, Debug)]
pub struct LoopImpulse {
    /// The ERP and CFM values the per-row ones were set from.
    pub params: SoftClosure,
    /// Per row (primary rows first, then secondary, as in [`LoopData`]): ERP and CFM.
    erp: Vec<f64>,
    cfm: Vec<f64>,
    l: DMatrix<f64>,
    w: DVector<f64>,
    kw: DMatrix<f64>,
    b: Vec<f64>,
    z: Vec<f64>,
    lsq: MinNormLsq,
}

impl LoopImpulse {
    /// The workspace for `model`'s closures, each row's ERP and CFM taken from `params` by its
    /// closure's kind.
    pub fn new(model: &Model, params: SoftClosure) -> Self {
        let n = model.nv;
        let (mut erp1, mut erp2, mut cfm1, mut cfm2) = (vec![], vec![], vec![], vec![]);
        for l in &model.loops {
            let (m1, m2) = crate::loops::rows_of(l.kind);
            let (e, c) = match l.kind {
                ClosureKind::Point => (params.erp, params.cfm_point),
                ClosureKind::Prismatic => (params.erp_slider, 0.0),
                ClosureKind::Revolute | ClosureKind::Fixed => (params.erp, 0.0),
            };
            erp1.extend(std::iter::repeat_n(e, m1));
            cfm1.extend(std::iter::repeat_n(c, m1));
            erp2.extend(std::iter::repeat_n(e, m2));
            cfm2.extend(std::iter::repeat_n(c, m2));
        }
        erp1.extend(erp2);
        cfm1.extend(cfm2);
        let m = erp1.len();
        Self {
            params,
            erp: erp1,
            cfm: cfm1,
            l: DMatrix::zeros(n, n),
            w: DVector::zeros(n),
            kw: DMatrix::zeros(m, n),
            b: vec![0.0; m],
            z: vec![0.0; n + m],
            lsq: MinNormLsq::with_capacity(m, n + m),
        }
    }
}

/// Applies the closure impulse to the velocity `v` (tree coordinates, in place) at `q`, for a
/// step `dt`: `v ← v + M⁻¹ Kᵀ λ`, `(K M⁻¹ Kᵀ + C) λ = −(ERP/dt) φ − K v`.
pub fn loop_impulse(
    model: &Model,
    data: &mut Data,
    ld: &mut LoopData,
    imp: &mut LoopImpulse,
    q: &[f64],
    v: &mut [f64],
    dt: f64,
) -> Result<(), DynamicsError> {
    let n = model.nv;
    check("v", v, n)?;
    let (m1, m2) = ld.rows();
    factored(model, data, ld, q)?;
    // The secondary rows only where they constrain the mechanism (see the module note).
    let m = if ld.secondary_active() { m1 + m2 } else { m1 };
    if m == 0 {
        return Ok(());
    }
    imp.l.copy_from(crba(model, data, q)?);
    if !cholesky_in_place(&mut imp.l) {
        return Err(DynamicsError::NotPositiveDefinite);
    }
    // Row i of K (primary rows, then secondary), its φ, and K_w = K L⁻ᵀ (L w = kᵢᵀ).
    for i in 0..m {
        let (k, phi) = if i < m1 {
            (ld.k_pos.row(i), ld.phi_pos[i])
        } else {
            (ld.k_rot.row(i - m1), ld.phi_rot[i - m1])
        };
        let kv: f64 = (0..n).map(|j| k[j] * v[j]).sum();
        imp.b[i] = -(imp.erp[i] / dt) * phi - kv;
        for j in 0..n {
            imp.kw[(i, j)] = k[j];
        }
    }
    for i in 0..m {
        for j in 0..n {
            imp.w[j] = imp.kw[(i, j)];
        }
        forward_substitute(&imp.l, imp.w.column_mut(0));
        for j in 0..n {
            imp.kw[(i, j)] = imp.w[j];
        }
    }
    // [K_w  C^½] z = b, minimum norm; C_ii = cfm_i ‖K_w,i‖².
    let (kw, cfm) = (&imp.kw, &imp.cfm);
    let tol = 1e-9
        * (0..m)
            .map(|i| kw.row(i).norm())
            .fold(0.0_f64, f64::max)
            .max(1e-300);
    imp.lsq.factor(
        m,
        n + m,
        |i, j| {
            if j < n {
                kw[(i, j)]
            } else if j - n == i {
                (cfm[i] * kw.row(i).norm_squared()).sqrt()
            } else {
                0.0
            }
        },
        tol,
    );
    imp.lsq.solve(&imp.b, &mut imp.z);
    // v += L⁻ᵀ z₁…ₙ.
    imp.w.copy_from_slice(&imp.z[..n]);
    backward_substitute(&imp.l, imp.w.column_mut(0));
    for (vj, dv) in v.iter_mut().zip(imp.w.iter()) {
        *vj += dv;
    }
    Ok(())
}
