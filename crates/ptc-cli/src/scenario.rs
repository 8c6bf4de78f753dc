//! Scenario files (TOML): every parameter of a run, with unknown fields refused.

use anyhow::{bail, Context, Result};
use nalgebra::DMatrix;
use ptc::control::{
    ComputedTorque, Itc, ItcController, JointLimit, JointLimits, PdGravity, PrescribedTime,
    Simulated, Switching,
};
use ptc::mapping::{Exponential, FractionalPolynomial, Logarithmic, Scaled, Tangent, TimeScale};
use ptc::plant::{AnyPlant, EulerLagrange, TwoLinkPaper, TwoLinkParams, TwoLinkPlanar};
use ptc::sim::disturbance::{self, Disturbance, NoDisturbance, NoiseModel, PiecewiseLinear};
use ptc::sim::{integrate::Tolerances, Method, SimOptions};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

use crate::obstacle_outputs::{EndEffectorSpec, LinkSegmentSpec, ObstacleSpec, UrdfLimitsSpec};

/// A whole scenario.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Short name, used for the default output directory.
    pub name: String,
    /// What it is.
    #[serde(default)]
    pub description: String,
    /// The true plant that is simulated.
    pub plant: PlantSpec,
    /// The controller's nominal model; the true plant if absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub nominal: Option<PlantSpec>,
    /// Initial state.
    pub initial: Initial,
    /// The infinite-time controller.
    pub itc: ItcSpec,
    /// The prescribed-time transform.
    pub ptc: PtcSpec,
    /// The disturbance of the disturbed cases.
    #[serde(default)]
    pub disturbance: DisturbanceSpec,
    /// Times, integrator and output grid.
    pub simulation: SimSpec,
    /// Which cases to run.
    #[serde(default)]
    pub cases: CasesSpec,
    /// Monte Carlo of disturbed runs.
    #[serde(default)]
    pub monte_carlo: MonteCarloSpec,
    /// What to write.
    #[serde(default)]
    pub output: OutputSpec,
    /// Directory that relative file paths in the scenario are resolved against (not a field).
    #[serde(skip)]
    pub base_dir: PathBuf,
}

/// Plant models.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(tag = "model", rename_all = "kebab-case", deny_unknown_fields)]
pub enum PlantSpec {
    /// The paper's printed two-link model (eqs. 33–35).
    TwoLinkPaper {
        /// Gravitational acceleration (m/s²).
        #[serde(default = "default_g0")]
        g0: f64,
    },
    /// The textbook planar two-link arm.
    TwoLinkPlanar {
        /// Link lengths, centre-of-mass distances (m), masses (kg), inertias (kg·m²), gravity (m/s²).
        #[serde(default = "one")]
        l1: f64,
        #[serde(default = "one")]
        l2: f64,
        #[serde(default = "half")]
        lc1: f64,
        #[serde(default = "half")]
        lc2: f64,
        #[serde(default = "one")]
        m1: f64,
        #[serde(default = "one")]
        m2: f64,
        #[serde(default = "inertia")]
        i1: f64,
        #[serde(default = "inertia")]
        i2: f64,
        #[serde(default = "default_g0")]
        g0: f64,
    },
    /// A manipulator from a URDF file.
    Urdf {
        /// Path to the URDF file (relative to the scenario file), or `builtin:panda` /
        /// `builtin:double-pendulum`.
        file: String,
        /// Joints held fixed at a value (rad or m), e.g. the Panda's fingers.
        #[serde(default)]
        lock: Vec<LockSpec>,
        /// Gravity vector (m/s²), default `[0, 0, −9.81]`.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        gravity: Option<[f64; 3]>,
    },
}

/// A locked joint.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LockSpec {
    /// Joint name.
    pub joint: String,
    /// Value it is held at.
    pub value: f64,
}

fn default_g0() -> f64 {
    9.81
}
fn one() -> f64 {
    1.0
}
fn half() -> f64 {
    0.5
}
fn inertia() -> f64 {
    0.33
}

/// Initial state `q(t0)`, `q̇(t0)` (rad, rad/s).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Initial {
    /// Positions.
    pub q: Vec<f64>,
    /// Velocities.
    pub dq: Vec<f64>,
}

/// A gain: a scalar (times identity), a diagonal, or a full matrix (rows).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(untagged)]
pub enum GainSpec {
    /// `k I`.
    Scalar(f64),
    /// `diag(k)`.
    Diagonal(Vec<f64>),
    /// Full matrix, list of rows.
    Matrix(Vec<Vec<f64>>),
}

