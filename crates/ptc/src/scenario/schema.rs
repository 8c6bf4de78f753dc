//! The scenario schema: every parameter of a run, as it is written in a scenario file (TOML).
//!
//! Unknown fields are errors. Lengths, ranges and the consistency of the parts are checked when a
//! scenario is built ([`Scenario::build`](super::Scenario::build)), with errors naming the field.

use crate::error::{Error, Result};
pub use crate::mapping::{FracTerm, MappingSpec, TanTerm};
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// A whole scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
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
    /// The controller in a sampled loop (zero-order hold); absent: continuous in time.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sampling: Option<SamplingSpec>,
    /// A parameter sweep: the study is run at every point (see [`super::sweep`]); absent: one
    /// point, the scenario itself.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sweep: Option<super::sweep::SweepSpec>,
    /// Directory that relative file paths in the scenario are resolved against (not a field).
    #[serde(skip)]
    pub base_dir: PathBuf,
}

/// Plant models.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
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
        /// Length of link 1 (m).
        #[serde(default = "one")]
        l1: f64,
        /// Length of link 2 (m).
        #[serde(default = "one")]
        l2: f64,
        /// Distance from joint 1 to the centre of mass of link 1 (m).
        #[serde(default = "half")]
        lc1: f64,
        /// Distance from joint 2 to the centre of mass of link 2 (m).
        #[serde(default = "half")]
        lc2: f64,
        /// Mass of link 1 (kg).
        #[serde(default = "one")]
        m1: f64,
        /// Mass of link 2 (kg).
        #[serde(default = "one")]
        m2: f64,
        /// Inertia of link 1 about its centre of mass (kg·m²).
        #[serde(default = "inertia")]
        i1: f64,
        /// Inertia of link 2 about its centre of mass (kg·m²).
        #[serde(default = "inertia")]
        i2: f64,
        /// Gravitational acceleration (m/s²).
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
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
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
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Initial {
    /// Positions.
    pub q: Vec<f64>,
    /// Velocities.
    pub dq: Vec<f64>,
}

/// A gain: a scalar (times identity), a diagonal, or a full matrix (rows).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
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
    /// The `n × n` matrix; errors name `field`.
    pub fn matrix(&self, field: &str, n: usize) -> Result<DMatrix<f64>> {
        Ok(match self {
            GainSpec::Scalar(k) => DMatrix::from_diagonal_element(n, n, *k),
            GainSpec::Diagonal(v) => {
                if v.len() != n {
                    return Err(Error::dim(
                        format!("{field} (one entry per joint)"),
                        n,
                        v.len(),
                    ));
                }
                DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(v))
            }
            GainSpec::Matrix(rows) => {
                if rows.len() != n || rows.iter().any(|r| r.len() != n) {
                    return Err(Error::param(
                        field,
                        format!("{rows:?}"),
                        format!("a {n}×{n} matrix (a list of {n} rows of {n})"),
                    ));
                }
                // in bounds: `n` rows of `n` entries, checked just above
                DMatrix::from_fn(n, n, |i, j| rows[i][j])
            }
        })
    }
}

/// ITC terms.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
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
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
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
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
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

/// Switching parameters.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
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
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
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
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimSpec {
    /// Start time (s).
    #[serde(default)]
    pub t0: f64,
    /// End time (s).
    pub t_end: f64,
    /// `auto` (Dormand–Prince, handing over to `exprb43` in the ITC's time as a PTC's gains grow
    /// when cheaper; `exprb2` after switching, handing over to Rodas4 or Dormand–Prince when
    /// cheaper), `dopri5`, `rodas4`, `exprb32`, `exprb2` or `rk4`.
    #[serde(default)]
    pub method: MethodSpec,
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
    /// Step budget of each run: it stops as a failure ("step budget ran out", trajectory kept)
    /// after this many accepted steps. Default 10⁶.
    #[serde(
        default = "default_max_steps",
        skip_serializing_if = "is_default_max_steps"
    )]
    pub max_steps: u64,
    /// Wall-clock budget of each run (s): it stops as a failure ("wall-clock budget ran out",
    /// trajectory kept) after this long. Default: none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_wall_seconds: Option<f64>,
}

fn default_max_steps() -> u64 {
    crate::sim::DEFAULT_MAX_STEPS
}
fn is_default_max_steps(n: &u64) -> bool {
    *n == crate::sim::DEFAULT_MAX_STEPS
}

fn default_rtol() -> f64 {
    1e-8
}
fn default_atol() -> f64 {
    1e-10
}

/// Which cases run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CasesSpec {
    /// Controllers: any of `itc`, `ptc`.
    #[serde(default = "default_controllers")]
    pub controllers: Vec<ControllerKind>,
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

