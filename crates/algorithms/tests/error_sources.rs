//! Error chains: a loop error caused by a refused input carries the dynamics error as its
//! `source()`, with the same message.
use ambf_algorithms::{solve_closure, Data, DynamicsError, LoopData, LoopError};
use ambf_test_support::models::shipped;
use std::error::Error;

#[test]
fn a_loop_error_from_a_dynamics_error_has_it_as_source() {
    let model = shipped("psm");
    let mut data = Data::new(&model);
    let mut ld = LoopData::new(&model);
    let mut q = vec![0.0; model.nq + 1];
    let e = solve_closure(&model, &mut data, &mut ld, &mut q, 1e-12, 10).unwrap_err();
    let expected = DynamicsError::Dimension {
        what: "q",
        expected: model.nq,
        got: model.nq + 1,
    };
    assert_eq!(e, LoopError::Dynamics(expected.clone()));
    let source = e.source().expect("LoopError::Dynamics has a source");
    assert_eq!(source.downcast_ref::<DynamicsError>(), Some(&expected));
    assert_eq!(e.to_string(), expected.to_string());
    assert!(expected.source().is_none());
}

#[test]
fn loop_errors_of_their_own_have_no_source() {
    let e = LoopError::NonFiniteStart { index: 2 };
    assert!(e.source().is_none());
    assert_eq!(
        e.to_string(),
        "the start configuration is not finite (coordinate 2); the loops cannot be closed from it"
    );
    let e = LoopError::NotClosed {
        iterations: 3,
        pivot_residual: 1.5e-3,
    };
    assert_eq!(
        e.to_string(),
        "the loops did not close: pivot residual 1.500e-3 m after 3 iterations (start too far from a closed configuration, or the loop cannot close)"
    );
}
