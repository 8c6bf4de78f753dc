//! The figures a run writes.

use anyhow::Result;
use ptc::scenario::BuiltScenario;
use ptc::study::StudyResult;
use std::path::Path;

/// Fig. 2 of the paper for a two-joint scenario: `figure.png` and `figure.svg` in `out`.
pub fn write_fig2(built: &BuiltScenario, result: &StudyResult, out: &Path) -> Result<()> {
    let fig = ptc_plot::figures::study_fig2(built, result);
    ptc_plot::render(&fig, &out.join("figure.png"), &out.join("figure.svg"))
}
