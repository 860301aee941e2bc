//! How the master's motion becomes the slave's, as the dVRK maps an MTM onto a PSM: both
//! arms are seen in the camera's frame (the ECM's, which the surgeon looks through); while the
//! clutch is engaged, the master tool's position increment since engaging, in the camera frame
//! and multiplied by the motion scale, is the slave tool's increment; the slave tool's
//! orientation in the camera frame is the master's (absolute), which requires the two to be
//! aligned when the clutch engages. Forces go back through the same rotations, multiplied by
//! the force scale.
//!
//! With c_R_m and c_R_s the rotations from the master's and the slave's base (world)
//! coordinates to the camera's, s the motion scale and (p_m⁰, p_s⁰) the positions at engaging:
//!
//!   p_s = p_s⁰ + s · c_R_sᵀ c_R_m (p_m − p_m⁰),   R_s = c_R_sᵀ c_R_m R_m,
//!   f_m = k_f · c_R_mᵀ c_R_s f_s   (force and moment alike).
use crate::pose_error::log_so3;
use ambf_spatial::{Mat3, Se3, Vec3, Vec6};

/// The fixed part of the mapping: frames and scales.
#[derive(Clone, Copy, Debug)]
pub struct TeleopMapping {
    /// Rotation from the master's base coordinates to the camera's (c_R_m).
    pub camera_from_master: Mat3,
    /// Rotation from the slave's base coordinates to the camera's (c_R_s).
    pub camera_from_slave: Mat3,
    /// Slave motion per unit master motion (the dVRK's default is 0.2; 0.4 is common).
    pub motion_scale: f64,
    /// Force on the master per unit slave force.
    pub force_scale: f64,
    /// The largest master–slave orientation difference (rad, in the camera frame) at which
    /// the clutch may engage.
    pub alignment_tolerance: f64,
}

/// Why the clutch did not engage.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum EngageRefused {
    /// The master's and the slave's tool orientations differ by this angle (rad) in the
    /// camera frame, more than the tolerance: align the master first.
    NotAligned(f64),
}

impl std::fmt::Display for EngageRefused {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            EngageRefused::NotAligned(a) => write!(
                f,
                "the master's and the slave's tool orientations differ by {a:.4} rad in the \
                 camera frame: align the master before engaging"
            ),
        }
    }
}

/// The clutch: engaged, with the positions at engaging, or open.
#[derive(Clone, Copy, Debug, Default)]
pub struct Clutch {
    anchors: Option<(Vec3, Vec3)>,
}

impl TeleopMapping {
    /// The rotation from the master's base coordinates to the slave's: c_R_sᵀ c_R_m.
    pub fn slave_from_master(&self) -> Mat3 {
        self.camera_from_slave.transpose() * self.camera_from_master
    }

    /// The slave tool orientation the master's commands (absolute, in the camera frame).
    pub fn slave_orientation(&self, master: &Mat3) -> Mat3 {
        self.slave_from_master() * master
    }

    /// The angle between the two tools' orientations in the camera frame (rad).
    pub fn misalignment(&self, master: &Mat3, slave: &Mat3) -> f64 {
        log_so3(&(self.slave_orientation(master) * slave.transpose())).norm()
    }

    /// The master tool orientation that is aligned with the slave's.
    pub fn aligned_master_orientation(&self, slave: &Mat3) -> Mat3 {
        self.slave_from_master().transpose() * slave
    }

    /// The wrench on the master ([f; n], master base axes) that renders the slave's wrench
    /// `slave` (slave base axes).
    pub fn master_wrench(&self, slave: &Vec6) -> Vec6 {
        let r = self.slave_from_master().transpose();
        let f = r * slave.fixed_rows::<3>(0) * self.force_scale;
        let n = r * slave.fixed_rows::<3>(3) * self.force_scale;
        Vec6::new(f.x, f.y, f.z, n.x, n.y, n.z)
    }

    /// The slave velocity ([v; ω], slave base axes) the master's twist commands.
    pub fn slave_twist(&self, master: &Vec6) -> Vec6 {
        let r = self.slave_from_master();
        let v = r * master.fixed_rows::<3>(0) * self.motion_scale;
        let w = r * master.fixed_rows::<3>(3);
        Vec6::new(v.x, v.y, v.z, w.x, w.y, w.z)
    }
}

impl Clutch {
    /// Engages at the two tool poses, if they are aligned within the mapping's tolerance.
    pub fn engage(
        &mut self,
        map: &TeleopMapping,
        master: &Se3,
        slave: &Se3,
    ) -> Result<(), EngageRefused> {
        let angle = map.misalignment(&master.rot, &slave.rot);
        if angle.is_nan() || angle > map.alignment_tolerance {
            return Err(EngageRefused::NotAligned(angle));
        }
        self.anchors = Some((master.trans, slave.trans));
        Ok(())
    }

