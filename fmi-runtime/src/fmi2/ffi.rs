//! The generic bodies of the exported `fmi2*` functions. [`crate::export_fmu!`] emits one
//! `extern "C"` function per FMI function that forwards here with the model type filled in.
//!
//! Every function: turns the C pointers into references and slices (NULL with a non-zero count
//! is an fmi2Error, a zero count needs no pointer), checks the state machine, runs the logic of
//! `Instance` inside `catch_unwind` (a panic is logged under logStatusFatal and the instance
//! answers fmi2Fatal from then on), and turns any fmi2Error into the Error state.
//!
//! # Safety (all functions)
//!
//! The caller upholds the FMI 2.0 contract of the function of the same name: `c` is NULL or a
//! pointer returned by `fmi2Instantiate` of the same model and not yet freed; every array
//! argument holds at least the number of elements its count says; strings are NUL-terminated;
//! output pointers are writable; no two calls on one instance run at the same time.

use super::c_types::*;
use crate::abi::{
    self, c_str, check_transfer, instance, ok, parts, parts_mut, slice, slice_mut, write_out,
};
use crate::access::Kind;
use crate::instance::{Instance, Res};
use crate::logging::{self, Logger};
use crate::model::{CoSimModel, Value};
use crate::resources;
use crate::state::{Func, State, Version};
use crate::status::Status;
use crate::table;
use std::ffi::{CStr, c_char};
use std::panic::{AssertUnwindSafe, catch_unwind};

/// [`abi::with`] for an FMI 2.0 function.
///
/// # Safety
/// See the module documentation.
#[inline]
pub(crate) unsafe fn with<T: CoSimModel>(
    c: fmi2Component,
    func: Func,
    args: impl FnOnce() -> String,
    body: impl FnOnce(&mut Instance<T>) -> Res,
) -> fmi2Status {
    // SAFETY: forwarded from the caller.
    fmi2Status::from(unsafe { abi::with::<T>(c, Version::Fmi2, func, args, body) })
}

/// The master's fmi2CallbackLogger, called printf-style: the text always travels as the single
/// argument of the format `"%s"`, so a `%` in it is never interpreted.
struct Fmi2Sink(fmi2CallbackFunctions);

impl logging::Sink for Fmi2Sink {
    fn emit(&self, instance_name: &CStr, status: Status, category: &CStr, message: &CStr) {
        let Some(logger) = self.0.logger else {
            return;
        };
        // SAFETY: `logger` is the master's fmi2CallbackLogger, checked non-NULL at
        // instantiation; every string argument is a live NUL-terminated C string for the
        // duration of the call, and the format "%s" consumes exactly the one `char*` argument
        // passed after it.
        unsafe {
            logger(
                self.0.componentEnvironment,
                instance_name.as_ptr(),
                fmi2Status::from(status),
                category.as_ptr(),
                c"%s".as_ptr(),
                message.as_ptr(),
            );
        }
    }
}

// ---- diagnostics for tests and tools ----

/// The message of the last fmi2Error or fmi2Fatal answer of the instance.
///
/// # Safety
/// See the module documentation.
pub unsafe fn last_error<T: CoSimModel>(c: fmi2Component) -> Option<String> {
    // SAFETY: forwarded from the caller.
    unsafe { instance::<T>(c) }.and_then(|i| i.last_error().map(str::to_string))
}

/// The state-machine state of the instance.
///
/// # Safety
/// See the module documentation.
pub unsafe fn state<T: CoSimModel>(c: fmi2Component) -> Option<State> {
    // SAFETY: forwarded from the caller.
    unsafe { instance::<T>(c) }.map(|i| i.state())
}

// ---- the FMI functions ----

/// `fmi2GetTypesPlatform`: `"default"`.
pub fn get_types_platform() -> *const c_char {
    fmi2TypesPlatform.as_ptr()
}

/// `fmi2GetVersion`: `"2.0"`.
pub fn get_version() -> *const c_char {
    fmi2Version.as_ptr()
}

