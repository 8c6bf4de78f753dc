//! A scenario built once: every part validated and constructed, ready for any number of runs.

use super::schema::*;
use crate::control::{
    link_by_name, ComputedTorque, Itc, ItcController, JointLimit, JointLimits, LinkSegment,
    Obstacle, ObstacleAvoidance, PdGravity, PrescribedTime, Simulated, Switching,
};
use crate::error::{check_finite, check_positive, Error, Result};
use crate::mapping::{FractionalPolynomial, Scaled, TimeScale};
use crate::plant::urdf::{Robot, RobotModel};
use crate::plant::{
    AnyPlant, EulerLagrange, Kinematics, TwoLinkPaper, TwoLinkParams, TwoLinkPlanar,
};
use crate::sim::disturbance::{
    self, Constant, Disturbance, NoDisturbance, NoiseModel, PiecewiseLinear, Sinusoid,
};
use crate::sim::{integrate::Tolerances, Method, Sampling, SimOptions, VelocitySource};
use nalgebra::{DMatrix, Vector3};
use std::path::Path;

/// The largest number of Monte Carlo runs a scenario may ask for.
/// (Each run's summary is kept in memory: 10⁵ runs per controller take a few hundred MB.)
pub const MAX_RUNS: usize = 100_000;

/// The largest number of values the full-output trajectories of a study may hold together
/// (10⁸ values, 800 MB): the written cases and the `figure_runs` disturbed runs.
pub const MAX_STUDY_OUTPUT_VALUES: f64 = 1e8;

/// The ITC of a scenario: the base law (eq. 36's PD + g, a PD, or Corollary 2's computed torque),
/// plus the joint-limit potentials (eq. 37) and obstacle avoidance, added in this order.
#[derive(Debug, Clone)]
pub struct ScenarioItc {
    base: BaseItc,
    limits: Option<JointLimits>,
    avoidance: Option<ObstacleAvoidance>,
}

#[derive(Debug, Clone)]
enum BaseItc {
    Pd(PdGravity),
    ComputedTorque(ComputedTorque),
}

impl ScenarioItc {
    /// The ITC a scenario builds, from parts: eq. 36's PD (+ g), plus eq. 37 and the obstacle
    /// potential when given (summed in that order).
    #[must_use]
    pub fn from_parts(
        pd: PdGravity,
        limits: Option<JointLimits>,
        avoidance: Option<ObstacleAvoidance>,
    ) -> Self {
        let base = BaseItc::Pd(pd);
        Self {
            base,
            limits,
            avoidance,
        }
    }
    /// The joint-limit term (eq. 37), if any.
    #[must_use]
    pub fn joint_limits(&self) -> Option<&JointLimits> {
        self.limits.as_ref()
    }
    /// The obstacle-avoidance term, if any.
    #[must_use]
    pub fn avoidance(&self) -> Option<&ObstacleAvoidance> {
        self.avoidance.as_ref()
    }
}

impl Itc<AnyPlant> for ScenarioItc {
    fn dof(&self) -> usize {
        match &self.base {
            BaseItc::Pd(p) => Itc::<AnyPlant>::dof(p),
            BaseItc::ComputedTorque(c) => Itc::<AnyPlant>::dof(c),
        }
    }
    fn goal(&self) -> Option<&[f64]> {
        match &self.base {
            BaseItc::Pd(p) => Itc::<AnyPlant>::goal(p),
            BaseItc::ComputedTorque(c) => Itc::<AnyPlant>::goal(c),
        }
    }
    fn add_torque(&mut self, model: &mut AnyPlant, q: &[f64], qd: &[f64], out: &mut [f64]) {
        match &mut self.base {
            BaseItc::Pd(p) => p.add_torque(model, q, qd, out),
            BaseItc::ComputedTorque(c) => c.add_torque(model, q, qd, out),
        }
        if let Some(l) = &mut self.limits {
            l.add_torque(model, q, qd, out);
        }
        if let Some(a) = &mut self.avoidance {
            a.add_torque(model, q, qd, out);
        }
    }
    fn fuse_into(&self, f: &mut crate::control::FusedItc) -> bool {
        let base = match &self.base {
            BaseItc::Pd(p) => Itc::<AnyPlant>::fuse_into(p, f),
            BaseItc::ComputedTorque(c) => Itc::<AnyPlant>::fuse_into(c, f),
        };
        base && self
            .limits
            .as_ref()
            .is_none_or(|l| Itc::<AnyPlant>::fuse_into(l, f))
            && self.avoidance.is_none()
    }
    /// Corollary 2's `Q` for a computed-torque ITC without potentials; else `None`.
    fn exact_closed_loop_matrix(&self) -> Option<DMatrix<f64>> {
        match (&self.base, &self.limits, &self.avoidance) {
            (BaseItc::ComputedTorque(c), None, None) => {
                Itc::<AnyPlant>::exact_closed_loop_matrix(c)
            }
            _ => None,
        }
    }
}

