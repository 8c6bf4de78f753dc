//! Fig. 2 of the paper from a study.

use crate::{fig2, Fig2Case, Figure};
use ptc::scenario::{BuiltScenario, ControllerKind};
use ptc::study::{Case, CaseRun, StudyResult};

/// Fig. 2 of the paper for a study of a scenario: `q`, `q̇`, `u` of the first two joints (in deg,
/// deg/s, N·m) of the nominal cases and of the first `monte_carlo.figure_runs` disturbed runs,
/// with markers at the switching time and at `t0 + τ`. Scenarios with one joint draw nothing.
#[must_use]
pub fn study_fig2(built: &BuiltScenario, result: &StudyResult) -> Figure {
    study_fig2_of(built, &result.cases, result.summary.t_switch)
}

/// Whether [`study_fig2`] draws `case`: a nominal case, or a disturbed run among the first
/// `monte_carlo.figure_runs`.
#[must_use]
pub fn study_fig2_draws(built: &BuiltScenario, case: &Case) -> bool {
    case.index
        .is_none_or(|i| i < built.spec().monte_carlo.figure_runs)
}

/// [`study_fig2`] from the cases it draws among `cases` (in case order) and the study's
/// switching time ([`ptc::study::switch_time`]): the same figure, drawn before the study's other
/// runs have finished.
#[must_use]
pub fn study_fig2_of(built: &BuiltScenario, cases: &[CaseRun], t_switch: Option<f64>) -> Figure {
    let sc = built.spec();
    let mut fc = Vec::new();
    for c in cases.iter().filter(|c| study_fig2_draws(built, &c.case)) {
        let tr = &c.solution.trajectory;
        let n = tr.n;
        if n < 2 {
            continue;
        }
        let pick = |v: &[f64], k: usize| [v[k * n], v[k * n + 1]];
        fc.push(Fig2Case {
            controller_is_ptc: c.case.controller == ControllerKind::Ptc,
            disturbed: c.case.disturbed,
            t: tr.t.clone(),
            q: (0..tr.len()).map(|k| pick(&tr.q, k)).collect(),
            dq: (0..tr.len()).map(|k| pick(&tr.qd, k)).collect(),
            u: (0..tr.len()).map(|k| pick(&tr.u, k)).collect(),
        });
    }
    let mut fig = fig2(&fc, built.t_tau(), t_switch);
    fig.title = Some(format!("{}: ITC vs PTC (τ = {} s)", sc.name, sc.ptc.tau));
    fig
}
