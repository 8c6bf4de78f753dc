//! The class-K1 constructors of every map family (Definition 1.2): `κ̇(0) = 1` to 1e-12, `check_k1`
//! passes, they agree with normalising by hand ([`Scaled`]), and exponents that cannot be
//! normalised are typed errors naming the field.

use proptest::prelude::*;
use ptc::mapping::{
    check_k1, Exponential, FractionalPolynomial, Logarithmic, Scaled, Tangent, TimeScale,
};
use ptc::Error;

/// `τ` log-uniform in `[1e-3, 1e3]` s.
fn tau_s() -> impl Strategy<Value = f64> {
    (-3.0f64..3.0).prop_map(|e| 10f64.powf(e))
}

fn check_unit_slope(k: &dyn TimeScale) -> Result<(), TestCaseError> {
    let e = k.eval(0.0);
    prop_assert_eq!(e.k, 0.0);
    prop_assert!(
        (e.kd - 1.0).abs() <= 1e-12,
        "κ̇(0) = {} (off by {:e})",
        e.kd,
        e.kd - 1.0
    );
    prop_assert!((k.kappa_dot(0.0) - 1.0).abs() <= 1e-12);
    prop_assert!(check_k1(k).is_ok(), "{:?}: {:?}", k, check_k1(k));
    Ok(())
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * a.abs().max(b.abs())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn fractional_k1_has_unit_slope(tau in tau_s(), c in 0.05f64..10.0, u in 0.0f64..0.999) {
        let k = FractionalPolynomial::k1(tau, 1.0, c).unwrap();
        prop_assert_eq!(k.terms(), &[(tau.powf(c), 1.0, c)][..]);
        check_unit_slope(&k)?;
        // the same function as normalising a = 1 by hand
        let s = Scaled::new(FractionalPolynomial::new(tau, &[(1.0, 1.0, c)]).unwrap()).unwrap();
        let (e, f) = (k.eval(u * tau), s.eval(u * tau));
        prop_assert!(close(e.k, f.k, 1e-12) && close(e.kd, f.kd, 1e-12) && close(e.kdd, f.kdd, 1e-12));
    }

    #[test]
    fn logarithmic_k1_has_unit_slope(tau in tau_s(), u in 0.0f64..0.999) {
        let k = Logarithmic::k1(tau).unwrap();
        prop_assert_eq!(k.gain(), tau);
        check_unit_slope(&k)?;
        let s = Scaled::new(Logarithmic::new(tau, &[1.0]).unwrap()).unwrap();
        let (e, f) = (k.eval(u * tau), s.eval(u * tau));
        prop_assert!(close(e.k, f.k, 1e-12) && close(e.kd, f.kd, 1e-12) && close(e.kdd, f.kdd, 1e-12));
        // μ(s) = τ(1 − e^{−s/τ})
        let x = u * 10.0 * tau;
        prop_assert!(close(k.mu(x), -tau * (-x / tau).exp_m1(), 1e-14));
    }

    #[test]
    fn tangent_k1_has_unit_slope(tau in tau_s(), u in 0.0f64..0.999) {
        let k = Tangent::k1(tau, 1.0).unwrap();
        check_unit_slope(&k)?;
        let s = Scaled::new(Tangent::new(tau, &[(1.0, 1.0)]).unwrap()).unwrap();
        let (e, f) = (k.eval(u * tau), s.eval(u * tau));
        prop_assert!(close(e.k, f.k, 1e-12) && close(e.kd, f.kd, 1e-12) && close(e.kdd, f.kdd, 1e-12));
    }

    #[test]
    fn exponential_k1_has_unit_slope(tau in tau_s(), r in 0.001f64..0.499) {
        // α = ‖X‖/τ must lie in (0, 0.5)
        let k = Exponential::k1(tau, r * tau).unwrap();
        check_unit_slope(&k)?;
    }
}

#[test]
fn fractional_k1_with_tau_20_is_the_paper_example() {
    assert_eq!(
        FractionalPolynomial::k1(20.0, 1.0, 1.0).unwrap(),
        FractionalPolynomial::paper_example()
    );
}

fn field_of(e: Error) -> (String, String) {
    match e {
        Error::InvalidParameter { field, allowed, .. } => (field, allowed),
        other => panic!("expected InvalidParameter, got {other:?}"),
    }
}

#[test]
fn exponents_that_cannot_be_normalised_are_errors() {
    for b in [0.5, 2.0, f64::NAN] {
        let (field, allowed) = field_of(FractionalPolynomial::k1(2.0, b, 1.0).unwrap_err());
        assert_eq!(field, "b");
        assert!(
            allowed.starts_with("1 for a class-K1 map of eq. 29"),
            "{allowed}"
        );
        let (field, allowed) = field_of(Tangent::k1(2.0, b).unwrap_err());
        assert_eq!(field, "b");
        assert!(
            allowed.starts_with("1 for a class-K1 map of eq. 30p"),
            "{allowed}"
        );
    }
    let (_, allowed) = field_of(FractionalPolynomial::k1(2.0, 2.0, 1.0).unwrap_err());
    assert!(allowed.contains("κ̇(0) = 0 for b > 1"), "{allowed}");
    let (_, allowed) = field_of(Tangent::k1(2.0, 0.5).unwrap_err());
    assert!(allowed.contains("κ̇(0) = ∞ for b < 1"), "{allowed}");
}

#[test]
fn bad_parameters_name_fields() {
    for tau in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert_eq!(
            field_of(FractionalPolynomial::k1(tau, 1.0, 1.0).unwrap_err()).0,
            "tau"
        );
        assert_eq!(field_of(Logarithmic::k1(tau).unwrap_err()).0, "tau");
        assert_eq!(field_of(Tangent::k1(tau, 1.0).unwrap_err()).0, "tau");
    }
    for c in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert_eq!(
            field_of(FractionalPolynomial::k1(2.0, 1.0, c).unwrap_err()).0,
            "c"
        );
    }
    // a = τ^c overflows
    let (field, allowed) = field_of(FractionalPolynomial::k1(1e3, 1.0, 200.0).unwrap_err());
    assert_eq!(field, "c");
    assert!(allowed.contains("τ^c"), "{allowed}");
}