/// Where the disturbed cases' disturbance comes from.
#[derive(Debug, Clone)]
enum DisturbanceSource {
    None,
    Noise {
        model: NoiseModel,
        sigma: f64,
        sample_period: f64,
    },
    Constant(Constant),
    Sinusoid(Sinusoid),
    Table(PiecewiseLinear),
}

/// A scenario with every part validated and built once (see [`Scenario::build`]).
///
/// The true plant, the nominal model, the ITC and the disturbance table of a CSV file are built
/// here; each run clones what it needs (a URDF model is shared, not copied) and builds its own
/// controller and its seeded disturbance, so runs share nothing mutable and can run in parallel.
#[derive(Debug, Clone)]
pub struct BuiltScenario {
    spec: Scenario,
    plant: AnyPlant,
    nominal: AnyPlant,
    itc: ScenarioItc,
    switching: Switching,
    options: SimOptions,
    disturbance: DisturbanceSource,
    end_effector: Option<(usize, Vector3<f64>)>,
    /// [`Self::ptc_controller_fractional`]'s controller as built once (checks included), cloned
    /// for each run: a controller at its start is the same whether built or cloned.
    ptc_fractional: Option<Box<PrescribedTime<AnyPlant, ScenarioItc, FractionalPolynomial>>>,
}

/// Adds the section to an error.
trait Within<T> {
    fn within(self, section: &str) -> Result<T>;
}

impl<T> Within<T> for Result<T> {
    fn within(self, section: &str) -> Result<T> {
        self.map_err(|e| e.within(section))
    }
}

impl BuiltScenario {
    pub(super) fn new(spec: Scenario, require_switching: bool) -> Result<Self> {
        check_name(&spec.name)?;
        let plant = build_plant(&spec.plant, &spec.base_dir).within("plant")?;
        let n = plant.dof();
        if n == 0 {
            return Err(Error::param(
                "plant",
                "a model with 0 degrees of freedom",
                "a model with at least one joint that is not locked",
            ));
        }
        let nominal = match &spec.nominal {
            Some(m) => {
                let m = build_plant(m, &spec.base_dir).within("nominal")?;
                if m.dof() != n {
                    return Err(Error::dim(
                        "nominal (degrees of freedom, as [plant])",
                        n,
                        m.dof(),
                    ));
                }
                m
            }
            None => plant.clone(),
        };
        if spec.initial.q.len() != n {
            return Err(Error::dim("initial.q", n, spec.initial.q.len()));
        }
        if spec.initial.dq.len() != n {
            return Err(Error::dim("initial.dq", n, spec.initial.dq.len()));
        }
        crate::error::check_all_finite("initial.q", &spec.initial.q)?;
        crate::error::check_all_finite("initial.dq", &spec.initial.dq)?;
        let itc = build_itc(&spec, &nominal).within("itc")?;
        if let Some(l) = itc.joint_limits() {
            check_joint_limits(l, &spec)?;
        }
        if let Some(av) = itc.avoidance() {
            av.clone()
                .check_collision_free(&mut nominal.clone(), "initial.q", &spec.initial.q)?;
        }
        let switching = Switching {
            epsilon: spec.ptc.switching.epsilon,
            sigma: spec.ptc.switching.sigma,
        };
        check_span_and_tau(&spec)?;
        let options = sim_options(&spec).within("simulation")?;
        check_cases(&spec)?;
        check_times(&spec)?;
        if require_switching {
            check_switching(&spec)?;
        }
        if let Some(sp) = &spec.sampling {
            let sampling = sampling_of(sp, 0);
            sampling.validate(n)?;
            sampling.check_span(spec.simulation.t0, spec.simulation.t_end)?;
            if spec.cases.controllers.contains(&ControllerKind::Ptc)
                && spec.ptc.switching.epsilon.is_none()
            {
                // without a time switch the gains grow without bound before τ
                if spec.simulation.t_end > spec.ptc_t0() + spec.ptc.tau {
                    return Err(Error::param(
                        "ptc.switching.epsilon",
                        "unset",
                        "set with [sampling]: a sampled PTC needs its gains frozen before τ",
                    ));
                }
            }
        }
        let disturbance = build_disturbance(&spec, n).within("disturbance")?;
        let end_effector = if spec.itc.obstacles.is_empty() {
            None
        } else {
            Some(end_effector(&spec.itc, &nominal).within("itc")?)
        };
        let mc = &spec.monte_carlo;
        check_memory(&spec, &options, n)?;
        if mc.runs > MAX_RUNS {
            return Err(Error::param(
                "monte_carlo.runs",
                mc.runs,
                format!("at most {MAX_RUNS}"),
            ));
        }
        if mc.runs == 0 && spec.cases.disturbed {
            return Err(Error::param(
                "monte_carlo.runs",
                0,
                "at least 1: the disturbed cases are run 0 (set `disturbed = false` in [cases] \
                 for no disturbed runs)",
            ));
        }
        let mut built = Self {
            spec,
            plant,
            nominal,
            itc,
            switching,
            options,
            disturbance,
            end_effector,
            ptc_fractional: None,
        };
        // The PTC's own checks: κ of class K1 (ptc.mapping), ε ∈ (0, τ), σ ≥ 0 (ptc.switching).
        built.ptc_controller()?;
        built.disturbance(0)?;
        built.ptc_fractional = built
            .build_ptc_fractional()
            .and_then(Result::ok)
            .map(Box::new);
        Ok(built)
    }

