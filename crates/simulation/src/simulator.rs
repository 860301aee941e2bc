//! The fixed-step simulator.
use crate::closure::Closure;
use crate::contact::{ContactReport, Obstacle};
use crate::damping::BodyDamping;
use crate::disturbance::Disturbance;
use crate::dynamics::Dynamics;
use crate::error::{check_finite, check_len, SimError};
use crate::limits;
use crate::options::{Integrator, SimOptions};
use crate::report::StepReport;
use ambf_algorithms::{kinetic_energy, potential_energy};
use ambf_control::teleoperation::DelayLine;
use ambf_model::Model;
use ambf_spatial::{Force, Se3};

/// Which stage state an acceleration is evaluated at.
#[derive(Clone, Copy)]
enum Stage {
    /// (uₖ, u̇ₖ): the step's start, before the body damping.
    Undamped,
    /// (uₖ, u̇_d): the step's start, damped.
    Start,
    /// An RK4 stage (u_s, u̇_s).
    Inner,
}

/// A reduced-coordinate simulation of one model with AMBF's stepping semantics. Owns the
/// model, the algorithms' workspace and every buffer, so [`Simulator::step`] allocates nothing.
#[derive(Clone, Debug)]
pub struct Simulator {
    dynamics: Dynamics,
    opts: SimOptions,
    damping: BodyDamping,
    /// The command latency: what acts during a step was commanded `latency_steps` before.
    queue: DelayLine,
    q: Vec<f64>,
    qd: Vec<f64>,
    t: f64,
    /// The time at which the last step began (its efforts and disturbances acted from there).
    t_step: f64,
    applied: Vec<f64>,
    limits_hit: Vec<bool>,
    /// The loop closures (exact or soft), when the model has loops and they are not cut.
    closure: Option<Closure>,
    /// The joints that have motors: every joint, or with the loops closed the actuated ones.
    actuated: Vec<usize>,
    /// The coordinates the integrators advance: all of them, or the actuated ones of a
    /// rigidly closed mechanism (the passive ones then follow from the closure).
    ind: Vec<usize>,
    lower_ind: Vec<f64>,
    upper_ind: Vec<f64>,
    hit_ind: Vec<bool>,
    // scratch of one step (tree coordinates)
    q_new: Vec<f64>,
    qd_new: Vec<f64>,
    q_stage: Vec<f64>,
    qd_stage: Vec<f64>,
    // scratch of one step (independent coordinates)
    u: Vec<f64>,
    /// u̇ₖ before the body damping.
    ud_undamped: Vec<f64>,
    ud: Vec<f64>,
    u_new: Vec<f64>,
    ud_new: Vec<f64>,
    udd: Vec<f64>,
    us: Vec<f64>,
    uds: Vec<f64>,
    acc_u: Vec<f64>,
    acc_ud: Vec<f64>,
    qdd: Vec<f64>,
    /// An unmodelled generalized acceleration added to every evaluation of ü (independent
    /// coordinates; zero unless set): a predictor's estimate of what its model misses.
    accel_bias: Vec<f64>,
}

impl Simulator {
    /// A simulator at the model's neutral pose (q = 0 clamped into the limits; with exact
    /// loops, closed from there), at rest, t = 0. A non-positive or non-finite `dt` is
    /// replaced by the default 1 ms. A neutral pose whose loops do not close is kept as is;
    /// the first step then reports the closure error.
    pub fn new(model: Model, mut opts: SimOptions) -> Self {
        if !(opts.dt.is_finite() && opts.dt > 0.0) {
            opts.dt = SimOptions::default().dt;
        }
        let n = model.nv;
        let q = model.neutral();
        let damping = BodyDamping::new(&model, opts.dt);
        let closure = Closure::new(&model, opts.loops);
        let ind: Vec<usize> = match &closure {
            Some(c) if c.exact() => c.loops.actuated.clone(),
            _ => (0..n).collect(),
        };
        let actuated = match &closure {
            Some(c) => c.loops.actuated.clone(),
            None => (0..n).collect(),
        };
        let ni = ind.len();
        let mut s = Self {
            actuated,
            opts,
            damping,
            queue: DelayLine::new(opts.latency_steps, &vec![0.0; n]),
            q,
            qd: vec![0.0; n],
            t: 0.0,
            t_step: 0.0,
            applied: vec![0.0; n],
            limits_hit: vec![false; n],
            closure,
            lower_ind: ind.iter().map(|&k| model.lower[k]).collect(),
            upper_ind: ind.iter().map(|&k| model.upper[k]).collect(),
            hit_ind: vec![false; ni],
            ind,
            q_new: vec![0.0; n],
            qd_new: vec![0.0; n],
            q_stage: vec![0.0; n],
            qd_stage: vec![0.0; n],
            u: vec![0.0; ni],
            ud_undamped: vec![0.0; ni],
            ud: vec![0.0; ni],
            u_new: vec![0.0; ni],
            ud_new: vec![0.0; ni],
            udd: vec![0.0; ni],
            us: vec![0.0; ni],
            uds: vec![0.0; ni],
            acc_u: vec![0.0; ni],
            acc_ud: vec![0.0; ni],
            qdd: vec![0.0; n],
            accel_bias: vec![0.0; ni],
            dynamics: Dynamics::new(model),
        };
        if let Some(c) = s.closure.as_mut().filter(|c| c.exact()) {
            let _ = c.close(&s.dynamics.model, &mut s.dynamics.data, &mut s.q);
        }
        s
    }

