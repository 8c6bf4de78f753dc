//! Regression tests of the reliability classes: budgets, inputs refused at build time instead of
//! hanging, panicking or being accepted silently, URDF and data-file checks, input files that
//! must be regular.

use ptc::plant::urdf::reference::{check, check_tolerance, Reference};
use ptc::plant::urdf::RobotModel;
use ptc::scenario::*;
use ptc::sim::disturbance::{Disturbance, PiecewiseLinear, Sinusoid};
use ptc::sim::{Failure, Status};
use ptc::study::{self, StudyOptions};
use ptc::Error;

fn builtin(name: &str) -> Scenario {
    Scenario::builtin(name).unwrap()
}

/// The build error's text; panics if the build succeeds.
fn build_err(sc: &Scenario) -> String {
    match sc.build() {
        Ok(_) => panic!("scenario {} was accepted", sc.name),
        Err(e) => e.to_string(),
    }
}

fn assert_names(e: &str, field: &str) {
    assert!(
        e.contains(field),
        "expected an error naming `{field}`, got: {e}"
    );
}

fn nominal_only(sc: &mut Scenario) {
    sc.cases.disturbed = false;
    sc.output.figure = false;
}

#[test]
fn step_budget_stops_the_run_as_a_failure_with_the_trajectory_kept() {
    let mut sc = builtin("paper-fig2");
    nominal_only(&mut sc);
    sc.simulation.max_steps = 50;
    let r = sc.build().unwrap().run().unwrap();
    for c in &r.cases {
        match &c.solution.status {
            Status::Failed(f @ Failure::StepBudget { steps: 50, t }) => {
                assert!(*t > 0.0 && *t < sc.simulation.t_end);
                assert!(f.to_string().contains("simulation.max_steps"), "{f}");
            }
            s => panic!(
                "{}: expected the step budget to run out, got {s:?}",
                c.case.name()
            ),
        }
        assert!(c.solution.trajectory.len() > 1, "trajectory kept");
        assert_eq!(c.solution.stats.steps, 50);
    }
    assert!(r
        .summary
        .cases
        .iter()
        .all(|c| c.status.contains("step budget")));
}

#[test]
fn wall_clock_budget_stops_the_run_as_a_failure() {
    let mut sc = builtin("paper-fig2");
    nominal_only(&mut sc);
    sc.simulation.max_wall_seconds = Some(1e-9);
    let r = sc.build().unwrap().run().unwrap();
    for c in &r.cases {
        assert!(
            matches!(
                c.solution.status,
                Status::Failed(Failure::WallBudget { .. })
            ),
            "{:?}",
            c.solution.status
        );
        assert!(c
            .solution
            .status
            .to_string()
            .contains("simulation.max_wall_seconds"));
        assert!(!c.solution.trajectory.is_empty());
    }
}

#[test]
fn budgets_are_validated_and_default_to_the_documented_values() {
    let sc = builtin("paper-fig2");
    assert_eq!(sc.simulation.max_steps, ptc::sim::DEFAULT_MAX_STEPS);
    assert_eq!(sc.simulation.max_wall_seconds, None);
    let mut bad = sc.clone();
    bad.simulation.max_steps = 0;
    assert_names(&build_err(&bad), "simulation.max_steps");
    for rtol in [1e-20, 0.5, f64::INFINITY] {
        let mut bad = sc.clone();
        bad.simulation.rtol = rtol;
        assert_names(&build_err(&bad), "simulation.rtol");
    }
    let mut bad = sc.clone();
    bad.simulation.atol = f64::NAN;
    assert_names(&build_err(&bad), "simulation.atol");
    let mut bad = sc.clone();
    bad.simulation.max_wall_seconds = Some(f64::NAN);
    assert_names(&build_err(&bad), "simulation.max_wall_seconds");
    let text = builtin_text("paper-fig2").unwrap().replace(
        "output_dt = 0.01",
        "output_dt = 0.01\nmax_steps = 1234\nmax_wall_seconds = 60.0",
    );
    let sc = Scenario::from_toml_str(&text).unwrap();
    assert_eq!(sc.simulation.max_steps, 1234);
    assert_eq!(sc.simulation.max_wall_seconds, Some(60.0));
    assert_eq!(Scenario::from_toml_str(&sc.to_toml().unwrap()).unwrap(), sc);
}

