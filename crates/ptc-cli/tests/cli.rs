//! End-to-end tests of the `ptc` command.

use std::path::{Path, PathBuf};
use std::process::Command;

fn ptc() -> Command {
    Command::new(env!("CARGO_BIN_EXE_ptc"))
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("ptc-cli-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn show_paper() -> String {
    let out = ptc()
        .args(["scenario", "show", "paper-fig2"])
        .output()
        .unwrap();
    assert!(out.status.success());
    String::from_utf8(out.stdout).unwrap()
}

#[test]
fn run_paper_fig2_writes_every_output() {
    let dir = tmp("fig2");
    let out = ptc()
        .args(["run", "--runs", "3", "--quiet", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let s = json(&dir.join("summary.json"));
    assert_eq!(s["scenario"], "paper-fig2");
    assert_eq!(s["tau"], 20.0);
    assert_eq!(s["t_switch"], 19.0);
    let cases = s["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 4);
    for c in cases {
        for k in [
            "controller",
            "disturbed",
            "seed",
            "error_at_switch",
            "error_at_tau",
            "error_at_end",
            "max_abs_torque",
            "steps",
            "rhs_evaluations",
            "wall_seconds",
            "status",
        ] {
            assert!(c.get(k).is_some(), "case lacks {k}: {c}");
        }
        assert_eq!(c["status"], "completed");
        let name = format!(
            "{}-{}",
            c["controller"].as_str().unwrap(),
            if c["disturbed"].as_bool().unwrap() {
                "disturbed"
            } else {
                "nominal"
            }
        );
        let csv = std::fs::read_to_string(dir.join(format!("{name}.csv"))).unwrap();
        let mut lines = csv.lines();
        assert_eq!(lines.next().unwrap(), "t,q1,q2,dq1,dq2,u1,u2,d1,d2");
        assert_eq!(lines.count(), 5001 + 2 - 2, "grid of 0.01 s from 0 to 50 s");
        // 19 and 20 are grid points
    }
    let ptc_nom = cases
        .iter()
        .find(|c| c["controller"] == "ptc" && c["disturbed"] == false)
        .unwrap();
    assert!(ptc_nom["error_at_switch"].as_f64().unwrap() < 1e-8);
    assert!(ptc_nom["seed"].is_null());
    let used: Vec<(f64, &str)> = ptc_nom["integrators"]
        .as_array()
        .unwrap()
        .iter()
        .map(|u| (u["from"].as_f64().unwrap(), u["method"].as_str().unwrap()))
        .collect();
    // Dormand–Prince, exprb43 in the ITC's time as the gains grow, exprb2 after switching
    assert_eq!(used.first(), Some(&(0.0, "dopri5")));
    assert_eq!(used.last(), Some(&(19.0, "exprb2")));
    assert!(
        used.iter().any(|&(t, m)| m == "exprb43" && t < 19.0),
        "{used:?}"
    );
    let itc_nom = cases
        .iter()
        .find(|c| c["controller"] == "itc" && c["disturbed"] == false)
        .unwrap();
    assert!(itc_nom["error_at_tau"].as_f64().unwrap() > 0.1);
    let mc = &s["monte_carlo"];
    assert_eq!(mc["runs"], 3);
    for ctrl in ["itc", "ptc"] {
        for k in ["p50", "p95", "max"] {
            assert!(mc[ctrl][k].as_f64().is_some(), "monte_carlo.{ctrl}.{k}");
        }
    }
    assert!(mc["ptc"]["max"].as_f64().unwrap() < 1e-4);
    for f in ["figure.png", "figure.svg"] {
        assert!(
            std::fs::metadata(dir.join(f)).unwrap().len() > 10_000,
            "{f}"
        );
    }
}

#[test]
fn same_seed_same_results_whatever_the_thread_count() {
    let (a, b) = (tmp("t1"), tmp("t2"));
    for (dir, threads) in [(&a, "1"), (&b, "2")] {
        let out = ptc()
            .args([
                "run",
                "--runs",
                "4",
                "--seed",
                "9",
                "--quiet",
                "--threads",
                threads,
                "--out",
            ])
            .arg(dir)
            .output()
            .unwrap();
        assert!(out.status.success());
    }
    for f in ["itc-disturbed.csv", "ptc-disturbed.csv", "ptc-nominal.csv"] {
        assert_eq!(
            std::fs::read(a.join(f)).unwrap(),
            std::fs::read(b.join(f)).unwrap(),
            "{f}"
        );
    }
    let (sa, sb) = (json(&a.join("summary.json")), json(&b.join("summary.json")));
    assert_eq!(sa["monte_carlo"]["ptc"], sb["monte_carlo"]["ptc"]);
    assert_eq!(sa["monte_carlo"]["itc"], sb["monte_carlo"]["itc"]);
}

#[test]
fn shown_scenario_runs_as_a_file_and_lists() {
    let dir = tmp("show");
    let file = dir.join("s.toml");
    let text = show_paper()
        .replace("t_end = 50.0", "t_end = 21.0")
        .replace("runs = 20", "runs = 1")
        .replace("figure = true", "figure = false");
    std::fs::write(&file, text).unwrap();
    let out = ptc()
        .arg("run")
        .arg(&file)
        .args(["--quiet", "--out"])
        .arg(dir.join("o"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(dir.join("o/summary.json").exists());
    assert!(!dir.join("o/figure.png").exists());
    let out = ptc().arg("scenarios").output().unwrap();
    assert!(String::from_utf8(out.stdout)
        .unwrap()
        .contains("paper-fig2"));
}

#[test]
fn bad_scenarios_name_the_file_and_the_field() {
    let dir = tmp("bad");
    let cases: Vec<(&str, String, &str)> = vec![
        (
            "unknown",
            show_paper().replace("[simulation]\n", "[simulation]\nbogus = 1\n"),
            "bogus",
        ),
        (
            "eps",
            show_paper().replace("epsilon = 1.0", "epsilon = 25.0"),
            "`ptc.switching.epsilon`",
        ),
        (
            "tau",
            show_paper().replace("tau = 20.0", "tau = -1.0"),
            "tau",
        ),
        (
            "gain",
            show_paper().replace("p = [-0.1, -0.1]", "p = [-0.1, 0.1]"),
            "`itc.p`",
        ),
        (
            "dims",
            show_paper().replace("q = [0.0, 0.0]", "q = [0.0]"),
            "`initial.q`",
        ),
        (
            "method",
            show_paper().replace("method = \"auto\"", "method = \"euler\""),
            "method",
        ),
        (
            "limits",
            show_paper().replace("q_min = -0.05235987755982988", "q_min = 0.1"),
            "q_max",
        ),
        (
            "type",
            show_paper().replace("t_end = 50.0", "t_end = \"late\""),
            "t_end",
        ),
        (
            "runs",
            show_paper().replace("runs = 20", "runs = 0"),
            "`monte_carlo.runs` = 0: must be at least 1",
        ),
    ];
    for (name, text, needle) in cases {
        let file = dir.join(format!("{name}.toml"));
        std::fs::write(&file, text).unwrap();
        let out = ptc()
            .arg("run")
            .arg(&file)
            .args(["--quiet", "--out"])
            .arg(dir.join("o"))
            .output()
            .unwrap();
        assert!(!out.status.success(), "{name} accepted");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains(&format!("{name}.toml")),
            "{name}: error does not name the file: {err}"
        );
        assert!(
            err.contains(needle),
            "{name}: error does not name `{needle}`: {err}"
        );
    }
    let out = ptc().args(["run", "no-such-scenario"]).output().unwrap();
    assert!(!out.status.success());
    let out = ptc()
        .args(["run", "--runs", "0", "--quiet", "--out"])
        .arg(dir.join("o"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--runs 0"));
}

#[test]
fn csv_disturbance_and_failure_keeps_the_trajectory() {
    let dir = tmp("csv");
    std::fs::write(dir.join("d.csv"), "t,d1,d2\n0,0,0\n1,0.5,-0.5\n2,0,0\n").unwrap();
    let text = show_paper()
        .replace(
            "kind = \"integrated-noise\"\nsigma = 0.1\nsample_period = 0.01",
            "kind = \"csv\"\nfile = \"d.csv\"",
        )
        .replace("t_end = 50.0", "t_end = 20.5")
        .replace("figure = true", "figure = false");
    std::fs::write(dir.join("s.toml"), &text).unwrap();
    let out = ptc()
        .arg("run")
        .arg(dir.join("s.toml"))
        .args(["--quiet", "--out"])
        .arg(dir.join("o"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let csv = std::fs::read_to_string(dir.join("o/ptc-disturbed.csv")).unwrap();
    let row = csv.lines().find(|l| l.starts_with("1,")).unwrap();
    let cols: Vec<f64> = row.split(',').map(|x| x.parse().unwrap()).collect();
    assert_eq!(&cols[7..9], &[0.5, -0.5]);
    let s = json(&dir.join("o/summary.json"));
    assert_eq!(
        s["monte_carlo"]["runs"], 1,
        "a deterministic disturbance is run once"
    );

    // a disturbance far beyond what the arm can take: the run stops, says when and why, keeps its data
    std::fs::write(dir.join("huge.csv"), "t,d1,d2\n0,0,0\n1,1e6,1e6\n").unwrap();
    std::fs::write(dir.join("f.toml"), text.replace("d.csv", "huge.csv")).unwrap();
    let out = ptc()
        .arg("run")
        .arg(dir.join("f.toml"))
        .args(["--quiet", "--out"])
        .arg(dir.join("f"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("stopped at t ="), "{err}");
    let s = json(&dir.join("f/summary.json"));
    let bad = s["cases"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["disturbed"] == true)
        .unwrap();
    assert!(bad["status"].as_str().unwrap().starts_with("failed at t ="));
    let csv = std::fs::read_to_string(dir.join("f/itc-disturbed.csv")).unwrap();
    assert!(csv.lines().count() > 10);
}

#[test]
fn model_prints_and_checks_against_a_reference() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../reference");
    let out = ptc()
        .args(["model"])
        .arg(root.join("panda.urdf"))
        .arg("--check")
        .arg(root.join("panda-pinocchio.json"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    for needle in [
        "panda_joint1",
        "revolute",
        "prismatic",
        "total mass",
        "mimics `panda_finger_joint1`",
        "PASSED",
    ] {
        assert!(text.contains(needle), "missing {needle}: {text}");
    }
    // an impossible tolerance fails with a non-zero exit
    let out = ptc()
        .args(["model", "builtin:panda", "--tol", "1e-30", "--check"])
        .arg(root.join("panda-pinocchio.json"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    // a malformed URDF is refused with a message naming the element
    let dir = tmp("urdf");
    let bad = std::fs::read_to_string(root.join("double_pendulum_simple.urdf"))
        .unwrap()
        .replacen("link=\"base_link\" />", "link=\"nowhere\" />", 1);
    std::fs::write(dir.join("bad.urdf"), bad).unwrap();
    let out = ptc()
        .arg("model")
        .arg(dir.join("bad.urdf"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("nowhere"), "{err}");
}
