//! Closed loops of the shipped dVRK arms: the number of independent constraints (the
//! mechanism's DOF), the position closure, and — independent of the constraint Jacobian —
//! the actuated gravity torques against finite differences of the potential energy along
//! the constraint manifold.
use ambf_algorithms::*;
use ambf_description::LoadOptions;
use ambf_model::Model;
use ambf_spatial::Vec3;
use std::path::PathBuf;

fn load(name: &str) -> Model {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../models")
        .join(format!("blender-{name}.yaml"));
    Model::from_adf(
        &p,
        &LoadOptions {
            gravity: Some(Vec3::new(0.0, 0.0, -9.81)),
            ..Default::default()
        },
    )
    .unwrap()
}

struct Lcg(u64);
impl Lcg {
    fn u(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Random actuated coordinates in the middle half of their ranges (passive ones from 0).
fn random_pose(m: &Model, ld: &LoopData, r: &mut Lcg) -> Vec<f64> {
    let mut q = vec![0.0; m.nv];
    for &k in &ld.actuated {
        let (lo, hi) = (m.lower[k].max(-1.5), m.upper[k].min(1.5));
        let mid = 0.5 * (lo + hi);
        q[k] = mid + 0.5 * (hi - lo) * (r.u() - 0.5);
    }
    q
}

#[test]
fn mechanism_degrees_of_freedom() {
    // MTM: 9 tree joints, one planar hinge closure (2 independent rows of 5) → 7 DOF.
    // PSM: 11 tree joints, two planar hinges and the RCM point (consistent with them) → 7.
    // ECM: 8 tree joints, the same structure → 4.
    for (name, dof) in [("mtm", 7), ("psm", 7), ("ecm", 4)] {
        let m = load(name);
        let mut d = Data::new(&m);
        let mut ld = LoopData::new(&m);
        let mut q = vec![0.0; m.nv];
        solve_closure(&m, &mut d, &mut ld, &mut q, 1e-12, 50).unwrap();
        let rank = constraint_rank(&m, &mut d, &mut ld, &q).unwrap();
        assert_eq!(m.nv - rank, dof, "{name}: rank {rank}");
        assert_eq!(
            ld.actuated.len(),
            dof,
            "{name}: actuated set from the ADF's passive flags"
        );
    }
}

#[test]
fn closure_converges_from_far_starts_and_reports_failure() {
    for name in ["mtm", "psm", "ecm"] {
        let m = load(name);
        let mut d = Data::new(&m);
        let mut ld = LoopData::new(&m);
        let mut r = Lcg(11);
        for _ in 0..20 {
            let mut q = random_pose(&m, &ld, &mut r);
            let qa: Vec<f64> = ld.actuated.iter().map(|&k| q[k]).collect();
            let rep = solve_closure(&m, &mut d, &mut ld, &mut q, 1e-10, 50)
                .unwrap_or_else(|e| panic!("{name}: {e}"));
            assert!(
                rep.pivot_residual < 1e-10 && rep.iterations <= 12,
                "{name}: {rep:?}"
            );
            // The actuated coordinates are untouched.
            assert!(ld.actuated.iter().zip(&qa).all(|(&k, &v)| q[k] == v));
        }
    }
    // A loop that cannot close: move a closure's pivot 1 m away.
    let mut m = load("mtm");
    m.loops[0].frame_b.trans += Vec3::new(1.0, 0.0, 0.0);
    let (mut d, mut ld) = (Data::new(&m), LoopData::new(&m));
    let mut q = vec![0.0; m.nv];
    match solve_closure(&m, &mut d, &mut ld, &mut q, 1e-10, 30) {
        Err(LoopError::NotClosed { pivot_residual, .. }) => {
            assert!(pivot_residual.is_finite() && pivot_residual > 0.1)
        }
        other => panic!("expected NotClosed, got {other:?}"),
    }
    assert!(q.iter().all(|x| x.is_finite()));
}

#[test]
fn actuated_gravity_is_the_gradient_of_potential_energy_on_the_manifold() {
    for name in ["mtm", "psm", "ecm"] {
        let m = load(name);
        let mut d = Data::new(&m);
        let mut ld = LoopData::new(&m);
        let mut r = Lcg(5);
        let h = 1e-5;
        let mut worst: f64 = 0.0;
        for _ in 0..100 {
            let mut q = random_pose(&m, &ld, &mut r);
            solve_closure(&m, &mut d, &mut ld, &mut q, 1e-13, 50).unwrap();
            let u = actuated_gravity(&m, &mut d, &mut ld, &q).unwrap().clone();
            let scale = u.amax().max(1e-3);
            for (c, &k) in ld.actuated.clone().iter().enumerate() {
                let mut energy = |s: f64| {
                    let mut qs = q.clone();
                    qs[k] += s;
                    solve_closure(&m, &mut d, &mut ld, &mut qs, 1e-13, 50).unwrap();
                    potential_energy(&m, &mut d, &qs).unwrap()
                };
                let dv = (energy(h) - energy(-h)) / (2.0 * h);
                let err = (u[c] - dv).abs() / scale;
                worst = worst.max(err);
                assert!(
                    err < 1e-6,
                    "{name}: coordinate {k}: Gᵀg = {} vs dV/dq = {dv}",
                    u[c]
                );
            }
        }
        eprintln!("{name}: worst relative error of Gᵀ g against dV/dq_a: {worst:.2e}");
    }
}

#[test]
fn constraint_jacobian_matches_finite_differences() {
    for name in ["mtm", "psm", "ecm"] {
        let m = load(name);
        let mut d = Data::new(&m);
        let mut ld = LoopData::new(&m);
        let mut r = Lcg(3);
        let q: Vec<f64> = (0..m.nv).map(|_| r.u() - 0.5).collect();
        loop_constraints(&m, &mut d, &mut ld, &q).unwrap();
        let (k1, k2) = (ld.k_pos.clone(), ld.k_rot.clone());
        let h = 1e-6;
        for k in 0..m.nv {
            let mut qp = q.clone();
            qp[k] += h;
            loop_constraints(&m, &mut d, &mut ld, &qp).unwrap();
            let (p1, p2) = (ld.phi_pos.clone(), ld.phi_rot.clone());
            qp[k] -= 2.0 * h;
            loop_constraints(&m, &mut d, &mut ld, &qp).unwrap();
            let fd1 = (p1 - &ld.phi_pos) / (2.0 * h);
            let fd2 = (p2 - &ld.phi_rot) / (2.0 * h);
            for rr in 0..fd1.len() {
                assert!(
                    (fd1[rr] - k1[(rr, k)]).abs() < 1e-6,
                    "{name} pivot row {rr} col {k}: {} vs {}",
                    k1[(rr, k)],
                    fd1[rr]
                );
            }
            for rr in 0..fd2.len() {
                // Orientation rows of prismatic/fixed closures are exact only when closed.
                assert!(
                    (fd2[rr] - k2[(rr, k)]).abs() < 1e-6,
                    "{name} axis row {rr} col {k}: {} vs {}",
                    k2[(rr, k)],
                    fd2[rr]
                );
            }
        }
    }
}