/// # Safety
/// See the module documentation.
pub unsafe fn instantiate<T: CoSimModel>(
    instance_name: fmi2String,
    fmu_type: fmi2Type,
    fmu_guid: fmi2String,
    fmu_resource_location: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    let r = catch_unwind(AssertUnwindSafe(|| -> fmi2Component {
        if functions.is_null() {
            return std::ptr::null_mut();
        }
        // SAFETY: non-NULL; the master passes a valid fmi2CallbackFunctions, copied here.
        let callbacks = unsafe { *functions };
        if callbacks.logger.is_none() {
            return std::ptr::null_mut();
        }
        // SAFETY: NULL or a C string (FMI contract).
        let name = unsafe { c_str(instance_name) }.map(|s| s.to_string_lossy().into_owned());
        let logger = Logger::new(
            Box::new(Fmi2Sink(callbacks)),
            name.as_deref().unwrap_or(""),
            logging_on != 0,
        );
        let refuse = |msg: String| -> fmi2Component {
            logger.emit(
                Status::Error,
                logging::LOG_STATUS_ERROR,
                &format!("fmi2Instantiate: {msg}"),
            );
            std::ptr::null_mut()
        };
        let name = match name {
            None => return refuse("instanceName is NULL".into()),
            Some(n) if n.is_empty() => return refuse("instanceName is empty".into()),
            Some(n) => n,
        };
        let model_exchange = T::MODEL_EXCHANGE.is_some();
        if fmu_type == fmi2ModelExchange && !model_exchange {
            return refuse(format!(
                "fmuType {} requested, but {} supports Co-Simulation (fmi2CoSimulation = 1) only",
                fmu_type.0,
                T::MODEL_IDENTIFIER
            ));
        }
        if fmu_type != fmi2CoSimulation && fmu_type != fmi2ModelExchange {
            return refuse(format!(
                "fmuType {} requested, but that is neither fmi2ModelExchange (0) nor \
                 fmi2CoSimulation (1)",
                fmu_type.0
            ));
        }
        let table = table::table::<T>();
        // SAFETY: NULL or a C string (FMI contract).
        let guid = unsafe { c_str(fmu_guid) }.map(|s| s.to_string_lossy().into_owned());
        match guid {
            None => return refuse("fmuGUID is NULL".into()),
            Some(g) if g != table.guid() => {
                return refuse(format!(
                    "fmuGUID {g:?} does not match this binary's GUID {:?} \
                     (modelDescription.xml and binary of different builds?)",
                    table.guid()
                ));
            }
            Some(_) => {}
        }
        // SAFETY: NULL or a C string (FMI contract).
        let location = unsafe { c_str(fmu_resource_location) };
        let resources = match location.map(|l| l.to_str()) {
            None => None,
            Some(Err(_)) => {
                logger.log(
                    Status::Warning,
                    logging::LOG_STATUS_WARNING,
                    "fmi2Instantiate: fmuResourceLocation is not UTF-8; no resources",
                );
                None
            }
            Some(Ok(l)) => match resources::parse_resource_location(l) {
                Ok(p) => p,
                Err(e) => {
                    logger.log(
                        Status::Warning,
                        logging::LOG_STATUS_WARNING,
                        &format!("fmi2Instantiate: fmuResourceLocation ignored: {e}"),
                    );
                    None
                }
            },
        };
        let args = || {
            format!(
                "instanceName=\"{name}\", fmuResourceLocation={}, loggingOn={logging_on}",
                location.map_or("NULL".into(), |l| format!("\"{}\"", l.to_string_lossy()))
            )
        };
        let me = fmu_type == fmi2ModelExchange;
        crate::abi::calls::create::<T>(
            logger,
            Func::Instantiate,
            Version::Fmi2,
            &name,
            resources,
            me,
            args,
        )
    }));
    r.unwrap_or(std::ptr::null_mut())
}

