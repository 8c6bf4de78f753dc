//! Theorem 3 on a scenario: the PTC predicted from one nominal ITC run, compared with the PTC
//! simulated directly on the nominal model (what `ptc assess` reports).

use crate::design::{assess, Assessment, Comparison, DESIGN_TOLERANCES};
use crate::error::{Error, Result};
use crate::scenario::BuiltScenario;
use crate::sim::{simulate, Solution, Status};

/// The assessment of a scenario's PTC ([`assess_scenario`]).
#[derive(Debug, Clone)]
pub struct ScenarioAssessment {
    /// The PTC predicted from one nominal ITC run (Theorem 3), up to the switching time.
    pub assessment: Assessment,
    /// The PTC simulated directly on the nominal model with [`DESIGN_TOLERANCES`].
    pub simulation: Solution,
    /// The prediction against the simulation on their common samples.
    pub comparison: Comparison,
}

/// Simulates the scenario's PTC on its nominal model (design tolerances, no disturbance),
/// predicts it from one nominal ITC run on the same output instants (Theorem 3, with the torque
/// bound of the Remark after it) and compares the two.
///
/// Errors: the PTC starting after the simulation (`ptc.t0` ≠ `simulation.t0`), a failed
/// direct simulation, or a failed assessment.
pub fn assess_scenario(built: &BuiltScenario) -> Result<ScenarioAssessment> {
    let sc = built.spec();
    let t0 = built.ptc_t0();
    if t0 != sc.simulation.t0 {
        return Err(Error::param(
            "ptc.t0",
            t0,
            format!(
                "the simulation's t0 = {} s: Theorem 3 maps the initial state at t0",
                sc.simulation.t0
            ),
        ));
    }
    let model = built.nominal().clone();
    let mut opts = built.sim_options().clone();
    opts.tol = DESIGN_TOLERANCES;
    let mut plant = model.clone();
    let mut ptc = built.ptc_controller()?;
    let simulation = simulate(
        &mut plant,
        &mut ptc,
        &built.no_disturbance(),
        built.q0(),
        built.dq0(),
        &opts,
    )?;
    if let Status::Failed(failure) = &simulation.status {
        return Err(Error::Simulation {
            context: Some("the direct PTC simulation".into()),
            failure: failure.clone(),
        });
    }
    let grid: Vec<f64> = simulation
        .trajectory
        .t
        .iter()
        .copied()
        .filter(|&s| s >= t0)
        .collect();
    let kappa = built.kappa()?;
    let mut itc = built.itc().clone();
    let assessment = assess(
        &model,
        &mut itc,
        kappa.as_ref(),
        t0,
        built.switching(),
        built.q0(),
        built.dq0(),
        &grid,
        DESIGN_TOLERANCES,
    )?;
    let comparison = assessment.compare(&simulation.trajectory);
    Ok(ScenarioAssessment {
        assessment,
        simulation,
        comparison,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Scenario;

    #[test]
    fn paper_fig2_prediction_matches_the_direct_simulation() {
        let built = Scenario::builtin("paper-fig2").unwrap().build().unwrap();
        let r = assess_scenario(&built).unwrap();
        assert!(r.comparison.samples > 100);
        assert!(r.comparison.max_q_error < 1e-4, "{:?}", r.comparison);
        let ts = r.assessment.t_switch.unwrap();
        assert!((ts - 19.0).abs() < 1e-9, "{ts}");
        assert_eq!(r.simulation.t_switch, Some(ts));
        assert!(r.assessment.bound_peak >= r.assessment.peak.value);
    }

    #[test]
    fn a_late_ptc_start_is_refused_naming_the_field() {
        let mut sc = Scenario::builtin("paper-fig2").unwrap();
        sc.ptc.t0 = Some(1.0);
        let e = assess_scenario(&sc.build().unwrap()).unwrap_err();
        assert_eq!(e.field(), Some("ptc.t0"));
    }
}
