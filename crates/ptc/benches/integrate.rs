//! Throughput of the integrators on the 4-state stiff linear test system (eigenvalues −2090,
//! −41, −55 ± 38i) with smooth forcing, over 1 s at `rtol = 1e-8`, `atol = 1e-10`.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use nalgebra::{DMatrix, Matrix2, Matrix4, Vector4};
use ptc::sim::integrate::{Dopri5, OdeSystem, Rk4, Rodas4, Stepper, Tolerances};

struct Forced {
    a: Matrix4<f64>,
}

fn g(t: f64) -> (Vector4<f64>, Vector4<f64>) {
    (
        Vector4::new(t.sin(), (2.0 * t).cos(), 1.0, 0.5),
        Vector4::new(t.cos(), -2.0 * (2.0 * t).sin(), 0.0, 0.0),
    )
}

impl OdeSystem for Forced {
    fn dim(&self) -> usize {
        4
    }
    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) {
        let (g, gd) = g(t);
        let f = self.a * (Vector4::from_column_slice(y) - g) + gd;
        dy.copy_from_slice(f.as_slice());
    }
    fn jacobian(&mut self, _t: f64, _y: &[f64], jac: &mut DMatrix<f64>) -> bool {
        jac.copy_from(&self.a);
        true
    }
}

fn system() -> Forced {
    let v = Matrix4::new(
        1.0, 0.2, -0.3, 0.1, //
        0.1, 1.0, 0.25, -0.2, //
        -0.2, 0.3, 1.0, 0.15, //
        0.3, -0.1, 0.2, 1.0,
    );
    let mut d = Matrix4::zeros();
    d[(0, 0)] = -2090.0;
    d[(1, 1)] = -41.0;
    d.fixed_view_mut::<2, 2>(2, 2)
        .copy_from(&Matrix2::new(-55.0, 38.0, -38.0, -55.0));
    Forced {
        a: v * d * v.try_inverse().unwrap(),
    }
}

fn bench(c: &mut Criterion) {
    let tol = Tolerances {
        rtol: 1e-8,
        atol: 1e-10,
    };
    let y0 = [1.0, -0.5, 2.0, 0.3];
    let mut group = c.benchmark_group("integrate_stiff_4x4_1s");
    let mut run = |name: &str, st: &mut dyn Stepper| {
        let mut s = system();
        group.bench_function(name, |b| {
            b.iter(|| {
                st.reset(&mut s, 0.0, &y0);
                st.advance_to(&mut s, 1.0).unwrap();
                black_box(st.y()[0])
            })
        });
    };
    run("dopri5", &mut Dopri5::new(4, tol).unwrap());
    run("rodas4", &mut Rodas4::new(4, tol).unwrap());
    run("rk4_h1e-3", &mut Rk4::new(4, 1e-3).unwrap());
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
