//! What each pass leaves in `Data`: the public fields are filled with NaN, the pass runs, and
//! exactly the fields the crate documentation lists for it must have changed (the others
//! must still be all NaN). Entry 0 of the per-link arrays (the world, the root of every
//! chain) keeps its value, and so do the entries of M that CRBA never writes (joints on
//! different branches: zero from `Data::new`), so M is poisoned on its diagonal only.
mod common;
use ambf_algorithms::*;
use ambf_model::Model;
use ambf_spatial::{Force, Motion, Se3};
use common::{random_chain, random_tree, Rng};
use nalgebra::{Matrix3, Vector3};

const FIELDS: [&str; 14] = [
    "li_m_i",
    "o_m_i",
    "v",
    "a",
    "tau",
    "g",
    "m",
    "qdd",
    "c",
    "j",
    "lambda",
    "lambda_inv",
    "chol",
    "regressor",
];

fn poison(data: &mut Data) {
    let nan = f64::NAN;
    let se3 = Se3::new(Matrix3::from_element(nan), Vector3::from_element(nan));
    let motion = Motion::new(Vector3::from_element(nan), Vector3::from_element(nan));
    data.li_m_i[1..].fill(se3);
    data.o_m_i[1..].fill(se3);
    data.v[1..].fill(motion);
    data.a[1..].fill(motion);
    data.tau.fill(nan);
    data.g.fill(nan);
    data.m.fill(0.0);
    data.m.fill_diagonal(nan);
    data.qdd.fill(nan);
    data.c.fill(nan);
    data.j.fill(nan);
    data.lambda.fill(nan);
    data.lambda_inv.fill(nan);
    data.chol.fill(nan);
    data.regressor.fill(nan);
}

/// The fields in which some entry (past entry 0 of the per-link arrays) is no longer NaN.
fn changed(data: &Data) -> Vec<&'static str> {
    let se3 = |v: &[Se3]| {
        v[1..]
            .iter()
            .any(|x| !x.rot[(0, 0)].is_nan() || !x.trans[0].is_nan())
    };
    let motion = |v: &[Motion]| {
        v[1..]
            .iter()
            .any(|x| !x.lin[0].is_nan() || !x.ang[2].is_nan())
    };
    let mat = |m: &[f64]| m.iter().any(|x| !x.is_nan());
    let flags = [
        se3(&data.li_m_i),
        se3(&data.o_m_i),
        motion(&data.v),
        motion(&data.a),
        mat(data.tau.as_slice()),
        mat(data.g.as_slice()),
        data.m.diagonal().iter().any(|x| !x.is_nan()),
        mat(data.qdd.as_slice()),
        mat(data.c.as_slice()),
        mat(data.j.as_slice()),
        mat(data.lambda.as_slice()),
        mat(data.lambda_inv.as_slice()),
        mat(data.chol.as_slice()),
        mat(data.regressor.as_slice()),
    ];
    FIELDS
        .iter()
        .zip(flags)
        .filter(|(_, c)| *c)
        .map(|(f, _)| *f)
        .collect()
}

type Pass = fn(&Model, &mut Data, &[f64], &[f64], &[Force]);

fn ok<T, E: std::fmt::Debug>(r: Result<T, E>) {
    r.expect("the pass runs");
}

