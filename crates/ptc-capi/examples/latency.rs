//! Real-time latency of `ptc_torque`: `CALLS` calls (default 10⁷) for the paper's arm and for the
//! Panda (7 joints, obstacle avoidance and URDF joint limits), each timed on its own; prints p50,
//! p99.9, p99.999 and the maximum. `cargo run --release -p ptc-capi --example latency [CALLS]`.

use ptc_capi::*;
use std::time::Instant;

fn main() {
    let calls: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(10_000_000);
    for name in ["paper-fig2", "panda-obstacle"] {
        let text = ptc::scenario::builtin_text(name).unwrap();
        let mut err = [0 as std::ffi::c_char; 512];
        let c = unsafe {
            ptc_controller_from_toml(
                text.as_ptr().cast(),
                text.len(),
                PTC_LAW_PTC,
                err.as_mut_ptr(),
                512,
            )
        };
        assert!(!c.is_null());
        let n = unsafe { ptc_controller_dof(c) };
        let sc = ptc::scenario::Scenario::builtin(name).unwrap();
        let tau = sc.ptc.tau;
        let (mut q, dq, mut u) = (sc.initial.q.clone(), vec![0.01; n], vec![0.0; n]);
        let mut ns = Vec::with_capacity(calls);
        for k in 0..calls {
            // sweep the manoeuvre (before and after the switch) and move the state a little
            let t = tau * 1.2 * (k % 100_000) as f64 / 100_000.0;
            q[0] = sc.initial.q[0] + 1e-3 * (k % 97) as f64;
            let start = Instant::now();
            let s = unsafe { ptc_torque(c, t, q.as_ptr(), dq.as_ptr(), u.as_mut_ptr()) };
            let dt = start.elapsed();
            assert_eq!(s, PtcStatusCode::Ok);
            ns.push(dt.as_nanos() as u64);
        }
        unsafe { ptc_free(c) };
        ns.sort_unstable();
        let p = |x: f64| ns[((x * (calls - 1) as f64).round() as usize).min(calls - 1)];
        println!(
            "{name:<16} n = {n}: {calls} calls: p50 {} ns, p99.9 {} ns, p99.999 {} ns, max {} ns",
            p(0.5),
            p(0.999),
            p(0.99999),
            ns[calls - 1]
        );
    }
}
