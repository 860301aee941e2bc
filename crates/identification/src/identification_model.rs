//! The identification model of a robot: `τ = Φ(q, q̇, q̈) θ`, θ = [π; joint terms].
//!
//! Rows: the driven joints — every joint of a tree, the actuated joints of a closed arm, where
//! the rigid-body block is `Y_a = Gᵀ Y` at the closed motion (virtual work). Columns: the ten
//! inertial parameters of every link (`LINK_PARAMETERS · nv`), then per driven joint, in row
//! order, the chosen [`JointTerms`].
use crate::joint_terms::{JointFriction, JointTerms};
use ambf_algorithms::{
    closed_torque_regressor, joint_torque_regressor, model_parameters, solve_closure, velocity_map,
    ActuationMap, Data, LoopData, LoopError, LINK_PARAMETERS, PARAMETER_NAMES,
};
use ambf_model::Model;
use nalgebra::DMatrix;

/// Φ of one robot (see the module documentation).
pub struct IdentificationModel {
    model: Model,
    terms: JointTerms,
    data: Data,
    loops: Option<LoopData>,
    driven: Vec<usize>,
    phi: DMatrix<f64>,
    q: Vec<f64>,
    qd_a: Vec<f64>,
    qdd_a: Vec<f64>,
    actuation: ActuationMap,
    u_tree: Vec<f64>,
    tau_tree: Vec<f64>,
    tau_driven: Vec<f64>,
}

impl IdentificationModel {
    /// The model's identification model: on the tree, or (`closed`, for a model with loops)
    /// in the actuated coordinates of the closed mechanism.
    pub fn new(model: Model, terms: JointTerms, closed: bool) -> Self {
        let loops = (closed && !model.loops.is_empty()).then(|| LoopData::new(&model));
        let driven = match &loops {
            Some(ld) => ld.actuated.clone(),
            None => (0..model.nv).collect(),
        };
        let cols = LINK_PARAMETERS * model.nv + terms.len() * driven.len();
        let (n, m) = (model.nv, driven.len());
        Self {
            data: Data::new(&model),
            phi: DMatrix::zeros(m, cols),
            q: vec![0.0; n],
            qd_a: vec![0.0; m],
            qdd_a: vec![0.0; m],
            actuation: ActuationMap::new(&model),
            u_tree: vec![0.0; n],
            tau_tree: vec![0.0; n],
            tau_driven: vec![0.0; m],
            model,
            terms,
            loops,
            driven,
        }
    }

    /// The driven joints (model indices): the rows of Φ.
    pub fn driven(&self) -> &[usize] {
        &self.driven
    }

    /// The number of parameters (the columns of Φ).
    pub fn parameters(&self) -> usize {
        self.phi.ncols()
    }

    /// Column p's name: `Izz[link]` for an inertial parameter, `fv[joint]` for a joint term.
    pub fn parameter_name(&self, p: usize) -> String {
        let rigid = LINK_PARAMETERS * self.model.nv;
        if p < rigid {
            let link = p / LINK_PARAMETERS + 1;
            return format!(
                "{}[{}]",
                PARAMETER_NAMES[p % LINK_PARAMETERS],
                self.model.link_names[link]
            );
        }
        let names = self.terms.names();
        let (row, t) = ((p - rigid) / names.len(), (p - rigid) % names.len());
        format!(
            "{}[{}]",
            names[t],
            self.model.joints[self.driven[row] + 1].name
        )
    }

    /// θ of the model with the per-joint terms `friction` (model order).
    pub fn parameters_of(&self, friction: &JointFriction) -> Vec<f64> {
        let mut theta = model_parameters(&self.model);
        for &k in &self.driven {
            theta.extend(friction.parameters(&self.terms, k));
        }
        theta
    }

