//! The fixed-step simulator.
use crate::contact::{ContactReport, Obstacle};
use crate::damping::BodyDamping;
use crate::disturbance::Disturbance;
use crate::error::{check_finite, check_len, SimError};
use crate::latency::CommandQueue;
use crate::limits;
use crate::options::{Integrator, SimOptions};
use crate::plant::Plant;
use crate::report::StepReport;
use ambf_algorithms::{kinetic_energy, potential_energy};
use ambf_model::Model;
use ambf_spatial::{Force, Se3};

/// A reduced-coordinate simulation of one model with AMBF's stepping semantics. Owns the
/// model, the algorithms' workspace and every buffer, so [`Simulator::step`] allocates nothing.
#[derive(Clone, Debug)]
pub struct Simulator {
    plant: Plant,
    opts: SimOptions,
    damping: BodyDamping,
    queue: CommandQueue,
    q: Vec<f64>,
    qd: Vec<f64>,
    t: f64,
    applied: Vec<f64>,
    limits_hit: Vec<bool>,
    // scratch of one step
    q_new: Vec<f64>,
    qd_new: Vec<f64>,
    qd_damped: Vec<f64>,
    qdd: Vec<f64>,
    qs: Vec<f64>,
    vs: Vec<f64>,
    acc_q: Vec<f64>,
    acc_v: Vec<f64>,
}

impl Simulator {
    /// A simulator at the model's neutral pose (q = 0 clamped into the limits), at rest, t = 0.
    /// A non-positive or non-finite `dt` is replaced by the default 1 ms.
    pub fn new(model: Model, mut opts: SimOptions) -> Self {
        if !(opts.dt.is_finite() && opts.dt > 0.0) {
            opts.dt = SimOptions::default().dt;
        }
        let n = model.nv;
        let q = model.neutral();
        let damping = BodyDamping::new(&model, opts.dt);
        Self {
            plant: Plant::new(model),
            opts,
            damping,
            queue: CommandQueue::new(opts.latency_steps, n),
            q,
            qd: vec![0.0; n],
            t: 0.0,
            applied: vec![0.0; n],
            limits_hit: vec![false; n],
            q_new: vec![0.0; n],
            qd_new: vec![0.0; n],
            qd_damped: vec![0.0; n],
            qdd: vec![0.0; n],
            qs: vec![0.0; n],
            vs: vec![0.0; n],
            acc_q: vec![0.0; n],
            acc_v: vec![0.0; n],
        }
    }

    /// Sets the state, t = 0, and clears pending commands and reports.
    pub fn reset(&mut self, q: &[f64], qd: &[f64]) -> Result<(), SimError> {
        let n = self.plant.model.nv;
        check_len("q", q, n)?;
        check_len("qd", qd, n)?;
        self.q.copy_from_slice(q);
        self.qd.copy_from_slice(qd);
        self.t = 0.0;
        self.queue.clear();
        self.applied.fill(0.0);
        self.limits_hit.fill(false);
        self.plant.reports.fill(ContactReport::default());
        self.plant.ext.wrench_world.fill(Force::zero());
        Ok(())
    }

    /// Adds an external wrench (see [`Disturbance`]).
    pub fn add_disturbance(&mut self, d: Disturbance) -> Result<(), SimError> {
        self.check_link(d.link)?;
        check_finite("disturbance point", d.point.as_slice())?;
        check_finite("disturbance wrench", d.wrench.to_vec6().as_slice())?;
        if d.t_start.is_nan() || d.t_end.is_nan() {
            return Err(SimError::Invalid {
                what: "disturbance window",
                why: "t_start and t_end must not be NaN",
            });
        }
        self.plant.disturbances.push(d);
        Ok(())
    }

    /// Removes all disturbances.
    pub fn clear_disturbances(&mut self) {
        self.plant.disturbances.clear();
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
        self.plant.obstacles.push(obstacle);
        self.plant.reports.push(ContactReport::default());
        Ok(self.plant.obstacles.len() - 1)
    }

    fn check_link(&self, link: usize) -> Result<(), SimError> {
        if link == 0 || link > self.plant.model.nv {
            Err(SimError::UnknownLink(link))
        } else {
            Ok(())
        }
    }

    /// Primes the latency pipeline with `tau`, the command the robot has been receiving while
    /// at rest before t = 0 (as a controller streaming to AMBF does): the first `latency_steps`
    /// steps then apply it instead of zero.
    pub fn hold_command(&mut self, tau: &[f64]) -> Result<(), SimError> {
        check_len("tau", tau, self.plant.model.nv)?;
        check_finite("tau", tau)?;
        self.queue.fill(tau);
        Ok(())
    }

