//! Tests of the time-scale functions (Definition 1, Lemma 1, eqs. 29, 30, 30p, A-7).

use proptest::prelude::*;
use ptc::mapping::{
    check_k1, Exponential, FractionalPolynomial, KappaEval, Logarithmic, MeanOfM, Scaled, Sum,
    Tangent, TimeScale,
};
use ptc::Error;

const EPS: f64 = f64::EPSILON;

/// Distance to the next representable double above `t ≥ 0`.
fn ulp(t: f64) -> f64 {
    f64::from_bits(t.to_bits() + 1) - t
}

fn boxed<T: TimeScale + 'static>(k: T) -> Box<dyn TimeScale> {
    Box::new(k)
}

// ---------------------------------------------------------------------------------------------
// Random families
// ---------------------------------------------------------------------------------------------

fn tau_s() -> impl Strategy<Value = f64> {
    0.5f64..50.0
}
fn coef() -> impl Strategy<Value = f64> {
    0.05f64..50.0
}
fn expo() -> impl Strategy<Value = f64> {
    0.3f64..3.0
}

fn frac_s() -> impl Strategy<Value = Box<dyn TimeScale>> {
    (
        tau_s(),
        prop::collection::vec((coef(), expo(), expo()), 1..4),
    )
        .prop_map(|(tau, terms)| boxed(FractionalPolynomial::new(tau, &terms).unwrap()))
}
fn frac_closed_s() -> impl Strategy<Value = Box<dyn TimeScale>> {
    (tau_s(), coef(), expo())
        .prop_map(|(tau, a, b)| boxed(FractionalPolynomial::new(tau, &[(a, b, b)]).unwrap()))
}
fn log_s() -> impl Strategy<Value = Box<dyn TimeScale>> {
    (tau_s(), prop::collection::vec(coef(), 1..4))
        .prop_map(|(tau, a)| boxed(Logarithmic::new(tau, &a).unwrap()))
}
fn tan_s() -> impl Strategy<Value = Box<dyn TimeScale>> {
    (tau_s(), prop::collection::vec((coef(), expo()), 1..4))
        .prop_map(|(tau, terms)| boxed(Tangent::new(tau, &terms).unwrap()))
}
fn exp_s() -> impl Strategy<Value = Box<dyn TimeScale>> {
    (tau_s(), 0.01f64..0.49, 0.01f64..20.0)
        .prop_map(|(tau, al, x)| boxed(Exponential::new(tau, al, x).unwrap()))
}
fn sum_s() -> impl Strategy<Value = Box<dyn TimeScale>> {
    (tau_s(), coef(), expo(), expo(), coef(), coef(), expo()).prop_map(
        |(tau, a, b, c, a2, a3, b3)| {
            boxed(
                Sum::new(vec![
                    boxed(FractionalPolynomial::new(tau, &[(a, b, c)]).unwrap()),
                    boxed(Logarithmic::new(tau, &[a2]).unwrap()),
                    boxed(Tangent::new(tau, &[(a3, b3)]).unwrap()),
                ])
                .unwrap(),
            )
        },
    )
}
fn mean_s() -> impl Strategy<Value = Box<dyn TimeScale>> {
    (tau_s(), coef(), expo(), expo(), coef(), coef()).prop_map(|(tau, a, b, c, a2, a3)| {
        boxed(
            MeanOfM::new(vec![
                boxed(FractionalPolynomial::new(tau, &[(a, b, c)]).unwrap()),
                boxed(Logarithmic::new(tau, &[a2]).unwrap()),
                boxed(Tangent::new(tau, &[(a3, 1.0), (1.0, 2.0)]).unwrap()),
            ])
            .unwrap(),
        )
    })
}
fn scaled_s() -> impl Strategy<Value = Box<dyn TimeScale>> {
    (tau_s(), coef(), expo(), coef()).prop_map(|(tau, a, c, a2)| {
        boxed(
            Scaled::new(
                Sum::new(vec![
                    boxed(FractionalPolynomial::new(tau, &[(a, 1.0, c)]).unwrap()),
                    boxed(Tangent::new(tau, &[(a2, 2.0)]).unwrap()),
                ])
                .unwrap(),
            )
            .unwrap(),
        )
    })
}