    /// Φ at the state (q, q̇, q̈) (model order; on a closed arm the passive entries of q are
    /// the closure's starting guess, and only the actuated entries of q̇, q̈ are read).
    pub fn regressor(
        &mut self,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
    ) -> Result<&DMatrix<f64>, LoopError> {
        let (n, m) = (self.model.nv, self.driven.len());
        let rigid = LINK_PARAMETERS * n;
        self.q.copy_from_slice(q);
        match &mut self.loops {
            Some(ld) => {
                solve_closure(&self.model, &mut self.data, ld, &mut self.q, 1e-12, 50)?;
                for (c, &k) in self.driven.iter().enumerate() {
                    self.qd_a[c] = qd[k];
                    self.qdd_a[c] = qdd[k];
                }
                let ya = closed_torque_regressor(
                    &self.model,
                    &mut self.data,
                    ld,
                    &self.q,
                    &self.qd_a,
                    &self.qdd_a,
                )?;
                self.phi.view_mut((0, 0), (m, rigid)).copy_from(ya);
            }
            None => {
                let y = joint_torque_regressor(&self.model, &mut self.data, q, qd, qdd)?;
                self.phi.view_mut((0, 0), (m, rigid)).copy_from(y);
            }
        }
        let t = self.terms.len();
        let mut cols = [0.0; 4];
        for (r, &k) in self.driven.iter().enumerate() {
            for c in rigid..self.phi.ncols() {
                self.phi[(r, c)] = 0.0;
            }
            self.terms.columns(self.q[k], qd[k], &mut cols[..t]);
            for (j, v) in cols[..t].iter().enumerate() {
                self.phi[(r, rigid + r * t + j)] = *v;
            }
        }
        Ok(&self.phi)
    }

    /// The closed configuration of the last [`IdentificationModel::regressor`] call (the
    /// state as given, on a tree).
    pub fn configuration(&self) -> &[f64] {
        &self.q
    }

    /// The driven joints' generalized efforts (the rows' left-hand side τ) that the effort
    /// commands `u` (model order; only the driven entries are read) produce at the state of
    /// the last [`IdentificationModel::regressor`] call: `B(q) u` on a tree, `Gᵀ B(q) S_a u_a`
    /// on a closed arm, B the robot's actuation map (AMBF's sliders push at their bodies'
    /// COMs; otherwise B = I).
    pub fn efforts(&mut self, u: &[f64]) -> Result<&[f64], LoopError> {
        self.u_tree.fill(0.0);
        for &k in &self.driven {
            self.u_tree[k] = u[k];
        }
        if self.actuation.is_identity() {
            self.tau_tree.copy_from_slice(&self.u_tree);
        } else {
            self.actuation
                .update(&self.model, &mut self.data, &self.q)?;
            self.actuation.apply(&self.u_tree, &mut self.tau_tree);
        }
        match &mut self.loops {
            Some(ld) => {
                let g = velocity_map(&self.model, &mut self.data, ld, &self.q)?;
                for (c, t) in self.tau_driven.iter_mut().enumerate() {
                    *t = (0..self.model.nv)
                        .map(|r| g[(r, c)] * self.tau_tree[r])
                        .sum();
                }
            }
            None => {
                for (t, &k) in self.tau_driven.iter_mut().zip(&self.driven) {
                    *t = self.tau_tree[k];
                }
            }
        }
        Ok(&self.tau_driven)
    }

    /// The model.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// The joint terms.
    pub fn terms(&self) -> JointTerms {
        self.terms
    }

    /// Φ of many samples stacked, sample after sample.
    pub fn stack(
        &mut self,
        samples: &[(Vec<f64>, Vec<f64>, Vec<f64>)],
    ) -> Result<DMatrix<f64>, LoopError> {
        let (m, p) = (self.driven.len(), self.parameters());
        let mut w = DMatrix::zeros(m * samples.len(), p);
        for (s, (q, qd, qdd)) in samples.iter().enumerate() {
            let phi = self.regressor(q, qd, qdd)?;
            w.view_mut((s * m, 0), (m, p)).copy_from(phi);
        }
        Ok(w)
    }
}
