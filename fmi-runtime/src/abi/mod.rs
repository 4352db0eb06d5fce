//! What the C boundary of both FMI versions shares: the rule for an array argument, the pointer
//! and string conversions, the instance behind a handle, and [`with`], the one path every
//! exported function runs its logic through (state check, tracing, refusals, panics). The
//! version-specific ABI layers ([`crate::fmi2`], [`crate::fmi3`]) add only their C types.
//!
//! # Safety (all functions)
//!
//! The caller upholds the contract of the FMI function it serves: a handle is NULL or was
//! returned by an instantiation of the same model and not yet freed; every array argument holds
//! at least the number of elements its count says; strings are NUL-terminated; output pointers
//! are writable; no two calls on one instance run at the same time.

pub(crate) mod calls;
pub(crate) mod registry;

use crate::instance::{Fail, Instance, Res, magic};
use crate::model::CoSimModel;
use crate::state::{Func, Version};
use crate::status::Status;
use std::ffi::{CStr, c_char, c_void};
use std::panic::{AssertUnwindSafe, catch_unwind};

/// The rule for an array argument of `n` elements: NULL only when `n == 0`, and a size that
/// fits in isize. [`parts`] and [`parts_mut`] then take it as `n` elements.
#[inline]
fn check_array<X>(p: *const X, n: usize, what: &str) -> Result<(), String> {
    if n == 0 || !(p.is_null() || n > isize::MAX as usize / size_of::<X>().max(1)) {
        return Ok(());
    }
    Err(bad_array(p.is_null(), n, what))
}

/// [`check_array`] for the two arrays of a get or set of `n` values, the value references and
/// the values, in one test (one size check, for the wider element): what each of the hot calls
/// pays on every call.
#[inline]
pub(crate) fn check_transfer<Y>(vr: *const u32, values: *const Y, n: usize) -> Result<(), String> {
    let widest = size_of::<u32>().max(size_of::<Y>());
    if n == 0 || !(vr.is_null() || values.is_null() || n > isize::MAX as usize / widest) {
        return Ok(());
    }
    check_array(vr, n, "vr")?;
    check_array(values, n, "value")
}

/// FMI 3.0's get and set arrays: `nvr` references at `vr`, `n_values` values at `values` (an
/// array counts its elements). Both pointers set and both counts possible is the usual call:
/// three tests (a limit of the form 2^k - 1 bounds both counts at once), and the slices need no
/// test of their own. Anything else is decided, and worded, by the checks one by one.
#[inline]
fn fits3<Y>(vr: *const u32, values: *const Y, nvr: usize, n_values: usize) -> bool {
    const { assert!(size_of::<Y>().is_power_of_two() || size_of::<Y>() < 4) };
    let limit = isize::MAX as usize / size_of::<u32>().max(size_of::<Y>());
    !vr.is_null() && !values.is_null() && (nvr | n_values) <= limit
}

#[cold]
#[inline(never)]
fn check_transfer3_slow<Y>(
    vr: *const u32,
    values: *const Y,
    nvr: usize,
    n_values: usize,
) -> Result<(), String> {
    check_transfer(vr, values, nvr)?;
    check_array(values, n_values, "values")
}

/// The references and values of an FMI 3.0 set ([`fits3`], else the checks one by one).
///
/// # Safety
/// `vr` holds `nvr` references and `values` `n_values` values when they are not NULL, valid and
/// unchanged for `'a`.
#[inline]
pub(crate) unsafe fn transfer3_in<'a, Y>(
    vr: *const u32,
    values: *const Y,
    nvr: usize,
    n_values: usize,
) -> Result<(&'a [u32], &'a [Y]), String> {
    if fits3(vr, values, nvr, n_values) {
        // SAFETY: both non-NULL with sizes that fit; the lengths are the caller's guarantee.
        return Ok(unsafe {
            (
                std::slice::from_raw_parts(vr, nvr),
                std::slice::from_raw_parts(values, n_values),
            )
        });
    }
    check_transfer3_slow(vr, values, nvr, n_values)?;
    // SAFETY: checked; the rest is the caller's guarantee.
    Ok(unsafe { (parts(vr, nvr), parts(values, n_values)) })
}

/// [`transfer3_in`] for a get: the values are written.
///
/// # Safety
/// As [`transfer3_in`], and `values` is writable and not otherwise referenced for `'a`.
#[inline]
pub(crate) unsafe fn transfer3_out<'a, Y>(
    vr: *const u32,
    values: *mut Y,
    nvr: usize,
    n_values: usize,
) -> Result<(&'a [u32], &'a mut [Y]), String> {
    if fits3(vr, values, nvr, n_values) {
        // SAFETY: as in `transfer3_in`.
        return Ok(unsafe {
            (
                std::slice::from_raw_parts(vr, nvr),
                std::slice::from_raw_parts_mut(values, n_values),
            )
        });
    }
    check_transfer3_slow(vr, values, nvr, n_values)?;
    // SAFETY: checked; the rest is the caller's guarantee.
    Ok(unsafe { (parts(vr, nvr), parts_mut(values, n_values)) })
}

