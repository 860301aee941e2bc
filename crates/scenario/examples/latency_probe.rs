use ambf_scenario::{run_scenario, RunOptions, Scenario};
use std::path::Path;
fn main() {
    let path = std::env::args().nth(1).unwrap();
    let l: usize = std::env::args().nth(2).unwrap().parse().unwrap();
    let s0 =
        Scenario::load_with(Path::new(&path), &[("latency_steps".into(), "0".into())]).unwrap();
    let r = run_scenario(s0.clone(), &RunOptions::default()).unwrap();
    let log = &r.log;
    let last = log.rows() - 1;
    let n = s0.model.nv;
    let q: Vec<f64> = (0..n).map(|k| log.get(last, log.cols.q(k))).collect();
    let qd: Vec<f64> = (0..n).map(|k| log.get(last, log.cols.qd(k))).collect();
    let t = log.get(last, 0);
    println!(
        "t={t} qd max {:e}",
        qd.iter().fold(0.0f64, |a, b| a.max(b.abs()))
    );
    let m0 = s0.latency_margin(l).unwrap();
    println!("initial: radii {:?}\n  {m0}", m0.spectral_radius);
    let m1 = s0.latency_margin_at(&q, &qd, t, l).unwrap();
    println!("final: radii {:?}\n  {m1}", m1.spectral_radius);
}