fn any_family() -> impl Strategy<Value = Box<dyn TimeScale>> {
    prop_oneof![
        frac_s(),
        frac_closed_s(),
        log_s(),
        tan_s(),
        exp_s(),
        sum_s(),
        mean_s(),
        scaled_s()
    ]
}

// ---------------------------------------------------------------------------------------------
// Checks
// ---------------------------------------------------------------------------------------------

/// `t = μ(s)` is within 64 ulps of the true root of `κ(t) = s`, and where `μ(s)` is not within
/// 1e4 ulps of `τ`, `κ(μ(s)) = s` to 1e-12 relative plus the unavoidable `κ̇ · ulp` term.
fn check_kappa_of_mu(k: &dyn TimeScale, s: f64) -> Result<(), TestCaseError> {
    let tau = k.tau();
    let t = k.mu(s);
    prop_assert!(
        (0.0..=tau).contains(&t),
        "μ({s}) = {t} outside [0, τ={tau}]"
    );
    let d = 64.0 * ulp(t);
    let lo = (t - d).max(0.0);
    let hi = t + d;
    let slack = 1e-12 * s;
    prop_assert!(
        k.kappa(lo) <= s + slack,
        "κ({lo}) = {} > s = {s}",
        k.kappa(lo)
    );
    if hi < tau {
        prop_assert!(
            k.kappa(hi) >= s - slack,
            "κ({hi}) = {} < s = {s}",
            k.kappa(hi)
        );
    }
    if tau - t > 1e4 * EPS * tau {
        let e = k.eval(t);
        let tol = 1e-12 * s + 8.0 * EPS * tau * e.kd;
        prop_assert!(
            (e.k - s).abs() <= tol,
            "κ(μ({s})) = {} (t = {t}), off by {:e} > {tol:e}",
            e.k,
            e.k - s
        );
    }
    Ok(())
}

fn check_mu_of_kappa(k: &dyn TimeScale, t: f64) -> Result<(), TestCaseError> {
    let tau = k.tau();
    let s = k.kappa(t);
    let back = k.mu(s);
    prop_assert!(
        (back - t).abs() <= 1e-13 * tau,
        "μ(κ({t})) = {back}, off by {:e} (τ = {tau}, κ = {s})",
        back - t
    );
    Ok(())
}

/// Lemma 1.1 and finite differences of μ at `s = κ(t)`.
fn check_lemma_1_1(k: &dyn TimeScale, t: f64) -> Result<(), TestCaseError> {
    let tau = k.tau();
    let s = k.kappa(t);
    let me = k.mu_eval(s);
    let ke = k.eval(me.m);
    prop_assert!(
        (me.md - 1.0 / ke.kd).abs() <= 1e-10 * me.md.abs(),
        "μ̇ = {} vs 1/κ'(μ) = {}",
        me.md,
        1.0 / ke.kd
    );
    let a = ke.kdd * me.md * me.md;
    let b = ke.kd * me.mdd;
    prop_assert!(
        (a + b).abs() <= 1e-9 * (a.abs() + b.abs()) + 1e-300,
        "κ''μ̇² + κ'μ̈ = {:e} ({a:e} + {b:e})",
        a + b
    );
    // Finite differences of μ.
    let h1 = 1e-4 * s;
    let fd1 = (k.mu(s + h1) - k.mu(s - h1)) / (2.0 * h1);
    let tol1 = 1e-5 * me.md.abs() + 100.0 * EPS * tau / h1;
    prop_assert!((fd1 - me.md).abs() <= tol1, "μ̇ = {} vs FD {fd1}", me.md);
    let h2 = 1e-3 * s;
    let fd2 = (k.mu(s + h2) - 2.0 * k.mu(s) + k.mu(s - h2)) / (h2 * h2);
    let tol2 = 1e-4 * me.mdd.abs() + 1e-5 * me.md.abs() / s + 100.0 * EPS * tau / (h2 * h2);
    prop_assert!((fd2 - me.mdd).abs() <= tol2, "μ̈ = {} vs FD {fd2}", me.mdd);
    Ok(())
}

