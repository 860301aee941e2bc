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
use crate::kinematics::forward_kinematics;
use crate::least_squares::{PivotedQr, PrioritySolver, RANK_TOL};
use crate::{gravity, Data};
use ambf_model::{ClosureKind, Model};
use ambf_spatial::Vec3;
use nalgebra::{DMatrix, DVector};

/// The workspace of the loop algorithms for one model, allocated once: the rows, their
/// factorisation and every result, so that no call allocates. The rows, their factorisation
/// and G are cached per configuration; the loop functions use `Data` as scratch, so run
/// [`forward_kinematics`] before reading `data.o_m_i` after them.
#[derive(Clone, Debug)]
pub struct LoopData {
    /// Coordinates held fixed by the closure (actuated), ascending.
    pub actuated: Vec<usize>,
    /// Coordinates solved for by the closure (passive), ascending.
    pub passive: Vec<usize>,
    /// Primary rows' residual φ₁ (m₁; m, docs/loops.md §3).
    pub phi_pos: DVector<f64>,
    /// Primary rows' Jacobian K₁ = ∂φ₁/∂q (m₁ × n).
    pub k_pos: DMatrix<f64>,
    /// Secondary rows' residual φ₂ (m₂; m or rad).
    pub phi_rot: DVector<f64>,
    /// Secondary rows' Jacobian K₂ = ∂φ₂/∂q (m₂ × n).
    pub k_rot: DMatrix<f64>,
    /// Velocity map G (n × n_a).
    pub g_map: DMatrix<f64>,
    /// Actuated gravity torques `Gᵀ g`.
    pub gravity_actuated: DVector<f64>,
    /// Tree velocities `G q̇_a` of the last closed motion.
    pub qd: DVector<f64>,
    /// The acceleration offset c of the last closed motion: `q̈ = G q̈_a + c`
    /// (docs/loops.md §5).
    pub c: DVector<f64>,
    /// Tree accelerations `G q̈_a + c` of the last inverse dynamics.
    pub qdd: DVector<f64>,
    /// The actuated inertia `M_a = Gᵀ M G` (n_a × n_a; docs/loops.md §6).
    pub mass_actuated: DMatrix<f64>,
    /// The actuated efforts τ_a (N·m or N) of the last inverse dynamics.
    pub tau_actuated: DVector<f64>,
    /// The actuated joint-torque regressor `Y_a = Gᵀ Y` (n_a × 10 nv) of the last
    /// [`crate::closed_torque_regressor`].
    pub regressor_actuated: DMatrix<f64>,
    /// The actuated bias `h_a = Gᵀ RNEA(q, q̇, c)` (N·m or N).
    pub bias_actuated: DVector<f64>,
    /// The actuated accelerations q̈_a of the last forward dynamics.
    pub qdd_actuated: DVector<f64>,
    /// K̇ q̇ of the primary rows (from [`crate::loop_bias`]).
    pub bias_pos: DVector<f64>,
    /// K̇ q̇ of the secondary rows.
    pub bias_rot: DVector<f64>,
    /// The loop constraint forces of the last inverse dynamics, per row (primary rows, then
    /// secondary; N along pivot rows, N·m about rotation rows): the multipliers of the
    /// prioritised closure with `K_pᵀ λ = RNEA_p` on the rows it enforces, so that
    /// `τ_a = RNEA_a − K_aᵀ λ` (rows it does not enforce carry none).
    pub constraint_forces: DVector<f64>,
    // --- scratch
    pub(crate) solver: PrioritySolver,
    rank_qr: PivotedQr,
    /// The configuration the factorisation (and G, when `g_valid`) belongs to.
    factored_at: Vec<f64>,
    factored: bool,
    g_valid: bool,
    /// The last configuration [`solve_closure`] returned as closed, with its report, the
    /// tolerance it met and its residuals: closing the same configuration again (a simulator's
    /// next step from the state it committed) costs a comparison.
    closed_at: Vec<f64>,
    /// The configuration before the last chord step (`chord_steps`), to undo it.
    chord_q: Vec<f64>,
    closed: Option<(ClosureReport, f64)>,
    closed_phi: (DVector<f64>, DVector<f64>),
    pub(crate) rhs1: Vec<f64>,
    pub(crate) rhs2: Vec<f64>,
    pub(crate) x: Vec<f64>,
    pub(crate) mg: DMatrix<f64>,
    pub(crate) chol: DMatrix<f64>,
    /// The links the closures depend on (ancestors of every closure link, ascending): only
    /// their placements and coordinates enter φ and K.
    support: Vec<usize>,
    /// Per closure, per support link: whether its joint moves frame A's and frame B's link.
    supports: Vec<Vec<(bool, bool)>>,
    /// Per support coordinate of the closure at hand: v_B − v_A, ω_A, ω_B − ω_A.
    cols: Vec<[Vec3; 3]>,
    /// The passive columns of K₁ and K₂ (column-major).
    kp1: Vec<f64>,
    kp2: Vec<f64>,
}

