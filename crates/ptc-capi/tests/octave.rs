//! The MEX gateway (`mex/ptc_mex.c`) from GNU Octave: built here with `mkoctfile --mex` against
//! the static library, then `mex/test_ptc_mex.m` checks handles, status, reset and errors, prints
//! torques (compared here with the library's to 1e-15) and integrates the paper's closed loop with
//! `ode45`, whose `q` at `t = 5, 10, 15, 19 (switch), 20 (τ)` s must match the library's simulation.
//!
//! Needs `mkoctfile` and `octave-cli` (Debian: `apt-get install --no-install-recommends octave
//! liboctave-dev`; `scripts/test` installs them). Without them the test fails, unless
//! `PTC_SKIP_OCTAVE=1` says to skip it.

use ptc::control::Controller;
use ptc::plant::EulerLagrange;
use ptc::scenario::{ControllerKind, Scenario};
use ptc::sim::{simulate, Method};
use std::path::{Path, PathBuf};
use std::process::Command;

/// The output times compared: before, at the switch (`t0 + τ − ε` = 19 s) and at `τ` = 20 s.
const TIMES: [f64; 6] = [0.0, 5.0, 10.0, 15.0, 19.0, 20.0];
/// The largest `|q_octave − q_library|` allowed (rad): two different adaptive integrators at
/// tolerances 1e-10 (ode45) and 1e-12 (the library); the difference measured is about 6e-13.
const TOL: f64 = 1e-9;

fn tool(name: &str) -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .map(|d| d.join(name))
        .find(|p| p.is_file())
}

/// The library's `q` at `TIMES` on the paper's nominal PTC closed loop, at tight tolerances.
fn reference() -> Vec<[f64; 2]> {
    let mut spec = Scenario::builtin("paper-fig2").unwrap();
    spec.simulation.rtol = 1e-12;
    spec.simulation.atol = 1e-14;
    spec.simulation.t_end = 20.0;
    let built = spec.build().unwrap();
    let mut opts = built.sim_options().clone();
    opts.method = Method::Dopri5;
    opts.extra_outputs = TIMES.to_vec();
    let mut plant = built.plant().clone();
    let mut ctrl = built.controller(ControllerKind::Ptc).unwrap();
    let sol = simulate(
        &mut plant,
        &mut ctrl,
        &built.no_disturbance(),
        built.q0(),
        built.dq0(),
        &opts,
    )
    .unwrap()
    .into_result()
    .unwrap();
    let tr = &sol.trajectory;
    TIMES
        .iter()
        .map(|&t| {
            let k =
                tr.t.iter()
                    .position(|&s| s == t)
                    .unwrap_or_else(|| panic!("no output at t = {t}"));
            [tr.q[2 * k], tr.q[2 * k + 1]]
        })
        .collect()
}

/// As `ptc_test_state` in `tests/c/states.h`.
fn state(k: usize) -> (f64, [f64; 2], [f64; 2]) {
    let kf = k as f64;
    (
        0.41 * kf,
        [0.03 * kf - 0.2, 0.001 * (k % 7) as f64 - 0.003],
        [0.05 - 0.002 * kf, 0.0005 * (k % 5) as f64],
    )
}

fn numbers(line: &str) -> Vec<f64> {
    line.split_whitespace()
        .skip(1)
        .map(|x| x.parse().unwrap())
        .collect()
}

