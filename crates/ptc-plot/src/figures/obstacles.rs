//! The obstacle-avoidance figure: clearances over time and in the ITC's time, and the
//! end-effector path with the obstacles and the arm.

use crate::{
    CircleShape, Color, Figure, Marker, Panel, PanelKind, Series, SeriesStyle, ShapeStyle,
};
use nalgebra::Vector3;
use ptc::control::{ObstacleAvoidance, ObstacleShape};
use ptc::plant::{AnyPlant, Kinematics};
use ptc::scenario::{BuiltScenario, ControllerKind};
use ptc::study::obstacles::{CaseWorkspace as Workspace, ObstacleReport};
use ptc::study::{CaseRun, StudyResult};

/// The figure of a study with obstacles (`report` from
/// [`ptc::study::obstacles::obstacle_report`]); `None` without obstacles.
#[must_use]
pub fn obstacles(
    built: &BuiltScenario,
    result: &StudyResult,
    report: &ObstacleReport,
) -> Option<Figure> {
    let (mut av, ee) = (built.itc().avoidance().cloned()?, built.end_effector()?);
    let ws: Vec<(&CaseRun, Workspace)> = result
        .written()
        .zip(report.workspaces.iter().cloned())
        .collect();
    let mut model = built.plant().clone();
    Some(figure_of(built, &ws, &mut av, &mut model, &ee))
}

fn style_of(ptc: bool, disturbed: bool) -> SeriesStyle {
    match (ptc, disturbed) {
        (false, false) => SeriesStyle::solid(Color::BLACK, 3).labelled("ITC nominal"),
        (false, true) => SeriesStyle::solid(Color::GRAY, 2).labelled("ITC disturbed"),
        (true, false) => SeriesStyle::dashed(Color::DARK_BLUE, 3).labelled("PTC nominal"),
        (true, true) => SeriesStyle::solid(Color::LIGHT_BLUE, 2).labelled("PTC disturbed"),
    }
}

/// Draw order: disturbed runs first, nominal on top (PTC dashed over the ITC: the same path).
fn order_key(c: &CaseRun) -> u8 {
    match (c.case.controller == ControllerKind::Ptc, c.case.disturbed) {
        (false, true) => 0,
        (true, true) => 1,
        (false, false) => 2,
        (true, false) => 3,
    }
}

const OBSTACLE: Color = Color::rgb(200, 60, 40);
const ARM: Color = Color::rgb(120, 160, 90);

