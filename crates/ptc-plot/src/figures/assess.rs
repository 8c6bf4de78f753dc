//! The output-assessment figure of `ptc assess`.

use crate::{Color, Figure, Marker, Panel, Series, SeriesStyle};
use ptc::design::Assessment;
use ptc::scenario::BuiltScenario;
use ptc::sim::Solution;

/// The output assessment of a scenario's PTC (Theorem 3): `q`, `q̇`, `u` of up to four joints as
/// predicted from one ITC run and as simulated, with the torque bound of the Remark after
/// Theorem 3.
#[must_use]
pub fn assess(built: &BuiltScenario, a: &Assessment, sol: &Solution) -> Figure {
    let sc = built.spec();
    let n = a.n.min(4);
    let tr = &sol.trajectory;
    let deg = 180.0 / std::f64::consts::PI;
    let pred =
        SeriesStyle::dashed(Color::DARK_RED, 3).labelled("predicted from the ITC (Theorem 3)");
    let simst = SeriesStyle::solid(Color::DARK_BLUE, 2).labelled("simulated PTC");
    let bound =
        SeriesStyle::dashed(Color::GRAY, 2).labelled("± torque bound (Remark after Theorem 3)");
    let mut vlines = vec![Marker {
        at: sc.ptc_t0() + sc.ptc.tau,
        label: "τ".into(),
        style: SeriesStyle::dashed(Color::BLACK, 1)
            .labelled(format!("t0 + τ = {} s", sc.ptc_t0() + sc.ptc.tau)),
    }];
    if let Some(ts) = a.t_switch {
        vlines.push(Marker {
            at: ts,
            label: "tₛ".into(),
            style: SeriesStyle::dashed(Color::DARK_GREEN, 1)
                .labelled(format!("predicted switch tₛ = {ts:.4} s")),
        });
    }
    let col = |v: &[f64], nn: usize, i: usize, f: f64| -> Vec<f64> {
        v.chunks(nn).map(|r| r[i] * f).collect()
    };
    let mut panels = Vec::new();
    for (name, unit, f, pv, sv) in [
        ("q", "deg", deg, &a.q, &tr.q),
        ("dq/dt", "deg/s", deg, &a.qd, &tr.qd),
        ("u", "N·m", 1.0, &a.u, &tr.u),
    ] {
        for i in 0..n {
            let mut series = vec![
                Series {
                    t: tr.t.clone(),
                    y: col(sv, tr.n, i, f),
                    style: simst.clone(),
                },
                Series {
                    t: a.s.clone(),
                    y: col(pv, a.n, i, f),
                    style: pred.clone(),
                },
            ];
            if name == "u" {
                series.push(Series {
                    t: a.s.clone(),
                    y: a.u_bound.clone(),
                    style: bound.clone(),
                });
                series.push(Series {
                    t: a.s.clone(),
                    y: a.u_bound.iter().map(|b| -b).collect(),
                    style: bound.clone(),
                });
            }
            panels.push(Panel {
                title: format!("{name} joint {}", i + 1),
                x_label: "t [s]".into(),
                y_label: format!("{name}{} [{unit}]", i + 1),
                series,
                vlines: vlines.clone(),
                ..Panel::default()
            });
        }
    }
    let mut fig = Figure {
        title: Some(format!(
            "{}: PTC predicted from one ITC run vs simulated (nominal model)",
            sc.name
        )),
        rows: 3,
        cols: n,
        panels,
        ..Figure::default()
    };
    fig.collect_legend();
    fig
}