#[test]
fn octave_runs_the_mex_gateway_and_the_paper_s_closed_loop() {
    if std::env::var_os("PTC_SKIP_OCTAVE").is_some_and(|v| v == "1") {
        eprintln!("skipped: PTC_SKIP_OCTAVE=1");
        return;
    }
    let (Some(mkoctfile), Some(octave)) = (tool("mkoctfile"), tool("octave-cli")) else {
        panic!(
            "mkoctfile and octave-cli are needed (apt-get install --no-install-recommends octave \
             liboctave-dev), or set PTC_SKIP_OCTAVE=1 to skip this test"
        );
    };
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR"));
    let deps = std::env::current_exe()
        .unwrap()
        .parent()
        .unwrap()
        .to_path_buf();
    let lib = deps.join("libptc_capi.a");
    assert!(lib.exists(), "{} not built", lib.display());
    let dir = std::env::temp_dir().join(format!("ptc-mex-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = Command::new(&mkoctfile)
        .args(["--mex", "-Wall", "-Wextra", "-Werror"])
        .arg(format!("-I{}", manifest.join("include").display()))
        .arg(manifest.join("mex/ptc_mex.c"))
        .arg(&lib)
        .args(["-lpthread", "-ldl", "-lm", "-o"])
        .arg(dir.join("ptc_mex.mex"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "mkoctfile: {}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );

    let want = reference();
    let q_ref: Vec<String> = want
        .iter()
        .map(|q| format!("{:e} {:e}", q[0], q[1]))
        .collect();
    let times: Vec<String> = TIMES.iter().map(f64::to_string).collect();
    let scenario = manifest.join("../../scenarios/paper-fig2.toml");
    let eval = format!(
        "addpath('{}'); addpath('{}'); test_ptc_mex('{}', [{}], [{}], {:e});",
        dir.display(),
        manifest.join("mex").display(),
        scenario.display(),
        times.join(" "),
        q_ref.join("; "),
        TOL
    );
    let out = Command::new(&octave)
        .args(["--no-gui", "--norc", "--no-history", "--eval", &eval])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        out.status.success() && text.lines().any(|l| l == "ok"),
        "octave: {text}{}",
        String::from_utf8_lossy(&out.stderr)
    );

    // the torques through the gateway are the library's
    let built = Scenario::builtin("paper-fig2").unwrap().build().unwrap();
    let mut c = built.ptc_controller().unwrap();
    let mut seen = 0;
    for line in text.lines().filter(|l| l.starts_with("torque ")) {
        let v = numbers(line);
        let k = v[0] as usize;
        let (t, q, dq) = state(k);
        let mut u = [0.0; 2];
        c.torque(t, &q, &dq, &mut u);
        for i in 0..2 {
            assert!(
                (v[1 + i] - u[i]).abs() <= 1e-15 * u[i].abs().max(1.0),
                "state {k}, u{}: {} vs the library's {}",
                i + 1,
                v[1 + i],
                u[i]
            );
        }
        seen += 1;
    }
    assert_eq!(seen, 50, "{text}");
    // after reset(100) the torque at t = 100 is the one at t = 0
    let mut c0 = built.ptc_controller().unwrap();
    let (_, q, dq) = state(0);
    let mut u0 = [0.0; 2];
    c0.torque(0.0, &q, &dq, &mut u0);
    let reset = text.lines().find(|l| l.starts_with("reset ")).unwrap();
    assert_eq!(numbers(reset), u0.to_vec());

    // the model's dynamics are the library's
    let mut plant = built.plant().clone();
    let (_, q, dq) = state(3);
    let mut m = ptc::plant::urdf::nalgebra::DMatrix::zeros(2, 2);
    let mut nle = [0.0; 2];
    plant.mass_matrix(&q, &mut m);
    plant.nonlinear_effects(&q, &dq, &mut nle);
    let model = text.lines().find(|l| l.starts_with("model ")).unwrap();
    let want_model = [m[(0, 0)], m[(0, 1)], m[(1, 0)], m[(1, 1)], nle[0], nle[1]];
    for (g, w) in numbers(model).iter().zip(want_model) {
        assert!((g - w).abs() <= 1e-15 * w.abs().max(1.0), "{g} vs {w}");
    }

    // the Panda's inertia matrix (printed row by row) is the library's
    let panda = Scenario::builtin("panda-obstacle")
        .unwrap()
        .build()
        .unwrap();
    let mut robot = panda.plant().clone();
    let mut mp = ptc::plant::urdf::nalgebra::DMatrix::zeros(7, 7);
    robot.mass_matrix(panda.q0(), &mut mp);
    let line = text.lines().find(|l| l.starts_with("panda-mass")).unwrap();
    let got = numbers(line);
    assert_eq!(got.len(), 49, "{line}");
    for i in 0..7 {
        for j in 0..7 {
            let (g, w) = (got[7 * i + j], mp[(i, j)]);
            assert!(
                (g - w).abs() <= 1e-15 * w.abs().max(1.0),
                "M[{i}][{j}]: {g} vs {w}"
            );
        }
    }

    // the closed loop: the value Octave checked, reported
    let diffs: Vec<Vec<f64>> = text
        .lines()
        .filter(|l| l.starts_with("closed-loop "))
        .map(numbers)
        .collect();
    assert_eq!(diffs.len(), TIMES.len(), "{text}");
    for (row, w) in diffs.iter().zip(&want) {
        let d = (row[1] - w[0]).abs().max((row[2] - w[1]).abs());
        assert!(d <= TOL, "t = {}: Octave {row:?}, library {w:?}", row[0]);
    }
    eprintln!(
        "{}",
        text.lines()
            .filter(|l| l.starts_with("closed-loop"))
            .collect::<Vec<_>>()
            .join("\n")
    );
    let _ = std::fs::remove_dir_all(&dir);
}
