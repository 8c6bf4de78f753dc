//! Cost of evaluating time-scale functions and their inverses (closed form vs root finder).

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use ptc::mapping::{FractionalPolynomial, Logarithmic, MeanOfM, Sum, Tangent, TimeScale};

fn bench(c: &mut Criterion) {
    let paper = FractionalPolynomial::paper_example();
    let frac3 =
        FractionalPolynomial::new(20.0, &[(20.0, 1.0, 1.0), (0.5, 1.5, 2.0), (0.1, 2.0, 0.5)])
            .unwrap();
    let tan2 = Tangent::new(20.0, &[(12.0, 1.0), (1.0, 2.0)]).unwrap();
    let sum = Sum::new(vec![
        Box::new(FractionalPolynomial::paper_example()),
        Box::new(Logarithmic::new(20.0, &[20.0]).unwrap()),
    ])
    .unwrap();
    let mean = MeanOfM::new(vec![
        Box::new(FractionalPolynomial::paper_example()),
        Box::new(Logarithmic::new(20.0, &[20.0]).unwrap()),
    ])
    .unwrap();
    let mut g = c.benchmark_group("mapping");
    g.bench_function("eval/paper", |b| b.iter(|| paper.eval(black_box(13.7))));
    g.bench_function("eval/frac3", |b| b.iter(|| frac3.eval(black_box(13.7))));
    g.bench_function("eval/tan2", |b| b.iter(|| tan2.eval(black_box(13.7))));
    g.bench_function("mu/paper_closed", |b| b.iter(|| paper.mu(black_box(1e3))));
    g.bench_function("mu/frac3_root", |b| b.iter(|| frac3.mu(black_box(1e3))));
    g.bench_function("mu/sum_root", |b| b.iter(|| sum.mu(black_box(1e3))));
    g.bench_function("eval/mean_of_m_root", |b| {
        b.iter(|| mean.eval(black_box(13.7)))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
