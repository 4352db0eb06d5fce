//! The generic bodies of the exported `fmi3*` functions (common and co-simulation; Model
//! Exchange is [`super::ffi_me`]). [`crate::export_fmu!`] emits one `extern "C"` function per
//! FMI 3.0 function that forwards here with the model type filled in.
//!
//! Every function runs through `crate::abi::with` as FMI 2.0's do (NULL handle, state check,
//! tracing, panics). What FMI 3.0 adds: a get or set names whole variables and `nValues` is
//! their total number of elements ([`crate::arrays`]); Booleans are one byte; enumerations
//! travel as Int64; what a unit does not offer (clocks, Binary, the integer types it has no
//! variable of, Configuration Mode, output derivatives, per-element dependencies, scheduled
//! execution) answers fmi3Error with a message naming the function, after the state check.
//!
//! # Safety (all functions)
//!
//! The caller upholds the FMI 3.0 contract of the function of the same name (as
//! `crate::abi` states it).

// FMI 3.0's C signatures take up to twelve arguments; the bodies take them as they come.
#![allow(clippy::too_many_arguments)]

use super::c_types::*;
use crate::abi::{self, c_str, ok, slice, slice_mut, transfer3_in, transfer3_out, write_out};
use crate::instance::{Instance, Res};
use crate::instance_arrays::Typed;
use crate::logging::{self, Logger};
use crate::model::{CoSimModel, Value};
use crate::state::{Func, Version};
use crate::status::Status;
use crate::table;
use std::ffi::{CStr, c_char};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::PathBuf;

/// [`abi::with`] for an FMI 3.0 function.
///
/// # Safety
/// See the module documentation.
#[inline]
pub(crate) unsafe fn with<T: CoSimModel>(
    c: fmi3Instance,
    func: Func,
    args: impl FnOnce() -> String,
    body: impl FnOnce(&mut Instance<T>) -> Res,
) -> fmi3Status {
    // SAFETY: forwarded from the caller.
    fmi3Status::from(unsafe { abi::with::<T>(c, Version::Fmi3, func, args, body) })
}

/// The importer's logMessage with its instanceEnvironment (a NULL logMessage drops messages).
struct Fmi3Sink {
    log_message: fmi3LogMessageCallback,
    environment: fmi3InstanceEnvironment,
}

impl logging::Sink for Fmi3Sink {
    fn emit(&self, _instance_name: &CStr, status: Status, category: &CStr, message: &CStr) {
        let Some(log) = self.log_message else {
            return;
        };
        // SAFETY: the importer's callback with the environment it gave; both strings are live
        // NUL-terminated C strings for the duration of the call.
        unsafe {
            log(
                self.environment,
                fmi3Status::from(status),
                category.as_ptr(),
                message.as_ptr(),
            )
        };
    }
}

/// `fmi3GetVersion`: the version of the standard.
pub fn get_version() -> *const c_char {
    fmi3Version.as_ptr()
}

/// The shared start of both instantiations: the logger, the name, the token, the resources.
/// `None` (after logging why) when the arguments are refused.
///
/// # Safety
/// Every string is NULL or NUL-terminated.
unsafe fn begin<T: CoSimModel>(
    func: Func,
    instance_name: fmi3String,
    token: fmi3String,
    resource_path: fmi3String,
    logging_on: fmi3Boolean,
    environment: fmi3InstanceEnvironment,
    log_message: fmi3LogMessageCallback,
) -> Option<(Logger, String, Option<PathBuf>)> {
    // SAFETY: NULL or a C string (FMI contract).
    let name = unsafe { c_str(instance_name) }.map(|s| s.to_string_lossy().into_owned());
    let sink = Fmi3Sink {
        log_message,
        environment,
    };
    let logger = Logger::new(
        Box::new(sink),
        name.as_deref().unwrap_or(""),
        logging_on != 0,
    );
    let refuse = |msg: String| {
        let line = format!("{}: {msg}", func.name(Version::Fmi3));
        logger.emit(Status::Error, logging::LOG_STATUS_ERROR, &line);
        None
    };
    let name = match name {
        None => return refuse("instanceName is NULL".into()),
        Some(n) if n.is_empty() => return refuse("instanceName is empty".into()),
        Some(n) => n,
    };
    let table = table::table::<T>();
    // SAFETY: NULL or a C string (FMI contract).
    match unsafe { c_str(token) }.map(|s| s.to_string_lossy().into_owned()) {
        None => return refuse("instantiationToken is NULL".into()),
        Some(t) if t != table.instantiation_token() => {
            return refuse(format!(
                "instantiationToken {t:?} does not match this binary's {:?} \
                 (modelDescription.xml and binary of different builds?)",
                table.instantiation_token()
            ));
        }
        Some(_) => {}
    }
    // FMI 3.0 passes a native path (with a trailing separator, which is not needed), or NULL
    // when the FMU has no resources folder.
    // SAFETY: NULL or a C string (FMI contract).
    let resources = match unsafe { c_str(resource_path) }.map(CStr::to_str) {
        None => None,
        Some(Err(_)) => return refuse("resourcePath is not UTF-8".into()),
        Some(Ok("")) => None,
        Some(Ok(p)) => Some(PathBuf::from(p.trim_end_matches('/')).join("")),
    };
    Some((logger, name, resources))
}