#[test]
fn each_pass_writes_the_fields_it_documents() {
    #[rustfmt::skip]
    let passes: [(&str, Pass, &[&str]); 22] = [
        ("forward_kinematics", |m, d, q, _, _| ok(forward_kinematics(m, d, q)), &["o_m_i"]),
        ("forward_kinematics_velocity", |m, d, q, v, _| ok(forward_kinematics_velocity(m, d, q, v)), &["li_m_i", "o_m_i", "v"]),
        ("kinetic_energy", |m, d, q, v, _| ok(kinetic_energy(m, d, q, v)), &["li_m_i", "o_m_i", "v"]),
        ("potential_energy", |m, d, q, _, _| ok(potential_energy(m, d, q)), &["o_m_i"]),
        ("frame_jacobian", |m, d, q, _, _| ok(frame_jacobian(m, d, q, m.nv, &Se3::identity(), ReferenceFrame::Local)), &["o_m_i", "j"]),
        ("frame_acceleration_bias", |m, d, q, v, _| ok(frame_acceleration_bias(m, d, q, v, m.nv, &Se3::identity(), ReferenceFrame::World)), &["li_m_i", "o_m_i", "v", "a"]),
        ("rnea", |m, d, q, v, _| ok(rnea(m, d, q, v, v)), &["tau"]),
        ("rnea_with_external_forces", |m, d, q, v, f| ok(rnea_with_external_forces(m, d, q, v, v, f)), &["tau"]),
        ("nonlinear_effects", |m, d, q, v, _| ok(nonlinear_effects(m, d, q, v)), &["tau"]),
        ("link_wrench_torques", |m, d, q, _, f| ok(link_wrench_torques(m, d, q, f)), &["tau"]),
        ("gravity", |m, d, q, _, _| ok(gravity(m, d, q)), &["g"]),
        ("crba", |m, d, q, _, _| ok(crba(m, d, q)), &["m"]),
        ("coriolis_matrix", |m, d, q, v, _| ok(coriolis_matrix(m, d, q, v)), &["c"]),
        ("joint_torque_regressor", |m, d, q, v, _| ok(joint_torque_regressor(m, d, q, v, v)), &["li_m_i", "o_m_i", "v", "a", "regressor"]),
        ("aba", |m, d, q, v, _| ok(aba(m, d, q, v, v)), &["li_m_i", "v", "a", "qdd"]),
        ("aba_world", |m, d, q, v, _| ok(aba_world(m, d, q, v, v)), &["o_m_i", "qdd"]),
        ("solve_mass_matrix", |m, d, q, v, _| ok(solve_mass_matrix(m, d, q, v)), &["o_m_i", "qdd"]),
        ("task_space_inverse_inertia", |m, d, q, _, _| ok(task_space_inverse_inertia(m, d, q, m.nv, &Se3::identity(), ReferenceFrame::LocalWorldAligned)), &["o_m_i", "m", "j", "lambda_inv", "chol"]),
        ("task_space_inertia", |m, d, q, _, _| ok(task_space_inertia(m, d, q, m.nv, &Se3::identity(), ReferenceFrame::LocalWorldAligned, 0.0)), &["o_m_i", "m", "j", "lambda", "lambda_inv", "chol"]),
        // The `_from_kinematics` passes and `frame_placement` read what an earlier pass wrote
        // (kept through the poisoning) and must write nothing else than they list.
        ("frame_jacobian_from_kinematics", |m, d, q, _, _| {
            ok(forward_kinematics(m, d, q));
            poison_all_but(d, false);
            ok(frame_jacobian_from_kinematics(m, d, m.nv, &Se3::identity(), ReferenceFrame::World));
        }, &["o_m_i", "j"]),
        ("task_space_inverse_inertia_from_kinematics", |m, d, q, _, _| {
            ok(crba(m, d, q));
            ok(forward_kinematics(m, d, q));
            poison_all_but(d, true);
            ok(task_space_inverse_inertia_from_kinematics(m, d, m.nv, &Se3::identity(), ReferenceFrame::LocalWorldAligned));
        }, &["o_m_i", "m", "j", "lambda_inv", "chol"]),
        ("frame_placement", |m, d, q, _, _| {
            ok(forward_kinematics(m, d, q));
            poison_all_but(d, false);
            ok(frame_placement(d, m.nv, &Se3::identity()));
        }, &["o_m_i"]),
    ];
    let mut rng = Rng::new(5);
    for model in [random_tree(7, 3, true), random_chain(5, 9, true)] {
        let mut data = Data::new(&model);
        let (q, v) = (rng.vec(model.nv, 1.5), rng.vec(model.nv, 1.5));
        let f: Vec<Force> = (0..=model.nv)
            .map(|_| Force::new(rng.vec3(1.0), rng.vec3(1.0)))
            .collect();
        for (name, pass, documented) in passes {
            poison(&mut data);
            pass(&model, &mut data, &q, &v, &f);
            let mut expected: Vec<&str> = documented.to_vec();
            expected.sort();
            let mut got = changed(&data);
            got.sort();
            assert_eq!(got, expected, "{name}");
        }
    }
}

/// Poisons every public field but the world placements (and M, with `keep_m`): the inputs
/// of the passes that read an earlier pass's results.
fn poison_all_but(d: &mut Data, keep_m: bool) {
    let (o, m) = (d.o_m_i.clone(), d.m.clone());
    poison(d);
    d.o_m_i = o;
    if keep_m {
        d.m = m;
    }
}