/// Outcome of the position-level closure.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClosureReport {
    /// Steps that moved the passive coordinates: chord steps (see [`solve_closure`]) and
    /// Newton iterations (0 when the start was already closed to `tol / 1000`, or closed and
    /// far from the last factored configuration).
    pub iterations: usize,
    /// Largest primary residual (m) after solving.
    pub pivot_residual: f64,
    /// Largest secondary residual (m or rad) after solving: what the file's geometry does not
    /// allow to close (inconsistent axes, a redundant p2p off its place).
    pub secondary_residual: f64,
}

/// Why the loop constraints could not be set up or solved.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LoopError {
    /// A dynamics algorithm refused its inputs (wrong sizes); the source is that error.
    #[error("{0}")]
    Dynamics(#[from] DynamicsError),
    /// The restatement of AMBF's Bullet world refused the state (the solver-aware gravity).
    #[error("{0}")]
    Bullet(#[from] crate::bullet::BulletError),
    /// Newton did not close the loops: the start is too far, or the loop cannot close.
    #[error(
        "the loops did not close: pivot residual {pivot_residual:.3e} m after {iterations} iterations (start too far from a closed configuration, or the loop cannot close)"
    )]
    NotClosed {
        /// Steps run (chord steps and Newton iterations).
        iterations: usize,
        /// Largest loop residual when Newton stopped: the pivot rows' (m), with the secondary
        /// rows' (m or rad) included when the iterations ran out.
        pivot_residual: f64,
    },
    /// A coordinate index in the actuated set is out of range or repeated, or a passive
    /// coordinate is one no loop closure constrains (the message names it).
    #[error("{0}")]
    BadActuation(String),
    /// The start configuration has a NaN or infinite coordinate.
    #[error(
        "the start configuration is not finite (coordinate {index}); the loops cannot be closed from it"
    )]
    NonFiniteStart {
        /// The first non-finite position coordinate.
        index: usize,
    },
}

impl LoopData {
    /// Workspace with the ADF's non-passive tree joints as the actuated coordinates.
    pub fn new(model: &Model) -> Self {
        let actuated: Vec<usize> = (0..model.nv)
            .filter(|&k| !model.joints[k + 1].passive)
            .collect();
        Self::with_actuated(model, &actuated)
            .unwrap_or_else(|_| Self::with_actuated(model, &[]).expect("empty set is valid"))
    }

