//! URDF import against closed-form results (pendulum, slider), and errors that keep the
//! file and line through the model layer.
use ambf_algorithms::{crba, forward_kinematics, frame_placement, gravity, Data};
use ambf_model::{JointKind, Model, SourceFormat, UrdfOptions};
use ambf_spatial::{axis_angle, rpy_to_matrix, Vec3};
use std::path::Path;

const G: f64 = 9.81;

/// A revolute joint about y (axis written unnormalised) at height 1 m; the arm's inertial frame
/// is offset by `l` along x and turned by `theta` about z (inertia diag(a, b, c) in it); a tip
/// mass `m2` (isotropic inertia d) is fixed at `big_l` along x with an arbitrary rpy.
fn pendulum(m: f64, l: f64, theta: f64, abc: [f64; 3], m2: f64, d: f64, big_l: f64) -> String {
    let [a, b, c] = abc;
    format!(
        r#"<robot name="pendulum">
  <link name="base"/>
  <link name="arm">
    <inertial>
      <origin xyz="{l} 0 0" rpy="0 0 {theta}"/>
      <mass value="{m}"/>
      <inertia ixx="{a}" ixy="0" ixz="0" iyy="{b}" iyz="0" izz="{c}"/>
    </inertial>
  </link>
  <link name="tip">
    <inertial>
      <mass value="{m2}"/>
      <inertia ixx="{d}" ixy="0" ixz="0" iyy="{d}" iyz="0" izz="{d}"/>
    </inertial>
  </link>
  <joint name="shoulder" type="continuous">
    <parent link="base"/>
    <child link="arm"/>
    <origin xyz="0 0 1"/>
    <axis xyz="0 3 0"/>
  </joint>
  <joint name="tip_fix" type="fixed">
    <parent link="arm"/>
    <child link="tip"/>
    <origin xyz="{big_l} 0 0" rpy="0.3 0.2 0.1"/>
  </joint>
</robot>
"#
    )
}

#[test]
fn pendulum_matches_closed_form() {
    let (m, l, theta, abc, m2, d, big_l) = (2.0, 0.4, 0.7, [0.01, 0.02, 0.03], 0.5, 0.004, 0.9);
    let src = pendulum(m, l, theta, abc, m2, d, big_l);
    let model = Model::from_urdf_str(&src, Path::new("p.urdf"), &UrdfOptions::default()).unwrap();
    assert_eq!(model.nv, 1, "the fixed joint is merged");
    assert_eq!(model.source_format, SourceFormat::Urdf);
    assert_eq!(model.joint_names().collect::<Vec<_>>(), ["shoulder"]);
    assert_eq!(model.link_names, ["world", "arm"]);
    assert_eq!(
        (model.lower[0], model.upper[0]),
        (f64::NEG_INFINITY, f64::INFINITY)
    );
    assert_eq!(model.gravity, Vec3::new(0.0, 0.0, -G));
    assert!((model.total_mass() - (m + m2)).abs() < 1e-15);
    // Rotation about y: I_yy of the arm's inertia turned by theta about z is
    // a sin²θ + b cos²θ; parallel axis m l², plus the tip's d + m2 L².
    let [a, b, _] = abc;
    let m_expected =
        a * theta.sin().powi(2) + b * theta.cos().powi(2) + m * l * l + d + m2 * big_l * big_l;
    let tip = model.body_index("tip").unwrap();
    let mut data = Data::new(&model);
    for &q in &[-2.5, -0.3, 0.0, 0.8, 2.0] {
        let mm = crba(&model, &mut data, &[q]).unwrap()[(0, 0)];
        assert!(
            (mm - m_expected).abs() < 1e-13,
            "q {q}: M {mm} vs {m_expected}"
        );
        // The COMs at x = l, L rotate about y: z = 1 − r sin q, so V = g Σ m (1 − r sin q)
        // and g(q) = dV/dq = −g (m l + m2 L) cos q.
        let gq = gravity(&model, &mut data, &[q]).unwrap()[0];
        let g_expected = -G * (m * l + m2 * big_l) * q.cos();
        assert!(
            (gq - g_expected).abs() < 1e-12,
            "q {q}: g {gq} vs {g_expected}"
        );
        forward_kinematics(&model, &mut data, &[q]).unwrap();
        let b = &model.bodies[tip];
        let x = frame_placement(&data, b.link, &b.body_placement).unwrap();
        let p_expected = Vec3::new(big_l * q.cos(), 0.0, 1.0 - big_l * q.sin());
        assert!(
            (x.trans - p_expected).norm() < 1e-14,
            "q {q}: {:?}",
            x.trans
        );
        // The arm's link frame is the joint frame turned by q about y; the tip's is that
        // times its fixed rpy.
        let arm = &model.bodies[model.body_index("arm").unwrap()];
        let xa = frame_placement(&data, arm.link, &arm.body_placement).unwrap();
        let r_arm = axis_angle(&Vec3::y(), q);
        assert!((xa.rot - r_arm).norm() < 1e-14, "q {q}: {}", xa.rot);
        assert!((xa.trans - Vec3::new(0.0, 0.0, 1.0)).norm() < 1e-15);
        let r_tip = r_arm * rpy_to_matrix(0.3, 0.2, 0.1);
        assert!((x.rot - r_tip).norm() < 1e-14, "q {q}: {}", x.rot);
    }
}