impl GainSpec {
    /// The `n × n` matrix; the error names `field`.
    pub fn matrix(&self, field: &str, n: usize) -> Result<DMatrix<f64>> {
        Ok(match self {
            GainSpec::Scalar(k) => DMatrix::from_diagonal_element(n, n, *k),
            GainSpec::Diagonal(v) => {
                if v.len() != n {
                    bail!(
                        "`{field}` has {} entries, expected {n} (one per joint)",
                        v.len()
                    );
                }
                DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(v))
            }
            GainSpec::Matrix(rows) => {
                if rows.len() != n || rows.iter().any(|r| r.len() != n) {
                    bail!("`{field}` must be a {n}×{n} matrix (list of {n} rows of {n})");
                }
                DMatrix::from_fn(n, n, |i, j| rows[i][j])
            }
        })
    }
}

/// ITC terms.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ItcSpec {
    /// `pd-gravity` (eq. 36: P q_e + D q̇ + g), `pd` (no gravity compensation) or `computed-torque`
    /// (Corollary 2's ITC).
    pub kind: ItcKind,
    /// Stiffness gain `P` (negative definite).
    pub p: GainSpec,
    /// Damping gain `D` (negative definite).
    pub d: GainSpec,
    /// Goal `q_d` (rad).
    pub goal: Vec<f64>,
    /// Joint-limit potentials (eq. 37).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub joint_limits: Vec<JointLimitSpec>,
    /// Eq. 37 for every joint with finite URDF limits (`{ rho, eta }`); entries of
    /// `joint_limits` take precedence for their joints.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub joint_limits_from_urdf: Option<UrdfLimitsSpec>,
    /// Fixed obstacles (Khatib's repulsive potential through the Jacobian transpose).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub obstacles: Vec<ObstacleSpec>,
    /// The robot's geometry the obstacles act on: segments (capsules) fixed on links.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub link_segments: Vec<LinkSegmentSpec>,
    /// The end effector whose path is written with obstacles (default: the model's tool point).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub end_effector: Option<EndEffectorSpec>,
}

/// ITC kinds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ItcKind {
    /// Eq. 36 without γ: `P q_e + D q̇ + g(q)`.
    PdGravity,
    /// `P q_e + D q̇`.
    Pd,
    /// `C q̇ + g + M (P q_e + D q̇)`.
    ComputedTorque,
}

/// Eq. 37 for one joint.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointLimitSpec {
    /// Joint number, 1-based (`2` is `q2`).
    pub joint: usize,
    /// Lower limit (rad).
    pub q_min: f64,
    /// Upper limit (rad).
    pub q_max: f64,
    /// Influence distance (rad).
    pub rho: f64,
    /// Gain.
    pub eta: f64,
}

/// The PTC.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PtcSpec {
    /// Prescribed time `τ` (s).
    pub tau: f64,
    /// Start time `t0` of the manoeuvre (s); the simulation's `t0` if absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub t0: Option<f64>,
    /// The time-scale function.
    pub mapping: MappingSpec,
    /// Divide `κ` by `κ̇(0)` so it is class K1.
    #[serde(default)]
    pub scale_to_k1: bool,
    /// Switching rule (eq. 26pp).
    #[serde(default)]
    pub switching: SwitchingSpec,
}

/// Time-scale functions.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum MappingSpec {
    /// Eq. 29: `Σ a t^b / (τ − t)^c`.
    Fractional {
        /// Terms.
        terms: Vec<FracTerm>,
    },
    /// Eq. 30: `−Σ a ln(1 − t/τ)`.
    Logarithmic {
        /// Coefficients.
        a: Vec<f64>,
    },
    /// Eq. 30p: `Σ a tan^b(π t / 2τ)`.
    Tangent {
        /// Terms.
        terms: Vec<TanTerm>,
    },
    /// Eq. A-7: `μ = τ(1 − exp(−α s/‖X‖))`.
    Exponential {
        /// `α ∈ (0, 0.5)`.
        alpha: f64,
        /// `‖X‖ > 0`.
        x_norm: f64,
    },
}

/// One term of eq. 29.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FracTerm {
    /// `a > 0`.
    pub a: f64,
    /// `b > 0`.
    pub b: f64,
    /// `c > 0`.
    pub c: f64,
}

/// One term of eq. 30p.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TanTerm {
    /// `a > 0`.
    pub a: f64,
    /// `b > 0`.
    pub b: f64,
}

