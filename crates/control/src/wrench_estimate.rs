//! The external wrench at a tool, estimated from the joint efforts that acted — for arms with
//! no force sensor (the PSM in AMBF, the dVRK's `measured_cf`).
//!
//! The equation of motion in the view's coordinates, `M q̈ + h(q, q̇) = u + Jᵀ F` (u the
//! coordinate efforts the joint commands produce, F the wrench the environment applies at
//! the tool, `[f; n]` in world axes about the tool origin), gives `Jᵀ F = M q̈ + h − u` with
//! q̈ the velocity change the period's forces made, `(q̇_k − s q̇_{k−1}) / Δt` (AMBF's body
//! damping first scales the velocity by s, the model's uniform factor; 1 without damping), or
//! quasi-statically with M q̈ neglected when no step is given (noisy velocities: AMBF's are
//! float32 backward differences). With the step, the equation is that of the period's start,
//! h at the velocity before the damping (the order of AMBF's step, docs/stepping.md §8), so
//! the estimate is one period old. Its least-squares
//! solution is `F = (J Jᵀ)⁺ J (M q̈ + h − u)`: the exact wrench on an arm with six or more independent
//! coordinates, the least-norm wrench that explains the residual on one with fewer (the
//! components the arm cannot feel are zero). On a closed arm J is `J_a = J G` and h is
//! `h_a = Gᵀ h`; the efforts go through `Gᵀ B(q)` (AMBF's slider actuation included), so the
//! passive joints' share is accounted for.
use crate::view::DynamicsView;
use crate::ToolFrame;
use ambf_algorithms::LoopError;
use ambf_spatial::{Mat6, Vec6};

/// Relative threshold below which an eigenvalue of J Jᵀ counts as zero (the direction the
/// arm cannot feel).
const RANK_TOL: f64 = 1e-10;

/// How the plant advanced over the last period, for the inertial term.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlantStep {
    /// The period (s).
    pub period: f64,
    /// The plant's body-damping factor per period, `q̇ ← s q̇` before the forces act (1: none;
    /// `ambf_model::Model::uniform_body_damping_factor` for AMBF's).
    pub damping_factor: f64,
}

/// The estimator's state: its scratch and the last state (tree length nv; m coordinates).
pub struct WrenchEstimator {
    residual: Vec<f64>,
    qdd: Vec<f64>,
    q_last: Vec<f64>,
    qd_last: Vec<f64>,
    have_last: bool,
}

impl WrenchEstimator {
    /// For a model of `nv` joints and a view with `m` coordinates.
    pub fn new(nv: usize, m: usize) -> Self {
        WrenchEstimator {
            residual: vec![0.0; m],
            qdd: vec![0.0; m],
            q_last: vec![0.0; nv],
            qd_last: vec![0.0; nv],
            have_last: false,
        }
    }

    /// Forgets the last state (the next estimate is quasi-static).
    pub fn reset(&mut self) {
        self.have_last = false;
    }

    /// The tool wrench the environment applies, `F = (J Jᵀ)⁺ J (M q̈ + h − u)` (see the module
    /// documentation), with the joint commands `tau` (model order, length nv) acting over the
    /// last period and (q, q̇) the tree state it ended in. With the plant's `step`, over that
    /// period: the equation is evaluated where the period began, at the last call's state
    /// (q_{k−1}, q̇_{k−1}), with `q̈ = (q̇_k − s q̇_{k−1}) / Δt` (the first call, and `None`, are
    /// quasi-static at (q, q̇)). Nothing allocates.
    pub fn estimate<V: DynamicsView + ?Sized>(
        &mut self,
        view: &mut V,
        tool: &ToolFrame,
        q: &[f64],
        qd: &[f64],
        tau: &[f64],
        step: Option<PlantStep>,
    ) -> Result<Vec6, LoopError> {
        let dynamic = match step {
            Some(PlantStep {
                period,
                damping_factor: s,
            }) if self.have_last && period > 0.0 => {
                for (a, &k) in self.qdd.iter_mut().zip(view.coordinates()) {
                    *a = (qd[k] - s * self.qd_last[k]) / period;
                }
                true
            }
            _ => {
                self.qdd.fill(0.0);
                false
            }
        };
        let r = if dynamic {
            let (ql, qdl) = (
                std::mem::take(&mut self.q_last),
                std::mem::take(&mut self.qd_last),
            );
            let r = self.residual_wrench(view, tool, &ql, &qdl, tau);
            (self.q_last, self.qd_last) = (ql, qdl);
            r
        } else {
            self.residual_wrench(view, tool, q, qd, tau)
        };
        self.q_last.copy_from_slice(q);
        self.qd_last.copy_from_slice(qd);
        self.have_last = true;
        r
    }

