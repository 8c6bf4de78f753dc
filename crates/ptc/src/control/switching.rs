//! The switching rule of eqs. 26p–26pp: freeze the gains when the state leaves `S(ε, σ)`.

#[cfg(not(feature = "std"))]
#[allow(unused_imports)]
use crate::prelude::*;

use crate::error::{check_finite, check_positive, Error, Result};

/// Which switching rule the PTC uses (eq. 26pp):
/// `S(ε, σ) = {(q, q̇, t) : t ≤ t0 + τ − ε and ‖[q − q_d; q̇]‖ ≥ σ}`.
///
/// - `epsilon` only: pure time switching, `Δt_s = τ − ε`.
/// - `sigma` only: state switching; `t_s` is latched the first time `‖[q − q_d; q̇]‖ < σ`.
/// - both: whichever happens first.
/// - neither: eq. 19 without switching (the gains diverge as `t → t0 + τ`; after `t0 + τ` the law is
///   `f` itself).
///
/// The paper writes the state test as `‖[qᵀ, q̇ᵀ]‖ ≥ σ` with the goal at the origin; here it is the
/// error to the goal, `[q − q_d; q̇]`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Switching {
    /// Time margin `ε ∈ (0, τ)` (s).
    pub epsilon: Option<f64>,
    /// State threshold `σ ≥ 0`.
    pub sigma: Option<f64>,
}

impl Switching {
    /// Pure time switching at `t0 + τ − ε`.
    #[must_use]
    pub fn time(epsilon: f64) -> Self {
        Self {
            epsilon: Some(epsilon),
            sigma: None,
        }
    }
    /// Pure state switching with threshold `σ`.
    #[must_use]
    pub fn state(sigma: f64) -> Self {
        Self {
            epsilon: None,
            sigma: Some(sigma),
        }
    }
    /// Time and state switching, whichever comes first.
    #[must_use]
    pub fn both(epsilon: f64, sigma: f64) -> Self {
        Self {
            epsilon: Some(epsilon),
            sigma: Some(sigma),
        }
    }
    /// No switching: eq. 19 as stated.
    #[must_use]
    pub fn none() -> Self {
        Self::default()
    }
}

/// Which branch of eqs. 19/26p applies at a time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Phase {
    /// Use `κ` at this `Δt` (either the running `t − t0` or the frozen `Δt_s`).
    Scaled {
        /// The `Δt` at which `κ̇`, `κ̈` are evaluated.
        dt: f64,
        /// Whether `dt` is the frozen `Δt_s` (eq. 26p's second branch).
        frozen: bool,
    },
    /// `t ≥ t0 + τ` without switching: the law is `f` itself (eq. 19's second branch).
    Final,
}

/// The PTC's clock: `t0`, `τ`, the switching rule and the latched switching time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SwitchClock {
    t0: f64,
    tau: f64,
    switching: Switching,
    t_s: Option<f64>,
}

impl SwitchClock {
    /// Validates `τ > 0`, `t0` finite, `ε ∈ (0, τ)`, `σ ≥ 0`.
    pub fn new(t0: f64, tau: f64, switching: Switching) -> Result<Self> {
        check_finite("t0", t0)?;
        check_positive("tau", tau)?;
        if let Some(eps) = switching.epsilon {
            if !(eps.is_finite() && eps > 0.0 && eps < tau) {
                return Err(Error::param(
                    "switching.epsilon",
                    eps,
                    format!("in (0, tau) = (0, {tau})"),
                ));
            }
        }
        if let Some(s) = switching.sigma {
            if !(s.is_finite() && s >= 0.0) {
                return Err(Error::param("switching.sigma", s, "a finite number >= 0"));
            }
        }
        Ok(Self {
            t0,
            tau,
            switching,
            t_s: None,
        })
    }

    /// Initial time `t0` (s).
    #[must_use]
    pub fn t0(&self) -> f64 {
        self.t0
    }
    /// Prescribed convergence horizon `τ` (s).
    #[must_use]
    pub fn tau(&self) -> f64 {
        self.tau
    }
    /// The switching rule.
    #[must_use]
    pub fn switching(&self) -> Switching {
        self.switching
    }
    /// The latched switching time `t_s`, if any.
    #[must_use]
    pub fn t_switch(&self) -> Option<f64> {
        self.t_s
    }

