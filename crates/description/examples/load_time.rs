//! Prints how long loading each shipped model takes (`cargo run --release --example load_time`).
use ambf_description::{load_adf, LoadOptions};
use std::path::PathBuf;
use std::time::Instant;

fn main() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../models");
    for f in [
        "blender-ecm.yaml",
        "blender-kuka-lbr-med.yaml",
        "blender-kuka.yaml",
        "blender-mtm.yaml",
        "blender-psm.yaml",
    ] {
        let p = dir.join(f);
        let n = 20;
        let t = Instant::now();
        for _ in 0..n {
            load_adf(&p, &LoadOptions::default()).expect("loads");
        }
        println!(
            "{f}: {:.2} ms per load",
            t.elapsed().as_secs_f64() * 1e3 / n as f64
        );
    }
}
