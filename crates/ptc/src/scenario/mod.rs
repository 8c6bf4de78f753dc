//! Scenarios: every parameter of a run in one value, read from and written to TOML, and built
//! once into the objects a study runs.
//!
//! ```
//! # fn main() -> ptc::Result<()> {
//! let built = ptc::scenario::Scenario::builtin("paper-fig2")?.build()?;
//! let result = built.run()?;
//! let ptc = result.summary.case("ptc-nominal").unwrap();
//! println!("PTC error at τ: {:e} rad", ptc.error_at_tau.unwrap());
//! assert!(ptc.error_at_tau.unwrap() < 1e-8);
//! # Ok(())
//! # }
//! ```
//!
//! [`Scenario`] is plain data (the schema of [`schema`], serde): change any field, then
//! [`Scenario::build`] validates everything once, with [`Error`]s naming the field
//! (`ptc.switching.epsilon`, `itc.obstacles[0].radius`, ...), and returns a [`BuiltScenario`]: the
//! true plant and the nominal model (a URDF parsed once, its rigid-body model shared), the ITC, the
//! time-scale function, the controllers and a disturbance per seed. [`crate::study`] runs its cases.

mod build;
pub mod schema;
pub mod sweep;

pub(crate) use build::TypedDisturbance;
pub use build::{load_urdf, BuiltScenario, ScenarioItc, MAX_RUNS, MAX_STUDY_OUTPUT_VALUES};
pub use schema::*;
pub use sweep::{SweepPoint, SweepSpec};

use crate::error::{Error, Result};
use std::path::Path;

/// The built-in scenarios: name and TOML text.
pub const BUILTIN: &[(&str, &str)] = &[
    (
        "paper-fig2",
        include_str!("../../../../scenarios/paper-fig2.toml"),
    ),
    (
        "planar-obstacle",
        include_str!("../../../../scenarios/planar-obstacle.toml"),
    ),
    (
        "panda-obstacle",
        include_str!("../../../../scenarios/panda-obstacle.toml"),
    ),
    (
        "textbook-fl",
        include_str!("../../../../scenarios/textbook-fl.toml"),
    ),
];

/// The names of the built-in scenarios.
#[must_use]
pub fn builtin_names() -> Vec<&'static str> {
    BUILTIN.iter().map(|(n, _)| *n).collect()
}

/// The TOML text of a built-in scenario.
pub fn builtin_text(name: &str) -> Result<&'static str> {
    BUILTIN
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, t)| *t)
        .ok_or_else(|| {
            Error::param(
                "scenario",
                format!("\"{name}\""),
                format!(
                    "one of the built-in scenarios: {}",
                    builtin_names().join(", ")
                ),
            )
        })
}

impl Scenario {
    /// Parses a scenario from TOML text. Relative file paths in it (a URDF, a disturbance CSV)
    /// are resolved against the current directory; set [`Scenario::base_dir`] to change that.
    /// Errors name the field (e.g. `simulation.t_end`) and say what was expected; the ranges and
    /// the consistency of the parts are checked by [`Scenario::build`].
    pub fn from_toml_str(text: &str) -> Result<Self> {
        let de = toml::Deserializer::new(text);
        let s: Scenario = serde_path_to_error::deserialize(de).map_err(|e| {
            let field = e.path().to_string();
            Error::Parse {
                field: if field == "." { String::new() } else { field },
                message: e.into_inner().to_string().trim_end().to_string(),
            }
        })?;
        Ok(s)
    }

    /// Reads a scenario file; relative paths in it are resolved against the file's directory.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let text = crate::error::read_input_file(path)?;
        let mut s = Self::from_toml_str(&text)?;
        s.base_dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        Ok(s)
    }

    /// A built-in scenario by name (see [`builtin_names`]).
    pub fn builtin(name: &str) -> Result<Self> {
        Self::from_toml_str(builtin_text(name)?)
    }

    /// The scenario as TOML text, which [`Scenario::from_toml_str`] reads back to an equal value.
    pub fn to_toml(&self) -> Result<String> {
        toml::to_string(self)
            .map_err(|e| Error::Data(format!("cannot write the scenario as TOML: {e}")))
    }

    /// The PTC's start time: `ptc.t0`, or the simulation's `t0`.
    #[must_use]
    pub fn ptc_t0(&self) -> f64 {
        self.ptc.t0.unwrap_or(self.simulation.t0)
    }

    /// Whether the disturbance is random (seeded), so that the disturbed case is a Monte Carlo
    /// study.
    #[must_use]
    pub fn disturbance_is_random(&self) -> bool {
        matches!(
            self.disturbance,
            DisturbanceSpec::IntegratedNoise { .. } | DisturbanceSpec::Wiener { .. }
        )
    }

    /// This scenario with the PTC designed by Algorithm 1 (`[ptc]` replaced by the report's `τ`,
    /// time-scale function, `ε` and `σ`; the name gets `-designed`), with relative file paths
    /// made absolute so that it can be written anywhere.
    #[must_use]
    pub fn with_designed_ptc(&self, r: &crate::design::DesignReport) -> Scenario {
        let sc = self;
        let mut d = sc.clone();
        d.name = format!("{}-designed", sc.name.trim_end_matches("-designed"));
        d.description = format!(
            "{} [PTC designed by Algorithm 1 ({}); ε = {} s{}]",
            sc.description,
            match r.branch {
                crate::design::Branch::Exponential => "eq. A-7",
                crate::design::Branch::FamilySearch => "family search",
            },
            r.epsilon,
            r.sigma.map_or(String::new(), |s| format!(", σ = {s}"))
        );
        d.ptc.tau = r.tau;
        d.ptc.mapping = r.mapping.clone();
        d.ptc.scale_to_k1 = false;
        d.ptc.switching.epsilon = Some(r.epsilon);
        d.ptc.switching.sigma = r.sigma;
        let abs = |f: &mut String| {
            if !f.starts_with("builtin:") && Path::new(f.as_str()).is_relative() {
                *f = sc.base_dir.join(&*f).display().to_string();
            }
        };
        for p in std::iter::once(&mut d.plant).chain(d.nominal.as_mut()) {
            if let PlantSpec::Urdf { file, .. } = p {
                abs(file);
            }
        }
        if let DisturbanceSpec::Csv { file } = &mut d.disturbance {
            abs(file);
        }
        d
    }

    /// Validates every part once and builds them (see [`BuiltScenario`]).
    ///
    /// A scenario whose PTC has no switching rule (no `ptc.switching.epsilon`, and no
    /// `sigma` or `sigma = 0`) is refused, naming `ptc.switching`, unless the simulation ends
    /// before `t0 + τ`: eq. 19's gains grow without bound towards `t0 + τ`.
    pub fn build(&self) -> Result<BuiltScenario> {
        BuiltScenario::new(self.clone(), true)
    }

    /// [`Scenario::build`] without requiring a switching rule: for the PTC design of
    /// [`crate::design`], which chooses `ε` and `σ` itself.
    pub fn build_for_design(&self) -> Result<BuiltScenario> {
        BuiltScenario::new(self.clone(), false)
    }
}
