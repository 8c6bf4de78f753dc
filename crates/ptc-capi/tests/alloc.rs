//! `ptc_torque` does not allocate: counted with a global allocator across the FFI entry point,
//! on the calling thread (the test harness's own threads may allocate meanwhile).

use ptc_capi::*;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;
thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn allocations() -> usize {
    ALLOCATIONS.with(Cell::get)
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        // `try_with`: the slot may be gone while a thread exits
        let _ = ALLOCATIONS.try_with(|n| n.set(n.get() + 1));
        System.alloc(l)
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        System.dealloc(p, l)
    }
}

#[global_allocator]
static A: Counting = Counting;

fn controller(name: &str) -> *mut PtcController {
    let text = ptc::scenario::builtin_text(name).unwrap();
    let mut err = [0 as std::ffi::c_char; 256];
    let c = unsafe {
        ptc_controller_from_toml(
            text.as_ptr().cast(),
            text.len(),
            PTC_LAW_PTC,
            err.as_mut_ptr(),
            256,
        )
    };
    assert!(!c.is_null());
    c
}

#[test]
fn the_real_time_call_does_not_allocate() {
    for name in ["paper-fig2", "panda-obstacle"] {
        let c = controller(name);
        let n = unsafe { ptc_controller_dof(c) };
        let (q, dq, mut u) = (vec![0.1; n], vec![0.01; n], vec![0.0; n]);
        let mut status = PtcControllerStatus {
            kappa_dot: 0.0,
            kddot_over_kdot: 0.0,
            switched: 0,
            t_switch: 0.0,
        };
        let bad = vec![f64::NAN; n];
        let before = allocations();
        for k in 0..2000 {
            let t = 0.001 * k as f64;
            let s = unsafe { ptc_torque(c, t, q.as_ptr(), dq.as_ptr(), u.as_mut_ptr()) };
            assert_eq!(s, PtcStatusCode::Ok);
            unsafe { ptc_status(c, &mut status) };
        }
        // errors on the real-time path do not allocate either
        let s = unsafe { ptc_torque(c, 0.0, bad.as_ptr(), dq.as_ptr(), u.as_mut_ptr()) };
        assert_eq!(s, PtcStatusCode::InvalidArgument);
        assert_eq!(unsafe { ptc_reset(c, 5.0) }, PtcStatusCode::Ok);
        let after = allocations();
        assert_eq!(after, before, "{name}: {} allocations", after - before);
        unsafe { ptc_free(c) };
    }
}
