//! The scenario and study layers: round trips, validation errors naming their fields, building
//! once, studies independent of the thread count.

use ptc::control::Itc;
use ptc::plant::AnyPlant;
use ptc::scenario::*;
use ptc::study::{self, StudyOptions};
use ptc::Error;

fn builtin(name: &str) -> Scenario {
    Scenario::builtin(name).unwrap()
}

/// The error of building `sc`, with the field it names.
fn build_err(sc: &Scenario) -> (Error, String) {
    let Err(e) = sc.build() else {
        panic!("accepted: {sc:?}")
    };
    let f = e.field().unwrap_or_default().to_string();
    (e, f)
}

#[test]
fn every_builtin_round_trips_through_toml_and_builds() {
    for name in builtin_names() {
        let sc = builtin(name);
        let text = sc.to_toml().unwrap();
        let back = Scenario::from_toml_str(&text).unwrap();
        assert_eq!(back, sc, "{name}");
        let built = sc.build().unwrap();
        assert_eq!(built.name(), name);
        assert_eq!(built.dof(), sc.initial.q.len());
    }
    assert!(Scenario::builtin("no-such").is_err());
}

#[test]
fn changing_fields_changes_the_toml() {
    let mut sc = builtin("paper-fig2");
    sc.ptc.tau = 10.0;
    sc.ptc.switching.epsilon = Some(0.5);
    sc.simulation.method = MethodSpec::Dopri5;
    sc.cases.controllers = vec![ControllerKind::Ptc];
    sc.itc.obstacles.clear();
    sc.ptc.mapping = MappingSpec::fractional(10.0, 1.0, 1.0);
    let back = Scenario::from_toml_str(&sc.to_toml().unwrap()).unwrap();
    assert_eq!(back, sc);
    let built = back.build().unwrap();
    assert_eq!(built.t_tau(), 10.0);
    assert_eq!(built.t_epsilon(), Some(9.5));
    assert_eq!(study::cases(&built).len(), 1 + sc.monte_carlo.runs);
}

#[test]
fn validation_errors_name_their_field() {
    type Edit = Box<dyn Fn(&mut Scenario)>;
    let cases: Vec<(&str, &str, Edit)> = vec![
        (
            "paper-fig2",
            "ptc.switching.epsilon",
            Box::new(|s| s.ptc.switching.epsilon = Some(25.0)),
        ),
        (
            "paper-fig2",
            "ptc.switching.sigma",
            Box::new(|s| s.ptc.switching.sigma = Some(-1.0)),
        ),
        ("paper-fig2", "ptc.tau", Box::new(|s| s.ptc.tau = -1.0)),
        (
            "paper-fig2",
            "initial.q",
            Box::new(|s| s.initial.q = vec![0.0]),
        ),
        (
            "paper-fig2",
            "initial.dq",
            Box::new(|s| s.initial.dq = vec![0.0, f64::NAN]),
        ),
        (
            "paper-fig2",
            "itc.goal",
            Box::new(|s| s.itc.goal = vec![0.0; 3]),
        ),
        (
            "paper-fig2",
            "itc.p",
            Box::new(|s| s.itc.p = GainSpec::Diagonal(vec![-0.1, 0.1])),
        ),
        (
            "paper-fig2",
            "itc.d",
            Box::new(|s| s.itc.d = GainSpec::Diagonal(vec![-1.0])),
        ),
        (
            "paper-fig2",
            "itc.joint_limits[0].joint",
            Box::new(|s| s.itc.joint_limits[0].joint = 3),
        ),
        (
            "paper-fig2",
            "itc.joint_limits[0].q_max",
            Box::new(|s| s.itc.joint_limits[0].q_min = 0.1),
        ),
        (
            "paper-fig2",
            "monte_carlo.runs",
            Box::new(|s| s.monte_carlo.runs = 0),
        ),
        (
            "paper-fig2",
            "monte_carlo.runs",
            Box::new(|s| s.monte_carlo.runs = MAX_RUNS + 1),
        ),
        (
            "paper-fig2",
            "simulation.t_end",
            Box::new(|s| s.simulation.t_end = -1.0),
        ),
        (
            "paper-fig2",
            "simulation.output_dt",
            Box::new(|s| s.simulation.output_dt = 0.0),
        ),
        (
            "paper-fig2",
            "simulation.h",
            Box::new(|s| s.simulation.method = MethodSpec::Rk4),
        ),
        (
            "paper-fig2",
            "disturbance.value",
            Box::new(|s| s.disturbance = DisturbanceSpec::Constant { value: vec![1.0] }),
        ),
        (
            "paper-fig2",
            "disturbance.sigma",
            Box::new(|s| {
                s.disturbance = DisturbanceSpec::IntegratedNoise {
                    sigma: -1.0,
                    sample_period: 0.01,
                }
            }),
        ),
        (
            "paper-fig2",
            "nominal (degrees of freedom, as [plant])",
            Box::new(|s| {
                // the mimic finger joint locked (a scenario refuses it free), 8 joints left
                s.nominal = Some(PlantSpec::Urdf {
                    file: "builtin:panda".into(),
                    lock: vec![ptc::scenario::LockSpec {
                        joint: "panda_finger_joint2".into(),
                        value: 0.0,
                    }],
                    gravity: None,
                })
            }),
        ),
        (
            "paper-fig2",
            "itc.joint_limits_from_urdf",
            Box::new(|s| {
                s.itc.joint_limits_from_urdf = Some(UrdfLimitsSpec { rho: 0.1, eta: 1.0 })
            }),
        ),
        (
            "planar-obstacle",
            "itc.obstacles[0].radius",
            Box::new(|s| s.itc.obstacles[0].radius = 0.0),
        ),
        (
            "planar-obstacle",
            "itc.obstacles[0].shape",
            Box::new(|s| s.itc.obstacles[0].shape = ShapeKind::Capsule),
        ),
        (
            "planar-obstacle",
            "itc.link_segments[1].link",
            Box::new(|s| s.itc.link_segments[1].link = "link7".into()),
        ),
        (
            "planar-obstacle",
            "itc.goal",
            Box::new(|s| s.itc.goal = s.initial.q.clone()),
        ),
        // the end effector at the disc's centre (inverse kinematics of the 1 m + 1 m arm)
        (
            "planar-obstacle",
            "initial.q",
            Box::new(|s| s.initial.q = vec![0.056, 1.11]),
        ),
        (
            "planar-obstacle",
            "itc.link_segments",
            Box::new(|s| s.itc.obstacles.clear()),
        ),
        (
            "textbook-fl",
            "plant.l1",
            Box::new(|s| {
                if let PlantSpec::TwoLinkPlanar { l1, .. } = &mut s.plant {
                    *l1 = -1.0;
                }
            }),
        ),
    ];
    for (name, field, edit) in cases {
        let mut sc = builtin(name);
        edit(&mut sc);
        let (e, f) = build_err(&sc);
        assert!(
            f == field || e.to_string().contains(field),
            "{name}: expected an error naming `{field}`, got `{f}`: {e}"
        );
    }
}

