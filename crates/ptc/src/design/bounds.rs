//! The PTC torque seen in ITC time and its bound (the Remark after Theorem 3).
//!
//! With `t = κ(s)`, `μ̇(t) = 1/κ̇(s)` and `μ̈(t)/μ̇³(t) = −κ̈(s)` (Lemma 1.1), so the Remark's
//! `l = f/μ̇² − (μ̈/μ̇³) M q̇ + (1 − 1/μ̇²) g` is `l = κ̇² f + κ̈ M q̇ + (1 − κ̇²) g`, evaluated on the
//! ITC solution at `t`; it is the PTC torque `h` at `s`. The functions here take `κ̇(s)`, `κ̈(s)`.

use crate::mapping::MuEval;

/// `l = f/μ̇² − (μ̈/μ̇³) M q̇ + (1 − 1/μ̇²) g` (Remark after Theorem 3) written with `κ̇ = 1/μ̇`,
/// `κ̈ = −μ̈/μ̇³`: `l = κ̇² f + κ̈ (M q̇) + (1 − κ̇²) g`, into `out`. All vectors are on the ITC
/// solution at `t = κ(s)` (`m_qd = M(q) q̇_ITC`).
pub fn ptc_torque_in_itc_time(
    f: &[f64],
    g: &[f64],
    m_qd: &[f64],
    kappa_dot: f64,
    kappa_ddot: f64,
    out: &mut [f64],
) {
    let kd2 = kappa_dot * kappa_dot;
    for i in 0..out.len() {
        out[i] = kd2 * f[i] + kappa_ddot * m_qd[i] + (1.0 - kd2) * g[i];
    }
}

/// The bound of the Remark after Theorem 3 on the normalised PTC `l̃ = l − g`:
/// `‖l̃‖ ≤ ‖f̃‖/μ̇² − (μ̈/μ̇³)‖M‖‖q̇‖ = κ̇² ‖f̃‖ + κ̈ ‖M‖ ‖q̇‖`, with `f̃ = f − g`.
pub fn normalized_torque_bound(
    f_tilde_norm: f64,
    m_norm: f64,
    qd_norm: f64,
    kappa_dot: f64,
    kappa_ddot: f64,
) -> f64 {
    kappa_dot * kappa_dot * f_tilde_norm + kappa_ddot * m_norm * qd_norm
}

/// `(κ̇(s), κ̈(s))` from `μ̇(t)`, `μ̈(t)` at `t = κ(s)` (Lemma 1.1): `κ̇ = 1/μ̇`, `κ̈ = −μ̈/μ̇³`.
pub fn kappa_derivatives_from_mu(mu: MuEval) -> (f64, f64) {
    let kd = 1.0 / mu.md;
    (kd, -mu.mdd * kd * kd * kd)
}

/// The largest torque of a sampled torque history.
#[derive(Debug, Clone, PartialEq)]
pub struct PeakTorque {
    /// `max_{k,i} |u_i(s_k)|` (N·m).
    pub value: f64,
    /// The joint (0-based) where it occurs.
    pub joint: usize,
    /// The PTC time `s` where it occurs (s).
    pub at: f64,
    /// The corresponding ITC time `t = κ(s − t0)` (s), if known.
    pub at_itc: Option<f64>,
    /// `max_k |u_i(s_k)|` per joint (N·m).
    pub per_joint: Vec<f64>,
    /// `max_k ‖u(s_k)‖₂` (N·m).
    pub norm: f64,
}

/// The peak of `u` (row-major, `n` per sample) over the samples at times `s` (and ITC times
/// `t_itc`, if given); `None` if there are no samples or `n = 0`.
pub fn peak_torque(s: &[f64], t_itc: Option<&[f64]>, u: &[f64], n: usize) -> Option<PeakTorque> {
    if n == 0 || s.is_empty() || u.len() < s.len() * n {
        return None;
    }
    let mut p = PeakTorque {
        value: -1.0,
        joint: 0,
        at: s[0],
        at_itc: t_itc.map(|t| t[0]),
        per_joint: vec![0.0; n],
        norm: 0.0,
    };
    for (k, &sk) in s.iter().enumerate() {
        let row = &u[k * n..(k + 1) * n];
        p.norm = p.norm.max(row.iter().map(|x| x * x).sum::<f64>().sqrt());
        for (i, x) in row.iter().enumerate() {
            let a = x.abs();
            p.per_joint[i] = p.per_joint[i].max(a);
            if a > p.value {
                p.value = a;
                p.joint = i;
                p.at = sk;
                p.at_itc = t_itc.map(|t| t[k]);
            }
        }
    }
    Some(p)
}