/// Analytic κ̇, κ̈ against central differences of κ and κ̇.
fn check_kappa_fd(k: &dyn TimeScale, t: f64) -> Result<(), TestCaseError> {
    let tau = k.tau();
    let l = t.min(tau - t);
    let h = 1e-5 * l;
    let e = k.eval(t);
    let fd1 = (k.kappa(t + h) - k.kappa(t - h)) / (2.0 * h);
    prop_assert!(
        (fd1 - e.kd).abs() <= 1e-6 * (e.kd.abs() + e.k.abs() / l),
        "κ̇({t}) = {} vs FD {fd1}",
        e.kd
    );
    let fd2 = (k.kappa_dot(t + h) - k.kappa_dot(t - h)) / (2.0 * h);
    prop_assert!(
        (fd2 - e.kdd).abs() <= 1e-6 * (e.kdd.abs() + e.kd.abs() / l),
        "κ̈({t}) = {} vs FD {fd2}",
        e.kdd
    );
    Ok(())
}

proptest! {
    // 400 cases by default; `PROPTEST_CASES` overrides.
    #![proptest_config(ProptestConfig::with_cases(
        std::env::var("PROPTEST_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(400)
    ))]

    #[test]
    fn kappa_of_mu_is_identity(k in any_family(), u in -8.0f64..12.0) {
        check_kappa_of_mu(&*k, 10f64.powf(u))?;
    }

    #[test]
    fn mu_of_kappa_is_identity(k in any_family(), u in 0.0f64..1.0, j in 1i32..13) {
        let tau = k.tau();
        check_mu_of_kappa(&*k, tau * u)?;
        check_mu_of_kappa(&*k, tau * (1.0 - 10f64.powi(-j)))?;
        check_mu_of_kappa(&*k, tau * 10f64.powi(-j))?;
    }

    #[test]
    fn lemma_1_1_and_mu_finite_differences(k in any_family(), u in 0.05f64..0.9) {
        check_lemma_1_1(&*k, k.tau() * u)?;
    }

    #[test]
    fn kappa_derivatives_match_finite_differences(k in any_family(), u in 0.05f64..0.95) {
        check_kappa_fd(&*k, k.tau() * u)?;
    }

    #[test]
    fn scaled_families_have_unit_slope(
        tau in tau_s(), a in coef(), a2 in coef(), al in 0.01f64..0.49, x in 0.01f64..20.0,
    ) {
        let fams: Vec<Box<dyn TimeScale>> = vec![
            boxed(Scaled::new(Logarithmic::new(tau, &[a, a2]).unwrap()).unwrap()),
            boxed(Scaled::new(Tangent::new(tau, &[(a, 1.0)]).unwrap()).unwrap()),
            boxed(Scaled::new(Tangent::new(tau, &[(a, 1.0), (a2, 2.5)]).unwrap()).unwrap()),
            boxed(Scaled::new(Exponential::new(tau, al, x).unwrap()).unwrap()),
            boxed(Scaled::new(FractionalPolynomial::new(tau, &[(a, 1.0, 2.0)]).unwrap()).unwrap()),
        ];
        for k in &fams {
            prop_assert!((k.kappa_dot(0.0) - 1.0).abs() <= 1e-12, "{k:?}");
            prop_assert!(check_k1(&**k).is_ok(), "{k:?}: {:?}", check_k1(&**k));
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Deterministic tests
// ---------------------------------------------------------------------------------------------

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * b.abs().max(f64::MIN_POSITIVE)
}

#[test]
fn paper_example_values() {
    let k = FractionalPolynomial::paper_example();
    assert_eq!(k.tau(), 20.0);
    assert_eq!(k.terms(), &[(20.0, 1.0, 1.0)]);
    check_k1(&k).unwrap();
    let e = k.eval(19.0);
    assert!(close(e.k, 380.0, 1e-14));
    assert!(close(e.kd, 400.0, 1e-12), "{}", e.kd);
    assert!(close(e.kdd / e.kd, 2.0, 1e-12), "{}", e.kdd / e.kd);
    assert!(close(e.kdd, 800.0, 1e-12));
    let e0 = k.eval(0.0);
    assert_eq!(
        e0,
        KappaEval {
            k: 0.0,
            kd: 1.0,
            kdd: 0.1
        }
    );
    // Closed-form inverse μ(s) = τ s/(a + s).
    for s in [0.0, 1e-9, 0.5, 20.0, 1e3, 1e12] {
        assert!(close(k.mu(s), 20.0 * s / (20.0 + s), 1e-15));
    }
}

#[test]
fn domain_conventions() {
    let fams: Vec<Box<dyn TimeScale>> = vec![
        boxed(FractionalPolynomial::paper_example()),
        boxed(FractionalPolynomial::new(3.0, &[(1.0, 0.5, 2.0), (2.0, 1.5, 0.7)]).unwrap()),
        boxed(Logarithmic::new(3.0, &[1.0]).unwrap()),
        boxed(Tangent::new(3.0, &[(1.0, 1.0), (0.5, 3.0)]).unwrap()),
        boxed(Exponential::new(3.0, 0.2, 1.0).unwrap()),
        boxed(
            Sum::new(vec![
                boxed(Logarithmic::new(3.0, &[1.0]).unwrap()),
                boxed(Tangent::new(3.0, &[(1.0, 1.0)]).unwrap()),
            ])
            .unwrap(),
        ),
        boxed(
            MeanOfM::new(vec![
                boxed(Logarithmic::new(3.0, &[1.0]).unwrap()),
                boxed(FractionalPolynomial::new(3.0, &[(2.0, 1.0, 1.0)]).unwrap()),
            ])
            .unwrap(),
        ),
    ];
    for k in &fams {
        let tau = k.tau();
        for t in [tau, tau + 1.0, f64::INFINITY] {
            let e = k.eval(t);
            assert!(
                e.k == f64::INFINITY && e.kd == f64::INFINITY,
                "{k:?} at {t}: {e:?}"
            );
        }
        for t in [-1e-12, -1.0, f64::NAN] {
            let e = k.eval(t);
            assert!(
                e.k.is_nan() && e.kd.is_nan() && e.kdd.is_nan(),
                "{k:?} at {t}: {e:?}"
            );
        }
        assert_eq!(k.mu(f64::INFINITY), tau);
        assert_eq!(k.mu(0.0), 0.0);
        assert!(k.mu(-1.0).is_nan() && k.mu(f64::NAN).is_nan());
        assert_eq!(k.kappa(0.0), 0.0);
        let e0 = k.eval(0.0);
        assert!(!e0.kd.is_nan() && !e0.kdd.is_nan(), "{k:?}: {e0:?}");
    }
}

#[test]
fn exact_values_at_zero() {
    // b = 1: κ̇(0) = a/τ^c, κ̈(0) = 2ac/τ^{c+1}.
    let k = FractionalPolynomial::new(2.0, &[(3.0, 1.0, 2.0)]).unwrap();
    let e = k.eval(0.0);
    assert_eq!((e.k, e.kd, e.kdd), (0.0, 0.75, 1.5));
    // b = 2: κ̇(0) = 0, κ̈(0) = 2a/τ^c.
    let e = FractionalPolynomial::new(2.0, &[(3.0, 2.0, 1.0)])
        .unwrap()
        .eval(0.0);
    assert_eq!((e.kd, e.kdd), (0.0, 3.0));
    // b < 1: κ̇(0) = +∞, κ̈(0) = −∞ (dominates a b ∈ (1, 2) term's +∞).
    let e = FractionalPolynomial::new(2.0, &[(1.0, 0.5, 1.0), (1.0, 1.5, 1.0)])
        .unwrap()
        .eval(0.0);
    assert_eq!((e.kd, e.kdd), (f64::INFINITY, f64::NEG_INFINITY));
    // b ∈ (1, 2): κ̈(0) = +∞.
    let e = FractionalPolynomial::new(2.0, &[(1.0, 1.5, 1.0)])
        .unwrap()
        .eval(0.0);
    assert_eq!((e.kd, e.kdd), (0.0, f64::INFINITY));
    // Tangent b = 1: κ̇(0) = aπ/(2τ), κ̈(0) = 0.
    let e = Tangent::new(2.0, &[(3.0, 1.0)]).unwrap().eval(0.0);
    assert!(close(e.kd, 3.0 * std::f64::consts::PI / 4.0, 1e-15) && e.kdd == 0.0);
    // Logarithmic: κ̇(0) = A/τ, Exponential: κ̇(0) = ‖X‖/(ατ).
    assert!(close(
        Logarithmic::new(4.0, &[1.0, 2.0]).unwrap().kappa_dot(0.0),
        0.75,
        1e-15
    ));
    let ex = Exponential::new(20.0, 0.25, 2.0).unwrap();
    assert!(close(ex.kappa_dot(0.0), 0.4, 1e-15));
    assert_eq!((ex.alpha(), ex.x_norm()), (0.25, 2.0));
}

#[test]
fn exponential_closed_forms() {
    let (tau, al, x) = (10.0, 0.3, 2.0);
    let ex = Exponential::new(tau, al, x).unwrap();
    for s in [0.0, 1e-10, 0.3, 5.0, 100.0, 1e4] {
        let m = ex.mu_eval(s);
        let e = (-al * s / x).exp();
        assert!(close(m.m, -tau * (-al * s / x).exp_m1(), 1e-14) || s == 0.0);
        assert!(close(m.md, tau * al / x * e, 1e-14));
        assert!(close(m.mdd, -tau * (al / x).powi(2) * e, 1e-14));
    }
    assert!(close(ex.mu(1e-12), tau * al / x * 1e-12, 1e-12)); // exp_m1 accuracy
                                                               // Not K1 in general; K1 after scaling, and for α = ‖X‖/τ.
    let err = check_k1(&ex).unwrap_err().to_string();
    assert!(err.contains("κ̇(0)"), "{err}");
    let sc = Scaled::new(ex).unwrap();
    check_k1(&sc).unwrap();
    assert!(close(
        sc.mu(3.0),
        tau * (1.0 - (-3.0f64 / tau).exp()),
        1e-14
    ));
    let k1 = Exponential::k1(tau, x).unwrap();
    assert!(close(k1.alpha(), 0.2, 1e-15));
    check_k1(&k1).unwrap();
    let err = Exponential::k1(3.0, 2.0).unwrap_err();
    assert!(
        matches!(&err, Error::InvalidParameter { field, .. } if field == "alpha"),
        "{err}"
    );
}

#[test]
fn closed_form_inverses_match_root_finder() {
    // Single-term closed forms vs. the same function as a one-member Sum (root finder).
    let cases: Vec<Box<dyn TimeScale>> = vec![
        boxed(FractionalPolynomial::new(7.0, &[(3.0, 1.7, 1.7)]).unwrap()),
        boxed(Tangent::new(7.0, &[(3.0, 0.6)]).unwrap()),
        boxed(Logarithmic::new(7.0, &[3.0]).unwrap()),
    ];
    for k in cases {
        let tau = k.tau();
        let closed: Vec<f64> = [1e-6, 0.1, 1.0, 10.0, 1e3, 1e6]
            .iter()
            .map(|&s| k.mu(s))
            .collect();
        let sum = Sum::new(vec![k]).unwrap();
        for (i, &s) in [1e-6, 0.1, 1.0, 10.0, 1e3, 1e6].iter().enumerate() {
            let r = sum.mu(s);
            assert!(
                (r - closed[i]).abs() <= 1e-13 * tau + 8.0 * ulp(r),
                "{s}: {r} vs {}",
                closed[i]
            );
        }
    }
}

#[test]
fn check_k1_rejections() {
    let err = check_k1(&FractionalPolynomial::new(20.0, &[(1.0, 1.0, 1.0)]).unwrap())
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("κ̇(0) = 0.05, must be 1 (off by -0.95"),
        "{err}"
    );
    let err = check_k1(&FractionalPolynomial::new(20.0, &[(1.0, 2.0, 1.0)]).unwrap())
        .unwrap_err()
        .to_string();
    assert!(err.contains("κ̇(0) = 0,"), "{err}");
    let err = check_k1(&Tangent::new(20.0, &[(1.0, 0.5)]).unwrap())
        .unwrap_err()
        .to_string();
    assert!(err.contains("κ̇(0) = inf"), "{err}");
    let err = check_k1(&Concave { tau: 1.0 }).unwrap_err();
    assert!(matches!(err, Error::NotClassK1(_)));
    let err = err.to_string();
    assert!(err.contains("κ̈(0) = -0.2 < 0"), "{err}");
    // A concave piece away from 0: scaled tangent with b = 0.5 plus... a local function.
    let err = check_k1(&Concave { tau: 10.0 }).unwrap_err().to_string();
    assert!(err.contains("κ̈(") && err.contains("< 0"), "{err}");
    // Sums of K1 functions are not K1 (κ̇(0) = 2).
    let p = || boxed(FractionalPolynomial::paper_example());
    let err = check_k1(&Sum::new(vec![p(), p()]).unwrap())
        .unwrap_err()
        .to_string();
    assert!(err.contains("κ̇(0) = 2"), "{err}");
    // ... but their M-mean is (harmonic mean of κ̇_i(0) = 1).
    check_k1(&MeanOfM::new(vec![p(), boxed(Exponential::k1(20.0, 2.0).unwrap())]).unwrap())
        .unwrap();
}