    /// The branch at time `t` given the current latch (no state test). Times before `t0` are
    /// treated as `t0`.
    #[inline]
    #[must_use]
    pub fn phase(&self, t: f64) -> Phase {
        if let Some(ts) = self.t_s {
            return Phase::Scaled {
                dt: ts - self.t0,
                frozen: true,
            };
        }
        let dt = (t - self.t0).max(0.0);
        if let Some(eps) = self.switching.epsilon {
            if dt >= self.tau - eps {
                return Phase::Scaled {
                    dt: self.tau - eps,
                    frozen: true,
                };
            }
        }
        if dt >= self.tau {
            Phase::Final
        } else {
            Phase::Scaled { dt, frozen: false }
        }
    }

    /// `true` if the law does not depend on `t` from `t` on: the gains are frozen (`Δt_s`) or the
    /// law is `f` itself (`t ≥ t0 + τ` without switching).
    #[must_use]
    pub fn time_invariant_at(&self, t: f64) -> bool {
        !matches!(self.phase(t), Phase::Scaled { frozen: false, .. })
    }

    /// Real-time update: latches `t_s` if the state has left `S` at time `t`, given
    /// `err_norm = ‖[q − q_d; q̇]‖`; returns the branch to use.
    #[inline]
    pub fn update(&mut self, t: f64, err_norm: f64) -> Phase {
        if self.t_s.is_none() {
            let dt = (t - self.t0).max(0.0);
            if let Some(eps) = self.switching.epsilon {
                if dt >= self.tau - eps {
                    self.t_s = Some(self.t0 + self.tau - eps);
                }
            }
            if self.t_s.is_none() && dt < self.tau {
                if let Some(s) = self.switching.sigma {
                    if err_norm < s {
                        self.t_s = Some(t.max(self.t0));
                    }
                }
            }
        }
        self.phase(t)
    }

    /// Whether a state switch can still happen at `t` (state switching configured, not latched,
    /// `t` before the time switch and before `t0 + τ`).
    #[must_use]
    pub fn state_switch_pending(&self, t: f64) -> bool {
        if self.t_s.is_some() || self.switching.sigma.is_none() {
            return false;
        }
        let dt = t - self.t0;
        let end = self.switching.epsilon.map_or(self.tau, |e| self.tau - e);
        dt < end
    }

    /// `σ`, if state switching is configured.
    #[must_use]
    pub fn sigma(&self) -> Option<f64> {
        self.switching.sigma
    }

    /// Latches `t_s` (clamped to `[t0, t0 + τ − ε]`).
    pub fn latch(&mut self, t_s: f64) {
        let mut ts = t_s.max(self.t0);
        if let Some(eps) = self.switching.epsilon {
            ts = ts.min(self.t0 + self.tau - eps);
        }
        self.t_s = Some(ts);
    }

    /// The switching time in effect at `t` (see [`crate::control::Simulated::switch_time`]).
    #[must_use]
    pub fn switch_time(&self, t: f64) -> Option<f64> {
        match (self.t_s, self.phase(t)) {
            (Some(ts), _) => Some(ts),
            (None, Phase::Scaled { frozen: true, dt }) => Some(self.t0 + dt),
            (None, Phase::Final) => Some(self.t0 + self.tau),
            _ => None,
        }
    }

    /// Clears the latch.
    pub fn reset(&mut self) {
        self.t_s = None;
    }

    /// Starts a new manoeuvre at `t0`: clears the latch and moves the horizon to `[t0, t0 + τ)`.
    /// Errors (field `t0`) unless `t0` is finite.
    pub fn restart(&mut self, t0: f64) -> Result<()> {
        self.t0 = crate::error::check_finite("t0", t0)?;
        self.t_s = None;
        Ok(())
    }

    /// The instants worth an output sample whatever the state: `t0 + τ − ε` if time switching,
    /// and `t0 + τ`. Returns how many were written.
    pub fn output_instants(&self, out: &mut [f64; 2]) -> usize {
        match self.switching.epsilon {
            Some(eps) => {
                out[0] = self.t0 + self.tau - eps;
                out[1] = self.t0 + self.tau;
                2
            }
            None => {
                out[0] = self.t0 + self.tau;
                1
            }
        }
    }

    /// Kinks of the law independent of the state: `t0 + τ − ε` if time switching, else `t0 + τ`
    /// (unless latched). Returns how many were written.
    pub fn kinks(&self, out: &mut [f64; 2]) -> usize {
        if self.t_s.is_some() {
            return 0;
        }
        match self.switching.epsilon {
            Some(eps) => {
                out[0] = self.t0 + self.tau - eps;
                1
            }
            None => {
                out[0] = self.t0 + self.tau;
                1
            }
        }
    }
}
