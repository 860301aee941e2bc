//! A slider-crank closed by a prismatic joint, in closed form: crank of length r about the
//! origin (actuated), connecting rod of length l, slider on the x axis. At crank angle θ the
//! slider is at x = r cos θ + √(l² − r² sin² θ), y = 0, and moves with
//! ẋ = −r sin θ (1 + r cos θ / √(l² − r² sin² θ)) θ̇. The prismatic closure (slider → ground)
//! is the loop: its pivot rows across the slide axis and its three rotation rows close it, and
//! the slide direction stays free.
use ambf_algorithms::*;
use ambf_description::{load_adf_str, LoadOptions};
use ambf_model::{build_model, BuildOptions, ClosureKind};
use std::path::Path;

const R: f64 = 0.1;
const L: f64 = 0.35;

fn slider_crank() -> ambf_model::Model {
    let body = |id: &str, mass: f64, x: f64| {
        let m = if mass > 0.0 {
            format!("mass: {mass}\n  inertia: {{ix: 0.001, iy: 0.001, iz: 0.001}}\n  inertial offset: {{position: {{x: 0.02, y: 0, z: 0}}}}\n")
        } else {
            "mass: 0\n".to_string()
        };
        format!(
            "BODY {id}:\n  name: {id}\n  {m}  location: {{position: {{x: {x}, y: 0, z: 0}}, orientation: {{r: 0, p: 0, y: 0}}}}\n"
        )
    };
    #[allow(clippy::too_many_arguments)]
    let joint = |id: &str,
                 p: &str,
                 c: &str,
                 pp: f64,
                 cp: f64,
                 axis: &str,
                 ty: &str,
                 passive: bool| {
        format!(
            "JOINT {id}:\n  name: {id}\n  parent: BODY {p}\n  child: BODY {c}\n  parent pivot: {{x: {pp}, y: 0, z: 0}}\n  parent axis: {axis}\n  child pivot: {{x: {cp}, y: 0, z: 0}}\n  child axis: {axis}\n  type: {ty}\n  passive: {passive}\n"
        )
    };
    let z = "{x: 0, y: 0, z: 1}";
    let x = "{x: 1, y: 0, z: 0}";
    let mut s = String::from(
        "bodies: [BODY ground, BODY crank, BODY rod, BODY slider]\njoints: [JOINT ground-crank, JOINT crank-rod, JOINT rod-slider, JOINT slider-ground]\n",
    );
    s += &body("ground", 0.0, 0.0);
    s += &body("crank", 0.5, 0.0);
    s += &body("rod", 0.3, R);
    s += &body("slider", 0.8, R + L);
    s += &joint(
        "ground-crank",
        "ground",
        "crank",
        0.0,
        0.0,
        z,
        "revolute",
        false,
    );
    s += &joint("crank-rod", "crank", "rod", R, 0.0, z, "revolute", true);
    s += &joint("rod-slider", "rod", "slider", L, 0.0, z, "revolute", true);
    s += &joint(
        "slider-ground",
        "slider",
        "ground",
        0.0,
        R + L,
        x,
        "prismatic",
        true,
    );
    let opts = LoadOptions {
        gravity: Some(ambf_spatial::Vec3::new(0.0, -9.81, 0.0)),
        ..Default::default()
    };
    let adf = load_adf_str(&s, Path::new("slider_crank.yaml"), &opts).unwrap();
    build_model(&adf, &BuildOptions::default()).unwrap()
}

#[test]
fn a_prismatic_closure_closes_the_slider_crank_in_closed_form() {
    let m = slider_crank();
    assert_eq!((m.nv, m.loops.len()), (3, 1));
    assert_eq!(m.loops[0].kind, ClosureKind::Prismatic);
    let (mut d, mut ld) = (Data::new(&m), LoopData::new(&m));
    let crank = m.joint_index("ground-crank").unwrap();
    assert_eq!(ld.actuated, vec![crank]);
    let slider_link = m.bodies[m.body_index("slider").unwrap()].link;
    let rod_link = m.bodies[m.body_index("rod").unwrap()].link;
    let crank_link = m.bodies[m.body_index("crank").unwrap()].link;
    let mut q = vec![0.0; 3];
    for theta in [0.0, 0.3, -0.7, 1.2, 2.5, -2.9] {
        q[crank] = theta;
        solve_closure(&m, &mut d, &mut ld, &mut q, 1e-13, 50).unwrap();
        forward_kinematics(&m, &mut d, &q).unwrap();
        // The crank's world angle φ (θ up to AMBF's hinge sign), from the rod's origin at its
        // tip.
        let tip = d.o_m_i[rod_link].trans;
        let phi = tip.y.atan2(tip.x);
        assert!((phi.abs() - theta.abs()).abs() < 1e-12 && (tip.norm() - R).abs() < 1e-12);
        let p = d.o_m_i[slider_link].trans;
        let root = (L * L - R * R * phi.sin().powi(2)).sqrt();
        let x = R * phi.cos() + root;
        assert!(
            (p.x - x).abs() < 1e-10 && p.y.abs() < 1e-10 && p.z.abs() < 1e-12,
            "θ = {theta}: slider at {p:?}, expected x = {x}"
        );
        // Planar: the closure enforces the pivot across the slide (y) and the rotation
        // about z; one degree of freedom is left.
        assert_eq!(
            constraint_rank(&m, &mut d, &mut ld, &q).unwrap(),
            2,
            "θ = {theta}"
        );
        // The slider's velocity through G against the closed form, at the crank's world
        // angular rate φ̇.
        let g = velocity_map(&m, &mut d, &mut ld, &q).unwrap().clone();
        let qd: Vec<f64> = (0..3).map(|k| g[(k, 0)]).collect();
        forward_kinematics_velocity(&m, &mut d, &q, &qd).unwrap();
        let world = |i: usize| {
            let (o, v) = (&d.o_m_i[i], &d.v[i]);
            (o.rot * v.lin, o.rot * v.ang)
        };
        let phi_dot = world(crank_link).1.z;
        let (v, w) = world(slider_link);
        let xd = -R * phi.sin() * (1.0 + R * phi.cos() / root) * phi_dot;
        assert!(
            (phi_dot.abs() - 1.0).abs() < 1e-12,
            "θ̇ = 1 turns the crank at 1 rad/s"
        );
        assert!(
            (v.x - xd).abs() < 1e-9 && v.y.abs() < 1e-9 && w.norm() < 1e-9,
            "θ = {theta}: slider velocity {v:?}, ω {w:?}, expected ẋ = {xd}"
        );
    }
}