/// The functions whose bodies both versions share ([`crate::abi::calls`]): `name(args);`,
/// each forwarded with this version, its arguments cast to the shared C types.
macro_rules! shared {
    ($($name:ident($($arg:ident: $ty:ty),*);)*) => {$(
        /// # Safety
        /// See the module documentation.
        #[inline]
        pub unsafe fn $name<T: $crate::CoSimModel>(c: fmi2Component, $($arg: $ty),*) -> fmi2Status {
            // SAFETY: forwarded from the caller; the shared types are the same C types.
            unsafe { crate::abi::calls::$name::<T>(c, $crate::state::Version::Fmi2, $($arg as _),*) }.into()
        }
    )*};
}
pub(crate) use shared;

shared! {
    get_fmu_state(fmu_state: *mut fmi2FMUstate);
    set_fmu_state(fmu_state: fmi2FMUstate);
    free_fmu_state(fmu_state: *mut fmi2FMUstate);
    serialized_fmu_state_size(fmu_state: fmi2FMUstate, size: *mut usize);
    serialize_fmu_state(fmu_state: fmi2FMUstate, serialized_state: *mut fmi2Byte, size: usize);
    de_serialize_fmu_state(serialized_state: *const fmi2Byte, size: usize,
        fmu_state: *mut fmi2FMUstate);
}

/// # Safety
/// See the module documentation.
pub unsafe fn set_debug_logging<T: CoSimModel>(
    c: fmi2Component,
    logging_on: fmi2Boolean,
    n_categories: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    // SAFETY: forwarded from the caller.
    unsafe {
        crate::abi::calls::set_debug_logging::<T>(
            c,
            Version::Fmi2,
            logging_on != fmi2False,
            n_categories,
            categories,
        )
    }
    .into()
}

/// # Safety
/// See the module documentation; `c` is not used afterwards.
pub unsafe fn free_instance<T: CoSimModel>(c: fmi2Component) {
    // SAFETY: forwarded from the caller.
    unsafe { crate::abi::calls::free_instance::<T>(c) }
}

/// # Safety
/// See the module documentation.
pub unsafe fn setup_experiment<T: CoSimModel>(
    c: fmi2Component,
    tolerance_defined: fmi2Boolean,
    tolerance: fmi2Real,
    start_time: fmi2Real,
    stop_time_defined: fmi2Boolean,
    stop_time: fmi2Real,
) -> fmi2Status {
    // SAFETY: forwarded from the caller.
    unsafe {
        with::<T>(
            c,
            Func::SetupExperiment,
            move || {
                format!(
                    "toleranceDefined={tolerance_defined}, tolerance={tolerance}, \
                     startTime={start_time}, stopTimeDefined={stop_time_defined}, \
                     stopTime={stop_time}"
                )
            },
            |inst| {
                inst.setup_experiment(
                    (tolerance_defined != 0).then_some(tolerance),
                    start_time,
                    (stop_time_defined != 0).then_some(stop_time),
                )
            },
        )
    }
}

