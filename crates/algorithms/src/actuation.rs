//! The actuation map B(q): the generalized forces of the joints' effort commands,
//! `τ = B(q) u`, for the semantics of `ambf_model::EffortApplication`.
//!
//! Column k of B is `e_k` for a generalized effort. For AMBF's slider it is the generalized
//! force of the unit force pair `+â` at the child body's COM `c_c` and `−â` at the parent
//! body's COM `c_p` (world points, â the slider's world axis): row j is
//!
//! - revolute j (world axis `a_j` through `p_j`): `a_j·((c − p_j) × â)` summed over the
//!   points c that j moves, with the sign of their force; where j moves both it is
//!   `a_j·((c_c − c_p) × â)`, the couple of the pair;
//! - prismatic j: `a_j·â` for the point j moves alone, 0 where it moves both (a translation
//!   sees no net force).
//!
//! Only the slider itself lies between its two bodies, so a slider's row of B holds its own
//! diagonal entry alone (`â·â = 1` in the normal orientation) and
//! `u = B⁻¹ τ` is explicit: `u_s = τ_s / B_ss` for the sliders, `u_j = τ_j − Σ_s B_js u_s` for
//! the others. On a closed mechanism in actuated coordinates (`τ_a = Gᵀ B S_a u_a`,
//! `Sᵀ_a G = I`) the sliders' entries solve a k × k system, k the number of actuated sliders.
use crate::{forward_kinematics, Data, DynamicsError};
use ambf_model::{EffortApplication, LinkPoint, Model};
use ambf_spatial::Vec3;
use nalgebra::DMatrix;

/// Which of a slider's two bodies joint j moves.
#[derive(Clone, Copy, Debug)]
enum Moves {
    Child,
    Parent,
    Both,
}

/// One column of B that is not a unit vector.
#[derive(Clone, Debug)]
struct SliderColumn {
    coordinate: usize,
    parent: LinkPoint,
    child: LinkPoint,
    /// The joints that move either body, with which.
    rows: Vec<(usize, Moves)>,
    /// The column's entries at those rows, at the last `update`.
    values: Vec<f64>,
}

/// B(q) of a model (see the module documentation). Nothing allocates after
/// [`ActuationMap::new`].
#[derive(Clone, Debug)]
pub struct ActuationMap {
    sliders: Vec<SliderColumn>,
    // closed-mechanism scratch: W (n_a × k), the k × k system and its right-hand side
    w: DMatrix<f64>,
    system: DMatrix<f64>,
    rhs: Vec<f64>,
}

impl ActuationMap {
    /// The map of `model`'s [`EffortApplication`]s.
    pub fn new(model: &Model) -> Self {
        let sliders: Vec<SliderColumn> = model
            .effort_application
            .iter()
            .enumerate()
            .filter_map(|(k, e)| match *e {
                EffortApplication::CentralForces { parent, child } => {
                    let rows: Vec<(usize, Moves)> = (0..model.nv)
                        .filter_map(|j| {
                            let c = child.link != 0 && model.supports(j + 1, child.link);
                            let p = parent.link != 0 && model.supports(j + 1, parent.link);
                            match (c, p) {
                                (true, true) => Some((j, Moves::Both)),
                                (true, false) => Some((j, Moves::Child)),
                                (false, true) => Some((j, Moves::Parent)),
                                (false, false) => None,
                            }
                        })
                        .collect();
                    Some(SliderColumn {
                        coordinate: k,
                        parent,
                        child,
                        values: vec![0.0; rows.len()],
                        rows,
                    })
                }
                EffortApplication::Generalized => None,
            })
            .collect();
        let k = sliders.len();
        Self {
            sliders,
            w: DMatrix::zeros(model.nv, k),
            system: DMatrix::zeros(k, k),
            rhs: vec![0.0; k],
        }
    }

    /// The map of `model` evaluated at q (`new`, then `update`; allocates: for one-off
    /// evaluations).
    pub fn at(model: &Model, data: &mut Data, q: &[f64]) -> Result<Self, DynamicsError> {
        let mut map = Self::new(model);
        map.update(model, data, q)?;
        Ok(map)
    }

    /// Whether B = I (no effort acts other than as its joint's generalized force).
    pub fn is_identity(&self) -> bool {
        self.sliders.is_empty()
    }

    /// Evaluates B at q (forward kinematics into `data.o_m_i`; nothing when B = I).
    pub fn update(
        &mut self,
        model: &Model,
        data: &mut Data,
        q: &[f64],
    ) -> Result<(), DynamicsError> {
        if self.is_identity() {
            return Ok(());
        }
        forward_kinematics(model, data, q)?;
        let o = &data.o_m_i;
        let world = |p: &LinkPoint| o[p.link].act_point(&p.point);
        for s in &mut self.sliders {
            let (cc, cp) = (world(&s.child), world(&s.parent));
            let axis = o[s.coordinate + 1].rot * Vec3::z();
            for ((j, moves), v) in s.rows.iter().zip(&mut s.values) {
                let link = &o[j + 1];
                let a_j = link.rot * Vec3::z();
                let revolute = model.kinds[j + 1] == ambf_model::JointKind::Revolute;
                let at = |c: Vec3| {
                    if revolute {
                        a_j.dot(&(c - link.trans).cross(&axis))
                    } else {
                        a_j.dot(&axis)
                    }
                };
                *v = match moves {
                    Moves::Child => at(cc),
                    Moves::Parent => -at(cp),
                    Moves::Both if revolute => a_j.dot(&(cc - cp).cross(&axis)),
                    Moves::Both => 0.0,
                };
            }
        }
        Ok(())
    }