    /// As [`LoopData::with_actuated`], checking also that a loop closure constrains every
    /// passive coordinate (it is a closure link's or one of their ancestors'): only those can be
    /// solved from the actuated ones. The check every interface that lets a user choose the
    /// actuated set goes through.
    pub fn with_constrained_actuation(
        model: &Model,
        actuated: &[usize],
    ) -> Result<Self, LoopError> {
        let ld = Self::with_actuated(model, actuated)?;
        let support = closure_support(model);
        if let Some(&k) = ld.passive.iter().find(|&&k| !support.contains(&(k + 1))) {
            return Err(LoopError::BadActuation(format!(
                "joint {:?} is passive (not actuated) but no loop closure constrains it{}; \
                 make it actuated",
                model.joints[k + 1].name,
                if model.loops.is_empty() {
                    " (the model has no loop closures)"
                } else {
                    ""
                }
            )));
        }
        Ok(ld)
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
            .map(|l| rows_of(l.kind))
            .fold((0, 0), |a, r| (a.0 + r.0, a.1 + r.1));
        let (na, np) = (actuated.len(), passive.len());
        let support = closure_support(model);
        Ok(Self {
            actuated: actuated.to_vec(),
            passive,
            phi_pos: DVector::zeros(m1),
            k_pos: DMatrix::zeros(m1, n),
            phi_rot: DVector::zeros(m2),
            k_rot: DMatrix::zeros(m2, n),
            g_map: DMatrix::zeros(n, na),
            gravity_actuated: DVector::zeros(na),
            qd: DVector::zeros(n),
            c: DVector::zeros(n),
            qdd: DVector::zeros(n),
            mass_actuated: DMatrix::zeros(na, na),
            tau_actuated: DVector::zeros(na),
            regressor_actuated: DMatrix::zeros(na, crate::LINK_PARAMETERS * n),
            bias_actuated: DVector::zeros(na),
            qdd_actuated: DVector::zeros(na),
            bias_pos: DVector::zeros(m1),
            bias_rot: DVector::zeros(m2),
            constraint_forces: DVector::zeros(m1 + m2),
            solver: PrioritySolver::with_capacity(m1, m2, np),
            rank_qr: PivotedQr::with_capacity(n, m1),
            factored_at: vec![f64::NAN; model.nq],
            factored: false,
            g_valid: false,
            closed_at: vec![f64::NAN; model.nq],
            chord_q: vec![0.0; model.nq],
            closed: None,
            closed_phi: (DVector::zeros(m1), DVector::zeros(m2)),
            rhs1: vec![0.0; m1],
            rhs2: vec![0.0; m2],
            x: vec![0.0; np],
            mg: DMatrix::zeros(n, na),
            chol: DMatrix::zeros(na, na),
            supports: model
                .loops
                .iter()
                .map(|l| {
                    support
                        .iter()
                        .map(|&j| {
                            (
                                is_ancestor(model, j, l.parent_link),
                                is_ancestor(model, j, l.child_link),
                            )
                        })
                        .collect()
                })
                .collect(),
            cols: vec![[Vec3::zeros(); 3]; support.len()],
            support,
            kp1: vec![0.0; m1 * np],
            kp2: vec![0.0; m2 * np],
        })
    }

    /// Whether the secondary rows constrain anything beyond the primary ones (their rank in
    /// the passive null space of the primary rows, at the last factorisation, is positive).
    pub fn secondary_active(&self) -> bool {
        self.solver.ranks().1 > 0
    }

    /// The number of primary and secondary rows.
    pub fn rows(&self) -> (usize, usize) {
        (self.phi_pos.len(), self.phi_rot.len())
    }

    /// Factors the passive columns of the rows in `k_pos`, `k_rot` (computed at `q`).
    fn factor(&mut self, q: &[f64]) {
        let (m1, m2) = self.rows();
        for (c, &k) in self.passive.iter().enumerate() {
            self.kp1[c * m1..(c + 1) * m1].copy_from_slice(self.k_pos.column(k).as_slice());
            self.kp2[c * m2..(c + 1) * m2].copy_from_slice(self.k_rot.column(k).as_slice());
        }
        let np = self.passive.len();
        self.solver
            .factor(m1, m2, np, &self.kp1[..m1 * np], &self.kp2[..m2 * np]);
        self.factored_at.copy_from_slice(q);
        self.factored = true;
        self.g_valid = false;
    }

