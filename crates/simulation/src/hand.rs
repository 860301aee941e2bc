//! The operator's hand on a handle (the MTM's), for repeatable teleoperation experiments: a
//! 6-D spring–damper from the handle to a scripted pose, the hand's own impedance,
//!
//!   f = K_t (p_a − p) + D_t (v_a − v),   n = K_r log(R_a Rᵀ) + D_r (ω_a − ω),
//!
//! world axes, at the handle's origin. The hand's own mass moves with the handle: a point
//! mass at the grip, added to the plant's model ([`Hand::add_mass_to`]; a controller does not
//! know it), whose weight the operator carries ([`Hand::carry`], −m g), so that the hand is a
//! mass–spring–damper. Applied to a simulator as a disturbance whose wrench is replaced each
//! step ([`crate::Simulator::set_disturbance_wrench`]).
use ambf_control::log_so3;
use ambf_control::trajectory::{CartesianTrajectory, MinimumJerk};
use ambf_model::Model;
use ambf_spatial::{Force, Inertia, Mat3, Se3, Vec3, Vec6};

/// A hand holding a handle and moving it along a scripted motion.
#[derive(Clone, Copy, Debug)]
pub struct Hand {
    /// Where the hand moves (its pose, world frame).
    pub motion: MinimumJerk,
    /// Translational and rotational stiffness (N/m, N·m/rad).
    pub stiffness: (f64, f64),
    /// Translational and rotational damping (N·s/m, N·m·s/rad).
    pub damping: (f64, f64),
    /// The hand's mass (kg) at the grip.
    pub mass: f64,
    /// The force with which the operator carries the hand's weight (N, world axes): −m g.
    pub carry: Vec3,
}

impl Hand {
    /// A hand that grips the handle at `start` and moves it by `offset` (world axes, m),
    /// orientation held, along a minimum-jerk motion from `t0` lasting `duration` s.
    pub fn moving(
        start: Se3,
        offset: Vec3,
        t0: f64,
        duration: f64,
        stiffness: (f64, f64),
        damping: (f64, f64),
    ) -> Hand {
        let mut end = start;
        end.trans += offset;
        Hand {
            motion: MinimumJerk {
                start,
                end,
                t0,
                duration,
            },
            stiffness,
            damping,
            mass: 0.0,
            carry: Vec3::zeros(),
        }
    }

    /// The same hand with its own `mass` (kg), its weight under `gravity` (m/s²) carried by
    /// the operator.
    pub fn with_mass(mut self, mass: f64, gravity: Vec3) -> Hand {
        self.mass = mass;
        self.carry = -gravity * mass;
        self
    }

    /// Adds a hand's `mass` (kg), a point mass at `grip` (link-frame coordinates) of `link`, to
    /// the plant's `model`.
    pub fn add_mass_to(model: &mut Model, link: usize, grip: Vec3, mass: f64) {
        if mass > 0.0 && link < model.inertias.len() {
            model.inertias[link] += Inertia::from_com(mass, grip, Mat3::zeros());
        }
    }

    /// What the hand applies to the handle at `t`: its spring–damper ([`Hand::wrench`], what
    /// the operator feels) and the force that carries its weight.
    pub fn applied(&self, t: f64, pose: &Se3, twist: &Vec6) -> Force {
        let mut w = self.wrench(t, pose, twist);
        w.lin += self.carry;
        w
    }

    /// The hand's wrench on the handle at time `t`, the handle at `pose` moving at `twist`
    /// ([v; ω], world axes, at its origin).
    pub fn wrench(&self, t: f64, pose: &Se3, twist: &Vec6) -> Force {
        let a = self.motion.sample(t);
        let (kt, kr) = self.stiffness;
        let (dt, dr) = self.damping;
        let f = (a.pose.trans - pose.trans) * kt + (a.vel.lin - twist.fixed_rows::<3>(0)) * dt;
        let n = log_so3(&(a.pose.rot * pose.rot.transpose())) * kr
            + (a.vel.ang - twist.fixed_rows::<3>(3)) * dr;
        Force::new(f, n)
    }

