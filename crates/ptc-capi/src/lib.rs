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

use ptc::control::{
    link_by_name, Controller, Itc, ItcController, JointLimit, JointLimits, LinkSegment, Obstacle,
    ObstacleAvoidance, PdGravity, PrescribedTime, Switching,
};
use ptc::mapping::{FractionalPolynomial, TimeScale};
use ptc::plant::urdf::{nalgebra::DMatrix, Robot, RobotModel};
use ptc::plant::{AnyPlant, EulerLagrange, TwoLinkPaper, TwoLinkParams, TwoLinkPlanar};
use ptc::scenario::{Scenario, ScenarioItc};
use std::ffi::{c_char, CStr};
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

/// The law of a handle (the scenario's PTC boxed: it is the largest by far; one indirection per
/// call).
enum Law {
    Ptc(Box<PrescribedTime<AnyPlant, ScenarioItc, Box<dyn TimeScale>>>),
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
            PTC_LAW_PTC => Law::Ptc(Box::new(built.ptc_controller().map_err(|e| e.to_string())?)),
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

/// An ITC being assembled from parts (opaque): eq. 36's PD (+ g), then optionally eq. 37's
/// joint-limit potential and the obstacle potential (Theorem 1, item 5). Built by
/// [`ptc_itc_pd`], completed by the `ptc_itc_add_*` calls, turned into a controller by
/// [`ptc_controller_ptc`] or [`ptc_controller_itc`] (which copy it), freed by [`ptc_itc_free`].
pub struct PtcItc {
    pd: PdGravity,
    n: usize,
    limits: Vec<JointLimit>,
    avoidance: Option<ObstacleAvoidance>,
}

/// `shape` of [`PtcObstacle`]: a sphere of centre `a`.
pub const PTC_OBSTACLE_SPHERE: i32 = 0;
/// `shape` of [`PtcObstacle`]: a capsule around the segment `a`–`b`.
pub const PTC_OBSTACLE_CAPSULE: i32 = 1;

/// An obstacle of Khatib's repulsive potential (world frame, m): `PTC_OBSTACLE_SPHERE` (centre
/// `a`; `b` unused) or `PTC_OBSTACLE_CAPSULE` (axis `a`–`b`), with its radius, influence
/// distance and gain (each `> 0`). It acts on every link segment.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct PtcObstacle {
    /// `PTC_OBSTACLE_SPHERE` or `PTC_OBSTACLE_CAPSULE`.
    pub shape: i32,
    /// The sphere's centre, or the capsule's first end.
    pub a: [f64; 3],
    /// The capsule's second end.
    pub b: [f64; 3],
    /// Radius (m), `> 0`.
    pub radius: f64,
    /// Influence distance (m), `> 0`: the potential acts within it of the surface.
    pub influence: f64,
    /// Gain, `> 0`.
    pub gain: f64,
}

/// A piece of the robot the obstacles act on: the capsule of radius `radius` (m, `≥ 0`) around
/// the segment `from`–`to` (m) in the frame of the link named `link` (a NUL-terminated string).
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct PtcLinkSegment {
    /// The link's name in the model.
    pub link: *const c_char,
    /// One end, in the link's frame.
    pub from: [f64; 3],
    /// The other end, in the link's frame.
    pub to: [f64; 3],
    /// Radius (m), `≥ 0`.
    pub radius: f64,
}

/// A status call's result: `Ok`, or `InvalidArgument` with the message (or the caught panic)
/// in `err`.
unsafe fn status_of(
    r: std::thread::Result<Result<(), String>>,
    err: *mut c_char,
    err_len: usize,
) -> PtcStatusCode {
    match r {
        Ok(Ok(())) => PtcStatusCode::Ok,
        Ok(Err(e)) => {
            copy_message(&e, err, err_len);
            PtcStatusCode::InvalidArgument
        }
        Err(_) => {
            copy_message("internal error (panic)", err, err_len);
            PtcStatusCode::Panic
        }
    }
}

unsafe fn slice_of<'a>(x: *const f64, n: usize, what: &str) -> Result<&'a [f64], String> {
    if x.is_null() && n > 0 {
        return Err(format!("{what} is a null pointer"));
    }
    Ok(if n == 0 {
        &[]
    } else {
        std::slice::from_raw_parts(x, n)
    })
}

