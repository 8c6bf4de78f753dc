//! The outputs of a run with obstacles: `<case>-clearance.csv` and `<case>-path.csv` for every
//! written case, `obstacles.json` (the library's workspace summary) and `obstacles.png`/`.svg`.

use crate::files;
use crate::out::sayln;
use anyhow::Result;
use ptc::scenario::BuiltScenario;
use ptc::study::obstacles::obstacle_report;
use ptc::study::{CaseRun, StudyResult};
use std::path::Path;

/// Writes, for every written case (nominal, and disturbed run 0), `<case>-clearance.csv`
/// (`t,clearance1..k`, m) and `<case>-path.csv` (`t,x,y,z` of the end effector, m), then
/// `obstacles.json` (smallest clearances) and, if figures are on, `obstacles.png`/`.svg`.
/// Does nothing for a scenario without obstacles. Returns the names of the files written.
pub fn write(
    built: &BuiltScenario,
    result: &StudyResult,
    out: &Path,
    quiet: bool,
) -> Result<Vec<String>> {
    let Some(mut report) = obstacle_report(built, result) else {
        return Ok(Vec::new());
    };
    let mut names = Vec::new();
    let sc = built.spec();
    let written: Vec<&CaseRun> = result.written().collect();
    for (c, (w, s)) in written.iter().zip(
        report
            .workspaces
            .iter()
            .zip(report.summary.cases.iter_mut()),
    ) {
        let name = c.case.name();
        s.clearance_csv = format!("{name}-clearance.csv");
        s.path_csv = format!("{name}-path.csv");
        if sc.output.csv {
            let k = w.clearance.first().map_or(0, Vec::len);
            let header = std::iter::once("t".to_string())
                .chain((1..=k).map(|i| format!("clearance{i}")))
                .collect::<Vec<_>>()
                .join(",");
            files::write_rows(
                &out.join(&s.clearance_csv),
                &header,
                w.t.iter().zip(&w.clearance).map(|(t, r)| {
                    let mut s = t.to_string();
                    for v in r {
                        s.push_str(&format!(",{v}"));
                    }
                    s
                }),
            )?;
            files::write_rows(
                &out.join(&s.path_csv),
                "t,x,y,z",
                w.t.iter()
                    .zip(&w.end_effector)
                    .map(|(t, p)| format!("{t},{},{},{}", p[0], p[1], p[2])),
            )?;
            names.push(s.clearance_csv.clone());
            names.push(s.path_csv.clone());
        }
    }
    files::write_json(&out.join("obstacles.json"), &report.summary)?;
    names.push("obstacles.json".into());
    if sc.output.figure {
        if let Some(fig) = ptc_plot::figures::obstacles(built, result, &report) {
            ptc_plot::render(&fig, &out.join("obstacles.png"), &out.join("obstacles.svg"))?;
            names.push("obstacles.png".into());
            names.push("obstacles.svg".into());
        }
    }
    if !quiet {
        sayln!("obstacles: smallest clearance (m) to each obstacle")?;
        for c in &report.summary.cases {
            let v: Vec<String> = c
                .min_clearance
                .iter()
                .zip(&c.t_min_clearance)
                .map(|(m, t)| format!("{m:.4} at t = {t:.3} s"))
                .collect();
            sayln!("  {:<16} {}", c.name, v.join("; "))?;
        }
    }
    Ok(names)
}