    /// Advances one step of `dt` with the joint-effort command `tau` (which acts
    /// `latency_steps` steps later). On a non-finite result the state is left unchanged.
    pub fn step(&mut self, tau: &[f64]) -> Result<StepReport<'_>, SimError> {
        let n = self.plant.model.nv;
        check_len("tau", tau, n)?;
        self.queue.push(tau, &mut self.applied);
        let dt = self.opts.dt;
        // 1. Body damping on q̇ₖ (Bullet: predictUnconstraintMotion → applyDamping).
        if self.opts.body_damping {
            self.damping.apply(
                &self.plant.model,
                &mut self.plant.data,
                &self.q,
                &self.qd,
                &mut self.qd_damped,
            )?;
        } else {
            self.qd_damped.copy_from_slice(&self.qd);
        }
        // 2. Integration from (qₖ, q̇_d) with τ held over the step.
        match self.opts.integrator {
            Integrator::SemiImplicitEuler => {
                self.plant.accel(
                    self.t,
                    &self.q,
                    &self.qd_damped,
                    &self.applied,
                    &mut self.qdd,
                    true,
                )?;
                for j in 0..n {
                    self.qd_new[j] = self.qd_damped[j] + dt * self.qdd[j];
                    self.q_new[j] = self.q[j] + dt * self.qd_new[j];
                }
            }
            Integrator::Rk4 => self.rk4(dt)?,
        }
        // 3. Limits: clamp q, stop the outward velocity.
        if self.opts.joint_limits {
            let m = &self.plant.model;
            limits::enforce(
                &mut self.q_new,
                &mut self.qd_new,
                &m.lower,
                &m.upper,
                &mut self.limits_hit,
            );
        }
        // 4. Commit only a finite state.
        if self
            .q_new
            .iter()
            .chain(self.qd_new.iter())
            .any(|x| !x.is_finite())
        {
            return Err(SimError::Diverged { t: self.t });
        }
        std::mem::swap(&mut self.q, &mut self.q_new);
        std::mem::swap(&mut self.qd, &mut self.qd_new);
        self.t += dt;
        Ok(StepReport {
            t: self.t,
            applied_tau: &self.applied,
            limits_hit: &self.limits_hit,
            contacts: &self.plant.reports,
        })
    }

    /// RK4 from (qₖ, q̇_d): `k₁ = f(t, x)`, `k₂ = f(t + h/2, x + h/2 k₁)`,
    /// `k₃ = f(t + h/2, x + h/2 k₂)`, `k₄ = f(t + h, x + h k₃)`,
    /// `x⁺ = x + h/6 (k₁ + 2k₂ + 2k₃ + k₄)`, with `x = (q, q̇)` and `f = (q̇, q̈)`.
    fn rk4(&mut self, h: f64) -> Result<(), SimError> {
        let n = self.plant.model.nv;
        let (q, v, t) = (&self.q, &self.qd_damped, self.t);
        self.plant
            .accel(t, q, v, &self.applied, &mut self.qdd, true)?;
        for j in 0..n {
            self.acc_q[j] = v[j];
            self.acc_v[j] = self.qdd[j];
            self.qs[j] = q[j] + 0.5 * h * v[j];
            self.vs[j] = v[j] + 0.5 * h * self.qdd[j];
        }
        for (stage, (c, w)) in [(0.5, 2.0), (0.5, 2.0), (1.0, 1.0)].into_iter().enumerate() {
            self.plant.accel(
                t + c * h,
                &self.qs,
                &self.vs,
                &self.applied,
                &mut self.qdd,
                false,
            )?;
            let next_c = if stage == 0 { 0.5 } else { 1.0 };
            for j in 0..n {
                self.acc_q[j] += w * self.vs[j];
                self.acc_v[j] += w * self.qdd[j];
                if stage < 2 {
                    self.qs[j] = q[j] + next_c * h * self.vs[j];
                    self.vs[j] = v[j] + next_c * h * self.qdd[j];
                }
            }
        }
        for j in 0..n {
            self.q_new[j] = q[j] + h / 6.0 * self.acc_q[j];
            self.qd_new[j] = v[j] + h / 6.0 * self.acc_v[j];
        }
        Ok(())
    }

    pub fn q(&self) -> &[f64] {
        &self.q
    }
    pub fn qd(&self) -> &[f64] {
        &self.qd
    }
    /// Simulated time (s), `steps · dt` since the last reset.
    pub fn t(&self) -> f64 {
        self.t
    }
    pub fn model(&self) -> &Model {
        &self.plant.model
    }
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
        &self.plant.reports
    }
    pub fn disturbances(&self) -> &[Disturbance] {
        &self.plant.disturbances
    }
    pub fn obstacles(&self) -> &[Obstacle] {
        &self.plant.obstacles
    }

    /// Mechanical energy T + V of the current state (J).
    pub fn energy(&mut self) -> f64 {
        let p = &mut self.plant;
        let t = kinetic_energy(&p.model, &mut p.data, &self.q, &self.qd).unwrap_or(f64::NAN);
        let v = potential_energy(&p.model, &mut p.data, &self.q).unwrap_or(f64::NAN);
        t + v
    }

    /// A force/torque sensor at `placement` on `link`: the total external wrench (contacts and
    /// disturbances) that acted on that link during the last step, `[f; n_s]` in world axes
    /// with the moment about the sensor origin: `n_s = n_o − o_s × f` (o_s in the world).
    pub fn sensor_wrench(&self, link: usize, placement: &Se3) -> Result<Force, SimError> {
        self.check_link(link)?;
        let w = self.plant.ext.wrench_world[link];
        let o_s = self.plant.ext.placements[link].act_point(&placement.trans);
        Ok(Force::new(w.lin, w.ang - o_s.cross(&w.lin)))
    }
}