/// `κ(t) = t − 0.1 t² + t³/(τ − t)`: `κ̇(0) = 1`, `κ̈(0) = −0.2` (not `K1`).
#[derive(Debug)]
struct Concave {
    tau: f64,
}
impl TimeScale for Concave {
    fn tau(&self) -> f64 {
        self.tau
    }
    fn eval(&self, t: f64) -> KappaEval {
        let h = self.tau - t;
        KappaEval {
            k: t - 0.1 * t * t + t.powi(3) / h,
            kd: 1.0 - 0.2 * t + 3.0 * t * t / h + t.powi(3) / (h * h),
            kdd: -0.2 + 6.0 * t / h + 6.0 * t * t / (h * h) + 2.0 * t.powi(3) / h.powi(3),
        }
    }
    fn mu(&self, _s: f64) -> f64 {
        f64::NAN
    }
}

#[test]
fn scaled_rejects_degenerate_slope() {
    for k in [
        Tangent::new(1.0, &[(1.0, 2.0)]).unwrap(),
        Tangent::new(1.0, &[(1.0, 0.5)]).unwrap(),
    ] {
        let err = Scaled::new(k).unwrap_err();
        assert!(
            matches!(&err, Error::InvalidParameter { field, .. } if field == "kappa_dot(0)"),
            "{err}"
        );
    }
    let s = Scaled::new(Logarithmic::new(2.0, &[3.0]).unwrap()).unwrap();
    assert_eq!(s.scale(), 1.5);
    assert_eq!(s.inner().gain(), 3.0);
    let b: Box<dyn TimeScale> = Box::new(Tangent::new(2.0, &[(3.0, 1.0)]).unwrap());
    check_k1(&Scaled::new(b).unwrap()).unwrap();
}

