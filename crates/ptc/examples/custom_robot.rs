//! A user-defined pendulum with only the four required `EulerLagrange` methods, from 1 rad to 0 by
//! a PD + g ITC (eq. 36) and by its PTC (eq. 19, K1 map of eq. 29, τ = 2 s, ε = 0.2 s, eq. 26p).
use nalgebra::DMatrix;
use ptc::control::{ItcController, PdGravity, PrescribedTime, Simulated, Switching};
use ptc::{mapping::FractionalPolynomial, plant::EulerLagrange, sim::*};

/// 1 kg on a massless 1 m rod; `q` (rad) is the angle from hanging straight down.
pub struct Pendulum;
#[rustfmt::skip]
impl EulerLagrange for Pendulum {
    fn dof(&self) -> usize { 1 }
    fn mass_matrix(&mut self, _q: &[f64], m: &mut DMatrix<f64>) { m[(0, 0)] = 1.0 }
    fn coriolis_matrix(&mut self, _q: &[f64], _v: &[f64], c: &mut DMatrix<f64>) { c[(0, 0)] = 0.0 }
    fn gravity(&mut self, q: &[f64], g: &mut [f64]) { g[0] = 9.81 * q[0].sin() }
}
/// `|q(τ)|` (rad) from `q = 1 rad`, `q̇ = 0` under `c`: the last sample of a run to `t = τ = 2 s`.
pub fn error_at_tau(c: &mut dyn Simulated) -> ptc::Result<f64> {
    let opts = SimOptions {
        t_end: 2.0,
        ..Default::default()
    };
    let d = disturbance::NoDisturbance { n: 1 };
    let sol = simulate(&mut Pendulum, c, &d, &[1.0], &[0.0], &opts)?;
    let q = sol.into_result()?.trajectory.q;
    Ok(q[q.len() - 1].abs())
}
/// The errors at τ of the ITC (`q̈ = −q − 2q̇`: about 0.41 rad) and of its PTC.
pub fn errors() -> ptc::Result<(f64, f64)> {
    let itc = PdGravity::diagonal(&[-1.0], &[-2.0], &[0.0], true)?;
    let kappa = FractionalPolynomial::k1(2.0, 1.0, 1.0)?; // κ(t) = 2t/(2 − t): a = τ^c, κ̇(0) = 1
    let mut ptc = PrescribedTime::new(Pendulum, itc.clone(), kappa, 0.0, Switching::time(0.2))?;
    let e_itc = error_at_tau(&mut ItcController::new(Pendulum, itc)?)?;
    Ok((e_itc, error_at_tau(&mut ptc)?))
}
fn main() -> ptc::Result<()> {
    let (itc, ptc) = errors()?;
    println!("error at τ = 2 s: ITC {itc:.3e} rad, PTC {ptc:.3e} rad");
    Ok(())
}
