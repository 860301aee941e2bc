//! Excitation design: a periodic joint trajectory (`ambf_control::trajectory::JointFourier`,
//! Swevers et al. 1997) whose base regressor is well conditioned, within the joints' ranges
//! and a velocity bound.
//!
//! Every driven joint moves about the middle of its range. Its free coefficients are the
//! harmonics 2…L; the first harmonic is set so that the motion starts (and, after whole
//! periods, ends) at rest, `a_1 = −Σ_{l≥2} a_l`, `b_1 = −Σ_{l≥2} l·b_l`. Each candidate is scaled
//! per joint to use its range (less a margin) or the velocity bound, whichever binds first, so
//! every candidate is feasible. The objective is the condition number of the base regressor
//! stacked at evenly spaced times over one period; a (1+1) evolution strategy with the
//! one-fifth success rule (Rechenberg) searches the coefficients from a seeded start.
use crate::identify::structural_base_parameters;
use crate::rng::Lcg;
use crate::{IdentificationModel, JointTerms};
use ambf_algorithms::{solve_closure, Data, LoopData};
use ambf_control::trajectory::{JointFourier, JointTrajectory};
use ambf_model::Model;
use nalgebra::DMatrix;

/// What to design.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ExcitationOptions {
    /// The fundamental frequency (Hz): the period is its inverse.
    pub base_hz: f64,
    /// Harmonics per joint (≥ 2: the first is fixed by the rest conditions).
    pub harmonics: usize,
    /// The share of each joint's range (from the middle to either limit) left unused.
    pub margin: f64,
    /// The joint speed bound (rad/s; a joint whose half-range is under 1 rad, or 1 m, gets
    /// this times its half-range).
    pub max_velocity: f64,
    /// Evaluations of the search.
    pub iterations: usize,
    /// Regressor samples per period in the objective.
    pub samples: usize,
    /// The seed of the search.
    pub seed: u64,
}

impl Default for ExcitationOptions {
    fn default() -> Self {
        Self {
            base_hz: 0.2,
            harmonics: 5,
            margin: 0.1,
            max_velocity: 1.5,
            iterations: 300,
            samples: 80,
            seed: 1,
        }
    }
}

/// A designed excitation.
#[derive(Clone, Debug)]
pub struct Excitation {
    /// The trajectory (one period from t = 0; `periods` is 1).
    pub trajectory: JointFourier,
    /// The driven joints (model indices) it moves.
    pub driven: Vec<usize>,
    /// The condition number of its base regressor over one period.
    pub condition: f64,
    /// That of the seeded start, before the search.
    pub initial_condition: f64,
    /// The number of base parameters.
    pub base: usize,
}

/// The design problem: the identification model, its base columns and the sample times.
struct Design<'a> {
    model: &'a Model,
    id: IdentificationModel,
    independent: Vec<usize>,
    driven: Vec<usize>,
    q0: Vec<f64>,
    half_range: Vec<f64>,
    vmax: Vec<f64>,
    opts: ExcitationOptions,
}