    /// The prioritised passive solution of `K_p x = (r₁, r₂)` into `self.x`.
    fn solve_passive(&mut self) {
        let (r1, r2, x) = (&self.rhs1, &self.rhs2, &mut self.x);
        self.solver.solve(r1, r2, x);
    }

    /// The passive correction `K_p x = −(φ₁, φ₂)` of the residuals held, with the
    /// factorisation held, into `self.x` (a Newton step, or a chord step when the
    /// factorisation belongs to another configuration).
    fn solve_correction(&mut self) {
        for (r, &phi) in self.rhs1.iter_mut().zip(self.phi_pos.iter()) {
            *r = -phi;
        }
        for (r, &phi) in self.rhs2.iter_mut().zip(self.phi_rot.iter()) {
            *r = -phi;
        }
        self.solve_passive();
    }
}

/// Whether link `j` is `link` or one of its ancestors (so that joint j moves `link`).
fn is_ancestor(model: &Model, j: usize, mut link: usize) -> bool {
    while link > 0 {
        if link == j {
            return true;
        }
        link = model.parents[link];
    }
    false
}

/// Ancestors of the closure links (themselves included, the world excluded), ascending.
fn closure_support(model: &Model) -> Vec<usize> {
    let mut inside = vec![false; model.nv + 1];
    for l in &model.loops {
        for mut j in [l.parent_link, l.child_link] {
            while j > 0 && !inside[j] {
                inside[j] = true;
                j = model.parents[j];
            }
        }
    }
    (1..=model.nv).filter(|&j| inside[j]).collect()
}

/// Rows per closure: (primary, secondary).
pub(crate) fn rows_of(kind: ClosureKind) -> (usize, usize) {
    match kind {
        ClosureKind::Point => (0, 3),
        ClosureKind::Revolute => (2, 3),
        ClosureKind::Prismatic => (2, 3),
        ClosureKind::Fixed => (3, 3),
    }
}

/// The frame-A axes whose pivot rows are primary and secondary for a closure kind (as
/// column indices of R_A; p2p rows are world axes, handled apart).
pub(crate) fn pivot_axes(kind: ClosureKind) -> (&'static [usize], &'static [usize]) {
    match kind {
        // A hinge also holds its pivot along the axis (z_A·d, secondary); a slider leaves
        // that direction free — it is the one it slides along.
        ClosureKind::Revolute => (&[0, 1], &[2]),
        ClosureKind::Prismatic => (&[0, 1], &[]),
        ClosureKind::Fixed => (&[0, 1, 2], &[]),
        ClosureKind::Point => (&[], &[]),
    }
}

/// φ(q) and K(q) of every closure into `ld`, with d = p_B − p_A and frame A's axes
/// (x_A, y_A, z_A): primary rows `x_A·d`, `y_A·d` (hinge, slider) or `d` (fixed); secondary
/// rows `z_A·d`, `x_A·z_B`, `y_A·z_B` (hinge), the rotation vector of `R_Aᵀ R_B` (slider,
/// fixed) or `d` (p2p). Exact derivatives: d/dt(e·d) = eᵀ(v_B − v_A) + (e × d)ᵀ ω_A for e
/// fixed in A; d/dt(x_A·z_B) = (z_B × x_A)ᵀ(ω_B − ω_A); the rotation vector's derivative at
/// the closed configuration is `R_Aᵀ(ω_B − ω_A)`. Runs forward kinematics.
pub fn loop_constraints(
    model: &Model,
    data: &mut Data,
    ld: &mut LoopData,
    q: &[f64],
) -> Result<(), DynamicsError> {
    forward_kinematics(model, data, q)?;
    loop_residuals(model, data, ld, q)?;
    loop_jacobian(model, data, ld)
}

