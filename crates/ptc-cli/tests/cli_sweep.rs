//! `ptc run` of a sweep and of shards, and `ptc merge`: the merged directory equals the
//! unsharded one file by file; bad shard sets are refused.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn ptc() -> Command {
    Command::new(env!("CARGO_BIN_EXE_ptc"))
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("ptc-cli-sweep-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn ok(out: Output) -> Output {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// The example sweep, smaller: 15 points, 2 disturbed runs per controller, 30 s.
fn small_sweep(dir: &Path) -> PathBuf {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper-fig2-sweep.toml"),
    )
    .unwrap()
    .replace("runs = 20", "runs = 2")
    .replace("t_end = 50.0", "t_end = 35.0");
    let f = dir.join("sweep.toml");
    std::fs::write(&f, text).unwrap();
    f
}

fn files(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| !n.starts_with('.'))
        .collect();
    v.sort();
    v
}

#[test]
fn merged_shards_equal_the_unsharded_run_file_by_file() {
    let dir = tmp("merge");
    let sc = small_sweep(&dir);
    let whole = dir.join("whole");
    ok(ptc()
        .arg("run")
        .arg(&sc)
        .args(["--quiet", "--out"])
        .arg(&whole)
        .output()
        .unwrap());
    // τ × ε over a full grid: the heat map too
    assert_eq!(
        files(&whole),
        [
            "heatmap.png",
            "heatmap.svg",
            "points.json",
            "runs.csv",
            "runs.parquet",
            "sweep.png",
            "sweep.svg"
        ]
    );
    let csv = std::fs::read_to_string(whole.join("runs.csv")).unwrap();
    // 15 points × (2 nominal + 2 × 2 disturbed), and the header
    assert_eq!(csv.lines().count(), 1 + 15 * 6);
    assert!(csv
        .lines()
        .next()
        .unwrap()
        .starts_with("run_id,point,ptc.tau,ptc.switching.epsilon,case,"));
    let n = 4;
    let shards: Vec<PathBuf> = (0..n).map(|k| dir.join(format!("shard{k}"))).collect();
    for (k, d) in shards.iter().enumerate() {
        ok(ptc()
            .arg("run")
            .arg(&sc)
            .args([
                "--quiet",
                "--threads",
                "1",
                "--shard",
                &format!("{k}/{n}"),
                "--out",
            ])
            .arg(d)
            .output()
            .unwrap());
        assert_eq!(files(d), ["runs.csv", "runs.parquet"]);
    }
    let merged = dir.join("merged");
    ok(ptc()
        .arg("merge")
        .args(shards.iter().rev())
        .arg("--out")
        .arg(&merged)
        .output()
        .unwrap());
    assert_eq!(files(&merged), files(&whole));
    for f in files(&whole) {
        assert!(
            std::fs::read(whole.join(&f)).unwrap() == std::fs::read(merged.join(&f)).unwrap(),
            "{f} differs"
        );
    }

    // a missing shard, a duplicated one, one of another scenario: refused, naming them
    let err = |args: &[&PathBuf]| {
        let out = ptc()
            .arg("merge")
            .args(args)
            .arg("--out")
            .arg(dir.join("bad"))
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2));
        String::from_utf8_lossy(&out.stderr).into_owned()
    };
    let e = err(&[&shards[0], &shards[1], &shards[3]]);
    assert!(e.contains("missing") && e.contains("k = 2"), "{e}");
    let e = err(&[&shards[0], &shards[1], &shards[1], &shards[2], &shards[3]]);
    assert!(e.contains("twice"), "{e}");
    let other = dir.join("other");
    ok(ptc()
        .arg("run")
        .arg(&sc)
        .args(["--quiet", "--seed", "7", "--shard", "2/4", "--out"])
        .arg(&other)
        .output()
        .unwrap());
    let e = err(&[&shards[0], &shards[1], &other, &shards[3]]);
    assert!(e.contains("another scenario"), "{e}");
    let e = err(&[&shards[0], &dir]);
    assert!(e.contains("runs.parquet"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_plain_scenario_shards_too_and_bad_shards_are_refused() {
    let dir = tmp("plain");
    for (k, d) in ["a", "b"].iter().enumerate() {
        ok(ptc()
            .args(["run", "paper-fig2", "--runs", "22", "--quiet"])
            .args(["--shard", &format!("{k}/2"), "--out"])
            .arg(dir.join(d))
            .output()
            .unwrap());
    }
    ok(ptc()
        .arg("merge")
        .arg(dir.join("a"))
        .arg(dir.join("b"))
        .arg("--out")
        .arg(dir.join("m"))
        .output()
        .unwrap());
    // the unsharded run: the merge writes every one of its files, the same bytes (summary.json:
    // the same apart from the wall-clock times). 22 runs, of which the figure draws 20: the run
    // draws it as soon as they are in, while the other runs go on, the merge after the study
    ok(ptc()
        .args(["run", "paper-fig2", "--runs", "22", "--quiet", "--out"])
        .arg(dir.join("w"))
        .output()
        .unwrap());
    let (w, m) = (dir.join("w"), dir.join("m"));
    assert_eq!(files(&m), files(&w));
    for f in [
        "runs.parquet",
        "runs.csv",
        "points.json",
        "figure.png",
        "figure.svg",
        "ptc-nominal.csv",
        "itc-disturbed.csv",
    ] {
        assert!(files(&w).contains(&f.to_string()), "{f} missing");
    }
    for f in files(&w) {
        if f == "summary.json" {
            continue;
        }
        assert!(
            std::fs::read(w.join(&f)).unwrap() == std::fs::read(m.join(&f)).unwrap(),
            "{f} differs"
        );
    }
    let summary = |d: &Path| {
        let mut v: serde_json::Value =
            serde_json::from_slice(&std::fs::read(d.join("summary.json")).unwrap()).unwrap();
        strip_wall_seconds(&mut v);
        v
    };
    let (sw, sm) = (summary(&w), summary(&m));
    assert_eq!(sw, sm);
    assert_eq!(sw["monte_carlo"]["runs"], 22);
    assert!(sw["cases"].as_array().unwrap().len() == 4, "{sw}");
    for bad in ["2/2", "1/0", "x"] {
        let out = ptc()
            .args(["run", "paper-fig2", "--quiet", "--shard", bad, "--out"])
            .arg(dir.join("bad"))
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{bad}");
        assert!(String::from_utf8_lossy(&out.stderr).contains("shard"));
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// Removes every `wall_seconds` field (the one thing two runs of a study do not share).
fn strip_wall_seconds(v: &mut serde_json::Value) {
    match v {
        serde_json::Value::Object(m) => {
            m.remove("wall_seconds");
            m.values_mut().for_each(strip_wall_seconds);
        }
        serde_json::Value::Array(a) => a.iter_mut().for_each(strip_wall_seconds),
        _ => {}
    }
}
