//! Obstacle avoidance in scenarios: the `[[itc.obstacles]]`, `[[itc.link_segments]]`,
//! `itc.end_effector` and `itc.joint_limits_from_urdf` entries, the ITC terms they build, and the
//! outputs of a run with obstacles (clearance and end-effector path CSVs, `obstacles.json`, and
//! `obstacles.png`/`.svg`).

use crate::plot::{self, CircleShape, Color, Figure, Marker, Panel, PanelKind, Series};
use crate::plot::{SeriesStyle, ShapeStyle};
use crate::run::CaseRun;
use crate::scenario::Scenario;
use anyhow::{bail, Context, Result};
use nalgebra::Vector3;
use ptc::control::ObstacleShape;
use ptc::control::{link_by_name, JointLimit, LinkSegment, Obstacle, ObstacleAvoidance};
use ptc::plant::{AnyPlant, EulerLagrange, Kinematics};
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::Path;

/// A fixed obstacle (Khatib potential `U = ½ η (1/ρ − 1/ρ0)²` within `influence` of its surface).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObstacleSpec {
    /// `sphere` (needs `center`) or `capsule` (needs `a` and `b`, the ends of its axis).
    #[serde(default = "sphere")]
    pub shape: String,
    /// Centre of a sphere (m), `[x, y, z]` or `[x, y]` (then `z = 0`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub center: Option<Vec<f64>>,
    /// One end of a capsule's axis (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub a: Option<Vec<f64>>,
    /// The other end of a capsule's axis (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub b: Option<Vec<f64>>,
    /// Radius (m), `> 0`.
    pub radius: f64,
    /// Influence distance `ρ0` (m), `> 0`.
    pub influence: f64,
    /// Gain `η`, `> 0`.
    pub gain: f64,
    /// Links whose segments it acts on (names); empty: all segments.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub links: Vec<String>,
}

fn sphere() -> String {
    "sphere".into()
}

/// A segment fixed on a link, swept by a sphere: the robot's geometry the obstacles act on.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinkSegmentSpec {
    /// Link name (`link1`, `link2` for the two-link arms; URDF link names).
    pub link: String,
    /// One end, in the link frame (m).
    pub from: Vec<f64>,
    /// The other end (m); absent: a single control point at `from`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub to: Option<Vec<f64>>,
    /// Radius around the segment (m), `≥ 0`.
    #[serde(default)]
    pub radius: f64,
}

/// The end-effector point whose path is written and drawn.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EndEffectorSpec {
    /// Link name.
    pub link: String,
    /// Point in the link frame (m).
    #[serde(default)]
    pub point: Vec<f64>,
}

/// Eq. 37 for every joint with finite limits in the URDF.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UrdfLimitsSpec {
    /// Influence distance `ρ` (rad or m), `> 0`.
    pub rho: f64,
    /// Gain `η`, `> 0`.
    pub eta: f64,
}

fn vec3(field: &str, v: &[f64]) -> Result<[f64; 3]> {
    match v {
        [x, y] => Ok([*x, *y, 0.0]),
        [x, y, z] => Ok([*x, *y, *z]),
        _ => bail!(
            "`{field}` has {} entries, expected 3 ([x, y, z]) or 2 ([x, y], z = 0)",
            v.len()
        ),
    }
}

/// The joint-limit terms (eq. 37) for the joints of a URDF model that have finite limits
/// (0-based joint indices). Errors if the model is not a URDF one.
pub fn joint_limits_from_urdf(model: &AnyPlant, spec: &UrdfLimitsSpec) -> Result<Vec<JointLimit>> {
    let AnyPlant::Robot(r) = model else {
        bail!("`joint_limits_from_urdf` needs a URDF model in [plant]/[nominal]");
    };
    Ok(r.model()
        .joint_limits()
        .iter()
        .enumerate()
        .filter(|(_, l)| l.lower.is_finite() && l.upper.is_finite() && l.lower < l.upper)
        .map(|(i, l)| JointLimit {
            joint: i,
            q_min: l.lower,
            q_max: l.upper,
            rho: spec.rho,
            eta: spec.eta,
        })
        .collect())
}