/// # Safety
/// See the module documentation.
pub unsafe fn instantiate_co_simulation<T: CoSimModel>(
    instance_name: fmi3String,
    instantiation_token: fmi3String,
    resource_path: fmi3String,
    _visible: fmi3Boolean,
    logging_on: fmi3Boolean,
    event_mode_used: fmi3Boolean,
    early_return_allowed: fmi3Boolean,
    required_intermediate_variables: *const fmi3ValueReference,
    n_required_intermediate_variables: usize,
    instance_environment: fmi3InstanceEnvironment,
    log_message: fmi3LogMessageCallback,
    _intermediate_update: fmi3IntermediateUpdateCallback,
) -> fmi3Instance {
    let func = Func::Instantiate;
    let r = catch_unwind(AssertUnwindSafe(|| -> fmi3Instance {
        // SAFETY: forwarded from the caller.
        let begun = unsafe {
            begin::<T>(
                func,
                instance_name,
                instantiation_token,
                resource_path,
                logging_on,
                instance_environment,
                log_message,
            )
        };
        let Some((logger, name, resources)) = begun else {
            return std::ptr::null_mut();
        };
        let refusal = if event_mode_used != 0 {
            Some(
                "eventModeUsed = true, but this FMU has no Event Mode in co-simulation \
                  (hasEventMode = false): it needs none",
            )
        } else if n_required_intermediate_variables > 0 {
            Some(
                "requiredIntermediateVariables given, but this FMU provides no intermediate \
                  update (providesIntermediateUpdate = false)",
            )
        } else {
            None
        };
        if let Some(why) = refusal {
            let line = format!("{}: {why}", func.name(Version::Fmi3));
            logger.emit(Status::Error, logging::LOG_STATUS_ERROR, &line);
            return std::ptr::null_mut();
        }
        let _ = required_intermediate_variables;
        let args = || {
            format!(
                "instanceName=\"{name}\", eventModeUsed={event_mode_used}, \
                 earlyReturnAllowed={early_return_allowed}, loggingOn={logging_on}"
            )
        };
        abi::calls::create::<T>(logger, func, Version::Fmi3, &name, resources, false, args)
    }));
    r.unwrap_or(std::ptr::null_mut())
}

/// # Safety
/// See the module documentation.
pub unsafe fn instantiate_model_exchange<T: CoSimModel>(
    instance_name: fmi3String,
    instantiation_token: fmi3String,
    resource_path: fmi3String,
    _visible: fmi3Boolean,
    logging_on: fmi3Boolean,
    instance_environment: fmi3InstanceEnvironment,
    log_message: fmi3LogMessageCallback,
) -> fmi3Instance {
    let func = Func::InstantiateModelExchange;
    let r = catch_unwind(AssertUnwindSafe(|| -> fmi3Instance {
        // SAFETY: forwarded from the caller.
        let begun = unsafe {
            begin::<T>(
                func,
                instance_name,
                instantiation_token,
                resource_path,
                logging_on,
                instance_environment,
                log_message,
            )
        };
        let Some((logger, name, resources)) = begun else {
            return std::ptr::null_mut();
        };
        if T::MODEL_EXCHANGE.is_none() {
            let line = format!(
                "{}: {} is a co-simulation FMU only (no <ModelExchange> in its description)",
                func.name(Version::Fmi3),
                T::MODEL_IDENTIFIER
            );
            logger.emit(Status::Error, logging::LOG_STATUS_ERROR, &line);
            return std::ptr::null_mut();
        }
        let args = || format!("instanceName=\"{name}\", loggingOn={logging_on}");
        abi::calls::create::<T>(logger, func, Version::Fmi3, &name, resources, true, args)
    }));
    r.unwrap_or(std::ptr::null_mut())
}

