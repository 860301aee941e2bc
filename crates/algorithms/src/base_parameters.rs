//! The base (identifiable) inertial parameters of a tree: the combinations of the link
//! parameters π that the joint torques determine (Gautier 1990, numerical method; Khalil &
//! Dombre, ch. 12).
//!
//! The regressors `Y(q_k, q̇_k, q̈_k)` of many random states are stacked into W; QR with column
//! pivoting, `W P = Q R`, ranks the columns. With r the numerical rank and `R = [R₁ R₂]` split
//! after the r independent columns, every torque is `W π = W₁ β` with the base parameters
//! `β = π₁ + R₁⁻¹ R₂ π₂` (π₁ the independent parameters, π₂ the others): each base parameter
//! is one independent parameter plus a fixed combination of dependent ones. A parameter that
//! no torque sees (its column of W is zero, e.g. the inertia of a link about an axis its
//! joint cannot turn it about) has no base parameter at all.
use crate::regressor::{joint_torque_regressor, LINK_PARAMETERS};
use crate::Data;
use ambf_model::Model;
use nalgebra::DMatrix;

/// The names of a link's ten parameters, in the regressor's order.
pub const PARAMETER_NAMES: [&str; LINK_PARAMETERS] = [
    "m", "mx", "my", "mz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz",
];

/// What the joint torques determine of π.
#[derive(Clone, Debug)]
pub struct BaseParameters {
    /// The parameters (indices into π) that stand for a base parameter each, in order.
    pub independent: Vec<usize>,
    /// β = K π (r × 10 nv): row i is base parameter i, 1 at `independent[i]` and the
    /// weights of the dependent parameters folded into it.
    pub combination: DMatrix<f64>,
    /// The numerical rank tolerance used, relative to the largest |R_ii|.
    pub tolerance: f64,
    /// |R_ii| of the pivoted QR, in pivot order (the rank is where they drop).
    pub diagonal: Vec<f64>,
}

impl BaseParameters {
    /// The number of base parameters.
    pub fn len(&self) -> usize {
        self.independent.len()
    }
    /// Whether the torques determine nothing (a model without mass, or no joints).
    pub fn is_empty(&self) -> bool {
        self.independent.is_empty()
    }
    /// β = K π.
    pub fn of(&self, pi: &[f64]) -> Vec<f64> {
        (0..self.len())
            .map(|i| {
                self.combination
                    .row(i)
                    .iter()
                    .zip(pi)
                    .map(|(k, p)| k * p)
                    .sum()
            })
            .collect()
    }
    /// Base parameter i written out: `Izz[link3] + 0.25·m[link4] − 1.0·mx[link4]` (weights
    /// below `1e-10` of the largest left out); columns past the rigid-body ones are `p{k}`.
    pub fn describe(&self, model: &Model, i: usize) -> String {
        self.describe_with(i, |p| {
            let link = p / LINK_PARAMETERS + 1;
            match model.link_names.get(link) {
                Some(l) if link <= model.nv => {
                    format!("{}[{l}]", PARAMETER_NAMES[p % LINK_PARAMETERS])
                }
                _ => format!("p{p}"),
            }
        })
    }

    /// Base parameter i written out with the column names of `name`.
    pub fn describe_with(&self, i: usize, name: impl Fn(usize) -> String) -> String {
        let row = self.combination.row(i);
        let scale = row.amax().max(1.0);
        let mut s = name(self.independent[i]);
        for (p, &w) in row.iter().enumerate() {
            if p == self.independent[i] || w.abs() <= 1e-10 * scale {
                continue;
            }
            let sign = if w < 0.0 { '−' } else { '+' };
            s += &format!(" {sign} {:.6}·{}", w.abs(), name(p));
        }
        s
    }
}

/// The base parameters of `model` from the regressors at `states` (q, q̇, q̈ triples, model
/// order; a few times more rows than 10 nv, spread over the joint ranges), with numerical
/// rank tolerance `tolerance` relative to the largest |R_ii| (1e-8 is a fair default).
pub fn base_parameters(
    model: &Model,
    data: &mut Data,
    states: &[(Vec<f64>, Vec<f64>, Vec<f64>)],
    tolerance: f64,
) -> Result<BaseParameters, crate::DynamicsError> {
    let (n, np) = (model.nv, LINK_PARAMETERS * model.nv);
    let mut w = DMatrix::zeros(n * states.len(), np);
    for (k, (q, qd, qdd)) in states.iter().enumerate() {
        let y = joint_torque_regressor(model, data, q, qd, qdd)?;
        w.view_mut((k * n, 0), (n, np)).copy_from(y);
    }
    Ok(base_parameters_of(w, tolerance))
}

/// The base parameters of any stacked regressor W (rows: samples, columns: parameters; the
/// rigid-body columns of [`joint_torque_regressor`] and any others, e.g. friction), with
/// numerical rank tolerance `tolerance` relative to the largest |R_ii|.
pub fn base_parameters_of(w: DMatrix<f64>, tolerance: f64) -> BaseParameters {
    let np = w.ncols();
    let qr = w.col_piv_qr();
    let r = qr.r();
    let mut perm = nalgebra::DVector::from_iterator(np, (0..np).map(|i| i as f64));
    qr.p().permute_rows(&mut perm);
    let order: Vec<usize> = perm.iter().map(|&x| x as usize).collect();
    let diagonal: Vec<f64> = (0..r.nrows().min(np)).map(|i| r[(i, i)].abs()).collect();
    let top = diagonal.first().copied().unwrap_or(0.0);
    let rank = diagonal
        .iter()
        .take_while(|&&d| top > 0.0 && d > tolerance * top)
        .count();
    // β = π₁ + R₁⁻¹ R₂ π₂ in pivot order, then back to parameter indices.
    let r1 = r.view((0, 0), (rank, rank)).into_owned();
    let r2 = r.view((0, rank), (rank, np - rank)).into_owned();
    let folded = r1
        .solve_upper_triangular(&r2)
        .unwrap_or_else(|| DMatrix::zeros(rank, np - rank));
    let mut combination = DMatrix::zeros(rank, np);
    for i in 0..rank {
        combination[(i, order[i])] = 1.0;
        for (c, &p) in order[rank..].iter().enumerate() {
            combination[(i, p)] = folded[(i, c)];
        }
    }
    BaseParameters {
        independent: order[..rank].to_vec(),
        combination,
        tolerance,
        diagonal,
    }
}