    /// `(J Jᵀ)⁺ J (M q̈ + h − u)` at the tree state (q, q̇), q̈ in `self.qdd`.
    fn residual_wrench<V: DynamicsView + ?Sized>(
        &mut self,
        view: &mut V,
        tool: &ToolFrame,
        q: &[f64],
        qd: &[f64],
        tau: &[f64],
    ) -> Result<Vec6, LoopError> {
        view.set_state(q, qd)?;
        view.generalized_forces(tau, &mut self.residual)?;
        let id = view.inverse_dynamics(&self.qdd)?;
        for (r, id) in self.residual.iter_mut().zip(id.iter()) {
            *r = id - *r;
        }
        let (_, j, _) = view.tool_jacobian(tool)?;
        let mut jr = Vec6::zeros();
        let mut jjt = Mat6::zeros();
        for (c, r) in self.residual.iter().enumerate() {
            let col = j.column(c);
            jr += col * *r;
            jjt += col * col.transpose();
        }
        Ok(pseudo_inverse_apply(&jjt, &jr))
    }
}

/// `A⁺ b` for a symmetric positive semidefinite 6 × 6 `A`, by its eigen-decomposition with the
/// eigenvalues below [`RANK_TOL`] × the largest dropped.
fn pseudo_inverse_apply(a: &Mat6, b: &Vec6) -> Vec6 {
    let eig = a.symmetric_eigen();
    let largest = eig.eigenvalues.amax();
    let mut x = Vec6::zeros();
    if largest.is_finite() && largest > 0.0 {
        for (k, &l) in eig.eigenvalues.iter().enumerate() {
            if l > RANK_TOL * largest {
                let v = eig.eigenvectors.column(k);
                x += v * (v.dot(b) / l);
            }
        }
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pseudo_inverse_is_the_inverse_at_full_rank_and_least_norm_below() {
        // A full-rank SPD matrix: A⁺ b solves A x = b.
        let m = Mat6::from_fn(|r, c| ((r * 7 + c * 3) % 5) as f64 - 2.0);
        let a = m * m.transpose() + Mat6::identity();
        let b = Vec6::new(1.0, -2.0, 0.5, 3.0, 0.0, -1.0);
        let x = pseudo_inverse_apply(&a, &b);
        assert!((a * x - b).amax() < 1e-10, "{}", (a * x - b).amax());
        // Rank 2: A = u uᵀ + v vᵀ; b in its range; x = A⁺ b lies in the range too.
        let u = Vec6::new(1.0, 0.0, 2.0, 0.0, 0.0, 1.0);
        let v = Vec6::new(0.0, 1.0, 0.0, -1.0, 0.0, 0.0);
        let a = u * u.transpose() + v * v.transpose();
        let b = u * 2.0 - v * 0.5;
        let x = pseudo_inverse_apply(&a, &b);
        assert!((a * x - b).amax() < 1e-12);
        // Least norm: x has no component orthogonal to span{u, v}.
        let w = Vec6::new(0.0, 0.0, 0.0, 0.0, 1.0, 0.0);
        assert!(x.dot(&w).abs() < 1e-12);
    }
}