    /// The scenario this was built from.
    #[must_use]
    pub fn spec(&self) -> &Scenario {
        &self.spec
    }
    /// The scenario's name.
    #[must_use]
    pub fn name(&self) -> &str {
        &self.spec.name
    }
    /// Degrees of freedom.
    #[must_use]
    pub fn dof(&self) -> usize {
        self.plant.dof()
    }
    /// The simulated (true) plant, as built (clone it for a run).
    #[must_use]
    pub fn plant(&self) -> &AnyPlant {
        &self.plant
    }
    /// The controller's nominal model.
    #[must_use]
    pub fn nominal(&self) -> &AnyPlant {
        &self.nominal
    }
    /// The ITC.
    #[must_use]
    pub fn itc(&self) -> &ScenarioItc {
        &self.itc
    }
    /// The goal `q_d` (rad).
    #[must_use]
    pub fn goal(&self) -> &[f64] {
        &self.spec.itc.goal
    }
    /// The initial positions (rad).
    #[must_use]
    pub fn q0(&self) -> &[f64] {
        &self.spec.initial.q
    }
    /// The initial velocities (rad/s).
    #[must_use]
    pub fn dq0(&self) -> &[f64] {
        &self.spec.initial.dq
    }
    /// The switching rule (eq. 26pp).
    #[must_use]
    pub fn switching(&self) -> Switching {
        self.switching
    }
    /// The PTC's start time `t0` (s).
    #[must_use]
    pub fn ptc_t0(&self) -> f64 {
        self.spec.ptc_t0()
    }
    /// The prescribed instant `t0 + τ` (s).
    #[must_use]
    pub fn t_tau(&self) -> f64 {
        self.ptc_t0() + self.spec.ptc.tau
    }
    /// The time-switching instant `t0 + τ − ε` (s), if `ε` is set.
    #[must_use]
    pub fn t_epsilon(&self) -> Option<f64> {
        self.switching.epsilon.map(|e| self.t_tau() - e)
    }
    /// The simulation options. `t0 + τ − ε` and `t0 + τ` are among the output instants of every
    /// case, the ITC's too (a PTC adds them itself), so that both are compared at the same instants.
    #[must_use]
    pub fn sim_options(&self) -> &SimOptions {
        &self.options
    }
    /// The end-effector link and point of a scenario with obstacles (whose path is reported).
    #[must_use]
    pub fn end_effector(&self) -> Option<(usize, Vector3<f64>)> {
        self.end_effector
    }
    /// Whether the disturbed cases are a seeded Monte Carlo study.
    #[must_use]
    pub fn disturbance_is_random(&self) -> bool {
        self.spec.disturbance_is_random()
    }

    /// The time-scale function `κ` (divided by `κ̇(0)` if `ptc.scale_to_k1`).
    pub fn kappa(&self) -> Result<Box<dyn TimeScale>> {
        let k = self
            .spec
            .ptc
            .mapping
            .build(self.spec.ptc.tau)
            .within("ptc.mapping")?;
        Ok(if self.spec.ptc.scale_to_k1 {
            Box::new(Scaled::new(k).within("ptc.mapping")?)
        } else {
            k
        })
    }

    /// The ITC on its own, as a controller.
    pub fn itc_controller(&self) -> Result<ItcController<AnyPlant, ScenarioItc>> {
        ItcController::new(self.nominal.clone(), self.itc.clone()).within("itc")
    }

    /// The PTC: eq. 19 on the scenario's ITC, nominal model and `κ`, with the switching of
    /// eq. 26p.
    pub fn ptc_controller(
        &self,
    ) -> Result<PrescribedTime<AnyPlant, ScenarioItc, Box<dyn TimeScale>>> {
        self.ptc_on(self.kappa()?, self.switching)
    }

    /// [`Self::ptc_controller`] with `κ` as its own type where it is eq. 29's fractional
    /// polynomial, not rescaled (`None` for the other maps), so that a simulation of it is
    /// monomorphised: the same controller, evaluated with the same operations.
    pub(crate) fn ptc_controller_fractional(
        &self,
    ) -> Option<Result<PrescribedTime<AnyPlant, ScenarioItc, FractionalPolynomial>>> {
        match &self.ptc_fractional {
            Some(ptc) => Some(Ok((**ptc).clone())),
            None => self.build_ptc_fractional(),
        }
    }

    /// [`Self::ptc_controller_fractional`] built (and checked: `κ` of class K1 on a grid of
    /// some 2 000 instants).
    fn build_ptc_fractional(
        &self,
    ) -> Option<Result<PrescribedTime<AnyPlant, ScenarioItc, FractionalPolynomial>>> {
        if self.spec.ptc.scale_to_k1 {
            return None;
        }
        let kappa = self.spec.ptc.mapping.build_fractional(self.spec.ptc.tau)?;
        Some(
            kappa
                .within("ptc.mapping")
                .and_then(|k| self.ptc_on(k, self.switching)),
        )
    }