/// The functions with no argument but the instance: `name = Func, |instance| body;`.
macro_rules! simple {
    ($($(#[$doc:meta])* $name:ident = $func:ident, |$inst:ident| $body:expr;)*) => {$(
        $(#[$doc])*
        /// # Safety
        /// See the module documentation.
        pub unsafe fn $name<T: CoSimModel>(c: fmi2Component) -> fmi2Status {
            // SAFETY: forwarded from the caller.
            unsafe { with::<T>(c, Func::$func, String::new, |$inst| $body) }
        }
    )*};
}

simple! {
    enter_initialization_mode = EnterInitializationMode, |i| i.enter_initialization_mode();
    exit_initialization_mode = ExitInitializationMode, |i| i.exit_initialization_mode();
    terminate = Terminate, |i| i.terminate();
    reset = Reset, |i| i.reset();
    /// Steps are synchronous, so the instance is never in StepInProgress and this call is
    /// always an illegal call sequence.
    cancel_step = CancelStep, |_i| Err("no asynchronous step is in progress".into());
}

fn vr_list(vrs: &[fmi2ValueReference]) -> String {
    const SHOWN: usize = 16;
    let mut s: Vec<String> = vrs.iter().take(SHOWN).map(|v| v.to_string()).collect();
    if vrs.len() > SHOWN {
        s.push("...".into());
    }
    format!("vr=[{}], nvr={}", s.join(", "), vrs.len())
}

/// # Safety
/// See the module documentation.
unsafe fn get_any<T: CoSimModel, X>(
    c: fmi2Component,
    kind: Kind,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut X,
    convert: impl Fn(Value, &mut Vec<std::ffi::CString>) -> X,
) -> fmi2Status {
    // SAFETY (both slices): the master passes nvr value references and room for nvr values
    // (FMI contract). The references are read again for the call log only when it is on.
    let args = || vr_list(unsafe { slice(vr, nvr, "vr") }.as_deref().unwrap_or(&[]));
    let body = move |inst: &mut Instance<T>| -> Res {
        let vrs = unsafe { slice(vr, nvr, "vr") }?;
        let out = unsafe { slice_mut(value, nvr, "value") }?;
        // Values go straight into the caller's array: no allocation per call (fmi2GetString's
        // strings are kept aside while the getters run, then put back).
        let mut strings = std::mem::take(&mut inst.strings);
        if kind == Kind::String {
            strings.clear();
        }
        // (Reals never come here: fmi2GetReal has its own path, which refuses non-finite values.)
        let read = inst.get_values(vrs, kind, |i, v| out[i] = convert(v, &mut strings));
        inst.strings = strings;
        read?;
        Ok(Status::Ok)
    };
    // SAFETY: forwarded from the caller.
    unsafe { with::<T>(c, kind.functions().0, args, body) }
}

/// fmi2GetReal: straight into the caller's array through `Instance::get_reals` (no
/// allocation; a block of one declared slice is one check pass and one copy).
///
/// # Safety
/// See the module documentation.
#[inline]
pub unsafe fn get_real<T: CoSimModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Real,
) -> fmi2Status {
    // SAFETY (both slices): the master passes nvr value references and room for nvr values
    // (FMI contract). The references are read again for the call log only when it is on.
    let args = || vr_list(unsafe { slice(vr, nvr, "vr") }.as_deref().unwrap_or(&[]));
    let body = move |inst: &mut Instance<T>| -> Res {
        check_transfer(vr, value, nvr)?;
        // SAFETY: checked; the master passes nvr references and room for nvr values.
        let (vrs, out) = unsafe { (parts(vr, nvr), parts_mut(value, nvr)) };
        match inst.get_reals(vrs, out)? {
            None => Ok(Status::Ok),
            Some((vr, x)) => Err(non_finite_output(inst, vr, x).into()),
        }
    };
    // SAFETY: forwarded from the caller.
    unsafe { with::<T>(c, Func::GetReal, args, body) }
}

/// Never a non-finite Real with fmi2OK: inputs or parameters that are finite one by one can still
/// overflow a computed output (or a restored state can hold one).
#[cold]
#[inline(never)]
fn non_finite_output<T: CoSimModel>(inst: &Instance<T>, vr: fmi2ValueReference, x: f64) -> String {
    let name = inst
        .table
        .variable(vr as usize)
        .map_or("?", |v| v.name.as_str());
    format!(
        "variable {name} (vr {vr}) evaluates to {x}: the inputs, parameters or state \
         drive it past the range of a double"
    )
}

/// fmi2Get<Type> and fmi2Set<Type> of Integer and Boolean: `get, set: C type, kind, |value|
/// its C value, |C value| its value;`.
macro_rules! typed {
    ($($get:ident, $set:ident: $c:ty, $kind:ident, |$v:ident| $to_c:expr, |$x:ident| $of_c:expr;)*) => {$(
        /// # Safety
        /// See the module documentation.
        pub unsafe fn $get<T: CoSimModel>(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            nvr: usize,
            value: *mut $c,
        ) -> fmi2Status {
            // SAFETY: forwarded from the caller.
            unsafe { get_any::<T, _>(c, Kind::$kind, vr, nvr, value, |$v, _| $to_c) }
        }

        /// # Safety
        /// See the module documentation.
        pub unsafe fn $set<T: CoSimModel>(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            nvr: usize,
            value: *const $c,
        ) -> fmi2Status {
            // SAFETY: forwarded from the caller.
            unsafe { set_any::<T, _>(c, Kind::$kind, vr, nvr, value, |_, $x| Ok($of_c)) }
        }
    )*};
}

typed! {
    get_integer, set_integer: fmi2Integer, Integer,
        |v| if let Value::Integer(x) = v { x } else { 0 }, |x| Value::Integer(x);
    get_boolean, set_boolean: fmi2Boolean, Boolean,
        |v| if v == Value::Boolean(true) { fmi2True } else { fmi2False },
        |x| Value::Boolean(x != fmi2False);
}

/// The returned strings stay valid until the next fmi2GetString on the instance (or its
/// release).
///
/// # Safety
/// See the module documentation.
pub unsafe fn get_string<T: CoSimModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2String,
) -> fmi2Status {
    // SAFETY: forwarded from the caller.
    unsafe {
        get_any::<T, _>(c, Kind::String, vr, nvr, value, |v, strings| {
            let s = match v {
                Value::String(s) => s,
                _ => String::new(),
            };
            // A string cannot carry NUL through C: cut at the first one.
            let cut = s.split('\0').next().unwrap_or("").to_string();
            let cs = logging::c_string(&cut);
            // The CString's heap buffer does not move when the CString itself is moved into
            // the vector, so the pointer stays valid while it is kept there.
            let p = cs.as_ptr();
            strings.push(cs);
            p
        })
    }
}

