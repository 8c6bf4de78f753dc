//! `ptc run` on the obstacle scenarios: outputs, clearances, convergence, and parameter errors.

use std::path::{Path, PathBuf};
use std::process::Command;

fn ptc() -> Command {
    Command::new(env!("CARGO_BIN_EXE_ptc"))
}

fn out_dir(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("cli_obstacles-{name}"));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines();
    let header = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_string)
        .collect();
    let rows = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    (header, rows)
}

fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

fn case<'a>(s: &'a serde_json::Value, name: &str) -> &'a serde_json::Value {
    s["cases"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["name"] == name)
        .unwrap_or_else(|| panic!("no case {name}"))
}

/// Runs a built-in scenario with one disturbed run and checks the obstacle outputs.
fn check_scenario(name: &str, dims: usize) {
    let dir = out_dir(name);
    let st = ptc()
        .args(["run", name, "--runs", "1", "--quiet", "--out"])
        .arg(&dir)
        .status()
        .unwrap();
    assert!(st.success(), "ptc run {name} failed");
    for case in [
        "itc-nominal",
        "ptc-nominal",
        "itc-disturbed",
        "ptc-disturbed",
    ] {
        let (h, rows) = read_csv(&dir.join(format!("{case}-clearance.csv")));
        assert_eq!(h, ["t", "clearance1"]);
        assert!(rows.len() > 100);
        let min = rows.iter().map(|r| r[1]).fold(f64::INFINITY, f64::min);
        assert!(min > 0.02, "{name} {case}: smallest clearance {min} m");
        let (h, rows) = read_csv(&dir.join(format!("{case}-path.csv")));
        assert_eq!(h, ["t", "x", "y", "z"]);
        assert!(rows.iter().all(|r| r.iter().all(|v| v.is_finite())));
        if dims == 2 {
            assert!(rows.iter().all(|r| r[3] == 0.0), "planar path leaves z = 0");
        }
    }
    let s = summary(&dir);
    let ptc_tau = case(&s, "ptc-nominal")["error_at_tau"].as_f64().unwrap();
    let itc_tau = case(&s, "itc-nominal")["error_at_tau"].as_f64().unwrap();
    let ptc_dist = case(&s, "ptc-disturbed")["error_at_tau"].as_f64().unwrap();
    assert!(ptc_tau < 1e-6, "{name}: PTC error at tau {ptc_tau}");
    assert!(
        ptc_dist < 1e-4,
        "{name}: disturbed PTC error at tau {ptc_dist}"
    );
    assert!(itc_tau > 0.2, "{name}: ITC error at tau {itc_tau}");
    let o: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("obstacles.json")).unwrap())
            .unwrap();
    assert_eq!(o["cases"].as_array().unwrap().len(), 4);
    for f in ["obstacles.png", "obstacles.svg", "figure.png"] {
        let m = std::fs::metadata(dir.join(f)).unwrap();
        assert!(m.len() > 10_000, "{f} is too small");
    }
}

#[test]
fn planar_obstacle_runs_and_avoids_the_disc() {
    check_scenario("planar-obstacle", 2);
}

#[test]
fn panda_obstacle_runs_and_avoids_the_sphere() {
    check_scenario("panda-obstacle", 3);
}

fn builtin_text(name: &str) -> String {
    let o = ptc().args(["scenario", "show", name]).output().unwrap();
    assert!(o.status.success());
    String::from_utf8(o.stdout).unwrap()
}

/// Runs a modified scenario and returns its error message (it must fail).
fn run_err(tag: &str, text: &str) -> String {
    let dir = out_dir(tag);
    let file = dir.join("scenario.toml");
    std::fs::write(&file, text).unwrap();
    let o = ptc()
        .args(["run", "--quiet", "--runs", "1", "--out"])
        .arg(dir.join("out"))
        .arg(&file)
        .output()
        .unwrap();
    assert!(!o.status.success(), "{tag}: the run should fail");
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(!err.contains("panicked"), "{tag}: {err}");
    err
}

#[test]
fn bad_obstacle_parameters_are_reported() {
    let base = builtin_text("planar-obstacle");
    assert!(base.contains("radius = 0.18"), "{base}");
    let cases = [
        (
            "radius",
            "radius = 0.18",
            "radius = 0.0",
            "obstacles[0].radius",
        ),
        (
            "influence",
            "influence = 0.25",
            "influence = -1.0",
            "obstacles[0].influence",
        ),
        ("gain", "gain = 1e-3", "gain = 0.0", "obstacles[0].gain"),
        (
            "link",
            "link = \"link2\"",
            "link = \"link7\"",
            "link_segments[1].link",
        ),
        (
            "center",
            "center = [1.3926, 0.9751]",
            "center = [1.3926]",
            "obstacles[0].center",
        ),
        (
            "shape",
            "shape = \"sphere\"",
            "shape = \"box\"",
            "obstacles[0].shape",
        ),
        (
            "goal-inside",
            "center = [1.3926, 0.9751]",
            "center = [1.6, 0.6]",
            "influence of obstacles[0]",
        ),
    ];
    for (tag, from, to, expect) in cases {
        assert!(base.contains(from), "{tag}: `{from}` not in the scenario");
        let err = run_err(tag, &base.replacen(from, to, 1));
        assert!(err.contains(expect), "{tag}: `{expect}` not in: {err}");
    }
    let err = run_err(
        "link-list",
        &base.replacen("link = \"link2\"", "link = \"link7\"", 1),
    );
    assert!(err.contains("link1, link2"), "{err}");
}

#[test]
fn joint_limits_from_urdf_need_a_urdf_model() {
    let base = builtin_text("planar-obstacle");
    let text = base.replacen(
        "[[itc.link_segments]]",
        "joint_limits_from_urdf = { rho = 0.1, eta = 1e-3 }\n\n[[itc.link_segments]]",
        1,
    );
    let err = run_err("urdf-limits", &text);
    assert!(err.contains("joint_limits_from_urdf"), "{err}");
}