/// Scheduled Execution is not offered: NULL, with the reason logged.
///
/// # Safety
/// See the module documentation.
pub unsafe fn instantiate_scheduled_execution<T: CoSimModel>(
    instance_name: fmi3String,
    _instantiation_token: fmi3String,
    _resource_path: fmi3String,
    _visible: fmi3Boolean,
    _logging_on: fmi3Boolean,
    instance_environment: fmi3InstanceEnvironment,
    log_message: fmi3LogMessageCallback,
    _clock_update: fmi3ClockUpdateCallback,
    _lock_preemption: fmi3LockPreemptionCallback,
    _unlock_preemption: fmi3UnlockPreemptionCallback,
) -> fmi3Instance {
    let _ = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: NULL or a C string (FMI contract).
        let name = unsafe { c_str(instance_name) }.map(|s| s.to_string_lossy().into_owned());
        let sink = Fmi3Sink {
            log_message,
            environment: instance_environment,
        };
        let logger = Logger::new(Box::new(sink), name.as_deref().unwrap_or(""), false);
        let line = format!(
            "{}: {} offers no Scheduled Execution (no <ScheduledExecution> in its description)",
            Func::InstantiateScheduledExecution.name(Version::Fmi3),
            T::MODEL_IDENTIFIER
        );
        logger.emit(Status::Error, logging::LOG_STATUS_ERROR, &line);
    }));
    std::ptr::null_mut()
}

/// The functions whose bodies both versions share ([`crate::abi::calls`]).
macro_rules! shared {
    ($($name:ident($($arg:ident: $ty:ty),*);)*) => {$(
        /// # Safety
        /// See the module documentation.
        #[inline]
        pub unsafe fn $name<T: $crate::CoSimModel>(c: fmi3Instance, $($arg: $ty),*) -> fmi3Status {
            // SAFETY: forwarded from the caller; the shared types are the same C types.
            unsafe { crate::abi::calls::$name::<T>(c, $crate::state::Version::Fmi3, $($arg as _),*) }.into()
        }
    )*};
}
pub(crate) use shared;

shared! {
    get_fmu_state(fmu_state: *mut fmi3FMUState);
    set_fmu_state(fmu_state: fmi3FMUState);
    free_fmu_state(fmu_state: *mut fmi3FMUState);
    serialized_fmu_state_size(fmu_state: fmi3FMUState, size: *mut usize);
    serialize_fmu_state(fmu_state: fmi3FMUState, serialized_state: *mut fmi3Byte, size: usize);
    de_serialize_fmu_state(serialized_state: *const fmi3Byte, size: usize,
        fmu_state: *mut fmi3FMUState);
}

/// # Safety
/// See the module documentation.
pub unsafe fn set_debug_logging<T: CoSimModel>(
    c: fmi3Instance,
    logging_on: fmi3Boolean,
    n_categories: usize,
    categories: *const fmi3String,
) -> fmi3Status {
    // SAFETY: forwarded from the caller.
    unsafe {
        abi::calls::set_debug_logging::<T>(
            c,
            Version::Fmi3,
            logging_on != 0,
            n_categories,
            categories,
        )
    }
    .into()
}

/// # Safety
/// See the module documentation; `c` is not used afterwards.
pub unsafe fn free_instance<T: CoSimModel>(c: fmi3Instance) {
    // SAFETY: forwarded from the caller.
    unsafe { abi::calls::free_instance::<T>(c) }
}

/// fmi3EnterInitializationMode: FMI 2.0's SetupExperiment and EnterInitializationMode in one.
///
/// # Safety
/// See the module documentation.
pub unsafe fn enter_initialization_mode<T: CoSimModel>(
    c: fmi3Instance,
    tolerance_defined: fmi3Boolean,
    tolerance: fmi3Float64,
    start_time: fmi3Float64,
    stop_time_defined: fmi3Boolean,
    stop_time: fmi3Float64,
) -> fmi3Status {
    let args = || {
        format!(
            "toleranceDefined={tolerance_defined}, tolerance={tolerance}, \
             startTime={start_time}, stopTimeDefined={stop_time_defined}, stopTime={stop_time}"
        )
    };
    let body = move |inst: &mut Instance<T>| -> Res {
        inst.setup_experiment(
            (tolerance_defined != 0).then_some(tolerance),
            start_time,
            (stop_time_defined != 0).then_some(stop_time),
        )?;
        inst.enter_initialization_mode()
    };
    // SAFETY: forwarded from the caller.
    unsafe { with::<T>(c, Func::EnterInitializationMode, args, body) }
}