/// # Safety
/// See the module documentation.
unsafe fn set_any<T: CoSimModel, X: Copy>(
    c: fmi2Component,
    kind: Kind,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const X,
    convert: impl Fn(usize, X) -> Result<Value, String>,
) -> fmi2Status {
    // SAFETY: the master passes nvr value references (FMI contract).
    let vrs = unsafe { slice(vr, nvr, "vr") };
    let args = || vr_list(vrs.as_deref().unwrap_or(&[]));
    let body = |inst: &mut Instance<T>| -> Res {
        let vrs = vrs.clone()?;
        // SAFETY: the master passes nvr values (FMI contract).
        let raw = unsafe { slice(value, nvr, "value") }?;
        let values = raw
            .iter()
            .enumerate()
            .map(|(i, x)| convert(i, *x))
            .collect::<Result<Vec<_>, _>>()?;
        ok(inst.set_values(vrs, kind, values))
    };
    // SAFETY: forwarded from the caller.
    unsafe { with::<T>(c, kind.functions().1, args, body) }
}

/// fmi2SetReal: straight from the caller's array through `Instance::set_reals` (no
/// allocation; a block of one declared slice is one check pass and one copy).
///
/// # Safety
/// See the module documentation.
#[inline]
pub unsafe fn set_real<T: CoSimModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Real,
) -> fmi2Status {
    // SAFETY (both slices): the master passes nvr value references and nvr values (FMI
    // contract). The references are read again for the call log only when it is on.
    let args = || vr_list(unsafe { slice(vr, nvr, "vr") }.as_deref().unwrap_or(&[]));
    let body = move |inst: &mut Instance<T>| -> Res {
        check_transfer(vr, value, nvr)?;
        // SAFETY: checked; the master passes nvr references and nvr values.
        let (vrs, values) = unsafe { (parts(vr, nvr), parts(value, nvr)) };
        ok(inst.set_reals(vrs, values))
    };
    // SAFETY: forwarded from the caller.
    unsafe { with::<T>(c, Func::SetReal, args, body) }
}

