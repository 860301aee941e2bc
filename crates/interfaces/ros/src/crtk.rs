//! CRTK's topic names and message conversions (the Collaborative Robotics Toolkit, the
//! dVRK's convention): an arm under namespace `NS` (`/MTMR`, `/PSM1`) publishes its state and
//! reads its commands on
//!
//! | topic | type | direction |
//! |---|---|---|
//! | `NS/measured_js` | sensor_msgs/JointState | state: positions, velocities, efforts |
//! | `NS/setpoint_js` | sensor_msgs/JointState | state: the servo's joint setpoint |
//! | `NS/measured_cp` | geometry_msgs/PoseStamped | state: the tool pose (base frame) |
//! | `NS/measured_cv` | geometry_msgs/TwistStamped | state: the tool twist (base axes) |
//! | `NS/operating_state` | crtk_msgs/OperatingState | state: DISABLED/ENABLED/…, is_homed, is_busy |
//! | `NS/servo_jp` | sensor_msgs/JointState | command: joint positions |
//! | `NS/servo_jf` | sensor_msgs/JointState | command: joint efforts |
//! | `NS/servo_cp` | geometry_msgs/PoseStamped | command: tool pose |
//! | `NS/body/servo_cf` | geometry_msgs/WrenchStamped | command: tool wrench, tool axes |
//! | `NS/spatial/servo_cf` | geometry_msgs/WrenchStamped | command: tool wrench, base axes |
//! | `NS/use_gravity_compensation` | std_msgs/Bool | command |
//! | `NS/state_command` | crtk_msgs/StringStamped | command: enable, disable, home, … |
use crate::{geometry_msgs, sensor_msgs};
use ambf_model::{JointMap, Model};
use ambf_spatial::{Se3, Vec6};
use roslibrust::codegen::Time;

/// The CRTK topic `leaf` of the arm under `namespace` (`/MTMR` + `measured_js`).
pub fn topic(namespace: &str, leaf: &str) -> String {
    format!("{}/{leaf}", namespace.trim_end_matches('/'))
}

/// A ROS stamp in seconds.
pub(crate) fn stamp_seconds(t: &Time) -> f64 {
    f64::from(t.secs) + 1e-9 * f64::from(t.nsecs)
}

/// A pose message's rigid transform (the quaternion normalised; `None` when it is not
/// finite or has zero norm).
pub fn pose_from_msg(p: &geometry_msgs::Pose) -> Option<Se3> {
    let q = nalgebra::Quaternion::new(
        p.orientation.w,
        p.orientation.x,
        p.orientation.y,
        p.orientation.z,
    );
    let t = ambf_spatial::Vec3::new(p.position.x, p.position.y, p.position.z);
    let finite = q.coords.iter().chain(t.iter()).all(|x| x.is_finite());
    if !finite || q.norm() < 1e-9 {
        return None;
    }
    let rot = nalgebra::UnitQuaternion::from_quaternion(q).to_rotation_matrix();
    Some(Se3::new(*rot.matrix(), t))
}

/// A rigid transform as a pose message.
pub fn pose_to_msg(x: &Se3) -> geometry_msgs::Pose {
    let q = nalgebra::UnitQuaternion::from_matrix(&x.rot);
    geometry_msgs::Pose {
        position: geometry_msgs::Point {
            x: x.trans.x,
            y: x.trans.y,
            z: x.trans.z,
        },
        orientation: geometry_msgs::Quaternion {
            x: q.i,
            y: q.j,
            z: q.k,
            w: q.w,
        },
    }
}

/// A wrench message as `[f; n]`.
pub fn wrench_from_msg(w: &geometry_msgs::Wrench) -> Vec6 {
    Vec6::new(
        w.force.x, w.force.y, w.force.z, w.torque.x, w.torque.y, w.torque.z,
    )
}

/// The joints an arm lists in its `measured_js` and reads from `servo_jp`/`servo_jf`: its
/// actuated joints in model order, by the model's (AMBF's) names. A command with names is
/// matched by name; one without (the CRTK Python client sends none) is read in this order.
pub struct CrtkJoints {
    map: JointMap,
    /// The last named command's map (a client sends the same names every time).
    named: Option<JointMap>,
}

impl CrtkJoints {
    /// The actuated joints `actuated` (model indices) of `model`.
    pub fn new(model: &Model, actuated: &[usize]) -> Result<Self, String> {
        let names: Vec<&str> = actuated
            .iter()
            .map(|&k| model.joints[k + 1].name.as_str())
            .collect();
        let map = JointMap::new(model, &names, actuated).map_err(|e| e.to_string())?;
        Ok(Self { map, named: None })
    }

    /// The names, in the published order.
    pub fn names(&self) -> &[String] {
        self.map.names()
    }

    /// The published order's values of model-order `values`.
    pub fn gather_into(&self, values: &[f64], out: &mut Vec<f64>) {
        out.clear();
        out.extend(self.map.gather(values).map(|v| v.unwrap_or(0.0)));
    }

    /// Scatters a command's `values` (named by `names`, or in the published order when
    /// `names` is empty) into model order `out`; entries it does not name are left as they
    /// are. Errors say what does not fit.
    pub fn scatter(
        &mut self,
        model: &Model,
        names: &[String],
        values: &[f64],
        out: &mut [f64],
    ) -> Result<(), String> {
        if names.is_empty() || self.map.matches(names) {
            if values.len() != self.map.len() {
                return Err(format!(
                    "{} values for the {} joints [{}] (without names a command lists every \
                     joint, in measured_js's order)",
                    values.len(),
                    self.map.len(),
                    self.map.names().join(", ")
                ));
            }
            self.map.to_model(values, out);
            return Ok(());
        }
        if values.len() != names.len() {
            return Err(format!("{} names but {} values", names.len(), values.len()));
        }
        if !self.named.as_ref().is_some_and(|m| m.matches(names)) {
            self.named = Some(JointMap::new(model, names, &[]).map_err(|e| e.to_string())?);
        }
        if let Some(m) = &self.named {
            m.to_model(values, out);
        }
        Ok(())
    }
}

/// A JointState with the given names and capacity for their values.
pub(crate) fn joint_state(names: &[String]) -> sensor_msgs::JointState {
    let n = names.len();
    sensor_msgs::JointState {
        name: names.to_vec(),
        position: Vec::with_capacity(n),
        velocity: Vec::with_capacity(n),
        effort: Vec::with_capacity(n),
        ..Default::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn topics_and_poses() {
        assert_eq!(topic("/MTMR/", "body/servo_cf"), "/MTMR/body/servo_cf");
        let x = Se3::new(
            ambf_spatial::axis_angle(&ambf_spatial::Vec3::new(0.0, 0.6, 0.8), 0.7),
            ambf_spatial::Vec3::new(0.1, -0.2, 0.3),
        );
        let back = pose_from_msg(&pose_to_msg(&x)).unwrap();
        assert!((back.rot - x.rot).amax() < 1e-12 && (back.trans - x.trans).amax() < 1e-15);
        let mut bad = pose_to_msg(&x);
        bad.orientation.w = f64::NAN;
        assert!(pose_from_msg(&bad).is_none());
    }
}