/// The functions with no argument but the instance: `name = Func, |instance| body;`.
macro_rules! simple {
    ($($(#[$doc:meta])* $name:ident = $func:ident, |$inst:ident| $body:expr;)*) => {$(
        $(#[$doc])*
        /// # Safety
        /// See the module documentation.
        pub unsafe fn $name<T: CoSimModel>(c: fmi3Instance) -> fmi3Status {
            // SAFETY: forwarded from the caller.
            unsafe { with::<T>(c, Func::$func, String::new, |$inst| $body) }
        }
    )*};
}

simple! {
    exit_initialization_mode = ExitInitializationMode, |i| i.exit_initialization_mode();
    terminate = Terminate, |i| i.terminate();
    reset = Reset, |i| i.reset();
    /// Co-simulation without Event Mode never enters it: this is an illegal call sequence
    /// there (the state table says so); Model Exchange has no Step Mode either.
    enter_step_mode = EnterStepMode, |_i| Err("no Event Mode to leave: these units step \
        without Event Mode in co-simulation (hasEventMode = false)".into());
}

fn vr_list(vrs: &[fmi3ValueReference], n_values: usize) -> String {
    const SHOWN: usize = 16;
    let mut s: Vec<String> = vrs.iter().take(SHOWN).map(|v| v.to_string()).collect();
    if vrs.len() > SHOWN {
        s.push("...".into());
    }
    format!(
        "valueReferences=[{}], nValueReferences={}, nValues={n_values}",
        s.join(", "),
        vrs.len()
    )
}

/// The call log's arguments of a get or set.
///
/// # Safety
/// `vr` holds `nvr` references when not NULL.
unsafe fn args_of(vr: *const fmi3ValueReference, nvr: usize, n_values: usize) -> String {
    // SAFETY: as the caller guarantees.
    vr_list(
        unsafe { slice(vr, nvr, "valueReferences") }
            .as_deref()
            .unwrap_or(&[]),
        n_values,
    )
}

/// fmi3GetFloat64: straight into the caller's array (no allocation: arrays expand into the
/// instance's kept buffer; a block of one declared slice is one check pass and one copy).
///
/// # Safety
/// See the module documentation.
#[inline]
pub unsafe fn get_float64<T: CoSimModel>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *mut fmi3Float64,
    n_values: usize,
) -> fmi3Status {
    // SAFETY: the importer passes nvr references and room for nValues values (FMI contract).
    // `move`: the arguments stay in registers; the call log copies them only when it is on.
    let args = move || unsafe { args_of(vr, nvr, n_values) };
    let body = move |inst: &mut Instance<T>| -> Res {
        // SAFETY: as above.
        let (vrs, out) = unsafe { transfer3_out(vr, values, nvr, n_values) }?;
        match inst.get_float64(vrs, out)? {
            None => Ok(Status::Ok),
            Some((row, x)) => Err(non_finite(inst, row, x).into()),
        }
    };
    // SAFETY: forwarded from the caller.
    unsafe { with::<T>(c, Func::GetReal, args, body) }
}

/// Never a non-finite Float64 with fmi3OK (see FMI 2.0's fmi2GetReal).
#[cold]
#[inline(never)]
fn non_finite<T: CoSimModel>(inst: &Instance<T>, row: u32, x: f64) -> String {
    let name = inst
        .table
        .variable(row as usize)
        .map_or("?", |v| v.name.as_str());
    format!(
        "{name} evaluates to {x}: the inputs, parameters or state drive it past the range of \
         a double"
    )
}

/// # Safety
/// See the module documentation.
#[inline]
pub unsafe fn set_float64<T: CoSimModel>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *const fmi3Float64,
    n_values: usize,
) -> fmi3Status {
    // SAFETY: the importer passes nvr references and nValues values (FMI contract).
    let args = move || unsafe { args_of(vr, nvr, n_values) };
    let body = move |inst: &mut Instance<T>| -> Res {
        // SAFETY: as above.
        let (vrs, values) = unsafe { transfer3_in(vr, values, nvr, n_values) }?;
        ok(inst.set_float64(vrs, values))
    };
    // SAFETY: forwarded from the caller.
    unsafe { with::<T>(c, Func::SetReal, args, body) }
}

