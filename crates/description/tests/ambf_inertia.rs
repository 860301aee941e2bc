//! The loader's masses and inertias against the ones AMBF 2.0 itself reports (tests/data/
//! ambf_pinertia.txt: `RigidBodyState.mass` and `pInertia` of every body AMBF publishes, for
//! the shipped files): AMBF's AABB-box estimate, including the GImpact BVH's 16-bit
//! quantisation of the mesh bound, and the given inertias.
use ambf_description::{load_adf, LoadOptions};
use std::path::PathBuf;

/// Measured: all 72 principal moments of the 24 bodies equal AMBF's bit for bit (float64 on
/// the wire), every mass within float32 round-off. (Without the BVH's quantisation the
/// estimate was up to 0.47 % off, on the PSM's tool gripper.) Asserted: 1e-9 and 1e-7.
#[test]
fn the_inertias_are_the_ones_ambf_reports() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let data = std::fs::read_to_string(root.join("tests/data/ambf_pinertia.txt")).unwrap();
    let mut worst = (0.0f64, String::new());
    let mut count = 0;
    for line in data.lines().filter(|l| !l.starts_with('#')) {
        let f: Vec<&str> = line.split_whitespace().collect();
        let (robot, body) = (f[0], f[1]);
        let v: Vec<f64> = f[2..6].iter().map(|x| x.parse().unwrap()).collect();
        let path = root.join(format!("../../models/blender-{robot}.yaml"));
        let adf = load_adf(&path, &LoadOptions::default()).unwrap();
        let b = adf
            .bodies
            .iter()
            .find(|b| b.name == body)
            .unwrap_or_else(|| panic!("{robot}: no body {body}"));
        assert!(
            ((b.mass - v[0]) / v[0]).abs() < 1e-7,
            "{robot} {body}: mass {} vs {}",
            b.mass,
            v[0]
        );
        for k in 0..3 {
            let rel = ((b.inertia[(k, k)] - v[1 + k]) / v[1 + k]).abs();
            if rel > worst.0 {
                worst = (
                    rel,
                    format!(
                        "{robot} {body} axis {k}: {} vs {}",
                        b.inertia[(k, k)],
                        v[1 + k]
                    ),
                );
            }
        }
        count += 1;
    }
    assert_eq!(count, 24);
    assert!(worst.0 < 1e-9, "{:.2e}: {}", worst.0, worst.1);
}
