//! Numerical check of class `K1` membership (Definition 1.2).

#[cfg(not(feature = "std"))]
#[allow(unused_imports)]
use crate::prelude::*;

use super::TimeScale;
use crate::error::{Error, Result};

/// Tolerance on `|κ̇(0) − 1|`.
const KD0_TOL: f64 = 1e-9;
/// Number of uniform grid intervals on `[0, τ)`.
const N_UNIFORM: usize = 2000;
/// Geometric refinement toward both ends: `t = τ 10^{−k}` and `t = τ(1 − 10^{−k})`,
/// `k = GEOM_FIRST..=GEOM_LAST` (beyond the uniform grid's first and last interior points).
const GEOM_FIRST: i32 = 4;
const GEOM_LAST: i32 = 15;

/// Verifies numerically that `k` is of class `K1(τ)` (Definition 1.2): `τ` finite `> 0`,
/// `κ(0) = 0` (within `1e-12`), `|κ̇(0) − 1| ≤ 1e-9`, and on a dense grid of `[0, τ)` (2001
/// uniform points plus `τ 10^{−k}` and `τ(1 − 10^{−k})`, `k = 4..=15`) `κ` finite and strictly
/// increasing, `κ̇ > 0` and `κ̈ ≥ 0` up to a round-off tolerance `1e-9 κ̇(t)/τ`.
///
/// Returns [`Error::NotClassK1`] naming the first failing condition and by how much, e.g.
/// `κ̇(0) = 0.05, must be 1 (off by -0.95)` or `κ̈(3.2) = -0.4 < 0`. Being a grid check, it cannot
/// prove membership; it catches the common failures (wrong scaling, concave pieces).
pub fn check_k1(k: &dyn TimeScale) -> Result<()> {
    let fail = |m: String| Err(Error::NotClassK1(m));
    let tau = k.tau();
    if !(tau.is_finite() && tau > 0.0) {
        return fail(format!("τ = {tau}, must be finite and > 0"));
    }
    let e0 = k.eval(0.0);
    // Negated comparisons on purpose: NaN must fail every condition.
    let k0_ok = e0.k.abs() <= 1e-12;
    if !k0_ok {
        return fail(format!("κ(0) = {}, must be 0", e0.k));
    }
    let kd0_ok = (e0.kd - 1.0).abs() <= KD0_TOL;
    if !kd0_ok {
        return fail(format!(
            "κ̇(0) = {}, must be 1 (off by {})",
            e0.kd,
            e0.kd - 1.0
        ));
    }
    // Sorted grid without allocation: geometric points near 0, uniform, geometric points near τ.
    let near0 = (GEOM_FIRST..=GEOM_LAST).rev().map(|j| tau * 10f64.powi(-j));
    let uniform = (0..N_UNIFORM).map(|i| tau * i as f64 / N_UNIFORM as f64);
    let near_tau = (GEOM_FIRST..=GEOM_LAST).map(|j| tau * (1.0 - 10f64.powi(-j)));
    let grid = core::iter::once(0.0)
        .chain(near0)
        .chain(uniform.skip(1))
        .chain(near_tau);
    let mut prev: Option<(f64, f64)> = None;
    for t in grid.filter(|&t| t < tau) {
        let e = k.eval(t);
        if !(e.k.is_finite() && e.k >= 0.0) {
            return fail(format!("κ({t}) = {}, must be finite and ≥ 0", e.k));
        }
        let kd_ok = e.kd > 0.0;
        if !kd_ok {
            return fail(format!("κ̇({t}) = {}, must be > 0", e.kd));
        }
        let kdd_ok = e.kdd >= -1e-9 * e.kd / tau;
        if !kdd_ok {
            return fail(format!("κ̈({t}) = {} < 0", e.kdd));
        }
        if let Some((tp, kp)) = prev {
            if t <= tp {
                continue;
            }
            let inc_ok = e.k > kp;
            if !inc_ok {
                return fail(format!(
                    "κ not increasing: κ({tp}) = {kp} ≥ κ({t}) = {}",
                    e.k
                ));
            }
        }
        prev = Some((t, e.k));
    }
    Ok(())
}