/// `n` elements at `p`, checked by [`check_array`].
///
/// # Safety
/// `p` passed [`check_array`] with `n`, and holds `n` initialised elements that stay valid and
/// unaliased by writes for `'a`.
#[inline]
pub(crate) unsafe fn parts<'a, X>(p: *const X, n: usize) -> &'a [X] {
    if n == 0 {
        return &[];
    }
    // SAFETY: non-NULL with a size that fits (checked), n elements by the caller's guarantee.
    unsafe { std::slice::from_raw_parts(p, n) }
}

/// # Safety
/// As [`parts`], and the elements are writable and not otherwise referenced for `'a`.
#[inline]
pub(crate) unsafe fn parts_mut<'a, X>(p: *mut X, n: usize) -> &'a mut [X] {
    if n == 0 {
        return &mut [];
    }
    // SAFETY: as in `parts`; nothing else refers to the elements during the call.
    unsafe { std::slice::from_raw_parts_mut(p, n) }
}

/// `n` elements at `p` ([`check_array`], then [`parts`]).
///
/// # Safety
/// As [`parts`] when `p` is not NULL.
#[inline]
pub(crate) unsafe fn slice<'a, X>(p: *const X, n: usize, what: &str) -> Result<&'a [X], String> {
    check_array(p, n, what)?;
    // SAFETY: checked; the rest is the caller's guarantee.
    Ok(unsafe { parts(p, n) })
}

/// # Safety
/// As [`parts_mut`] when `p` is not NULL.
#[inline]
pub(crate) unsafe fn slice_mut<'a, X>(
    p: *mut X,
    n: usize,
    what: &str,
) -> Result<&'a mut [X], String> {
    check_array(p, n, what)?;
    // SAFETY: checked; the rest is the caller's guarantee.
    Ok(unsafe { parts_mut(p, n) })
}

/// Why an array argument is refused (out of line: the error path only).
#[cold]
#[inline(never)]
fn bad_array(null: bool, n: usize, what: &str) -> String {
    if null {
        format!("{what} is NULL but {n} element(s) were announced")
    } else {
        format!("{what}: count {n} is impossibly large")
    }
}

/// # Safety
/// `p` is NULL or a NUL-terminated string valid for `'a`.
pub(crate) unsafe fn c_str<'a>(p: *const c_char) -> Option<&'a CStr> {
    if p.is_null() {
        None
    } else {
        // SAFETY: non-NULL, and the caller guarantees NUL termination and validity.
        Some(unsafe { CStr::from_ptr(p) })
    }
}

/// # Safety
/// `p` is NULL or valid for one write of `X`.
pub(crate) unsafe fn write_out<X>(p: *mut X, v: X, what: &str) -> Result<(), String> {
    if p.is_null() {
        return Err(format!("{what} is NULL"));
    }
    // SAFETY: non-NULL and writable by the caller's guarantee.
    unsafe { p.write(v) };
    Ok(())
}

/// The instance behind `c`, if `c` is a live instance.
///
/// # Safety
/// `c` is NULL or was returned by `instantiate::<T>` and not freed, and no other reference to
/// the instance is live.
pub(crate) unsafe fn instance<'a, T: CoSimModel>(c: *mut c_void) -> Option<&'a mut Instance<T>> {
    if c.is_null() {
        return None;
    }
    // SAFETY: forwarded from the caller.
    match unsafe { instance_of::<T>(c, Version::Fmi2) } {
        Some(inst) => Some(inst),
        // SAFETY: as above.
        None => unsafe { instance_of::<T>(c, Version::Fmi3) },
    }
}

/// The instance behind `c`, if `c` is a live instance made through `version`.
///
/// # Safety
/// See [`instance`].
#[inline]
unsafe fn instance_of<'a, T: CoSimModel>(
    c: *mut c_void,
    version: Version,
) -> Option<&'a mut Instance<T>> {
    if c.is_null() {
        return None;
    }
    let p = c as *mut Instance<T>;
    // SAFETY: `Instance` is repr(C) with the u64 magic first; the pointer came from a
    // Box<Instance<T>>, so it is aligned and the field readable.
    let mark = unsafe { std::ptr::addr_of!((*p).magic).read() };
    if mark != magic(version) {
        return None;
    }
    // SAFETY: a live instance (magic intact), exclusively ours for the duration of the call.
    Some(unsafe { &mut *p })
}

pub(crate) fn panic_text(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "panic with a non-text payload".to_string()
    }
}