fn field_of(e: Error) -> String {
    match e {
        Error::InvalidParameter { field, .. } => field,
        other => panic!("expected InvalidParameter, got {other}"),
    }
}

#[test]
fn bad_parameters_name_fields() {
    let fp = |tau, terms: &[(f64, f64, f64)]| {
        field_of(FractionalPolynomial::new(tau, terms).unwrap_err())
    };
    assert_eq!(fp(0.0, &[(1.0, 1.0, 1.0)]), "tau");
    assert_eq!(fp(-1.0, &[(1.0, 1.0, 1.0)]), "tau");
    assert_eq!(fp(f64::NAN, &[(1.0, 1.0, 1.0)]), "tau");
    assert_eq!(fp(f64::INFINITY, &[(1.0, 1.0, 1.0)]), "tau");
    assert_eq!(fp(1.0, &[]), "terms");
    assert_eq!(fp(1.0, &[(0.0, 1.0, 1.0)]), "terms[0].a");
    assert_eq!(fp(1.0, &[(1.0, 1.0, 1.0), (1.0, -1.0, 1.0)]), "terms[1].b");
    assert_eq!(fp(1.0, &[(1.0, 1.0, f64::NAN)]), "terms[0].c");
    let msg = FractionalPolynomial::new(1.0, &[(-2.0, 1.0, 1.0)])
        .unwrap_err()
        .to_string();
    assert!(msg.contains("terms[0].a") && msg.contains("> 0"), "{msg}");

    assert_eq!(field_of(Logarithmic::new(0.0, &[1.0]).unwrap_err()), "tau");
    assert_eq!(
        field_of(Logarithmic::new(1.0, &[1.0, f64::NAN]).unwrap_err()),
        "a[1]"
    );
    assert_eq!(field_of(Logarithmic::new(1.0, &[]).unwrap_err()), "a");
    assert_eq!(
        field_of(Tangent::new(1.0, &[(1.0, 0.0)]).unwrap_err()),
        "terms[0].b"
    );
    assert_eq!(
        field_of(Tangent::new(-3.0, &[(1.0, 1.0)]).unwrap_err()),
        "tau"
    );

    for al in [0.0, 0.5, -0.1, 0.7, f64::NAN] {
        let e = Exponential::new(1.0, al, 1.0).unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains("(0, 0.5)"), "{msg}");
        assert_eq!(field_of(e), "alpha");
    }
    assert_eq!(
        field_of(Exponential::new(1.0, 0.2, 0.0).unwrap_err()),
        "x_norm"
    );
    assert_eq!(
        field_of(Exponential::new(0.0, 0.2, 1.0).unwrap_err()),
        "tau"
    );

    let mismatched = || {
        vec![
            boxed(Logarithmic::new(1.0, &[1.0]).unwrap()),
            boxed(Logarithmic::new(1.0, &[1.0]).unwrap()),
            boxed(Logarithmic::new(2.0, &[1.0]).unwrap()),
        ]
    };
    let e = Sum::new(mismatched()).unwrap_err();
    assert!(e.to_string().contains("members[0].tau = 1"), "{e}");
    assert_eq!(field_of(e), "members[2].tau");
    assert_eq!(
        field_of(MeanOfM::new(mismatched()).unwrap_err()),
        "members[2].tau"
    );
    assert_eq!(field_of(Sum::new(vec![]).unwrap_err()), "members");
}

