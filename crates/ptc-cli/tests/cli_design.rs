//! `ptc design` and `ptc assess`: the designed scenario round trip through `ptc run`, the
//! built-in `textbook-fl` against Algorithm 1, and bad input.

use std::path::PathBuf;
use std::process::Command;

fn ptc() -> Command {
    Command::new(env!("CARGO_BIN_EXE_ptc"))
}

fn tmp(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("cli-design-{name}"));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn mapping_of(path: &std::path::Path) -> (f64, f64, f64) {
    let v: toml::Value = toml::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let p = &v["ptc"];
    let m = &p["mapping"];
    assert_eq!(m["kind"].as_str(), Some("exponential"));
    (
        m["alpha"].as_float().unwrap(),
        m["x_norm"].as_float().unwrap(),
        p["switching"]["epsilon"].as_float().unwrap(),
    )
}

#[test]
fn design_textbook_fl_reproduces_the_builtin_and_runs() {
    let dir = tmp("roundtrip");
    let file = dir.join("designed.toml");
    let out = ptc()
        .args(["design", "textbook-fl", "--out"])
        .arg(&file)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for s in [
        "branch: exponential (step 2, eq. A-7)",
        "‖X‖ = 1.140869",
        "α = 0.228174",
        "ε = 0.012500 s",
        "Assumption 1 (ITC run",
        "predicted peak torque before switching: 39.474866 N·m",
    ] {
        assert!(stdout.contains(s), "missing `{s}` in\n{stdout}");
    }
    // the designed mapping is the built-in one
    let (alpha, x_norm, eps) = mapping_of(&file);
    let builtin = dir.join("builtin.toml");
    let shown = ptc()
        .args(["scenario", "show", "textbook-fl"])
        .output()
        .unwrap();
    std::fs::write(&builtin, &shown.stdout).unwrap();
    let (a0, x0, e0) = mapping_of(&builtin);
    assert!((alpha - a0).abs() < 1e-12 && (x_norm - x0).abs() < 1e-12 && (eps - e0).abs() < 1e-12);
    // `ptc run` accepts the designed scenario, and the PTC converges by the switch
    let run_dir = dir.join("run");
    let out = ptc()
        .args(["run"])
        .arg(&file)
        .args(["--runs", "2", "-q", "--out"])
        .arg(&run_dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run_dir.join("summary.json")).unwrap())
            .unwrap();
    let cases = summary["cases"].as_array().unwrap();
    let ptc_nominal = cases.iter().find(|c| c["name"] == "ptc-nominal").unwrap();
    assert!(ptc_nominal["error_at_switch"].as_f64().unwrap() < 1e-8);
}

#[test]
fn design_with_options_round_trips() {
    let dir = tmp("options");
    let file = dir.join("d.toml");
    let out = ptc()
        .args([
            "design",
            "textbook-fl",
            "--tau",
            "1",
            "--torque-limit",
            "45",
            "--accuracy",
            "1e-5",
            "--out",
        ])
        .arg(&file)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}");
    assert!(stdout.contains("family search"), "{stdout}");
    assert!(stdout.contains("torque limit 45 N·m"), "{stdout}");
    // the frozen-gain phase after the switch is checked by simulation, and it needs more
    assert!(
        stdout.contains("after the switch the frozen-gain PTC needs"),
        "{stdout}"
    );
    let v: toml::Value = toml::from_str(&std::fs::read_to_string(&file).unwrap()).unwrap();
    assert_eq!(v["ptc"]["tau"].as_float(), Some(1.0));
    assert_eq!(v["ptc"]["switching"]["sigma"].as_float(), Some(1e-5));
    let out = ptc()
        .args(["run"])
        .arg(&file)
        .args(["--runs", "1", "-q", "--out"])
        .arg(dir.join("run"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn design_bad_input_exits_non_zero_with_the_numbers() {
    // a torque limit below the initial torque
    let out = ptc()
        .args(["design", "textbook-fl", "--torque-limit", "20", "--out"])
        .arg(tmp("bad").join("x.toml"))
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("torque_limit") && err.contains("39.474866"),
        "{err}"
    );
    // PD without gravity compensation: at the goal [90°, 0] gravity vanishes, but the weak PD
    // gains cannot hold the arm upright (non-Hurwitz linearisation); at [0, 0] the goal is no
    // equilibrium at all
    let dir = tmp("bad2");
    let text = String::from_utf8(
        ptc()
            .args(["scenario", "show", "paper-fig2"])
            .output()
            .unwrap()
            .stdout,
    )
    .unwrap()
    .replace("kind = \"pd-gravity\"", "kind = \"pd\"");
    for (name, text, want) in [
        (
            "up.toml",
            text.clone(),
            ["not Hurwitz", "largest real part"],
        ),
        (
            "flat.toml",
            text.replace("goal = [1.5707963267948966, 0.0]", "goal = [0.0, 0.0]"),
            ["equilibrium", "‖q̈‖"],
        ),
    ] {
        let sc = dir.join(name);
        std::fs::write(&sc, text).unwrap();
        let out = ptc()
            .arg("design")
            .arg(&sc)
            .arg("--out")
            .arg(dir.join("x.toml"))
            .output()
            .unwrap();
        assert!(!out.status.success());
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(want[0]) && err.contains(want[1]), "{err}");
    }
    // τ not positive
    let out = ptc()
        .args(["design", "textbook-fl", "--tau", "-1"])
        .output()
        .unwrap();
    assert!(!out.status.success());
}

