//! The figures a run writes.

use crate::plot::{self, Fig2Case};
use anyhow::Result;
use ptc::scenario::{BuiltScenario, ControllerKind};
use ptc::study::StudyResult;
use std::path::Path;

/// Fig. 2 of the paper for a two-joint scenario: `figure.png` and `figure.svg` in `out`, with the
/// nominal cases and the first `monte_carlo.figure_runs` disturbed runs. Scenarios with other
/// numbers of joints plot their first two joints.
pub fn write_fig2(built: &BuiltScenario, result: &StudyResult, out: &Path) -> Result<()> {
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
    let mut fig = plot::fig2(&fc, built.t_tau(), result.summary.t_switch);
    fig.title = Some(format!("{}: ITC vs PTC (τ = {} s)", sc.name, sc.ptc.tau));
    plot::render(&fig, &out.join("figure.png"), &out.join("figure.svg"))
}