    /// The pose the hand holds at `t`.
    pub fn target(&self, t: f64) -> Se3 {
        self.motion.sample(t).pose
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ambf_spatial::rpy_to_matrix;

    /// At the scripted pose and velocity the hand pushes nothing; a displacement and a turn
    /// give the spring's force and moment.
    #[test]
    fn the_hand_is_a_spring_damper_to_its_scripted_pose() {
        let start = Se3::new(rpy_to_matrix(0.1, 0.2, 0.3), Vec3::new(0.1, 0.2, 0.3));
        let hand = Hand::moving(
            start,
            Vec3::new(0.0, 0.05, 0.0),
            0.5,
            1.0,
            (300.0, 2.0),
            (15.0, 0.05),
        );
        let a = hand.motion.sample(1.0);
        let at = Vec6::new(a.vel.lin.x, a.vel.lin.y, a.vel.lin.z, 0.0, 0.0, 0.0);
        let w = hand.wrench(1.0, &a.pose, &at);
        assert!(w.to_vec6().norm() < 1e-12, "{:?}", w);
        let mut off = hand.target(2.0);
        off.trans.x += 0.01;
        off.rot = rpy_to_matrix(0.0, 0.0, 0.02) * off.rot;
        let w = hand.wrench(2.0, &off, &Vec6::zeros());
        assert!(
            (w.lin - Vec3::new(-3.0, 0.0, 0.0)).norm() < 1e-12,
            "{:?}",
            w.lin
        );
        assert!(
            (w.ang - Vec3::new(0.0, 0.0, -0.04)).norm() < 1e-12,
            "{:?}",
            w.ang
        );
    }

    /// The hand's mass is a point mass at the grip: the model's mass grows by m, and the
    /// gravity torques by those of m g at the grip, `−J_pᵀ m g` (the point's Jacobian).
    #[test]
    fn the_hands_mass_is_a_point_mass_at_the_grip() {
        use ambf_algorithms::{forward_kinematics, frame_jacobian_from_kinematics, gravity, Data};
        let mut model = ambf_test_support::models::shipped("kuka");
        let q: Vec<f64> = (0..model.nv).map(|k| 0.1 * k as f64 - 0.2).collect();
        let (link, grip, m) = (model.nv, Vec3::new(0.01, -0.02, 0.05), 0.3);
        let mut d = Data::new(&model);
        let before = gravity(&model, &mut d, &q).unwrap().clone();
        let mass_before = model.total_mass();
        forward_kinematics(&model, &mut d, &q).unwrap();
        let placement = Se3::new(Mat3::identity(), grip);
        let j = frame_jacobian_from_kinematics(
            &model,
            &mut d,
            link,
            &placement,
            ambf_algorithms::ReferenceFrame::LocalWorldAligned,
        )
        .unwrap()
        .clone();
        Hand::add_mass_to(&mut model, link, grip, m);
        let after = gravity(&model, &mut Data::new(&model), &q).unwrap().clone();
        assert!((model.total_mass() - mass_before - m).abs() < 1e-12);
        let weight = Vec6::new(0.0, 0.0, -9.81 * m, 0.0, 0.0, 0.0);
        let expected = -(j.transpose() * weight);
        let err = (after - before - expected).amax();
        assert!(err < 1e-12, "{err}");
    }

    /// The hand acts through a disturbance whose wrench is replaced each step; a disturbance
    /// that does not exist is an error, not a panic.
    #[test]
    fn a_hand_on_a_simulator_is_a_replaced_disturbance() {
        use crate::{Disturbance, SimOptions, Simulator};
        let model = ambf_model::Model::from_adf(
            &std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
                .join("../../models/blender-kuka.yaml"),
            &Default::default(),
        )
        .unwrap();
        let mut sim = Simulator::new(model, SimOptions::default());
        let push = Force::new(Vec3::new(1.0, 2.0, 3.0), Vec3::zeros());
        assert!(sim.set_disturbance_wrench(0, push).is_err());
        sim.add_disturbance(Disturbance::force(
            7,
            Vec3::zeros(),
            Vec3::zeros(),
            0.0,
            f64::INFINITY,
        ))
        .unwrap();
        sim.set_disturbance_wrench(0, push).unwrap();
        assert_eq!(sim.disturbances()[0].wrench.lin, push.lin);
        let bad = Force::new(Vec3::new(f64::NAN, 0.0, 0.0), Vec3::zeros());
        assert!(sim.set_disturbance_wrench(0, bad).is_err());
    }
}
