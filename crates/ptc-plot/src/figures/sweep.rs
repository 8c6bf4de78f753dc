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

/// The colour of a cell whose runs all stopped before `t0 + τ`.
const NO_VALUE: Color = Color::rgb(200, 60, 60);

/// Viridis at `x ∈ [0, 1]` (piecewise linear through nine of its colours).
fn viridis(x: f64) -> Color {
    const C: [(u8, u8, u8); 9] = [
        (68, 1, 84),
        (71, 44, 122),
        (59, 81, 139),
        (44, 113, 142),
        (33, 144, 141),
        (39, 173, 129),
        (92, 200, 99),
        (170, 220, 50),
        (253, 231, 37),
    ];
    let x = if x.is_finite() {
        x.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let f = x * (C.len() - 1) as f64;
    let i = (f.floor() as usize).min(C.len() - 2);
    let w = f - i as f64;
    let mix = |a: u8, b: u8| (a as f64 + w * (b as f64 - a as f64)).round() as u8;
    Color::rgb(
        mix(C[i].0, C[i + 1].0),
        mix(C[i].1, C[i + 1].1),
        mix(C[i].2, C[i + 1].2),
    )
}

/// One axis of the heat map: the parameter's distinct values, drawn as `log10` when they are
/// all positive and span a decade or more, and the cells' edges (midway between neighbours).
struct Axis {
    values: Vec<f64>,
    log: bool,
    edges: Vec<f64>,
}

impl Axis {
    fn new(values: Vec<f64>) -> Self {
        // `+ 0.0` makes −0 and 0 one value (as in `index`)
        let mut values: Vec<f64> = values.into_iter().map(|v| v + 0.0).collect();
        values.sort_by(f64::total_cmp);
        values.dedup_by(|a, b| a.total_cmp(b).is_eq());
        let (lo, hi) = (values[0], values[values.len() - 1]);
        let log = lo > 0.0 && hi / lo >= 10.0;
        let c: Vec<f64> = values
            .iter()
            .map(|&v| if log { v.log10() } else { v })
            .collect();
        let n = c.len();
        let mut edges = Vec::with_capacity(n + 1);
        if n == 1 {
            edges.extend([c[0] - 0.5, c[0] + 0.5]);
        } else {
            edges.push(c[0] - 0.5 * (c[1] - c[0]));
            edges.extend(c.windows(2).map(|w| 0.5 * (w[0] + w[1])));
            edges.push(c[n - 1] + 0.5 * (c[n - 1] - c[n - 2]));
        }
        Self { values, log, edges }
    }
    fn index(&self, v: f64) -> Option<usize> {
        // the values are sorted by `total_cmp` and distinct
        let v = v + 0.0;
        self.values.binary_search_by(|x| x.total_cmp(&v)).ok()
    }
    fn label(&self, name: &str) -> String {
        if self.log {
            format!("log10 {name}")
        } else {
            name.to_string()
        }
    }
}

/// The heat map of a sweep of exactly two parameters over a full grid of their values: the
/// median and the 95th percentile of `‖q − q_d‖` at `t0 + τ` of the disturbed runs (the nominal
/// cases when there are none) in each cell, for the ITC and the PTC, on one colour scale of
/// decades (viridis; a cell whose runs all stopped before `t0 + τ` in red). A parameter whose
/// values are positive and span a decade or more is drawn on a `log10` axis. `None` when the
/// sweep has another number of parameter columns or its points do not fill the grid (zipped
/// or random samples): [`sweep`] draws those.
#[must_use]
pub fn heatmap(table: &RunTable) -> Option<Figure> {
    if table.parameters.len() != 2 || table.rows.is_empty() {
        return None;
    }
    let ax = Axis::new(table.rows.iter().map(|r| r.parameters[0]).collect());
    let ay = Axis::new(table.rows.iter().map(|r| r.parameters[1]).collect());
    let (nx, ny) = (ax.values.len(), ay.values.len());
    // every cell holds a row of its own: more cells than rows cannot be a full grid (a random or
    // zipped sweep of many points), and is not allocated
    if nx
        .checked_mul(ny)
        .is_none_or(|cells| cells > table.rows.len())
    {
        return None;
    }
    let mut filled = vec![false; nx * ny];
    for r in &table.rows {
        let (i, j) = (ax.index(r.parameters[0])?, ay.index(r.parameters[1])?);
        filled[i * ny + j] = true;
    }
    if !filled.iter().all(|&f| f) {
        return None;
    }
    let any_disturbed = table.rows.iter().any(|r| r.case.disturbed);
    let kind = if any_disturbed {
        "disturbed"
    } else {
        "nominal"
    };
    let controllers: Vec<ControllerKind> = [ControllerKind::Itc, ControllerKind::Ptc]
        .into_iter()
        .filter(|c| table.rows.iter().any(|r| r.case.controller == *c))
        .collect();
    // log10 of the median and the p95 per controller and cell (NaN: no run reached t0 + τ)
    let mut stats: Vec<[Vec<f64>; 2]> = Vec::new();
    for &c in &controllers {
        let mut cells: Vec<Vec<f64>> = vec![Vec::new(); nx * ny];
        for r in table
            .rows
            .iter()
            .filter(|r| r.case.controller == c && r.case.disturbed == any_disturbed)
        {
            if let (Some(i), Some(j), Some(e)) = (
                ax.index(r.parameters[0]),
                ay.index(r.parameters[1]),
                r.error_at_tau,
            ) {
                cells[i * ny + j].push(e);
            }
        }
        let mut med = Vec::with_capacity(nx * ny);
        let mut p95 = Vec::with_capacity(nx * ny);
        for v in cells {
            let p = ptc::study::percentiles(v, 0);
            med.push(p.p50.map_or(f64::NAN, f64::log10));
            p95.push(p.p95.map_or(f64::NAN, f64::log10));
        }
        stats.push([med, p95]);
    }
    // one colour scale of whole decades for all panels (an error of 0 is in the lowest bin)
    let finite = stats
        .iter()
        .flat_map(|s| s.iter().flatten())
        .copied()
        .filter(|v| v.is_finite());
    let (lo, hi) = finite.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
        (a.min(v), b.max(v))
    });
    let (lo, mut hi) = if lo.is_finite() {
        (lo.floor(), hi.ceil())
    } else {
        (0.0, 1.0)
    };
    if hi <= lo {
        hi = lo + 1.0;
    }
    let decades = (hi - lo) as usize;
    let per_bin = decades.div_ceil(10).max(1);
    let bins = decades.div_ceil(per_bin);
    let bin_of = |v: f64| -> usize {
        let b = ((v - lo) / per_bin as f64).floor();
        if b.is_finite() {
            (b.max(0.0) as usize).min(bins - 1)
        } else {
            0
        }
    };
    let color_of_bin = |b: usize| viridis((b as f64 + 0.5) / bins as f64);
    let mut panels = Vec::new();
    for (q, what) in ["median", "95th percentile"].iter().enumerate() {
        for (c, s) in controllers.iter().zip(&stats) {
            let mut rects = Vec::with_capacity(nx * ny);
            for i in 0..nx {
                for j in 0..ny {
                    let v = s[q][i * ny + j];
                    rects.push(crate::RectShape {
                        x0: ax.edges[i],
                        x1: ax.edges[i + 1],
                        y0: ay.edges[j],
                        y1: ay.edges[j + 1],
                        color: if v.is_nan() {
                            NO_VALUE
                        } else {
                            color_of_bin(bin_of(v))
                        },
                    });
                }
            }
            panels.push(Panel {
                kind: crate::PanelKind::Xy,
                title: format!("{c} {kind}: {what} of ‖q − q_d‖ at t0 + τ"),
                x_label: ax.label(&table.parameters[0]),
                y_label: ay.label(&table.parameters[1]),
                rects,
                x_range: Some((ax.edges[0], ax.edges[nx])),
                y_range: Some((ay.edges[0], ay.edges[ny])),
                ..Panel::default()
            });
        }
    }
    let decade = |e: f64| format!("1e{e}");
    let mut legend: Vec<(String, SeriesStyle)> = (0..bins)
        .map(|b| {
            let a = lo + (b * per_bin) as f64;
            let label = if bins == 1 {
                format!("{} – {}", decade(a), decade(a + per_bin as f64))
            } else if b == 0 {
                format!("< {}", decade(a + per_bin as f64))
            } else if b == bins - 1 {
                format!("≥ {}", decade(a))
            } else {
                format!("{} – {}", decade(a), decade(a + per_bin as f64))
            };
            (label, SeriesStyle::solid(color_of_bin(b), 14))
        })
        .collect();
    let any_nan = stats
        .iter()
        .flat_map(|s| s.iter().flatten())
        .any(|v| v.is_nan());
    if any_nan {
        legend.push((
            "no run reached t0 + τ".into(),
            SeriesStyle::solid(NO_VALUE, 14),
        ));
    }
    let cols = controllers.len();
    Some(Figure {
        title: Some(format!(
            "sweep: {} runs; ‖q − q_d‖ (rad) at t0 + τ over {} × {}",
            table.rows.len(),
            table.parameters[0],
            table.parameters[1]
        )),
        rows: 2,
        cols,
        panels,
        legend,
        size: (700 * cols as u32 + 200, 1150),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use ptc::study::table::TableMeta;
    use ptc::study::{Case, RunRow, Shard};

    /// A table over the points `xy`, one disturbed ITC and PTC run each, with the error at τ
    /// `err(x, y)` (PTC) and `10 err` (ITC).
    fn table(xy: &[(f64, f64)], err: impl Fn(f64, f64) -> Option<f64>) -> RunTable {
        let mut rows = Vec::new();
        for (p, &(x, y)) in xy.iter().enumerate() {
            for (c, scale) in [(ControllerKind::Itc, 10.0), (ControllerKind::Ptc, 1.0)] {
                rows.push(RunRow {
                    run_id: rows.len(),
                    point: p,
                    parameters: vec![x, y],
                    case: Case {
                        controller: c,
                        disturbed: true,
                        index: Some(0),
                        seed: Some(1),
                    },
                    error_at_switch: None,
                    error_at_tau: err(x, y).map(|e| scale * e),
                    error_at_end: None,
                    t_switch: None,
                    peak_torque: 1.0,
                    steps: 1,
                    rejected_steps: 0,
                    failure: None,
                });
            }
        }
        RunTable {
            meta: TableMeta {
                scenario: String::new(),
                scenario_hash: String::new(),
                version: String::new(),
                shard: Shard::WHOLE,
                total_runs: rows.len(),
            },
            parameters: vec!["ptc.tau".into(), "ptc.switching.epsilon".into()],
            rows,
        }
    }

    fn grid(xs: &[f64], ys: &[f64]) -> Vec<(f64, f64)> {
        xs.iter()
            .flat_map(|&x| ys.iter().map(move |&y| (x, y)))
            .collect()
    }

    #[test]
    fn a_grid_of_two_parameters_is_a_heat_map_of_decades() {
        let xs = [10.0, 20.0, 30.0];
        let ys = [0.1, 1.0, 10.0];
        let t = table(&grid(&xs, &ys), |x, y| {
            (x != 30.0 || y != 10.0).then(|| 3.0 * 10f64.powf(-x / 5.0) * y)
        });
        let fig = heatmap(&t).expect("a full grid");
        assert_eq!((fig.rows, fig.cols, fig.panels.len()), (2, 2, 4));
        let itc_median = &fig.panels[0];
        let ptc_median = &fig.panels[1];
        assert!(itc_median.title.starts_with("itc") && ptc_median.title.starts_with("ptc"));
        // ε spans two decades: a log10 axis; τ does not
        assert_eq!(ptc_median.x_label, "ptc.tau");
        assert_eq!(ptc_median.y_label, "log10 ptc.switching.epsilon");
        assert_eq!(ptc_median.rects.len(), 9);
        // cells meet midway between values: τ edges 5, 15, 25, 35; log10 ε edges −1.5 … 1.5
        let r = &ptc_median.rects[0];
        assert_eq!((r.x0, r.x1), (5.0, 15.0));
        assert!((r.y0 + 1.5).abs() < 1e-12 && (r.y1 + 0.5).abs() < 1e-12);
        // errors from 3e-7 (τ = 30, ε = 0.1) to 3 (ITC, τ = 10, ε = 10): the eight decades
        // from 1e-7 to 1e1, and a legend entry for the cell with no error
        assert_eq!(fig.legend.len(), 8 + 1, "{:?}", fig.legend);
        assert_eq!(fig.legend[0].0, "< 1e-6");
        assert_eq!(fig.legend[7].0, "≥ 1e0");
        assert_eq!(fig.legend.last().unwrap().0, "no run reached t0 + τ");
        // PTC, τ = 30, ε = 10 has no error; τ = 30, ε = 0.1 is in the lowest bin
        assert_eq!(ptc_median.rects[8].color, NO_VALUE);
        assert_eq!(ptc_median.rects[6].color, fig.legend[0].1.color);
        // the ITC's error is ten times the PTC's: one bin higher
        let bin = |c: Color| fig.legend.iter().position(|(_, s)| s.color == c).unwrap();
        for k in 0..8 {
            assert_eq!(
                bin(itc_median.rects[k].color),
                bin(ptc_median.rects[k].color) + 1
            );
        }
        // it renders
        let svg = crate::render_svg_string(&fig).unwrap();
        assert!(svg.contains("log10 ptc.switching.epsilon"));
    }

    #[test]
    fn no_heat_map_without_a_full_grid_of_two_parameters() {
        let zipped = [(10.0, 0.5), (20.0, 1.0), (30.0, 2.0)];
        assert!(heatmap(&table(&zipped, |_, _| Some(1e-3))).is_none());
        // a zipped sweep of many points: no grid of 10¹⁰ cells is allocated
        let many: Vec<(f64, f64)> = (0..100_000).map(|i| (i as f64, -(i as f64))).collect();
        assert!(heatmap(&table(&many, |_, _| Some(1e-3))).is_none());
        // −0 and 0 are one value
        let signed = grid(&[-0.0, 1.0], &[2.0, 3.0]);
        let fig = heatmap(&table(&signed, |_, _| Some(1e-3))).unwrap();
        assert_eq!(fig.panels[0].rects.len(), 4);
        let mut one = table(&grid(&[1.0, 2.0], &[1.0]), |_, _| Some(1e-3));
        one.parameters.pop();
        one.rows.iter_mut().for_each(|r| {
            r.parameters.pop();
        });
        assert!(heatmap(&one).is_none());
        // a grid of one value on an axis still draws
        assert!(heatmap(&table(&grid(&[1.0, 2.0], &[3.0]), |_, _| Some(1e-3))).is_some());
    }
}