/// The figure: clearance over time (one panel per obstacle, up to 2; else the smallest over all),
/// and the end-effector path — `x`–`y` for a planar model, `x`–`y` and `x`–`z` for a 3-D one —
/// with the obstacles and the arm at the start and goal configurations.
fn figure_of(
    built: &BuiltScenario,
    ws: &[(&CaseRun, Workspace)],
    av: &mut ObstacleAvoidance,
    model: &mut AnyPlant,
    ee: &(usize, Vector3<f64>),
) -> Figure {
    let mut ws: Vec<&(&CaseRun, Workspace)> = ws.iter().collect();
    ws.sort_by_key(|(c, _)| order_key(c));
    let sc = built.spec();
    let k = av.obstacles().len();
    let planar = matches!(model, AnyPlant::Planar(_) | AnyPlant::Paper(_));
    let tau_t = sc.ptc_t0() + sc.ptc.tau;
    let mut time_marks = vec![Marker {
        at: tau_t,
        label: "τ".into(),
        style: SeriesStyle::dashed(Color::DARK_RED, 2).labelled("prescribed time τ"),
    }];
    if let Some(e) = sc.ptc.switching.epsilon {
        time_marks.push(Marker {
            at: tau_t - e,
            label: String::new(),
            style: SeriesStyle::dashed(Color::DARK_GREEN, 1).labelled("switching τ − ε"),
        });
    }
    let per_obstacle = k <= 2;
    let n_clear = if per_obstacle { k } else { 1 };
    let clearance_of = |r: &[f64], j: usize| {
        if per_obstacle {
            r[j]
        } else {
            r.iter().copied().fold(f64::INFINITY, f64::min)
        }
    };
    let kappa = built.kappa().ok();
    let t0p = sc.ptc_t0();
    // Row 1: clearance over t; row 2: clearance over the ITC's time, the PTC drawn at
    // s = t0 + κ(t − t0) before switching (Theorem 1: the same curve).
    let mut clear_panels = Vec::new();
    for retimed in [false, true] {
        for j in 0..n_clear {
            let what = if per_obstacle {
                format!("clearance to obstacle {}", j + 1)
            } else {
                "smallest clearance to the obstacles".into()
            };
            let mut p = Panel {
                kind: PanelKind::Time,
                title: if retimed {
                    format!("{what} in ITC time (PTC at s = κ(t))")
                } else {
                    what
                },
                x_label: if retimed {
                    "ITC time s [s]".into()
                } else {
                    "t [s]".into()
                },
                y_label: "clearance [m]".into(),
                vlines: if retimed {
                    Vec::new()
                } else {
                    time_marks.clone()
                },
                ..Default::default()
            };
            let infl = if per_obstacle {
                av.obstacles()[j].influence
            } else {
                av.obstacles()
                    .iter()
                    .map(|o| o.influence)
                    .fold(0.0, f64::max)
            };
            p.hlines.push(Marker {
                at: infl,
                label: "ρ0".into(),
                style: SeriesStyle::dashed(OBSTACLE, 1),
            });
            p.hlines.push(Marker {
                at: 0.0,
                label: "contact".into(),
                style: SeriesStyle::solid(OBSTACLE, 1),
            });
            for (c, w) in &ws {
                let is_ptc = c.case.controller == ControllerKind::Ptc;
                let mut t = w.t.clone();
                let mut y: Vec<f64> = w.clearance.iter().map(|r| clearance_of(r, j)).collect();
                if retimed && is_ptc {
                    let Some(kappa) = &kappa else { continue };
                    let t_s = c.solution.t_switch.unwrap_or(tau_t);
                    let keep = t.iter().take_while(|&&x| x < t_s).count();
                    t.truncate(keep);
                    y.truncate(keep);
                    for x in t.iter_mut() {
                        *x = t0p + kappa.kappa(*x - t0p);
                    }
                }
                p.series.push(Series {
                    t,
                    y,
                    style: style_of(is_ptc, c.case.disturbed),
                });
            }
            let ymax = ws
                .iter()
                .flat_map(|(_, w)| w.clearance.iter().map(|r| clearance_of(r, j)))
                .filter(|v| v.is_finite())
                .fold(infl, f64::max);
            p.y_range = Some((-0.05 * ymax, 1.08 * ymax));
            let t_end = sc.simulation.t_end;
            p.x_range = Some((sc.simulation.t0, t_end));
            clear_panels.push(p);
        }
    }
    let views: &[(usize, usize, &str)] = if planar {
        &[(0, 1, "end-effector path (x–y plane)")]
    } else {
        &[
            (0, 1, "end-effector path, top view (x–y)"),
            (0, 2, "end-effector path, side view (x–z)"),
        ]
    };
    let axis = ["x [m]", "y [m]", "z [m]"];
    // The arm at the start and at the goal: every segment's world ends.
    let arm_at = |q: &[f64], model: &mut AnyPlant| -> Vec<([f64; 3], [f64; 3])> {
        av.segments()
            .iter()
            .map(|s| {
                let pose = model.link_pose(q, s.link);
                let a = pose * nalgebra::Point3::from(s.a);
                let b = pose * nalgebra::Point3::from(s.b);
                ([a.x, a.y, a.z], [b.x, b.y, b.z])
            })
            .collect()
    };
    let arm_start = arm_at(&sc.initial.q, model);
    let arm_goal = arm_at(&sc.itc.goal, model);
    let g = model.link_pose(&sc.itc.goal, ee.0) * nalgebra::Point3::from(ee.1);
    let mut panels = Vec::new();
    for &(ix, iy, title) in views {
        let mut p = Panel {
            kind: PanelKind::Xy,
            title: title.into(),
            x_label: axis[ix].into(),
            y_label: axis[iy].into(),
            equal_aspect: true,
            ..Default::default()
        };
        for o in av.obstacles() {
            let circles: Vec<([f64; 3], f64)> = match o.shape {
                ObstacleShape::Sphere { center, radius } => vec![(center.into(), radius)],
                ObstacleShape::Capsule { a, b, radius } => (0..=8)
                    .map(|i| {
                        let s = i as f64 / 8.0;
                        ((a + (b - a) * s).into(), radius)
                    })
                    .collect(),
            };
            for (c, r) in circles {
                p.circles.push(CircleShape {
                    cx: c[ix],
                    cy: c[iy],
                    r,
                    style: ShapeStyle {
                        color: OBSTACLE,
                        fill_opacity: 0.35,
                        outline_width: 2,
                    },
                });
                p.circles.push(CircleShape {
                    cx: c[ix],
                    cy: c[iy],
                    r: r + o.influence,
                    style: ShapeStyle {
                        color: OBSTACLE,
                        fill_opacity: 0.0,
                        outline_width: 1,
                    },
                });
            }
        }
        for (arm, style) in [
            (
                &arm_start,
                SeriesStyle::solid(ARM, 5).labelled("arm at start (solid), at goal (dashed)"),
            ),
            (&arm_goal, SeriesStyle::dashed(ARM, 5)),
        ] {
            let mut t = Vec::new();
            let mut y = Vec::new();
            for (a, b) in arm.iter() {
                t.extend([a[ix], b[ix], f64::NAN]);
                y.extend([a[iy], b[iy], f64::NAN]);
            }
            p.series.push(Series { t, y, style });
        }
        for (c, w) in &ws {
            p.series.push(Series {
                t: w.end_effector.iter().map(|e| e[ix]).collect(),
                y: w.end_effector.iter().map(|e| e[iy]).collect(),
                style: style_of(c.case.controller == ControllerKind::Ptc, c.case.disturbed),
            });
        }
        let gp = [g.x, g.y, g.z];
        p.series.push(Series {
            t: vec![gp[ix]],
            y: vec![gp[iy]],
            style: SeriesStyle::solid(Color::DARK_RED, 8).labelled("goal"),
        });
        panels.push(p);
    }
    let mut path_panels = Vec::new();
    std::mem::swap(&mut path_panels, &mut panels);
    if planar {
        path_panels.push(joint_path_panel(sc, &ws));
    }
    // 2 × 2 (one obstacle): clearance over t | first path view, re-timed clearance | second view.
    let half = clear_panels.len() / 2;
    let cols = half + path_panels.len().div_ceil(2);
    let mut grid: Vec<Panel> = Vec::new();
    let mut paths = path_panels.into_iter();
    let (top, bottom) = clear_panels.split_at(half);
    grid.extend(top.iter().cloned());
    grid.extend(paths.next());
    grid.extend(bottom.iter().cloned());
    grid.extend(paths.next());
    let mut fig = Figure {
        title: Some(format!(
            "{}: obstacle avoidance, ITC vs PTC (τ = {} s)",
            sc.name, sc.ptc.tau
        )),
        rows: 2,
        cols,
        panels: grid,
        size: (850 * cols as u32, 1500),
        ..Default::default()
    };
    fig.collect_legend();
    fig
}