/// Switching parameters.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SwitchingSpec {
    /// Time margin `ε ∈ (0, τ)` (s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub epsilon: Option<f64>,
    /// State threshold `σ ≥ 0`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sigma: Option<f64>,
}

/// Disturbances.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum DisturbanceSpec {
    /// `d = 0`.
    #[default]
    None,
    /// The paper's construction: `d'` held for `sample_period`, `d = ∫ d'` (piecewise linear).
    IntegratedNoise {
        /// Standard deviation of `d'` (N·m).
        sigma: f64,
        /// Sample period (s).
        #[serde(default = "default_sample")]
        sample_period: f64,
    },
    /// A Wiener process of intensity `sigma`, sampled every `sample_period`, linear in between.
    Wiener {
        /// Intensity (N·m/√s).
        sigma: f64,
        /// Sample period (s).
        #[serde(default = "default_sample")]
        sample_period: f64,
    },
    /// Constant `d`.
    Constant {
        /// Value per joint (N·m).
        value: Vec<f64>,
    },
    /// `A sin(ω t + φ)` per joint.
    Sinusoid {
        /// Amplitudes (N·m).
        amplitude: Vec<f64>,
        /// Angular frequencies (rad/s).
        omega: Vec<f64>,
        /// Phases (rad).
        #[serde(default)]
        phase: Vec<f64>,
    },
    /// A recorded disturbance `t,d1..dn` from a CSV file, linearly interpolated.
    Csv {
        /// Path (relative to the scenario file).
        file: String,
    },
}

fn default_sample() -> f64 {
    0.01
}

/// Simulation settings.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimSpec {
    /// Start time (s).
    #[serde(default)]
    pub t0: f64,
    /// End time (s).
    pub t_end: f64,
    /// `auto` (Dormand–Prince, then `exprb32` after switching, handing over to Rodas4 or
    /// Dormand–Prince when cheaper), `dopri5`, `rodas4`, `exprb32` or `rk4`.
    #[serde(default = "default_method")]
    pub method: String,
    /// Relative tolerance.
    #[serde(default = "default_rtol")]
    pub rtol: f64,
    /// Absolute tolerance.
    #[serde(default = "default_atol")]
    pub atol: f64,
    /// Step of `rk4` (s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub h: Option<f64>,
    /// Largest step of the adaptive methods (s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_step: Option<f64>,
    /// Output grid spacing (s).
    #[serde(default = "default_sample")]
    pub output_dt: f64,
}

fn default_method() -> String {
    "auto".into()
}
fn default_rtol() -> f64 {
    1e-8
}
fn default_atol() -> f64 {
    1e-10
}

/// Which cases run.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CasesSpec {
    /// Controllers: any of `itc`, `ptc`.
    #[serde(default = "default_controllers")]
    pub controllers: Vec<String>,
    /// Run the nominal (undisturbed) case.
    #[serde(default = "yes")]
    pub nominal: bool,
    /// Run the disturbed case (Monte Carlo run 0).
    #[serde(default = "yes")]
    pub disturbed: bool,
}

impl Default for CasesSpec {
    fn default() -> Self {
        Self {
            controllers: default_controllers(),
            nominal: true,
            disturbed: true,
        }
    }
}

fn default_controllers() -> Vec<String> {
    vec!["itc".into(), "ptc".into()]
}
fn yes() -> bool {
    true
}

/// Monte Carlo settings.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MonteCarloSpec {
    /// Disturbed runs per controller (the disturbed case is run 0).
    #[serde(default = "default_runs")]
    pub runs: usize,
    /// Seed of the study; run `i` uses `run_seed(seed, i)`.
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// How many disturbed runs to draw in the figure.
    #[serde(default = "default_fig_runs")]
    pub figure_runs: usize,
}

impl Default for MonteCarloSpec {
    fn default() -> Self {
        Self {
            runs: default_runs(),
            seed: default_seed(),
            figure_runs: default_fig_runs(),
        }
    }
}

fn default_runs() -> usize {
    20
}
fn default_seed() -> u64 {
    1
}
fn default_fig_runs() -> usize {
    20
}

/// Outputs.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputSpec {
    /// Write `figure.png` and `figure.svg`.
    #[serde(default = "yes")]
    pub figure: bool,
    /// Write one CSV per case.
    #[serde(default = "yes")]
    pub csv: bool,
}

impl Default for OutputSpec {
    fn default() -> Self {
        Self {
            figure: true,
            csv: true,
        }
    }
}

