//! The C ABI of nanoservo (`include/nanoservo.h`): load a controller exported by
//! `nanoservo export`, step it with sensor volts, read back command volts.
//!
//! ```c
//! nsv_controller *c = nsv_load("fotsmc.nsv");
//! if (!c) { fprintf(stderr, "%s\n", nsv_last_error()); return 1; }
//! double u;
//! int fault = nsv_step(c, y_v, &u);   /* every sample: sensor volts in, command volts out */
//! nsv_free(c);
//! ```
//!
//! The controller tracks the reference wave generator stored in the export, starting from the
//! operating point it was exported at (a freshly loaded controller is at rest there, sample
//! 0); `nsv_reset` goes back to that state. An export with a learned feedforward (`nanoservo
//! export --learn ilc|rc`, format version 2) loads and steps the same way, the learner adding
//! to the command (`nsv_learner_period`, `nsv_learner_iteration` describe it); its period may
//! be up to 4096 samples. No call panics or aborts: a null pointer, an
//! unreadable, corrupted, truncated or otherwise invalid file gives an error code or NULL and
//! a message from `nsv_last_error`. A controller is not thread-safe: one thread steps it.
//! Loading allocates (the controller lives on the heap; about 170 KiB with a learner);
//! stepping allocates nothing.
#![allow(clippy::missing_safety_doc)] // every function documents its pointer contract

use nanoservo_core::deploy::{
    Deployable, DeployedLoop, Deployment, LearnedDeployment, LoadError, StepOutcome,
};
use nanoservo_core::Fault;
use std::cell::RefCell;
use std::ffi::{c_char, c_int, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};

/// The step computed its command.
pub const NSV_OK: c_int = 0;
/// The sensor reading (or a derivative) was not finite or missing: the last command is held.
pub const NSV_FAULT_BAD_INPUT: c_int = 1;
/// The control law overflowed: the last command is held.
pub const NSV_FAULT_NON_FINITE_LAW: c_int = 2;
/// A null pointer where a controller or an output was needed (nothing was done).
pub const NSV_ERR_NULL: c_int = -1;
/// An internal error was caught (see `nsv_last_error`); please report it.
pub const NSV_ERR_INTERNAL: c_int = -2;
/// `nsv_learner_iteration`: no learning iteration (no learner, or before its first period).
pub const NSV_NOT_LEARNING: i64 = -3;

/// A loaded controller with its loop (opaque).
pub struct NsvController {
    d: Loaded,
}

/// A plain or a learned deployment (both boxed: the learned one is about 170 KiB).
enum Loaded {
    Plain(Box<Deployment>),
    Learned(Box<LearnedDeployment>),
}

/// `$body` on the deployment inside `$loaded`, whichever kind it is.
macro_rules! with_loop {
    ($loaded:expr, |$d:ident| $body:expr) => {
        match $loaded {
            Loaded::Plain($d) => $body,
            Loaded::Learned($d) => $body,
        }
    };
}

impl Loaded {
    fn step(&mut self, y_v: f64, derivatives: Option<&[f64]>) -> StepOutcome {
        with_loop!(self, |d| d.step(y_v, derivatives))
    }
    fn reset(&mut self) -> Result<(), Fault> {
        with_loop!(self, |d| d.reset())
    }
    fn fault(&self) -> Option<Fault> {
        with_loop!(self, |d| d.fault())
    }
    fn sample_period_s(&self) -> f64 {
        with_loop!(self, |d| d.loop_spec().sample_period_s)
    }
    fn derivative_order(&self) -> Option<usize> {
        with_loop!(self, |d| d.derivative_order())
    }
}

fn boxed<C: Deployable>(d: DeployedLoop<C>) -> Box<DeployedLoop<C>> {
    Box::new(d)
}

thread_local! {
    static LAST_ERROR: RefCell<CString> = RefCell::new(CString::default());
}

fn set_error(msg: &str) {
    let c = CString::new(msg.replace('\0', " ")).unwrap_or_default();
    LAST_ERROR.with(|e| *e.borrow_mut() = c);
}