    /// Sets the state, t = 0, and clears pending commands and reports. With exact loops the
    /// passive entries of `q` are the closure's starting guess and the velocities are
    /// projected onto the loops, `q̇ = G q̇_a` (the actuated entries of `qd` are kept).
    ///
    /// With joint limits on, a start outside them (by more than 1e-12) is refused: the stops
    /// would throw the state onto them in the first step. With exact loops only the actuated
    /// joints are checked here (the passive ones follow from the closure, and are checked after
    /// it).
    pub fn reset(&mut self, q: &[f64], qd: &[f64]) -> Result<(), SimError> {
        let n = self.dynamics.model.nv;
        check_len("q", q, n)?;
        check_len("qd", qd, n)?;
        self.q_new.copy_from_slice(q);
        if let Some(c) = self.closure.as_mut().filter(|c| c.exact()) {
            let p = &mut self.dynamics;
            c.close(&p.model, &mut p.data, &mut self.q_new)?;
            for (c_, &k) in self.ind.iter().enumerate() {
                self.ud[c_] = qd[k];
            }
            c.tree_velocity(
                &p.model,
                &mut p.data,
                &self.q_new,
                &self.ud,
                &mut self.qd_new,
            )?;
        } else {
            self.qd_new.copy_from_slice(qd);
        }
        if self.opts.joint_limits {
            let m = &self.dynamics.model;
            check_start(m, &self.q_new)?;
        }
        self.q.copy_from_slice(&self.q_new);
        self.qd.copy_from_slice(&self.qd_new);
        self.t = 0.0;
        self.t_step = 0.0;
        self.applied.fill(0.0);
        self.queue.fill(&self.applied);
        self.limits_hit.fill(false);
        self.dynamics.reports.fill(ContactReport::default());
        self.dynamics.ext.wrench_world.fill(Force::zero());
        Ok(())
    }

    /// Adds an external wrench (see [`Disturbance`]).
    pub fn add_disturbance(&mut self, d: Disturbance) -> Result<(), SimError> {
        self.check_link(d.link)?;
        check_finite("disturbance point", d.point.as_slice())?;
        check_finite("disturbance wrench", d.wrench.to_vec6().as_slice())?;
        Disturbance::check_window(d.t_start, d.t_end).map_err(SimError::InvalidValue)?;
        self.dynamics.disturbances.push(d);
        Ok(())
    }

    /// Replaces the wrench of disturbance `k` (in the order added): a force that changes every
    /// step, such as an operator's hand on a handle.
    pub fn set_disturbance_wrench(&mut self, k: usize, wrench: Force) -> Result<(), SimError> {
        check_finite("disturbance wrench", wrench.to_vec6().as_slice())?;
        let count = self.dynamics.disturbances.len();
        let d = self.dynamics.disturbances.get_mut(k).ok_or_else(|| {
            SimError::InvalidValue(format!("no disturbance {k} (there are {count})"))
        })?;
        d.wrench = wrench;
        Ok(())
    }

    /// Removes all disturbances.
    pub fn clear_disturbances(&mut self) {
        self.dynamics.disturbances.clear();
    }

    /// Adds an obstacle; returns its index in [`Simulator::contact_reports`].
    pub fn add_obstacle(&mut self, mut obstacle: Obstacle) -> Result<usize, SimError> {
        obstacle.validate().map_err(|why| SimError::Invalid {
            what: "obstacle",
            why,
        })?;
        for p in obstacle.probes() {
            self.check_link(p.link)?;
        }
        if let Obstacle::Plane { normal, .. } = &mut obstacle {
            *normal = normal.normalize();
        }
        self.dynamics.obstacles.push(obstacle);
        self.dynamics.reports.push(ContactReport::default());
        Ok(self.dynamics.obstacles.len() - 1)
    }

