//! Closed-loop simulation of the paper's example (Section IV-B): one disturbed PTC run to 50 s at
//! rtol = 1e-8, atol = 1e-10, one evaluation of its closed-loop right-hand side (ITC, eq. 19
//! transform, model, disturbance, 2×2 solve), the same run built from the scenario file as
//! `ptc run` builds it, and a small Monte Carlo study on 1 and 2 threads.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use ptc::control::*;
use ptc::mapping::FractionalPolynomial;
use ptc::plant::TwoLinkPaper;
use ptc::sim::disturbance::*;
use ptc::sim::integrate::OdeSystem;
use ptc::sim::*;

const DEG: f64 = std::f64::consts::PI / 180.0;

fn itc() -> ItcSum<PdGravity, JointLimits> {
    let pd = PdGravity::diagonal(&[-0.1, -0.1], &[-1.0, -1.0], &[90.0 * DEG, 0.0], true).unwrap();
    let jl = JointLimits::new(
        2,
        vec![JointLimit {
            joint: 1,
            q_min: -3.0 * DEG,
            q_max: 3.0 * DEG,
            rho: 0.5 * DEG,
            eta: 1e-9,
        }],
    )
    .unwrap();
    pd.plus(jl)
}

fn one_run(ptc: bool, seed: Option<u64>) -> Solution {
    let d: Box<dyn Disturbance> = match seed {
        Some(s) => Box::new(
            integrated_noise(NoiseModel::SampledIntegrated, 2, 0.1, 0.01, 0.0, 50.0, s).unwrap(),
        ),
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
        Box::new(ItcController::new(TwoLinkPaper::default(), itc()).unwrap())
    };
    simulate(&mut plant, &mut c, &d, &[0.0, 0.0], &[0.0, 0.0], &opts).unwrap()
}

fn paper_ptc() -> PrescribedTime<TwoLinkPaper, ItcSum<PdGravity, JointLimits>, FractionalPolynomial>
{
    PrescribedTime::new(
        TwoLinkPaper::default(),
        itc(),
        FractionalPolynomial::paper_example(),
        0.0,
        Switching::time(1.0),
    )
    .unwrap()
}

/// One evaluation of `F(t, y)` at states along a sweep of `t` over the gain schedule; the
/// state moves a little at every call, as in an integration, so that no cache of the last
/// configuration's `sin`/`cos` is hit.
fn bench_rhs(c: &mut Criterion) {
    let d = integrated_noise(NoiseModel::SampledIntegrated, 2, 0.1, 0.01, 0.0, 50.0, 1).unwrap();
    let mut plant = TwoLinkPaper::default();
    let mut ctrl = paper_ptc();
    let mut sys = ClosedLoop::new(&mut plant, &mut ctrl, &d).unwrap();
    let mut dy = [0.0; 4];
    let mut t = 0.0;
    let mut q1 = 0.7;
    c.bench_function("closed_loop_rhs_paper_fig2", |b| {
        b.iter(|| {
            t += 1.234e-4;
            q1 += 1e-9;
            if t > 25.0 {
                t = 0.0;
                q1 = 0.7;
            }
            sys.rhs(
                black_box(t),
                black_box(&[q1, 2.7 * DEG, 0.3, -0.01]),
                &mut dy,
            );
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
