//! The paper's Fig. 2: joint angles, joint rates and torques of the
//! two-link arm under the ordinary (ITC) and the prescribed-time (PTC)
//! controller, nominal and disturbed runs.

use super::geom;
use super::{Color, Figure, Marker, Panel, PanelKind, Series, SeriesStyle};

/// One simulated run for [`fig2`], in SI units.
///
/// `q`, `dq` and `u` are sampled at the times `t` (extra samples beyond the
/// shortest of the four vectors are ignored). Non-finite values are allowed
/// and leave gaps.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Fig2Case {
    /// `true` for the prescribed-time controller, `false` for the ordinary one.
    pub controller_is_ptc: bool,
    /// `true` for a run with disturbances / parameter errors, `false` for the nominal run.
    pub disturbed: bool,
    /// Sample times (s).
    pub t: Vec<f64>,
    /// Joint angles `[q1, q2]` (rad).
    pub q: Vec<[f64; 2]>,
    /// Joint rates `[q̇1, q̇2]` [rad/s].
    pub dq: Vec<[f64; 2]>,
    /// Joint torques `[u1, u2]` [N·m].
    pub u: Vec<[f64; 2]>,
}

/// A plotted quantity: name, unit, factor from SI, accessor.
type Signal = (
    &'static str,
    &'static str,
    f64,
    fn(&Fig2Case) -> &[[f64; 2]],
);

/// Style of each of the four kinds of run (ITC/PTC × nominal/disturbed).
fn style_of(ptc: bool, disturbed: bool) -> SeriesStyle {
    match (ptc, disturbed) {
        (false, false) => SeriesStyle::solid(Color::BLACK, 2).labelled("ITC nominal"),
        (false, true) => SeriesStyle::solid(Color::GRAY, 1).labelled("ITC disturbed"),
        (true, false) => SeriesStyle::solid(Color::DARK_BLUE, 2).labelled("PTC nominal"),
        (true, true) => SeriesStyle::solid(Color::LIGHT_BLUE, 1).labelled("PTC disturbed"),
    }
}

/// Draw order: disturbed runs first, nominal runs on top.
const ORDER: [(bool, bool); 4] = [(false, true), (true, true), (false, false), (true, false)];

/// Quantiles of the pooled disturbed samples that bound the y-range.
const DISTURBED_QUANTILES: (f64, f64) = (0.005, 0.995);