    /// `τ = B u` at the last [`ActuationMap::update`] (tree coordinates).
    pub fn apply(&self, u: &[f64], tau: &mut [f64]) {
        tau.copy_from_slice(u);
        for s in &self.sliders {
            tau[s.coordinate] = 0.0;
        }
        for s in &self.sliders {
            let f = u[s.coordinate];
            for ((j, _), v) in s.rows.iter().zip(&s.values) {
                tau[*j] += v * f;
            }
        }
    }

    /// The diagonal entry `B_ss` of a slider, refused when it is not near ±1 (a slider whose
    /// effort does not move it along its own axis).
    fn diagonal(s: &SliderColumn) -> Result<f64, DynamicsError> {
        let d = s
            .rows
            .iter()
            .zip(&s.values)
            .find(|((j, _), _)| *j == s.coordinate)
            .map_or(0.0, |(_, v)| *v);
        if d.abs() > 0.5 {
            Ok(d)
        } else {
            Err(DynamicsError::SingularActuation)
        }
    }

    /// The commands `u = B⁻¹ τ` whose generalized forces are τ (tree coordinates).
    pub fn solve(&self, tau: &[f64], u: &mut [f64]) -> Result<(), DynamicsError> {
        u.copy_from_slice(tau);
        for s in &self.sliders {
            let us = tau[s.coordinate] / Self::diagonal(s)?;
            for ((j, _), v) in s.rows.iter().zip(&s.values) {
                u[*j] -= v * us;
            }
            u[s.coordinate] = us;
        }
        Ok(())
    }

    /// On a closed mechanism with velocity map `g` (n × n_a, `Sᵀ_a G = I`) and actuated
    /// coordinates `actuated`: the actuated commands `u_a` with `Gᵀ B S_a u_a = τ_a`. With σ
    /// the actuated sliders' commands and `W = Gᵀ(B − I) S_σ`, `(I + W_σ) σ = τ_σ` and
    /// `u_a = τ_a − W σ`. Sliders that are not actuated receive no command and are skipped.
    pub fn solve_closed(
        &mut self,
        g: &DMatrix<f64>,
        actuated: &[usize],
        tau_a: &[f64],
        u_a: &mut [f64],
    ) -> Result<(), DynamicsError> {
        u_a.copy_from_slice(tau_a);
        if self.is_identity() {
            return Ok(());
        }
        let na = actuated.len();
        // Column c of W: Gᵀ times the slider's column of B without its unit diagonal.
        let mut cols = 0;
        for s in &self.sliders {
            let Some(a_s) = actuated.iter().position(|&k| k == s.coordinate) else {
                continue;
            };
            for r in 0..na {
                let mut acc = 0.0;
                for ((j, _), v) in s.rows.iter().zip(&s.values) {
                    acc += g[(*j, r)] * v;
                }
                self.w[(r, cols)] = acc - if r == a_s { 1.0 } else { 0.0 };
            }
            self.rhs[cols] = tau_a[a_s];
            cols += 1;
        }
        if cols == 0 {
            return Ok(());
        }
        // The k × k system (I + W_σ) σ = τ_σ: rows at the actuated sliders' positions.
        let mut row = 0;
        for s in &self.sliders {
            let Some(a_s) = actuated.iter().position(|&k| k == s.coordinate) else {
                continue;
            };
            for c in 0..cols {
                self.system[(row, c)] = self.w[(a_s, c)] + if row == c { 1.0 } else { 0.0 };
            }
            row += 1;
        }
        gauss_in_place(&mut self.system, &mut self.rhs, cols)?;
        for (r, u) in u_a.iter_mut().enumerate() {
            for c in 0..cols {
                *u -= self.w[(r, c)] * self.rhs[c];
            }
        }
        let mut c = 0;
        for s in &self.sliders {
            if let Some(a_s) = actuated.iter().position(|&k| k == s.coordinate) {
                u_a[a_s] = self.rhs[c];
                c += 1;
            }
        }
        Ok(())
    }

    /// B at the last [`ActuationMap::update`] as a dense n × n matrix (allocates).
    pub fn matrix(&self, nv: usize) -> DMatrix<f64> {
        let mut b = DMatrix::identity(nv, nv);
        for s in &self.sliders {
            b[(s.coordinate, s.coordinate)] = 0.0;
            for ((j, _), v) in s.rows.iter().zip(&s.values) {
                b[(*j, s.coordinate)] += v;
            }
        }
        b
    }
}

/// Solves the leading `k × k` block of `a` x = b in place (partial pivoting; x into `b`).
fn gauss_in_place(a: &mut DMatrix<f64>, b: &mut [f64], k: usize) -> Result<(), DynamicsError> {
    for c in 0..k {
        let p = (c..k)
            .max_by(|&i, &j| a[(i, c)].abs().total_cmp(&a[(j, c)].abs()))
            .unwrap_or(c);
        let pivot = a[(p, c)].abs();
        if pivot.is_nan() || pivot <= 1e-12 {
            return Err(DynamicsError::SingularActuation);
        }
        if p != c {
            a.swap_rows(p, c);
            b.swap(p, c);
        }
        for r in c + 1..k {
            let f = a[(r, c)] / a[(c, c)];
            for cc in c..k {
                a[(r, cc)] -= f * a[(c, cc)];
            }
            b[r] -= f * b[c];
        }
    }
    for c in (0..k).rev() {
        let mut x = b[c];
        for cc in c + 1..k {
            x -= a[(c, cc)] * b[cc];
        }
        b[c] = x / a[(c, c)];
    }
    Ok(())
}
