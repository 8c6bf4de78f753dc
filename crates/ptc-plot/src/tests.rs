//! Tests of the figure model and renderers.

use std::collections::HashSet;
use std::path::PathBuf;

use super::*;

const DEG: f64 = std::f64::consts::PI / 180.0;

/// Synthetic runs resembling the paper's Fig. 2: ITC reaches q1 = 90°
/// exponentially, PTC by t = 19 s with a torque peak before τ.
fn synthetic_cases(tau: f64) -> Vec<Fig2Case> {
    let n = 1501;
    let t: Vec<f64> = (0..n).map(|i| 30.0 * i as f64 / (n - 1) as f64).collect();
    let mut cases = Vec::new();
    for ptc in [false, true] {
        for k in -4..=4 {
            let disturbed = k != 0;
            let e = k as f64 / 4.0;
            let mut q = Vec::new();
            let mut dq = Vec::new();
            let mut u = Vec::new();
            for &ti in &t {
                let wob = 3.0 * e * (1.3 * ti).sin() * (-ti / 6.0).exp();
                let dwob =
                    3.0 * e * (1.3 * (1.3 * ti).cos() - (1.3 * ti).sin() / 6.0) * (-ti / 6.0).exp();
                let (q1, dq1, u1) = if !ptc {
                    (
                        90.0 * (1.0 - (-ti / 5.0).exp()),
                        18.0 * (-ti / 5.0).exp(),
                        45.0 * (-ti / 5.0).exp() + 5.0 * e * (2.0 * ti).sin() * (-ti / 8.0).exp(),
                    )
                } else {
                    let s = (ti / 19.0).min(1.0);
                    let r = 1.0 - s;
                    let spike = if ti < tau {
                        6.0 * s.powi(6) / (r + 0.03)
                    } else {
                        0.0
                    };
                    (
                        90.0 * (1.0 - r.powi(3)),
                        270.0 / 19.0 * r * r,
                        20.0 * r + spike * (1.0 + 0.1 * e),
                    )
                };
                let q2 = 8.0 * ti * (-ti / 2.0).exp() * (1.0 + 0.3 * e);
                let dq2 = 8.0 * (1.0 - ti / 2.0) * (-ti / 2.0).exp() * (1.0 + 0.3 * e);
                q.push([(q1 * (1.0 + 0.04 * e) + wob) * DEG, q2 * DEG]);
                dq.push([(dq1 * (1.0 + 0.04 * e) + dwob) * DEG, dq2 * DEG]);
                u.push([u1, 0.4 * u1 - 3.0 * q2 * DEG]);
            }
            // One disturbed PTC run has a wild outlier: it must not squash the plot.
            if ptc && k == 3 {
                u[1200][0] = 5.0e4;
            }
            cases.push(Fig2Case {
                controller_is_ptc: ptc,
                disturbed,
                t: t.clone(),
                q,
                dq,
                u,
            });
        }
    }
    cases
}

