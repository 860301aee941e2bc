//! External generalised forces from point wrenches (disturbances and contacts).
//!
//! A wrench `[f; n]` (world axes) at point p of link i is the link-frame spatial force
//! `(Rᵢᵀ f, p × Rᵢᵀ f + Rᵢᵀ n)`; [`link_wrench_torques`] (RNEA's backward pass) then gives
//! `τ_ext = Σ J_pᵀ [f; n]` in O(n).
use crate::contact::{ContactReport, Obstacle};
use crate::disturbance::Disturbance;
use crate::error::SimError;
use ambf_algorithms::{link_wrench_torques, Data};
use ambf_model::Model;
use ambf_spatial::{Force, Se3, Vec3};

/// Buffers of the external forces of one evaluation.
#[derive(Clone, Debug)]
pub(crate) struct ExternalForces {
    /// Per link, the applied wrench in link coordinates.
    f_link: Vec<Force>,
    /// Generalised external force τ_ext.
    pub tau: Vec<f64>,
    /// Per link, the total external wrench in world axes about the world origin, and the
    /// link placements, both of the last recorded evaluation.
    pub wrench_world: Vec<Force>,
    pub placements: Vec<Se3>,
}

impl ExternalForces {
    pub fn new(nv: usize) -> Self {
        Self {
            f_link: vec![Force::zero(); nv + 1],
            tau: vec![0.0; nv],
            wrench_world: vec![Force::zero(); nv + 1],
            placements: vec![Se3::identity(); nv + 1],
        }
    }

    /// Adds a wrench (world axes) at `point` (link coordinates) of `link`, given the link's
    /// world placement `o`.
    #[inline]
    fn add(&mut self, o: &Se3, link: usize, point: &Vec3, f: &Vec3, n: &Vec3, record: bool) {
        let fl = o.rot.tr_mul(f);
        let nl = o.rot.tr_mul(n);
        self.f_link[link] += Force::new(fl, point.cross(&fl) + nl);
        if record {
            let pw = o.act_point(point);
            self.wrench_world[link] += Force::new(*f, pw.cross(f) + n);
        }
    }

    /// τ_ext at `q`, whose placements and link velocities are in `data` (after
    /// `forward_kinematics_velocity`). With `record`, also the per-link world wrenches and the
    /// contact reports.
    #[allow(clippy::too_many_arguments)]
    pub fn compute(
        &mut self,
        model: &Model,
        data: &mut Data,
        q: &[f64],
        t: f64,
        disturbances: &[Disturbance],
        obstacles: &[Obstacle],
        reports: &mut [ContactReport],
        record: bool,
    ) -> Result<(), SimError> {
        self.f_link.fill(Force::zero());
        if record {
            self.wrench_world.fill(Force::zero());
            self.placements.copy_from_slice(&data.o_m_i);
            reports.fill(ContactReport::default());
        }
        for d in disturbances.iter().filter(|d| d.is_active(t)) {
            let o = data.o_m_i[d.link];
            self.add(&o, d.link, &d.point, &d.wrench.lin, &d.wrench.ang, record);
        }
        for (k, obs) in obstacles.iter().enumerate() {
            for probe in obs.probes() {
                let o = data.o_m_i[probe.link];
                let pw = o.act_point(&probe.point);
                let v = &data.v[probe.link];
                let vw = o.rot * (v.lin + v.ang.cross(&probe.point));
                if let Some((f, depth)) = obs.contact_force(&pw, &vw) {
                    self.add(&o, probe.link, &probe.point, &f, &Vec3::zeros(), record);
                    if record {
                        let r = &mut reports[k];
                        r.force += f;
                        r.max_depth = r.max_depth.max(depth);
                        r.active_probes += 1;
                    }
                }
            }
        }
        let tau = link_wrench_torques(model, data, q, &self.f_link)?;
        self.tau.copy_from_slice(tau.as_slice());
        Ok(())
    }
}