/// The world frames A and B of closure `l` from the placements in `data.o_m_i`.
pub(crate) fn closure_frames(
    data: &Data,
    l: &ambf_model::LoopClosure,
) -> (ambf_spatial::Se3, ambf_spatial::Se3) {
    (
        data.o_m_i[l.parent_link] * l.frame_a,
        data.o_m_i[l.child_link] * l.frame_b,
    )
}

/// φ(q) only, as in [`loop_constraints`]; updates `data.o_m_i` of the links the closures
/// depend on.
pub(crate) fn loop_residuals(
    model: &Model,
    data: &mut Data,
    ld: &mut LoopData,
    q: &[f64],
) -> Result<(), DynamicsError> {
    crate::error::check("q", q, model.nq)?;
    // Forward kinematics of the closures' support only (parents precede children), with the
    // joints' sines and cosines in one batch.
    crate::kinematics::joint_sin_cos(data, q);
    for &i in &ld.support {
        let x_j = crate::kinematics::joint_placement_of(model, data, i, q);
        data.o_m_i[i] = data.o_m_i[model.parents[i]] * x_j;
    }
    ld.factored = false;
    ld.g_valid = false;
    let (mut r1, mut r2) = (0, 0);
    for l in &model.loops {
        let (a, b) = closure_frames(data, l);
        let d = b.trans - a.trans;
        let (prim, sec) = pivot_axes(l.kind);
        for &c in prim {
            ld.phi_pos[r1] = a.rot.column(c).dot(&d);
            r1 += 1;
        }
        for &c in sec {
            ld.phi_rot[r2] = a.rot.column(c).dot(&d);
            r2 += 1;
        }
        match l.kind {
            ClosureKind::Point => {
                for c in 0..3 {
                    ld.phi_rot[r2] = d[c];
                    r2 += 1;
                }
            }
            ClosureKind::Revolute => {
                for c in 0..2 {
                    ld.phi_rot[r2] = a.rot.column(c).dot(&b.rot.column(2));
                    r2 += 1;
                }
            }
            ClosureKind::Prismatic | ClosureKind::Fixed => {
                let w = ambf_spatial::vee_antisymmetric(&(a.rot.transpose() * b.rot)) * 0.5;
                for c in 0..3 {
                    ld.phi_rot[r2] = w[c];
                    r2 += 1;
                }
            }
        }
    }
    Ok(())
}