    fn check_link(&self, link: usize) -> Result<(), SimError> {
        if link == 0 || link > self.dynamics.model.nv {
            Err(SimError::UnknownLink(link))
        } else {
            Ok(())
        }
    }

    /// Primes the latency pipeline with `tau`, the command the robot has been receiving while
    /// at rest before t = 0 (as a controller streaming to AMBF does): the first `latency_steps`
    /// steps then apply it instead of zero.
    pub fn hold_command(&mut self, tau: &[f64]) -> Result<(), SimError> {
        check_len("tau", tau, self.dynamics.model.nv)?;
        check_finite("tau", tau)?;
        self.queue.fill(tau);
        Ok(())
    }

    /// Independent accelerations at (t, u, u̇) into `self.udd`: ABA on the tree, or the
    /// constrained dynamics after closing the loops at u (warm start: the current q).
    fn accel(&mut self, t: f64, stage: Stage, record: bool) -> Result<(), SimError> {
        let (u, ud) = match stage {
            Stage::Undamped => (&self.u, &self.ud_undamped),
            Stage::Start => (&self.u, &self.ud),
            Stage::Inner => (&self.us, &self.uds),
        };
        let p = &mut self.dynamics;
        match self.closure.as_mut().filter(|c| c.exact()) {
            None => {
                // All coordinates are independent (ind = 0..n).
                p.accel(t, u, ud, &self.applied, &mut self.qdd, record)?;
                self.udd.copy_from_slice(&self.qdd);
            }
            Some(c) => {
                self.q_stage.copy_from_slice(&self.q);
                for (i, &k) in self.ind.iter().enumerate() {
                    self.q_stage[k] = u[i];
                }
                c.close(&p.model, &mut p.data, &mut self.q_stage)?;
                c.tree_velocity(&p.model, &mut p.data, &self.q_stage, ud, &mut self.qd_stage)?;
                c.accel(
                    p,
                    t,
                    &self.q_stage,
                    &self.qd_stage,
                    ud,
                    &self.applied,
                    &mut self.udd,
                    record,
                )?;
            }
        }
        for (a, b) in self.udd.iter_mut().zip(&self.accel_bias) {
            *a += b;
        }
        Ok(())
    }

    /// Sets the generalized acceleration `b` (independent coordinates, see
    /// [`Simulator::independent`]) added to every evaluation of the accelerations,
    /// `ü = ü_model + b`: what a model-based predictor estimates its model misses (an
    /// unmeasured external force, a mass error). Zero by default; kept by [`Simulator::reset`].
    pub fn set_acceleration_bias(&mut self, b: &[f64]) -> Result<(), SimError> {
        check_len("acceleration bias", b, self.ind.len())?;
        check_finite("acceleration bias", b)?;
        self.accel_bias.copy_from_slice(b);
        Ok(())
    }