/// Starts an ITC from parts: eq. 36's PD (+ gravity compensation if `gravity_compensation` is
/// non-zero) `u = P (q − q_d) + D q̇ (+ g(q))` with the diagonal gains `p`, `d` (negative) and
/// the goal `goal`, `n` values each. Returns NULL on error, with the message in `err`.
#[no_mangle]
pub unsafe extern "C" fn ptc_itc_pd(
    n: usize,
    p: *const f64,
    d: *const f64,
    goal: *const f64,
    gravity_compensation: i32,
    err: *mut c_char,
    err_len: usize,
) -> *mut PtcItc {
    let r = catch_unwind(AssertUnwindSafe(|| -> Result<PtcItc, String> {
        if n == 0 {
            return Err("invalid parameter `n` = 0: at least 1 degree of freedom".into());
        }
        let pd = PdGravity::diagonal(
            slice_of(p, n, "p")?,
            slice_of(d, n, "d")?,
            slice_of(goal, n, "goal")?,
            gravity_compensation != 0,
        )
        .map_err(|e| e.to_string())?;
        Ok(PtcItc {
            pd,
            n,
            limits: Vec::new(),
            avoidance: None,
        })
    }));
    into_handle(r, "ITC", err, err_len)
}

/// Adds eq. 37's joint-limit potential for `count` joints: joint `joint[k]` (0-based) kept in
/// `[q_min[k], q_max[k]]` with influence distance `rho[k] > 0` and gain `eta[k] > 0`. A joint
/// may be limited once (across calls). On error the ITC is unchanged and the message (naming
/// `joint_limits[k].FIELD`) is in `err`.
#[no_mangle]
#[allow(clippy::too_many_arguments)]
pub unsafe extern "C" fn ptc_itc_add_joint_limits(
    itc: *mut PtcItc,
    count: usize,
    joint: *const usize,
    q_min: *const f64,
    q_max: *const f64,
    rho: *const f64,
    eta: *const f64,
    err: *mut c_char,
    err_len: usize,
) -> PtcStatusCode {
    let r = catch_unwind(AssertUnwindSafe(|| -> Result<(), String> {
        if itc.is_null() || (count > 0 && joint.is_null()) {
            return Err("itc and joint must not be null".into());
        }
        let itc = &mut *itc;
        let (lo, hi) = (
            slice_of(q_min, count, "q_min")?,
            slice_of(q_max, count, "q_max")?,
        );
        let (rho, eta) = (slice_of(rho, count, "rho")?, slice_of(eta, count, "eta")?);
        let mut all = itc.limits.clone();
        for k in 0..count {
            all.push(JointLimit {
                joint: *joint.add(k),
                q_min: lo[k],
                q_max: hi[k],
                rho: rho[k],
                eta: eta[k],
            });
        }
        JointLimits::new(itc.n, all.clone()).map_err(|e| e.to_string())?;
        itc.limits = all;
        Ok(())
    }));
    status_of(r, err, err_len)
}

/// Adds eq. 37's joint-limit potential with the limits of the URDF model `model` (every joint
/// with finite `lower < upper`), influence distance `rho > 0` and gain `eta > 0` for all of
/// them, as a scenario's `joint_limits_from_urdf` (which, unlike this call, skips the joints
/// given limits of their own: here a joint limited twice is an error). On error the ITC is
/// unchanged and the message is in `err`.
#[no_mangle]
pub unsafe extern "C" fn ptc_itc_add_urdf_joint_limits(
    itc: *mut PtcItc,
    model: *const PtcModel,
    rho: f64,
    eta: f64,
    err: *mut c_char,
    err_len: usize,
) -> PtcStatusCode {
    let r = catch_unwind(AssertUnwindSafe(|| -> Result<(), String> {
        if itc.is_null() || model.is_null() {
            return Err("itc and model must not be null".into());
        }
        let (itc, model) = (&mut *itc, &*model);
        let AnyPlant::Robot(robot) = &model.plant else {
            return Err(
                "invalid parameter `model`: a URDF model (the joint limits are its)".into(),
            );
        };
        if robot.dof() != itc.n {
            return Err(format!(
                "invalid parameter `model`: {} degrees of freedom, the ITC has {}",
                robot.dof(),
                itc.n
            ));
        }
        let mut all = itc.limits.clone();
        all.extend(
            JointLimits::from_urdf(robot.model(), rho, eta)
                .map_err(|e| e.to_string())?
                .limits(),
        );
        JointLimits::new(itc.n, all.clone()).map_err(|e| e.to_string())?;
        itc.limits = all;
        Ok(())
    }));
    status_of(r, err, err_len)
}