    /// Opens the clutch (the master moves freely, the slave holds).
    pub fn release(&mut self) {
        self.anchors = None;
    }

    /// Whether the clutch is engaged.
    pub fn is_engaged(&self) -> bool {
        self.anchors.is_some()
    }

    /// The slave tool pose the master's pose commands (`None` while open).
    pub fn slave_target(&self, map: &TeleopMapping, master: &Se3) -> Option<Se3> {
        let (pm0, ps0) = self.anchors?;
        let p = ps0 + map.slave_from_master() * (master.trans - pm0) * map.motion_scale;
        Some(Se3::new(map.slave_orientation(&master.rot), p))
    }

    /// The master tool pose that corresponds to the slave's (the inverse mapping: the
    /// position–position architecture's master target; `None` while open).
    pub fn master_target(&self, map: &TeleopMapping, slave: &Se3) -> Option<Se3> {
        let (pm0, ps0) = self.anchors?;
        let r = map.slave_from_master().transpose();
        let p = pm0 + r * (slave.trans - ps0) / map.motion_scale;
        Some(Se3::new(map.aligned_master_orientation(&slave.rot), p))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ambf_spatial::rpy_to_matrix;

    fn mapping() -> TeleopMapping {
        TeleopMapping {
            camera_from_master: rpy_to_matrix(0.3, -0.2, 1.1),
            camera_from_slave: rpy_to_matrix(-0.7, 0.4, 0.2),
            motion_scale: 0.4,
            force_scale: 0.5,
            alignment_tolerance: 0.1,
        }
    }

    /// A master displacement seen in the camera frame is the slave's, scaled, in the camera
    /// frame; the inverse mapping gives the master pose back; the rendered force does the
    /// same work on the master's motion as the slave's force on the slave's, times
    /// force_scale · motion_scale⁻¹ (power scaling of a scaled teleoperator).
    #[test]
    fn positions_orientations_and_forces_map_through_the_camera_frame() {
        let map = mapping();
        let slave = Se3::new(rpy_to_matrix(0.1, 0.5, -0.3), Vec3::new(0.1, -0.2, 0.3));
        let master_rot = map.aligned_master_orientation(&slave.rot);
        let master = Se3::new(master_rot, Vec3::new(-0.4, 0.1, 0.9));
        let mut clutch = Clutch::default();
        clutch.engage(&map, &master, &slave).unwrap();
        let dm = Vec3::new(0.02, -0.03, 0.05);
        let moved = Se3::new(rpy_to_matrix(0.2, 0.0, 0.1) * master.rot, master.trans + dm);
        let target = clutch.slave_target(&map, &moved).unwrap();
        let ds_cam = map.camera_from_slave * (target.trans - slave.trans);
        let dm_cam = map.camera_from_master * dm;
        assert!((ds_cam - 0.4 * dm_cam).norm() < 1e-15);
        let r_cam_s = map.camera_from_slave * target.rot;
        let r_cam_m = map.camera_from_master * moved.rot;
        assert!((r_cam_s - r_cam_m).norm() < 1e-14);
        let back = clutch.master_target(&map, &target).unwrap();
        assert!((back.trans - moved.trans).norm() < 1e-15);
        assert!((back.rot - moved.rot).norm() < 1e-14);
        let fs = Vec6::new(1.0, -2.0, 0.5, 0.1, 0.2, -0.3);
        let fm = map.master_wrench(&fs);
        let twist_m = Vec6::new(0.3, 0.1, -0.2, 0.5, -0.4, 0.2);
        let twist_s = map.slave_twist(&twist_m);
        let p_m = fm.dot(&twist_m);
        let f_part = fs.fixed_rows::<3>(0).dot(&twist_s.fixed_rows::<3>(0));
        let n_part = fs.fixed_rows::<3>(3).dot(&twist_s.fixed_rows::<3>(3));
        assert!((p_m - 0.5 * (f_part / 0.4 + n_part)).abs() < 1e-14);
    }

    #[test]
    fn the_clutch_refuses_a_misaligned_master() {
        let map = mapping();
        let slave = Se3::identity();
        let master =
            Se3::from_rotation(map.aligned_master_orientation(&rpy_to_matrix(0.3, 0.0, 0.0)));
        let mut clutch = Clutch::default();
        match clutch.engage(&map, &master, &slave) {
            Err(EngageRefused::NotAligned(a)) => assert!((a - 0.3).abs() < 1e-12, "{a}"),
            other => panic!("{other:?}"),
        }
        assert!(!clutch.is_engaged());
        assert!(clutch.slave_target(&map, &master).is_none());
    }
}