/// K(q) at the placements of the last [`loop_residuals`] call.
fn loop_jacobian(model: &Model, data: &mut Data, ld: &mut LoopData) -> Result<(), DynamicsError> {
    let (mut r1, mut r2) = (0, 0);
    for (li, l) in model.loops.iter().enumerate() {
        let (a, b) = closure_frames(data, l);
        // Per support coordinate: v_B − v_A (linear), ω_A and ω_B − ω_A of the two frame
        // origins for a unit joint rate (world axes): a revolute joint j with axis z_j at o_j
        // moves a point p by z_j × (p − o_j), a prismatic one by z_j; a joint moves a frame
        // only when it supports that frame's link.
        for (c, &j) in ld.support.iter().enumerate() {
            let (in_a, in_b) = ld.supports[li][c];
            let (oj, kind) = (&data.o_m_i[j], model.kinds[j]);
            let (sa, sb) = (
                kind.world_axis_at(oj, &a.trans),
                kind.world_axis_at(oj, &b.trans),
            );
            let (va, vb, w) = (sa.lin, sb.lin, sa.ang);
            let pick = |on: bool, v: Vec3| if on { v } else { Vec3::zeros() };
            let (wa, wb) = (pick(in_a, w), pick(in_b, w));
            ld.cols[c] = [pick(in_b, vb) - pick(in_a, va), wa, wb - wa];
        }
        let d = b.trans - a.trans;
        let zb: Vec3 = b.rot.column(2).into_owned();
        // Row `u·(v_B − v_A) + w·ω_A + s·(ω_B − ω_A)` into `out`: the coordinates of the
        // support (the other entries stay zero).
        let (support, cols) = (&ld.support, &ld.cols);
        let row = |u: Vec3, w: Vec3, s: Vec3, out: &mut DMatrix<f64>, r: usize| {
            for (c, &j) in support.iter().enumerate() {
                let [dl, wa, dw] = &cols[c];
                out[(r, model.idx_v[j])] = u.dot(dl) + w.dot(wa) + s.dot(dw);
            }
        };
        let zero = Vec3::zeros();
        let (prim, sec) = pivot_axes(l.kind);
        for &c in prim {
            let e: Vec3 = a.rot.column(c).into_owned();
            row(e, e.cross(&d), zero, &mut ld.k_pos, r1);
            r1 += 1;
        }
        for &c in sec {
            let e: Vec3 = a.rot.column(c).into_owned();
            row(e, e.cross(&d), zero, &mut ld.k_rot, r2);
            r2 += 1;
        }
        match l.kind {
            // p2p pivots are world-axis rows: e fixed in the world, no ω_A term.
            ClosureKind::Point => {
                for c in 0..3 {
                    row(Vec3::ith(c, 1.0), zero, zero, &mut ld.k_rot, r2);
                    r2 += 1;
                }
            }
            ClosureKind::Revolute => {
                for c in 0..2 {
                    let e: Vec3 = a.rot.column(c).into_owned();
                    row(zero, zero, zb.cross(&e), &mut ld.k_rot, r2);
                    r2 += 1;
                }
            }
            ClosureKind::Prismatic | ClosureKind::Fixed => {
                for c in 0..3 {
                    row(zero, zero, a.rot.column(c).into_owned(), &mut ld.k_rot, r2);
                    r2 += 1;
                }
            }
        }
    }
    Ok(())
}

/// Rows and their factorisation at `q`, reusing what was computed at the same `q` (when it
/// computes, it runs the full forward kinematics, as [`loop_constraints`] does).
pub(crate) fn factored(
    model: &Model,
    data: &mut Data,
    ld: &mut LoopData,
    q: &[f64],
) -> Result<(), DynamicsError> {
    crate::error::check("q", q, model.nq)?;
    if !(ld.factored && ld.factored_at.as_slice() == q) {
        loop_constraints(model, data, ld, q)?;
        ld.factor(q);
    }
    Ok(())
}

/// Rows, factorisation and velocity map at `q`, reusing what was computed at the same `q`.
pub(crate) fn prepare(
    model: &Model,
    data: &mut Data,
    ld: &mut LoopData,
    q: &[f64],
) -> Result<(), DynamicsError> {
    factored(model, data, ld, q)?;
    if !ld.g_valid {
        // K_p q̇_p = −K_a q̇_a, prioritised, one actuated column at a time.
        ld.g_map.fill(0.0);
        for c in 0..ld.actuated.len() {
            let k = ld.actuated[c];
            ld.g_map[(k, c)] = 1.0;
            for r in 0..ld.rhs1.len() {
                ld.rhs1[r] = -ld.k_pos[(r, k)];
            }
            for r in 0..ld.rhs2.len() {
                ld.rhs2[r] = -ld.k_rot[(r, k)];
            }
            ld.solve_passive();
            for (r, &p) in ld.passive.iter().enumerate() {
                ld.g_map[(p, c)] = ld.x[r];
            }
        }
        ld.g_valid = true;
    }
    Ok(())
}

