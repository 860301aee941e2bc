//! Identified parameters written into the robot's ADF file and read back by the model loader
//! (which follows AMBF's reading of `mass`, `inertia` and `inertial offset`, checked against
//! AMBF's own frame math elsewhere): every written link comes back with the inertia it was
//! given (mass, world COM and world inertia), products of inertia and a moved COM included,
//! and every body sits where it sat.
use ambf_algorithms::{
    forward_kinematics, inertia_from_parameters, inertia_parameters, Data, LINK_PARAMETERS,
};
use ambf_description::LoadOptions;
use ambf_identification::adf_with_parameters;
use ambf_model::Model;
use ambf_spatial::{Inertia, Vec3};

fn load(text: &str, dir: &std::path::Path) -> Model {
    let path = dir.join("written.yaml");
    std::fs::write(&path, text).unwrap();
    Model::from_adf(
        &path,
        &LoadOptions {
            gravity: Some(Vec3::new(0.0, 0.0, -9.81)),
            ..Default::default()
        },
    )
    .unwrap()
}

#[test]
fn written_parameters_load_back_as_given() {
    for name in ["kuka", "psm"] {
        let path = ambf_test_support::models::shipped_path(name);
        let nominal = ambf_test_support::models::shipped(name);
        // A "truth": masses ×1.1, COMs 5 mm off, inertias scaled (no products in the file's
        // inertial frames, which AMBF cannot hold).
        let mut theta = Vec::new();
        for (k, i) in nominal.inertias.iter().enumerate().skip(1) {
            let ic = i.inertia_at_com() * 1.2;
            let s = 0.005 * ((k % 3) as f64 - 1.0);
            let t = Inertia::from_com(i.mass * 1.1, i.com() + Vec3::new(s, -s, 0.5 * s), ic);
            theta.extend(inertia_parameters(&t));
        }
        let text = std::fs::read_to_string(&path).unwrap();
        let out = adf_with_parameters(&nominal, &theta, &text).unwrap();
        assert!(
            out.products_dropped.is_empty(),
            "{:?}",
            out.products_dropped
        );
        let (written, skipped): (String, Vec<String>) = (
            out.text.clone(),
            out.unchanged
                .iter()
                .map(|(l, why)| format!("'{l}': {why}"))
                .collect(),
        );
        // Products of inertia are reported, not written.
        let mut with_products = theta.clone();
        with_products[5] += 0.1 * with_products[4].abs().max(1e-4);
        let p = adf_with_parameters(&nominal, &with_products, &text).unwrap();
        assert!(
            p.products_dropped
                .iter()
                .any(|(l, _)| l == &nominal.link_names[1]),
            "{:?}",
            p.products_dropped
        );
        // The loader resolves meshes next to the file: write beside the shipped one.
        let dir = path
            .parent()
            .unwrap()
            .join(format!(".adf_output_test_{}_{name}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let meshes = dir.join("meshes");
        #[cfg(unix)]
        let _ = std::os::unix::fs::symlink(path.parent().unwrap().join("meshes"), &meshes);
        let back = load(&written, &dir);
        let _ = std::fs::remove_dir_all(&dir);
        // Compared where frames do not matter: each link's mass, world COM and world inertia
        // about the COM, and every body's world pose (what AMBF publishes), at a few q. (The
        // builder takes a link's frame from its COM frame, so the link frames themselves may
        // turn about the joint axis when the principal axes move.)
        let truth = {
            let mut t = nominal.clone();
            for link in 1..=t.nv {
                let p: [f64; LINK_PARAMETERS] = theta
                    [(link - 1) * LINK_PARAMETERS..link * LINK_PARAMETERS]
                    .try_into()
                    .unwrap();
                t.inertias[link] = inertia_from_parameters(&p);
            }
            t
        };
        let (mut dt, mut db) = (Data::new(&truth), Data::new(&back));
        let mut written_links = 0;
        for (trial, q) in [
            vec![0.0; nominal.nv],
            (0..nominal.nv)
                .map(|k| 0.1 * (k as f64 + 1.0) * (nominal.upper[k].min(1.0)))
                .collect::<Vec<_>>(),
        ]
        .iter()
        .enumerate()
        {
            forward_kinematics(&truth, &mut dt, q).unwrap();
            forward_kinematics(&back, &mut db, q).unwrap();
            for link in 1..=nominal.nv {
                let lname = &nominal.link_names[link];
                let was_skipped = skipped.iter().any(|s| s.contains(&format!("'{lname}'")));
                let expected = if was_skipped {
                    &nominal.inertias[link]
                } else {
                    &truth.inertias[link]
                };
                if trial == 0 && !was_skipped {
                    written_links += 1;
                }
                let (xt, xb) = (&dt.o_m_i[link], &db.o_m_i[link]);
                let (it, ib) = (expected, &back.inertias[link]);
                assert!(
                    (it.mass - ib.mass).abs() < 1e-12 * it.mass,
                    "{name} {lname} mass"
                );
                let (ct, cb) = (xt.act_point(&it.com()), xb.act_point(&ib.com()));
                assert!(
                    (ct - cb).norm() < 1e-9,
                    "{name} {lname}: COM {ct:?} vs {cb:?}"
                );
                let (wt, wb) = (
                    xt.rot * it.inertia_at_com() * xt.rot.transpose(),
                    xb.rot * ib.inertia_at_com() * xb.rot.transpose(),
                );
                assert!(
                    (wt - wb).norm() < 1e-9 * (1.0 + wt.norm()),
                    "{name} {lname}: inertia"
                );
            }
            for (bt, bb) in truth.bodies.iter().zip(&back.bodies) {
                let (pt, pb) = (
                    dt.o_m_i[bt.link] * bt.body_placement,
                    db.o_m_i[bb.link] * bb.body_placement,
                );
                assert!(
                    (pt.trans - pb.trans).norm() < 1e-9 && (pt.rot - pb.rot).norm() < 1e-9,
                    "{name} body {}",
                    bt.name
                );
            }
        }
        println!("{name}: {written_links} links written and read back; skipped: {skipped:?}");
        assert!(written_links >= 5, "{name}");
    }
}