    /// Advances one step of `dt` with the joint-effort command `tau` (which acts
    /// `latency_steps` steps later). On a non-finite result the state is left unchanged.
    pub fn step(&mut self, tau: &[f64]) -> Result<StepReport<'_>, SimError> {
        let n = self.dynamics.model.nv;
        check_len("tau", tau, n)?;
        self.applied.copy_from_slice(self.queue.transmit(tau));
        let dt = self.opts.dt;
        for (i, &k) in self.ind.iter().enumerate() {
            self.u[i] = self.q[k];
            self.ud_undamped[i] = self.qd[k];
        }
        // 1. Body damping on q̇ₖ (Bullet: predictUnconstraintMotion → applyDamping).
        let p = &mut self.dynamics;
        match (&mut self.closure, self.opts.body_damping) {
            (Some(c), true) if c.exact() => {
                c.damp(
                    &p.model,
                    &mut p.data,
                    &mut self.damping,
                    &self.q,
                    &self.qd,
                    &mut self.ud,
                )?;
            }
            (_, true) => {
                self.damping
                    .apply(&p.model, &mut p.data, &self.q, &self.qd, &mut self.qd_new)?;
                for (i, &k) in self.ind.iter().enumerate() {
                    self.ud[i] = self.qd_new[k];
                }
            }
            (_, false) => self.ud.copy_from_slice(&self.ud_undamped),
        }
        // 2. Integration of the independent coordinates, τ held over the step. Semi-implicit
        // Euler: `u̇⁺ = u̇_d + dt·ü(uₖ, u̇ₖ)`, the acceleration at the velocity before the
        // damping (the order that fits AMBF's converged recordings best; docs/stepping.md
        // §8); RK4 from the damped state (uₖ, u̇_d).
        match self.opts.integrator {
            Integrator::SemiImplicitEuler => {
                self.accel(self.t, Stage::Undamped, true)?;
                for j in 0..self.ind.len() {
                    self.ud_new[j] = self.ud[j] + dt * self.udd[j];
                    self.u_new[j] = self.u[j] + dt * self.ud_new[j];
                }
            }
            Integrator::Rk4 => self.rk4(dt)?,
        }
        // 3. Limits: clamp, stop the outward velocity.
        if self.opts.joint_limits {
            limits::enforce(
                &mut self.u_new,
                &mut self.ud_new,
                &self.lower_ind,
                &self.upper_ind,
                &mut self.hit_ind,
            );
            for (i, &k) in self.ind.iter().enumerate() {
                self.limits_hit[k] = self.hit_ind[i];
            }
        }
        // 4. The tree state: the passive coordinates from the closure and q̇ = G q̇_a (exact);
        // else every coordinate, with the soft-closure impulse `Δq̇` (q⁺ += dt Δq̇).
        let p = &mut self.dynamics;
        match &mut self.closure {
            Some(c) if c.exact() => {
                self.q_new.copy_from_slice(&self.q);
                for (i, &k) in self.ind.iter().enumerate() {
                    self.q_new[k] = self.u_new[i];
                }
                c.close(&p.model, &mut p.data, &mut self.q_new)?;
                c.tree_velocity(
                    &p.model,
                    &mut p.data,
                    &self.q_new,
                    &self.ud_new,
                    &mut self.qd_new,
                )?;
            }
            closure => {
                self.q_new.copy_from_slice(&self.u_new);
                self.qd_new.copy_from_slice(&self.ud_new);
                if let Some(c) = closure {
                    self.qd_stage.copy_from_slice(&self.qd_new);
                    c.impulse(&p.model, &mut p.data, &self.q, &mut self.qd_new, dt)?;
                    for j in 0..n {
                        self.q_new[j] += dt * (self.qd_new[j] - self.qd_stage[j]);
                    }
                }
            }
        }
        // 5. Commit only a finite state.
        if self
            .q_new
            .iter()
            .chain(self.qd_new.iter())
            .any(|x| !x.is_finite())
        {
            return Err(self.diverged());
        }
        std::mem::swap(&mut self.q, &mut self.q_new);
        std::mem::swap(&mut self.qd, &mut self.qd_new);
        self.t_step = self.t;
        self.t += dt;
        Ok(StepReport {
            t: self.t,
            applied_tau: &self.applied,
            limits_hit: &self.limits_hit,
            contacts: &self.dynamics.reports,
        })
    }

    /// RK4 on the independent coordinates from (uₖ, u̇_d): `k₁ = f(t, x)`,
    /// `k₂ = f(t + h/2, x + h/2 k₁)`, `k₃ = f(t + h/2, x + h/2 k₂)`, `k₄ = f(t + h, x + h k₃)`,
    /// `x⁺ = x + h/6 (k₁ + 2k₂ + 2k₃ + k₄)`, with `x = (u, u̇)` and `f = (u̇, ü)`.
    fn rk4(&mut self, h: f64) -> Result<(), SimError> {
        let ni = self.ind.len();
        let t = self.t;
        self.accel(t, Stage::Start, true)?;
        for j in 0..ni {
            self.acc_u[j] = self.ud[j];
            self.acc_ud[j] = self.udd[j];
            self.us[j] = self.u[j] + 0.5 * h * self.ud[j];
            self.uds[j] = self.ud[j] + 0.5 * h * self.udd[j];
        }
        for (stage, (c, w)) in [(0.5, 2.0), (0.5, 2.0), (1.0, 1.0)].into_iter().enumerate() {
            self.accel(t + c * h, Stage::Inner, false)?;
            let next_c = if stage == 0 { 0.5 } else { 1.0 };
            for j in 0..ni {
                self.acc_u[j] += w * self.uds[j];
                self.acc_ud[j] += w * self.udd[j];
                if stage < 2 {
                    self.us[j] = self.u[j] + next_c * h * self.uds[j];
                    self.uds[j] = self.ud[j] + next_c * h * self.udd[j];
                }
            }
        }
        for j in 0..ni {
            self.u_new[j] = self.u[j] + h / 6.0 * self.acc_u[j];
            self.ud_new[j] = self.ud[j] + h / 6.0 * self.acc_ud[j];
        }
        Ok(())
    }

    /// The coordinates the integrators advance (all, or the actuated ones with exact loops).
    pub fn independent(&self) -> &[usize] {
        &self.ind
    }

    /// The joints that have motors (model indices): every joint, or with the loops closed
    /// (exact or soft) the actuated ones; the passive joints of a real closed arm take no
    /// effort.
    pub fn actuated(&self) -> &[usize] {
        &self.actuated
    }

    /// Largest pivot residual of the loop closures at the current state (m); 0 without
    /// loops or with the loops cut.
    pub fn closure_residual(&mut self) -> f64 {
        match &mut self.closure {
            Some(c) => c.residual(&self.dynamics.model, &mut self.dynamics.data, &self.q),
            None => 0.0,
        }
    }

    /// Joint positions (rad or m, model order).
    pub fn q(&self) -> &[f64] {
        &self.q
    }
    /// Joint velocities (rad/s or m/s, model order).
    pub fn qd(&self) -> &[f64] {
        &self.qd
    }
    /// Simulated time (s), `steps · dt` since the last reset.
    pub fn t(&self) -> f64 {
        self.t
    }
    /// The simulated time at which the last step began (0 before the first step).
    pub fn last_step_start(&self) -> f64 {
        self.t_step
    }
    /// The simulated model.
    pub fn model(&self) -> &Model {
        &self.dynamics.model
    }
    /// The options it was built with.
    pub fn options(&self) -> &SimOptions {
        &self.opts
    }
    /// The joint effort that acted during the last step (after latency).
    pub fn applied_tau(&self) -> &[f64] {
        &self.applied
    }
    /// Joints stopped at a limit in the last step.
    pub fn limits_hit(&self) -> &[bool] {
        &self.limits_hit
    }
    /// Per obstacle: total force and deepest penetration of the last step.
    pub fn contact_reports(&self) -> &[ContactReport] {
        &self.dynamics.reports
    }
    /// The disturbances added, in order.
    pub fn disturbances(&self) -> &[Disturbance] {
        &self.dynamics.disturbances
    }
    /// The obstacles added, in order.
    pub fn obstacles(&self) -> &[Obstacle] {
        &self.dynamics.obstacles
    }

    /// Mechanical energy T + V of the current state (J).
    pub fn energy(&mut self) -> f64 {
        let p = &mut self.dynamics;
        let t = kinetic_energy(&p.model, &mut p.data, &self.q, &self.qd).unwrap_or(f64::NAN);
        let v = potential_energy(&p.model, &mut p.data, &self.q).unwrap_or(f64::NAN);
        t + v
    }

    /// A force/torque sensor at `placement` on `link`: the total external wrench (contacts and
    /// disturbances) that acted on that link during the last step, `[f; n_s]` in world axes
    /// with the moment about the sensor origin: `n_s = n_o − o_s × f` (o_s in the world).
    pub fn sensor_wrench(&self, link: usize, placement: &Se3) -> Result<Force, SimError> {
        self.check_link(link)?;
        let w = self.dynamics.ext.wrench_world[link];
        let o_s = self.dynamics.ext.placements[link].act_point(&placement.trans);
        Ok(Force::new(w.lin, w.ang - o_s.cross(&w.lin)))
    }
}