/// Sets the obstacle potential (Khatib's, Theorem 1 item 5): `n_obstacles` obstacles acting on
/// `n_segments` link segments of the model `model` (the nominal model, whose links the segments
/// name: a URDF model or the textbook arm). The goal must lie outside every obstacle's influence.
/// A second call replaces the first. On error the ITC is unchanged and the
/// message (naming `obstacles[k].FIELD` or `segments[j].FIELD`) is in `err`.
#[no_mangle]
pub unsafe extern "C" fn ptc_itc_set_obstacles(
    itc: *mut PtcItc,
    model: *const PtcModel,
    segments: *const PtcLinkSegment,
    n_segments: usize,
    obstacles: *const PtcObstacle,
    n_obstacles: usize,
    err: *mut c_char,
    err_len: usize,
) -> PtcStatusCode {
    let r = catch_unwind(AssertUnwindSafe(|| -> Result<(), String> {
        if itc.is_null()
            || model.is_null()
            || (n_segments > 0 && segments.is_null())
            || (n_obstacles > 0 && obstacles.is_null())
        {
            return Err("itc, model, segments and obstacles must not be null".into());
        }
        let (itc, model) = (&mut *itc, &*model);
        if model.plant.dof() != itc.n {
            return Err(format!(
                "invalid parameter `model`: {} degrees of freedom, the ITC has {}",
                model.plant.dof(),
                itc.n
            ));
        }
        let mut segs = Vec::with_capacity(n_segments);
        for j in 0..n_segments {
            let s = &*segments.add(j);
            let field = format!("segments[{j}].link");
            if s.link.is_null() {
                return Err(format!("{field} is a null pointer"));
            }
            let name = CStr::from_ptr(s.link)
                .to_str()
                .map_err(|e| format!("{field} is not UTF-8: {e}"))?;
            let link = link_by_name(&model.plant, &field, name).map_err(|e| e.to_string())?;
            segs.push(LinkSegment::new(link, s.from, s.to, s.radius));
        }
        let mut obs = Vec::with_capacity(n_obstacles);
        for k in 0..n_obstacles {
            let o = &*obstacles.add(k);
            obs.push(match o.shape {
                PTC_OBSTACLE_SPHERE => Obstacle::sphere(o.a, o.radius, o.influence, o.gain),
                PTC_OBSTACLE_CAPSULE => Obstacle::capsule(o.a, o.b, o.radius, o.influence, o.gain),
                other => {
                    return Err(format!(
                        "invalid parameter `obstacles[{k}].shape` = {other}: must be \
                         PTC_OBSTACLE_SPHERE (0) or PTC_OBSTACLE_CAPSULE (1)"
                    ))
                }
            });
        }
        let mut av = ObstacleAvoidance::new(&model.plant, obs, segs).map_err(|e| e.to_string())?;
        let goal = Itc::<AnyPlant>::goal(&itc.pd).unwrap_or(&[]).to_vec();
        av.check_goal(&mut model.plant.clone(), &goal)
            .map_err(|e| e.to_string())?;
        itc.avoidance = Some(av);
        Ok(())
    }));
    status_of(r, err, err_len)
}

/// Frees an ITC (NULL is ignored).
#[no_mangle]
pub unsafe extern "C" fn ptc_itc_free(itc: *mut PtcItc) {
    if !itc.is_null() {
        let _ = catch_unwind(AssertUnwindSafe(|| drop(Box::from_raw(itc))));
    }
}

unsafe fn parts_of(
    nominal: *const PtcModel,
    itc: *const PtcItc,
) -> Result<(AnyPlant, ScenarioItc), String> {
    if nominal.is_null() || itc.is_null() {
        return Err("nominal and itc must not be null".into());
    }
    let itc = &*itc;
    let limits = if itc.limits.is_empty() {
        None
    } else {
        Some(JointLimits::new(itc.n, itc.limits.clone()).map_err(|e| e.to_string())?)
    };
    Ok((
        (*nominal).plant.clone(),
        ScenarioItc::from_parts(itc.pd.clone(), limits, itc.avoidance.clone()),
    ))
}