#[test]
fn a_ptc_without_switching_is_refused_unless_the_run_ends_before_tau() {
    let mut sc = builtin("paper-fig2");
    sc.ptc.switching = SwitchingSpec::default();
    assert_names(&build_err(&sc), "ptc.switching");
    sc.ptc.switching.sigma = Some(0.0);
    let e = build_err(&sc);
    assert_names(&e, "ptc.switching");
    assert!(e.contains("sigma = 0"), "{e}");
    // ends before t0 + τ = 20 s: nothing singular is reached
    sc.simulation.t_end = 19.5;
    sc.build().unwrap();
    // the ITC alone needs no switching
    let mut sc = builtin("paper-fig2");
    sc.ptc.switching = SwitchingSpec::default();
    sc.cases.controllers = vec![ControllerKind::Itc];
    sc.build().unwrap();
    // Algorithm 1 chooses ε itself
    let mut sc = builtin("paper-fig2");
    sc.ptc.switching = SwitchingSpec::default();
    sc.build_for_design().unwrap();
}

#[test]
fn cases_and_times_that_make_no_sense_are_refused() {
    let mut sc = builtin("paper-fig2");
    sc.cases.controllers.clear();
    assert_names(&build_err(&sc), "cases.controllers");
    let mut sc = builtin("paper-fig2");
    sc.cases.controllers = vec![ControllerKind::Ptc, ControllerKind::Ptc];
    let e = build_err(&sc);
    assert_names(&e, "cases.controllers");
    assert!(e.contains("twice"), "{e}");
    let mut sc = builtin("paper-fig2");
    sc.cases.nominal = false;
    sc.cases.disturbed = false;
    assert_names(&build_err(&sc), "cases");
    for t0 in [-1.0, 50.0, 60.0] {
        let mut sc = builtin("paper-fig2");
        sc.ptc.t0 = Some(t0);
        assert_names(&build_err(&sc), "ptc.t0");
    }
}

#[test]
fn goal_and_initial_state_must_respect_the_joint_limits() {
    // joint 2 limited to ±3° with an influence of 0.5°
    let mut sc = builtin("paper-fig2");
    sc.itc.goal[1] = 0.05; // inside the limits but within ρ of q_max: not an equilibrium
    let e = build_err(&sc);
    assert_names(&e, "itc.goal[1]");
    assert!(e.contains("equilibrium"), "{e}");
    let mut sc = builtin("paper-fig2");
    sc.itc.goal[1] = 0.2;
    assert_names(&build_err(&sc), "itc.goal[1]");
    let mut sc = builtin("paper-fig2");
    sc.initial.q[1] = 0.06; // beyond q_max: eq. 37 is singular
    assert_names(&build_err(&sc), "initial.q[1]");
    let mut sc = builtin("paper-fig2");
    sc.initial.q[1] = 0.052;
    sc.build().unwrap();
}

#[test]
fn scenario_names_cannot_hold_paths() {
    for name in [
        "../../x", "/tmp/x", "a/b", "..", ".hidden", "", "a\\b", "x\0y",
    ] {
        let mut sc = builtin("paper-fig2");
        sc.name = name.into();
        assert_names(&build_err(&sc), "`name`");
    }
    let mut sc = builtin("paper-fig2");
    sc.name = "paper-fig2_v1.2".into();
    sc.build().unwrap();
}