fn fault_code(f: Option<Fault>) -> c_int {
    f.map_or(NSV_OK, |f| c_int::from(f.code()))
}

/// Runs `f`, turning a panic (there should be none) into `on_panic` and a message.
fn guarded<T>(on_panic: T, f: impl FnOnce() -> T) -> T {
    catch_unwind(AssertUnwindSafe(f)).unwrap_or_else(|_| {
        set_error("internal error (a panic was caught at the C boundary); please report it");
        on_panic
    })
}

fn load(bytes: &[u8], origin: &str) -> *mut NsvController {
    let loaded = match Deployment::from_bytes(bytes) {
        Ok(d) => Ok(Loaded::Plain(boxed(d))),
        Err(LoadError::LearnerMismatch {
            image_has_learner: true,
        }) => LearnedDeployment::from_bytes(bytes).map(|d| Loaded::Learned(boxed(d))),
        Err(e) => Err(e),
    };
    match loaded {
        Ok(d) => Box::into_raw(Box::new(NsvController { d })),
        Err(e) => {
            set_error(&format!("{origin}: {e}{}", hint(&e)));
            std::ptr::null_mut()
        }
    }
}

fn hint(e: &LoadError) -> &'static str {
    match e {
        LoadError::UnsupportedVersion { .. } => "",
        LoadError::BadMagic | LoadError::TooShort { .. } => {
            " (expected a file written by `nanoservo export`)"
        }
        _ => " (re-export it with `nanoservo export`)",
    }
}

/// Loads an exported controller from the file at `path` (a NUL-terminated path). Returns
/// NULL on error (unreadable file, not an export, unsupported version, truncated, corrupted
/// or invalid content), with the reason in `nsv_last_error()`. Free it with `nsv_free`.
///
/// # Safety
/// `path` is NULL or a NUL-terminated string.
#[no_mangle]
pub unsafe extern "C" fn nsv_load(path: *const c_char) -> *mut NsvController {
    guarded(std::ptr::null_mut(), || {
        if path.is_null() {
            set_error("nsv_load: path is NULL");
            return std::ptr::null_mut();
        }
        // SAFETY: the caller passes a NUL-terminated string.
        let path = unsafe { CStr::from_ptr(path) };
        let Ok(path) = path.to_str() else {
            set_error("nsv_load: the path is not UTF-8");
            return std::ptr::null_mut();
        };
        match std::fs::read(path) {
            Ok(bytes) => load(&bytes, path),
            Err(e) => {
                set_error(&format!("cannot read {path}: {e}"));
                std::ptr::null_mut()
            }
        }
    })
}

/// Loads an exported controller from `len` bytes at `data` (e.g. an image linked into the
/// program). NULL on error, as `nsv_load`.
///
/// # Safety
/// `data` is NULL or points at `len` readable bytes.
#[no_mangle]
pub unsafe extern "C" fn nsv_load_bytes(data: *const u8, len: usize) -> *mut NsvController {
    guarded(std::ptr::null_mut(), || {
        if data.is_null() {
            set_error("nsv_load_bytes: data is NULL");
            return std::ptr::null_mut();
        }
        // SAFETY: the caller passes `len` readable bytes.
        let bytes = unsafe { std::slice::from_raw_parts(data, len) };
        load(bytes, "nsv_load_bytes")
    })
}

/// The message of the last failed call on this thread (an empty string if none). Valid until
/// the next failing call on the same thread.
#[no_mangle]
pub extern "C" fn nsv_last_error() -> *const c_char {
    LAST_ERROR.with(|e| e.borrow().as_ptr())
}

fn step(c: *mut NsvController, y_v: f64, derivatives: Option<&[f64]>, u_v: *mut f64) -> c_int {
    // SAFETY: the caller passes NULL or a pointer from nsv_load that it has not freed.
    let (Some(c), false) = (unsafe { c.as_mut() }, u_v.is_null()) else {
        set_error("nsv_step: NULL controller or output");
        return NSV_ERR_NULL;
    };
    let out = c.d.step(y_v, derivatives);
    // SAFETY: checked non-null; the caller passes a writable double.
    unsafe { *u_v = out.u_v };
    fault_code(out.fault)
}