/// The obstacle-avoidance term of a scenario for `model`, or `None` without obstacles.
///
/// Also checks that the goal is outside every obstacle's influence (else `q_d` is not an
/// equilibrium of the ITC) and that the initial configuration is collision-free.
pub fn build_avoidance(sc: &Scenario, model: &AnyPlant) -> Result<Option<ObstacleAvoidance>> {
    let s = &sc.itc;
    if s.obstacles.is_empty() {
        if !s.link_segments.is_empty() {
            bail!("`link_segments` are given but there are no `obstacles`");
        }
        return Ok(None);
    }
    let mut segments = Vec::new();
    for (j, l) in s.link_segments.iter().enumerate() {
        let link = link_by_name(model, &format!("link_segments[{j}].link"), &l.link)?;
        let a = vec3(&format!("link_segments[{j}].from"), &l.from)?;
        let b = match &l.to {
            Some(t) => vec3(&format!("link_segments[{j}].to"), t)?,
            None => a,
        };
        segments.push(LinkSegment::new(link, a, b, l.radius));
    }
    let mut obstacles = Vec::new();
    for (k, o) in s.obstacles.iter().enumerate() {
        let f = |x: &str| format!("obstacles[{k}].{x}");
        let get = |name: &str, v: &Option<Vec<f64>>| -> Result<[f64; 3]> {
            match v {
                Some(v) => vec3(&f(name), v),
                None => bail!("`{}` is required for shape = \"{}\"", f(name), o.shape),
            }
        };
        let mut ob = match o.shape.as_str() {
            "sphere" => {
                if o.a.is_some() || o.b.is_some() {
                    bail!("`{}`: a sphere has a `center`, not `a`/`b`", f("shape"));
                }
                Obstacle::sphere(get("center", &o.center)?, o.radius, o.influence, o.gain)
            }
            "capsule" => {
                if o.center.is_some() {
                    bail!("`{}`: a capsule has `a` and `b`, not `center`", f("shape"));
                }
                Obstacle::capsule(
                    get("a", &o.a)?,
                    get("b", &o.b)?,
                    o.radius,
                    o.influence,
                    o.gain,
                )
            }
            other => bail!(
                "`{}` = \"{other}\" is not one of \"sphere\", \"capsule\"",
                f("shape")
            ),
        };
        for (i, name) in o.links.iter().enumerate() {
            ob.links
                .push(link_by_name(model, &f(&format!("links[{i}]")), name)?);
        }
        obstacles.push(ob);
    }
    let mut av = ObstacleAvoidance::new(model, obstacles, segments)?;
    let mut m = model.clone();
    let mut c = vec![0.0; av.obstacles().len()];
    if sc.itc.goal.len() == m.dof() {
        av.clearances(&mut m, &sc.itc.goal, &mut c);
        for (k, (c, o)) in c.iter().zip(av.obstacles()).enumerate() {
            if *c < o.influence {
                bail!(
                    "the goal is within the influence of obstacles[{k}] (clearance {c:.4} m < \
                     influence {} m): q_d would not be an equilibrium of the ITC",
                    o.influence
                );
            }
        }
    }
    if sc.initial.q.len() == m.dof() {
        av.clearances(&mut m, &sc.initial.q, &mut c);
        for (k, c) in c.iter().enumerate() {
            if *c <= 0.0 {
                bail!("the initial configuration intersects obstacles[{k}] (clearance {c:.4} m)");
            }
        }
    }
    Ok(Some(av))
}

/// The end-effector link and point of a scenario.
pub fn end_effector(sc: &Scenario, model: &AnyPlant) -> Result<(usize, Vector3<f64>)> {
    match &sc.itc.end_effector {
        Some(e) => {
            let link = link_by_name(model, "end_effector.link", &e.link)?;
            let p = if e.point.is_empty() {
                [0.0; 3]
            } else {
                vec3("end_effector.point", &e.point)?
            };
            Ok((link, Vector3::from(p)))
        }
        None => model
            .end_effector_point()
            .context("the model has no links: give `itc.end_effector`"),
    }
}

/// Clearances (one row per output sample, one column per obstacle) and end-effector positions.
struct Workspace {
    t: Vec<f64>,
    clearance: Vec<Vec<f64>>,
    ee: Vec<[f64; 3]>,
}

fn workspace_of(
    c: &CaseRun,
    av: &mut ObstacleAvoidance,
    model: &mut AnyPlant,
    ee: &(usize, Vector3<f64>),
) -> Workspace {
    let tr = &c.solution.trajectory;
    let k = av.obstacles().len();
    let mut out = Workspace {
        t: tr.t.clone(),
        clearance: Vec::with_capacity(tr.len()),
        ee: Vec::with_capacity(tr.len()),
    };
    let mut row = vec![0.0; k];
    for i in 0..tr.len() {
        let q = tr.q_at(i);
        av.clearances(model, q, &mut row);
        out.clearance.push(row.clone());
        let p = model.link_pose(q, ee.0) * nalgebra::Point3::from(ee.1);
        out.ee.push([p.x, p.y, p.z]);
    }
    out
}

fn write_rows(path: &Path, header: &str, rows: impl Iterator<Item = String>) -> Result<()> {
    let f =
        std::fs::File::create(path).with_context(|| format!("cannot create {}", path.display()))?;
    let mut w = std::io::BufWriter::new(f);
    writeln!(w, "{header}")?;
    for r in rows {
        writeln!(w, "{r}")?;
    }
    w.flush()
        .with_context(|| format!("cannot write {}", path.display()))
}

#[derive(Serialize)]
struct CaseClearance {
    name: String,
    /// Smallest clearance to each obstacle (m).
    min_clearance: Vec<f64>,
    /// When it occurred (s).
    t_min_clearance: Vec<f64>,
    /// End-effector position at `t0 + τ` and at the end (m).
    end_effector_at_tau: Option<[f64; 3]>,
    end_effector_at_end: Option<[f64; 3]>,
    clearance_csv: String,
    path_csv: String,
}

#[derive(Serialize)]
struct ObstacleSummary {
    obstacles: Vec<ObstacleSpec>,
    goal_end_effector: [f64; 3],
    cases: Vec<CaseClearance>,
}