#[test]
fn assess_writes_prediction_and_matches_simulation() {
    let dir = tmp("assess");
    let out = ptc()
        .args(["assess", "textbook-fl", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for f in [
        "predicted-ptc.csv",
        "simulated-ptc.csv",
        "assess.json",
        "assess.png",
        "assess.svg",
    ] {
        assert!(dir.join(f).exists(), "{f}");
    }
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("assess.json")).unwrap()).unwrap();
    assert!(s["samples"].as_u64().unwrap() > 900);
    assert!(s["max_q_error"].as_f64().unwrap() < 1e-6);
    assert!(s["max_dq_error"].as_f64().unwrap() < 1e-6);
    let (p, sim, b) = (
        s["predicted_peak_torque"].as_f64().unwrap(),
        s["simulated_peak_torque"].as_f64().unwrap(),
        s["torque_bound"].as_f64().unwrap(),
    );
    assert!((p - sim).abs() < 1e-6 * sim && b >= sim);
    let csv = std::fs::read_to_string(dir.join("predicted-ptc.csv")).unwrap();
    assert!(csv.starts_with("t,t_itc,kappa_dot,q1,q2,dq1,dq2,u1,u2,u_bound"));
    let png = image::open(dir.join("assess.png")).unwrap();
    assert!(png.width() > 1000);
}

#[test]
fn design_fails_when_no_candidate_satisfies_assumption1_on_the_horizon() {
    let dir = tmp("assumption1");
    let out = ptc()
        .args(["scenario", "show", "paper-fig2"])
        .output()
        .unwrap();
    let text =
        String::from_utf8(out.stdout)
            .unwrap()
            .replacen("dq = [0.0, 0.0]", "dq = [20.0, 20.0]", 1);
    let file = dir.join("fast.toml");
    std::fs::write(&file, text).unwrap();
    let out = ptc()
        .arg("design")
        .arg(&file)
        .args(["--itc-horizon", "2", "--out"])
        .arg(dir.join("d.toml"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("Assumption 1") && err.contains("no candidate"),
        "{err}"
    );
    assert!(err.contains("‖q̇‖ =") && err.contains("ratio"), "{err}");
    assert!(!dir.join("d.toml").exists());
}

/// `--sample-period`: the paper's design (κ̇(τ − ε) = 400) is unstable at 1 kHz; the design
/// moves ε to the margin, writes the JSON report and a scenario with `[sampling]` whose sampled
/// run converges.
#[test]
fn design_for_a_control_period_writes_the_sampled_report_and_a_stable_scenario() {
    let dir = tmp("sampled");
    let (file, json) = (dir.join("designed.toml"), dir.join("report.json"));
    let out = ptc()
        .args(["design", "paper-fig2", "--sample-period", "0.001", "--out"])
        .arg(&file)
        .arg("--json")
        .arg(&json)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(stdout.contains("UNSTABLE"), "{stdout}");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let s = &v["sampled"];
    assert_eq!(s["period"], 0.001);
    assert_eq!(s["delay"], 0);
    assert_eq!(s["stable"], true);
    let eps = s["epsilon_used"].as_f64().unwrap();
    assert!(eps > s["unstable_below_epsilon"].as_f64().unwrap());
    assert!(s["spectral_radius_after_switch"].as_f64().unwrap() <= 0.98 + 1e-9);
    assert!(s["max_spectral_radius_before_switch"].as_f64().unwrap() < 1.0);
    assert_eq!(v["epsilon"].as_f64(), Some(eps));
    let t: toml::Value = toml::from_str(&std::fs::read_to_string(&file).unwrap()).unwrap();
    assert_eq!(t["sampling"]["period"].as_float(), Some(0.001));
    assert_eq!(t["ptc"]["switching"]["epsilon"].as_float(), Some(eps));
    let run = ptc()
        .args(["run", "--runs", "1", "--quiet", "--out"])
        .arg(dir.join("run"))
        .arg(&file)
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let sum: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("run/summary.json")).unwrap())
            .unwrap();
    let ptc = sum["cases"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["name"] == "ptc-nominal")
        .unwrap();
    assert!(ptc["error_at_end"].as_f64().unwrap() < 1e-8, "{ptc}");
}
