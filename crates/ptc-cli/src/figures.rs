//! The figures a run writes.

use crate::run::lock;
use anyhow::Result;
use ptc::scenario::BuiltScenario;
use ptc::study::{Case, CaseRun, StudyResult};
use std::path::Path;
use std::sync::Mutex;

/// Fig. 2 of the paper for a two-joint scenario: `figure.png` and `figure.svg` in `out`.
pub fn write_fig2(built: &BuiltScenario, result: &StudyResult, out: &Path) -> Result<()> {
    let fig = ptc_plot::figures::study_fig2(built, result);
    ptc_plot::render(&fig, &out.join("figure.png"), &out.join("figure.svg"))
}

/// Fig. 2 drawn while the study runs: the cases it draws are kept as they finish
/// ([`Self::add`], from the worker threads), and the figure is written by the thread that
/// brings the last of them, while the other runs go on. The same figure as [`write_fig2`]'s
/// after the study, byte for byte (the same cases in case order, the same switching time).
pub struct EarlyFig2<'a> {
    built: &'a BuiltScenario,
    out: &'a Path,
    /// The cases the figure draws, in case order.
    wanted: Vec<Case>,
    state: Mutex<EarlyState>,
}

struct EarlyState {
    /// The finished cases of `wanted`, at their positions.
    got: Vec<Option<CaseRun>>,
    missing: usize,
    /// The figure's outcome, once written (or tried).
    written: Option<Result<()>>,
}

impl<'a> EarlyFig2<'a> {
    /// For the study of `built` writing into `out`.
    pub fn new(built: &'a BuiltScenario, out: &'a Path) -> Self {
        let wanted: Vec<Case> = ptc::study::cases(built)
            .into_iter()
            .filter(|c| ptc_plot::figures::study_fig2_draws(built, c))
            .collect();
        let state = Mutex::new(EarlyState {
            got: vec![None; wanted.len()],
            missing: wanted.len(),
            written: None,
        });
        Self {
            built,
            out,
            wanted,
            state,
        }
    }

    /// Keeps `run` if the figure draws it; writes the figure once every case it draws is in.
    pub fn add(&self, run: &CaseRun) {
        let Some(k) = self.wanted.iter().position(|c| *c == run.case) else {
            return;
        };
        let cases = {
            let mut s = lock(&self.state);
            if s.got[k].is_some() {
                return;
            }
            s.got[k] = Some(run.clone());
            s.missing -= 1;
            if s.missing > 0 {
                return;
            }
            s.got
                .iter_mut()
                .filter_map(Option::take)
                .collect::<Vec<_>>()
        };
        let t_switch = ptc::study::switch_time(self.built, &cases);
        let fig = ptc_plot::figures::study_fig2_of(self.built, &cases, t_switch);
        let r = ptc_plot::render(
            &fig,
            &self.out.join("figure.png"),
            &self.out.join("figure.svg"),
        );
        lock(&self.state).written = Some(r);
    }

    /// The figure's outcome: `None` if it was not written (not every case it draws finished).
    pub fn take(&self) -> Option<Result<()>> {
        lock(&self.state).written.take()
    }
}
