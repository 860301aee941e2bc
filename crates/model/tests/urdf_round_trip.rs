//! `to_urdf` then `from_urdf_str` on the five shipped ADF robots gives the same kinematics and
//! dynamics: world placement of every body frame, M (CRBA), RNEA and g at 50 random states,
//! joints matched by name (the URDF model numbers its links depth first, the ADF model
//! breadth first).
use ambf_algorithms::{crba, forward_kinematics, gravity, rnea, Data};
use ambf_description::LoadOptions;
use ambf_model::{to_urdf, Model, SourceFormat, UrdfOptions};
use ambf_spatial::Vec3;
use std::path::PathBuf;

const MODELS: [&str; 5] = ["ecm", "kuka-lbr-med", "kuka", "mtm", "psm"];
const STATES: usize = 50;
const TOL: f64 = 1e-10;

/// xorshift64*: deterministic, dependency-free.
struct Rng(u64);

impl Rng {
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        let mut x = self.0;
        x ^= x >> 12;
        x ^= x << 25;
        x ^= x >> 27;
        self.0 = x;
        let u = (x.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64;
        lo + (hi - lo) * u
    }
    fn vec(&mut self, n: usize, s: f64) -> Vec<f64> {
        (0..n).map(|_| self.uniform(-s, s)).collect()
    }
}

/// `|a − b| / max(1, |b|)`.
fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1.0)
}

#[test]
fn adf_to_urdf_and_back_keeps_the_dynamics() {
    let g = Vec3::new(0.4, -0.3, -9.81);
    for name in MODELS {
        let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("../../models")
            .join(format!("blender-{name}.yaml"));
        let adf = Model::from_adf(
            &path,
            &LoadOptions {
                gravity: Some(g),
                ..LoadOptions::default()
            },
        )
        .unwrap_or_else(|e| panic!("{e}"));
        let text = to_urdf(&adf, name);
        let urdf_path = PathBuf::from(format!("{name}.urdf"));
        let back = Model::from_urdf_str(&text, &urdf_path, &UrdfOptions { gravity: Some(g) })
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(back.source_format, SourceFormat::Urdf);
        assert_eq!(back.nv, adf.nv, "{name}");
        assert_eq!(back.gravity, adf.gravity);

        // perm[k]: the URDF model's coordinate of the ADF model's coordinate k.
        let perm: Vec<usize> = adf
            .joint_names()
            .map(|n| {
                back.joint_index(n)
                    .unwrap_or_else(|| panic!("{name}: joint {n} lost"))
            })
            .collect();
        for (k, &p) in perm.iter().enumerate() {
            assert_eq!(back.kinds[p + 1], adf.kinds[k + 1], "{name}");
            if adf.lower[k].is_finite() {
                assert_eq!((back.lower[p], back.upper[p]), (adf.lower[k], adf.upper[k]));
            }
        }
        let to_urdf_order = |x: &[f64]| {
            let mut y = vec![0.0; x.len()];
            for (k, &p) in perm.iter().enumerate() {
                y[p] = x[k];
            }
            y
        };

        let mut rng = Rng(0x5EED_0000 + name.len() as u64);
        let (mut da, mut db) = (Data::new(&adf), Data::new(&back));
        let mut worst = [0.0f64; 4];
        for _ in 0..STATES {
            let q = rng.vec(adf.nv, 2.0);
            let qd = rng.vec(adf.nv, 1.0);
            let qdd = rng.vec(adf.nv, 1.0);
            let (qb, qdb, qddb) = (to_urdf_order(&q), to_urdf_order(&qd), to_urdf_order(&qdd));

            forward_kinematics(&adf, &mut da, &q).unwrap();
            forward_kinematics(&back, &mut db, &qb).unwrap();
            for b in &adf.bodies {
                let xa = da.o_m_i[b.link] * b.body_placement;
                let fb = back
                    .body_index(&format!("{}__body", b.name))
                    .unwrap_or_else(|| panic!("{name}: no frame for body {}", b.name));
                let bb = &back.bodies[fb];
                let xb = db.o_m_i[bb.link] * bb.body_placement;
                let e = (xa.to_homogeneous() - xb.to_homogeneous()).amax();
                worst[0] = worst[0].max(e);
            }

            let ma = crba(&adf, &mut da, &q).unwrap().clone();
            let mb = crba(&back, &mut db, &qb).unwrap().clone();
            let ta = rnea(&adf, &mut da, &q, &qd, &qdd).unwrap().clone();
            let tb = rnea(&back, &mut db, &qb, &qdb, &qddb).unwrap().clone();
            let ga = gravity(&adf, &mut da, &q).unwrap().clone();
            let gb = gravity(&back, &mut db, &qb).unwrap().clone();
            for i in 0..adf.nv {
                for j in 0..adf.nv {
                    worst[1] = worst[1].max(rel(mb[(perm[i], perm[j])], ma[(i, j)]));
                }
                worst[2] = worst[2].max(rel(tb[perm[i]], ta[i]));
                worst[3] = worst[3].max(rel(gb[perm[i]], ga[i]));
            }
        }
        println!(
            "{name}: max error FK {:.2e}, M {:.2e}, RNEA {:.2e}, g {:.2e}",
            worst[0], worst[1], worst[2], worst[3]
        );
        for (what, e) in ["FK", "M", "RNEA", "g"].iter().zip(worst) {
            assert!(
                e <= TOL,
                "{name}: {what} differs by {e:e} after the URDF round trip"
            );
        }
    }
}
