//! Golden outputs: every built-in scenario, run by `ptc run`, writes the same numbers as the
//! recorded outputs in `tests/golden/<scenario>/` (gzip-compressed): `summary.json` and
//! `obstacles.json` without wall-clock times, and every CSV file.
//!
//! Numbers agree to `1e-12·max(1, |x|)`; integers (step counts, seeds) and strings exactly. A
//! change that alters the numbers on purpose records new goldens in the same commit and says why:
//! `PTC_UPDATE_GOLDEN=1 cargo test --release -p ptc-cli --test golden`.

use flate2::read::GzDecoder;
use flate2::write::GzEncoder;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::process::Command;

const SCENARIOS: &[&str] = &[
    "paper-fig2",
    "planar-obstacle",
    "panda-obstacle",
    "textbook-fl",
];

const TOL: f64 = 1e-12;

fn golden_dir(scenario: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/golden")
        .join(scenario)
}

fn run(scenario: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("ptc-golden-{}-{scenario}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let out = Command::new(env!("CARGO_BIN_EXE_ptc"))
        .args(["run", scenario, "--quiet", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "ptc run {scenario}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    dir
}

/// The compared files of an output directory: CSV and JSON, sorted by name.
fn compared_files(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".csv") || n.ends_with(".json"))
        .collect();
    v.sort();
    v
}

fn read_gz(path: &Path) -> String {
    let mut s = String::new();
    GzDecoder::new(std::fs::File::open(path).unwrap_or_else(|e| {
        panic!(
            "golden file {} missing ({e}); record with PTC_UPDATE_GOLDEN=1",
            path.display()
        )
    }))
    .read_to_string(&mut s)
    .unwrap();
    s
}

fn write_gz(path: &Path, text: &str) {
    let mut e = GzEncoder::new(Vec::new(), flate2::Compression::best());
    e.write_all(text.as_bytes()).unwrap();
    std::fs::write(path, e.finish().unwrap()).unwrap();
}

fn close(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits() || (a - b).abs() <= TOL * a.abs().max(1.0)
}

/// JSON values equal up to `TOL` for non-integer numbers; `wall_seconds` keys are skipped.
fn compare_json(a: &serde_json::Value, b: &serde_json::Value, path: &str, errs: &mut Vec<String>) {
    use serde_json::Value as V;
    match (a, b) {
        (V::Object(x), V::Object(y)) => {
            let keys: std::collections::BTreeSet<&String> = x
                .keys()
                .chain(y.keys())
                .filter(|k| *k != "wall_seconds")
                .collect();
            for k in keys {
                match (x.get(k), y.get(k)) {
                    (Some(p), Some(q)) => compare_json(p, q, &format!("{path}.{k}"), errs),
                    _ => errs.push(format!("{path}.{k}: present in only one of the two")),
                }
            }
        }
        (V::Array(x), V::Array(y)) => {
            if x.len() != y.len() {
                errs.push(format!("{path}: {} entries, golden {}", x.len(), y.len()));
                return;
            }
            for (i, (p, q)) in x.iter().zip(y).enumerate() {
                compare_json(p, q, &format!("{path}[{i}]"), errs);
            }
        }
        (V::Number(x), V::Number(y)) => {
            let same = match (x.as_u64(), y.as_u64(), x.as_i64(), y.as_i64()) {
                (Some(p), Some(q), _, _) => p == q,
                (_, _, Some(p), Some(q)) => p == q,
                _ => close(x.as_f64().unwrap(), y.as_f64().unwrap()),
            };
            if !same {
                errs.push(format!("{path}: {x}, golden {y}"));
            }
        }
        _ => {
            if a != b {
                errs.push(format!("{path}: {a}, golden {b}"));
            }
        }
    }
}

fn compare_csv(a: &str, b: &str, file: &str, errs: &mut Vec<String>) {
    let (la, lb): (Vec<&str>, Vec<&str>) = (a.lines().collect(), b.lines().collect());
    if la.len() != lb.len() {
        errs.push(format!("{file}: {} lines, golden {}", la.len(), lb.len()));
        return;
    }
    if la.first() != lb.first() {
        errs.push(format!("{file}: header {:?}, golden {:?}", la[0], lb[0]));
        return;
    }
    let mut worst = (0.0f64, String::new());
    let mut bad = 0usize;
    for (k, (x, y)) in la.iter().zip(&lb).enumerate().skip(1) {
        let (fx, fy): (Vec<&str>, Vec<&str>) = (x.split(',').collect(), y.split(',').collect());
        if fx.len() != fy.len() {
            errs.push(format!(
                "{file}:{}: {} fields, golden {}",
                k + 1,
                fx.len(),
                fy.len()
            ));
            return;
        }
        for (j, (p, q)) in fx.iter().zip(&fy).enumerate() {
            // text fields (the run table's case names and status, an empty value) match exactly
            let (Ok(p), Ok(q)) = (p.parse::<f64>(), q.parse::<f64>()) else {
                if p != q {
                    bad += 1;
                    if !worst.0.is_nan() && worst.0 < f64::INFINITY {
                        worst = (
                            f64::INFINITY,
                            format!("{file}:{} field {}: {p:?}, golden {q:?}", k + 1, j + 1),
                        );
                    }
                }
                continue;
            };
            if !close(p, q) {
                bad += 1;
                let d = (p - q).abs() / q.abs().max(1.0);
                if d > worst.0 || d.is_nan() {
                    worst = (
                        d,
                        format!("{file}:{} field {}: {p}, golden {q}", k + 1, j + 1),
                    );
                }
            }
        }
    }
    if bad > 0 {
        errs.push(format!(
            "{file}: {bad} values differ by more than {TOL:e}; the largest (relative {:.3e}) at {}",
            worst.0, worst.1
        ));
    }
}

#[test]
fn builtin_scenarios_write_the_golden_outputs() {
    let update = std::env::var_os("PTC_UPDATE_GOLDEN").is_some();
    let mut errs = Vec::new();
    for sc in SCENARIOS {
        let out = run(sc);
        let gdir = golden_dir(sc);
        let files = compared_files(&out);
        assert!(files.iter().any(|f| f == "summary.json"));
        if update {
            let _ = std::fs::remove_dir_all(&gdir);
            std::fs::create_dir_all(&gdir).unwrap();
            for f in &files {
                let text = std::fs::read_to_string(out.join(f)).unwrap();
                write_gz(&gdir.join(format!("{f}.gz")), &text);
            }
        } else {
            let mut golden: Vec<String> = std::fs::read_dir(&gdir)
                .unwrap_or_else(|e| panic!("no goldens in {} ({e})", gdir.display()))
                .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                .filter_map(|n| n.strip_suffix(".gz").map(str::to_string))
                .collect();
            golden.sort();
            if golden != files {
                errs.push(format!("{sc}: files {files:?}, golden {golden:?}"));
            }
            for f in files.iter().filter(|f| golden.contains(f)) {
                let text = std::fs::read_to_string(out.join(f)).unwrap();
                let gold = read_gz(&gdir.join(format!("{f}.gz")));
                let what = format!("{sc}/{f}");
                if f.ends_with(".json") {
                    let a: serde_json::Value = serde_json::from_str(&text).unwrap();
                    let b: serde_json::Value = serde_json::from_str(&gold).unwrap();
                    compare_json(&a, &b, &what, &mut errs);
                } else {
                    compare_csv(&text, &gold, &what, &mut errs);
                }
            }
        }
        let _ = std::fs::remove_dir_all(&out);
    }
    assert!(
        errs.is_empty(),
        "outputs differ from the goldens:\n{}",
        errs.join("\n")
    );
}
