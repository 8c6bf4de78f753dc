//! The figure of a sweep: the error at `t0 + τ` against each swept parameter.

use crate::{Color, Figure, Panel, Series, SeriesStyle};
use ptc::scenario::ControllerKind;
use ptc::study::RunTable;

/// The error `‖q − q_d‖` at `t0 + τ` of a sweep's disturbed runs (its nominal cases when it has
/// none), as `log10`, against each swept parameter (up to six panels): the median (solid) and
/// the 95th percentile (dashed) over the runs at each value of the parameter (and every value of
/// the others), ITC in gray and PTC in blue. Runs that did not reach `t0 + τ` are left out.
#[must_use]
pub fn sweep(table: &RunTable) -> Figure {
    let any_disturbed = table.rows.iter().any(|r| r.case.disturbed);
    let mut panels = Vec::new();
    for (j, name) in table.parameters.iter().enumerate().take(6) {
        let mut xs: Vec<f64> = table.rows.iter().map(|r| r.parameters[j]).collect();
        xs.sort_by(f64::total_cmp);
        xs.dedup();
        let mut series = Vec::new();
        for (c, color) in [
            (ControllerKind::Itc, Color::GRAY),
            (ControllerKind::Ptc, Color::DARK_BLUE),
        ] {
            let mut med = Vec::new();
            let mut p95 = Vec::new();
            for &x in &xs {
                let v: Vec<f64> = table
                    .rows
                    .iter()
                    .filter(|r| {
                        r.parameters[j] == x
                            && r.case.controller == c
                            && r.case.disturbed == any_disturbed
                    })
                    .filter_map(|r| r.error_at_tau)
                    .filter(|e| *e > 0.0)
                    .map(f64::log10)
                    .collect();
                // nearest rank, as in points.json
                let p = ptc::study::percentiles(v, 0);
                med.push(p.p50.unwrap_or(f64::NAN));
                p95.push(p.p95.unwrap_or(f64::NAN));
            }
            let kind = if any_disturbed {
                "disturbed"
            } else {
                "nominal"
            };
            series.push(Series {
                t: xs.clone(),
                y: p95,
                style: SeriesStyle::dashed(color, 2).labelled(format!("{c} {kind}, p95")),
            });
            series.push(Series {
                t: xs.clone(),
                y: med,
                style: SeriesStyle::solid(color, 3).labelled(format!("{c} {kind}, median")),
            });
        }
        panels.push(Panel {
            title: format!("error at t0 + τ against {name}"),
            x_label: name.clone(),
            y_label: "log10 ‖q − q_d‖ at t0 + τ (rad)".into(),
            series,
            ..Panel::default()
        });
    }
    if panels.is_empty() {
        panels.push(Panel {
            title: "no swept parameter".into(),
            ..Panel::default()
        });
    }
    let cols = panels.len().min(3);
    let rows = panels.len().div_ceil(cols);
    let mut fig = Figure {
        title: Some(format!(
            "sweep: {} runs, median and 95th percentile per parameter value",
            table.rows.len()
        )),
        rows,
        cols,
        panels,
        size: (600 * cols as u32 + 200, 500 * rows as u32 + 150),
        ..Figure::default()
    };
    fig.collect_legend();
    fig
}