/// One sample: the sensor reading `y_v` (V) in, the command (V at the amplifier input) written
/// to `*u_v`. Returns `NSV_OK` (0), or a fault code (`NSV_FAULT_BAD_INPUT`,
/// `NSV_FAULT_NON_FINITE_LAW`) when this step held the last command (still written to
/// `*u_v`, finite and inside the limits), or `NSV_ERR_NULL`. The reference comes from the
/// export's wave generator, one sample further each call. A controller exported with ideal
/// sensing needs the true derivatives each step: use `nsv_step_derivatives` (here it holds
/// with `NSV_FAULT_BAD_INPUT`).
///
/// # Safety
/// `c` is NULL or a live pointer from `nsv_load`; `u_v` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn nsv_step(c: *mut NsvController, y_v: f64, u_v: *mut f64) -> c_int {
    guarded(NSV_ERR_INTERNAL, || step(c, y_v, None, u_v))
}

/// `nsv_step` with the true derivatives `y^(0..=n)` (m/s^k, `n_derivatives` of them at
/// `derivatives`) that a controller exported with ideal sensing needs
/// (`nsv_derivatives_needed`).
///
/// # Safety
/// As `nsv_step`; `derivatives` is NULL or points at `n_derivatives` doubles.
#[no_mangle]
pub unsafe extern "C" fn nsv_step_derivatives(
    c: *mut NsvController,
    y_v: f64,
    derivatives: *const f64,
    n_derivatives: usize,
    u_v: *mut f64,
) -> c_int {
    guarded(NSV_ERR_INTERNAL, || {
        if derivatives.is_null() {
            set_error("nsv_step_derivatives: derivatives is NULL");
            return NSV_ERR_NULL;
        }
        // SAFETY: the caller passes `n_derivatives` readable doubles.
        let d = unsafe { std::slice::from_raw_parts(derivatives, n_derivatives) };
        step(c, y_v, Some(d), u_v)
    })
}

/// Back to the state the controller was loaded in: at rest at its operating point, sample 0,
/// no fault. Returns `NSV_OK` or `NSV_ERR_NULL`.
///
/// # Safety
/// `c` is NULL or a live pointer from `nsv_load`.
#[no_mangle]
pub unsafe extern "C" fn nsv_reset(c: *mut NsvController) -> c_int {
    guarded(NSV_ERR_INTERNAL, || {
        // SAFETY: as documented.
        let Some(c) = (unsafe { c.as_mut() }) else {
            set_error("nsv_reset: NULL controller");
            return NSV_ERR_NULL;
        };
        match c.d.reset() {
            Ok(()) => NSV_OK,
            Err(f) => {
                set_error(&format!("nsv_reset: {f}"));
                fault_code(Some(f))
            }
        }
    })
}

/// The first fault since the last reset (0 if none), or `NSV_ERR_NULL`.
///
/// # Safety
/// `c` is NULL or a live pointer from `nsv_load`.
#[no_mangle]
pub unsafe extern "C" fn nsv_fault(c: *const NsvController) -> c_int {
    // SAFETY: as documented.
    match unsafe { c.as_ref() } {
        Some(c) => fault_code(c.d.fault()),
        None => NSV_ERR_NULL,
    }
}

/// The loop's sample period (s), 0 for NULL.
///
/// # Safety
/// `c` is NULL or a live pointer from `nsv_load`.
#[no_mangle]
pub unsafe extern "C" fn nsv_sample_period_s(c: *const NsvController) -> f64 {
    // SAFETY: as documented.
    unsafe { c.as_ref() }.map_or(0.0, |c| c.d.sample_period_s())
}

/// How many derivatives `y^(0..=n)` each step needs (`n + 1` under ideal sensing, 0 when the
/// sensor reading is enough), or `NSV_ERR_NULL`.
///
/// # Safety
/// `c` is NULL or a live pointer from `nsv_load`.
#[no_mangle]
pub unsafe extern "C" fn nsv_derivatives_needed(c: *const NsvController) -> c_int {
    // SAFETY: as documented.
    match unsafe { c.as_ref() } {
        Some(c) => c.d.derivative_order().map_or(0, |n| (n + 1) as c_int),
        None => NSV_ERR_NULL,
    }
}