/// # Safety
/// See the module documentation.
pub unsafe fn set_string<T: CoSimModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2String,
) -> fmi2Status {
    let convert = |i: usize, p: fmi2String| {
        // SAFETY: each element is NULL or a C string (FMI contract).
        let s = unsafe { c_str(p) }.ok_or_else(|| format!("value[{i}] is NULL"))?;
        let s = s
            .to_str()
            .map_err(|_| format!("value[{i}] is not valid UTF-8"))?;
        Ok(Value::String(s.to_string()))
    };
    // SAFETY: forwarded from the caller.
    unsafe { set_any::<T, _>(c, Kind::String, vr, nvr, value, convert) }
}

// ---- derivatives ----

/// # Safety
/// See the module documentation.
pub unsafe fn get_directional_derivative<T: CoSimModel>(
    c: fmi2Component,
    v_unknown_ref: *const fmi2ValueReference,
    n_unknown: usize,
    v_known_ref: *const fmi2ValueReference,
    n_known: usize,
    dv_known: *const fmi2Real,
    dv_unknown: *mut fmi2Real,
) -> fmi2Status {
    let body = move |inst: &mut Instance<T>| -> Res {
        // SAFETY (all four): the master passes arrays of n_unknown / n_known elements, the
        // result array writable and distinct from the others (FMI contract).
        let unknowns = unsafe { slice(v_unknown_ref, n_unknown, "vUnknown_ref") }?;
        // SAFETY: as above.
        let knowns = unsafe { slice(v_known_ref, n_known, "vKnown_ref") }?;
        // SAFETY: as above.
        let seeds = unsafe { slice(dv_known, n_known, "dvKnown") }?;
        // SAFETY: as above.
        let out = unsafe { slice_mut(dv_unknown, n_unknown, "dvUnknown") }?;
        inst.directional_derivative(unknowns, knowns, seeds, out)?;
        // As for fmi2GetReal: never a non-finite value with fmi2OK (huge seeds overflow).
        if let Some(i) = out.iter().position(|x| !x.is_finite()) {
            return Err(format!(
                "dvUnknown[{i}] = {}: the seeds or the state drive the derivative past the \
                 range of a double",
                out[i]
            )
            .into());
        }
        Ok(Status::Ok)
    };
    let args = move || format!("nUnknown={n_unknown}, nKnown={n_known}");
    // SAFETY: forwarded from the caller.
    unsafe { with::<T>(c, Func::GetDirectionalDerivative, args, body) }
}

