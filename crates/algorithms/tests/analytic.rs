//! Closed-form results from the textbooks: a pendulum and a planar two-link arm
//! (e.g. Spong, Hutchinson & Vidyasagar, *Robot Modeling and Control*, §7.4).
mod common;
use ambf_algorithms::*;
use ambf_model::{JointKind, LinkSpec, Model};
use ambf_spatial::{Inertia, Mat3, Se3, Vec3};
use common::{assert_close, Rng};

const G: f64 = 9.81;

/// A rod along the link's x axis: mass m, COM at lc, inertia `izz` about the COM (z axis).
fn rod(m: f64, lc: f64, izz: f64) -> Inertia {
    Inertia::from_com(
        m,
        Vec3::new(lc, 0.0, 0.0),
        Mat3::from_diagonal(&Vec3::new(izz * 0.1, izz, izz)),
    )
}

fn link(name: &str, parent: usize, at: Vec3, inertia: Inertia) -> LinkSpec {
    LinkSpec {
        name: name.into(),
        parent,
        kind: JointKind::Revolute,
        joint_placement: Se3::from_translation(at),
        inertia,
        limits: (-10.0, 10.0),
    }
}

#[test]
fn pendulum() {
    let (m, l, ic) = (1.3, 0.7, 0.05);
    let model = Model::from_links(
        &[link("rod", 0, Vec3::zeros(), rod(m, l, ic))],
        Vec3::new(0.0, -G, 0.0),
    )
    .unwrap();
    let mut data = Data::new(&model);
    let mut rng = Rng::new(7);
    for _ in 0..50 {
        let (q, qd, qdd, tau) = (
            rng.uniform(-3.0, 3.0),
            rng.uniform(-2.0, 2.0),
            rng.uniform(-2.0, 2.0),
            rng.uniform(-2.0, 2.0),
        );
        let inertia = ic + m * l * l;
        let grav = m * G * l * q.cos();
        assert_close(
            gravity(&model, &mut data, &[q]).unwrap()[0],
            grav,
            1e-13,
            "g",
        );
        assert_close(
            crba(&model, &mut data, &[q]).unwrap()[(0, 0)],
            inertia,
            1e-13,
            "M",
        );
        assert_close(
            rnea(&model, &mut data, &[q], &[qd], &[qdd]).unwrap()[0],
            inertia * qdd + grav,
            1e-13,
            "tau",
        );
        assert_close(
            aba(&model, &mut data, &[q], &[qd], &[tau]).unwrap()[0],
            (tau - grav) / inertia,
            1e-13,
            "qdd",
        );
    }
}

#[test]
fn two_link_planar_arm() {
    let (m1, l1, lc1, i1) = (2.0, 0.9, 0.4, 0.12);
    let (m2, lc2, i2) = (1.1, 0.35, 0.05);
    let model = Model::from_links(
        &[
            link("upper", 0, Vec3::zeros(), rod(m1, lc1, i1)),
            link("fore", 1, Vec3::new(l1, 0.0, 0.0), rod(m2, lc2, i2)),
        ],
        Vec3::new(0.0, -G, 0.0),
    )
    .unwrap();
    let mut data = Data::new(&model);
    let mut rng = Rng::new(8);
    for _ in 0..50 {
        let q = [rng.uniform(-3.0, 3.0), rng.uniform(-3.0, 3.0)];
        let qd = [rng.uniform(-2.0, 2.0), rng.uniform(-2.0, 2.0)];
        let qdd = [rng.uniform(-2.0, 2.0), rng.uniform(-2.0, 2.0)];
        let c2 = q[1].cos();
        let s2 = q[1].sin();
        let m11 = i1 + i2 + m1 * lc1 * lc1 + m2 * (l1 * l1 + lc2 * lc2 + 2.0 * l1 * lc2 * c2);
        let m12 = i2 + m2 * (lc2 * lc2 + l1 * lc2 * c2);
        let m22 = i2 + m2 * lc2 * lc2;
        let h = m2 * l1 * lc2 * s2;
        let cq = [
            -h * (2.0 * qd[0] * qd[1] + qd[1] * qd[1]),
            h * qd[0] * qd[0],
        ];
        let g1 = (m1 * lc1 + m2 * l1) * G * q[0].cos() + m2 * lc2 * G * (q[0] + q[1]).cos();
        let g2 = m2 * lc2 * G * (q[0] + q[1]).cos();
        let m = crba(&model, &mut data, &q).unwrap().clone();
        assert_close(m[(0, 0)], m11, 1e-13, "M11");
        assert_close(m[(0, 1)], m12, 1e-13, "M12");
        assert_close(m[(1, 1)], m22, 1e-13, "M22");
        let g = gravity(&model, &mut data, &q).unwrap().clone();
        assert_close(g[0], g1, 1e-13, "g1");
        assert_close(g[1], g2, 1e-13, "g2");
        let tau = rnea(&model, &mut data, &q, &qd, &qdd).unwrap().clone();
        assert_close(
            tau[0],
            m11 * qdd[0] + m12 * qdd[1] + cq[0] + g1,
            1e-12,
            "tau1",
        );
        assert_close(
            tau[1],
            m12 * qdd[0] + m22 * qdd[1] + cq[1] + g2,
            1e-12,
            "tau2",
        );
        // The textbook Coriolis matrix (Christoffel form) is the unique one for 2 DOF with
        // this structure: C = [[-h q̇2, -h (q̇1 + q̇2)], [h q̇1, 0]].
        let c = coriolis_matrix(&model, &mut data, &q, &qd).unwrap().clone();
        let expected = [[-h * qd[1], -h * (qd[0] + qd[1])], [h * qd[0], 0.0]];
        for r in 0..2 {
            for k in 0..2 {
                assert_close(c[(r, k)], expected[r][k], 1e-12, "C");
            }
        }
    }
}

#[test]
fn prismatic_slider_under_gravity() {
    // A mass on a vertical slider (local z = world z): g = m·9.81, M = m.
    let m = 0.8;
    let spec = LinkSpec {
        name: "slider".into(),
        parent: 0,
        kind: JointKind::Prismatic,
        joint_placement: Se3::identity(),
        inertia: Inertia::from_com(m, Vec3::new(0.1, 0.0, 0.0), Mat3::identity() * 0.01),
        limits: (-1.0, 1.0),
    };
    let model = Model::from_links(&[spec], Vec3::new(0.0, 0.0, -G)).unwrap();
    let mut data = Data::new(&model);
    assert_close(
        gravity(&model, &mut data, &[0.3]).unwrap()[0],
        m * G,
        1e-14,
        "g",
    );
    assert_close(
        crba(&model, &mut data, &[0.3]).unwrap()[(0, 0)],
        m,
        1e-14,
        "M",
    );
    assert_close(
        aba(&model, &mut data, &[0.3], &[0.2], &[0.0]).unwrap()[0],
        -G,
        1e-13,
        "free fall",
    );
}