/// A get of `typed` values, converted into the caller's array by `convert`.
///
/// # Safety
/// See the module documentation.
unsafe fn get_typed<T: CoSimModel, X>(
    c: fmi3Instance,
    func: Func,
    typed: Typed,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *mut X,
    n_values: usize,
    convert: impl Fn(Value, &mut Vec<std::ffi::CString>) -> X,
) -> fmi3Status {
    // SAFETY: the importer passes nvr references and room for nValues values (FMI contract).
    let args = || unsafe { args_of(vr, nvr, n_values) };
    let body = move |inst: &mut Instance<T>| -> Res {
        let vrs = unsafe { slice(vr, nvr, "valueReferences") }?;
        let out = unsafe { slice_mut(values, n_values, "values") }?;
        let mut strings = std::mem::take(&mut inst.strings);
        if typed == Typed::String {
            strings.clear();
        }
        let read = inst.get_typed(vrs, n_values, typed, |i, v| {
            out[i] = convert(v, &mut strings)
        });
        inst.strings = strings;
        read?;
        Ok(Status::Ok)
    };
    // SAFETY: forwarded from the caller.
    unsafe { with::<T>(c, func, args, body) }
}

/// A set of `typed` values read from the caller's array by `convert`.
///
/// # Safety
/// See the module documentation.
unsafe fn set_typed<T: CoSimModel, X: Copy>(
    c: fmi3Instance,
    func: Func,
    typed: Typed,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *const X,
    n_values: usize,
    convert: impl Fn(usize, X) -> Result<Value, String>,
) -> fmi3Status {
    // SAFETY: the importer passes nvr references and nValues values (FMI contract).
    let args = || unsafe { args_of(vr, nvr, n_values) };
    let body = move |inst: &mut Instance<T>| -> Res {
        let vrs = unsafe { slice(vr, nvr, "valueReferences") }?;
        let raw = unsafe { slice(values, n_values, "values") }?;
        let converted = raw
            .iter()
            .enumerate()
            .map(|(i, x)| convert(i, *x))
            .collect::<Result<Vec<_>, _>>()?;
        ok(inst.set_typed(vrs, typed, converted))
    };
    // SAFETY: forwarded from the caller.
    unsafe { with::<T>(c, func, args, body) }
}

/// fmi3Get<Type> and fmi3Set<Type> of the integer and Boolean types these units have:
/// `get, set: C type, Func pair, Typed, |value| its C value, |i, C value| its value;`.
macro_rules! typed {
    ($($get:ident, $set:ident: $c:ty, $gf:ident, $sf:ident, $typed:ident,
        |$v:ident| $to_c:expr, |$i:ident, $x:ident| $of_c:expr;)*) => {$(
        /// # Safety
        /// See the module documentation.
        pub unsafe fn $get<T: CoSimModel>(
            c: fmi3Instance,
            vr: *const fmi3ValueReference,
            nvr: usize,
            values: *mut $c,
            n_values: usize,
        ) -> fmi3Status {
            // SAFETY: forwarded from the caller.
            unsafe {
                get_typed::<T, _>(c, Func::$gf, Typed::$typed, vr, nvr, values, n_values,
                    |$v, _| $to_c)
            }
        }

        /// # Safety
        /// See the module documentation.
        pub unsafe fn $set<T: CoSimModel>(
            c: fmi3Instance,
            vr: *const fmi3ValueReference,
            nvr: usize,
            values: *const $c,
            n_values: usize,
        ) -> fmi3Status {
            // SAFETY: forwarded from the caller.
            unsafe {
                set_typed::<T, _>(c, Func::$sf, Typed::$typed, vr, nvr, values, n_values,
                    |$i, $x| $of_c)
            }
        }
    )*};
}

typed! {
    get_int32, set_int32: fmi3Int32, GetInteger, SetInteger, Int32,
        |v| if let Value::Integer(x) = v { x } else { 0 }, |_i, x| Ok(Value::Integer(x));
    get_int64, set_int64: fmi3Int64, GetInt64, SetInt64, Int64,
        |v| if let Value::Integer(x) = v { i64::from(x) } else { 0 },
        |i, x| i32::try_from(x)
            .map(Value::Integer)
            .map_err(|_| format!("values[{i}] = {x} is not an item of any enumeration here"));
    get_boolean, set_boolean: fmi3Boolean, GetBoolean, SetBoolean, Boolean,
        |v| if v == Value::Boolean(true) { fmi3True } else { fmi3False },
        |_i, x| Ok(Value::Boolean(x != 0));
}

/// # Safety
/// See the module documentation.
pub unsafe fn get_string<T: CoSimModel>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *mut fmi3String,
    n_values: usize,
) -> fmi3Status {
    let convert = |v: Value, strings: &mut Vec<std::ffi::CString>| {
        let s = match v {
            Value::String(s) => s,
            _ => String::new(),
        };
        // A string cannot carry NUL through C: cut at the first one. The CString's buffer
        // stays where it is while the vector keeps it.
        let cs = logging::c_string(s.split('\0').next().unwrap_or(""));
        let p = cs.as_ptr();
        strings.push(cs);
        p
    };
    // SAFETY: forwarded from the caller.
    unsafe {
        get_typed::<T, _>(
            c,
            Func::GetString,
            Typed::String,
            vr,
            nvr,
            values,
            n_values,
            convert,
        )
    }
}

