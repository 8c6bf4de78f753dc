//! Fig. 2 of the paper from a study.

use crate::{fig2, Fig2Case, Figure};
use ptc::scenario::{BuiltScenario, ControllerKind};
use ptc::study::StudyResult;

/// Fig. 2 of the paper for a study of a scenario: `q`, `q̇`, `u` of the first two joints (in deg,
/// deg/s, N·m) of the nominal cases and of the first `monte_carlo.figure_runs` disturbed runs,
/// with markers at the switching time and at `t0 + τ`. Scenarios with one joint draw nothing.
#[must_use]
pub fn study_fig2(built: &BuiltScenario, result: &StudyResult) -> Figure {
    let sc = built.spec();
    let keep = sc.monte_carlo.figure_runs;
    let mut fc = Vec::new();
    for c in &result.cases {
        if c.case.index.is_some_and(|i| i >= keep) {
            continue;
        }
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
    let mut fig = fig2(&fc, built.t_tau(), result.summary.t_switch);
    fig.title = Some(format!("{}: ITC vs PTC (τ = {} s)", sc.name, sc.ptc.tau));
    fig
}
