//! Identification from motion logs: the base parameters of the identification model that the
//! logged efforts determine, their least-squares estimate, and a full parameter vector that
//! agrees with it.
//!
//! 1. The base parameters are structural: the pivoted QR of Φ stacked at random states over
//!    the joint ranges (closed arms: closed) says which combinations any motion determines.
//! 2. Every log row becomes a sample ([`crate::samples`]), its rows `Φ_b θ_b = τ` with τ the
//!    driven joints' generalized efforts of the commands ([`IdentificationModel::efforts`]).
//! 3. OLS or WLS on those rows: stacked and solved by SVD while they fit in
//!    [`STACKED_LIMIT_BYTES`] (exact at any conditioning), else through each joint's normal
//!    equations (fast; the error grows with the condition number squared).
//! 4. The full θ̂ closest to the model's own θ₀ that has the estimated base parameters,
//!    `θ̂ = θ₀ + Kᵀ(K Kᵀ)⁻¹(β̂ − K θ₀)` (K the base combination): what is not identifiable
//!    stays at the file's values. It is not checked for physical consistency here.
use crate::estimate::{ordinary, weighted, Estimate, LeastSquares, NormalEquations, StackedRows};
use crate::preprocess::{samples, Preprocessing, Sample};
use crate::rng::Lcg;
use crate::{IdentificationModel, JointTerms, MotionLog};
use ambf_algorithms::{base_parameters_of, solve_closure, BaseParameters, Data, LoopData};
use ambf_model::Model;
use nalgebra::{DMatrix, DVector};

/// The most memory a stacked base regressor may take before the normal equations are used
/// (20 MB: about 8000 samples of the KUKA; its SVD then takes about 0.1 s, while the normal
/// equations of a minute at 1 kHz take well under a second).
pub const STACKED_LIMIT_BYTES: usize = 20 << 20;

/// The estimator.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Method {
    /// Ordinary least squares.
    #[default]
    Ordinary,
    /// Weighted least squares, each joint by its own noise level.
    Weighted,
    /// Ordinary least squares with every link kept a rigid body (log-Cholesky;
    /// [`crate::consistent_estimate`]); the standard deviations are the unconstrained OLS's.
    Consistent,
}

impl std::str::FromStr for Method {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "ols" => Ok(Self::Ordinary),
            "wls" => Ok(Self::Weighted),
            "consistent" => Ok(Self::Consistent),
            _ => Err(format!(
                "the method must be 'ols', 'wls' or 'consistent', got {s:?}"
            )),
        }
    }
}

/// What to identify and how.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IdentifyOptions {
    /// The per-joint terms beside the rigid bodies.
    pub terms: JointTerms,
    /// Identify a model with loops in its actuated coordinates (else its tree).
    pub closed: bool,
    /// The estimator.
    pub method: Method,
    /// How the logs become samples.
    pub preprocessing: Preprocessing,
}

/// What to identify from log files, as the interfaces take it ([`identify_files`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IdentifySettings {
    /// The per-joint terms beside the rigid bodies.
    pub terms: JointTerms,
    /// A model with loops in its actuated coordinates (else its tree).
    pub closed: bool,
    /// The estimator.
    pub method: Method,
    /// The zero-phase low-pass cutoff on q (Hz), if any.
    pub cutoff_hz: Option<f64>,
    /// Rows between a logged command and the step it acts in.
    pub effort_delay: usize,
    /// Rows dropped at each end.
    pub trim: usize,
    /// The plant damps every body's twist by the model's (uniform) body damping.
    pub body_damping: bool,
}

