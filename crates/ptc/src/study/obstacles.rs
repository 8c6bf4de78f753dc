//! Workspace metrics of a scenario with obstacles: the clearance to each obstacle and the
//! end-effector path along each written case, and the smallest clearances.

use super::{CaseRun, StudyResult};
use crate::plant::{AnyPlant, Kinematics};
use crate::scenario::{BuiltScenario, ObstacleSpec};
use nalgebra::Point3;
use serde::Serialize;

/// The clearances and the end-effector path of one case, on its output instants.
#[derive(Debug, Clone, PartialEq)]
pub struct CaseWorkspace {
    /// Times (s).
    pub t: Vec<f64>,
    /// The smallest distance between each obstacle and the segments it acts on (m), one row per
    /// sample, one column per obstacle.
    pub clearance: Vec<Vec<f64>>,
    /// End-effector position (m), one per sample.
    pub end_effector: Vec<[f64; 3]>,
}

impl CaseWorkspace {
    /// The smallest clearance to each obstacle (m) and when it occurred (s).
    #[must_use]
    pub fn min_clearance(&self) -> (Vec<f64>, Vec<f64>) {
        let k = self.clearance.first().map_or(0, Vec::len);
        let mut min_c = vec![f64::INFINITY; k];
        let mut t_min = vec![f64::NAN; k];
        for (t, r) in self.t.iter().zip(&self.clearance) {
            for j in 0..k {
                if r[j] < min_c[j] {
                    min_c[j] = r[j];
                    t_min[j] = *t;
                }
            }
        }
        (min_c, t_min)
    }

    /// The end-effector position at the output instant `t`, if there is one (to `1e-9` relative).
    #[must_use]
    pub fn end_effector_at(&self, t: f64) -> Option<[f64; 3]> {
        self.t
            .iter()
            .position(|&x| (x - t).abs() <= 1e-9 * t.abs().max(1.0))
            .map(|i| self.end_effector[i])
    }
}

/// The smallest clearances of one case.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CaseClearance {
    /// The case (`itc-nominal`, ...).
    pub name: String,
    /// Smallest clearance to each obstacle (m).
    pub min_clearance: Vec<f64>,
    /// When it occurred (s).
    pub t_min_clearance: Vec<f64>,
    /// End-effector position at `t0 + τ` (m).
    pub end_effector_at_tau: Option<[f64; 3]>,
    /// End-effector position at the end, if the run reached it (m).
    pub end_effector_at_end: Option<[f64; 3]>,
    /// The file the clearances were written to, if a writer set it.
    pub clearance_csv: String,
    /// The file the end-effector path was written to, if a writer set it.
    pub path_csv: String,
}

/// The workspace summary of a study with obstacles (written as `obstacles.json` by `ptc run`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ObstacleSummary {
    /// The obstacles, as given.
    pub obstacles: Vec<ObstacleSpec>,
    /// The end-effector position at the goal (m).
    pub goal_end_effector: [f64; 3],
    /// Each written case.
    pub cases: Vec<CaseClearance>,
}

/// The workspace metrics of a study: a [`CaseWorkspace`] per written case (in the order of
/// [`StudyResult::written`]) and their summary.
#[derive(Debug, Clone, PartialEq)]
pub struct ObstacleReport {
    /// Per written case.
    pub workspaces: Vec<CaseWorkspace>,
    /// The summary.
    pub summary: ObstacleSummary,
}

/// The clearances and end-effector path along `run`; `None` for a scenario without obstacles.
#[must_use]
pub fn case_workspace(built: &BuiltScenario, run: &CaseRun) -> Option<CaseWorkspace> {
    let mut av = built.itc().avoidance()?.clone();
    let (link, point) = built.end_effector()?;
    let mut model: AnyPlant = built.plant().clone();
    let tr = &run.solution.trajectory;
    let mut out = CaseWorkspace {
        t: tr.t.clone(),
        clearance: Vec::with_capacity(tr.len()),
        end_effector: Vec::with_capacity(tr.len()),
    };
    let mut row = vec![0.0; av.obstacles().len()];
    for i in 0..tr.len() {
        let q = tr.q_at(i);
        av.clearances(&mut model, q, &mut row);
        out.clearance.push(row.clone());
        let p = model.link_pose(q, link) * Point3::from(point);
        out.end_effector.push([p.x, p.y, p.z]);
    }
    Some(out)
}

/// The workspace metrics of every written case of a study; `None` without obstacles.
#[must_use]
pub fn obstacle_report(built: &BuiltScenario, result: &StudyResult) -> Option<ObstacleReport> {
    let (link, point) = built.end_effector()?;
    let t_tau = built.t_tau();
    let t_end = built.spec().simulation.t_end;
    let mut workspaces = Vec::new();
    let mut cases = Vec::new();
    for c in result.written() {
        let w = case_workspace(built, c)?;
        let (min_clearance, t_min_clearance) = w.min_clearance();
        cases.push(CaseClearance {
            name: c.case.name(),
            min_clearance,
            t_min_clearance,
            end_effector_at_tau: w.end_effector_at(t_tau),
            end_effector_at_end: w
                .t
                .last()
                .filter(|&&t| t >= t_end)
                .and_then(|_| w.end_effector.last().copied()),
            clearance_csv: String::new(),
            path_csv: String::new(),
        });
        workspaces.push(w);
    }
    let mut model = built.plant().clone();
    let g = model.link_pose(built.goal(), link) * Point3::from(point);
    Some(ObstacleReport {
        workspaces,
        summary: ObstacleSummary {
            obstacles: built.spec().itc.obstacles.clone(),
            goal_end_effector: [g.x, g.y, g.z],
            cases,
        },
    })
}