/// Solves the passive coordinates of `q` (the actuated ones stay) so that the loops close,
/// by Newton's method on the prioritised rows, `K_p Δq_p = −φ`, after chord steps from the
/// last factorisation when `q` lies near it (`chord_steps`). Fails, leaving `q` at the
/// best iterate, when the pivot residual does not fall below `tol` (m) within `max_iter`
/// steps (chord steps and Newton iterations together). On success `ld.phi_pos`, `ld.phi_rot` are the residuals of the returned `q`.
pub fn solve_closure(
    model: &Model,
    data: &mut Data,
    ld: &mut LoopData,
    q: &mut [f64],
    tol: f64,
    max_iter: usize,
) -> Result<ClosureReport, LoopError> {
    if let Some(index) = q.iter().position(|x| !x.is_finite()) {
        return Err(LoopError::NonFiniteStart { index });
    }
    // The configuration returned as closed last time, at a tolerance at least as tight.
    if let Some((report, met)) = ld.closed {
        if met <= tol && ld.closed_at.as_slice() == &q[..] {
            ld.phi_pos.copy_from(&ld.closed_phi.0);
            ld.phi_rot.copy_from(&ld.closed_phi.1);
            return Ok(ClosureReport {
                iterations: 0,
                ..report
            });
        }
    }
    let report = solve_closure_newton(model, data, ld, q, tol, max_iter)?;
    ld.closed_at.copy_from_slice(q);
    ld.closed = Some((report, tol));
    ld.closed_phi.0.copy_from(&ld.phi_pos);
    ld.closed_phi.1.copy_from(&ld.phi_rot);
    Ok(report)
}

/// At most this many chord steps (see [`chord_steps`]) before Newton's method takes over.
const CHORD_MAX_STEPS: usize = 4;
/// The factor by which a chord step must cut the primary residual to be kept.
const CHORD_CONTRACTION: f64 = 0.1;
/// Chord steps go on below the tolerance, to `tol · CHORD_TARGET` (or until a step no longer
/// contracts, at round-off): the closure then lands as deep inside the tolerance as Newton's
/// quadratic last step would put it, so that configurations closed along a path (finite
/// differences of closed configurations) do not scatter across the tolerance.
const CHORD_TARGET: f64 = 1e-3;
/// The largest offset of any coordinate (rad or m) from the factored configuration at which
/// chord steps are tried.
const CHORD_REACH: f64 = 0.05;

/// Chord (simplified Newton) steps `Δq_p = −K_p(q_f)⁺ φ(q)` with the factorisation at the
/// configuration q_f factored last, when `q` lies near it (a simulator's step from the state
/// it closed): there the steps converge linearly, at a rate of the order of K's change from
/// q_f, without a Jacobian or a factorisation each (the chord method: C. T. Kelley,
/// *Iterative Methods for Linear and Nonlinear Equations*, 1995, ch. 5). Steps while the
/// primary residual is at least `tol ·` [`CHORD_TARGET`] and each step cuts it by
/// [`CHORD_CONTRACTION`]; a step that does not is undone. Returns the steps kept and whether
/// `ld`'s residuals are those of `q`. Newton's method has the last word: it factors at the
/// final `q` and tests there. Only where the secondary rows have no freedom left (see the
/// body).
fn chord_steps(
    model: &Model,
    data: &mut Data,
    ld: &mut LoopData,
    q: &mut [f64],
    tol: f64,
    max_iter: usize,
) -> Result<(usize, bool), DynamicsError> {
    let near = q
        .iter()
        .zip(&ld.factored_at)
        .all(|(a, b)| (a - b).abs() <= CHORD_REACH);
    // Only where the secondary rows leave the passive coordinates no freedom (their rank at
    // the held factorisation is zero): the primary rows then fix the solution, which the chord
    // steps reach as Newton's would. Where the secondary rows are solved in least squares,
    // their Gauss–Newton convergence needs Newton's own steps.
    if !(ld.factored && near && ld.solver.ranks().1 == 0) {
        return Ok((0, false));
    }
    loop_residuals(model, data, ld, q)?;
    let mut res = max_abs(ld.phi_pos.iter());
    let mut steps = 0;
    while steps < CHORD_MAX_STEPS.min(max_iter) && res >= tol * CHORD_TARGET && res.is_finite() {
        ld.chord_q.copy_from_slice(q);
        ld.solve_correction();
        // A step as large as the reach is not a correction of a nearby start: Newton's.
        let size = max_abs(&ld.x);
        if size.is_nan() || size > CHORD_REACH {
            return Ok((steps, true));
        }
        for (c, &k) in ld.passive.iter().enumerate() {
            q[k] += ld.x[c];
        }
        loop_residuals(model, data, ld, q)?;
        let cut = max_abs(ld.phi_pos.iter());
        if cut.is_nan() || cut > CHORD_CONTRACTION * res {
            q.copy_from_slice(&ld.chord_q);
            return Ok((steps, false));
        }
        res = cut;
        steps += 1;
    }
    Ok((steps, true))
}