#[test]
fn files_that_do_not_exist_are_named() {
    let mut sc = builtin("panda-obstacle");
    sc.plant = PlantSpec::Urdf {
        file: "no/such/arm.urdf".into(),
        lock: vec![],
        gravity: None,
    };
    let e = sc.build().unwrap_err();
    assert!(e.to_string().contains("no/such/arm.urdf"), "{e}");
    let e = Scenario::from_file("no/such/scenario.toml").unwrap_err();
    assert!(matches!(e, Error::Io { .. }), "{e}");
}

#[test]
fn every_method_name_is_read_from_a_scenario() {
    use ptc::sim::Method;
    let text = builtin_text("paper-fig2").unwrap();
    for (name, method) in [
        ("auto", Method::Auto),
        ("dopri5", Method::Dopri5),
        ("rodas4", Method::Rodas4),
        ("exprb32", Method::Exprb32),
        ("exprb2", Method::Exprb2),
    ] {
        let t = text.replacen("method = \"auto\"", &format!("method = \"{name}\""), 1);
        let built = Scenario::from_toml_str(&t).unwrap().build().unwrap();
        assert_eq!(built.sim_options().method, method, "{name}");
    }
}

#[test]
fn parse_errors_name_the_field_and_what_was_expected() {
    let text = builtin_text("paper-fig2").unwrap();
    for (from, to, field, what) in [
        (
            "t_end = 50.0",
            "t_end = \"late\"",
            "simulation.t_end",
            "expected f64",
        ),
        (
            "method = \"auto\"",
            "method = \"euler\"",
            "simulation.method",
            "unknown variant",
        ),
        (
            "[simulation]\n",
            "[simulation]\nbogus = 1\n",
            "simulation",
            "bogus",
        ),
        (
            "kind = \"pd-gravity\"",
            "kind = \"lqr\"",
            "itc.kind",
            "computed-torque",
        ),
    ] {
        assert!(text.contains(from), "{from}");
        let e = Scenario::from_toml_str(&text.replacen(from, to, 1)).unwrap_err();
        match &e {
            Error::Parse { field: f, message } => {
                assert!(f.starts_with(field), "{f} for {to}");
                assert!(message.contains(what), "{message}");
            }
            e => panic!("{e:?}"),
        }
    }
}