/// Reads the logs (all at one step), takes the plant's damping factor from the model, and
/// identifies (see [`identify`]); refuses an estimate that is not finite. Returns the logs
/// read, for predictions on them.
pub fn identify_files(
    model: Model,
    paths: &[std::path::PathBuf],
    s: &IdentifySettings,
) -> Result<(Identification, IdentifyOptions, Vec<MotionLog>), String> {
    let logs = paths
        .iter()
        .map(|p| MotionLog::read(p).map_err(|e| e.to_string()))
        .collect::<Result<Vec<_>, _>>()?;
    let Some(first) = logs.first() else {
        return Err("no log to identify from".into());
    };
    let dt = first.dt;
    if let Some(l) = logs.iter().find(|l| ((l.dt - dt) / dt).abs() > 1e-3) {
        return Err(format!(
            "{}: its step {} s differs from {}'s {dt} s",
            l.source.display(),
            l.dt,
            first.source.display()
        ));
    }
    let damping_factor = if s.body_damping {
        model.uniform_body_damping_factor(dt).map_err(|e| {
            format!(
                "{}: {e} (or identify without body damping)",
                model.source.display()
            )
        })?
    } else {
        1.0
    };
    let opts = IdentifyOptions {
        terms: s.terms,
        closed: s.closed,
        method: s.method,
        preprocessing: Preprocessing {
            cutoff_hz: s.cutoff_hz,
            effort_delay: s.effort_delay,
            damping_factor,
            trim: s.trim,
        },
    };
    let ident = identify(model, &logs, &opts)?;
    let e = &ident.estimate;
    let finite = e
        .beta
        .iter()
        .chain(&e.std)
        .chain(&ident.theta)
        .chain([&e.condition, &e.residual_rms])
        .all(|x| x.is_finite());
    if !finite {
        return Err(
            "the estimate is not finite: the logs do not determine the base parameters".into(),
        );
    }
    Ok((ident, opts, logs))
}

/// The result of [`identify`].
pub struct Identification {
    /// The identification model (for predictions).
    pub model: IdentificationModel,
    /// The base parameters.
    pub base: BaseParameters,
    /// Their estimate.
    pub estimate: Estimate,
    /// θ₀: the model's own parameters (inertial, then the joint terms at zero).
    pub prior: Vec<f64>,
    /// θ̂: the full parameters closest to θ₀ with the estimated base parameters.
    pub theta: Vec<f64>,
    /// The samples used.
    pub samples: usize,
    /// Per driven joint: the RMS residual the model file's own parameters leave on the same
    /// rows (against the estimate's `joint_residual_rms`: what the identification explains).
    pub prior_residual_rms: Vec<f64>,
}

/// The base parameters of `id` from random states (see the module documentation).
pub fn structural_base_parameters(id: &mut IdentificationModel) -> Result<BaseParameters, String> {
    let model = id.model().clone();
    let n = model.nv;
    let count = 4 * id.parameters() / id.driven().len().max(1) + 20;
    let mut r = Lcg(0x5eed);
    let mut data = Data::new(&model);
    let mut loops =
        (!model.loops.is_empty() && id.driven().len() < n).then(|| LoopData::new(&model));
    let mut states = Vec::with_capacity(count);
    let mut tries = 0;
    while states.len() < count {
        tries += 1;
        if tries > 20 * count {
            return Err("the loops could not be closed at random poses".into());
        }
        let mut q = model.neutral();
        for &k in id.driven() {
            let (lo, hi) = (model.lower[k].max(-1.5), model.upper[k].min(1.5));
            q[k] = lo + (hi - lo) * (0.1 + 0.8 * r.u());
        }
        if let Some(ld) = loops.as_mut() {
            if solve_closure(&model, &mut data, ld, &mut q, 1e-12, 50).is_err() {
                continue;
            }
        }
        let qd: Vec<f64> = (0..n).map(|_| 2.0 * r.u() - 1.0).collect();
        let qdd: Vec<f64> = (0..n).map(|_| 4.0 * r.u() - 2.0).collect();
        states.push((q, qd, qdd));
    }
    let w = id.stack(&states).map_err(|e| e.to_string())?;
    Ok(base_parameters_of(w, 1e-8))
}