/// Builds the PTC of eq. 19 from parts: the ITC `itc` on a copy of the nominal model
/// `nominal`, the map of eq. 29 `κ(t) = Σ a_i t^{b_i}/(τ − t)^{c_i}` with the `n_terms` terms
/// `terms = [a_1, b_1, c_1, a_2, ...]` (class K1: e.g. one term `a = τ`, `b = c = 1`), the
/// horizon `tau` (s) from `t0` (s), and the switching of eq. 26p: at `t0 + τ − epsilon`
/// (`epsilon` in `(0, τ)`, NaN for none) and/or when `‖[q − q_d; q̇]‖ < sigma` (NaN for none).
/// Copies `itc` (free it when done). Returns NULL on error, with the message in `err`.
#[no_mangle]
#[allow(clippy::too_many_arguments)]
pub unsafe extern "C" fn ptc_controller_ptc(
    nominal: *const PtcModel,
    itc: *const PtcItc,
    terms: *const f64,
    n_terms: usize,
    tau: f64,
    epsilon: f64,
    sigma: f64,
    t0: f64,
    err: *mut c_char,
    err_len: usize,
) -> *mut PtcController {
    let r = catch_unwind(AssertUnwindSafe(|| -> Result<PtcController, String> {
        let (model, itc) = parts_of(nominal, itc)?;
        let t = slice_of(terms, 3 * n_terms, "terms")?;
        let terms: Vec<(f64, f64, f64)> = t.chunks_exact(3).map(|c| (c[0], c[1], c[2])).collect();
        let kappa: Box<dyn TimeScale> =
            Box::new(FractionalPolynomial::new(tau, &terms).map_err(|e| format!("terms: {e}"))?);
        ptc::mapping::check_k1(&kappa).map_err(|e| format!("terms: {e}"))?;
        let switching = Switching {
            epsilon: (!epsilon.is_nan()).then_some(epsilon),
            sigma: (!sigma.is_nan()).then_some(sigma),
        };
        let n = model.dof();
        let ptc =
            PrescribedTime::new(model, itc, kappa, t0, switching).map_err(|e| e.to_string())?;
        Ok(PtcController {
            law: Law::Ptc(Box::new(ptc)),
            n,
            last_error: Message::None,
        })
    }));
    into_handle(r, "controller", err, err_len)
}