    /// Eq. 19 on the scenario's ITC and nominal model with the time scale `kappa` and
    /// `switching`.
    fn ptc_on<K: TimeScale>(
        &self,
        kappa: K,
        switching: Switching,
    ) -> Result<PrescribedTime<AnyPlant, ScenarioItc, K>> {
        PrescribedTime::new(
            self.nominal.clone(),
            self.itc.clone(),
            kappa,
            self.ptc_t0(),
            switching,
        )
        .map_err(|e| self.ptc_error(e))
    }

    /// An error of the PTC's construction, named in the scenario's terms: a map that is not of
    /// class K1 is the fault of `ptc.mapping` together with `ptc.tau`.
    fn ptc_error(&self, e: Error) -> Error {
        match e {
            Error::NotClassK1(_) => e.within(&format!(
                "ptc.mapping (with ptc.tau = {})",
                self.spec.ptc.tau
            )),
            e => e.within("ptc"),
        }
    }

    /// The PTC of the scenario with another switching rule (e.g. a later switch, to follow the
    /// gain schedule further).
    pub fn ptc_controller_with(
        &self,
        switching: Switching,
    ) -> Result<PrescribedTime<AnyPlant, ScenarioItc, Box<dyn TimeScale>>> {
        self.ptc_on(self.kappa()?, switching)
    }

    /// The scenario's PTC in a sampled loop of period `period` with `delay` samples of delay:
    /// the spectral radius after its switch and along its gain schedule, the verdict, and the
    /// smallest `ε` with a spectral radius `≤ 1 − margin` (see
    /// [`crate::design::analyze_sampling`]). Needs time switching (`ptc.switching.epsilon`).
    pub fn analyze_sampling(
        &self,
        period: f64,
        delay: usize,
        margin: f64,
    ) -> Result<crate::design::SampledAnalysis> {
        let tau = self.spec.ptc.tau;
        let epsilon = self.switching.epsilon.ok_or_else(|| {
            Error::param(
                "ptc.switching.epsilon",
                "unset",
                "set: the sampled-loop analysis needs the time switch t0 + τ − ε",
            )
        })?;
        let kappa = self.kappa()?;
        let mut schedule = self.ptc_controller_with(Switching {
            epsilon: Some(1e-9 * tau),
            sigma: None,
        })?;
        let mut plant = self.plant.clone();
        crate::design::analyze_sampling(
            &mut plant,
            &mut schedule,
            |t| kappa.kappa_dot(t),
            self.goal(),
            self.ptc_t0(),
            tau,
            epsilon,
            period,
            delay,
            margin,
        )
    }

    /// The ITC or the PTC, as a trait object.
    pub fn controller(&self, kind: ControllerKind) -> Result<Box<dyn Simulated>> {
        Ok(match kind {
            ControllerKind::Itc => Box::new(self.itc_controller()?),
            ControllerKind::Ptc => Box::new(self.ptc_controller()?),
        })
    }

    /// The disturbance of the disturbed run whose seed is `seed` (random disturbances draw from
    /// it; the others ignore it).
    pub fn disturbance(&self, seed: u64) -> Result<Box<dyn Disturbance>> {
        Ok(match self.disturbance_typed(seed)? {
            TypedDisturbance::Noise(p) => Box::new(p),
            TypedDisturbance::Other(d) => d,
        })
    }

    /// [`Self::disturbance`] with the integrated noise kept as its concrete type, so that a
    /// simulation of it is monomorphised (its lookup inlined into the right-hand side).
    pub(crate) fn disturbance_typed(&self, seed: u64) -> Result<TypedDisturbance> {
        let n = self.dof();
        let (t0, t_end) = (self.spec.simulation.t0, self.spec.simulation.t_end);
        let other = |d: Box<dyn Disturbance>| Ok(TypedDisturbance::Other(d));
        match &self.disturbance {
            DisturbanceSource::None => other(Box::new(NoDisturbance { n })),
            DisturbanceSource::Noise {
                model,
                sigma,
                sample_period,
            } => Ok(TypedDisturbance::Noise(
                disturbance::integrated_noise(*model, n, *sigma, *sample_period, t0, t_end, seed)
                    .within("disturbance")?,
            )),
            DisturbanceSource::Constant(c) => other(Box::new(c.clone())),
            DisturbanceSource::Sinusoid(s) => other(Box::new(s.clone())),
            DisturbanceSource::Table(t) => other(Box::new(t.clone())),
        }
    }

    /// The sampled loop of the run with seed `seed` (its noise and jitter draw from it), if the
    /// scenario has a `[sampling]` section.
    #[must_use]
    pub fn sampling(&self, seed: u64) -> Option<Sampling> {
        self.spec.sampling.as_ref().map(|s| sampling_of(s, seed))
    }

    /// No disturbance (the nominal cases).
    #[must_use]
    pub fn no_disturbance(&self) -> NoDisturbance {
        NoDisturbance { n: self.dof() }
    }