#[test]
fn a_urdf_is_parsed_once_and_shared() {
    let built = builtin("panda-obstacle").build().unwrap();
    let (AnyPlant::Robot(a), AnyPlant::Robot(b)) = (built.plant(), built.nominal()) else {
        panic!("not a URDF model");
    };
    assert!(std::sync::Arc::ptr_eq(a.model(), b.model()));
    let AnyPlant::Robot(c) = built.ptc_controller().unwrap().model().clone() else {
        panic!()
    };
    assert!(std::sync::Arc::ptr_eq(a.model(), c.model()));
    // eq. 37 from the URDF: every arm joint has finite limits
    assert_eq!(built.itc().joint_limits().unwrap().limits().len(), 7);
}

#[test]
fn only_a_plain_computed_torque_itc_has_an_exact_linear_closed_loop() {
    let fl = builtin("textbook-fl").build().unwrap();
    let q = fl.itc().exact_closed_loop_matrix().expect("Corollary 2");
    assert_eq!(q.nrows(), 4);
    assert_eq!(q[(2, 0)], -4.0);
    assert!(builtin("paper-fig2")
        .build()
        .unwrap()
        .itc()
        .exact_closed_loop_matrix()
        .is_none());
    let mut limited = builtin("textbook-fl");
    limited.itc.joint_limits = builtin("paper-fig2").itc.joint_limits;
    let limited = limited.build().unwrap();
    assert!(limited.itc().exact_closed_loop_matrix().is_none());
}

/// While one thread is held in disturbed run 0 (the first group of cases) until the runs of every
/// other group have finished, the other thread takes them all: no run waits behind another in a
/// sequential piece of work (which would leave the last runs of a study to one thread while the
/// other idles).
#[test]
fn a_study_lets_an_idle_thread_take_every_run_not_yet_started() {
    let mut sc = builtin("paper-fig2");
    sc.monte_carlo.runs = 30;
    sc.cases.nominal = false;
    let built = sc.build().unwrap();
    let total = study::cases(&built).len();
    let finished = crate::common::Finished::default();
    let first = std::sync::atomic::AtomicBool::new(true);
    let waited = std::sync::Mutex::new(None);
    // called for the cases of disturbed run 0 (the only written ones here), before `progress`
    let on_written = |_: &study::CaseRun| {
        if first.swap(false, std::sync::atomic::Ordering::SeqCst) {
            // the held case and its group's other case cannot finish meanwhile
            *waited.lock().unwrap() = Some(finished.wait_for(total - 2));
        }
    };
    let progress = || finished.add();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    let result = pool.install(|| {
        study::run(
            &built,
            &StudyOptions {
                progress: Some(&progress),
                on_written: Some(&on_written),
                ..StudyOptions::default()
            },
        )
        .unwrap()
    });
    assert_eq!(result.cases.len(), total);
    assert_eq!(
        *waited.lock().unwrap(),
        Some(true),
        "the held thread waited in vain: runs were held behind it"
    );
}

#[test]
fn a_study_is_the_same_on_one_and_two_threads() {
    let mut sc = builtin("paper-fig2");
    sc.monte_carlo.runs = 4;
    let built = sc.build().unwrap();
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| study::run(&built, &StudyOptions::default()).unwrap())
    };
    let (a, b) = (run(1), run(2));
    assert_eq!(a.cases.len(), 2 + 2 * 4);
    for (x, y) in a.cases.iter().zip(&b.cases) {
        assert_eq!(x.case, y.case);
        assert_eq!(x.solution.trajectory, y.solution.trajectory);
        assert_eq!(x.solution.stats, y.solution.stats);
    }
    let mut sa = a.summary.clone();
    let mut sb = b.summary.clone();
    sa.wall_seconds = 0.0;
    sb.wall_seconds = 0.0;
    for s in [&mut sa, &mut sb] {
        for c in &mut s.cases {
            c.wall_seconds = 0.0;
        }
        if let Some(m) = &mut s.monte_carlo {
            m.wall_seconds = 0.0;
        }
    }
    assert_eq!(sa, sb);
    // the paper's claims, read from the summary
    let ptc = sa.case("ptc-nominal").unwrap();
    assert!(ptc.error_at_switch.unwrap() < 1e-8);
    assert!(sa.case("itc-nominal").unwrap().error_at_tau.unwrap() > 0.1);
    let mc = sa.monte_carlo.as_ref().unwrap();
    assert_eq!(mc.runs, 4);
    assert!(mc.ptc.unwrap().max.unwrap() < 1e-4);
    assert!(mc.itc.unwrap().p50.unwrap() > 1e-2);
    assert!(a.failures().is_empty());
}