/// The functions of capabilities these units do not declare: each refused with fmi2Error
/// (after the state check).
macro_rules! unsupported {
    ($($(#[$doc:meta])* $name:ident($value:ty) = $func:ident, $why:literal;)*) => {$(
        $(#[$doc])*
        ///
        /// # Safety
        /// See the module documentation.
        pub unsafe fn $name<T: CoSimModel>(
            c: fmi2Component,
            _vr: *const fmi2ValueReference,
            nvr: usize,
            _order: *const fmi2Integer,
            _value: $value,
        ) -> fmi2Status {
            // SAFETY: forwarded from the caller.
            unsafe { with::<T>(c, Func::$func, move || format!("nvr={nvr}"), |_| Err($why.into())) }
        }
    )*};
}

unsupported! {
    /// canInterpolateInputs is false: the standard allows this call only with that capability.
    set_real_input_derivatives(*const fmi2Real) = SetRealInputDerivatives,
        "not supported (canInterpolateInputs=false)";
    /// maxOutputDerivativeOrder is 0.
    get_real_output_derivatives(*mut fmi2Real) = GetRealOutputDerivatives,
        "not supported (maxOutputDerivativeOrder=0)";
}

// ---- stepping ----

/// # Safety
/// See the module documentation.
#[inline]
pub unsafe fn do_step<T: CoSimModel>(
    c: fmi2Component,
    current_communication_point: fmi2Real,
    communication_step_size: fmi2Real,
    no_set_fmu_state_prior_to_current_point: fmi2Boolean,
) -> fmi2Status {
    // SAFETY: forwarded from the caller.
    unsafe {
        with::<T>(
            c,
            Func::DoStep,
            move || {
                format!(
                    "currentCommunicationPoint={current_communication_point}, \
                     communicationStepSize={communication_step_size}, \
                     noSetFMUStatePriorToCurrentPoint={no_set_fmu_state_prior_to_current_point}"
                )
            },
            move |inst| inst.do_step(current_communication_point, communication_step_size),
        )
    }
}

/// Answers a status query: `value_of` gives the value of a kind this FMU reports (written to
/// `value` with fmi2OK); any other kind is fmi2Discard.
///
/// # Safety
/// See the module documentation.
unsafe fn status_query<T: CoSimModel, X>(
    c: fmi2Component,
    func: Func,
    s: fmi2StatusKind,
    value: *mut X,
    value_of: impl FnOnce(&Instance<T>) -> Option<X>,
) -> fmi2Status {
    let body = move |inst: &mut Instance<T>| -> Res {
        if inst.model_exchange() {
            return Err(crate::model_exchange::NOT_CO_SIMULATION.into());
        }
        if value.is_null() {
            return Err("value is NULL".into());
        }
        let Some(v) = value_of(inst) else {
            return no_status(inst, func, s);
        };
        // SAFETY: non-NULL and writable (FMI contract).
        unsafe { write_out(value, v, "value") }?;
        Ok(Status::Ok)
    };
    // SAFETY: forwarded from the caller.
    unsafe { with::<T>(c, func, || s.name().into(), body) }
}

/// The answer of a status query for a `kind` it has no value for (FMI 2.0 gives each query
/// only one or two kinds, some of which these units never report): fmi2Discard, logged.
fn no_status<T: CoSimModel>(inst: &Instance<T>, func: Func, kind: fmi2StatusKind) -> Res {
    let why = if kind == fmi2PendingStatus {
        ": steps are synchronous, none is ever pending"
    } else {
        ""
    };
    inst.discard(
        func,
        &format!("status kind {} has no value here{why}", kind.name()),
    )
}

/// The status queries: `name: C type = Func, |instance, kind| the value of the kinds it reports;`.
macro_rules! status_queries {
    ($($(#[$doc:meta])* $name:ident: $c:ty = $func:ident, |$i:ident, $s:ident| $value:expr;)*) => {$(
        $(#[$doc])*
        ///
        /// # Safety
        /// See the module documentation.
        pub unsafe fn $name<T: CoSimModel>(
            c: fmi2Component,
            $s: fmi2StatusKind,
            value: *mut $c,
        ) -> fmi2Status {
            let q = |$i: &Instance<T>| -> Option<$c> { $value };
            // SAFETY: forwarded from the caller.
            unsafe { status_query(c, Func::$func, $s, value, q) }
        }
    )*};
}

status_queries! {
    /// fmi2DoStepStatus: the status of the last fmi2DoStep (steps are never asynchronous).
    get_status: fmi2Status = GetStatus, |i, s| (s == fmi2DoStepStatus)
        .then_some(if i.last_step_discarded { fmi2Discard } else { fmi2OK });
    /// fmi2LastSuccessfulTime: the end of the last completed step.
    get_real_status: fmi2Real = GetRealStatus, |i, s| (s == fmi2LastSuccessfulTime)
        .then_some(i.time);
    /// No Integer status is defined by FMI 2.0: always fmi2Discard.
    get_integer_status: fmi2Integer = GetIntegerStatus, |_i, _s| None;
    /// fmi2Terminated: true after fmi2Terminate only (the slave never asks to end the
    /// simulation by itself: a discarded step can be retried with a smaller step).
    get_boolean_status: fmi2Boolean = GetBooleanStatus, |i, s| (s == fmi2Terminated)
        .then_some(if i.state() == State::Terminated { fmi2True } else { fmi2False });
    /// Only fmi2PendingStatus has a String status, and no step is ever pending: fmi2Discard.
    get_string_status: fmi2String = GetStringStatus, |_i, _s| None;
}
