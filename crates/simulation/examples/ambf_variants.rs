//! Which discrete damping/integration variant reproduces AMBF's own recording of the KUKA LWR
//! falling under gravity (tests/data/kuka_gravity_free_fall_nofloor.csv) best?
//! Prints the max |q − q_AMBF| per joint up to 0.1, 0.25, 0.5 and 0.538 s (the last row
//! before the first joint limit) for each variant.
//!
//! `cargo run --release -p ambf-simulation --example ambf_variants`
use ambf_algorithms::{aba, Data};
use ambf_description::LoadOptions;
use ambf_model::Model;
use ambf_simulation::{SimOptions, Simulator};
use ambf_spatial::Vec3;
use std::path::PathBuf;

/// One hand-written step: (workspace, q, q̇) updated in place.
type StepFn<'a> = dyn Fn(&mut Data, &mut Vec<f64>, &mut Vec<f64>) + 'a;

fn zero_q(n: usize) -> Vec<f64> {
    vec![0.0; n]
}

fn main() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let model = Model::from_adf(
        &root.join("../../models/blender-kuka.yaml"),
        &LoadOptions {
            gravity: Some(Vec3::new(0.0, 0.0, -9.81)),
            ..Default::default()
        },
    )
    .expect("KUKA model");
    // `--recording FILE` (a tests/data file name or a path): the free fall to compare with;
    // by default AMBF's with its 10 solver iterations.
    let args: Vec<String> = std::env::args().collect();
    let file = args
        .iter()
        .position(|a| a == "--recording")
        .and_then(|i| args.get(i + 1))
        .map_or("kuka_gravity_free_fall_nofloor.csv", String::as_str);
    let path = root.join("tests/data").join(file);
    let csv = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("the recording {}: {e}", path.display()));
    let n = model.nv;
    let rec: Vec<Vec<f64>> = csv
        .lines()
        .skip(1)
        .map(|l| {
            l.split(',')
                .skip(1)
                .take(n)
                .map(|x| x.parse().unwrap())
                .collect()
        })
        .collect();
    let dt = 0.001;
    let s = (1.0f64 - 0.95).powf(dt);
    let c = -(1.0f64 - 0.95).ln();
    // Up to the last row before the first joint limit (at 0.539 s in the converged recording,
    // 0.540 s in the other).
    let steps = 538;

    // Bullet's first steps: the average acceleration 2 q_k / (k (k + 1) dt²) against ABA's q̈(0).
    // The 10-iteration PGS solver reaches the reduced-coordinate q̈ only after
    // tens of steps; no reduced-coordinate variant reproduces this transient.
    let a0 = aba(
        &model,
        &mut Data::new(&model),
        &zero_q(n),
        &zero_q(n),
        &zero_q(n),
    )
    .unwrap()
    .clone();
    for k in [1usize, 2, 5, 10, 20, 50] {
        let r: Vec<String> = (0..n)
            .map(|j| {
                format!(
                    "{:.2}",
                    2.0 * rec[k - 1][j] / ((k * (k + 1)) as f64 * dt * dt) / a0[j]
                )
            })
            .collect();
        println!(
            "AMBF mean q̈ / ABA q̈(0) after {k:2} steps: [{}]",
            r.join(", ")
        );
    }
    let mut variants: Vec<(&str, Vec<Vec<f64>>)> = Vec::new();
    // C: the Simulator's default, q̈ at the undamped q̇ and the old velocity damped:
    // q̇⁺ = s q̇ + dt q̈(q, q̇).
    let mut sim = Simulator::new(model.clone(), SimOptions::default());
    let zero = vec![0.0; n];
    let traj = (0..steps)
        .map(|_| {
            sim.step(&zero).unwrap();
            sim.q().to_vec()
        })
        .collect();
    variants.push(("C (the simulator) q̇⁺ = s q̇ + dt q̈(q, q̇)", traj));
    let manual = |f: &StepFn| {
        let mut data = Data::new(&model);
        let (mut q, mut qd) = (vec![0.0; n], vec![0.0; n]);
        (0..steps)
            .map(|_| {
                f(&mut data, &mut q, &mut qd);
                q.clone()
            })
            .collect::<Vec<_>>()
    };
    // A: damp q̇ₖ first, q̈ at the damped q̇, semi-implicit Euler (the default until C).
    variants.push((
        "A damp, then SIE with q̈(q, s q̇)",
        manual(&|d, q, qd| {
            for v in qd.iter_mut() {
                *v *= s;
            }
            let a = aba(&model, d, q, qd, &zero).unwrap().clone();
            for j in 0..n {
                qd[j] += dt * a[j];
                q[j] += dt * qd[j];
            }
        }),
    ));
    // B: q̇⁺ = s (q̇ + dt q̈(q, q̇)) — the gravity impulse is damped too.
    variants.push((
        "B SIE, damp the new velocity",
        manual(&|d, q, qd| {
            let a = aba(&model, d, q, qd, &zero).unwrap().clone();
            for j in 0..n {
                qd[j] = s * (qd[j] + dt * a[j]);
                q[j] += dt * qd[j];
            }
        }),
    ));
    // G: between A and C, the velocity-product terms at √s q̇ (s·C(q, q̇)q̇ to first order):
    // q̇⁺ = s q̇ + dt q̈(q, √s q̇).
    variants.push((
        "G q̇⁺ = s q̇ + dt q̈(q, √s q̇)",
        manual(&|d, q, qd| {
            let v: Vec<f64> = qd.iter().map(|x| s.sqrt() * x).collect();
            let a = aba(&model, d, q, &v, &zero).unwrap().clone();
            for j in 0..n {
                qd[j] = s * qd[j] + dt * a[j];
                q[j] += dt * qd[j];
            }
        }),
    ));
    // D: continuous damping q̈ − c q̇ (the simple continuous model), SIE.
    variants.push((
        "D continuous damping −c q̇, SIE",
        manual(&|d, q, qd| {
            let a = aba(&model, d, q, qd, &zero).unwrap().clone();
            for j in 0..n {
                qd[j] += dt * (a[j] - c * qd[j]);
                q[j] += dt * qd[j];
            }
        }),
    ));
    // E: damping after the position update (positions use the undamped velocity).
    variants.push((
        "E SIE, damp after the position update",
        manual(&|d, q, qd| {
            let a = aba(&model, d, q, qd, &zero).unwrap().clone();
            for j in 0..n {
                qd[j] += dt * a[j];
                q[j] += dt * qd[j];
                qd[j] *= s;
            }
        }),
    ));
    // F: no damping at all (how much the damping matters).
    variants.push((
        "F SIE, no damping",
        manual(&|d, q, qd| {
            let a = aba(&model, d, q, qd, &zero).unwrap().clone();
            for j in 0..n {
                qd[j] += dt * a[j];
                q[j] += dt * qd[j];
            }
        }),
    ));
    if std::env::args().any(|a| a == "--scan") {
        for eps in [-0.02, -0.01, -0.005, 0.0, 0.002, 0.005, 0.01, 0.02, 0.05] {
            let s2 = (-c * (1.0 + eps) * dt).exp();
            let traj = manual(&|d, q, qd| {
                let a = aba(&model, d, q, qd, &zero).unwrap().clone();
                for j in 0..n {
                    qd[j] = s2 * qd[j] + dt * a[j];
                    q[j] += dt * qd[j];
                }
            });
            let e = traj
                .iter()
                .zip(&rec)
                .take(500)
                .flat_map(|(a, b)| a.iter().zip(b).map(|(x, y)| (x - y).abs()))
                .fold(0.0, f64::max);
            println!("scan c·(1{eps:+}): max err ≤0.5 s {e:.2e}");
        }
    }
    for (name, traj) in &variants {
        println!("{name}");
        let inst: Vec<String> = [10usize, 50, 100, 200, 300, 400, 450, 500]
            .iter()
            .map(|&k| {
                let e = (0..n)
                    .map(|j| (traj[k - 1][j] - rec[k - 1][j]).abs())
                    .fold(0.0, f64::max);
                format!("{:.0}ms {e:.1e}", k as f64)
            })
            .collect();
        println!("  |e(t)|∞: {}", inst.join(", "));
        for t_end in [0.1, 0.25, 0.5, 0.538] {
            let k = (t_end / dt).round() as usize;
            let mut e = vec![0.0f64; n];
            for (a, b) in traj.iter().zip(&rec).take(k) {
                for j in 0..n {
                    e[j] = e[j].max((a[j] - b[j]).abs());
                }
            }
            let emax = e.iter().cloned().fold(0.0, f64::max);
            println!(
                "  ≤{t_end:4} s  max {emax:.3e}  per joint [{}]",
                e.iter()
                    .map(|x| format!("{x:.2e}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            );
        }
    }
}