/// The rows of one sample, pushed into `sink(joint, base row, τ)`.
/// `rows` holds the sample's base rows (joints × r, row after row) between the calls.
fn sample_rows(
    id: &mut IdentificationModel,
    base: &BaseParameters,
    s: &Sample,
    mut sink: impl FnMut(usize, &[f64], f64),
    rows: &mut Vec<f64>,
) -> Result<(), String> {
    let r = base.len();
    let phi = id
        .regressor(&s.q, &s.qd, &s.qdd)
        .map_err(|e| e.to_string())?;
    rows.clear();
    for j in 0..phi.nrows() {
        rows.extend(base.independent.iter().map(|&c| phi[(j, c)]));
    }
    let tau = id.efforts(&s.u).map_err(|e| e.to_string())?;
    for (j, t) in tau.iter().enumerate() {
        sink(j, &rows[j * r..(j + 1) * r], *t);
    }
    Ok(())
}

/// Identifies `model`'s base parameters from `logs` (see the module documentation).
pub fn identify(
    model: Model,
    logs: &[MotionLog],
    opts: &IdentifyOptions,
) -> Result<Identification, String> {
    if logs.is_empty() {
        return Err("no log to identify from".into());
    }
    let closed = opts.closed && !model.loops.is_empty();
    let mut id = IdentificationModel::new(model.clone(), opts.terms, closed);
    let base = structural_base_parameters(&mut id)?;
    let all: Vec<Vec<Sample>> = logs
        .iter()
        .map(|log| samples(log, &model, &opts.preprocessing))
        .collect::<Result<_, _>>()?;
    let count: usize = all.iter().map(Vec::len).sum();
    let joints = id.driven().len();
    let r = base.len();
    let mut row = Vec::with_capacity(r);
    let fail = |e: String| format!("the logs' samples could not be evaluated: {e}");
    let prior = id.parameters_of(&Default::default());
    let beta_prior = DVector::from_vec(base.of(&prior));
    let prior_rms = |p: &dyn Fn(usize, &DVector<f64>) -> f64| -> Vec<f64> {
        (0..joints)
            .map(|j| (p(j, &beta_prior) / count.max(1) as f64).sqrt())
            .collect()
    };
    let (estimate, prior_residual_rms) = if count * joints * r * 8 <= STACKED_LIMIT_BYTES {
        let mut wb = DMatrix::zeros(count * joints, r);
        let mut tau = vec![0.0; count * joints];
        let mut k = 0;
        for s in all.iter().flatten() {
            sample_rows(
                &mut id,
                &base,
                s,
                |_, phi, t| {
                    wb.row_mut(k).copy_from_slice(phi);
                    tau[k] = t;
                    k += 1;
                },
                &mut row,
            )
            .map_err(fail)?;
        }
        let rows = StackedRows::new(wb, &tau, joints).ok_or("no rows")?;
        (
            run(&rows, opts.method, &base, &prior, model.nv),
            prior_rms(&|j, b| rows.residual(j, b)),
        )
    } else {
        let mut ne = NormalEquations::new(r, joints);
        for s in all.iter().flatten() {
            sample_rows(
                &mut id,
                &base,
                s,
                |j, phi, t| ne.add_row(j, phi.iter().copied(), t),
                &mut row,
            )
            .map_err(fail)?;
        }
        ne.finish();
        (
            run(&ne, opts.method, &base, &prior, model.nv),
            prior_rms(&|j, b| ne.residual(j, b)),
        )
    };
    let estimate = estimate.ok_or_else(|| {
        format!(
            "{count} samples of {joints} joints do not determine the {r} base parameters (too few, or the motion does not excite them: give more, or richer, motion)"
        )
    })?;
    let (estimate, consistent) = estimate;
    let theta = consistent.unwrap_or_else(|| closest_parameters(&base, &prior, &estimate.beta));
    Ok(Identification {
        model: id,
        base,
        estimate,
        prior,
        theta,
        samples: count,
        prior_residual_rms,
    })
}