#[test]
fn the_world_entries_stay_the_roots() {
    // Entry 0 of the per-link arrays is the world: identity placement, zero velocity; the
    // only passes that set an acceleration there say so (aba: −g; the bias: 0).
    let model = random_tree(6, 4, true);
    let mut data = Data::new(&model);
    let mut rng = Rng::new(8);
    let (q, v) = (rng.vec(model.nv, 1.0), rng.vec(model.nv, 1.0));
    aba(&model, &mut data, &q, &v, &v).unwrap();
    assert_eq!(data.a[0].lin, -model.gravity);
    aba_world(&model, &mut data, &q, &v, &v).unwrap();
    frame_acceleration_bias(
        &model,
        &mut data,
        &q,
        &v,
        1,
        &Se3::identity(),
        ReferenceFrame::Local,
    )
    .unwrap();
    assert_eq!(data.a[0], Motion::zero());
    assert_eq!(data.v[0], Motion::zero());
    assert_eq!(data.o_m_i[0].rot, Matrix3::identity());
    assert_eq!(data.li_m_i[0].trans, Vector3::zeros());
}

type LoopPass = fn(&Model, &mut Data, &mut LoopData, &[f64], &[f64]);

#[test]
fn each_loop_pass_writes_the_fields_it_documents() {
    let model = common::shipped_model("mtm");
    let mut data = Data::new(&model);
    let mut q = model.neutral();
    solve_closure(
        &model,
        &mut data,
        &mut LoopData::new(&model),
        &mut q,
        1e-12,
        50,
    )
    .unwrap();
    let na = LoopData::new(&model).actuated.len();
    let va = vec![0.3; na];
    #[rustfmt::skip]
    let passes: [(&str, LoopPass, &[&str]); 11] = [
        ("loop_constraints", |m, d, l, q, _| ok(loop_constraints(m, d, l, q)), &["o_m_i"]),
        ("solve_closure", |m, d, l, q, _| ok(solve_closure(m, d, l, &mut q.to_vec(), 1e-12, 50)), &["o_m_i"]),
        ("velocity_map", |m, d, l, q, _| ok(velocity_map(m, d, l, q)), &["o_m_i"]),
        ("constraint_rank", |m, d, l, q, _| ok(constraint_rank(m, d, l, q)), &["o_m_i"]),
        ("actuated_gravity", |m, d, l, q, _| ok(actuated_gravity(m, d, l, q)), &["o_m_i", "g"]),
        ("closed_mass_matrix", |m, d, l, q, _| ok(closed_mass_matrix(m, d, l, q)), &["o_m_i", "m"]),
        ("closed_motion", |m, d, l, q, va| ok(closed_motion(m, d, l, q, va)), &["li_m_i", "o_m_i", "v", "a"]),
        ("closed_inverse_dynamics", |m, d, l, q, va| ok(closed_inverse_dynamics(m, d, l, q, va, va)), &["li_m_i", "o_m_i", "v", "a", "tau"]),
        ("closed_torque_regressor", |m, d, l, q, va| ok(closed_torque_regressor(m, d, l, q, va, va)), &["li_m_i", "o_m_i", "v", "a", "regressor"]),
        ("closed_forward_dynamics", |m, d, l, q, va| ok(closed_forward_dynamics(m, d, l, q, va, va)), &["li_m_i", "o_m_i", "v", "a", "tau", "m"]),
        ("loop_impulse", |m, d, l, q, _| {
            let mut imp = LoopImpulse::new(m, SoftClosure::default());
            ok(loop_impulse(m, d, l, &mut imp, q, &mut vec![0.1; m.nv], 1e-3));
        }, &["o_m_i", "m"]),
    ];
    for (name, pass, documented) in passes {
        let mut ld = LoopData::new(&model);
        poison(&mut data);
        pass(&model, &mut data, &mut ld, &q, &va);
        let mut expected: Vec<&str> = documented.to_vec();
        expected.sort();
        let mut got = changed(&data);
        got.sort();
        assert_eq!(got, expected, "{name}");
    }
    // loop_bias writes through the acceleration bias.
    poison(&mut data);
    let mut ld = LoopData::new(&model);
    let (mut b1, mut b2) = (ld.bias_pos.clone(), ld.bias_rot.clone());
    let qd = velocity_map(&model, &mut data, &mut ld, &q).unwrap()
        * nalgebra::DVector::from_vec(va.clone());
    poison(&mut data);
    loop_bias(&model, &mut data, &q, qd.as_slice(), &mut b1, &mut b2).unwrap();
    let mut got = changed(&data);
    got.sort();
    assert_eq!(got, ["a", "li_m_i", "o_m_i", "v"], "loop_bias");
}
