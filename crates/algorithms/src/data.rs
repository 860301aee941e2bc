//! The reusable workspace of the algorithms (Pinocchio's `Data`).
use ambf_model::Model;
use ambf_spatial::{
    Force, Mat6, Motion, PaddedForce, PaddedInertia, PaddedMotion, PaddedSe3, Se3, Vec6,
};
use nalgebra::{DMatrix, DVector, Matrix6, Matrix6xX};

/// Everything the algorithms compute, allocated once per model. Arrays indexed by link have
/// length n + 1 (entry 0 is the world).
#[derive(Clone, Debug)]
pub struct Data {
    /// Placement of link i in its parent link (`liMi`) and in the world (`oMi`).
    pub li_m_i: Vec<Se3>,
    pub o_m_i: Vec<Se3>,
    /// Spatial velocity, acceleration and force of each link, in the link frame.
    pub v: Vec<Motion>,
    pub a: Vec<Motion>,
    pub f: Vec<Force>,
    /// Joint torques of the last RNEA / gravity / nonlinear-effects call.
    pub tau: DVector<f64>,
    /// Generalised gravity g(q).
    pub g: DVector<f64>,
    /// Joint-space inertia M(q) (full symmetric).
    pub m: DMatrix<f64>,
    /// Joint accelerations from ABA.
    pub qdd: DVector<f64>,
    /// Coriolis matrix C(q, q̇).
    pub c: DMatrix<f64>,
    /// Frame Jacobian (6 × n).
    pub j: Matrix6xX<f64>,
    /// Task-space inertia Λ at a frame, and its inverse J M⁻¹ Jᵀ.
    pub lambda: Matrix6<f64>,
    pub lambda_inv: Matrix6<f64>,
    /// Cholesky factor L of M (M = L Lᵀ, lower triangle) from the task-space functions.
    pub chol: DMatrix<f64>,
    // --- scratch
    /// sin q and cos q of the last kinematics pass (per position coordinate, as q).
    pub(crate) sin_q: Vec<f64>,
    pub(crate) cos_q: Vec<f64>,
    /// `o_m_i` in the SIMD layout, the running values of the forward-kinematics chain.
    pub(crate) o_m_i_padded: Vec<PaddedSe3>,
    /// World-frame (composite) inertias and joint axes `oS_i` of CRBA, RNEA and the Coriolis
    /// matrix; the axes' rates `oṠ_i = ov_i × oS_i` and the composite inertia rates.
    pub(crate) oycrb: Vec<PaddedInertia>,
    pub(crate) o_axis: Vec<PaddedMotion>,
    pub(crate) o_axis_dot: Vec<PaddedMotion>,
    pub(crate) doycrb: Vec<PaddedInertia>,
    /// `li_m_i`, `v`, `a` and `f` in the padded layout (RNEA and nonlinear effects).
    pub(crate) li_m_i_padded: Vec<PaddedSe3>,
    pub(crate) v_padded: Vec<PaddedMotion>,
    pub(crate) a_padded: Vec<PaddedMotion>,
    pub(crate) f_padded: Vec<PaddedForce>,
    /// World-frame velocities of the Coriolis matrix; world-frame forces of gravity (momenta
    /// of the Coriolis matrix).
    pub(crate) ov: Vec<PaddedMotion>,
    pub(crate) of: Vec<PaddedForce>,
    pub(crate) ia: Vec<Mat6>,
    pub(crate) pa: Vec<Vec6>,
    pub(crate) u_col: Vec<Vec6>,
    pub(crate) d_inv: Vec<f64>,
    pub(crate) u: Vec<f64>,
    pub(crate) axis: Vec<Vec6>,
    pub(crate) jt: Matrix6xX<f64>,
}

impl Data {
    pub fn new(model: &Model) -> Self {
        let nl = model.parents.len();
        let (nq, n) = (model.nq, model.nv);
        Self {
            li_m_i: vec![Se3::identity(); nl],
            o_m_i: vec![Se3::identity(); nl],
            v: vec![Motion::zero(); nl],
            a: vec![Motion::zero(); nl],
            f: vec![Force::zero(); nl],
            tau: DVector::zeros(n),
            g: DVector::zeros(n),
            m: DMatrix::zeros(n, n),
            qdd: DVector::zeros(n),
            c: DMatrix::zeros(n, n),
            j: Matrix6xX::zeros(n),
            lambda: Matrix6::zeros(),
            lambda_inv: Matrix6::zeros(),
            sin_q: vec![0.0; crate::trig::padded_len(nq)],
            cos_q: vec![0.0; crate::trig::padded_len(nq)],
            o_m_i_padded: vec![PaddedSe3::default(); nl],
            oycrb: vec![PaddedInertia::default(); nl],
            o_axis: vec![PaddedMotion::default(); nl],
            o_axis_dot: vec![PaddedMotion::default(); nl],
            doycrb: vec![PaddedInertia::default(); nl],
            li_m_i_padded: vec![PaddedSe3::default(); nl],
            v_padded: vec![PaddedMotion::default(); nl],
            a_padded: vec![PaddedMotion::default(); nl],
            f_padded: vec![PaddedForce::default(); nl],
            ov: vec![PaddedMotion::default(); nl],
            of: vec![PaddedForce::default(); nl],
            ia: vec![Mat6::zeros(); nl],
            pa: vec![Vec6::zeros(); nl],
            u_col: vec![Vec6::zeros(); nl],
            d_inv: vec![0.0; nl],
            u: vec![0.0; nl],
            axis: vec![Vec6::zeros(); nl],
            chol: DMatrix::zeros(n, n),
            jt: Matrix6xX::zeros(n),
        }
    }
}