impl Design<'_> {
    /// The series of free coefficients `x` (per driven joint: a_2..a_L, b_2..b_L), each joint
    /// scaled to its bounds.
    fn trajectory(&self, x: &[f64]) -> JointFourier {
        let (n, l) = (self.model.nv, self.opts.harmonics);
        let free = 2 * (l - 1);
        let (mut a, mut b) = (vec![Vec::new(); n], vec![Vec::new(); n]);
        for (c, &k) in self.driven.iter().enumerate() {
            let xs = &x[c * free..(c + 1) * free];
            let mut ak = vec![0.0; l];
            let mut bk = vec![0.0; l];
            for h in 1..l {
                ak[h] = xs[h - 1];
                bk[h] = xs[l - 1 + h - 1];
            }
            ak[0] = -ak[1..].iter().sum::<f64>();
            bk[0] = -(1..l).map(|h| (h + 1) as f64 * bk[h]).sum::<f64>();
            a[k] = ak;
            b[k] = bk;
        }
        let mut f = JointFourier {
            q0: self.q0.clone(),
            base_hz: self.opts.base_hz,
            a,
            b,
            t0: 0.0,
            periods: 1.0,
        };
        // Per joint: the largest excursion and speed over a fine grid, then the scale.
        let grid = 400;
        let mut dev = vec![0.0f64; n];
        let mut speed = vec![0.0f64; n];
        let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        for i in 0..=grid {
            f.sample(
                f.duration() * i as f64 / grid as f64,
                &mut q,
                &mut qd,
                &mut qdd,
            );
            for &k in &self.driven {
                dev[k] = dev[k].max((q[k] - self.q0[k]).abs());
                speed[k] = speed[k].max(qd[k].abs());
            }
        }
        for &k in &self.driven {
            let s = ((1.0 - self.opts.margin) * self.half_range[k] / dev[k].max(1e-300))
                .min(self.vmax[k] / speed[k].max(1e-300));
            for v in f.a[k].iter_mut().chain(f.b[k].iter_mut()) {
                *v *= s;
            }
        }
        f
    }

    /// The condition number of the base regressor over one period of `f`.
    fn condition(&mut self, f: &JointFourier) -> f64 {
        let n = self.model.nv;
        let m = self.driven.len();
        let s = self.opts.samples;
        let mut w = DMatrix::zeros(s * m, self.independent.len());
        let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let mut guess = self.q0.clone();
        for i in 0..s {
            f.sample(
                f.duration() * i as f64 / s as f64,
                &mut q,
                &mut qd,
                &mut qdd,
            );
            // Closed arms: the passive guess from the last sample's closure.
            for (g, k) in guess.iter_mut().zip(0..n) {
                if !self.driven.contains(&k) {
                    q[k] = *g;
                }
            }
            let Ok(phi) = self.id.regressor(&q, &qd, &qdd) else {
                return f64::INFINITY;
            };
            for r in 0..m {
                for (c, &col) in self.independent.iter().enumerate() {
                    w[(i * m + r, c)] = phi[(r, col)];
                }
            }
            guess.copy_from_slice(self.id.configuration());
        }
        let sv = w.singular_values();
        let (hi, lo) = (sv.max(), sv.min());
        if lo > 0.0 && hi.is_finite() {
            hi / lo
        } else {
            f64::INFINITY
        }
    }
}

/// Designs an excitation for `model` (see the module documentation).
pub fn design_excitation(
    model: &Model,
    terms: JointTerms,
    closed: bool,
    opts: &ExcitationOptions,
) -> Result<Excitation, String> {
    if opts.harmonics < 2 {
        return Err("an excitation needs at least 2 harmonics".into());
    }
    if !(opts.base_hz > 0.0 && opts.base_hz.is_finite()) {
        return Err(format!(
            "the base frequency {} Hz must be positive",
            opts.base_hz
        ));
    }
    if !(0.0..1.0).contains(&opts.margin) || opts.max_velocity.is_nan() || opts.max_velocity <= 0.0
    {
        return Err("the margin must be in [0, 1) and the velocity bound positive".into());
    }
    let closed = closed && !model.loops.is_empty();
    let mut id = IdentificationModel::new(model.clone(), terms, closed);
    let base = structural_base_parameters(&mut id)?;
    let driven = id.driven().to_vec();
    let n = model.nv;
    // The middle of each range (unlimited joints: 0 with a range of ±π/2), closed.
    let mut q0 = model.neutral();
    let mut half_range = vec![0.0; n];
    let mut vmax = vec![0.0; n];
    for &k in &driven {
        let (lo, hi) = (model.lower[k], model.upper[k]);
        let (mid, half) = if lo.is_finite() && hi.is_finite() {
            (0.5 * (lo + hi), 0.5 * (hi - lo))
        } else {
            (0.0, std::f64::consts::FRAC_PI_2)
        };
        q0[k] = mid;
        half_range[k] = half;
        vmax[k] = opts.max_velocity * half.min(1.0);
    }
    if closed {
        let mut d = Data::new(model);
        let mut ld = LoopData::new(model);
        solve_closure(model, &mut d, &mut ld, &mut q0, 1e-12, 50)
            .map_err(|e| format!("the loops do not close at the middle of the ranges: {e}"))?;
    }
    let mut design = Design {
        model,
        id,
        independent: base.independent.clone(),
        driven: driven.clone(),
        q0,
        half_range,
        vmax,
        opts: *opts,
    };
    let mut r = Lcg(opts.seed);
    let dim = driven.len() * 2 * (opts.harmonics - 1);
    let mut x: Vec<f64> = (0..dim).map(|_| r.normal()).collect();
    let mut best = design.condition(&design.trajectory(&x));
    let initial = best;
    let mut sigma = 0.5;
    let mut successes = 0;
    for it in 1..opts.iterations {
        let cand: Vec<f64> = x.iter().map(|v| v + sigma * r.normal()).collect();
        let c = design.condition(&design.trajectory(&cand));
        if c < best {
            best = c;
            x = cand;
            successes += 1;
        }
        // One-fifth rule every 10 evaluations.
        if it % 10 == 0 {
            sigma *= if successes * 5 > 10 { 1.5 } else { 0.7 };
            sigma = sigma.clamp(1e-3, 2.0);
            successes = 0;
        }
    }
    if !best.is_finite() {
        return Err(
            "no excitation determines every base parameter (the regressor stayed singular)".into(),
        );
    }
    Ok(Excitation {
        trajectory: design.trajectory(&x),
        driven,
        condition: best,
        initial_condition: initial,
        base: base.len(),
    })
}