#[test]
fn outputs_beyond_memory_are_refused_before_allocating() {
    let mut sc = builtin("paper-fig2");
    sc.simulation.output_dt = 50.0 / 1e8; // the cap of old: 1e8 instants of 9 values
    assert_names(&build_err(&sc), "simulation.output_dt");
    let mut sc = builtin("paper-fig2");
    sc.disturbance = DisturbanceSpec::IntegratedNoise {
        sigma: 0.1,
        sample_period: 50.0 / 5e7,
    };
    assert_names(&build_err(&sc), "disturbance.sample_period");
    // 20 full-output runs of 1e6 instants each
    let mut sc = builtin("paper-fig2");
    sc.simulation.output_dt = 50.0 / 1e6;
    assert_names(&build_err(&sc), "monte_carlo.figure_runs");
    let mut sc = builtin("paper-fig2");
    sc.monte_carlo.runs = MAX_RUNS + 1;
    assert_names(&build_err(&sc), "monte_carlo.runs");
}

const BASE_ONLY: &str = r#"<robot name="base"><link name="base_link"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link></robot>"#;

fn urdf_scenario(dir: &std::path::Path, urdf: &str, lock: Vec<LockSpec>) -> Scenario {
    std::fs::write(dir.join("robot.urdf"), urdf).unwrap();
    let mut sc = builtin("paper-fig2");
    sc.plant = PlantSpec::Urdf {
        file: "robot.urdf".into(),
        lock,
        gravity: None,
    };
    sc.itc.joint_limits.clear();
    sc.base_dir = dir.to_path_buf();
    sc
}