/// Samples per period of the learned feedforward (0 for an export without one), or
/// `NSV_ERR_NULL`.
///
/// # Safety
/// `c` is NULL or a live pointer from `nsv_load`.
#[no_mangle]
pub unsafe extern "C" fn nsv_learner_period(c: *const NsvController) -> c_int {
    // SAFETY: as documented.
    match unsafe { c.as_ref() }.map(|c| &c.d) {
        Some(Loaded::Learned(d)) => d.controller().learner().params().period() as c_int,
        Some(Loaded::Plain(_)) => 0,
        None => NSV_ERR_NULL,
    }
}

/// The learning iteration of the current period `j`: periods since learning started (0: trial
/// 0, which records the error with no feedforward yet; under iterative learning the
/// feedforward of period `j` has `min(j, iterations)` updates behind it, frozen after), or
/// `NSV_NOT_LEARNING` (-3) before the learner's first period or for an export without a
/// learner, or `NSV_ERR_NULL`.
///
/// # Safety
/// `c` is NULL or a live pointer from `nsv_load`.
#[no_mangle]
pub unsafe extern "C" fn nsv_learner_iteration(c: *const NsvController) -> i64 {
    // SAFETY: as documented.
    match unsafe { c.as_ref() }.map(|c| &c.d) {
        Some(Loaded::Learned(d)) => d
            .controller()
            .learner()
            .iteration()
            .map_or(NSV_NOT_LEARNING, i64::from),
        Some(Loaded::Plain(_)) => NSV_NOT_LEARNING,
        None => i64::from(NSV_ERR_NULL),
    }
}

/// Frees a controller from `nsv_load` (NULL is ignored).
///
/// # Safety
/// `c` is NULL or a pointer from `nsv_load` not freed before; it is invalid afterwards.
#[no_mangle]
pub unsafe extern "C" fn nsv_free(c: *mut NsvController) {
    if !c.is_null() {
        // SAFETY: created by Box::into_raw in `load` and not freed before.
        drop(unsafe { Box::from_raw(c) });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn error() -> String {
        // SAFETY: nsv_last_error returns a valid NUL-terminated string.
        unsafe { CStr::from_ptr(nsv_last_error()) }
            .to_string_lossy()
            .into_owned()
    }

    #[test]
    fn null_pointers_are_errors_not_crashes() {
        // SAFETY: every pointer is NULL, which each function accepts.
        unsafe {
            assert!(nsv_load(std::ptr::null()).is_null());
            assert!(error().contains("NULL"));
            assert!(nsv_load_bytes(std::ptr::null(), 3).is_null());
            let mut u = 0.0;
            assert_eq!(nsv_step(std::ptr::null_mut(), 1.0, &mut u), NSV_ERR_NULL);
            assert_eq!(nsv_reset(std::ptr::null_mut()), NSV_ERR_NULL);
            assert_eq!(nsv_fault(std::ptr::null()), NSV_ERR_NULL);
            nsv_free(std::ptr::null_mut());
        }
    }

    #[test]
    fn garbage_and_missing_files_are_refused_with_a_message() {
        let junk = b"NSVC\x01\x00\x00\x00\x04\x00\x00\x00abcd\x00\x00\x00\x00";
        // SAFETY: valid byte slices and C strings.
        unsafe {
            assert!(nsv_load_bytes(junk.as_ptr(), junk.len()).is_null());
            assert!(error().contains("checksum"), "{}", error());
            assert!(nsv_load_bytes(b"hello".as_ptr(), 5).is_null());
            assert!(error().contains("too short"), "{}", error());
            let missing = CString::new("/nonexistent/x.nsv").unwrap();
            assert!(nsv_load(missing.as_ptr()).is_null());
            assert!(
                error().contains("cannot read /nonexistent/x.nsv"),
                "{}",
                error()
            );
        }
    }
}