/// The built-in scenarios: name, TOML text.
pub const BUILTIN: &[(&str, &str)] = &[
    (
        "paper-fig2",
        include_str!("../../../scenarios/paper-fig2.toml"),
    ),
    (
        "planar-obstacle",
        include_str!("../../../scenarios/planar-obstacle.toml"),
    ),
    (
        "panda-obstacle",
        include_str!("../../../scenarios/panda-obstacle.toml"),
    ),
    (
        "textbook-fl",
        include_str!("../../../scenarios/textbook-fl.toml"),
    ),
];

impl Scenario {
    /// Parses TOML text; `origin` names the file in errors.
    pub fn from_toml(text: &str, origin: &str, base_dir: &Path) -> Result<Self> {
        let mut s: Scenario =
            toml::from_str(text).with_context(|| format!("in scenario file {origin}"))?;
        s.base_dir = base_dir.to_path_buf();
        s.validate()
            .with_context(|| format!("in scenario file {origin}"))?;
        Ok(s)
    }

    /// The scenario as TOML text (the format [`Scenario::from_toml`] reads).
    pub fn to_toml(&self) -> Result<String> {
        toml::to_string(self).context("cannot write the scenario as TOML")
    }

    /// Reads a scenario file.
    pub fn from_file(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("cannot read scenario file {}", path.display()))?;
        let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
        Self::from_toml(&text, &path.display().to_string(), &base)
    }

    /// A built-in scenario by name.
    pub fn builtin(name: &str) -> Result<Self> {
        match BUILTIN.iter().find(|(n, _)| *n == name) {
            Some((_, text)) => Self::from_toml(text, &format!("builtin:{name}"), Path::new(".")),
            None => bail!(
                "no built-in scenario `{name}`; the built-ins are: {}",
                BUILTIN
                    .iter()
                    .map(|(n, _)| *n)
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        }
    }

    /// Builds every part once to surface errors before running.
    pub fn validate(&self) -> Result<()> {
        let plant = self.build_plant().context("in [plant]")?;
        let n = plant.dof();
        if let Some(nom) = &self.nominal {
            let m = build_plant(nom, &self.base_dir).context("in [nominal]")?;
            if m.dof() != n {
                bail!(
                    "in [nominal]: {} degrees of freedom, but [plant] has {n}",
                    m.dof()
                );
            }
        }
        if self.initial.q.len() != n {
            bail!(
                "in [initial]: `q` has {} entries, expected {n}",
                self.initial.q.len()
            );
        }
        if self.initial.dq.len() != n {
            bail!(
                "in [initial]: `dq` has {} entries, expected {n}",
                self.initial.dq.len()
            );
        }
        for c in &self.cases.controllers {
            if c != "itc" && c != "ptc" {
                bail!("in [cases]: `controllers` entry `{c}` is not one of `itc`, `ptc`");
            }
        }
        self.build_controller(false)?;
        self.build_controller(true)?;
        self.sim_options().context("in [simulation]")?;
        self.build_disturbance(0).context("in [disturbance]")?;
        if self.monte_carlo.runs > 1_000_000 {
            bail!(
                "in [monte_carlo]: `runs` = {} must be at most 1000000",
                self.monte_carlo.runs
            );
        }
        if self.monte_carlo.runs == 0 && self.cases.disturbed {
            bail!(
                "in [monte_carlo]: `runs` = 0 must be at least 1: the disturbed cases are run 0 \
                 (set `disturbed = false` in [cases] for no disturbed runs)"
            );
        }
        Ok(())
    }

    /// The true plant.
    pub fn build_plant(&self) -> Result<AnyPlant> {
        build_plant(&self.plant, &self.base_dir)
    }

    /// The nominal model.
    pub fn build_nominal(&self) -> Result<AnyPlant> {
        match &self.nominal {
            Some(n) => build_plant(n, &self.base_dir),
            None => self.build_plant(),
        }
    }

    /// The ITC terms for the nominal model.
    pub fn build_itc(&self, n: usize) -> Result<Vec<Box<dyn Itc<AnyPlant>>>> {
        let s = &self.itc;
        let p = s.p.matrix("p", n)?;
        let d = s.d.matrix("d", n)?;
        if s.goal.len() != n {
            bail!("`goal` has {} entries, expected {n}", s.goal.len());
        }
        let mut terms: Vec<Box<dyn Itc<AnyPlant>>> = Vec::new();
        match s.kind {
            ItcKind::PdGravity => terms.push(Box::new(PdGravity::new(p, d, &s.goal, true)?)),
            ItcKind::Pd => terms.push(Box::new(PdGravity::new(p, d, &s.goal, false)?)),
            ItcKind::ComputedTorque => terms.push(Box::new(ComputedTorque::new(p, d, &s.goal)?)),
        }
        let needs_model = s.joint_limits_from_urdf.is_some() || !s.obstacles.is_empty();
        let model = if needs_model {
            Some(self.build_nominal()?)
        } else {
            None
        };
        let mut from_urdf = match (&s.joint_limits_from_urdf, &model) {
            (Some(l), Some(m)) => crate::obstacle_outputs::joint_limits_from_urdf(m, l)
                .context("in `joint_limits_from_urdf`")?,
            _ => Vec::new(),
        };
        if !s.joint_limits.is_empty() || !from_urdf.is_empty() {
            let mut v = Vec::new();
            for (k, l) in s.joint_limits.iter().enumerate() {
                if l.joint == 0 || l.joint > n {
                    bail!(
                        "`joint_limits[{k}].joint` = {} must be a joint number in 1..={n}",
                        l.joint
                    );
                }
                v.push(JointLimit {
                    joint: l.joint - 1,
                    q_min: l.q_min,
                    q_max: l.q_max,
                    rho: l.rho,
                    eta: l.eta,
                });
            }
            from_urdf.retain(|u| !v.iter().any(|l| l.joint == u.joint));
            v.extend(from_urdf);
            terms.push(Box::new(JointLimits::new(n, v)?));
        }
        if let Some(m) = &model {
            if let Some(av) = crate::obstacle_outputs::build_avoidance(self, m)? {
                terms.push(Box::new(av));
            }
        }
        Ok(terms)
    }

    /// The time-scale function.
    pub fn build_mapping(&self) -> Result<Box<dyn TimeScale>> {
        let tau = self.ptc.tau;
        let k: Box<dyn TimeScale> = match &self.ptc.mapping {
            MappingSpec::Fractional { terms } => {
                let t: Vec<_> = terms.iter().map(|t| (t.a, t.b, t.c)).collect();
                Box::new(FractionalPolynomial::new(tau, &t)?)
            }
            MappingSpec::Logarithmic { a } => Box::new(Logarithmic::new(tau, a)?),
            MappingSpec::Tangent { terms } => {
                let t: Vec<_> = terms.iter().map(|t| (t.a, t.b)).collect();
                Box::new(Tangent::new(tau, &t)?)
            }
            MappingSpec::Exponential { alpha, x_norm } => {
                Box::new(Exponential::new(tau, *alpha, *x_norm)?)
            }
        };
        Ok(if self.ptc.scale_to_k1 {
            Box::new(Scaled::new(k)?)
        } else {
            k
        })
    }

    /// The PTC's start time.
    pub fn ptc_t0(&self) -> f64 {
        self.ptc.t0.unwrap_or(self.simulation.t0)
    }

    /// The switching rule.
    pub fn switching(&self) -> Switching {
        Switching {
            epsilon: self.ptc.switching.epsilon,
            sigma: self.ptc.switching.sigma,
        }
    }

    /// The ITC alone (`ptc = false`) or the PTC built on it.
    pub fn build_controller(&self, ptc: bool) -> Result<Box<dyn Simulated>> {
        let model = self.build_nominal().context("in [nominal]")?;
        let n = model.dof();
        let itc = self.build_itc(n).context("in [itc]")?;
        if ptc {
            let kappa = self.build_mapping().context("in [ptc.mapping]")?;
            Ok(Box::new(
                PrescribedTime::new(model, itc, kappa, self.ptc_t0(), self.switching())
                    .context("in [ptc]")?,
            ))
        } else {
            Ok(Box::new(ItcController::new(model, itc)?))
        }
    }

    /// The disturbance of Monte Carlo run with this seed.
    pub fn build_disturbance(&self, seed: u64) -> Result<Box<dyn Disturbance>> {
        let n = self.build_plant()?.dof();
        let (t0, t_end) = (self.simulation.t0, self.simulation.t_end);
        Ok(match &self.disturbance {
            DisturbanceSpec::None => Box::new(NoDisturbance { n }),
            DisturbanceSpec::IntegratedNoise {
                sigma,
                sample_period,
            } => Box::new(disturbance::integrated_noise(
                NoiseModel::SampledIntegrated,
                n,
                *sigma,
                *sample_period,
                t0,
                t_end,
                seed,
            )?),
            DisturbanceSpec::Wiener {
                sigma,
                sample_period,
            } => Box::new(disturbance::integrated_noise(
                NoiseModel::Wiener,
                n,
                *sigma,
                *sample_period,
                t0,
                t_end,
                seed,
            )?),
            DisturbanceSpec::Constant { value } => {
                if value.len() != n {
                    bail!("`value` has {} entries, expected {n}", value.len());
                }
                Box::new(disturbance::Constant::new(value.clone())?)
            }
            DisturbanceSpec::Sinusoid {
                amplitude,
                omega,
                phase,
            } => {
                if amplitude.len() != n {
                    bail!("`amplitude` has {} entries, expected {n}", amplitude.len());
                }
                let phase = if phase.is_empty() {
                    vec![0.0; n]
                } else {
                    phase.clone()
                };
                Box::new(disturbance::Sinusoid::new(
                    amplitude.clone(),
                    omega.clone(),
                    phase,
                )?)
            }
            DisturbanceSpec::Csv { file } => {
                let path = self.base_dir.join(file);
                let text = std::fs::read_to_string(&path)
                    .with_context(|| format!("cannot read disturbance file {}", path.display()))?;
                Box::new(
                    PiecewiseLinear::from_csv(&text, n)
                        .with_context(|| format!("in disturbance file {}", path.display()))?,
                )
            }
        })
    }

    /// Whether the disturbance is random (seeded).
    pub fn disturbance_is_random(&self) -> bool {
        matches!(
            self.disturbance,
            DisturbanceSpec::IntegratedNoise { .. } | DisturbanceSpec::Wiener { .. }
        )
    }

    /// Simulation options, with `t0 + τ − ε` and `t0 + τ` on the output grid.
    pub fn sim_options(&self) -> Result<SimOptions> {
        let s = &self.simulation;
        let method = match s.method.as_str() {
            "auto" => Method::Auto,
            "dopri5" => Method::Dopri5,
            "rodas4" => Method::Rodas4,
            "exprb32" => Method::Exprb32,
            "rk4" => Method::Rk4 {
                h: s.h.ok_or_else(|| {
                    anyhow::anyhow!("`h` (the fixed step, s) is required with method = \"rk4\"")
                })?,
            },
            m => {
                bail!(
                    "`method` = \"{m}\" is not one of \"auto\", \"dopri5\", \"rodas4\", \"exprb32\", \"rk4\""
                )
            }
        };
        let t0p = self.ptc_t0();
        let mut extra = vec![t0p + self.ptc.tau];
        if let Some(e) = self.ptc.switching.epsilon {
            extra.push(t0p + self.ptc.tau - e);
        }
        let o = SimOptions {
            t0: s.t0,
            t_end: s.t_end,
            method,
            tol: Tolerances {
                rtol: s.rtol,
                atol: s.atol,
            },
            output_dt: s.output_dt,
            max_step: s.max_step,
            extra_outputs: extra,
            ..SimOptions::default()
        };
        o.validate()?;
        Ok(o)
    }
}

