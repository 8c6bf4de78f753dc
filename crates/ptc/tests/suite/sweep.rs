//! Sweeps: expansion of `[sweep]` into points, errors naming the field, shards and their merge.

use ptc::scenario::Scenario;
use ptc::study::{merge, RunTable, Shard, Sweep};

/// paper-fig2 with a short horizon and few runs, and a `[sweep]` section.
fn swept(sweep: &str) -> Scenario {
    let text = ptc::scenario::builtin_text("paper-fig2").unwrap();
    let text = text
        .replace("t_end = 50.0", "t_end = 25.0")
        .replace("runs = 20", "runs = 3")
        // κ of class K1 at every τ (eq. 29's a = 20 is K1 at τ = 20 s only)
        .replace("tau = 20.0\n", "tau = 20.0\nscale_to_k1 = true\n");
    Scenario::from_toml_str(&format!("{text}\n{sweep}")).unwrap()
}

const TAU_EPS: &str = r#"
[sweep]
[[sweep.parameter]]
path = "ptc.tau"
values = [15.0, 20.0]
[[sweep.parameter]]
path = "ptc.switching.epsilon"
range = { start = 0.5, stop = 2.0, num = 3, scale = "log" }
"#;

fn err(sweep: &str) -> String {
    let sc = swept(sweep);
    match Sweep::new(&sc).and_then(|s| s.validate()) {
        Ok(()) => panic!("accepted: {sweep}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn grid_sets_each_field_and_the_last_parameter_varies_fastest() {
    let sc = swept(TAU_EPS);
    let points = sc.sweep_points().unwrap();
    assert_eq!(points.len(), 6);
    let got: Vec<(f64, f64)> = points
        .iter()
        .map(|p| {
            (
                p.scenario.ptc.tau,
                p.scenario.ptc.switching.epsilon.unwrap(),
            )
        })
        .collect();
    assert_eq!(got[0], (15.0, 0.5));
    assert_eq!(got[2], (15.0, 2.0));
    assert_eq!(got[3], (20.0, 0.5));
    assert!((got[1].1 - 1.0).abs() < 1e-12, "log midpoint {}", got[1].1);
    for p in &points {
        assert!(p.scenario.sweep.is_none());
        assert_eq!(p.scenario.monte_carlo.seed, 1, "common seeds by default");
        p.scenario.build().unwrap();
    }
}

#[test]
fn zip_lists_array_elements_whole_arrays_and_independent_seeds() {
    let sc = swept(
        r#"
[sweep]
combine = "zip"
seeds = "independent"
[[sweep.parameter]]
path = "initial.q[1]"
values = [0.01, 0.02]
[[sweep.parameter]]
path = "itc.p"
values = [[-0.1, -0.2], [-0.3, -0.4]]
[[sweep.parameter]]
path = "disturbance.sigma"
random = { distribution = "log-uniform", low = 0.01, high = 1.0, samples = 2 }
"#,
    );
    let s = Sweep::new(&sc).unwrap();
    assert_eq!(
        s.columns(),
        ["initial.q[1]", "itc.p[0]", "itc.p[1]", "disturbance.sigma"]
    );
    let p = s.points();
    assert_eq!(p.len(), 2);
    assert_eq!(p[1].scenario.initial.q, vec![0.0, 0.02]);
    assert_eq!(
        p[1].scenario.itc.p,
        ptc::scenario::GainSpec::Diagonal(vec![-0.3, -0.4])
    );
    assert_ne!(
        p[0].scenario.monte_carlo.seed,
        p[1].scenario.monte_carlo.seed
    );
    for q in p {
        match q.scenario.disturbance {
            ptc::scenario::DisturbanceSpec::IntegratedNoise { sigma, .. } => {
                assert!((0.01..=1.0).contains(&sigma), "{sigma}")
            }
            ref d => panic!("{d:?}"),
        }
    }
    // seeded: the same samples again
    assert_eq!(sc.sweep_points().unwrap(), sc.sweep_points().unwrap());
    s.validate().unwrap();
}

#[test]
fn bad_paths_and_values_name_the_field() {
    let one = |path: &str, values: &str| {
        err(&format!(
            "[sweep]\n[[sweep.parameter]]\npath = \"{path}\"\nvalues = {values}\n"
        ))
    };
    let e = one("ptc.nope", "[1.0]");
    assert!(e.contains("ptc.nope"), "{e}");
    let e = one("name", "[1.0]");
    assert!(e.contains("sweep.name") && e.contains("numeric"), "{e}");
    let e = one("initial.q[5]", "[1.0]");
    assert!(
        e.contains("sweep.initial.q[5]") && e.contains("below 2"),
        "{e}"
    );
    let e = one("monte_carlo.runs", "[2.5]");
    assert!(
        e.contains("sweep.monte_carlo.runs") && e.contains("whole"),
        "{e}"
    );
    let e = one("nowhere.tau", "[1.0]");
    assert!(
        e.contains("sweep.nowhere.tau") && e.contains("no `nowhere`"),
        "{e}"
    );
    let e = one("ptc.tau", "[]");
    assert!(e.contains("sweep.ptc.tau"), "{e}");
    // a value the scenario refuses: the point, its values and the field
    let e = one("ptc.switching.epsilon", "[0.5, 30.0]");
    assert!(
        e.contains("sweep point 1") && e.contains("ptc.switching.epsilon") && e.contains("30"),
        "{e}"
    );
    let e = err(
        "[sweep]\n[[sweep.parameter]]\npath = \"ptc.tau\"\nrange = { start = 0.0, stop = 2.0, num = 3, scale = \"log\" }\n",
    );
    assert!(e.contains("sweep.ptc.tau") && e.contains("log"), "{e}");
    let e = err(
        "[sweep]\ncombine = \"zip\"\n[[sweep.parameter]]\npath = \"ptc.tau\"\nvalues = [1.0, 2.0]\n[[sweep.parameter]]\npath = \"itc.p[0]\"\nvalues = [-1.0]\n",
    );
    assert!(e.contains("sweep.combine"), "{e}");
    let e = err("[sweep]\n[[sweep.parameter]]\npath = \"ptc.tau\"\n");
    assert!(e.contains("exactly one of"), "{e}");
    // an unknown key in [sweep] is a parse error naming it
    let text = ptc::scenario::builtin_text("paper-fig2").unwrap();
    let e = Scenario::from_toml_str(&format!("{text}\n[sweep]\nparameter = []\nbogus = 1\n"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("bogus"), "{e}");
}

#[test]
fn shards_are_balanced_by_expected_cost() {
    let sc = swept(TAU_EPS);
    let s = Sweep::new(&sc).unwrap();
    let costs = s.costs();
    let biggest = costs.iter().copied().fold(0.0, f64::max);
    for n in [1, 2, 3, 7] {
        let plan = s.plan(n);
        let mut load = vec![0.0; n];
        for (i, &k) in plan.iter().enumerate() {
            load[k] += costs[i];
        }
        let (lo, hi) = load
            .iter()
            .fold((f64::MAX, 0.0f64), |(a, b), &x| (a.min(x), b.max(x)));
        assert!(hi - lo <= biggest, "n = {n}: loads {load:?}");
        assert_eq!(plan, s.plan(n), "deterministic");
    }
}

#[test]
fn merged_shards_equal_the_whole_study_and_bad_sets_are_refused() {
    let sc = swept(TAU_EPS);
    let s = Sweep::new(&sc).unwrap();
    let whole = s.run(Shard::WHOLE, None, None).unwrap();
    assert_eq!(whole.rows.len(), 6 * (2 + 2 * 3));
    assert!(whole.rows.iter().all(|r| r.failure.is_none()));
    // the PTC reaches its goal by τ at every point of this sweep
    for r in whole.rows.iter().filter(|r| r.case.name() == "ptc-nominal") {
        assert!(r.error_at_tau.unwrap() < 1e-6, "{r:?}");
    }
    let n = 3;
    let parts: Vec<RunTable> = (0..n)
        .map(|k| s.run(Shard::new(k, n).unwrap(), None, None).unwrap())
        .collect();
    let names: Vec<String> = (0..n).map(|k| format!("shard{k}")).collect();
    let merged = merge(parts.clone(), &names).unwrap();
    assert_eq!(merged, whole);
    assert_eq!(merged.to_csv(), whole.to_csv());
    assert_eq!(merged.to_parquet().unwrap(), whole.to_parquet().unwrap());
    assert_eq!(merged.summary(), whole.summary());
    // in any order
    let mut rev = parts.clone();
    rev.reverse();
    assert_eq!(merge(rev, &names).unwrap(), whole);

    let e = merge(parts[..2].to_vec(), &names).unwrap_err().to_string();
    assert!(e.contains("missing") && e.contains("k = 2"), "{e}");
    let dup = vec![parts[0].clone(), parts[1].clone(), parts[1].clone()];
    let e = merge(dup, &names).unwrap_err().to_string();
    assert!(e.contains("twice"), "{e}");
    let mut other = parts.clone();
    let s2 = Sweep::new(&swept(&TAU_EPS.replace("15.0", "16.0"))).unwrap();
    other[1] = s2.run(Shard::new(1, n).unwrap(), None, None).unwrap();
    let e = merge(other, &names).unwrap_err().to_string();
    assert!(
        e.contains("another scenario") && e.contains("shard1"),
        "{e}"
    );
    let mut old = parts.clone();
    old[2].meta.version = "0.0.1".into();
    let e = merge(old, &names).unwrap_err().to_string();
    assert!(e.contains("ptc version"), "{e}");
    let mut short = parts.clone();
    short[0].rows.pop();
    let e = merge(short, &names).unwrap_err().to_string();
    assert!(e.contains("shard0") && e.contains("rerun"), "{e}");
    let two = s.run(Shard::new(0, 2).unwrap(), None, None).unwrap();
    let e = merge(vec![parts[0].clone(), two], &names)
        .unwrap_err()
        .to_string();
    assert!(e.contains("number of shards"), "{e}");
}

#[test]
fn a_plain_study_is_one_point_and_parquet_reads_back() {
    let sc = swept("");
    let s = Sweep::new(&sc).unwrap();
    assert_eq!(s.points().len(), 1);
    assert!(s.columns().is_empty());
    let t = s.run(Shard::new(1, 2).unwrap(), None, None).unwrap();
    // the seeds are those of the study's Monte Carlo, whatever the shard
    for r in t.rows.iter().filter(|r| r.case.disturbed) {
        assert_eq!(
            r.case.seed,
            Some(ptc::sim::run_seed(1, r.case.index.unwrap() as u64))
        );
    }
    let dir = std::env::temp_dir().join(format!("ptc-sweep-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let f = dir.join("runs.parquet");
    std::fs::write(&f, t.to_parquet().unwrap()).unwrap();
    assert_eq!(RunTable::read_parquet(&f).unwrap(), t);
    std::fs::remove_dir_all(&dir).unwrap();
    assert!("3/3".parse::<Shard>().is_err());
    assert!("1/0".parse::<Shard>().is_err());
    assert!("x"
        .parse::<Shard>()
        .unwrap_err()
        .to_string()
        .contains("k/N"));
}

#[test]
fn a_merged_plain_study_gives_the_study_s_table_summary_and_drawn_runs() {
    let sc = swept("");
    let built = sc.build().unwrap();
    let study = ptc::study::run(&built, &ptc::study::StudyOptions::default()).unwrap();
    let s = Sweep::new(&sc).unwrap();
    let table = s.table_of_study(&built, &study).unwrap();
    // the study's own table is the sweep's, and the shards' merged
    assert_eq!(table, s.run(Shard::WHOLE, None, None).unwrap());
    let parts: Vec<RunTable> = (0..3)
        .map(|k| s.run(Shard::new(k, 3).unwrap(), None, None).unwrap())
        .collect();
    let merged = merge(parts.clone(), &["a".into(), "b".into(), "c".into()]).unwrap();
    assert_eq!(merged, table);
    let again = ptc::study::from_table(&built, &merged).unwrap();
    // the drawn runs are simulated again, bit for bit
    let drawn: Vec<_> = study
        .cases
        .iter()
        .filter(|c| {
            c.case
                .index
                .is_none_or(|i| i < sc.monte_carlo.figure_runs.max(1))
        })
        .collect();
    assert_eq!(again.cases.len(), drawn.len());
    for (a, b) in again.cases.iter().zip(&drawn) {
        assert_eq!(a.case, b.case);
        assert_eq!(a.solution.trajectory, b.solution.trajectory);
    }
    let mut want = study.summary.clone();
    let mut got = again.summary.clone();
    for s in [&mut want, &mut got] {
        s.wall_seconds = 0.0;
        s.cases.iter_mut().for_each(|c| c.wall_seconds = 0.0);
        if let Some(mc) = s.monte_carlo.as_mut() {
            mc.wall_seconds = 0.0;
        }
    }
    assert_eq!(
        serde_json::to_string(&got).unwrap(),
        serde_json::to_string(&want).unwrap()
    );
    assert!(want.monte_carlo.as_ref().unwrap().ptc.is_some());
    // a shard's table, or another scenario's, is refused
    let e = ptc::study::from_table(&built, &parts[0])
        .unwrap_err()
        .to_string();
    assert!(e.contains("shard"), "{e}");
    let mut other = swept("");
    other.monte_carlo.runs = 2;
    let e = ptc::study::from_table(&other.build().unwrap(), &merged)
        .unwrap_err()
        .to_string();
    assert!(e.contains("not of this scenario"), "{e}");
}

#[test]
fn huge_ranges_samples_and_run_counts_are_errors_not_allocations() {
    // a range or random draw of 10¹⁸ values overflowed the capacity of its list (a panic)
    let e = err(
        "[sweep]\n[[sweep.parameter]]\npath = \"ptc.tau\"\nrange = { start = 1.0, stop = 2.0, num = 1000000000000000000 }\n",
    );
    assert!(
        e.contains("sweep.ptc.tau") && e.contains("range.num"),
        "{e}"
    );
    let e = err(
        "[sweep]\n[[sweep.parameter]]\npath = \"ptc.tau\"\nrandom = { distribution = \"uniform\", low = 1.0, high = 2.0, samples = 2000000000000000000 }\n",
    );
    assert!(
        e.contains("sweep.ptc.tau") && e.contains("random.samples"),
        "{e}"
    );
    // 10¹² disturbed runs were listed (2·10¹² cases) before their number was refused
    let text = ptc::scenario::builtin_text("paper-fig2").unwrap();
    let sc = Scenario::from_toml_str(&text.replace("runs = 20", "runs = 1000000000000")).unwrap();
    let e = Sweep::new(&sc).unwrap_err().to_string();
    assert!(e.contains("sweep") && e.contains("runs"), "{e}");
}

/// An empty table of the plain paper-fig2 study (one point, no parameter columns).
fn empty_table() -> RunTable {
    RunTable {
        meta: ptc::study::table::TableMeta {
            scenario: String::new(),
            scenario_hash: String::new(),
            version: ptc::study::table::VERSION.to_string(),
            shard: Shard::WHOLE,
            total_runs: 0,
        },
        parameters: Vec::new(),
        rows: Vec::new(),
    }
}

#[test]
fn a_run_table_with_the_case_column_before_the_point_column_is_an_error() {
    let b = empty_table().to_record_batch().unwrap();
    let names: Vec<String> = b
        .schema()
        .fields()
        .iter()
        .map(|f| f.name().clone())
        .collect();
    let point = names.iter().position(|n| n == "point").unwrap();
    // `point` moved to the end: the parameter columns `names[point + 1..case]` were sliced
    // with an end before their start (a panic)
    let order: Vec<usize> = (0..names.len())
        .filter(|&i| i != point)
        .chain([point])
        .collect();
    let moved = b.project(&order).unwrap();
    let e = RunTable::from_record_batches(&moved.schema(), &[moved])
        .unwrap_err()
        .to_string();
    assert!(e.contains("`case`") && e.contains("`point`"), "{e}");
}

#[test]
fn a_run_table_whose_rows_do_not_fit_its_columns_is_an_error() {
    let sc = swept(TAU_EPS);
    let s = Sweep::new(&sc).unwrap();
    // a table of the sweep with other parameter columns than the scenario's (one, not its
    // two): merged, it had the scenario's two columns and rows of one value, and writing it
    // indexed past the rows' values (a panic)
    let rows: Vec<ptc::study::RunRow> = (0..s.len())
        .map(|run_id| ptc::study::RunRow {
            run_id,
            point: 0,
            parameters: vec![1.0],
            case: ptc::study::Case {
                controller: ptc::scenario::ControllerKind::Itc,
                disturbed: false,
                index: None,
                seed: None,
            },
            error_at_switch: None,
            error_at_tau: None,
            error_at_end: None,
            t_switch: None,
            peak_torque: 0.0,
            steps: 0,
            rejected_steps: 0,
            failure: None,
        })
        .collect();
    let t = RunTable {
        meta: ptc::study::table::TableMeta {
            scenario: sc.to_toml().unwrap(),
            scenario_hash: s.hash(),
            version: ptc::study::table::VERSION.to_string(),
            shard: Shard::WHOLE,
            total_runs: s.len(),
        },
        parameters: vec!["x".into()],
        rows,
    };
    let e = merge(vec![t.clone()], &["dir".into()])
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("parameter columns") && e.contains("ptc.tau"),
        "{e}"
    );
    // and a table written with more columns than its rows have values
    let mut wide = t;
    wide.parameters.push("y".into());
    let e = wide.to_parquet().unwrap_err().to_string();
    assert!(e.contains("parameter"), "{e}");
}

#[test]
fn a_shard_table_claiming_a_huge_shard_count_is_refused_at_once() {
    // `0/2⁴⁰` alone: every missing shard (2⁴⁰ − 1 of them) was listed in the message
    let mut t = empty_table();
    t.meta.shard = Shard::new(0, 1 << 40).unwrap();
    let e = merge(vec![t], &["dir".into()]).unwrap_err().to_string();
    assert!(
        e.contains("1099511627775 of 1099511627776 shards missing")
            && e.contains("k = 1, 2, 3")
            && e.contains("..."),
        "{e}"
    );
}
