//! Error chains: a plant error from the simulator carries the simulator's error as its
//! `source()`, and a loop closure that fails carries the loop error.
use ambf_algorithms::LoopError;
use ambf_simulation::{LoopMode, Plant, PlantError, SimError, SimOptions, Simulator};
use ambf_test_support::models::open_four_bar;
use std::error::Error;

#[test]
fn a_closure_that_fails_has_the_loop_error_as_source() {
    let model = open_four_bar();
    assert_eq!(model.loops.len(), 1);
    let opts = SimOptions {
        loops: LoopMode::Exact,
        ..SimOptions::default()
    };
    let mut sim = Simulator::new(model, opts);
    let e = sim.reset(&[0.0; 3], &[0.0; 3]).unwrap_err();
    let SimError::Closure(inner) = &e else {
        panic!("expected a closure error, got {e:?}");
    };
    assert!(matches!(inner, LoopError::NotClosed { .. }), "{inner:?}");
    let source = e.source().expect("SimError::Closure has a source");
    assert_eq!(source.downcast_ref::<LoopError>(), Some(inner));
    assert_eq!(e.to_string(), format!("loop closure: {inner}"));
}

#[test]
fn a_plant_error_from_the_simulator_has_it_as_source() {
    let model = ambf_test_support::models::shipped("kuka");
    let n = model.nv;
    let mut sim = Simulator::new(model, SimOptions::default());
    let e = Plant::step(&mut sim, &vec![0.0; n + 2]).unwrap_err();
    let PlantError::Simulation(inner) = &e else {
        panic!("expected a simulator error, got {e:?}");
    };
    assert!(
        matches!(inner, SimError::Dimension { got, .. } if *got == n + 2),
        "{inner:?}"
    );
    let source = e.source().expect("PlantError::Simulation has a source");
    assert_eq!(source.downcast_ref::<SimError>(), Some(inner));
    assert_eq!(e.to_string(), inner.to_string());
}