/// The path in joint space (`q1`–`q2`, degrees): ITC and PTC overlaid.
fn joint_path_panel(sc: &ptc::scenario::Scenario, ws: &[&(&CaseRun, Workspace)]) -> Panel {
    let deg = 180.0 / std::f64::consts::PI;
    let mut p = Panel {
        kind: PanelKind::Xy,
        title: "path in joint space".into(),
        x_label: "q₁ [deg]".into(),
        y_label: "q₂ [deg]".into(),
        equal_aspect: true,
        ..Default::default()
    };
    for (c, _) in ws {
        let tr = &c.solution.trajectory;
        if tr.n < 2 {
            continue;
        }
        p.series.push(Series {
            t: (0..tr.len()).map(|k| tr.q_at(k)[0] * deg).collect(),
            y: (0..tr.len()).map(|k| tr.q_at(k)[1] * deg).collect(),
            style: style_of(c.case.controller == ControllerKind::Ptc, c.case.disturbed),
        });
    }
    if sc.itc.goal.len() >= 2 {
        p.series.push(Series {
            t: vec![sc.itc.goal[0] * deg],
            y: vec![sc.itc.goal[1] * deg],
            style: SeriesStyle::solid(Color::DARK_RED, 8).labelled("goal"),
        });
    }
    p
}
