//! The C ABI of `ptc`: a prescribed-time controller (eq. 19 with the switching of eq. 26p) and the
//! dynamics of its models behind opaque handles, for real-time loops written in C or C++
//! (ros2_control, vendor SDKs, firmware) and for MATLAB/Octave MEX gateways.
//!
//! Handles are built outside the real-time loop (`ptc_controller_from_toml`, ...), then
//! `ptc_torque` runs in it: no allocation, no locks, no panics across the boundary (every entry
//! point catches them and returns [`PtcStatusCode::Panic`]). A failed call returns a status code;
//! its message can be read afterwards with `ptc_last_error`. There are no globals: two handles are
//! independent, and a handle may be moved between threads but used by one at a time.
//!
//! The header `include/ptc.h` is generated from this file by cbindgen (a test keeps it current);
//! `include/ptc.hpp` is a header-only C++ RAII wrapper.
#![allow(clippy::missing_safety_doc)] // every `unsafe extern "C"` function documents its contract

use ptc::control::{Controller, ItcController, PdGravity, PrescribedTime, Switching};
use ptc::mapping::{FractionalPolynomial, TimeScale};
use ptc::plant::{AnyPlant, EulerLagrange};
use ptc::scenario::{Scenario, ScenarioItc};
use std::ffi::c_char;
use std::panic::{catch_unwind, AssertUnwindSafe};

/// The result of a call.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PtcStatusCode {
    /// Success.
    Ok = 0,
    /// An argument is out of its range (the message says which).
    InvalidArgument = 1,
    /// A required pointer is null.
    NullPointer = 2,
    /// The computed torque is not finite (the state is far outside the controller's domain).
    NonFinite = 3,
    /// An internal error was caught at the boundary; the handle should be freed.
    Panic = 4,
}

/// `law` of [`ptc_controller_from_toml`]: the prescribed-time controller of the scenario (eq. 19
/// on its ITC, with eq. 26p).
pub const PTC_LAW_PTC: i32 = 0;
/// `law` of [`ptc_controller_from_toml`]: the scenario's ITC on its own.
pub const PTC_LAW_ITC: i32 = 1;

/// What the last torque evaluation of a controller used.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PtcControllerStatus {
    /// `κ̇` (1 for an ITC, and after `t0 + τ`).
    pub kappa_dot: f64,
    /// `κ̈/κ̇` (0 for an ITC, and after `t0 + τ`).
    pub kddot_over_kdot: f64,
    /// 1 once the gains are frozen (eq. 26p) or the law has become the ITC, else 0.
    pub switched: i32,
    /// The latched switching time `t_s` (s), NaN while there is none.
    pub t_switch: f64,
}

enum Law {
    Ptc(PrescribedTime<AnyPlant, ScenarioItc, Box<dyn TimeScale>>),
    Itc(ItcController<AnyPlant, ScenarioItc>),
    Pd(PrescribedTime<AnyPlant, PdGravity, FractionalPolynomial>),
}

/// The last error of a handle: a static text, so that setting it never allocates.
enum Message {
    None,
    Static(&'static str),
}

impl Message {
    fn as_str(&self) -> &'static str {
        match self {
            Message::None => "",
            Message::Static(s) => s,
        }
    }
}

/// A controller (opaque).
pub struct PtcController {
    law: Law,
    n: usize,
    last_error: Message,
}

/// A model's dynamics (opaque).
pub struct PtcModel {
    plant: AnyPlant,
    m: ptc::plant::urdf::nalgebra::DMatrix<f64>,
    last_error: Message,
}

/// Copies `msg` into `buf` (`len` bytes, NUL-terminated, truncated); returns the message's length.
unsafe fn copy_message(msg: &str, buf: *mut c_char, len: usize) -> usize {
    if !buf.is_null() && len > 0 {
        let bytes = msg.as_bytes();
        let k = bytes.len().min(len - 1);
        std::ptr::copy_nonoverlapping(bytes.as_ptr().cast::<c_char>(), buf, k);
        *buf.add(k) = 0;
    }
    msg.len()
}

/// The handle built by a constructor, or NULL with the message (or the caught panic) in `err`.
unsafe fn into_handle<T>(
    r: std::thread::Result<Result<T, String>>,
    what: &str,
    err: *mut c_char,
    err_len: usize,
) -> *mut T {
    match r {
        Ok(Ok(h)) => Box::into_raw(Box::new(h)),
        Ok(Err(e)) => {
            copy_message(&e, err, err_len);
            std::ptr::null_mut()
        }
        Err(_) => {
            let msg = format!("internal error (panic) while building the {what}");
            copy_message(&msg, err, err_len);
            std::ptr::null_mut()
        }
    }
}