/// The largest |x| of `v`, NaN when any entry is NaN (`f64::max` alone would skip it).
fn max_abs<'a>(v: impl IntoIterator<Item = &'a f64>) -> f64 {
    v.into_iter().fold(0.0_f64, |m, x| {
        if x.is_nan() || m.is_nan() {
            f64::NAN
        } else {
            m.max(x.abs())
        }
    })
}

/// Newton's method of [`solve_closure`].
fn solve_closure_newton(
    model: &Model,
    data: &mut Data,
    ld: &mut LoopData,
    q: &mut [f64],
    tol: f64,
    max_iter: usize,
) -> Result<ClosureReport, LoopError> {
    let amax = |v: &DVector<f64>| max_abs(v.iter());
    // `fresh`: the residuals in `ld` are those of `q`.
    let (mut it, mut fresh) = chord_steps(model, data, ld, q, tol, max_iter)?;
    let mut last_step = f64::INFINITY;
    // Whether the secondary rows can still move the passive coordinates (their level's rank
    // at the last factorisation); when they cannot, the primary residual alone decides.
    let mut secondary_free = true;
    loop {
        if !fresh {
            loop_residuals(model, data, ld, q)?;
        }
        fresh = false;
        let res = amax(&ld.phi_pos);
        if !res.is_finite() || q.iter().any(|x| !x.is_finite()) {
            return Err(LoopError::NotClosed {
                iterations: it,
                pivot_residual: res,
            });
        }
        let report = |ld: &LoopData| ClosureReport {
            iterations: it,
            pivot_residual: res,
            secondary_residual: amax(&ld.phi_rot),
        };
        // Closed when the primary rows hold and Newton no longer moves (the secondary rows
        // are then at their least-squares optimum).
        if res < tol && (!secondary_free || last_step < tol) {
            return Ok(report(ld));
        }
        loop_jacobian(model, data, ld)?;
        ld.factor(q);
        secondary_free = ld.solver.ranks().1 > 0;
        ld.solve_correction();
        let step = max_abs(&ld.x);
        if res < tol && (step < tol.max(1e-12) || !secondary_free) {
            return Ok(report(ld));
        }
        if it >= max_iter || !step.is_finite() {
            return Err(LoopError::NotClosed {
                iterations: it,
                pivot_residual: res.max(amax(&ld.phi_rot)),
            });
        }
        last_step = step;
        // Limit the step so that a start far away does not jump across the workspace.
        let scale = if step > 0.5 { 0.5 / step } else { 1.0 };
        for (c, &k) in ld.passive.iter().enumerate() {
            q[k] += scale * ld.x[c];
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
    prepare(model, data, ld, q)?;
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
    prepare(model, data, ld, q)?;
    let g = gravity(model, data, q)?;
    ld.gravity_actuated.gemv_tr(1.0, &ld.g_map, g, 0.0);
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
    prepare(model, data, ld, q)?;
    let (m1, n) = (ld.phi_pos.len(), model.nv);
    let k1 = &ld.k_pos;
    let scale = (0..m1)
        .map(|i| k1.row(i).norm())
        .fold(0.0_f64, f64::max)
        .max(1e-300);
    ld.rank_qr
        .factor(n, m1, |i, j| k1[(j, i)], true, RANK_TOL * scale);
    Ok(ld.rank_qr.rank + ld.solver.ranks().1)
}
