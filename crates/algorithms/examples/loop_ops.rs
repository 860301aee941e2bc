//! Runs one loop algorithm many times on the full MTM (or the model given), for profilers
//! and instruction counters (`valgrind --tool=callgrind` on a build without AVX-512):
//! `cargo run --release -p ambf-algorithms --example loop_ops -- OP CALLS [MODEL]` with OP one
//! of closure_warm, actuated_gravity, closed_mass_matrix, closed_fd, closed_fd_step.
use ambf_algorithms::*;
use std::hint::black_box;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let op = args.get(1).map(String::as_str).unwrap_or("closure_warm");
    let calls: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(1000);
    let path = args.get(3).cloned().unwrap_or_else(|| {
        concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/blender-mtm.yaml").into()
    });
    let opts = ambf_description::LoadOptions {
        gravity: Some(ambf_spatial::Vec3::new(0.0, 0.0, -9.81)),
        ..Default::default()
    };
    let model = Model::from_adf(std::path::Path::new(&path), &opts).expect("model");
    let (mut d, mut ld) = (Data::new(&model), LoopData::new(&model));
    let mut closed = Vec::new();
    for k in 0..64 {
        let mut q = model.neutral();
        for (c, &j) in ld.actuated.clone().iter().enumerate() {
            q[j] = 0.3 * ((k * 7 + c * 3) as f64 * 0.37).sin();
        }
        if solve_closure(&model, &mut d, &mut ld, &mut q, 1e-12, 50).is_ok() {
            closed.push(q);
        }
    }
    let starts: Vec<Vec<f64>> = closed
        .iter()
        .map(|c| {
            let mut s = c.clone();
            for &j in &ld.actuated {
                s[j] += 1e-3;
            }
            s
        })
        .collect();
    eprintln!("{} closed poses, {calls} calls of {op}", closed.len());
    let na = ld.actuated.len();
    let (va, ta) = (vec![0.3; na], vec![0.1; na]);
    let mut scratch = vec![0.0; model.nv];
    for k in 0..calls {
        let i = k % closed.len();
        match op {
            "closure_warm" => {
                scratch.copy_from_slice(&starts[i]);
                black_box(solve_closure(&model, &mut d, &mut ld, &mut scratch, 1e-12, 50).ok());
            }
            "actuated_gravity" => {
                black_box(
                    actuated_gravity(&model, &mut d, &mut ld, &closed[i])
                        .map(|g| g[0])
                        .ok(),
                );
            }
            "closed_mass_matrix" => {
                black_box(
                    closed_mass_matrix(&model, &mut d, &mut ld, &closed[i])
                        .map(|m| m[0])
                        .ok(),
                );
            }
            "closed_fd" => {
                black_box(
                    closed_forward_dynamics(&model, &mut d, &mut ld, &closed[i], &va, &ta)
                        .map(|x| x[0])
                        .ok(),
                );
            }
            "closed_fd_step" => {
                scratch.copy_from_slice(&starts[i]);
                let _ = solve_closure(&model, &mut d, &mut ld, &mut scratch, 1e-12, 50);
                black_box(
                    closed_forward_dynamics(&model, &mut d, &mut ld, &scratch, &va, &ta)
                        .map(|x| x[0])
                        .ok(),
                );
            }
            "fk" => {
                black_box(forward_kinematics(&model, &mut d, &closed[i]).ok());
            }
            other => panic!("unknown op {other}"),
        }
    }
}