fn tmp(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("ptc-rel-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn a_model_without_degrees_of_freedom_is_an_error_not_a_panic() {
    let dir = tmp("zero-dof");
    let sc = urdf_scenario(&dir, BASE_ONLY, vec![]);
    assert_names(&build_err(&sc), "0 degrees of freedom");
    assert!(sc.build_for_design().is_err());
    let locked = ptc::plant::urdf::BUILTIN_URDF[1].1;
    let sc = urdf_scenario(
        &dir,
        locked,
        vec![
            LockSpec {
                joint: "joint1".into(),
                value: 0.0,
            },
            LockSpec {
                joint: "joint2".into(),
                value: 0.0,
            },
        ],
    );
    assert_names(&build_err(&sc), "0 degrees of freedom");
    let e = ptc::control::check_negative_definite("p", &nalgebra::DMatrix::zeros(0, 0), 0);
    assert!(e.is_err());
}

#[test]
fn boxed_disturbances_forward_the_rate() {
    let s = Sinusoid::new(vec![1.0, 2.0], vec![3.0, 0.5], vec![0.0, 0.1]).unwrap();
    let b: Box<dyn Disturbance> = Box::new(s.clone());
    let (mut r1, mut r2) = ([0.0; 2], [0.0; 2]);
    assert!(s.rate(0.7, &mut r1));
    assert!(
        b.rate(0.7, &mut r2),
        "Box<dyn Disturbance> gives the exact rate"
    );
    assert_eq!(r1, r2);
}

#[test]
fn input_files_must_be_regular_files() {
    let dir = tmp("fifo");
    let fifo = dir.join("scenario.toml");
    let ok = std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap();
    assert!(ok.success());
    // a FIFO without a writer would block a reader forever
    let e = Scenario::from_file(&fifo).unwrap_err().to_string();
    assert!(e.contains("not a regular file"), "{e}");
    let e = Scenario::from_file("/dev/zero").unwrap_err().to_string();
    assert!(e.contains("not a regular file"), "{e}");
    let e = RobotModel::from_urdf_file(&fifo).unwrap_err().to_string();
    assert!(e.contains("not a regular file"), "{e}");
    let mut sc = builtin("paper-fig2");
    sc.disturbance = DisturbanceSpec::Csv {
        file: "scenario.toml".into(),
    };
    sc.base_dir = dir.clone();
    assert!(build_err(&sc).contains("not a regular file"));
    let e = ptc::error::read_input_file(&dir).unwrap_err().to_string();
    assert!(e.contains("not a regular file"), "{e}");
}

fn link(name: &str, inertial: &str) -> String {
    format!(r#"<link name="{name}"><inertial>{inertial}</inertial></link>"#)
}
const INERTIAL: &str = r#"<origin xyz="0 0 0.5"/><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.01" ixy="0" ixz="0" iyz="0"/>"#;

fn revolute(name: &str, parent: &str, child: &str, extra: &str) -> String {
    format!(
        r#"<joint name="{name}" type="revolute"><parent link="{parent}"/><child link="{child}"/><origin xyz="0 0 1"/>{extra}</joint>"#
    )
}

fn one_joint(inertial: &str, joint_extra: &str) -> String {
    format!(
        r#"<robot name="r">{}{}{}</robot>"#,
        link("base", INERTIAL),
        link("l1", inertial),
        revolute("j1", "base", "l1", joint_extra)
    )
}

#[test]
fn urdf_long_chains_and_deep_nesting_do_not_overflow_the_stack() {
    // 12 000 links in a chain: the tree walk is iterative
    let n = 12_000;
    let mut s = String::from(r#"<robot name="chain">"#);
    s += &link("l0", INERTIAL);
    for k in 1..=n {
        s += &link(&format!("l{k}"), INERTIAL);
        s += &revolute(
            &format!("j{k}"),
            &format!("l{}", k - 1),
            &format!("l{k}"),
            r#"<axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/>"#,
        );
    }
    s += "</robot>";
    let handle = std::thread::Builder::new()
        .stack_size(1 << 20)
        .spawn(move || RobotModel::from_urdf_str(&s).map(|m| m.dof()))
        .unwrap();
    assert_eq!(handle.join().unwrap().unwrap(), n);
    // deeply nested XML is refused before the (recursive) parser sees it
    let deep = format!(
        r#"<robot name="d">{}{}</robot>"#,
        "<a>".repeat(100_000),
        "</a>".repeat(100_000)
    );
    let e = RobotModel::from_urdf_str(&deep).unwrap_err().to_string();
    assert!(e.contains("nested deeper"), "{e}");
}

#[test]
fn urdf_values_that_no_body_has_are_refused() {
    let limit = r#"<axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/>"#;
    RobotModel::from_urdf_str(&one_joint(INERTIAL, limit)).unwrap();
    let nan_origin = INERTIAL.replace(r#"xyz="0 0 0.5""#, r#"xyz="0 NaN 0.5""#);
    let e = RobotModel::from_urdf_str(&one_joint(&nan_origin, limit))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("inertial origin") && e.contains("non-finite"),
        "{e}"
    );
    let inf_rpy = INERTIAL.replace(
        r#"<origin xyz="0 0 0.5"/>"#,
        r#"<origin xyz="0 0 0.5" rpy="inf 0 0"/>"#,
    );
    assert!(RobotModel::from_urdf_str(&one_joint(&inf_rpy, limit)).is_err());
    // positive definite but izz > ixx + iyy: no mass distribution has these moments
    let tri = INERTIAL.replace(r#"izz="0.01""#, r#"izz="0.5""#);
    let e = RobotModel::from_urdf_str(&one_joint(&tri, limit))
        .unwrap_err()
        .to_string();
    assert!(e.contains("triangle inequality"), "{e}");
    let heavy = INERTIAL.replace(r#"<mass value="1"/>"#, r#"<mass value="1e300"/>"#);
    assert!(RobotModel::from_urdf_str(&one_joint(&heavy, limit)).is_err());
    // a huge axis is a huge axis, not "zero length"; it normalises
    let m = RobotModel::from_urdf_str(&one_joint(
        INERTIAL,
        &limit.replace(r#"xyz="0 1 0""#, r#"xyz="0 1e200 1e200""#),
    ))
    .unwrap();
    assert!((m.joint_axes()[0].norm() - 1.0).abs() < 1e-12);
    let e = RobotModel::from_urdf_str(&one_joint(
        INERTIAL,
        &limit.replace(r#"xyz="0 1 0""#, r#"xyz="0 inf 0""#),
    ))
    .unwrap_err()
    .to_string();
    assert!(e.contains("non-finite"), "{e}");
}

#[test]
fn urdf_joints_without_limit_are_unlimited_and_mimic_joints_must_be_locked() {
    let m = RobotModel::from_urdf_str(&one_joint(INERTIAL, r#"<axis xyz="0 1 0"/>"#)).unwrap();
    let l = m.joint_limits()[0];
    assert_eq!(
        (l.lower, l.upper),
        (f64::NEG_INFINITY, f64::INFINITY),
        "not [0, 0]"
    );
    // the Panda's second finger mimics the first: a scenario must lock it
    let panda = RobotModel::builtin("panda").unwrap();
    assert_eq!(
        panda
            .joints()
            .find(|j| j.name == "panda_finger_joint2")
            .unwrap()
            .mimic
            .as_deref(),
        Some("panda_finger_joint1")
    );
    let mut sc = builtin("panda-obstacle");
    if let PlantSpec::Urdf { lock, .. } = &mut sc.plant {
        lock.retain(|l| l.joint != "panda_finger_joint2");
    }
    sc.nominal = None;
    let e = build_err(&sc);
    assert!(
        e.contains("panda_finger_joint2") && e.contains("mimic"),
        "{e}"
    );
}

#[test]
fn a_malformed_first_data_line_of_a_disturbance_table_is_an_error() {
    let e = PiecewiseLinear::from_csv("0.0,abc\n1.0,2.0\n", 1)
        .unwrap_err()
        .to_string();
    assert!(e.contains("line 1") && e.contains("abc"), "{e}");
    let e = PiecewiseLinear::from_csv("0.0,1.0x\n1.0,2.0\n", 1)
        .unwrap_err()
        .to_string();
    assert!(e.contains("line 1"), "{e}");
    // a header (no number in it) is still skipped, also after comments
    let t = PiecewiseLinear::from_csv("# recorded\nt,d1\n0,1\n1,2\n", 1).unwrap();
    assert_eq!(t.times(), &[0.0, 1.0]);
    // only the first line can be a header
    assert!(PiecewiseLinear::from_csv("t,d1\n0,1\nt,d1\n1,2\n", 1).is_err());
}

fn pendulum_reference() -> String {
    let p = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../reference/double-pendulum-pinocchio.json"
    );
    std::fs::read_to_string(p).unwrap()
}

#[test]
fn reference_checks_refuse_empty_or_non_finite_references_and_absurd_tolerances() {
    let model = RobotModel::builtin("double-pendulum").unwrap();
    let text = pendulum_reference();
    let r = Reference::from_json_str(&text).unwrap();
    assert!(check(&model, &r, 1e-9).unwrap().passed(1e-9));
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["samples"] = serde_json::json!([]);
    let e = Reference::from_json_str(&v.to_string())
        .unwrap_err()
        .to_string();
    assert!(e.contains("empty"), "{e}");
    // 1e999 reads as infinity
    let bad = text.replacen("\"q\": [", "\"q\": [1e999, ", 1);
    let bad = if bad == text {
        text.replacen("\"q\":[", "\"q\":[1e999,", 1)
    } else {
        bad
    };
    let e = Reference::from_json_str(&bad).unwrap_err().to_string();
    assert!(
        e.contains("non-finite") || e.contains("out of range"),
        "{e}"
    );
    for tol in [-1.0, f64::NAN, 1.0, 1e9, f64::INFINITY] {
        assert!(check_tolerance("--tol", tol).is_err(), "{tol}");
        assert!(check(&model, &r, tol).is_err());
    }
    // a state where the model's values overflow gives NaN errors, which fail
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["samples"][0]["v"] = serde_json::json!([1e300, 1e300]);
    let r = Reference::from_json_str(&v.to_string()).unwrap();
    let rep = check(&model, &r, 1e-9).unwrap();
    assert!(!rep.passed(1e-9), "{rep}");
}

#[test]
fn a_cancelled_study_returns_what_finished() {
    let sc = builtin("paper-fig2");
    let built = sc.build().unwrap();
    let cancel = ptc::sim::CancelFlag::new();
    cancel.cancel();
    let r = study::run(
        &built,
        &StudyOptions {
            cancel: Some(&cancel),
            ..StudyOptions::default()
        },
    )
    .unwrap();
    assert!(r.interrupted);
    assert!(r.cases.is_empty());
    // and the written cases are handed over as they finish
    let mut sc = builtin("paper-fig2");
    sc.monte_carlo.runs = 2;
    let built = sc.build().unwrap();
    let seen = std::sync::Mutex::new(Vec::new());
    let on = |c: &study::CaseRun| seen.lock().unwrap().push(c.case.name());
    let r = study::run(
        &built,
        &StudyOptions {
            on_written: Some(&on),
            ..StudyOptions::default()
        },
    )
    .unwrap();
    assert!(!r.interrupted);
    let mut seen = seen.into_inner().unwrap();
    seen.sort();
    assert_eq!(
        seen,
        [
            "itc-disturbed",
            "itc-nominal",
            "ptc-disturbed",
            "ptc-nominal"
        ]
    );
}

#[test]
fn non_finite_torques_are_not_hidden_in_the_summary() {
    let mut s = builtin("paper-fig2")
        .build()
        .unwrap()
        .run()
        .unwrap()
        .summary;
    s.cases[0].max_abs_torque = vec![f64::NAN, f64::INFINITY];
    let v = serde_json::to_value(&s).unwrap();
    assert_eq!(
        v["cases"][0]["max_abs_torque"],
        serde_json::json!(["NaN", "inf"])
    );
    let _ = Error::Data(String::new());
}

/// A run in progress stops soon after its cancellation flag is set, as a failure that says so,
/// keeping its trajectory up to then; one whose flag is never set runs on.
#[test]
fn a_cancelled_run_stops_in_progress() {
    let built = builtin("paper-fig2").build().unwrap();
    let mut opts = built.sim_options().clone();
    // fixed steps of 1 µs over 50 s: 5·10⁷ steps, far longer than the 0.1 s before the flag is set
    opts.method = ptc::sim::Method::Rk4 { h: 1e-6 };
    opts.max_steps = u64::MAX;
    let flag = ptc::sim::CancelFlag::new();
    opts.cancel = Some(flag.clone());
    let setter = std::thread::spawn(move || {
        std::thread::sleep(std::time::Duration::from_millis(100));
        flag.cancel();
    });
    let mut plant = built.plant().clone();
    let mut ctrl = built
        .controller(ptc::scenario::ControllerKind::Ptc)
        .unwrap();
    let sol = ptc::sim::simulate(
        &mut plant,
        &mut ctrl,
        &built.no_disturbance(),
        built.q0(),
        built.dq0(),
        &opts,
    )
    .unwrap();
    setter.join().unwrap();
    match &sol.status {
        ptc::sim::Status::Failed(f @ ptc::sim::Failure::Cancelled { t }) => {
            assert!(*t > 0.0 && *t < opts.t_end, "{t}");
            assert_eq!(f.to_string(), format!("cancelled at t = {t} s"));
        }
        s => panic!("not cancelled: {s:?}"),
    }
    let last = sol.trajectory.t.last().copied().unwrap();
    assert!(last > 0.0 && last < opts.t_end, "{last}");
}

#[test]
fn a_disturbance_table_of_one_row_is_held_at_every_time() {
    let t = PiecewiseLinear::from_csv("t,d1,d2\n1.0,2.0,3.0\n", 2).unwrap();
    let mut out = [0.0; 2];
    // a NaN time read past the single row before
    for x in [f64::NAN, 0.0, 1.0, 2.0] {
        t.eval(x, &mut out);
        assert_eq!(out, [2.0, 3.0], "t = {x}");
        assert!(t.rate(x, &mut out));
        assert_eq!(out, [0.0, 0.0], "t = {x}");
    }
    assert_eq!(t.next_kink(f64::NAN), None);
    assert_eq!(t.next_kink(0.0), Some(1.0));
    assert_eq!(t.next_kink(1.0), None);
}