    /// Runs the scenario's study: its cases and Monte Carlo runs, in parallel on the current
    /// rayon pool (see [`crate::study::run`]).
    pub fn run(&self) -> Result<crate::study::StudyResult> {
        crate::study::run(self, &crate::study::StudyOptions::default())
    }
}

/// The library's sampled loop for a scenario's `[sampling]`.
fn sampling_of(s: &SamplingSpec, seed: u64) -> Sampling {
    Sampling {
        period: s.period,
        delay: s.delay,
        resolution: s.resolution.clone(),
        velocity: match s.velocity {
            VelocitySpec::Measured => VelocitySource::Measured,
            VelocitySpec::Difference => VelocitySource::BackwardDifference { filter: s.filter },
        },
        position_noise: s.position_noise,
        velocity_noise: s.velocity_noise,
        jitter: s.jitter,
        seed,
    }
}

/// Builds a plant model.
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
            let model = load_urdf(file, base).map_err(|e| e.within("file"))?;
            let mut model = if lock.is_empty() {
                model
            } else {
                let l: Vec<(&str, f64)> =
                    lock.iter().map(|l| (l.joint.as_str(), l.value)).collect();
                model.lock_joints(&l).within("lock")?
            };
            if let Some(j) = model.joints().find(|j| j.mimic.is_some()) {
                return Err(Error::param(
                    "lock",
                    format!("joint `{}` (it mimics `{}`) not locked", j.name, j.mimic.as_deref().unwrap_or("")),
                    "every moving joint with a URDF <mimic> locked: the model would treat it as an independent joint",
                ));
            }
            if let Some(g) = gravity {
                crate::error::check_all_finite("gravity", g)?;
                // in bounds: `gravity` is a `[f64; 3]`
                model.set_gravity(Vector3::new(g[0], g[1], g[2]));
            }
            AnyPlant::Robot(Box::new(Robot::new(model)))
        }
    })
}

/// Loads `builtin:NAME` (see [`RobotModel::builtin`]) or a URDF file, relative paths against
/// `base`.
pub fn load_urdf(file: &str, base: &Path) -> Result<RobotModel> {
    if let Some(name) = file.strip_prefix("builtin:") {
        return RobotModel::builtin(name);
    }
    let path = base.join(file);
    let text = crate::error::read_input_file(&path)?;
    RobotModel::from_urdf_str(&text).map_err(|e| Error::In {
        section: format!("URDF file {}", path.display()),
        error: Box::new(e),
    })
}