/// Writes, for every written case (nominal, and disturbed run 0), `<case>-clearance.csv`
/// (`t,clearance1..k`, m) and `<case>-path.csv` (`t,x,y,z` of the end effector, m), then
/// `obstacles.json` (smallest clearances) and, if figures are on, `obstacles.png`/`.svg`.
pub fn write(sc: &Scenario, cases: &[CaseRun], out: &Path, quiet: bool) -> Result<()> {
    let mut model = sc.build_plant()?;
    let Some(mut av) = build_avoidance(sc, &model)? else {
        return Ok(());
    };
    let ee = end_effector(sc, &model)?;
    let written: Vec<&CaseRun> = cases
        .iter()
        .filter(|c| c.index.is_none() || c.index == Some(0))
        .collect();
    let mut ws = Vec::new();
    let mut summary = Vec::new();
    let tau_t = sc.ptc_t0() + sc.ptc.tau;
    for c in &written {
        let w = workspace_of(c, &mut av, &mut model, &ee);
        let name = c.name();
        let cpath = format!("{name}-clearance.csv");
        let ppath = format!("{name}-path.csv");
        if sc.output.csv {
            let k = av.obstacles().len();
            let header = std::iter::once("t".to_string())
                .chain((1..=k).map(|i| format!("clearance{i}")))
                .collect::<Vec<_>>()
                .join(",");
            write_rows(
                &out.join(&cpath),
                &header,
                w.t.iter().zip(&w.clearance).map(|(t, r)| {
                    let mut s = t.to_string();
                    for v in r {
                        s.push_str(&format!(",{v}"));
                    }
                    s
                }),
            )?;
            write_rows(
                &out.join(&ppath),
                "t,x,y,z",
                w.t.iter()
                    .zip(&w.ee)
                    .map(|(t, p)| format!("{t},{},{},{}", p[0], p[1], p[2])),
            )?;
        }
        let k = av.obstacles().len();
        let mut min_c = vec![f64::INFINITY; k];
        let mut t_min = vec![f64::NAN; k];
        for (t, r) in w.t.iter().zip(&w.clearance) {
            for j in 0..k {
                if r[j] < min_c[j] {
                    min_c[j] = r[j];
                    t_min[j] = *t;
                }
            }
        }
        let at = |t: f64| {
            w.t.iter()
                .position(|&x| (x - t).abs() <= 1e-9 * t.abs().max(1.0))
                .map(|i| w.ee[i])
        };
        summary.push(CaseClearance {
            name: name.clone(),
            min_clearance: min_c,
            t_min_clearance: t_min,
            end_effector_at_tau: at(tau_t),
            end_effector_at_end: w
                .t
                .last()
                .filter(|&&t| t >= sc.simulation.t_end)
                .and_then(|_| w.ee.last().copied()),
            clearance_csv: cpath,
            path_csv: ppath,
        });
        ws.push((*c, w));
    }
    let g = model.link_pose(&sc.itc.goal, ee.0) * nalgebra::Point3::from(ee.1);
    let s = ObstacleSummary {
        obstacles: sc.itc.obstacles.clone(),
        goal_end_effector: [g.x, g.y, g.z],
        cases: summary,
    };
    let path = out.join("obstacles.json");
    std::fs::write(&path, serde_json::to_string_pretty(&s)? + "\n")
        .with_context(|| format!("cannot write {}", path.display()))?;
    if sc.output.figure {
        let fig = figure(sc, &ws, &mut av, &mut model, &ee);
        plot::render(&fig, &out.join("obstacles.png"), &out.join("obstacles.svg"))?;
    }
    if !quiet {
        println!("obstacles: smallest clearance (m) to each obstacle");
        for c in &s.cases {
            let v: Vec<String> = c
                .min_clearance
                .iter()
                .zip(&c.t_min_clearance)
                .map(|(m, t)| format!("{m:.4} at t = {t:.3} s"))
                .collect();
            println!("  {:<16} {}", c.name, v.join("; "));
        }
    }
    Ok(())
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
    match (c.controller == "ptc", c.disturbed) {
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
fn figure(
    sc: &Scenario,
    ws: &[(&CaseRun, Workspace)],
    av: &mut ObstacleAvoidance,
    model: &mut AnyPlant,
    ee: &(usize, Vector3<f64>),
) -> Figure {
    let mut ws: Vec<&(&CaseRun, Workspace)> = ws.iter().collect();
    ws.sort_by_key(|(c, _)| order_key(c));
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
    let kappa = sc.build_mapping().ok();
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
                let is_ptc = c.controller == "ptc";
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
                    style: style_of(is_ptc, c.disturbed),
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
                t: w.ee.iter().map(|e| e[ix]).collect(),
                y: w.ee.iter().map(|e| e[iy]).collect(),
                style: style_of(c.controller == "ptc", c.disturbed),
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
fn joint_path_panel(sc: &Scenario, ws: &[&(&CaseRun, Workspace)]) -> Panel {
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
            style: style_of(c.controller == "ptc", c.disturbed),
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