impl Simulator {
    /// The error of a step whose result is not finite: the first joint, the largest applied
    /// effort and the largest velocity that went into it.
    fn diverged(&self) -> SimError {
        let names: Vec<&str> = self.dynamics.model.joint_names().collect();
        let name = |k: usize| names.get(k).copied().unwrap_or("?").to_string();
        let n = self.q.len();
        let first = (0..n)
            .find(|&k| !(self.q_new[k].is_finite() && self.qd_new[k].is_finite()))
            .unwrap_or(0);
        let largest = |v: &[f64]| {
            v.iter()
                .enumerate()
                .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
                .map(|(k, x)| (k, *x))
                .unwrap_or((0, 0.0))
        };
        let (ke, e) = largest(&self.applied);
        let (kv, v) = largest(&self.qd);
        SimError::Diverged {
            t: self.t,
            joint: name(first),
            context: format!(
                "applied efforts up to {e:e} at '{}', velocities before the step up to {v:e} at '{}'",
                name(ke),
                name(kv)
            ),
        }
    }
}

/// A start the simulator accepts with joint limits on: every joint within its limits (see
/// [`Model::limit_violation`]). Scenario files and the bindings check starts with it too.
pub fn check_start(model: &Model, q: &[f64]) -> Result<(), SimError> {
    match model.limit_violation(q) {
        None => Ok(()),
        Some(k) => Err(SimError::OutsideLimits {
            joint: model.joints[k + 1].name.clone(),
            value: q[k],
            lower: model.lower[k],
            upper: model.upper[k],
        }),
    }
}
