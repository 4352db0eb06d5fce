//! The bodies of the exported functions that FMI 2.0 and FMI 3.0 share up to their C
//! spelling: debug logging, freeing, the FMU state functions and Model Exchange's array calls.
//! Each ABI layer forwards to these with its version, which names the function in messages.
//!
//! # Safety (all functions)
//!
//! As [`crate::abi`].

use crate::abi::{c_str, instance, panic_text, slice, slice_mut, with, write_out};
use crate::instance::{Fail, Instance, Res};
use crate::logging::{self, Logger};
use crate::model::{CoSimModel, ModelExchangeHooks};
use crate::state::{Func, State, Version};
use crate::status::Status;
use std::ffi::{c_char, c_void};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::PathBuf;

/// The end of every instantiation, once the ABI layer has checked its arguments: the model
/// with its start values (a panic there is logged as fatal and answers NULL) in a new
/// instance of `version`, boxed, as the handle the importer gets.
pub(crate) fn create<T: CoSimModel>(
    logger: Logger,
    func: Func,
    version: Version,
    name: &str,
    resources: Option<PathBuf>,
    model_exchange: bool,
    args: impl FnOnce() -> String,
) -> *mut c_void {
    let model = match catch_unwind(AssertUnwindSafe(|| T::new(resources.as_deref()))) {
        Ok(m) => m,
        Err(payload) => {
            logger.emit(
                Status::Fatal,
                logging::LOG_STATUS_FATAL,
                &format!(
                    "{}: internal error (panic) creating the model: {}",
                    func.name(version),
                    panic_text(&*payload)
                ),
            );
            return std::ptr::null_mut();
        }
    };
    let mut inst = Instance::new(name, logger, resources, model, version);
    // The instantiations refuse Model Exchange to a model that has none.
    inst.set_model_exchange(model_exchange);
    inst.trace(func, args);
    Box::into_raw(Box::new(inst)).cast()
}

/// # Safety
/// See the module documentation.
pub unsafe fn set_debug_logging<T: CoSimModel>(
    c: *mut c_void,
    v: Version,
    logging_on: bool,
    n_categories: usize,
    categories: *const *const c_char,
) -> Status {
    let body = move |inst: &mut Instance<T>| -> Res {
        // SAFETY: the master passes n_categories strings (FMI contract).
        let ptrs = unsafe { slice(categories, n_categories, "categories") }?;
        let mut names = Vec::with_capacity(ptrs.len());
        for (i, p) in ptrs.iter().enumerate() {
            // SAFETY: each element is NULL or a C string (FMI contract).
            let s = unsafe { c_str(*p) }.ok_or_else(|| format!("categories[{i}] is NULL"))?;
            names.push(
                s.to_str()
                    .map_err(|_| format!("categories[{i}] is not UTF-8"))?,
            );
        }
        inst.set_debug_logging(logging_on, &names)
    };
    let args = move || format!("loggingOn={logging_on}, nCategories={n_categories}");
    // SAFETY: forwarded from the caller.
    unsafe { with::<T>(c, v, Func::SetDebugLogging, args, body) }
}

/// # Safety
/// See the module documentation; `c` is not used afterwards.
pub unsafe fn free_instance<T: CoSimModel>(c: *mut c_void) {
    // SAFETY: forwarded from the caller.
    let Some(inst) = (unsafe { instance::<T>(c) }) else {
        return;
    };
    let _ = catch_unwind(AssertUnwindSafe(|| {
        inst.trace(Func::FreeInstance, String::new);
        // FreeInstance is honoured in every state, Fatal included: refusing it would only
        // leak the memory.
        inst.magic = 0;
    }));
    // SAFETY: the pointer came from Box::into_raw in `instantiate` and the master frees an
    // instance once; the reference above is no longer used.
    let boxed = unsafe { Box::from_raw(c.cast::<Instance<T>>()) };
    let _ = catch_unwind(AssertUnwindSafe(move || drop(boxed)));
}

/// # Safety
/// See the module documentation; `fmu_state` points to NULL or to a state of this instance.
pub unsafe fn get_fmu_state<T: CoSimModel>(
    c: *mut c_void,
    v: Version,
    fmu_state: *mut *mut c_void,
) -> Status {
    let body = move |inst: &mut Instance<T>| -> Res {
        if fmu_state.is_null() {
            return Err("FMUstate is NULL".into());
        }
        // SAFETY: non-NULL and readable (FMI contract).
        let existing = unsafe { fmu_state.read() };
        let existing = (!existing.is_null()).then_some(existing as usize);
        let p = inst.get_fmu_state(existing)?;
        // SAFETY: non-NULL and writable (FMI contract).
        unsafe { write_out(fmu_state, p as *mut c_void, "FMUstate") }?;
        Ok(Status::Ok)
    };
    // SAFETY: forwarded from the caller.
    unsafe { with::<T>(c, v, Func::GetFMUstate, String::new, body) }
}

