//! Criterion benchmarks of the dynamics core on the shipped KUKA LWR and MTM (tree part),
//! and a scaling series on limbed trees (k limbs of 6 links: n = 6 … 48) whose RNEA, ABA,
//! FK and CRBA costs should grow linearly in n; and AMBF's world restated (`bullet`): one
//! step with AMBF's 10 solver iterations and the holding efforts a gravity compensation asks
//! for every step (warm: the pose moved by 1e-5 rad since the last call). Run: `cargo bench
//! -p ambf-algorithms`.
use ambf_algorithms::*;
use ambf_description::LoadOptions;
use ambf_model::{JointKind, LinkSpec, Model};
use ambf_spatial::{axis_angle, Inertia, Mat3, Se3, Vec3};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use std::hint::black_box;
use std::path::PathBuf;

fn shipped(name: &str) -> Model {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../models")
        .join(name);
    let opts = LoadOptions {
        gravity: Some(Vec3::new(0.0, 0.0, -9.81)),
        ..Default::default()
    };
    Model::from_adf(&path, &opts).expect("shipped model loads")
}

/// `limbs` chains of six revolute links hanging from the base, like a humanoid's limbs.
fn limbed_tree(limbs: usize) -> Model {
    let mut links = Vec::new();
    for l in 0..limbs {
        for k in 0..6 {
            let parent = if k == 0 { 0 } else { links.len() };
            let axis = Vec3::new((k % 3) as f64, 1.0, ((k + l) % 2) as f64);
            links.push(LinkSpec {
                name: format!("limb{l}_{k}"),
                parent,
                kind: JointKind::Revolute,
                joint_placement: Se3::new(
                    axis_angle(&axis, 0.3 + 0.1 * k as f64),
                    Vec3::new(0.0, 0.05, 0.2),
                ),
                inertia: Inertia::from_com(
                    1.0,
                    Vec3::new(0.01, 0.0, 0.1),
                    Mat3::from_diagonal(&Vec3::new(0.01, 0.012, 0.005)),
                ),
                limits: (-3.0, 3.0),
            });
        }
    }
    Model::from_links(&links, Vec3::new(0.0, 0.0, -9.81)).expect("valid tree")
}