/// # Safety
/// See the module documentation.
pub unsafe fn set_string<T: CoSimModel>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *const fmi3String,
    n_values: usize,
) -> fmi3Status {
    let convert = |i: usize, p: fmi3String| {
        // SAFETY: each element is NULL or a C string (FMI contract).
        let s = unsafe { c_str(p) }.ok_or_else(|| format!("values[{i}] is NULL"))?;
        let s = s
            .to_str()
            .map_err(|_| format!("values[{i}] is not valid UTF-8"))?;
        Ok(Value::String(s.to_owned()))
    };
    // SAFETY: forwarded from the caller.
    unsafe {
        set_typed::<T, _>(
            c,
            Func::SetString,
            Typed::String,
            vr,
            nvr,
            values,
            n_values,
            convert,
        )
    }
}

/// A derivative call's arrays, checked: (unknowns, knowns, seed, sensitivity).
type DerivativeArgs<'a> = (&'a [u32], &'a [u32], &'a [f64], &'a mut [f64]);

/// # Safety
/// See the module documentation.
unsafe fn derivative<T: CoSimModel>(
    c: fmi3Instance,
    func: Func,
    unknowns: *const fmi3ValueReference,
    n_unknowns: usize,
    knowns: *const fmi3ValueReference,
    n_knowns: usize,
    seed: *const fmi3Float64,
    n_seed: usize,
    sensitivity: *mut fmi3Float64,
    n_sensitivity: usize,
    logic: fn(&mut Instance<T>, DerivativeArgs<'_>) -> Result<(), String>,
) -> fmi3Status {
    let body = move |inst: &mut Instance<T>| -> Res {
        // SAFETY (all four): the importer passes arrays of the counts given, the result
        // writable and distinct from the others (FMI contract).
        let u = unsafe { slice(unknowns, n_unknowns, "unknowns") }?;
        let k = unsafe { slice(knowns, n_knowns, "knowns") }?;
        let s = unsafe { slice(seed, n_seed, "seed") }?;
        let out = unsafe { slice_mut(sensitivity, n_sensitivity, "sensitivity") }?;
        if let Some(i) = s.iter().position(|x| !x.is_finite()) {
            return Err(format!("seed[{i}] = {} is not finite", s[i]).into());
        }
        logic(inst, (u, k, s, &mut *out))?;
        if let Some(i) = out.iter().position(|x| !x.is_finite()) {
            return Err(format!(
                "sensitivity[{i}] = {}: the seed or the state drive the derivative past the \
                 range of a double",
                out[i]
            )
            .into());
        }
        Ok(Status::Ok)
    };
    let args = move || format!("nUnknowns={n_unknowns}, nKnowns={n_knowns}, nSeed={n_seed}");
    // SAFETY: forwarded from the caller.
    unsafe { with::<T>(c, func, args, body) }
}

/// The two derivative functions: `name = Func, logic;`.
macro_rules! derivatives {
    ($($name:ident = $func:ident, $logic:ident;)*) => {$(
        /// # Safety
        /// See the module documentation.
                pub unsafe fn $name<T: CoSimModel>(
            c: fmi3Instance,
            unknowns: *const fmi3ValueReference,
            n_unknowns: usize,
            knowns: *const fmi3ValueReference,
            n_knowns: usize,
            seed: *const fmi3Float64,
            n_seed: usize,
            sensitivity: *mut fmi3Float64,
            n_sensitivity: usize,
        ) -> fmi3Status {
            let logic = |i: &mut Instance<T>, (u, k, s, o): DerivativeArgs<'_>| i.$logic(u, k, s, o);
            // SAFETY: forwarded from the caller.
            unsafe {
                derivative::<T>(c, Func::$func, unknowns, n_unknowns, knowns, n_knowns, seed,
                    n_seed, sensitivity, n_sensitivity, logic)
            }
        }
    )*};
}

derivatives! {
    get_directional_derivative = GetDirectionalDerivative, directional_derivative3;
    get_adjoint_derivative = GetAdjointDerivative, adjoint_derivative;
}

/// # Safety
/// See the module documentation.
#[inline]
pub unsafe fn do_step<T: CoSimModel>(
    c: fmi3Instance,
    current_communication_point: fmi3Float64,
    communication_step_size: fmi3Float64,
    no_set_fmu_state_prior_to_current_point: fmi3Boolean,
    event_handling_needed: *mut fmi3Boolean,
    terminate_simulation: *mut fmi3Boolean,
    early_return: *mut fmi3Boolean,
    last_successful_time: *mut fmi3Float64,
) -> fmi3Status {
    let args = move || {
        format!(
            "currentCommunicationPoint={current_communication_point}, \
             communicationStepSize={communication_step_size}, \
             noSetFMUStatePriorToCurrentPoint={no_set_fmu_state_prior_to_current_point}"
        )
    };
    let body = move |inst: &mut Instance<T>| -> Res {
        // One of the four is NULL when the least address is 0: three compares (the four tests
        // become vector code, three times as long).
        let least = (event_handling_needed as usize)
            .min(terminate_simulation as usize)
            .min(early_return as usize)
            .min(last_successful_time as usize);
        if least == 0 {
            return Err("eventHandlingNeeded, terminateSimulation, earlyReturn and \
                        lastSuccessfulTime must not be NULL"
                .into());
        }
        // Every output is answered before the step as a completed step leaves it (the
        // time a step that completes ends at is `t + h`, `Instance::step_end`), so that no
        // pointer has to live through the step on its common path; a discarded step
        // corrects two of them.
        // SAFETY: all four are non-NULL and writable (FMI contract).
        unsafe {
            event_handling_needed.write(fmi3False);
            early_return.write(fmi3False);
            terminate_simulation.write(fmi3False);
            last_successful_time.write(Instance::<T>::step_end(
                current_communication_point,
                communication_step_size,
            ));
        }
        let status = inst.do_step(current_communication_point, communication_step_size)?;
        if status == Status::Discard {
            // A discarded step leaves the unit where it was, unable to go on: it ends the run.
            // SAFETY: as above.
            unsafe { discarded_step(inst.time, terminate_simulation, last_successful_time) };
        }
        Ok(status)
    };
    // SAFETY: forwarded from the caller.
    unsafe { with::<T>(c, Func::DoStep, args, body) }
}

/// What fmi3DoStep answers after a discarded step (the error path only).
///
/// # Safety
/// Both pointers are non-NULL and writable.
#[cold]
#[inline(never)]
unsafe fn discarded_step(
    time: f64,
    terminate_simulation: *mut fmi3Boolean,
    last_successful_time: *mut fmi3Float64,
) {
    // SAFETY: as the caller guarantees.
    unsafe {
        terminate_simulation.write(fmi3True);
        last_successful_time.write(time);
    }
}

/// Writes one count through `out` (the number queries of Model Exchange).
///
/// # Safety
/// `out` is NULL or writable.
pub(crate) unsafe fn put_count(out: *mut usize, n: usize, what: &str) -> Res {
    // SAFETY: as the caller guarantees.
    unsafe { write_out(out, n, what) }?;
    Ok(Status::Ok)
}

/// The functions of capabilities these units do not offer: each answers fmi3Error with a
/// message naming itself, after the state check. `name(arguments) = Func, "why";`.
macro_rules! unsupported {
    ($($name:ident($($arg:ident: $ty:ty),*) = $func:ident, $why:literal;)*) => {$(
        /// Not offered: fmi3Error, with a message.
        ///
        /// # Safety
        /// See the module documentation.
                pub unsafe fn $name<T: CoSimModel>(c: fmi3Instance, $($arg: $ty),*) -> fmi3Status {
            $(let _ = $arg;)*
            // SAFETY: forwarded from the caller.
            unsafe { with::<T>(c, Func::$func, String::new, |_| Err($why.into())) }
        }
    )*};
}

/// The getters and setters of types these units have no variable of.
macro_rules! no_variables_of {
    ($($get:ident, $set:ident: $c:ty, $gf:ident, $sf:ident, $why:literal;)*) => {
        unsupported! {$(
            $get(vr: *const fmi3ValueReference, nvr: usize, values: *mut $c, n: usize)
                = $gf, $why;
            $set(vr: *const fmi3ValueReference, nvr: usize, values: *const $c, n: usize)
                = $sf, $why;
        )*}
    };
}

no_variables_of! {
    get_float32, set_float32: fmi3Float32, GetFloat32, SetFloat32,
        "this FMU has no Float32 variable";
    get_int8, set_int8: fmi3Int8, GetInt8, SetInt8, "this FMU has no Int8 variable";
    get_uint8, set_uint8: fmi3UInt8, GetUInt8, SetUInt8, "this FMU has no UInt8 variable";
    get_int16, set_int16: fmi3Int16, GetInt16, SetInt16, "this FMU has no Int16 variable";
    get_uint16, set_uint16: fmi3UInt16, GetUInt16, SetUInt16,
        "this FMU has no UInt16 variable";
    get_uint32, set_uint32: fmi3UInt32, GetUInt32, SetUInt32,
        "this FMU has no UInt32 variable";
    get_uint64, set_uint64: fmi3UInt64, GetUInt64, SetUInt64,
        "this FMU has no UInt64 variable";
}

unsupported! {
    get_binary(vr: *const fmi3ValueReference, nvr: usize, sizes: *mut usize,
        values: *mut fmi3Binary, n: usize) = GetBinary, "this FMU has no Binary variable";
    set_binary(vr: *const fmi3ValueReference, nvr: usize, sizes: *const usize,
        values: *const fmi3Binary, n: usize) = SetBinary, "this FMU has no Binary variable";
    get_clock(vr: *const fmi3ValueReference, nvr: usize, values: *mut fmi3Clock)
        = GetClock, "this FMU has no clock";
    set_clock(vr: *const fmi3ValueReference, nvr: usize, values: *const fmi3Clock)
        = SetClock, "this FMU has no clock";
    get_interval_decimal(vr: *const fmi3ValueReference, nvr: usize, intervals: *mut fmi3Float64,
        qualifiers: *mut fmi3IntervalQualifier) = GetIntervalDecimal, "this FMU has no clock";
    get_interval_fraction(vr: *const fmi3ValueReference, nvr: usize, counters: *mut fmi3UInt64,
        resolutions: *mut fmi3UInt64, qualifiers: *mut fmi3IntervalQualifier)
        = GetIntervalFraction, "this FMU has no clock";
    get_shift_decimal(vr: *const fmi3ValueReference, nvr: usize, shifts: *mut fmi3Float64)
        = GetShiftDecimal, "this FMU has no clock";
    get_shift_fraction(vr: *const fmi3ValueReference, nvr: usize, counters: *mut fmi3UInt64,
        resolutions: *mut fmi3UInt64) = GetShiftFraction, "this FMU has no clock";
    set_interval_decimal(vr: *const fmi3ValueReference, nvr: usize,
        intervals: *const fmi3Float64) = SetIntervalDecimal, "this FMU has no clock";
    set_interval_fraction(vr: *const fmi3ValueReference, nvr: usize,
        counters: *const fmi3UInt64, resolutions: *const fmi3UInt64)
        = SetIntervalFraction, "this FMU has no clock";
    set_shift_decimal(vr: *const fmi3ValueReference, nvr: usize, shifts: *const fmi3Float64)
        = SetShiftDecimal, "this FMU has no clock";
    set_shift_fraction(vr: *const fmi3ValueReference, nvr: usize, counters: *const fmi3UInt64,
        resolutions: *const fmi3UInt64) = SetShiftFraction, "this FMU has no clock";
    activate_model_partition(clock: fmi3ValueReference, time: fmi3Float64)
        = ActivateModelPartition, "this FMU offers no Scheduled Execution";
    get_number_of_variable_dependencies(vr: fmi3ValueReference, n: *mut usize)
        = GetNumberOfVariableDependencies,
        "not offered (providesPerElementDependencies = false): ModelStructure lists them";
    get_variable_dependencies(dependent: fmi3ValueReference,
        element_indices_of_dependent: *mut usize, independents: *mut fmi3ValueReference,
        element_indices_of_independents: *mut usize, kinds: *mut fmi3DependencyKind, n: usize)
        = GetVariableDependencies,
        "not offered (providesPerElementDependencies = false): ModelStructure lists them";
    enter_configuration_mode() = EnterConfigurationMode,
        "this FMU has no structural parameter, so no Configuration Mode";
    exit_configuration_mode() = ExitConfigurationMode,
        "this FMU has no structural parameter, so no Configuration Mode";
    evaluate_discrete_states() = EvaluateDiscreteStates,
        "not offered (providesEvaluateDiscreteStates = false)";
    get_output_derivatives(vr: *const fmi3ValueReference, nvr: usize, orders: *const fmi3Int32,
        values: *mut fmi3Float64, n: usize) = GetRealOutputDerivatives,
        "not offered (maxOutputDerivativeOrder = 0)";
}

/// The message of the last fmi3Error or fmi3Fatal answer of the instance (tests, tools).
///
/// # Safety
/// `c` is NULL or a live instance of `T`.
pub unsafe fn last_error<T: CoSimModel>(c: fmi3Instance) -> Option<String> {
    // SAFETY: forwarded from the caller.
    unsafe { abi::instance::<T>(c) }.and_then(|i| i.last_error().map(str::to_string))
}