unsafe fn text_of<'a>(text: *const c_char, len: usize) -> Result<&'a str, String> {
    if text.is_null() {
        return Err("text is a null pointer".into());
    }
    let bytes = std::slice::from_raw_parts(text.cast::<u8>(), len);
    std::str::from_utf8(bytes).map_err(|e| format!("text is not UTF-8: {e}"))
}

fn scenario_of(text: &str) -> Result<ptc::scenario::BuiltScenario, String> {
    Scenario::from_toml_str(text)
        .and_then(|s| s.build())
        .map_err(|e| e.to_string())
}

/// Builds the controller of a scenario given as TOML text (`len` bytes, not necessarily
/// NUL-terminated; relative file paths resolve against the current directory): its PTC or its
/// ITC (`law`: `PTC_LAW_PTC` or `PTC_LAW_ITC`). Returns NULL on error, with the message in `err` (`err_len` bytes, may be NULL).
/// Allocates: call it outside the real-time loop.
#[no_mangle]
pub unsafe extern "C" fn ptc_controller_from_toml(
    text: *const c_char,
    len: usize,
    law: i32,
    err: *mut c_char,
    err_len: usize,
) -> *mut PtcController {
    let r = catch_unwind(AssertUnwindSafe(|| -> Result<PtcController, String> {
        let built = scenario_of(text_of(text, len)?)?;
        let law = match law {
            PTC_LAW_PTC => Law::Ptc(built.ptc_controller().map_err(|e| e.to_string())?),
            PTC_LAW_ITC => Law::Itc(built.itc_controller().map_err(|e| e.to_string())?),
            other => {
                return Err(format!(
                    "invalid parameter `law` = {other}: must be PTC_LAW_PTC (0) or PTC_LAW_ITC (1)"
                ))
            }
        };
        Ok(PtcController {
            law,
            n: built.dof(),
            last_error: Message::None,
        })
    }));
    into_handle(r, "controller", err, err_len)
}

/// Builds a PTC from parts: eq. 36's PD (+ gravity compensation if `gravity_compensation` is
/// non-zero) with the diagonal gains `p`, `d` (negative) and the goal `goal` (`n` = the model's
/// degrees of freedom each), the class-K1 map of eq. 29 `κ(t) = τ t/(τ − t)`, time switching at
/// `t0 + τ − epsilon`, on a copy of `nominal`. Returns NULL on error, with the message in `err`.
#[no_mangle]
#[allow(clippy::too_many_arguments)]
pub unsafe extern "C" fn ptc_controller_pd(
    nominal: *const PtcModel,
    p: *const f64,
    d: *const f64,
    goal: *const f64,
    gravity_compensation: i32,
    tau: f64,
    epsilon: f64,
    t0: f64,
    err: *mut c_char,
    err_len: usize,
) -> *mut PtcController {
    let r = catch_unwind(AssertUnwindSafe(|| -> Result<PtcController, String> {
        if nominal.is_null() || p.is_null() || d.is_null() || goal.is_null() {
            return Err("nominal, p, d and goal must not be null".into());
        }
        let model = (*nominal).plant.clone();
        let n = model.dof();
        let s = |x: *const f64| std::slice::from_raw_parts(x, n);
        let pd = PdGravity::diagonal(s(p), s(d), s(goal), gravity_compensation != 0)
            .map_err(|e| e.to_string())?;
        let kappa = FractionalPolynomial::k1(tau, 1.0, 1.0).map_err(|e| e.to_string())?;
        let ptc = PrescribedTime::new(model, pd, kappa, t0, Switching::time(epsilon))
            .map_err(|e| e.to_string())?;
        Ok(PtcController {
            law: Law::Pd(ptc),
            n,
            last_error: Message::None,
        })
    }));
    into_handle(r, "controller", err, err_len)
}

/// The controller's degrees of freedom `n` (0 for NULL).
#[no_mangle]
pub unsafe extern "C" fn ptc_controller_dof(c: *const PtcController) -> usize {
    if c.is_null() {
        0
    } else {
        (*c).n
    }
}