fn build_plant(spec: &PlantSpec, base: &Path) -> Result<AnyPlant> {
    Ok(match spec {
        PlantSpec::TwoLinkPaper { g0 } => AnyPlant::Paper(TwoLinkPaper::new(*g0)?),
        PlantSpec::TwoLinkPlanar {
            l1,
            l2,
            lc1,
            lc2,
            m1,
            m2,
            i1,
            i2,
            g0,
        } => AnyPlant::Planar(TwoLinkPlanar::new(TwoLinkParams {
            l1: *l1,
            l2: *l2,
            lc1: *lc1,
            lc2: *lc2,
            m1: *m1,
            m2: *m2,
            i1: *i1,
            i2: *i2,
            g0: *g0,
        })?),
        PlantSpec::Urdf {
            file,
            lock,
            gravity,
        } => {
            let model = crate::robots::load(file, base)?;
            let mut model = if lock.is_empty() {
                model
            } else {
                let l: Vec<(&str, f64)> =
                    lock.iter().map(|l| (l.joint.as_str(), l.value)).collect();
                model.lock_joints(&l)?
            };
            if let Some(g) = gravity {
                model.set_gravity(nalgebra::Vector3::new(g[0], g[1], g[2]));
            }
            AnyPlant::Robot(Box::new(ptc::plant::urdf::Robot::new(model)))
        }
    })
}