/// Runs `body` on the instance behind `c` with the state check, tracing, error and panic
/// handling every function of both versions shares. `version` is the interface the call came
/// through: an instance answers only calls of the version it was made through. The callers'
/// bodies take their arguments by value (`move`): one that borrowed them would put the C
/// arguments on the stack of every call, for the slow path's sake. (The call log's `args`
/// closures of the get and set functions borrow: by value they measured dearer.)
///
/// # Safety
/// See [`instance`].
#[inline]
pub(crate) unsafe fn with<T: CoSimModel>(
    c: *mut c_void,
    version: Version,
    func: Func,
    args: impl FnOnce() -> String,
    body: impl FnOnce(&mut Instance<T>) -> Res,
) -> Status {
    // SAFETY: forwarded from the caller.
    let Some(inst) = (unsafe { instance_of::<T>(c, version) }) else {
        // SAFETY: as above.
        return unsafe { not_of_version::<T>(c, func, version) };
    };
    // The usual call (allowed, logCalls off) tests one bit; any other is traced and its state
    // checked out of line, where the rest of the call runs too, so that the usual call keeps
    // nothing live across a call of its own.
    if !inst.opens(func) {
        return entered_slowly(inst, func, args, body);
    }
    run(inst, func, body)
}

/// The rest of [`with`] for a call [`Instance::opens`] does not let straight through.
#[cold]
#[inline(never)]
fn entered_slowly<T: CoSimModel>(
    inst: &mut Instance<T>,
    func: Func,
    args: impl FnOnce() -> String,
    body: impl FnOnce(&mut Instance<T>) -> Res,
) -> Status {
    run(inst, func, move |inst| {
        enter(inst, func, args)?;
        body(inst)
    })
}

/// `body` with its refusal reported and a panic caught. The outcome leaves the closure as a
/// status (a refusal is reported inside): no wider result crosses the unwinding boundary.
#[inline(always)]
fn run<T: CoSimModel>(
    inst: &mut Instance<T>,
    func: Func,
    body: impl FnOnce(&mut Instance<T>) -> Res,
) -> Status {
    let outcome = catch_unwind(AssertUnwindSafe(|| match body(inst) {
        Ok(status) => status,
        Err(fail) => refused(inst, func, fail),
    }));
    outcome.unwrap_or_else(|payload| panicked(inst, func, payload))
}

/// The entry of a call [`Instance::opens`] does not let straight through: traced when logCalls
/// is on, then its state and interface checked.
#[cold]
#[inline(never)]
fn enter<T: CoSimModel>(
    inst: &mut Instance<T>,
    func: Func,
    args: impl FnOnce() -> String,
) -> Result<(), Fail> {
    inst.trace(func, args);
    inst.check_state(func)?;
    inst.check_interface(func)
}

/// A call on a handle that is not an instance made through `version`: NULL or no instance at
/// all (fmiError, nothing to report it to), or an instance of the other version, which is
/// told.
///
/// # Safety
/// See [`instance`].
#[cold]
#[inline(never)]
unsafe fn not_of_version<T: CoSimModel>(c: *mut c_void, func: Func, version: Version) -> Status {
    // SAFETY: forwarded from the caller.
    match unsafe { instance::<T>(c) } {
        Some(inst) => other_version(inst, func, version),
        None => Status::Error,
    }
}

/// A call through the other version's functions: refused, the instance unchanged.
fn other_version<T: CoSimModel>(inst: &Instance<T>, func: Func, version: Version) -> Status {
    let msg = format!(
        "{}: the instance was made through the other FMI version's functions ({})",
        func.name(version),
        func.name(inst.version)
    );
    let _ = catch_unwind(AssertUnwindSafe(|| {
        inst.logger
            .emit(Status::Error, crate::logging::LOG_STATUS_ERROR, &msg)
    }));
    Status::Error
}

/// The status of a refused call: an Error's message is recorded on the instance.
#[cold]
#[inline(never)]
fn refused<T: CoSimModel>(inst: &mut Instance<T>, func: Func, fail: Fail) -> Status {
    match fail {
        Fail::Error(msg) => failed(inst, func, &msg),
        Fail::Fatal => Status::Fatal,
    }
}

/// Records an Error answer's message on the instance (a panic while doing so is caught).
#[cold]
#[inline(never)]
fn failed<T: CoSimModel>(inst: &mut Instance<T>, func: Func, msg: &str) -> Status {
    catch_unwind(AssertUnwindSafe(|| inst.fail(func, msg)))
        .map_or(Status::Fatal, |()| Status::Error)
}

/// Records a caught panic as the instance's fatal error. The payload is dropped in here too:
/// a panic while reporting or in the payload's Drop is caught as well.
#[cold]
#[inline(never)]
fn panicked<T: CoSimModel>(
    inst: &mut Instance<T>,
    func: Func,
    payload: Box<dyn std::any::Any + Send>,
) -> Status {
    let _ = catch_unwind(AssertUnwindSafe(move || {
        inst.fatal(func, &panic_text(&*payload));
        drop(payload);
    }));
    Status::Fatal
}

#[inline]
pub(crate) fn ok(r: Result<(), String>) -> Res {
    r.map(|()| Status::Ok).map_err(Fail::from)
}
