//! Closed-loop simulation of the paper's example (Section IV-B): one disturbed PTC run to 50 s at
//! rtol = 1e-8, atol = 1e-10, one evaluation of its closed-loop right-hand side (ITC, eq. 19
//! transform, model, disturbance, 2×2 solve), the same run built from the scenario file as
//! `ptc run` builds it, and a small Monte Carlo study on 1 and 2 threads.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use ptc::control::*;
use ptc::plant::TwoLinkPaper;
use ptc::sim::disturbance::*;
use ptc::sim::integrate::OdeSystem;
use ptc::sim::*;

mod fixtures;
use fixtures::{paper_disturbance, paper_itc, paper_ptc, RhsSweep};

fn one_run(ptc: bool, seed: Option<u64>) -> Solution {
    let d: Box<dyn Disturbance> = match seed {
        Some(s) => Box::new(paper_disturbance(s)),
        None => Box::new(NoDisturbance { n: 2 }),
    };
    let mut plant = TwoLinkPaper::default();
    let opts = SimOptions {
        t_end: 50.0,
        extra_outputs: vec![19.0, 20.0],
        ..SimOptions::default()
    };
    let mut c: Box<dyn Simulated> = if ptc {
        Box::new(paper_ptc())
    } else {
        Box::new(ItcController::new(TwoLinkPaper::default(), paper_itc()).unwrap())
    };
    simulate(&mut plant, &mut c, &d, &[0.0, 0.0], &[0.0, 0.0], &opts).unwrap()
}

/// One evaluation of `F(t, y)` at states along a sweep of `t` over the gain schedule; the
/// state moves a little at every call, as in an integration, so that no cache of the last
/// configuration's `sin`/`cos` is hit.
fn bench_rhs(c: &mut Criterion) {
    let d = paper_disturbance(1);
    let mut plant = TwoLinkPaper::default();
    let mut ctrl = paper_ptc();
    let mut sys = ClosedLoop::new(&mut plant, &mut ctrl, &d).unwrap();
    let mut dy = [0.0; 4];
    let mut sweep = RhsSweep::default();
    c.bench_function("closed_loop_rhs_paper_fig2", |b| {
        b.iter(|| {
            let (t, y) = sweep.next_state();
            sys.rhs(black_box(t), black_box(&y), &mut dy);
            black_box(dy);
        })
    });
}

fn bench(c: &mut Criterion) {
    bench_rhs(c);
    let built = ptc::scenario::Scenario::builtin("paper-fig2")
        .unwrap()
        .build()
        .unwrap();
    let case = ptc::study::Case {
        controller: ptc::scenario::ControllerKind::Ptc,
        disturbed: true,
        index: Some(0),
        seed: Some(1),
    };
    let mut g = c.benchmark_group("paper_fig2");
    g.sample_size(20);
    g.bench_function("ptc_disturbed_run", |b| b.iter(|| one_run(true, Some(1))));
    g.bench_function("ptc_nominal_run", |b| b.iter(|| one_run(true, None)));
    g.bench_function("itc_disturbed_run", |b| b.iter(|| one_run(false, Some(1))));
    g.bench_function("scenario_ptc_disturbed_run", |b| {
        b.iter(|| ptc::study::run_case(&built, &case, false).unwrap())
    });
    g.finish();

    let mut g = c.benchmark_group("monte_carlo_40_disturbed_runs");
    g.sample_size(10);
    for threads in [1usize, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        g.bench_function(format!("{threads}_threads"), |b| {
            b.iter(|| {
                pool.install(|| {
                    monte_carlo(
                        20,
                        1,
                        |i, s| (one_run(true, Some(s)), one_run(false, Some(s)), i),
                        || (),
                    )
                })
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