fn temp_path(name: &str) -> PathBuf {
    use std::sync::atomic::{AtomicUsize, Ordering};
    static N: AtomicUsize = AtomicUsize::new(0);
    let dir = std::env::temp_dir().join(format!(
        "ptc-plot-test-{}-{}",
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    ));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn distinct_colors(rgb: &[u8]) -> usize {
    rgb.chunks_exact(3)
        .map(|p| (p[0], p[1], p[2]))
        .collect::<HashSet<_>>()
        .len()
}

fn xy_figure() -> Figure {
    let path_x: Vec<f64> = (0..200).map(|i| 0.3 + 0.5 * (i as f64 / 199.0)).collect();
    let path_y: Vec<f64> = path_x.iter().map(|x| 0.2 + 0.3 * (6.0 * x).sin()).collect();
    Figure {
        title: Some("End-effector path".into()),
        rows: 1,
        cols: 2,
        panels: vec![
            Panel {
                kind: PanelKind::Xy,
                title: "equal aspect".into(),
                x_label: "x [m]".into(),
                y_label: "y [m]".into(),
                series: vec![Series {
                    t: path_x.clone(),
                    y: path_y.clone(),
                    style: SeriesStyle::solid(Color::DARK_BLUE, 2).labelled("path"),
                }],
                circles: vec![
                    CircleShape {
                        cx: 0.55,
                        cy: 0.0,
                        r: 0.08,
                        style: ShapeStyle {
                            color: Color::DARK_RED,
                            fill_opacity: 0.3,
                            outline_width: 2,
                        },
                    },
                    CircleShape {
                        cx: 0.8,
                        cy: 0.5,
                        r: 0.05,
                        style: ShapeStyle {
                            color: Color::BLACK,
                            fill_opacity: 0.0,
                            outline_width: 1,
                        },
                    },
                ],
                hlines: vec![Marker {
                    at: 0.4,
                    label: "y limit".into(),
                    style: SeriesStyle::dashed(Color::GRAY, 1),
                }],
                equal_aspect: true,
                ..Panel::default()
            },
            Panel {
                kind: PanelKind::Xy,
                title: "zoomed, obstacle partly outside".into(),
                x_label: "x [m]".into(),
                y_label: "y [m]".into(),
                series: vec![Series {
                    t: path_x,
                    y: path_y,
                    style: SeriesStyle::solid(Color::DARK_BLUE, 2),
                }],
                circles: vec![CircleShape {
                    cx: 0.55,
                    cy: 0.0,
                    r: 0.08,
                    style: ShapeStyle {
                        color: Color::DARK_RED,
                        fill_opacity: 0.5,
                        outline_width: 2,
                    },
                }],
                x_range: Some((0.5, 0.7)),
                y_range: Some((0.0, 0.3)),
                ..Panel::default()
            },
        ],
        legend: vec![("path".into(), SeriesStyle::solid(Color::DARK_BLUE, 2))],
        size: (1200, 600),
    }
}

#[test]
fn fig2_layout() {
    let fig = fig2(&synthetic_cases(19.0), 19.0, Some(18.0));
    assert_eq!((fig.rows, fig.cols, fig.panels.len()), (2, 3, 6));
    let labels: Vec<&str> = fig.panels.iter().map(|p| p.y_label.as_str()).collect();
    assert_eq!(
        labels,
        [
            "q₁ [deg]",
            "dq₁/dt [deg/s]",
            "u₁ [N·m]",
            "q₂ [deg]",
            "dq₂/dt [deg/s]",
            "u₂ [N·m]"
        ]
    );
    let legend: Vec<&str> = fig.legend.iter().map(|(l, _)| l.as_str()).collect();
    assert_eq!(
        &legend[..4],
        [
            "ITC nominal",
            "ITC disturbed",
            "PTC nominal",
            "PTC disturbed"
        ]
    );
    assert_eq!(legend.len(), 6);
    // Disturbed runs first, nominal on top (last two).
    let p = &fig.panels[0];
    assert_eq!(p.series.len(), 18);
    assert_eq!(p.series[16].style.color, Color::BLACK);
    assert_eq!(p.series[17].style.color, Color::DARK_BLUE);
    // Degrees: q1 reaches ~90 deg.
    let (lo, hi) = p.y_range.unwrap();
    assert!(lo < 0.0 && hi > 90.0 && hi < 110.0, "{lo} {hi}");
    // Torque: nominal PTC peak (~200 N·m) is in range, the 5e4 outlier is not.
    let (_, hi) = fig.panels[2].y_range.unwrap();
    assert!(hi > 190.0 && hi < 1000.0, "{hi}");
    assert_eq!(p.vlines.len(), 2);
}

#[test]
fn render_fig2_png_and_svg() {
    let fig = fig2(&synthetic_cases(19.0), 19.0, Some(18.0));
    let png = temp_path("fig2.png");
    let svg = temp_path("fig2.svg");
    render(&fig, &png, &svg).unwrap();
    let bytes = std::fs::read(&png).unwrap();
    assert!(bytes.starts_with(b"\x89PNG\r\n\x1a\n"));
    let img = image::load_from_memory(&bytes).unwrap().to_rgb8();
    assert_eq!(img.dimensions(), (1800, 1000));
    assert!(distinct_colors(img.as_raw()) > 50);
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.starts_with("<svg") || text.starts_with("<?xml"));
    assert!(text.contains("PTC nominal") && text.contains("</svg>"));
    let _ = std::fs::remove_dir_all(png.parent().unwrap());
    let _ = std::fs::remove_dir_all(svg.parent().unwrap());
}

#[test]
fn in_memory_render_is_not_blank_and_has_text() {
    let fig = fig2(&synthetic_cases(19.0), 19.0, None);
    let (buf, (w, h)) = render_rgb(&fig).unwrap();
    assert_eq!(buf.len(), (w * h * 3) as usize);
    assert!(distinct_colors(&buf) > 50);
    // The title strip (top 40 px) must contain dark, anti-aliased text pixels.
    let top = &buf[..(w * 40 * 3) as usize];
    let dark = top
        .chunks_exact(3)
        .filter(|p| p[0] < 100 && p[1] < 100 && p[2] < 100)
        .count();
    assert!(dark > 200, "title text missing ({dark} dark pixels)");
}