/// # Safety
/// See the module documentation. The state is looked up among the instance's live states, so a
/// foreign or freed pointer is refused, not dereferenced.
pub unsafe fn set_fmu_state<T: CoSimModel>(
    c: *mut c_void,
    v: Version,
    fmu_state: *mut c_void,
) -> Status {
    let body = move |inst: &mut Instance<T>| -> Res {
        if fmu_state.is_null() {
            return Err("FMUstate is NULL".into());
        }
        inst.set_fmu_state(fmu_state as usize)
    };
    // SAFETY: forwarded from the caller.
    unsafe { with::<T>(c, v, Func::SetFMUstate, String::new, body) }
}

/// # Safety
/// See the module documentation.
pub unsafe fn free_fmu_state<T: CoSimModel>(
    c: *mut c_void,
    v: Version,
    fmu_state: *mut *mut c_void,
) -> Status {
    let body = move |inst: &mut Instance<T>| -> Res {
        if fmu_state.is_null() {
            return Err("FMUstate is NULL".into());
        }
        // SAFETY: non-NULL and readable (FMI contract).
        let p = unsafe { fmu_state.read() };
        if p.is_null() {
            return Ok(Status::Ok);
        }
        inst.free_fmu_state(p as usize)?;
        // SAFETY: non-NULL and writable (FMI contract).
        unsafe { write_out(fmu_state, std::ptr::null_mut(), "FMUstate") }?;
        Ok(Status::Ok)
    };
    // SAFETY: forwarded from the caller.
    unsafe { with::<T>(c, v, Func::FreeFMUstate, String::new, body) }
}

/// # Safety
/// See the module documentation.
pub unsafe fn serialized_fmu_state_size<T: CoSimModel>(
    c: *mut c_void,
    v: Version,
    fmu_state: *mut c_void,
    size: *mut usize,
) -> Status {
    let body = move |inst: &mut Instance<T>| -> Res {
        let n = inst.serialized(fmu_state as usize)?.len();
        // SAFETY: NULL (refused) or writable (FMI contract).
        unsafe { write_out(size, n, "size") }?;
        Ok(Status::Ok)
    };
    // SAFETY: forwarded from the caller.
    unsafe { with::<T>(c, v, Func::SerializedFMUstateSize, String::new, body) }
}

/// # Safety
/// See the module documentation; `serialized_state` has room for `size` bytes.
pub unsafe fn serialize_fmu_state<T: CoSimModel>(
    c: *mut c_void,
    v: Version,
    fmu_state: *mut c_void,
    serialized_state: *mut u8,
    size: usize,
) -> Status {
    let body = move |inst: &mut Instance<T>| -> Res {
        let bytes = inst.serialized(fmu_state as usize)?;
        if size < bytes.len() {
            return Err(format!(
                "size {size} is too small: the state needs {} bytes (see {})",
                bytes.len(),
                Func::SerializedFMUstateSize.name(v)
            )
            .into());
        }
        // SAFETY: the master's buffer holds size >= bytes.len() bytes (FMI contract).
        let out = unsafe {
            slice_mut(
                serialized_state.cast::<u8>(),
                bytes.len(),
                "serializedState",
            )
        }?;
        out.copy_from_slice(bytes);
        Ok(Status::Ok)
    };
    // SAFETY: forwarded from the caller.
    unsafe {
        with::<T>(
            c,
            v,
            Func::SerializeFMUstate,
            move || format!("size={size}"),
            body,
        )
    }
}

/// # Safety
/// See the module documentation; `serialized_state` holds `size` bytes.
pub unsafe fn de_serialize_fmu_state<T: CoSimModel>(
    c: *mut c_void,
    v: Version,
    serialized_state: *const u8,
    size: usize,
    fmu_state: *mut *mut c_void,
) -> Status {
    let body = move |inst: &mut Instance<T>| -> Res {
        if fmu_state.is_null() {
            return Err("FMUstate is NULL".into());
        }
        if size > crate::envelope::MAX_SIZE {
            return Err(format!(
                "size {size} exceeds the limit of {} bytes",
                crate::envelope::MAX_SIZE
            )
            .into());
        }
        // SAFETY: the master's buffer holds size bytes (FMI contract).
        let bytes = unsafe { slice(serialized_state.cast::<u8>(), size, "serializedState") }?;
        let p = inst.deserialize(bytes)?;
        // The payload decoded, but it is foreign data: every declared value is checked as a set
        // would be, then the model checks its other invariants.
        let table = inst.table;
        let checked = inst
            .snapshots
            .get(&p)
            .map_or(Ok(()), |snap| table.check_restored(&snap.data.model));
        if let Err(msg) = checked {
            inst.snapshots.remove(&p);
            return Err(format!("serialized state refused: {msg}").into());
        }
        // SAFETY: non-NULL and writable (FMI contract).
        unsafe { write_out(fmu_state, p as *mut c_void, "FMUstate") }?;
        Ok(Status::Ok)
    };
    // SAFETY: forwarded from the caller.
    unsafe {
        with::<T>(
            c,
            v,
            Func::DeSerializeFMUstate,
            move || format!("size={size}"),
            body,
        )
    }
}