/// The ITC `itc` on its own on a copy of `nominal`, as a controller (the law the PTC of
/// [`ptc_controller_ptc`] is built from). Returns NULL on error, with the message in `err`.
#[no_mangle]
pub unsafe extern "C" fn ptc_controller_itc(
    nominal: *const PtcModel,
    itc: *const PtcItc,
    err: *mut c_char,
    err_len: usize,
) -> *mut PtcController {
    let r = catch_unwind(AssertUnwindSafe(|| -> Result<PtcController, String> {
        let (model, itc) = parts_of(nominal, itc)?;
        let n = model.dof();
        let c = ItcController::new(model, itc).map_err(|e| e.to_string())?;
        Ok(PtcController {
            law: Law::Itc(c),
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
        Ok(model_of(built.plant().clone()))
    }));
    into_handle(r, "model", err, err_len)
}

fn model_of(plant: AnyPlant) -> PtcModel {
    let n = plant.dof();
    PtcModel {
        plant,
        m: DMatrix::zeros(n, n),
        last_error: Message::None,
    }
}

/// A model from URDF text (`len` bytes), with gravity `[0, 0, −9.81]`: as
/// [`ptc_model_from_urdf_locked`] with no joint locked. Returns NULL on error, with the message
/// in `err`.
#[no_mangle]
pub unsafe extern "C" fn ptc_model_from_urdf(
    text: *const c_char,
    len: usize,
    err: *mut c_char,
    err_len: usize,
) -> *mut PtcModel {
    ptc_model_from_urdf_locked(
        text,
        len,
        std::ptr::null(),
        std::ptr::null(),
        0,
        std::ptr::null(),
        err,
        err_len,
    )
}

/// A model from URDF text (`len` bytes) with the `n_locks` joints named `lock_joints[k]`
/// (NUL-terminated) held at `lock_values[k]` (rad or m), as a scenario's `[plant] lock`, and
/// gravity `gravity` (3 values, m/s², world frame; NULL for `[0, 0, −9.81]`). Every joint that
/// mimics another (URDF `<mimic>`) must be locked. Returns NULL on error, with the message in
/// `err`.
#[no_mangle]
#[allow(clippy::too_many_arguments)]
pub unsafe extern "C" fn ptc_model_from_urdf_locked(
    text: *const c_char,
    len: usize,
    lock_joints: *const *const c_char,
    lock_values: *const f64,
    n_locks: usize,
    gravity: *const f64,
    err: *mut c_char,
    err_len: usize,
) -> *mut PtcModel {
    let r = catch_unwind(AssertUnwindSafe(|| -> Result<PtcModel, String> {
        let mut model =
            RobotModel::from_urdf_str(text_of(text, len)?).map_err(|e| e.to_string())?;
        if n_locks > 0 {
            if lock_joints.is_null() {
                return Err("lock_joints is a null pointer".into());
            }
            let values = slice_of(lock_values, n_locks, "lock_values")?;
            let mut locks = Vec::with_capacity(n_locks);
            for (k, &v) in values.iter().enumerate() {
                let p = *lock_joints.add(k);
                if p.is_null() {
                    return Err(format!("lock_joints[{k}] is a null pointer"));
                }
                let name = CStr::from_ptr(p)
                    .to_str()
                    .map_err(|e| format!("lock_joints[{k}] is not UTF-8: {e}"))?;
                locks.push((name, v));
            }
            model = model.lock_joints(&locks).map_err(|e| e.to_string())?;
        }
        if let Some(j) = model.joints().find(|j| j.mimic.is_some()) {
            return Err(format!(
                "invalid parameter `lock_joints`: joint `{}` mimics `{}` and is not locked: lock \
                 every joint with a URDF <mimic>",
                j.name,
                j.mimic.as_deref().unwrap_or("")
            ));
        }
        if !gravity.is_null() {
            let g = std::slice::from_raw_parts(gravity, 3);
            if g.iter().any(|x| !x.is_finite()) {
                return Err(format!(
                    "invalid parameter `gravity` = {g:?}: must be finite"
                ));
            }
            model.set_gravity(ptc::plant::urdf::nalgebra::Vector3::new(g[0], g[1], g[2]));
        }
        if model.dof() == 0 {
            return Err("the URDF has no joint that moves".into());
        }
        Ok(model_of(AnyPlant::Robot(Box::new(Robot::new(model)))))
    }));
    into_handle(r, "model", err, err_len)
}

/// The text of a URDF shipped with the library (`"panda"`: Franka Emika's Panda, 7 arm joints
/// and 2 finger joints, the second mimicking the first; `"double-pendulum"`), for
/// [`ptc_model_from_urdf_locked`]; its length in `len`. Not NUL-terminated; static (do not
/// free). NULL for an unknown name.
#[no_mangle]
pub unsafe extern "C" fn ptc_builtin_urdf(name: *const c_char, len: *mut usize) -> *const c_char {
    if name.is_null() {
        return std::ptr::null();
    }
    let name = CStr::from_ptr(name).to_bytes();
    match ptc::plant::urdf::BUILTIN_URDF
        .iter()
        .find(|(n, _)| n.as_bytes() == name)
    {
        Some((_, text)) => {
            if !len.is_null() {
                *len = text.len();
            }
            text.as_ptr().cast()
        }
        None => std::ptr::null(),
    }
}

/// The paper's two-link arm as printed (eqs. 33–35) with gravity `g0` (m/s², finite).
/// Returns NULL on error, with the message in `err`.
#[no_mangle]
pub unsafe extern "C" fn ptc_model_two_link_paper(
    g0: f64,
    err: *mut c_char,
    err_len: usize,
) -> *mut PtcModel {
    let r = catch_unwind(AssertUnwindSafe(|| -> Result<PtcModel, String> {
        let m = TwoLinkPaper::new(g0).map_err(|e| e.to_string())?;
        Ok(model_of(AnyPlant::Paper(m)))
    }));
    into_handle(r, "model", err, err_len)
}

/// The parameters of the textbook planar two-link arm (SI units).
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct PtcTwoLinkParams {
    /// Length of link 1 (m).
    pub l1: f64,
    /// Length of link 2 (m).
    pub l2: f64,
    /// Distance from joint 1 to the centre of mass of link 1 (m).
    pub lc1: f64,
    /// Distance from joint 2 to the centre of mass of link 2 (m).
    pub lc2: f64,
    /// Mass of link 1 (kg).
    pub m1: f64,
    /// Mass of link 2 (kg).
    pub m2: f64,
    /// Inertia of link 1 about its centre of mass (kg·m²).
    pub i1: f64,
    /// Inertia of link 2 about its centre of mass (kg·m²).
    pub i2: f64,
    /// Gravitational acceleration (m/s²).
    pub g0: f64,
}

/// The textbook planar two-link arm with the parameters `params`. Returns NULL on error, with
/// the message (naming the parameter) in `err`.
#[no_mangle]
pub unsafe extern "C" fn ptc_model_two_link_planar(
    params: *const PtcTwoLinkParams,
    err: *mut c_char,
    err_len: usize,
) -> *mut PtcModel {
    let r = catch_unwind(AssertUnwindSafe(|| -> Result<PtcModel, String> {
        if params.is_null() {
            return Err("params is a null pointer".into());
        }
        let p = *params;
        let m = TwoLinkPlanar::new(TwoLinkParams {
            l1: p.l1,
            l2: p.l2,
            lc1: p.lc1,
            lc2: p.lc2,
            m1: p.m1,
            m2: p.m2,
            i1: p.i1,
            i2: p.i2,
            g0: p.g0,
        })
        .map_err(|e| e.to_string())?;
        Ok(model_of(AnyPlant::Planar(m)))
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
