//! The C ABI from C and C++: programs compiled here with the system compiler and linked against
//! the static library compute the same torques as the Rust library (to 1e-15), and bad input
//! returns errors.

use ptc::control::Controller;
use ptc::scenario::Scenario;
use std::path::{Path, PathBuf};
use std::process::Command;

const STATES: usize = 50;

/// As `ptc_test_state` in `tests/c/states.h`.
fn state(k: usize) -> (f64, [f64; 2], [f64; 2]) {
    let kf = k as f64;
    (
        0.41 * kf,
        [0.03 * kf - 0.2, 0.001 * (k % 7) as f64 - 0.003],
        [0.05 - 0.002 * kf, 0.0005 * (k % 5) as f64],
    )
}

fn dirs() -> (PathBuf, PathBuf, PathBuf) {
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR"));
    // the test binary lives in target/<profile>/deps, beside the static library
    let deps = std::env::current_exe()
        .unwrap()
        .parent()
        .unwrap()
        .to_path_buf();
    (manifest.join("include"), manifest.join("tests/c"), deps)
}

fn compile(compiler: &str, source: &str, extra: &[&str], exe: &Path) {
    let (include, src, deps) = dirs();
    let lib = deps.join("libptc_capi.a");
    assert!(lib.exists(), "{} not built", lib.display());
    let out = Command::new(compiler)
        .args(extra)
        .arg("-O2")
        .arg("-I")
        .arg(&include)
        .arg("-I")
        .arg(&src)
        .arg(src.join(source))
        .arg(&lib)
        .args(["-lpthread", "-ldl", "-lm", "-o"])
        .arg(exe)
        .output()
        .unwrap_or_else(|e| panic!("cannot run the compiler `{compiler}`: {e}"));
    assert!(
        out.status.success(),
        "{compiler} {source}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

fn run(exe: &Path) -> String {
    let scenario = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper-fig2.toml");
    let out = Command::new(exe).arg(scenario).output().unwrap();
    assert!(
        out.status.success(),
        "{}: {}{}",
        exe.display(),
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

/// The library's torques along the same states.
fn library_torques() -> Vec<[f64; 2]> {
    let built = Scenario::builtin("paper-fig2").unwrap().build().unwrap();
    let mut c = built.ptc_controller().unwrap();
    (0..STATES)
        .map(|k| {
            let (t, q, dq) = state(k);
            let mut u = [0.0; 2];
            c.torque(t, &q, &dq, &mut u);
            u
        })
        .collect()
}

fn check_torques(text: &str, what: &str) {
    let want = library_torques();
    let mut seen = 0;
    for line in text.lines().filter(|l| l.starts_with("torque ")) {
        let f: Vec<&str> = line.split_whitespace().collect();
        let k: usize = f[1].parse().unwrap();
        for i in 0..2 {
            let got: f64 = f[2 + i].parse().unwrap();
            let w = want[k][i];
            assert!(
                (got - w).abs() <= 1e-15 * w.abs().max(1.0),
                "{what}: state {k}, u{}: {got} vs the library's {w}",
                i + 1
            );
        }
        seen += 1;
    }
    assert_eq!(seen, STATES, "{what}: {text}");
}

#[test]
fn a_c_program_gets_the_library_s_torques_and_errors() {
    let exe = std::env::temp_dir().join(format!("ptc-capi-c-{}", std::process::id()));
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    compile(
        &cc,
        "test_capi.c",
        &["-std=c11", "-Wall", "-Wextra", "-Werror"],
        &exe,
    );
    let text = run(&exe);
    assert!(text.lines().any(|l| l == "ok"), "{text}");
    check_torques(&text, "C");
    // the model's dynamics equal the library's
    let built = Scenario::builtin("paper-fig2").unwrap().build().unwrap();
    let mut plant = built.plant().clone();
    let (_, q, dq) = state(3);
    let mut m = ptc::plant::urdf::nalgebra::DMatrix::zeros(2, 2);
    let mut nle = [0.0; 2];
    use ptc::plant::EulerLagrange;
    plant.mass_matrix(&q, &mut m);
    plant.nonlinear_effects(&q, &dq, &mut nle);
    let line = text.lines().find(|l| l.starts_with("model ")).unwrap();
    let v: Vec<f64> = line
        .split_whitespace()
        .skip(1)
        .map(|x| x.parse().unwrap())
        .collect();
    let want = [m[(0, 0)], m[(0, 1)], m[(1, 0)], m[(1, 1)], nle[0], nle[1]];
    for (g, w) in v.iter().zip(want) {
        assert!((g - w).abs() <= 1e-15 * w.abs().max(1.0), "{g} vs {w}");
    }
    // after ptc_reset(100) the manoeuvre starts again: the torque at t = 100 is the one at t = 0
    let reset = text.lines().find(|l| l.starts_with("reset ")).unwrap();
    let r: Vec<f64> = reset
        .split_whitespace()
        .skip(1)
        .map(|x| x.parse().unwrap())
        .collect();
    let u0 = library_torques()[0];
    assert_eq!(r, u0.to_vec());
    let _ = std::fs::remove_file(&exe);
}

#[test]
fn a_cpp_program_through_the_raii_wrapper_gets_the_same_torques() {
    let exe = std::env::temp_dir().join(format!("ptc-capi-cpp-{}", std::process::id()));
    let cxx = std::env::var("CXX").unwrap_or_else(|_| "c++".into());
    compile(
        &cxx,
        "test_capi.cpp",
        &["-std=c++20", "-Wall", "-Wextra", "-Werror"],
        &exe,
    );
    let text = run(&exe);
    assert!(text.lines().any(|l| l == "ok"), "{text}");
    assert!(text.contains("error "), "{text}");
    assert!(text.contains("listed once"), "{text}");
    check_torques(&text, "C++");
    let panda = Scenario::builtin("panda-obstacle")
        .unwrap()
        .build()
        .unwrap();
    let mut ptc = panda.ptc_controller().unwrap();
    let mut u = [0.0; 7];
    let seen = check_lines(&text, "panda", |k| {
        let (t, q, dq) = panda_state(k);
        ptc.torque(t, &q, &dq, &mut u);
        u.to_vec()
    });
    assert_eq!(seen, 20, "{text}");
    let _ = std::fs::remove_file(&exe);
}

/// As `panda_state` in `tests/c/panda_states.h`.
fn panda_state(k: usize) -> (f64, [f64; 7], [f64; 7]) {
    let q0 = [-0.9, 0.3, 0.0, -1.8, 0.0, 2.1, 0.785];
    let goal = [0.9, 0.2, 0.1, -1.9, 0.1, 2.2, 0.6];
    let s = k as f64 / 19.0;
    let mut q = [0.0; 7];
    let mut dq = [0.0; 7];
    for i in 0..7 {
        q[i] = q0[i] + s * (goal[i] - q0[i]) + 0.01 * (((k + i) % 3) as f64 - 1.0);
        dq[i] = 0.2 * (0.7 * k as f64 + i as f64).sin();
    }
    if k % 5 == 4 {
        q[3] = -0.15 + 0.01 * (k / 5) as f64;
    }
    (0.13 * k as f64, q, dq)
}

/// Checks the lines `what k u_1 .. u_n` against `want(k)` to 1e-15 (relative to max(|u|, 1));
/// returns how many were seen.
fn check_lines(text: &str, what: &str, mut want: impl FnMut(usize) -> Vec<f64>) -> usize {
    let mut seen = 0;
    for line in text
        .lines()
        .filter(|l| l.split_whitespace().next() == Some(what))
    {
        let v: Vec<f64> = line
            .split_whitespace()
            .skip(1)
            .map(|x| x.parse().unwrap())
            .collect();
        let k = v[0] as usize;
        let w = want(k);
        assert_eq!(v.len() - 1, w.len(), "{line}");
        for (i, (g, w)) in v[1..].iter().zip(&w).enumerate() {
            assert!(
                (g - w).abs() <= 1e-15 * w.abs().max(1.0),
                "{what}: state {k}, u{}: {g} vs the library's {w}",
                i + 1
            );
        }
        seen += 1;
    }
    seen
}

#[test]
fn controllers_from_parts_in_c_equal_the_scenarios_controllers() {
    let exe = std::env::temp_dir().join(format!("ptc-capi-parts-{}", std::process::id()));
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    compile(
        &cc,
        "test_parts.c",
        &["-std=c11", "-Wall", "-Wextra", "-Werror"],
        &exe,
    );
    let text = run(&exe);
    assert!(text.lines().any(|l| l == "ok"), "{text}");
    let panda = Scenario::builtin("panda-obstacle")
        .unwrap()
        .build()
        .unwrap();
    // the states reach into both potentials, so that the comparison covers them
    let limits = panda.itc().joint_limits().unwrap().limits();
    let near_limit = (0..20)
        .filter(|&k| {
            let q = panda_state(k).1;
            limits.iter().any(|l| l.gamma(q[l.joint]) != 0.0)
        })
        .count();
    let mut av = panda.itc().avoidance().unwrap().clone();
    let mut model = panda.nominal().clone();
    let near_obstacle = (0..20)
        .filter(|&k| av.potential(&mut model, &panda_state(k).1) > 0.0)
        .count();
    eprintln!("states near a joint limit: {near_limit}, near the obstacle: {near_obstacle}");
    assert!(near_limit > 0 && near_obstacle > 0);
    let mut ptc = panda.ptc_controller().unwrap();
    let mut u = [0.0; 7];
    let seen = check_lines(&text, "panda", |k| {
        let (t, q, dq) = panda_state(k);
        ptc.torque(t, &q, &dq, &mut u);
        u.to_vec()
    });
    assert_eq!(seen, 20, "{text}");
    let mut itc = panda.itc_controller().unwrap();
    let seen = check_lines(&text, "panda-itc", |k| {
        let (t, q, dq) = panda_state(k);
        itc.torque(t, &q, &dq, &mut u);
        u.to_vec()
    });
    assert_eq!(seen, 20, "{text}");
    let want = library_torques();
    let seen = check_lines(&text, "fig2", |k| want[k].to_vec());
    assert_eq!(seen, STATES, "{text}");
    let _ = std::fs::remove_file(&exe);
}
