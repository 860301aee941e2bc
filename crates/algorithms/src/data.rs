//! The reusable workspace of the algorithms (Pinocchio's `Data`).
use ambf_model::Model;
use ambf_spatial::{Mat6, Motion, PaddedForce, PaddedInertia, PaddedMotion, PaddedSe3, Se3, Vec6};
use nalgebra::{DMatrix, DVector, Matrix6, Matrix6xX};

/// Everything the algorithms compute, allocated once per model. Arrays indexed by link have
/// length n + 1 (entry 0 is the world). Each public field says which passes write it (a pass
/// that calls another also writes what that one writes: see the crate documentation for the
/// full table) and who reads it; a pass writes no public field it does not list.
#[derive(Clone, Debug)]
pub struct Data {
    /// Placement of link i in its parent link (`liMi`). Written by
    /// [`forward_kinematics_velocity`](crate::forward_kinematics_velocity),
    /// [`aba`](crate::aba) and [`frame_acceleration_bias`](crate::frame_acceleration_bias);
    /// read by `aba`'s own backward and forward passes.
    pub li_m_i: Vec<Se3>,
    /// Placement of link i in the world (`oMi`). Written by
    /// [`forward_kinematics`](crate::forward_kinematics) (and so by the frame Jacobian,
    /// task-space, potential-energy and loop-constraint functions),
    /// [`forward_kinematics_velocity`](crate::forward_kinematics_velocity),
    /// [`frame_acceleration_bias`](crate::frame_acceleration_bias),
    /// [`aba_world`](crate::aba_world) and [`solve_mass_matrix`](crate::solve_mass_matrix);
    /// [`solve_closure`](crate::solve_closure) writes only the links its closures depend on.
    /// Entry 0 is the world frame (identity), the root of every chain. Read by
    /// [`frame_jacobian_from_kinematics`](crate::frame_jacobian_from_kinematics),
    /// [`frame_placement`](crate::frame_placement), the loop rows, and callers (control
    /// laws, IK, the simulator's external forces and sensors, the interfaces).
    pub o_m_i: Vec<Se3>,
    /// Spatial velocity of link i in its own frame. Written by
    /// [`forward_kinematics_velocity`](crate::forward_kinematics_velocity) (and
    /// [`kinetic_energy`](crate::kinetic_energy)), [`aba`](crate::aba) and
    /// [`frame_acceleration_bias`](crate::frame_acceleration_bias); entry 0 (the world) stays
    /// zero. Read by the loop bias and the simulator's contact forces and body damping.
    pub v: Vec<Motion>,
    /// Spatial acceleration of link i in its own frame. Written by [`aba`](crate::aba) with
    /// gravity as the base acceleration `a[0] = (−g, 0)` (so `a[i]` is the acceleration
    /// relative to free fall), and by
    /// [`frame_acceleration_bias`](crate::frame_acceleration_bias) at q̈ = 0 without gravity
    /// (`a[0] = 0`: the bias J̇ q̇ of each link). Read by the loop bias.
    pub a: Vec<Motion>,
    /// Joint torques. Written by [`rnea`](crate::rnea),
    /// [`rnea_with_external_forces`](crate::rnea_with_external_forces),
    /// [`nonlinear_effects`](crate::nonlinear_effects) and
    /// [`link_wrench_torques`](crate::link_wrench_torques) (which return it).
    pub tau: DVector<f64>,
    /// Generalised gravity g(q). Written by [`gravity`](crate::gravity) (which returns it).
    pub g: DVector<f64>,
    /// Joint-space inertia M(q) (full symmetric). Written by [`crba`](crate::crba) (which
    /// returns it; also called by the task-space, closed-loop and soft-closure functions):
    /// the entries of joints on one branch; those of joints on different branches are zero
    /// from [`Data::new`] and never written. Read by
    /// [`task_space_inverse_inertia_from_kinematics`](crate::task_space_inverse_inertia_from_kinematics).
    pub m: DMatrix<f64>,
    /// Joint accelerations q̈ (or `M⁻¹ b`). Written by [`aba`](crate::aba),
    /// [`aba_world`](crate::aba_world) and [`solve_mass_matrix`](crate::solve_mass_matrix)
    /// (which return it).
    pub qdd: DVector<f64>,
    /// Coriolis matrix C(q, q̇). Written by [`coriolis_matrix`](crate::coriolis_matrix) (which
    /// returns it).
    pub c: DMatrix<f64>,
    /// Frame Jacobian (6 × n). Written by [`frame_jacobian`](crate::frame_jacobian),
    /// [`frame_jacobian_from_kinematics`](crate::frame_jacobian_from_kinematics) and the
    /// task-space functions; read by the control laws and IK.
    pub j: Matrix6xX<f64>,
    /// Task-space inertia Λ at a frame. Written by
    /// [`task_space_inertia`](crate::task_space_inertia) (which returns it).
    pub lambda: Matrix6<f64>,
    /// Its inverse J M⁻¹ Jᵀ. Written by the task-space functions; read by
    /// `task_space_inertia` and the scenario's stiffness check.
    pub lambda_inv: Matrix6<f64>,
    /// Cholesky factor L of M (M = L Lᵀ, lower triangle). Written by the task-space
    /// functions; read by the Cartesian impedance law (its solves with M).
    pub chol: DMatrix<f64>,
    /// The joint-torque regressor Y (nv × 10 nv): `τ = Y π`. Written by
    /// [`crate::joint_torque_regressor`].
    pub regressor: DMatrix<f64>,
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
    /// Link placements in their parents, velocities, accelerations and forces (link frames,
    /// padded) of RNEA, nonlinear effects and the link-wrench map.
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
    /// World-frame velocities and accelerations of the world-frame ABA (`aba_world`,
    /// `solve_mass_matrix`); entry 0 of the velocities stays zero.
    pub(crate) o_v: Vec<Motion>,
    pub(crate) o_a: Vec<Motion>,
    pub(crate) jt: Matrix6xX<f64>,
    /// The joint axes in world coordinates (the regressor's backward pass).
    pub(crate) o_s: Vec<Motion>,
}

impl Data {
    /// A workspace sized for `model`: every buffer is allocated here, none by the algorithms.
    pub fn new(model: &Model) -> Self {
        let nl = model.parents.len();
        let (nq, n) = (model.nq, model.nv);
        Self {
            li_m_i: vec![Se3::identity(); nl],
            o_m_i: vec![Se3::identity(); nl],
            v: vec![Motion::zero(); nl],
            a: vec![Motion::zero(); nl],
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
            o_v: vec![Motion::zero(); nl],
            o_a: vec![Motion::zero(); nl],
            chol: DMatrix::zeros(n, n),
            regressor: DMatrix::zeros(n, crate::LINK_PARAMETERS * n),
            jt: Matrix6xX::zeros(n),
            o_s: vec![Motion::zero(); nl],
        }
    }
}