/// Builds the paper's Fig. 2 from simulated runs.
///
/// Layout: 2 × 3 panels, top row q1 (deg), q̇1 (deg/s) (labelled
/// "dq₁/dt": plotters' glyph layout cannot place combining accents), u1
/// (N·m), bottom row the same for joint 2, all over t (s). Angles and rates are converted
/// from rad to degrees. ITC nominal is black, ITC disturbed runs gray, PTC
/// nominal dark blue, PTC disturbed runs light blue; disturbed runs are
/// drawn first so the nominal curves stay on top. A dashed vertical line
/// marks the prescribed time `tau` (and `t_switch`, if given and finite).
/// The legend lists the kinds of run present plus the markers.
///
/// Y-ranges: the full range of the nominal curves (the paper shows the
/// whole picture, including the PTC torque peak near τ), widened to take in
/// the 0.5 %–99.5 % quantiles of all disturbed samples, plus a 6 % margin.
/// So disturbed outliers beyond the quantiles are clipped at the panel
/// border rather than squashing every other curve. The x-range spans all
/// sample times and the markers.
pub fn fig2(cases: &[Fig2Case], tau: f64, t_switch: Option<f64>) -> Figure {
    let signals: [Signal; 3] = [
        ("q", "deg", 180.0 / std::f64::consts::PI, |c| &c.q),
        ("dq", "deg/s", 180.0 / std::f64::consts::PI, |c| &c.dq),
        ("u", "N·m", 1.0, |c| &c.u),
    ];
    let subscript = ["₁", "₂"];

    let mut markers = Vec::new();
    if tau.is_finite() {
        markers.push(Marker {
            at: tau,
            label: "τ".into(),
            style: SeriesStyle::dashed(Color::DARK_RED, 2)
                .labelled(format!("prescribed time τ = {} s", fmt_num(tau))),
        });
    }
    if let Some(ts) = t_switch.filter(|v| v.is_finite()) {
        markers.push(Marker {
            at: ts,
            label: "tₛ".into(),
            style: SeriesStyle::dashed(Color::DARK_GREEN, 2)
                .labelled(format!("switching time tₛ = {} s", fmt_num(ts))),
        });
    }

    let x_range = geom::finite_range(
        cases
            .iter()
            .flat_map(|c| c.t.iter().copied())
            .chain(markers.iter().map(|m| m.at)),
    )
    .filter(|(a, b)| a < b);

    let mut panels = Vec::with_capacity(6);
    for (joint, sub) in subscript.iter().enumerate() {
        for (name, unit, scale, get) in signals.iter() {
            let mut series = Vec::new();
            let mut nominal_y: Vec<f64> = Vec::new();
            let mut disturbed_y: Vec<f64> = Vec::new();
            for &(ptc, disturbed) in &ORDER {
                for c in cases
                    .iter()
                    .filter(|c| c.controller_is_ptc == ptc && c.disturbed == disturbed)
                {
                    let mut y: Vec<f64> = get(c).iter().map(|v| v[joint] * scale).collect();
                    let n = y.len().min(c.t.len());
                    y.truncate(n);
                    if disturbed {
                        disturbed_y.extend_from_slice(&y);
                    } else {
                        nominal_y.extend_from_slice(&y);
                    }
                    series.push(Series {
                        t: c.t[..n].to_vec(),
                        y,
                        style: style_of(ptc, disturbed),
                    });
                }
            }
            let y_range = robust_y_range(&nominal_y, &disturbed_y);
            panels.push(Panel {
                kind: PanelKind::Time,
                title: String::new(),
                x_label: "t [s]".into(),
                y_label: if *name == "dq" {
                    format!("dq{sub}/dt [{unit}]")
                } else {
                    format!("{name}{sub} [{unit}]")
                },
                series,
                vlines: markers.clone(),
                hlines: Vec::new(),
                circles: Vec::new(),
                rects: Vec::new(),
                x_range,
                y_range: Some(y_range),
                equal_aspect: false,
            });
        }
    }

    let mut legend: Vec<(String, SeriesStyle)> = Vec::new();
    for (ptc, disturbed) in [(false, false), (false, true), (true, false), (true, true)] {
        if cases
            .iter()
            .any(|c| c.controller_is_ptc == ptc && c.disturbed == disturbed)
        {
            let st = style_of(ptc, disturbed);
            legend.push((st.label.clone().unwrap_or_default(), st));
        }
    }
    for m in &markers {
        legend.push((m.style.label.clone().unwrap_or_default(), m.style.clone()));
    }

    Figure {
        title: Some("Two-link arm: ordinary (ITC) vs prescribed-time (PTC) control".to_string()),
        rows: 2,
        cols: 3,
        panels,
        legend,
        ..Figure::default()
    }
}

/// Full range of the nominal samples ∪ quantile range of the disturbed
/// ones, padded by 6 %.
fn robust_y_range(nominal: &[f64], disturbed: &[f64]) -> (f64, f64) {
    let full = geom::finite_range(nominal.iter().copied());
    let quant = match (
        geom::quantile(disturbed, DISTURBED_QUANTILES.0),
        geom::quantile(disturbed, DISTURBED_QUANTILES.1),
    ) {
        (Some(a), Some(b)) => Some((a, b)),
        _ => None,
    };
    geom::pad(geom::union(full, quant), 0.06)
}

/// Formats a time for a label: no trailing zeros ("20", "19.5").
fn fmt_num(v: f64) -> String {
    let s = format!("{v:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    s.to_string()
}