fn states(n: usize) -> Vec<Vec<f64>> {
    let mut s: u64 = 0x9E37_79B9_7F4A_7C15;
    (0..64)
        .map(|_| {
            (0..n)
                .map(|_| {
                    s ^= s << 13;
                    s ^= s >> 7;
                    s ^= s << 17;
                    ((s >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
                })
                .collect()
        })
        .collect()
}

fn algorithms(c: &mut Criterion, label: &str, model: &Model) {
    let mut d = Data::new(model);
    let x = states(model.nv);
    let tip = model.nv;
    let frame = Se3::identity();
    let mut g = c.benchmark_group(label);
    let mut k = 0usize;
    let mut next = || {
        k = (k + 1) % 64;
        k
    };
    g.bench_function("fk", |b| {
        b.iter(|| forward_kinematics(model, &mut d, black_box(&x[next()])).is_ok())
    });
    g.bench_function("jacobian", |b| {
        b.iter(|| {
            frame_jacobian(
                model,
                &mut d,
                black_box(&x[next()]),
                tip,
                &frame,
                ReferenceFrame::LocalWorldAligned,
            )
            .map(|j| j[(0, 0)])
        })
    });
    g.bench_function("rnea", |b| {
        b.iter(|| rnea(model, &mut d, black_box(&x[next()]), &x[1], &x[2]).map(|t| t[0]))
    });
    g.bench_function("gravity", |b| {
        b.iter(|| gravity(model, &mut d, black_box(&x[next()])).map(|t| t[0]))
    });
    g.bench_function("crba", |b| {
        b.iter(|| crba(model, &mut d, black_box(&x[next()])).map(|m| m[(0, 0)]))
    });
    g.bench_function("aba", |b| {
        b.iter(|| aba(model, &mut d, black_box(&x[next()]), &x[1], &x[2]).map(|t| t[0]))
    });
    g.bench_function("coriolis_matrix", |b| {
        b.iter(|| coriolis_matrix(model, &mut d, black_box(&x[next()]), &x[1]).map(|m| m[(0, 0)]))
    });
    g.bench_function("task_space_inertia", |b| {
        b.iter(|| {
            task_space_inertia(
                model,
                &mut d,
                black_box(&x[next()]),
                tip,
                &frame,
                ReferenceFrame::LocalWorldAligned,
                0.0,
            )
            .map(|l| l[(0, 0)])
        })
    });
    g.finish();
}

fn shipped_models(c: &mut Criterion) {
    algorithms(c, "kuka", &shipped("blender-kuka.yaml"));
    algorithms(c, "mtm_tree", &shipped("blender-mtm.yaml"));
}

/// Loading an ADF file with its collision meshes (the MTM reads 10 STL files for AMBF's
/// inertia estimate) and building the model.
fn loading(c: &mut Criterion) {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../models/blender-mtm.yaml");
    let opts = LoadOptions::default();
    c.bench_function("load_mtm_with_meshes", |b| {
        b.iter(|| Model::from_adf(black_box(&path), &opts).map(|m| m.nv))
    });
}

/// The restated AMBF world of the KUKA and the full MTM: a step, and the holding efforts at a
/// pose that moves by 1e-5 rad per call (as under a gravity compensation that holds).
fn bullet_world(c: &mut Criterion) {
    for (label, file) in [("kuka", "blender-kuka.yaml"), ("mtm", "blender-mtm.yaml")] {
        let model = shipped(file);
        let (mut world, joints) =
            bullet::BulletWorld::for_model(&model, bullet::BulletOptions::default()).unwrap();
        let n = world.joint_names().count();
        let (index, known, driven) = (&joints.index, &joints.known, &joints.active);
        let mut q = vec![0.0; n];
        world.current_positions(&mut q);
        let tau = vec![0.0; n];
        let mut stepped = world.clone();
        c.bench_function(&format!("bullet_step_{label}"), |b| {
            b.iter(|| stepped.step(black_box(&tau)).map(|_| stepped.time()))
        });
        let (mut k, mut qk) = (0u32, q.clone());
        c.bench_function(&format!("bullet_hold_efforts_{label}"), |b| {
            b.iter(|| {
                k = k.wrapping_add(1);
                qk[index[1]] = q[index[1]] + 1e-5 * f64::from(k % 100);
                world
                    .hold_efforts(black_box(&qk), known, driven)
                    .map(|u| u[0])
            })
        });
    }
}

fn scaling(c: &mut Criterion) {
    let mut g = c.benchmark_group("scaling");
    for limbs in [1, 2, 4, 6, 8] {
        let model = limbed_tree(limbs);
        let mut d = Data::new(&model);
        let x = states(model.nv);
        g.bench_with_input(BenchmarkId::new("rnea", model.nv), &model, |b, m| {
            b.iter(|| rnea(m, &mut d, black_box(&x[0]), &x[1], &x[2]).map(|t| t[0]))
        });
        g.bench_with_input(BenchmarkId::new("aba", model.nv), &model, |b, m| {
            b.iter(|| aba(m, &mut d, black_box(&x[0]), &x[1], &x[2]).map(|t| t[0]))
        });
        g.bench_with_input(BenchmarkId::new("crba", model.nv), &model, |b, m| {
            b.iter(|| crba(m, &mut d, black_box(&x[0])).map(|t| t[(0, 0)]))
        });
        g.bench_with_input(BenchmarkId::new("fk", model.nv), &model, |b, m| {
            b.iter(|| forward_kinematics(m, &mut d, black_box(&x[0])).is_ok())
        });
    }
    g.finish();
}

criterion_group!(benches, shipped_models, loading, scaling, bullet_world);
criterion_main!(benches);