#[test]
fn in_memory_png_and_svg_equal_the_files() {
    let fig = fig2(&synthetic_cases(19.0), 19.0, Some(18.0));
    let dir = std::env::temp_dir().join(format!("ptc-plot-mem-{}", std::process::id()));
    let (png, svg) = (dir.join("f.png"), dir.join("f.svg"));
    render(&fig, &png, &svg).unwrap();
    let bytes = render_png_bytes(&fig).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    let (a, b) = (
        image::load_from_memory(&bytes).unwrap().to_rgb8(),
        image::open(&png).unwrap().to_rgb8(),
    );
    assert_eq!(a.dimensions(), b.dimensions());
    assert_eq!(a.as_raw(), b.as_raw());
    let text = render_svg_string(&fig).unwrap();
    assert!(text.starts_with("<svg"));
    assert_eq!(text, std::fs::read_to_string(&svg).unwrap());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn nan_inf_empty_and_single_points_do_not_panic() {
    let t = vec![0.0, 1.0, 2.0, 3.0, 4.0];
    let bad = Fig2Case {
        controller_is_ptc: true,
        disturbed: false,
        t: t.clone(),
        q: vec![
            [f64::NAN, 0.0],
            [1.0, f64::INFINITY],
            [0.5, 0.1],
            [f64::NEG_INFINITY, 0.2],
            [0.3, f64::NAN],
        ],
        dq: vec![[f64::NAN; 2]; 5],
        u: vec![[1e300, -1e300]; 3],
    };
    let empty = Fig2Case {
        disturbed: true,
        ..Fig2Case::default()
    };
    let single = Fig2Case {
        t: vec![2.0],
        q: vec![[0.1, 0.2]],
        dq: vec![[0.0, 0.0]],
        u: vec![[3.0, 3.0]],
        ..Fig2Case::default()
    };
    for (cases, tau) in [
        (vec![bad.clone(), empty.clone(), single.clone()], 3.0),
        (vec![], f64::NAN),
        (vec![empty], 1.0),
        (vec![single], f64::INFINITY),
        (vec![bad], 0.0),
    ] {
        let fig = fig2(&cases, tau, Some(f64::NAN));
        render_rgb(&fig).unwrap();
    }
    // Degenerate figures.
    render_rgb(&Figure::default()).unwrap();
    render_rgb(&Figure {
        rows: 0,
        cols: 0,
        panels: vec![Panel::default()],
        size: (0, 0),
        ..Figure::default()
    })
    .unwrap();
    let mut weird = Panel {
        x_range: Some((f64::NAN, 1.0)),
        y_range: Some((2.0, 1.0)),
        equal_aspect: true,
        ..Panel::default()
    };
    weird.circles.push(CircleShape {
        cx: f64::NAN,
        cy: 0.0,
        r: -1.0,
        style: ShapeStyle {
            color: Color::BLACK,
            fill_opacity: f64::NAN,
            outline_width: 1,
        },
    });
    render_rgb(&Figure {
        panels: vec![weird],
        ..Figure::default()
    })
    .unwrap();
}

#[test]
fn xy_panels_render() {
    let fig = xy_figure();
    let (buf, _) = render_rgb(&fig).unwrap();
    assert!(distinct_colors(&buf) > 20);
    let svg = temp_path("xy.svg");
    render_svg(&fig, &svg).unwrap();
    assert!(std::fs::metadata(&svg).unwrap().len() > 1000);
    let _ = std::fs::remove_dir_all(svg.parent().unwrap());
}

#[test]
fn collect_legend_dedups() {
    let mut fig = fig2(&synthetic_cases(19.0), 19.0, None);
    fig.collect_legend();
    let labels: Vec<&str> = fig.legend.iter().map(|(l, _)| l.as_str()).collect();
    assert_eq!(
        labels,
        [
            "ITC disturbed",
            "PTC disturbed",
            "ITC nominal",
            "PTC nominal",
            "prescribed time τ = 19 s"
        ]
    );
}

/// Writes the example figures to /tmp for looking at them:
/// `cargo test -p ptc-cli -- --ignored write_example_figures`.
#[test]
#[ignore]
fn write_example_figures() {
    let fig = fig2(&synthetic_cases(19.0), 19.0, Some(18.0));
    render(
        &fig,
        std::path::Path::new("/tmp/fig2-test.png"),
        std::path::Path::new("/tmp/fig2-test.svg"),
    )
    .unwrap();
    render(
        &xy_figure(),
        std::path::Path::new("/tmp/xy-test.png"),
        std::path::Path::new("/tmp/xy-test.svg"),
    )
    .unwrap();
}