fn default_controllers() -> Vec<ControllerKind> {
    vec![ControllerKind::Itc, ControllerKind::Ptc]
}
fn yes() -> bool {
    true
}

/// Monte Carlo settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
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

/// A sampled control loop (see [`crate::sim::Sampling`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SamplingSpec {
    /// Sample period `T` (s).
    pub period: f64,
    /// Computational delay, in whole samples.
    #[serde(default)]
    pub delay: usize,
    /// Encoder resolution of `q` (rad or m): one value for every joint, or one per joint;
    /// absent: no quantisation.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub resolution: Vec<f64>,
    /// `measured` (default) or `difference` (backward difference of the measured positions).
    #[serde(default)]
    pub velocity: VelocitySpec,
    /// Time constant (s) of the first-order filter of the `difference` velocity; absent: none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub filter: Option<f64>,
    /// Standard deviation of the position measurement noise (rad or m).
    #[serde(default)]
    pub position_noise: f64,
    /// Standard deviation of the velocity measurement noise (rad/s), `measured` velocity only.
    #[serde(default)]
    pub velocity_noise: f64,
    /// Timing jitter: each sample instant moves by up to this much (s), `< period/2`.
    #[serde(default)]
    pub jitter: f64,
}

/// How the sampled controller obtains the velocities.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum VelocitySpec {
    /// Measured.
    #[default]
    Measured,
    /// The backward difference of the measured positions.
    Difference,
}

/// Outputs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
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

/// A fixed obstacle (Khatib potential `U = ½ η (1/ρ − 1/ρ0)²` within `influence` of its surface).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObstacleSpec {
    /// `sphere` (needs `center`) or `capsule` (needs `a` and `b`, the ends of its axis).
    #[serde(default)]
    pub shape: ShapeKind,
    /// Centre of a sphere (m), `[x, y, z]` or `[x, y]` (then `z = 0`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub center: Option<Vec<f64>>,
    /// One end of a capsule's axis (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub a: Option<Vec<f64>>,
    /// The other end of a capsule's axis (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub b: Option<Vec<f64>>,
    /// Radius (m), `> 0`.
    pub radius: f64,
    /// Influence distance `ρ0` (m), `> 0`.
    pub influence: f64,
    /// Gain `η`, `> 0`.
    pub gain: f64,
    /// Links whose segments it acts on (names); empty: all segments.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub links: Vec<String>,
}

/// Obstacle shapes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ShapeKind {
    /// A ball around `center`.
    #[default]
    Sphere,
    /// The points within `radius` of the segment `a`–`b`.
    Capsule,
}

/// A segment fixed on a link, swept by a sphere: the robot's geometry the obstacles act on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinkSegmentSpec {
    /// Link name (`link1`, `link2` for the two-link arms; URDF link names).
    pub link: String,
    /// One end, in the link frame (m).
    pub from: Vec<f64>,
    /// The other end (m); absent: a single control point at `from`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub to: Option<Vec<f64>>,
    /// Radius around the segment (m), `≥ 0`.
    #[serde(default)]
    pub radius: f64,
}

/// The end-effector point whose path is written and drawn.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EndEffectorSpec {
    /// Link name.
    pub link: String,
    /// Point in the link frame (m).
    #[serde(default)]
    pub point: Vec<f64>,
}

/// Eq. 37 for every joint with finite limits in the URDF.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UrdfLimitsSpec {
    /// Influence distance `ρ` (rad or m), `> 0`.
    pub rho: f64,
    /// Gain `η`, `> 0`.
    pub eta: f64,
}

/// The controllers a scenario compares.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ControllerKind {
    /// The infinite-time controller `u = f(q̇, q)` on its own.
    Itc,
    /// The prescribed-time controller built on it (eq. 19 with the switching of eq. 26p).
    Ptc,
}

impl ControllerKind {
    /// `"itc"` or `"ptc"`.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            ControllerKind::Itc => "itc",
            ControllerKind::Ptc => "ptc",
        }
    }
}

impl std::fmt::Display for ControllerKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Integration methods of a scenario (`[simulation] method`); see [`Method`](crate::sim::Method).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MethodSpec {
    /// Dormand–Prince while the gains move, handing over to `exprb43` in the ITC's time when
    /// cheaper, then `exprb2`, handing over to Rodas4 or Dormand–Prince when cheaper.
    #[default]
    Auto,
    /// Adaptive Dormand–Prince 5(4).
    Dopri5,
    /// Adaptive Rosenbrock method Rodas4.
    Rodas4,
    /// Adaptive exponential Rosenbrock method `exprb32`.
    Exprb32,
    /// `exprb32` without local extrapolation: the exponential Rosenbrock–Euler solution
    /// propagated, one right-hand side per step.
    Exprb2,
    /// Fixed-step RK4 with step `h`.
    Rk4,
}