#[test]
fn slider_down_and_gravity_override() {
    let src = r#"<robot name="slider">
  <link name="rail"/>
  <link name="carriage">
    <inertial><origin xyz="0.1 0.2 0.3" rpy="1 2 3"/><mass value="3"/>
      <inertia ixx="1" ixy="0.1" ixz="0.2" iyy="2" iyz="0.3" izz="3"/></inertial>
  </link>
  <joint name="slide" type="prismatic">
    <parent link="rail"/><child link="carriage"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-0.2" upper="0.5" effort="100" velocity="1"/>
  </joint>
</robot>"#;
    let g = Vec3::new(1.0, 2.0, -4.0);
    let model =
        Model::from_urdf_str(src, Path::new("s.urdf"), &UrdfOptions { gravity: Some(g) }).unwrap();
    assert_eq!(model.kinds[1], JointKind::Prismatic);
    assert_eq!((model.lower[0], model.upper[0]), (-0.2, 0.5));
    assert_eq!(model.gravity, g);
    let mut data = Data::new(&model);
    for &q in &[-0.2, 0.0, 0.4] {
        // A pure translation of the whole mass along −z: M = m, g(q) = dV/dq = m g_z.
        let mm = crba(&model, &mut data, &[q]).unwrap()[(0, 0)];
        assert!((mm - 3.0).abs() < 1e-14, "{mm}");
        let gq = gravity(&model, &mut data, &[q]).unwrap()[0];
        assert!((gq - 3.0 * g.z).abs() < 1e-13, "{gq}");
        forward_kinematics(&model, &mut data, &[q]).unwrap();
        let b = &model.bodies[model.body_index("carriage").unwrap()];
        let x = frame_placement(&data, b.link, &b.body_placement).unwrap();
        assert!((x.trans - Vec3::new(0.0, 0.0, -q)).norm() < 1e-15);
        assert!((x.rot - ambf_spatial::Mat3::identity()).norm() < 1e-15);
    }
}

#[test]
fn errors_keep_file_line_and_object() {
    let src = pendulum(2.0, 0.4, 0.7, [0.01, 0.02, 0.03], 0.5, 0.004, 0.9)
        .replace("type=\"continuous\"", "type=\"planar\"");
    let e = Model::from_urdf_str(&src, Path::new("p.urdf"), &UrdfOptions::default()).unwrap_err();
    assert_eq!(e.loc.file, Path::new("p.urdf"));
    let line = src
        .lines()
        .position(|l| l.contains("type=\"planar\""))
        .unwrap()
        + 1;
    assert_eq!(e.loc.line, line, "{e}");
    assert_eq!(e.object, "joint shoulder");
    assert!(e.message.contains("not supported yet"), "{e}");
    let e = Model::from_urdf(Path::new("/nonexistent.urdf"), &UrdfOptions::default()).unwrap_err();
    assert!(e.to_string().contains("/nonexistent.urdf"), "{e}");
}

#[test]
fn shipped_urdfs_build() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/rbd-benchmarks");
    for (f, nv, mass) in [
        // Moving mass = the sum of the non-root links' masses in the file.
        (
            "iiwa.urdf",
            7,
            Some(4.0 + 4.0 + 3.0 + 2.7 + 1.7 + 1.8 + 0.3),
        ),
        ("hyq.urdf", 12, Some(4.0 * (2.93 + 2.638 + 0.881))),
        ("atlas.urdf", 30, None),
    ] {
        let m = Model::from_urdf(&dir.join(f), &UrdfOptions::default())
            .unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(m.nv, nv, "{f}");
        assert!((1..=m.nv).all(|i| m.parents[i] < i));
        if let Some(mass) = mass {
            assert!(
                (m.total_mass() - mass).abs() < 1e-12,
                "{f}: {}",
                m.total_mass()
            );
        }
        assert_eq!(
            m.bodies.len(),
            m.nv + 1,
            "{f}: one body frame per URDF link"
        );
    }
}