/// The torque `u = h(q̇, q, t)` (N·m, `n` values) at time `t` (s) for the positions `q` (rad) and
/// velocities `dq` (rad/s), latching the switch of eq. 26p when it happens. Real-time safe: no
/// allocation, no locks. `q`, `dq`, `u` point to `n` doubles each.
#[no_mangle]
pub unsafe extern "C" fn ptc_torque(
    c: *mut PtcController,
    t: f64,
    q: *const f64,
    dq: *const f64,
    u: *mut f64,
) -> PtcStatusCode {
    if c.is_null() {
        return PtcStatusCode::NullPointer;
    }
    let c = &mut *c;
    if q.is_null() || dq.is_null() || u.is_null() {
        c.last_error = Message::Static("ptc_torque: q, dq and u must not be null");
        return PtcStatusCode::NullPointer;
    }
    let n = c.n;
    let (q, dq, u) = (
        std::slice::from_raw_parts(q, n),
        std::slice::from_raw_parts(dq, n),
        std::slice::from_raw_parts_mut(u, n),
    );
    if !t.is_finite() || q.iter().chain(dq).any(|x| !x.is_finite()) {
        c.last_error = Message::Static("ptc_torque: t, q and dq must be finite");
        return PtcStatusCode::InvalidArgument;
    }
    let r = catch_unwind(AssertUnwindSafe(|| match &mut c.law {
        Law::Ptc(p) => p.torque(t, q, dq, u),
        Law::Itc(p) => p.torque(t, q, dq, u),
        Law::Pd(p) => p.torque(t, q, dq, u),
    }));
    if r.is_err() {
        c.last_error = Message::Static("ptc_torque: internal error (panic)");
        return PtcStatusCode::Panic;
    }
    if u.iter().any(|x| !x.is_finite()) {
        c.last_error = Message::Static("ptc_torque: the torque is not finite");
        return PtcStatusCode::NonFinite;
    }
    PtcStatusCode::Ok
}

/// What the last torque evaluation used (κ̇, κ̈/κ̇, switched, t_s) into `out`.
#[no_mangle]
pub unsafe extern "C" fn ptc_status(
    c: *const PtcController,
    out: *mut PtcControllerStatus,
) -> PtcStatusCode {
    if c.is_null() || out.is_null() {
        return PtcStatusCode::NullPointer;
    }
    let s = match &(*c).law {
        Law::Ptc(p) => p.status(),
        Law::Pd(p) => p.status(),
        Law::Itc(_) => ptc::control::ControllerStatus {
            kappa_dot: 1.0,
            kddot_over_kdot: 0.0,
            switched: false,
            t_switch: None,
        },
    };
    *out = PtcControllerStatus {
        kappa_dot: s.kappa_dot,
        kddot_over_kdot: s.kddot_over_kdot,
        switched: i32::from(s.switched),
        t_switch: s.t_switch.unwrap_or(f64::NAN),
    };
    PtcStatusCode::Ok
}

/// Starts a new manoeuvre at `t0` (s), e.g. the activation time of a robot controller: the PTC
/// converges by `t0 + τ`; the switching latch is cleared. No allocation.
#[no_mangle]
pub unsafe extern "C" fn ptc_reset(c: *mut PtcController, t0: f64) -> PtcStatusCode {
    if c.is_null() {
        return PtcStatusCode::NullPointer;
    }
    let c = &mut *c;
    let r = match &mut c.law {
        Law::Ptc(p) => p.restart(t0),
        Law::Pd(p) => p.restart(t0),
        Law::Itc(p) => {
            p.reset();
            Ok(())
        }
    };
    match r {
        Ok(()) => PtcStatusCode::Ok,
        Err(_) => {
            c.last_error = Message::Static("ptc_reset: t0 must be finite");
            PtcStatusCode::InvalidArgument
        }
    }
}

/// Copies the message of the handle's last failed call into `buf` (`len` bytes, NUL-terminated)
/// and returns its length (0: no error so far).
#[no_mangle]
pub unsafe extern "C" fn ptc_last_error(
    c: *const PtcController,
    buf: *mut c_char,
    len: usize,
) -> usize {
    if c.is_null() {
        return copy_message("null controller", buf, len);
    }
    copy_message((*c).last_error.as_str(), buf, len)
}

/// Frees a controller (NULL is ignored).
#[no_mangle]
pub unsafe extern "C" fn ptc_free(c: *mut PtcController) {
    if !c.is_null() {
        let _ = catch_unwind(AssertUnwindSafe(|| drop(Box::from_raw(c))));
    }
}

/// The true plant (`[plant]`) of a scenario given as TOML text, for its dynamics. Returns NULL
/// on error, with the message in `err`.
#[no_mangle]
pub unsafe extern "C" fn ptc_model_from_toml(
    text: *const c_char,
    len: usize,
    err: *mut c_char,
    err_len: usize,
) -> *mut PtcModel {
    let r = catch_unwind(AssertUnwindSafe(|| -> Result<PtcModel, String> {
        let built = scenario_of(text_of(text, len)?)?;
        let n = built.dof();
        Ok(PtcModel {
            plant: built.plant().clone(),
            m: ptc::plant::urdf::nalgebra::DMatrix::zeros(n, n),
            last_error: Message::None,
        })
    }));
    into_handle(r, "model", err, err_len)
}