/// `path` as a file in `dir` should name it: relative when they share more than the root,
/// else absolute.
fn relative_to(path: &std::path::Path, dir: Option<&std::path::Path>) -> String {
    use std::path::{Path, PathBuf};
    let abs = std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf());
    let dir = dir
        .map(|d| {
            if d.as_os_str().is_empty() {
                Path::new(".")
            } else {
                d
            }
        })
        .and_then(|d| std::fs::canonicalize(d).ok());
    if let Some(dir) = dir {
        let (a, b): (Vec<_>, Vec<_>) = (dir.components().collect(), abs.components().collect());
        let common = a.iter().zip(&b).take_while(|(x, y)| x == y).count();
        if common > 1 {
            let mut rel = PathBuf::new();
            for _ in common..a.len() {
                rel.push("..");
            }
            for c in &b[common..] {
                rel.push(c);
            }
            return rel.display().to_string();
        }
    }
    abs.display().to_string()
}

impl Excitation {
    /// The scenario file (YAML) that runs `periods` periods of this excitation on `model`
    /// under a computed-torque controller, after half a second at rest and with half a second
    /// after; `dir` is the folder the file goes to (its model path is written relative to it).
    pub fn scenario(
        &self,
        model: &Model,
        closed: bool,
        periods: f64,
        dir: Option<&std::path::Path>,
    ) -> String {
        use std::fmt::Write as _;
        let f = &self.trajectory;
        let (start, hz) = (0.5, f.base_hz);
        let duration = start + periods / hz + 0.5;
        let name = model
            .source
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        let g = model.gravity;
        let harmonics = f.a.iter().map(Vec::len).max().unwrap_or(0);
        let mut s = String::new();
        let _ = writeln!(
            s,
            "# Excitation for identification, designed by `ambf-force excite` for {}:",
            model.source.display()
        );
        let _ = writeln!(
            s,
            "# a {harmonics}-harmonic Fourier series at {hz} Hz on {} joints, starting and ending at rest; the",
            self.driven.len()
        );
        let _ = writeln!(
            s,
            "# condition number of its {} base parameters' regressor over a period is {:.4e} (seeded start: {:.4e}).",
            self.base, self.condition, self.initial_condition
        );
        let _ = writeln!(
            s,
            "# Run it (`ambf-force run`), then `ambf-force identify MODEL LOG`."
        );
        let _ = writeln!(s, "name: excite_{name}");
        let _ = writeln!(
            s,
            "description: identification excitation, {periods} periods of {} s, computed torque",
            1.0 / hz
        );
        let _ = writeln!(s, "model: {:?}", relative_to(&model.source, dir));
        let _ = writeln!(s, "gravity: [{:?}, {:?}, {:?}]", g.x, g.y, g.z);
        if closed && !model.loops.is_empty() {
            let _ = writeln!(s, "loops: closed");
        }
        let _ = writeln!(s, "duration: {duration:?}");
        let _ = writeln!(s, "dt: 0.001");
        let _ = writeln!(s, "initial:\n  q:");
        for &k in &self.driven {
            let _ = writeln!(s, "    {:?}: {:?}", model.joints[k + 1].name, f.q0[k]);
        }
        let _ = writeln!(
            s,
            "controller:\n  type: computed_torque\n  kp: 400\n  kd: 40"
        );
        let _ = writeln!(s, "trajectory:\n  type: fourier");
        let _ = writeln!(
            s,
            "  base_hz: {hz:?}\n  periods: {periods:?}\n  start: {start:?}"
        );
        let _ = writeln!(s, "  joints:");
        let list = |v: &[f64]| {
            v.iter()
                .map(|x| format!("{x:e}"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        for &k in &self.driven {
            let _ = writeln!(
                s,
                "    {:?}: {{a: [{}], b: [{}]}}",
                model.joints[k + 1].name,
                list(&f.a[k]),
                list(&f.b[k])
            );
        }
        let _ = writeln!(s, "plots: [position, velocity, efforts]");
        s
    }
}
