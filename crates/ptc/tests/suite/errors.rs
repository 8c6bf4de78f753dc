//! Error types: every one implements `std::error::Error`, and degenerate inputs to the builders
//! are typed errors naming the field rather than panics.

use nalgebra::DMatrix;
use ptc::control::{check_negative_definite, ComputedTorque, PdGravity};
use ptc::sim::integrate::StepError;
use ptc::Error;

fn is_error<E: std::error::Error + Send + Sync + 'static>(e: E) -> Box<dyn std::error::Error> {
    Box::new(e)
}

#[test]
fn every_error_type_is_a_std_error() {
    let e = is_error(Error::param("tau", -1.0, "a finite number > 0"));
    assert_eq!(
        e.to_string(),
        "invalid parameter `tau` = -1: must be a finite number > 0"
    );
    let e = is_error(StepError::NonFinite { t: 0.5 });
    assert_eq!(e.to_string(), "non-finite state derivative at t = 0.5 s");
}

fn field_of(e: Error) -> String {
    match e {
        Error::InvalidParameter { field, .. } => field,
        other => panic!("expected InvalidParameter, got {other:?}"),
    }
}

#[test]
fn gains_without_degrees_of_freedom_are_errors() {
    assert_eq!(
        field_of(PdGravity::diagonal(&[], &[], &[], true).unwrap_err()),
        "P"
    );
    assert_eq!(
        field_of(ComputedTorque::diagonal(&[], &[], &[]).unwrap_err()),
        "P"
    );
    assert_eq!(
        field_of(check_negative_definite("D", &DMatrix::zeros(0, 0), 0).unwrap_err()),
        "D"
    );
}