#[test]
fn extreme_inverses() {
    // s from 1e-300 to 1e300 (where representable), for root-found inverses.
    let k = Sum::new(vec![
        boxed(FractionalPolynomial::new(5.0, &[(2.0, 1.3, 0.8), (0.1, 2.0, 3.0)]).unwrap()),
        boxed(Tangent::new(5.0, &[(1.0, 1.0), (1.0, 2.0)]).unwrap()),
    ])
    .unwrap();
    let mut prev = 0.0;
    for j in -300..=300 {
        let s = 10f64.powi(j);
        let t = k.mu(s);
        assert!(t >= prev && t < 5.0, "μ({s}) = {t}, μ(s/10) = {prev}");
        prev = t;
        if t > 0.0 && 5.0 - t > 1e4 * EPS * 5.0 {
            let e = k.eval(t);
            assert!(
                (e.k - s).abs() <= 1e-12 * s + 8.0 * EPS * 5.0 * e.kd,
                "κ(μ({s})) = {}",
                e.k
            );
        }
    }
    let m = MeanOfM::new(vec![
        boxed(FractionalPolynomial::paper_example()),
        boxed(Logarithmic::new(20.0, &[20.0]).unwrap()),
    ])
    .unwrap();
    for j in 1..=14 {
        let t = 20.0 * (1.0 - 10f64.powi(-j));
        let s = m.kappa(t);
        assert!(
            s.is_finite() && (m.mu(s) - t).abs() <= 1e-13 * 20.0,
            "{t}: {s}"
        );
    }
}

/// Regression: a saturated member (μ_i rounded to the largest double below τ) gives a far too
/// large μ̇ and used to stop the Newton iteration of [`MeanOfM`]'s κ early.
#[test]
fn mean_of_m_with_saturated_member() {
    let tau = 1.0808954574758924;
    let m = MeanOfM::new(vec![
        boxed(
            FractionalPolynomial::new(tau, &[(8.83370435285207, 0.3, 0.8542298852757998)]).unwrap(),
        ),
        boxed(Logarithmic::new(tau, &[16.983813944316477]).unwrap()),
        boxed(Tangent::new(tau, &[(32.596378208436505, 1.0), (1.0, 2.0)]).unwrap()),
    ])
    .unwrap();
    for j in 1..=13 {
        let t = tau * (1.0 - 10f64.powi(-j));
        let back = m.mu(m.kappa(t));
        assert!((back - t).abs() <= 1e-13 * tau, "t = {t}: μ(κ(t)) = {back}");
    }
}
