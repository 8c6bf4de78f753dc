//! The command line on hostile or careless use: standard output closed or on a full device,
//! two runs into one directory, Ctrl-C, names that would leave the output directory, stale
//! files, inputs that are not regular files, models without degrees of freedom.

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

fn ptc() -> Command {
    Command::new(env!("CARGO_BIN_EXE_ptc"))
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("ptc-rel-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn reference(file: &str) -> String {
    format!("{}/../../reference/{file}", env!("CARGO_MANIFEST_DIR"))
}

/// Every built-in command, with its outputs in `dir`.
fn commands(dir: &Path) -> Vec<Vec<String>> {
    let d = |x: &str| dir.join(x).display().to_string();
    let v = |a: &[&str]| a.iter().map(|s| s.to_string()).collect::<Vec<_>>();
    vec![
        v(&["--help"]),
        v(&["--version"]),
        v(&["scenarios"]),
        v(&["scenario", "show", "paper-fig2"]),
        v(&["model", "builtin:double-pendulum"]),
        vec![
            "model".into(),
            "builtin:double-pendulum".into(),
            "--check".into(),
            reference("double-pendulum-pinocchio.json"),
        ],
        vec![
            "run".into(),
            "paper-fig2".into(),
            "--runs".into(),
            "2".into(),
            "--out".into(),
            d("run"),
        ],
        vec![
            "design".into(),
            "paper-fig2".into(),
            "--out".into(),
            d("designed.toml"),
        ],
        vec![
            "assess".into(),
            "paper-fig2".into(),
            "--out".into(),
            d("assess"),
        ],
    ]
}

#[test]
fn every_command_on_a_full_device_fails_cleanly() {
    let dir = tmp("full");
    for args in commands(&dir) {
        let full = std::fs::OpenOptions::new()
            .write(true)
            .open("/dev/full")
            .unwrap();
        let out = ptc().args(&args).stdout(full).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        if !args[0].starts_with("--") {
            assert!(
                err.contains("cannot write to standard output") && err.contains("No space left"),
                "{args:?}: {err}"
            );
        }
    }
}

#[test]
fn every_command_with_standard_output_closed_does_its_work() {
    let dir = tmp("closed");
    for args in commands(&dir) {
        let mut child = ptc()
            .args(&args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        drop(child.stdout.take()); // the reader is gone: every write is a broken pipe
        let mut err = String::new();
        child
            .stderr
            .take()
            .unwrap()
            .read_to_string(&mut err)
            .unwrap();
        let status = child.wait().unwrap();
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert!(status.success(), "{args:?}: {status} {err}");
    }
    // and the files were written
    assert!(dir.join("run/summary.json").is_file());
    assert!(dir.join("run/figure.png").is_file());
    assert!(dir.join("designed.toml").is_file());
    assert!(dir.join("assess/assess.json").is_file());
}

#[test]
fn a_second_run_into_a_locked_directory_fails_at_once() {
    let dir = tmp("lock");
    let file = std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(dir.join(".ptc-lock"))
        .unwrap();
    let mut lock = fd_lock::RwLock::new(file);
    let guard = lock.try_write().unwrap();
    let out = ptc()
        .args(["run", "textbook-fl", "--quiet", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("in use by another `ptc` run"), "{err}");
    assert!(!dir.join("summary.json").exists());
    // `ptc assess` takes the same lock
    let out = ptc()
        .args(["assess", "textbook-fl", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("in use by another `ptc` run"), "{err}");
    assert!(!dir.join("assess.json").exists());
    drop(guard);
    // the lock dies with its holder: no stale lock
    let out = ptc()
        .args(["run", "textbook-fl", "--quiet", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn ctrl_c_keeps_the_finished_cases_and_exits_130() {
    let dir = tmp("sigint");
    let mut child = ptc()
        .args([
            "run",
            "paper-fig2",
            "--quiet",
            "--threads",
            "1",
            "--runs",
            "100000",
            "--out",
        ])
        .arg(&dir)
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // wait until a case is written (no timing assert: only a bound on how long to wait)
    let first = dir.join("itc-nominal.csv");
    for _ in 0..1200 {
        if first.exists() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    assert!(first.exists(), "no case written");
    let ok = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(ok.success());
    let mut err = String::new();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(130), "{err}");
    assert!(
        err.contains("interrupted") && err.contains("kept in"),
        "{err}"
    );
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let cases = s["cases"].as_array().unwrap();
    assert!(cases
        .iter()
        .any(|c| c["name"] == "itc-nominal" && c["csv"] == "itc-nominal.csv"));
    assert!(!dir.join("figure.png").exists());
}

#[test]
fn scenario_names_cannot_move_the_outputs() {
    let dir = tmp("escape");
    let text = String::from_utf8(
        ptc()
            .args(["scenario", "show", "textbook-fl"])
            .output()
            .unwrap()
            .stdout,
    )
    .unwrap()
    .replace("name = \"textbook-fl\"", "name = \"../../escaped\"");
    let file = dir.join("s.toml");
    std::fs::write(&file, text).unwrap();
    let out = ptc()
        .current_dir(&dir)
        .args(["run", "s.toml", "--quiet"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("`name`"), "{err}");
    assert!(!dir.join("../../escaped").exists());
}

#[test]
fn files_of_an_earlier_scenario_are_not_left_beside_new_ones() {
    let dir = tmp("stale");
    let run = |s: &str| {
        let out = ptc()
            .args(["run", s, "--quiet", "--out"])
            .arg(&dir)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    };
    run("planar-obstacle");
    assert!(dir.join("obstacles.json").is_file());
    let mine = dir.join("notes.txt");
    std::fs::write(&mine, "mine").unwrap();
    run("textbook-fl");
    assert!(!dir.join("obstacles.json").exists(), "stale obstacles.json");
    assert!(!dir.join("itc-nominal-path.csv").exists());
    assert!(dir.join("summary.json").is_file());
    assert!(mine.is_file(), "files ptc did not write are left alone");
}

#[test]
fn inputs_and_flags_are_checked() {
    let dir = tmp("inputs");
    let fifo = dir.join("fifo.toml");
    assert!(Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap()
        .success());
    for args in [
        vec![
            "run".to_string(),
            fifo.display().to_string(),
            "--quiet".into(),
        ],
        vec!["design".into(), fifo.display().to_string()],
    ] {
        let out = ptc().args(&args).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains("not a regular file"), "{err}");
    }
    for tol in ["-1", "NaN", "5"] {
        let out = ptc()
            .args([
                "model",
                "builtin:double-pendulum",
                &format!("--tol={tol}"),
                "--check",
            ])
            .arg(reference("double-pendulum-pinocchio.json"))
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{err}");
        assert!(err.contains("--tol"), "{err}");
    }
    let out = ptc()
        .args(["run", "textbook-fl", "--threads", "100000"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--threads"));
}

#[test]
fn a_model_without_degrees_of_freedom_is_an_input_error_in_every_command() {
    let dir = tmp("zero-dof");
    std::fs::write(
        dir.join("base.urdf"),
        r#"<robot name="base"><link name="base_link"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link></robot>"#,
    )
    .unwrap();
    let text = String::from_utf8(
        ptc()
            .args(["scenario", "show", "textbook-fl"])
            .output()
            .unwrap()
            .stdout,
    )
    .unwrap();
    let start = text.find("[plant]").unwrap();
    let end = start + text[start..].find("\n[").unwrap() + 1;
    let text = format!(
        "{}[plant]\nmodel = \"urdf\"\nfile = \"base.urdf\"\n\n{}",
        &text[..start],
        &text[end..]
    );
    let file = dir.join("s.toml");
    std::fs::write(&file, text).unwrap();
    for cmd in ["run", "design", "assess"] {
        let out = ptc()
            .current_dir(&dir)
            .args([cmd, "s.toml"])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!err.contains("panicked"), "{cmd}: {err}");
        assert_eq!(out.status.code(), Some(2), "{cmd}: {err}");
        assert!(err.contains("0 degrees of freedom"), "{cmd}: {err}");
    }
}

#[test]
fn design_with_a_huge_horizon_or_tau_ends_on_the_step_budget() {
    let dir = tmp("design-budget");
    for flag in ["--itc-horizon", "--tau"] {
        let out = ptc()
            .args(["design", "paper-fig2", flag, "1e12", "--out"])
            .arg(dir.join("d.toml"))
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{flag}: {err}");
        assert!(err.contains("step budget ran out"), "{flag}: {err}");
    }
}

/// SIGTERM (as from a job scheduler or `kill`) stops a run that is in progress at its next step:
/// the one run here would take minutes (fixed steps of 0.1 µs), and the command exits 130 saying
/// what it kept, with a `summary.json` of no finished case.
#[test]
fn sigterm_stops_a_run_in_progress() {
    let dir = tmp("sigterm");
    std::fs::create_dir_all(&dir).unwrap();
    let text = String::from_utf8(
        ptc()
            .args(["scenario", "show", "paper-fig2"])
            .output()
            .unwrap()
            .stdout,
    )
    .unwrap();
    let mut doc: toml::Table = toml::from_str(&text).unwrap();
    let sim = doc
        .entry("simulation")
        .or_insert_with(|| toml::Value::Table(toml::Table::new()))
        .as_table_mut()
        .unwrap();
    sim.insert("method".into(), "rk4".into());
    sim.insert("h".into(), 1e-7.into());
    sim.insert("max_steps".into(), toml::Value::Integer(1_000_000_000_000));
    let cases = doc.get_mut("cases").unwrap().as_table_mut().unwrap();
    cases.insert("disturbed".into(), false.into());
    cases.insert("controllers".into(), toml::Value::Array(vec!["ptc".into()]));
    let file = dir.join("slow.toml");
    std::fs::write(&file, toml::to_string(&doc).unwrap()).unwrap();
    let out = dir.join("out");
    let mut child = ptc()
        .args(["run", "--quiet", "--threads", "1", "--out"])
        .arg(&out)
        .arg(&file)
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // let the run start (the lock file appears when the outputs are opened)
    for _ in 0..600 {
        if out.join(".ptc-lock").exists() || out.exists() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    std::thread::sleep(std::time::Duration::from_millis(500));
    let ok = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(ok.success());
    // a bound on how long to wait, far below the run's own length
    let mut waited = 0;
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if waited > 60_000 {
            child.kill().unwrap();
            panic!("the run in progress did not stop within 60 s of SIGTERM");
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
        waited += 50;
    };
    let mut err = String::new();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    assert_eq!(status.code(), Some(130), "{err}");
    assert!(err.contains("interrupted: 0 of 1 runs finished"), "{err}");
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert!(s["cases"].as_array().unwrap().is_empty(), "{s}");
}

/// A full disk, as the process sees it: file writes beyond `limit` bytes fail (`RLIMIT_FSIZE`,
/// with `SIGXFSZ` ignored so that the write returns `EFBIG` instead of killing the process).
fn with_file_size_limit(cmd: &mut Command, limit: u64) -> &mut Command {
    use std::os::unix::process::CommandExt;
    // SAFETY: only async-signal-safe calls between fork and exec.
    unsafe {
        cmd.pre_exec(move || {
            libc::signal(libc::SIGXFSZ, libc::SIG_IGN);
            let rl = libc::rlimit {
                rlim_cur: limit as libc::rlim_t,
                rlim_max: limit as libc::rlim_t,
            };
            if libc::setrlimit(libc::RLIMIT_FSIZE, &rl) != 0 {
                return Err(std::io::Error::last_os_error());
            }
            Ok(())
        })
    }
}

/// Every output file of every command on a disk that fills up: the command exits 2 naming the
/// file it could not write, and leaves no torn file and no temporary file behind — each file
/// present is complete (its JSON parses, its CSV rows all have the header's width and end
/// with a newline, its PNG decodes).
#[test]
fn every_command_on_a_full_disk_names_the_file_and_leaves_nothing_torn() {
    // limits below and above the size of the first files written, so that the failure falls on
    // different files (a case's CSV, the summary, a figure)
    // the limit is per file; without CSV files, the summary and the figures come first
    let text = String::from_utf8(
        ptc()
            .args(["scenario", "show", "paper-fig2"])
            .output()
            .unwrap()
            .stdout,
    )
    .unwrap();
    let mut doc: toml::Table = toml::from_str(&text).unwrap();
    let output = doc
        .entry("output")
        .or_insert_with(|| toml::Value::Table(toml::Table::new()))
        .as_table_mut()
        .unwrap();
    output.insert("csv".into(), false.into());
    let no_csv =
        std::env::temp_dir().join(format!("ptc-rel-cli-{}-nocsv.toml", std::process::id()));
    std::fs::write(&no_csv, toml::to_string(&doc).unwrap()).unwrap();
    let mut failed = std::collections::BTreeSet::new();
    for limit in [1_000, 60_000, 400_000, 1_500_000] {
        let dir = tmp(&format!("disk-{limit}"));
        let mut all = commands(&dir);
        all.push(vec![
            "run".into(),
            no_csv.display().to_string(),
            "--out".into(),
            dir.join("nocsv").display().to_string(),
        ]);
        for args in all {
            if !matches!(args[0].as_str(), "run" | "design" | "assess") {
                continue;
            }
            let mut cmd = ptc();
            cmd.args(&args).stdout(Stdio::null());
            let out = with_file_size_limit(&mut cmd, limit).output().unwrap();
            let err = String::from_utf8_lossy(&out.stderr);
            assert!(!err.contains("panicked"), "{args:?}: {err}");
            match out.status.code() {
                Some(0) => {}
                Some(2) => {
                    assert!(
                        err.contains(&format!("cannot write {}", dir.display()))
                            && err.contains("File too large"),
                        "{limit} {args:?}: {err}"
                    );
                    let file = err.split("cannot write ").nth(1).unwrap();
                    let file = file.split(':').next().unwrap();
                    failed.insert(
                        Path::new(file)
                            .file_name()
                            .unwrap()
                            .to_string_lossy()
                            .to_string(),
                    );
                }
                c => panic!("{limit} {args:?}: exit {c:?}: {err}"),
            }
        }
        check_complete(&dir);
    }
    // the failures fell on each kind of file
    for f in [
        "itc-nominal.csv",
        "predicted-ptc.csv",
        "designed.toml",
        "summary.json",
        "figure.svg",
    ] {
        assert!(failed.contains(f), "{f} never failed: {failed:?}");
    }
}

/// Every file under `dir` is whole: no temporary files, JSON parses, CSV rows are complete,
/// PNG decodes.
fn check_complete(dir: &Path) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            check_complete(&p);
            continue;
        }
        let name = p.file_name().unwrap().to_string_lossy().to_string();
        assert!(
            !name.ends_with(".tmp"),
            "temporary file left: {}",
            p.display()
        );
        let bytes = std::fs::read(&p).unwrap();
        match p.extension().and_then(|x| x.to_str()) {
            Some("json") => {
                serde_json::from_slice::<serde_json::Value>(&bytes)
                    .unwrap_or_else(|e| panic!("{}: {e}", p.display()));
            }
            Some("csv") => {
                let text = String::from_utf8(bytes).unwrap();
                assert!(text.ends_with('\n'), "{}", p.display());
                let mut lines = text.lines();
                let width = lines.next().unwrap().split(',').count();
                for l in lines {
                    assert_eq!(l.split(',').count(), width, "{}: {l}", p.display());
                }
            }
            Some("png") => {
                image::load_from_memory(&bytes).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
            }
            Some("toml") => {
                toml::from_str::<toml::Table>(std::str::from_utf8(&bytes).unwrap())
                    .unwrap_or_else(|e| panic!("{}: {e}", p.display()));
            }
            Some("svg") => {
                assert!(
                    String::from_utf8(bytes)
                        .unwrap()
                        .trim_end()
                        .ends_with("</svg>"),
                    "{}",
                    p.display()
                );
            }
            _ => {}
        }
    }
}
