//! Prints the latency margin of a scenario's law at its initial state, and the closed-loop
//! matrix's size and entries' range (a diagnostic for the analysis of docs/latency.md):
//! `cargo run --example latency_probe -- SCENARIO [MAX_LATENCY]`.
use ambf_scenario::{build_controller, Scenario};
use std::path::Path;
fn main() {
    let path = std::env::args().nth(1).expect("a scenario file");
    let max: usize = std::env::args()
        .nth(2)
        .map_or(10, |a| a.parse().expect("a number of steps"));
    let s = Scenario::load(Path::new(&path)).expect("the scenario loads");
    let mut law = build_controller(&s).expect("the law builds");
    let lin = ambf_simulation::linearise(
        law.as_mut(),
        &s.model,
        s.sim,
        &s.disturbances,
        &s.q0,
        &s.qd0,
        0.0,
    )
    .expect("the loop linearises");
    for l in 0..=max.min(2) {
        let f = lin.closed_loop(l);
        let finite = f.iter().all(|x| x.is_finite());
        let big = f.iter().fold(0.0f64, |a, b| a.max(b.abs()));
        println!(
            "L = {l}: {}×{} matrix, finite {finite}, max |entry| {big:e}, ρ = {}",
            f.nrows(),
            f.ncols(),
            lin.spectral_radius(l)
        );
    }
    println!("{}", lin.margin(&s.model, Some(s.tool), max));
}