/// The estimate, and for [`Method::Consistent`] the consistent θ̂ (β̂ and the residuals then
/// at it).
fn run(
    p: &impl LeastSquares,
    m: Method,
    base: &BaseParameters,
    prior: &[f64],
    links: usize,
) -> Option<(Estimate, Option<Vec<f64>>)> {
    match m {
        Method::Ordinary => ordinary(p).map(|e| (e, None)),
        Method::Weighted => weighted(p).map(|e| (e, None)),
        Method::Consistent => {
            let mut e = ordinary(p)?;
            let (r, z) = p.square_root(&vec![1.0; p.joints()])?;
            let c = crate::consistent_estimate(&r, &z, base, prior, links)?;
            let beta = DVector::from_column_slice(&c.beta);
            let rows: Vec<usize> = (0..p.joints()).map(|j| p.rows(j)).collect();
            let rss: Vec<f64> = (0..p.joints()).map(|j| p.residual(j, &beta)).collect();
            let total = rows.iter().sum::<usize>().max(1) as f64;
            e.residual_rms = (rss.iter().sum::<f64>() / total).sqrt();
            e.joint_residual_rms = rss
                .iter()
                .zip(&rows)
                .map(|(x, &n)| (x / n.max(1) as f64).sqrt())
                .collect();
            e.beta = c.beta;
            Some((e, Some(c.theta)))
        }
    }
}

/// `θ₀ + Kᵀ(K Kᵀ)⁻¹(β − K θ₀)`: the parameters nearest θ₀ whose base combination is β.
fn closest_parameters(base: &BaseParameters, prior: &[f64], beta: &[f64]) -> Vec<f64> {
    let k = &base.combination;
    let theta0 = DVector::from_column_slice(prior);
    let gap = DVector::from_column_slice(beta) - k * &theta0;
    let kkt = k * k.transpose();
    match kkt.cholesky() {
        Some(c) => (theta0 + k.transpose() * c.solve(&gap))
            .iter()
            .copied()
            .collect(),
        None => prior.to_vec(),
    }
}

/// Per sample of a prediction: the driven joints' measured and predicted efforts.
pub type PredictedSeries = Vec<(Vec<f64>, Vec<f64>)>;

/// Per driven joint of a prediction: the RMS of the efforts and of the prediction error.
#[derive(Clone, Debug, PartialEq)]
pub struct JointFit {
    /// RMS of the measured generalized efforts.
    pub effort_rms: f64,
    /// RMS of predicted minus measured.
    pub error_rms: f64,
}

impl Identification {
    /// Predicts the generalized efforts of `log` with β̂ and compares them with the log's,
    /// per driven joint; also returns the time series (t, measured, predicted) per sample.
    pub fn predict(
        &mut self,
        log: &MotionLog,
        p: &Preprocessing,
    ) -> Result<(Vec<JointFit>, PredictedSeries), String> {
        let model = self.model.model().clone();
        let list = samples(log, &model, p)?;
        let joints = self.model.driven().len();
        let beta = DVector::from_column_slice(&self.estimate.beta);
        let mut sums = vec![(0.0, 0.0); joints];
        let mut series = Vec::with_capacity(list.len());
        let mut row = Vec::new();
        for s in &list {
            let (mut measured, mut predicted) = (vec![0.0; joints], vec![0.0; joints]);
            sample_rows(
                &mut self.model,
                &self.base,
                s,
                |j, phi, t| {
                    let pr = DVector::from_column_slice(phi).dot(&beta);
                    measured[j] = t;
                    predicted[j] = pr;
                    sums[j].0 += t * t;
                    sums[j].1 += (pr - t) * (pr - t);
                },
                &mut row,
            )?;
            series.push((measured, predicted));
        }
        let n = list.len().max(1) as f64;
        Ok((
            sums.iter()
                .map(|(a, b)| JointFit {
                    effort_rms: (a / n).sqrt(),
                    error_rms: (b / n).sqrt(),
                })
                .collect(),
            series,
        ))
    }
}
