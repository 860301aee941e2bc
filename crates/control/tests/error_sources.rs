//! Error chains: a closed-loop view that cannot be built carries the loop error as its
//! `source()`, with the message the caller always saw.
use ambf_algorithms::LoopError;
use ambf_control::{ClosedView, ControlError};
use ambf_test_support::models::{open_four_bar, shipped_arc};
use std::error::Error;
use std::sync::Arc;

#[test]
fn a_bad_actuated_set_has_the_loop_error_as_source() {
    let model = shipped_arc("psm");
    let Err(e) = ClosedView::with_actuated(Arc::clone(&model), &[0, 0]) else {
        panic!("a repeated actuated coordinate was accepted");
    };
    let ControlError::Actuation(inner) = &e else {
        panic!("expected an actuation error, got {e:?}");
    };
    assert_eq!(
        inner,
        &LoopError::BadActuation("actuated coordinate 0 is out of range or repeated".into())
    );
    let source = e.source().expect("ControlError::Actuation has a source");
    assert_eq!(source.downcast_ref::<LoopError>(), Some(inner));
    assert_eq!(
        e.to_string(),
        "actuated coordinate 0 is out of range or repeated"
    );
}

#[test]
fn loops_that_do_not_close_have_the_loop_error_as_source() {
    let Err(e) = ClosedView::new(Arc::new(open_four_bar())) else {
        panic!("an open four-bar closed");
    };
    let ControlError::NotClosed(inner) = &e else {
        panic!("expected a closure error, got {e:?}");
    };
    assert!(matches!(inner, LoopError::NotClosed { .. }), "{inner:?}");
    let source = e.source().expect("ControlError::NotClosed has a source");
    assert_eq!(source.downcast_ref::<LoopError>(), Some(inner));
    assert_eq!(
        e.to_string(),
        format!("the model's loops do not close at q = 0: {inner}")
    );
}

#[test]
fn configuration_errors_of_their_own_have_no_source() {
    assert!(ControlError::Config("bad gains".into()).source().is_none());
}