/// A model from URDF text (`len` bytes), with gravity `[0, 0, −9.81]`. Returns NULL on error,
/// with the message in `err`.
#[no_mangle]
pub unsafe extern "C" fn ptc_model_from_urdf(
    text: *const c_char,
    len: usize,
    err: *mut c_char,
    err_len: usize,
) -> *mut PtcModel {
    let r = catch_unwind(AssertUnwindSafe(|| -> Result<PtcModel, String> {
        let model = ptc::plant::urdf::RobotModel::from_urdf_str(text_of(text, len)?)
            .map_err(|e| e.to_string())?;
        let n = model.dof();
        if n == 0 {
            return Err("the URDF has no joint that moves".into());
        }
        Ok(PtcModel {
            plant: AnyPlant::Robot(Box::new(ptc::plant::urdf::Robot::new(model))),
            m: ptc::plant::urdf::nalgebra::DMatrix::zeros(n, n),
            last_error: Message::None,
        })
    }));
    into_handle(r, "model", err, err_len)
}

/// The model's degrees of freedom `n` (0 for NULL).
#[no_mangle]
pub unsafe extern "C" fn ptc_model_dof(m: *const PtcModel) -> usize {
    if m.is_null() {
        0
    } else {
        (*m).m.nrows()
    }
}

/// The inertia matrix `M(q)` into `out` (`n × n`, row-major). No allocation.
#[no_mangle]
pub unsafe extern "C" fn ptc_model_mass_matrix(
    m: *mut PtcModel,
    q: *const f64,
    out: *mut f64,
) -> PtcStatusCode {
    if m.is_null() {
        return PtcStatusCode::NullPointer;
    }
    let m = &mut *m;
    if q.is_null() || out.is_null() {
        m.last_error = Message::Static("ptc_model_mass_matrix: q and out must not be null");
        return PtcStatusCode::NullPointer;
    }
    let n = m.m.nrows();
    let q = std::slice::from_raw_parts(q, n);
    if q.iter().any(|x| !x.is_finite()) {
        m.last_error = Message::Static("ptc_model_mass_matrix: q must be finite");
        return PtcStatusCode::InvalidArgument;
    }
    let PtcModel { plant, m: mm, .. } = m;
    if catch_unwind(AssertUnwindSafe(|| plant.mass_matrix(q, mm))).is_err() {
        return PtcStatusCode::Panic;
    }
    let out = std::slice::from_raw_parts_mut(out, n * n);
    for i in 0..n {
        for j in 0..n {
            out[i * n + j] = mm[(i, j)];
        }
    }
    PtcStatusCode::Ok
}

/// The non-linear effects `C(q̇, q) q̇ + g(q)` into `out` (`n` values). No allocation.
#[no_mangle]
pub unsafe extern "C" fn ptc_model_nonlinear_effects(
    m: *mut PtcModel,
    q: *const f64,
    dq: *const f64,
    out: *mut f64,
) -> PtcStatusCode {
    if m.is_null() {
        return PtcStatusCode::NullPointer;
    }
    let m = &mut *m;
    if q.is_null() || dq.is_null() || out.is_null() {
        m.last_error =
            Message::Static("ptc_model_nonlinear_effects: q, dq and out must not be null");
        return PtcStatusCode::NullPointer;
    }
    let n = m.m.nrows();
    let (q, dq, out) = (
        std::slice::from_raw_parts(q, n),
        std::slice::from_raw_parts(dq, n),
        std::slice::from_raw_parts_mut(out, n),
    );
    if q.iter().chain(dq).any(|x| !x.is_finite()) {
        m.last_error = Message::Static("ptc_model_nonlinear_effects: q and dq must be finite");
        return PtcStatusCode::InvalidArgument;
    }
    let plant = &mut m.plant;
    if catch_unwind(AssertUnwindSafe(|| plant.nonlinear_effects(q, dq, out))).is_err() {
        return PtcStatusCode::Panic;
    }
    PtcStatusCode::Ok
}

/// Copies the message of the model's last failed call into `buf`; returns its length.
#[no_mangle]
pub unsafe extern "C" fn ptc_model_last_error(
    m: *const PtcModel,
    buf: *mut c_char,
    len: usize,
) -> usize {
    if m.is_null() {
        return copy_message("null model", buf, len);
    }
    copy_message((*m).last_error.as_str(), buf, len)
}

/// Frees a model (NULL is ignored).
#[no_mangle]
pub unsafe extern "C" fn ptc_model_free(m: *mut PtcModel) {
    if !m.is_null() {
        let _ = catch_unwind(AssertUnwindSafe(|| drop(Box::from_raw(m))));
    }
}