/// The ITC terms for the nominal model.
fn build_itc(sc: &Scenario, model: &AnyPlant) -> Result<ScenarioItc> {
    let s = &sc.itc;
    let n = model.dof();
    let p = s.p.matrix("p", n)?;
    let d = s.d.matrix("d", n)?;
    if s.goal.len() != n {
        return Err(Error::dim("goal", n, s.goal.len()));
    }
    // the control laws name their parameters as the paper does (`P`, `D`, `q_d`); the file's
    // keys are `p`, `d` and `goal`
    let file_names = |e: Error| e.renamed(&[("P", "p"), ("D", "d"), ("q_d", "goal")]);
    let base = match s.kind {
        ItcKind::PdGravity => BaseItc::Pd(PdGravity::new(p, d, &s.goal, true).map_err(file_names)?),
        ItcKind::Pd => BaseItc::Pd(PdGravity::new(p, d, &s.goal, false).map_err(file_names)?),
        ItcKind::ComputedTorque => {
            BaseItc::ComputedTorque(ComputedTorque::new(p, d, &s.goal).map_err(file_names)?)
        }
    };
    let mut from_urdf = match (&s.joint_limits_from_urdf, model) {
        (None, _) => Vec::new(),
        (Some(l), AnyPlant::Robot(r)) => {
            check_positive("joint_limits_from_urdf.rho", l.rho)?;
            check_positive("joint_limits_from_urdf.eta", l.eta)?;
            JointLimits::urdf_limits(r.model(), l.rho, l.eta)
        }
        (Some(_), _) => {
            return Err(Error::param(
                "joint_limits_from_urdf",
                "set",
                "unset unless [plant] (or [nominal]) is a URDF model",
            ))
        }
    };
    let limits = if !s.joint_limits.is_empty() || !from_urdf.is_empty() {
        let mut v = Vec::new();
        for (k, l) in s.joint_limits.iter().enumerate() {
            if l.joint == 0 || l.joint > n {
                return Err(Error::param(
                    format!("joint_limits[{k}].joint"),
                    l.joint,
                    format!("a joint number in 1..={n}"),
                ));
            }
            // no underflow: `l.joint >= 1` (checked just above)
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
        Some(
            JointLimits::new(n, v).map_err(|e| match s.joint_limits_from_urdf {
                Some(_) if s.joint_limits.is_empty() => e.within("joint_limits_from_urdf"),
                _ => e,
            })?,
        )
    } else {
        None
    };
    let avoidance = build_avoidance(sc, model)?;
    Ok(ScenarioItc {
        base,
        limits,
        avoidance,
    })
}

/// `[x, y, z]`, or `[x, y]` with `z = 0`.
fn vec3(field: &str, v: &[f64]) -> Result<[f64; 3]> {
    match v {
        [x, y] => Ok([*x, *y, 0.0]),
        [x, y, z] => Ok([*x, *y, *z]),
        _ => Err(Error::param(
            field,
            format!("{v:?}"),
            "3 coordinates [x, y, z], or 2 ([x, y], z = 0)",
        )),
    }
}

/// The obstacle-avoidance term, or `None` without obstacles; checks that the goal is outside
/// every obstacle's influence.
fn build_avoidance(sc: &Scenario, model: &AnyPlant) -> Result<Option<ObstacleAvoidance>> {
    let s = &sc.itc;
    if s.obstacles.is_empty() {
        if !s.link_segments.is_empty() {
            return Err(Error::param(
                "link_segments",
                format!("{} segments", s.link_segments.len()),
                "empty unless there are `obstacles` for them to avoid",
            ));
        }
        return Ok(None);
    }
    let mut segments = Vec::new();
    for (j, l) in s.link_segments.iter().enumerate() {
        let link = link_by_name(model, &format!("link_segments[{j}].link"), &l.link)?;
        let a = vec3(&format!("link_segments[{j}].from"), &l.from)?;
        let b = match &l.to {
            Some(t) => vec3(&format!("link_segments[{j}].to"), t)?,
            None => a,
        };
        segments.push(LinkSegment::new(link, a, b, l.radius));
    }
    let mut obstacles = Vec::new();
    for (k, o) in s.obstacles.iter().enumerate() {
        let f = |x: &str| format!("obstacles[{k}].{x}");
        let shape = match o.shape {
            ShapeKind::Sphere => "sphere",
            ShapeKind::Capsule => "capsule",
        };
        let get = |name: &str, v: &Option<Vec<f64>>| -> Result<[f64; 3]> {
            match v {
                Some(v) => vec3(&f(name), v),
                None => Err(Error::param(
                    f(name),
                    "absent",
                    format!("given: a {shape} needs it"),
                )),
            }
        };
        let mut ob = match o.shape {
            ShapeKind::Sphere => {
                if o.a.is_some() || o.b.is_some() {
                    return Err(Error::param(
                        f("shape"),
                        "\"sphere\"",
                        "\"capsule\" for an obstacle with `a` and `b` (a sphere has a `center`)",
                    ));
                }
                Obstacle::sphere(get("center", &o.center)?, o.radius, o.influence, o.gain)
            }
            ShapeKind::Capsule => {
                if o.center.is_some() {
                    return Err(Error::param(
                        f("shape"),
                        "\"capsule\"",
                        "\"sphere\" for an obstacle with a `center` (a capsule has `a` and `b`)",
                    ));
                }
                Obstacle::capsule(
                    get("a", &o.a)?,
                    get("b", &o.b)?,
                    o.radius,
                    o.influence,
                    o.gain,
                )
            }
        };
        for (i, name) in o.links.iter().enumerate() {
            ob.links
                .push(link_by_name(model, &f(&format!("links[{i}]")), name)?);
        }
        obstacles.push(ob);
    }
    // the term calls a segment's ends `a` and `b`; the file, `from` and `to`
    let names: Vec<(String, String)> = (0..s.link_segments.len())
        .flat_map(|j| {
            // in bounds: `j < link_segments.len()` (the range)
            let end = if s.link_segments[j].to.is_some() {
                "to"
            } else {
                "from"
            };
            [
                (
                    format!("segments[{j}].a"),
                    format!("link_segments[{j}].from"),
                ),
                (
                    format!("segments[{j}].b"),
                    format!("link_segments[{j}].{end}"),
                ),
                (format!("segments[{j}]"), format!("link_segments[{j}]")),
            ]
        })
        .collect();
    let names: Vec<(&str, &str)> = names
        .iter()
        .map(|(a, b)| (a.as_str(), b.as_str()))
        .collect();
    let mut av =
        ObstacleAvoidance::new(model, obstacles, segments).map_err(|e| e.renamed(&names))?;
    let mut m = model.clone();
    av.check_goal(&mut m, &s.goal)?;
    Ok(Some(av))
}

/// The end-effector link and point of a scenario with obstacles.
fn end_effector(s: &ItcSpec, model: &AnyPlant) -> Result<(usize, Vector3<f64>)> {
    match &s.end_effector {
        Some(e) => {
            let link = link_by_name(model, "end_effector.link", &e.link)?;
            let p = if e.point.is_empty() {
                [0.0; 3]
            } else {
                vec3("end_effector.point", &e.point)?
            };
            Ok((link, Vector3::from(p)))
        }
        None => model.end_effector_point().ok_or_else(|| {
            Error::param(
                "end_effector",
                "absent",
                "given: the model has no links to take the tool point from",
            )
        }),
    }
}

/// The simulation options, with `t0 + τ − ε` and `t0 + τ` on the output grid.
fn sim_options(sc: &Scenario) -> Result<SimOptions> {
    let s = &sc.simulation;
    let method = match s.method {
        MethodSpec::Auto => Method::Auto,
        MethodSpec::Dopri5 => Method::Dopri5,
        MethodSpec::Rodas4 => Method::Rodas4,
        MethodSpec::Exprb32 => Method::Exprb32,
        MethodSpec::Exprb2 => Method::Exprb2,
        MethodSpec::Rk4 => Method::Rk4 {
            h: s.h.ok_or_else(|| {
                Error::param(
                    "h",
                    "absent",
                    "the fixed step (s), required with method = \"rk4\"",
                )
            })?,
        },
    };
    let t0p = sc.ptc_t0();
    let mut extra = vec![t0p + sc.ptc.tau];
    if let Some(e) = sc.ptc.switching.epsilon {
        extra.push(t0p + sc.ptc.tau - e);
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
        max_steps: s.max_steps,
        max_wall_seconds: s.max_wall_seconds,
        extra_outputs: extra,
        ..SimOptions::default()
    };
    o.validate()?;
    Ok(o)
}

fn build_disturbance(sc: &Scenario, n: usize) -> Result<DisturbanceSource> {
    Ok(match &sc.disturbance {
        DisturbanceSpec::None => DisturbanceSource::None,
        DisturbanceSpec::IntegratedNoise {
            sigma,
            sample_period,
        } => DisturbanceSource::Noise {
            model: NoiseModel::SampledIntegrated,
            sigma: *sigma,
            sample_period: *sample_period,
        },
        DisturbanceSpec::Wiener {
            sigma,
            sample_period,
        } => DisturbanceSource::Noise {
            model: NoiseModel::Wiener,
            sigma: *sigma,
            sample_period: *sample_period,
        },
        DisturbanceSpec::Constant { value } => {
            if value.len() != n {
                return Err(Error::dim("value", n, value.len()));
            }
            DisturbanceSource::Constant(Constant::new(value.clone())?)
        }
        DisturbanceSpec::Sinusoid {
            amplitude,
            omega,
            phase,
        } => {
            if amplitude.len() != n {
                return Err(Error::dim("amplitude", n, amplitude.len()));
            }
            let phase = if phase.is_empty() {
                vec![0.0; n]
            } else {
                phase.clone()
            };
            DisturbanceSource::Sinusoid(Sinusoid::new(amplitude.clone(), omega.clone(), phase)?)
        }
        DisturbanceSpec::Csv { file } => {
            let path = sc.base_dir.join(file);
            let text = crate::error::read_input_file(&path)?;
            DisturbanceSource::Table(PiecewiseLinear::from_csv(&text, n).map_err(|e| {
                Error::In {
                    section: format!("disturbance file {}", path.display()),
                    error: Box::new(e),
                }
            })?)
        }
    })
}

/// Eq. 37 is zero only within `[q_min + ρ, q_max − ρ]` and singular at the limits: the goal must
/// be where the potential vanishes (else it is no equilibrium), the initial position strictly
/// inside the limits.
fn check_joint_limits(l: &JointLimits, spec: &Scenario) -> Result<()> {
    for lim in l.limits() {
        let j = lim.joint;
        let (lo, hi) = (lim.q_min + lim.rho, lim.q_max - lim.rho);
        if let Some(&g) = spec.itc.goal.get(j) {
            if !(g >= lo && g <= hi) {
                return Err(Error::param(
                    format!("itc.goal[{j}]"),
                    g,
                    format!(
                        "within the joint limits of joint {} less their influence distance, \
                         [q_min + rho, q_max − rho] = [{lo}, {hi}]: eq. 37's potential vanishes \
                         only there, so elsewhere the goal is not an equilibrium",
                        j + 1
                    ),
                ));
            }
        }
        if let Some(&q) = spec.initial.q.get(j) {
            if !(q > lim.q_min && q < lim.q_max) {
                return Err(Error::param(
                    format!("initial.q[{j}]"),
                    q,
                    format!(
                        "strictly inside the joint limits of joint {}, ({}, {}): eq. 37 is \
                         singular at and beyond them",
                        j + 1,
                        lim.q_min,
                        lim.q_max
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// At least one case, each controller once.
fn check_cases(spec: &Scenario) -> Result<()> {
    let c = &spec.cases;
    if c.controllers.is_empty() {
        return Err(Error::param(
            "cases.controllers",
            "[]",
            "at least one of \"itc\", \"ptc\"",
        ));
    }
    for (k, a) in c.controllers.iter().enumerate() {
        // in bounds: `k < controllers.len()` by the enumerate
        if c.controllers[..k].contains(a) {
            return Err(Error::param(
                "cases.controllers",
                format!(
                    "{:?}",
                    c.controllers.iter().map(|c| c.name()).collect::<Vec<_>>()
                ),
                format!("each controller at most once (\"{a}\" is listed twice)"),
            ));
        }
    }
    if !c.nominal && !c.disturbed {
        return Err(Error::param(
            "cases",
            "nominal = false, disturbed = false",
            "at least one of `nominal`, `disturbed` true: there is nothing to run",
        ));
    }
    Ok(())
}

/// The PTC starts inside the simulated interval.
fn check_times(spec: &Scenario) -> Result<()> {
    let (t0, t_end) = (spec.simulation.t0, spec.simulation.t_end);
    if let Some(p) = spec.ptc.t0 {
        if !(p >= t0 && p < t_end) {
            return Err(Error::param(
                "ptc.t0",
                p,
                format!(
                    "in the simulated interval [simulation.t0, simulation.t_end) = [{t0}, {t_end})"
                ),
            ));
        }
    }
    Ok(())
}

/// A PTC without switching (no `ε`, and no `σ` or `σ = 0`) integrates eq. 19 into its
/// singularity at `t0 + τ`: refused unless the simulation ends before `t0 + τ`.
fn check_switching(spec: &Scenario) -> Result<()> {
    if !spec.cases.controllers.contains(&ControllerKind::Ptc) {
        return Ok(());
    }
    let sw = &spec.ptc.switching;
    let none = sw.epsilon.is_none() && sw.sigma.is_none_or(|s| s == 0.0);
    let t_tau = spec.ptc_t0() + spec.ptc.tau;
    if none && spec.simulation.t_end >= t_tau {
        return Err(Error::param(
            "ptc.switching",
            match sw.sigma {
                Some(_) => "sigma = 0 alone",
                None => "absent",
            },
            format!(
                "an `epsilon` in (0, tau) or a `sigma` > 0: without switching the PTC's gains grow \
                 without bound towards t0 + tau = {t_tau} s (eq. 19 is singular there), which the \
                 simulation (t_end = {} s) would reach; or end the simulation before t0 + tau",
                spec.simulation.t_end
            ),
        ));
    }
    Ok(())
}

/// The simulated span and the PTC's `τ`, `ε`, `σ`, checked before anything is derived from them
/// (the output instants `t0 + τ − ε`, `t0 + τ`; the map `κ`), so that an error names the field
/// the file holds.
fn check_span_and_tau(spec: &Scenario) -> Result<()> {
    let s = &spec.simulation;
    check_finite("simulation.t0", s.t0)?;
    check_finite("simulation.t_end", s.t_end)?;
    if s.t_end <= s.t0 {
        return Err(Error::param(
            "simulation.t_end",
            s.t_end,
            format!("> simulation.t0 = {}", s.t0),
        ));
    }
    check_positive("ptc.tau", spec.ptc.tau)?;
    if let Some(e) = spec.ptc.switching.epsilon {
        check_finite("ptc.switching.epsilon", e)?;
    }
    if let Some(x) = spec.ptc.switching.sigma {
        check_finite("ptc.switching.sigma", x)?;
    }
    Ok(())
}

/// The full-output trajectories of a study fit in [`MAX_STUDY_OUTPUT_VALUES`].
fn check_memory(spec: &Scenario, options: &SimOptions, n: usize) -> Result<()> {
    let c = &spec.cases;
    let disturbed_full = if !c.disturbed {
        0
    } else if spec.disturbance_is_random() {
        spec.monte_carlo
            .figure_runs
            .clamp(1, spec.monte_carlo.runs.max(1))
    } else {
        1
    };
    // saturating: `monte_carlo.runs` and `figure_runs` are not yet checked against
    // `MAX_RUNS` here; a saturated count is far above the limit anyway
    let runs = c
        .controllers
        .len()
        .saturating_mul(usize::from(c.nominal).saturating_add(disturbed_full));
    let points = (options.t_end - options.t0) / options.output_dt + 1.0;
    let values = runs as f64 * points * (1 + 4 * n) as f64;
    if values > MAX_STUDY_OUTPUT_VALUES {
        return Err(Error::param(
            "monte_carlo.figure_runs",
            spec.monte_carlo.figure_runs,
            format!(
                "small enough that the {runs} full-output runs of {points:.0} output instants \
                 fit in {MAX_STUDY_OUTPUT_VALUES:e} values (fewer `figure_runs`, or a larger \
                 simulation.output_dt)"
            ),
        ));
    }
    Ok(())
}

/// The name becomes a directory name (`ptc-out/NAME`): a plain name that cannot leave it.
fn check_name(name: &str) -> Result<()> {
    let ok = !name.is_empty()
        && name.len() <= 100
        && !name.starts_with('.')
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.' | '+'));
    if !ok {
        return Err(Error::param(
            "name",
            format!("{name:?}"),
            "a plain name of 1 to 100 ASCII letters, digits, `-`, `_`, `+` and `.`, not \
             starting with `.` (it names the output directory ptc-out/NAME, and so cannot \
             hold a path)",
        ));
    }
    Ok(())
}

/// A scenario's disturbance: the integrated noise as its concrete type, any other as a trait
/// object ([`BuiltScenario::disturbance_typed`]).
pub(crate) enum TypedDisturbance {
    /// `integrated_noise`'s piecewise-linear table.
    Noise(PiecewiseLinear),
    /// Any other disturbance.
    Other(Box<dyn Disturbance>),
}