/// # Safety
/// See the module documentation.
#[inline]
pub unsafe fn set_time<T: CoSimModel>(c: *mut c_void, v: Version, time: f64) -> Status {
    // SAFETY: forwarded from the caller.
    unsafe {
        with::<T>(
            c,
            v,
            Func::SetTime,
            move || format!("time={time}"),
            move |i| i.me_set_time(time),
        )
    }
}

/// # Safety
/// See the module documentation; `x` holds `nx` values.
#[inline]
pub unsafe fn set_continuous_states<T: CoSimModel>(
    c: *mut c_void,
    v: Version,
    x: *const f64,
    nx: usize,
) -> Status {
    let body = move |inst: &mut Instance<T>| -> Res {
        let me = inst.me_count("nx", nx)?;
        // SAFETY: the master passes nx values (FMI contract).
        let x = unsafe { slice(x, nx, "x") }?;
        inst.me_set_continuous_states(me, x)
    };
    // SAFETY: forwarded from the caller.
    unsafe {
        with::<T>(
            c,
            v,
            Func::SetContinuousStates,
            move || format!("nx={nx}"),
            body,
        )
    }
}

/// The body of a function that fills an array of `nx` values (inlined into each, so that its
/// function, names and logic are constants there).
///
/// # Safety
/// See the module documentation; `out` has room for `n` values.
#[inline(always)]
unsafe fn fill<T: CoSimModel>(
    c: *mut c_void,
    v: Version,
    func: Func,
    what: &'static str,
    out: *mut f64,
    n: usize,
    logic: impl FnOnce(&mut Instance<T>, &ModelExchangeHooks<T>, &mut [f64]) -> Res,
) -> Status {
    let body = move |inst: &mut Instance<T>| -> Res {
        let me = inst.me_count(if what == "x" { "nx" } else { "n" }, n)?;
        // SAFETY: the master passes room for n values (FMI contract).
        let out = unsafe { slice_mut(out, n, what) }?;
        logic(inst, me, out)
    };
    // SAFETY: forwarded from the caller.
    unsafe { with::<T>(c, v, func, move || format!("n={n}"), body) }
}

/// The functions that fill an array of `nx` values: `name(array) = Func, logic`.
macro_rules! fills {
    ($($name:ident($out:ident) = $func:ident, $logic:ident;)*) => {$(
        /// # Safety
        /// See the module documentation; the array has room for `nx` values.
        #[inline]
        pub unsafe fn $name<T: CoSimModel>(
            c: *mut c_void,
            v: Version,
            $out: *mut f64,
            nx: usize,
        ) -> Status {
            // SAFETY: forwarded from the caller.
            unsafe { fill::<T>(c, v, Func::$func, stringify!($out), $out, nx, Instance::$logic) }
        }
    )*};
}

fills! {
    get_derivatives(derivatives) = GetDerivatives, me_get_derivatives;
    get_continuous_states(x) = GetContinuousStates, me_get_continuous_states;
    get_nominals_of_continuous_states(x_nominal) = GetNominalsOfContinuousStates, me_get_nominals;
}

/// # Safety
/// See the module documentation; `event_indicators` has room for `ni` values.
#[inline]
pub unsafe fn get_event_indicators<T: CoSimModel>(
    c: *mut c_void,
    v: Version,
    event_indicators: *mut f64,
    ni: usize,
) -> Status {
    let body = move |inst: &mut Instance<T>| -> Res {
        let me = inst.me()?;
        let declared = if me.declares_event_indicators {
            inst.table.event_indicators
        } else {
            0
        };
        if ni != declared {
            return Err(indicator_count_refusal(ni, declared));
        }
        // SAFETY: the master passes room for ni values (FMI contract).
        let z = unsafe { slice_mut(event_indicators, ni, "eventIndicators") }?;
        inst.me_get_event_indicators(me, z)
    };
    // SAFETY: forwarded from the caller.
    unsafe {
        with::<T>(
            c,
            v,
            Func::GetEventIndicators,
            move || format!("ni={ni}"),
            body,
        )
    }
}

/// The refusal of `ni` values for `n` event indicators (the error path only).
#[cold]
#[inline(never)]
fn indicator_count_refusal(ni: usize, n: usize) -> Fail {
    format!("ni = {ni}, but this FMU has {n} event indicators").into()
}

/// Enters Event Mode (Model Exchange).
///
/// # Safety
/// See the module documentation.
pub unsafe fn enter_event_mode<T: CoSimModel>(c: *mut c_void, v: Version) -> Status {
    // SAFETY: forwarded from the caller.
    unsafe {
        with::<T>(c, v, Func::EnterEventMode, String::new, |i| {
            i.me_mode(State::EventMode)
        })
    }
}

/// Enters Continuous-Time Mode (Model Exchange).
///
/// # Safety
/// See the module documentation.
pub unsafe fn enter_continuous_time_mode<T: CoSimModel>(c: *mut c_void, v: Version) -> Status {
    // SAFETY: forwarded from the caller.
    unsafe {
        with::<T>(c, v, Func::EnterContinuousTimeMode, String::new, |i| {
            i.me_mode(State::ContinuousTimeMode)
        })
    }
}