/// A study runs the controllers of one disturbed run on the disturbance it generates once for
/// them; every case equals the same case run alone, which generates its own (with runs that
/// record their whole output and runs that do not, and in a sampled loop, whose noise draws
/// from the same seed).
#[test]
fn a_study_s_cases_equal_each_case_run_alone() {
    for sampled in [false, true] {
        let mut sc = builtin("paper-fig2");
        sc.monte_carlo.runs = 3;
        sc.monte_carlo.figure_runs = 1;
        sc.simulation.t_end = 22.0;
        if sampled {
            sc.sampling = Some(SamplingSpec {
                period: 0.005,
                delay: 1,
                resolution: vec![],
                velocity: VelocitySpec::Measured,
                filter: None,
                position_noise: 1e-4,
                velocity_noise: 1e-3,
                jitter: 1e-4,
            });
        }
        let built = sc.build().unwrap();
        let r = study::run(&built, &StudyOptions::default()).unwrap();
        assert_eq!(r.cases.len(), 2 + 2 * 3);
        let mut seeds = std::collections::BTreeSet::new();
        for c in &r.cases {
            let full = c.case.index.is_none_or(|i| i < 1);
            let alone = study::run_case(&built, &c.case, full).unwrap();
            assert_eq!(
                c.solution.trajectory, alone.solution.trajectory,
                "{:?}",
                c.case
            );
            assert_eq!(c.solution.stats, alone.solution.stats, "{:?}", c.case);
            assert_eq!(c.solution.max_abs_torque, alone.solution.max_abs_torque);
            seeds.extend(c.case.seed);
        }
        // three disturbances, each shared by an ITC and a PTC run
        assert_eq!(seeds.len(), 3);
    }
}

#[test]
fn runs_that_are_not_drawn_record_only_what_the_summary_needs() {
    let mut sc = builtin("textbook-fl");
    sc.monte_carlo.runs = 3;
    sc.monte_carlo.figure_runs = 1;
    let r = sc.build().unwrap().run().unwrap();
    let disturbed: Vec<_> = r.cases.iter().filter(|c| c.case.disturbed).collect();
    assert_eq!(disturbed.len(), 6);
    for c in disturbed {
        let len = c.solution.trajectory.len();
        if c.case.index == Some(0) {
            assert!(len > 100, "{len}");
        } else {
            // t0, t_s, t0 + τ, t_end
            assert!(len <= 4, "{len}");
        }
    }
}

#[test]
fn the_error_at_switch_is_taken_at_each_case_s_own_latched_switch() {
    // state switching latches before the scheduled t0 + τ − ε
    let mut sc = builtin("textbook-fl");
    sc.ptc.switching.sigma = Some(1e-3);
    sc.monte_carlo.runs = 1;
    let r = sc.build().unwrap().run().unwrap();
    let scheduled = r.summary.t_switch.unwrap();
    let ptc = r.summary.case("ptc-nominal").unwrap();
    let ts = ptc.t_switch.unwrap();
    assert!(ts < scheduled - 1e-3, "{ts} vs {scheduled}");
    // ‖[q − q_d; q̇]‖ = σ at the latch, so ‖q − q_d‖ ≤ σ there (up to the output's interpolation)
    let e = ptc.error_at_switch.unwrap();
    assert!(e <= 1.05e-3, "{e}");
    let run = r.case("ptc-nominal").unwrap();
    let at_scheduled =
        ptc::study::error_at(&run.solution.trajectory, &sc.itc.goal, scheduled).unwrap();
    assert!((e - at_scheduled).abs() > 1e-6, "{e} {at_scheduled}");
}

#[test]
fn huge_monte_carlo_counts_are_errors_without_overflow() {
    // the count of full-output runs is taken before `monte_carlo.runs` meets MAX_RUNS: it
    // overflowed (a panic with overflow checks) for counts near 2⁶³
    let mut sc = builtin("paper-fig2");
    sc.monte_carlo.runs = i64::MAX as usize;
    sc.monte_carlo.figure_runs = i64::MAX as usize;
    let (_, f) = build_err(&sc);
    assert!(
        f == "monte_carlo.figure_runs" || f == "monte_carlo.runs",
        "{f}"
    );
    sc.monte_carlo.runs = usize::MAX;
    sc.monte_carlo.figure_runs = usize::MAX;
    let (_, f) = build_err(&sc);
    assert!(
        f == "monte_carlo.figure_runs" || f == "monte_carlo.runs",
        "{f}"
    );
}
