//! Raw C-ABI access to the built units for the reliability tests: each `.fmu` of a
//! `testkit::Built` (the skip-or-fail rule's token for the built units) is unpacked (by the
//! master's archive layer), its binary dlopened, and every `fmi2*` function resolved with the
//! signature of the FMI 2.0 headers, so a test can pass what no safe wrapper would: NULL
//! pointers, counts with NULL arrays, foreign FMU states, bytes of any kind.
//!
//! The logger: Rust cannot define a C-variadic function, so the test logger is a plain
//! `extern "C" fn(env, name, status, category, fmt, arg)` used as the variadic
//! `fmi2CallbackLogger`. That holds where variadic and fixed arguments of pointer and integer
//! type travel alike (System V x86-64, Linux AArch64), the same argument the runtime's own tests
//! make; the runtime always calls the logger with `"%s"` and exactly one `char*`.
#![allow(dead_code)]

use std::ffi::{CStr, CString, c_char, c_int, c_uint, c_void};
use std::sync::Mutex;

pub type Comp = *mut c_void;
pub type StatePtr = *mut c_void;
pub type Vr = c_uint;

pub const OK: c_int = 0;
pub const WARNING: c_int = 1;
pub const DISCARD: c_int = 2;
pub const ERROR: c_int = 3;
pub const FATAL: c_int = 4;

pub const CO_SIMULATION: c_int = 1;

pub use testkit::Built;

type LoggerFn =
    unsafe extern "C" fn(*mut c_void, *const c_char, c_int, *const c_char, *const c_char, ...);

#[repr(C)]
pub struct Callbacks {
    pub logger: Option<LoggerFn>,
    pub allocate: Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>,
    pub free: Option<unsafe extern "C" fn(*mut c_void)>,
    pub step_finished: Option<unsafe extern "C" fn(*mut c_void, c_int)>,
    pub env: *mut c_void,
}

unsafe extern "C" {
    fn calloc(n: usize, size: usize) -> *mut c_void;
    fn free(p: *mut c_void);
}

/// One message the unit logged.
#[derive(Clone, Debug)]
pub struct Msg {
    pub status: c_int,
    pub category: String,
    pub text: String,
}

pub type Log = Mutex<Vec<Msg>>;

fn lossy(p: *const c_char) -> String {
    if p.is_null() {
        return String::new();
    }
    // SAFETY: the unit passes NUL-terminated strings valid for the call.
    unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
}

extern "C" fn logger6(
    env: *mut c_void,
    _name: *const c_char,
    status: c_int,
    category: *const c_char,
    fmt: *const c_char,
    arg: *const c_char,
) {
    if env.is_null() {
        return;
    }
    let fmt = lossy(fmt);
    // The runtime always logs as "%s" + one string; anything else is recorded verbatim.
    let text = if fmt == "%s" { lossy(arg) } else { fmt };
    // SAFETY: env is the `Log` of a live `Inst` (boxed, outlives the component).
    let log = unsafe { &*(env as *const Log) };
    let m = Msg {
        status,
        category: lossy(category),
        text,
    };
    match log.lock() {
        Ok(mut g) => g.push(m),
        Err(p) => p.into_inner().push(m),
    }
}

/// Callbacks whose environment is `log`.
pub fn callbacks(log: &Log) -> Box<Callbacks> {
    // SAFETY: see the module documentation: the fixed-argument function is called as the
    // variadic logger type with one trailing `char*`, passed in the same register.
    let logger: LoggerFn = unsafe {
        std::mem::transmute::<
            extern "C" fn(
                *mut c_void,
                *const c_char,
                c_int,
                *const c_char,
                *const c_char,
                *const c_char,
            ),
            LoggerFn,
        >(logger6)
    };
    Box::new(Callbacks {
        logger: Some(logger),
        allocate: Some(calloc),
        free: Some(free),
        step_finished: None,
        env: (log as *const Log).cast_mut().cast(),
    })
}

macro_rules! functions {
    ($( $field:ident : $symbol:literal => $ty:ty ),* $(,)?) => {
        pub struct Fns { $( pub $field: $ty, )* }
        impl Fns {
            fn resolve(lib: &libloading::Library) -> Fns {
                Fns { $( $field: {
                    // SAFETY: the FMI 2.0 headers declare the symbol with this type; the pointer
                    // is used only while the library (owned next to it) is loaded.
                    let s = unsafe { lib.get::<$ty>(concat!($symbol, "\0").as_bytes()) }
                        .unwrap_or_else(|e| panic!("{}: {e}", $symbol));
                    *s
                }, )* }
            }
        }
    };
}

functions! {
    get_types_platform: "fmi2GetTypesPlatform" => unsafe extern "C" fn() -> *const c_char,
    get_version: "fmi2GetVersion" => unsafe extern "C" fn() -> *const c_char,
    set_debug_logging: "fmi2SetDebugLogging" =>
        unsafe extern "C" fn(Comp, c_int, usize, *const *const c_char) -> c_int,
    instantiate: "fmi2Instantiate" => unsafe extern "C" fn(
        *const c_char, c_int, *const c_char, *const c_char, *const Callbacks, c_int, c_int,
    ) -> Comp,
    free_instance: "fmi2FreeInstance" => unsafe extern "C" fn(Comp),
    setup_experiment: "fmi2SetupExperiment" =>
        unsafe extern "C" fn(Comp, c_int, f64, f64, c_int, f64) -> c_int,
    enter_initialization_mode: "fmi2EnterInitializationMode" => unsafe extern "C" fn(Comp) -> c_int,
    exit_initialization_mode: "fmi2ExitInitializationMode" => unsafe extern "C" fn(Comp) -> c_int,
    terminate: "fmi2Terminate" => unsafe extern "C" fn(Comp) -> c_int,
    reset: "fmi2Reset" => unsafe extern "C" fn(Comp) -> c_int,
    get_real: "fmi2GetReal" => unsafe extern "C" fn(Comp, *const Vr, usize, *mut f64) -> c_int,
    get_integer: "fmi2GetInteger" => unsafe extern "C" fn(Comp, *const Vr, usize, *mut c_int) -> c_int,
    get_boolean: "fmi2GetBoolean" => unsafe extern "C" fn(Comp, *const Vr, usize, *mut c_int) -> c_int,
    get_string: "fmi2GetString" =>
        unsafe extern "C" fn(Comp, *const Vr, usize, *mut *const c_char) -> c_int,
    set_real: "fmi2SetReal" => unsafe extern "C" fn(Comp, *const Vr, usize, *const f64) -> c_int,
    set_integer: "fmi2SetInteger" =>
        unsafe extern "C" fn(Comp, *const Vr, usize, *const c_int) -> c_int,
    set_boolean: "fmi2SetBoolean" =>
        unsafe extern "C" fn(Comp, *const Vr, usize, *const c_int) -> c_int,
    set_string: "fmi2SetString" =>
        unsafe extern "C" fn(Comp, *const Vr, usize, *const *const c_char) -> c_int,
    get_fmu_state: "fmi2GetFMUstate" => unsafe extern "C" fn(Comp, *mut StatePtr) -> c_int,
    set_fmu_state: "fmi2SetFMUstate" => unsafe extern "C" fn(Comp, StatePtr) -> c_int,
    free_fmu_state: "fmi2FreeFMUstate" => unsafe extern "C" fn(Comp, *mut StatePtr) -> c_int,
    serialized_fmu_state_size: "fmi2SerializedFMUstateSize" =>
        unsafe extern "C" fn(Comp, StatePtr, *mut usize) -> c_int,
    serialize_fmu_state: "fmi2SerializeFMUstate" =>
        unsafe extern "C" fn(Comp, StatePtr, *mut c_char, usize) -> c_int,
    de_serialize_fmu_state: "fmi2DeSerializeFMUstate" =>
        unsafe extern "C" fn(Comp, *const c_char, usize, *mut StatePtr) -> c_int,
    get_directional_derivative: "fmi2GetDirectionalDerivative" => unsafe extern "C" fn(
        Comp, *const Vr, usize, *const Vr, usize, *const f64, *mut f64,
    ) -> c_int,
    set_real_input_derivatives: "fmi2SetRealInputDerivatives" =>
        unsafe extern "C" fn(Comp, *const Vr, usize, *const c_int, *const f64) -> c_int,
    get_real_output_derivatives: "fmi2GetRealOutputDerivatives" =>
        unsafe extern "C" fn(Comp, *const Vr, usize, *const c_int, *mut f64) -> c_int,
    do_step: "fmi2DoStep" => unsafe extern "C" fn(Comp, f64, f64, c_int) -> c_int,
    cancel_step: "fmi2CancelStep" => unsafe extern "C" fn(Comp) -> c_int,
    get_status: "fmi2GetStatus" => unsafe extern "C" fn(Comp, c_int, *mut c_int) -> c_int,
    get_real_status: "fmi2GetRealStatus" => unsafe extern "C" fn(Comp, c_int, *mut f64) -> c_int,
    get_integer_status: "fmi2GetIntegerStatus" =>
        unsafe extern "C" fn(Comp, c_int, *mut c_int) -> c_int,
    get_boolean_status: "fmi2GetBooleanStatus" =>
        unsafe extern "C" fn(Comp, c_int, *mut c_int) -> c_int,
    get_string_status: "fmi2GetStringStatus" =>
        unsafe extern "C" fn(Comp, c_int, *mut *const c_char) -> c_int,
}

/// The FMI 2.0 Model Exchange functions.
#[derive(Clone, Copy)]
pub struct MeFns {
    pub set_time: unsafe extern "C" fn(Comp, f64) -> c_int,
    pub set_continuous_states: unsafe extern "C" fn(Comp, *const f64, usize) -> c_int,
    pub get_derivatives: unsafe extern "C" fn(Comp, *mut f64, usize) -> c_int,
    pub get_event_indicators: unsafe extern "C" fn(Comp, *mut f64, usize) -> c_int,
    pub get_continuous_states: unsafe extern "C" fn(Comp, *mut f64, usize) -> c_int,
    pub get_nominals: unsafe extern "C" fn(Comp, *mut f64, usize) -> c_int,
    pub enter_event_mode: unsafe extern "C" fn(Comp) -> c_int,
    pub new_discrete_states: unsafe extern "C" fn(Comp, *mut EventInfo) -> c_int,
    pub enter_continuous_time_mode: unsafe extern "C" fn(Comp) -> c_int,
    pub completed_integrator_step:
        unsafe extern "C" fn(Comp, c_int, *mut c_int, *mut c_int) -> c_int,
}

/// `fmi2EventInfo`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default)]
pub struct EventInfo {
    pub new_discrete_states_needed: c_int,
    pub terminate_simulation: c_int,
    pub nominals_changed: c_int,
    pub values_changed: c_int,
    pub next_event_time_defined: c_int,
    pub next_event_time: f64,
}

impl MeFns {
    fn resolve(lib: &libloading::Library) -> Option<MeFns> {
        macro_rules! sym {
            ($name:literal) => {
                // SAFETY: the FMI 2.0 headers declare the symbol with the field's type; used
                // only while the library (owned beside it) is loaded.
                *unsafe { lib.get(concat!($name, "\0").as_bytes()) }.ok()?
            };
        }
        Some(MeFns {
            set_time: sym!("fmi2SetTime"),
            set_continuous_states: sym!("fmi2SetContinuousStates"),
            get_derivatives: sym!("fmi2GetDerivatives"),
            get_event_indicators: sym!("fmi2GetEventIndicators"),
            get_continuous_states: sym!("fmi2GetContinuousStates"),
            get_nominals: sym!("fmi2GetNominalsOfContinuousStates"),
            enter_event_mode: sym!("fmi2EnterEventMode"),
            new_discrete_states: sym!("fmi2NewDiscreteStates"),
            enter_continuous_time_mode: sym!("fmi2EnterContinuousTimeMode"),
            completed_integrator_step: sym!("fmi2CompletedIntegratorStep"),
        })
    }
}

/// A variable of the model description: name, value reference, FMI type and causality.
#[derive(Clone, Debug)]
pub struct Var {
    pub name: String,
    pub vr: Vr,
    /// "Real", "Integer" (Enumeration too), "Boolean", "String".
    pub kind: &'static str,
    pub causality: model_description::Causality,
}

/// One built unit, unpacked and loaded.
pub struct Unit {
    pub model: &'static str,
    pub f: Fns,
    pub guid: CString,
    pub vars: Vec<Var>,
    pub categories: Vec<String>,
    /// The description has `<ModelExchange>`: fmuType 0 is a valid instantiation.
    pub model_exchange: bool,
    /// `numberOfEventIndicators` (0 when absent).
    pub event_indicators: usize,
    /// The Model Exchange functions, when the binary exports them.
    pub me: Option<MeFns>,
    _lib: libloading::Library,
}

// SAFETY: the library handle and the function pointers may be used from any thread; the units
// share nothing between instances (canBeInstantiatedOnlyOncePerProcess = false).
unsafe impl Sync for Unit {}
// SAFETY: as above.
unsafe impl Send for Unit {}

impl Unit {
    /// The unit `model` of `built`.
    pub fn load(built: &Built, model: &'static str) -> Unit {
        let unpacked = fmi_master::Unpacked::open(&built.fmu(model)).expect("unpack");
        let xml = std::fs::read_to_string(unpacked.root().join("modelDescription.xml")).unwrap();
        let md = model_description::ModelDescription::from_xml(&xml).unwrap();
        let so = unpacked.root().join(format!("binaries/linux64/{model}.so"));
        // SAFETY: loading our own unit binary (trusted code, as for any FMI importer).
        let lib = unsafe { libloading::Library::new(&so) }.unwrap();
        let f = Fns::resolve(&lib);
        let me = MeFns::resolve(&lib);
        // The unpacked folder goes now: the loaded binary stays mapped, and nothing else in it is
        // read again (these tests pass no resource location). A unit kept in a `static` is never
        // dropped, so a folder kept with it would outlive the test run.
        drop(unpacked);
        let vars = md
            .model_variables
            .iter()
            .map(|v| Var {
                name: v.name.clone(),
                vr: v.value_reference,
                kind: match v.kind {
                    model_description::VariableKind::Real(_) => "Real",
                    model_description::VariableKind::Integer(_)
                    | model_description::VariableKind::Enumeration(_) => "Integer",
                    model_description::VariableKind::Boolean(_) => "Boolean",
                    model_description::VariableKind::String(_) => "String",
                },
                causality: v.causality,
            })
            .collect();
        Unit {
            model,
            f,
            guid: CString::new(md.guid.clone()).unwrap(),
            vars,
            categories: md.log_categories.iter().map(|c| c.name.clone()).collect(),
            model_exchange: md.model_exchange.is_some(),
            event_indicators: md.number_of_event_indicators.unwrap_or(0) as usize,
            me,
            _lib: lib,
        }
    }

    pub fn vr(&self, name: &str) -> Vr {
        self.vars
            .iter()
            .find(|v| v.name == name)
            .unwrap_or_else(|| panic!("{}: no variable {name}", self.model))
            .vr
    }

    pub fn of_kind(&self, kind: &str) -> Vec<Vr> {
        self.vars
            .iter()
            .filter(|v| v.kind == kind)
            .map(|v| v.vr)
            .collect()
    }

    pub fn with_causality(&self, c: model_description::Causality) -> Vec<Vr> {
        self.vars
            .iter()
            .filter(|v| v.causality == c && v.kind == "Real")
            .map(|v| v.vr)
            .collect()
    }

    /// A new instance (panics when the unit refuses).
    pub fn instance(&self, name: &str, logging_on: bool) -> Inst<'_> {
        self.try_instance(name, logging_on).unwrap_or_else(|log| {
            panic!("{}: instantiate failed: {log:?}", self.model);
        })
    }

    pub fn try_instance(&self, name: &str, logging_on: bool) -> Result<Inst<'_>, Vec<Msg>> {
        self.try_instance_as(name, logging_on, CO_SIMULATION)
    }

    /// An instance for `fmu_type` (0 Model Exchange, 1 co-simulation).
    pub fn try_instance_as(
        &self,
        name: &str,
        logging_on: bool,
        fmu_type: c_int,
    ) -> Result<Inst<'_>, Vec<Msg>> {
        let log: Box<Log> = Box::new(Mutex::new(Vec::new()));
        let cb = callbacks(&log);
        let cname = CString::new(name).unwrap();
        // SAFETY: valid strings and callbacks that outlive the instance (owned by `Inst`).
        let c = unsafe {
            (self.f.instantiate)(
                cname.as_ptr(),
                fmu_type,
                self.guid.as_ptr(),
                std::ptr::null(),
                &*cb,
                0,
                logging_on as c_int,
            )
        };
        if c.is_null() {
            return Err(log.into_inner().unwrap());
        }
        Ok(Inst {
            unit: self,
            c,
            log,
            _cb: cb,
        })
    }
}

/// A live instance of a unit with its own log; freed on drop.
pub struct Inst<'u> {
    pub unit: &'u Unit,
    pub c: Comp,
    pub log: Box<Log>,
    _cb: Box<Callbacks>,
}

// SAFETY: an instance may move between threads; calls on it are serialized by `&mut`/ownership.
unsafe impl Send for Inst<'_> {}

impl Inst<'_> {
    pub fn take_log(&self) -> Vec<Msg> {
        std::mem::take(&mut *self.log.lock().unwrap())
    }

    pub fn free(&mut self) {
        if !self.c.is_null() {
            // SAFETY: a live component of this unit, freed once.
            unsafe { (self.unit.f.free_instance)(self.c) };
            self.c = std::ptr::null_mut();
        }
    }

    pub fn setup(&self, start: f64) -> c_int {
        // SAFETY: live component.
        unsafe { (self.unit.f.setup_experiment)(self.c, 0, 0.0, start, 0, 0.0) }
    }

    pub fn enter(&self) -> c_int {
        // SAFETY: live component.
        unsafe { (self.unit.f.enter_initialization_mode)(self.c) }
    }

    pub fn exit(&self) -> c_int {
        // SAFETY: live component.
        unsafe { (self.unit.f.exit_initialization_mode)(self.c) }
    }

    pub fn init(&self) {
        assert_eq!(self.setup(0.0), OK, "{:?}", self.take_log());
        assert_eq!(self.enter(), OK, "{:?}", self.take_log());
        assert_eq!(self.exit(), OK, "{:?}", self.take_log());
    }

    pub fn step(&self, t: f64, h: f64) -> c_int {
        // SAFETY: live component.
        unsafe { (self.unit.f.do_step)(self.c, t, h, 1) }
    }

    pub fn set_reals(&self, vrs: &[Vr], v: &[f64]) -> c_int {
        assert_eq!(vrs.len(), v.len());
        // SAFETY: arrays of vrs.len() elements.
        unsafe { (self.unit.f.set_real)(self.c, vrs.as_ptr(), vrs.len(), v.as_ptr()) }
    }

    pub fn set_int(&self, vr: Vr, v: c_int) -> c_int {
        // SAFETY: one element each.
        unsafe { (self.unit.f.set_integer)(self.c, &vr, 1, &v) }
    }

    pub fn get_reals(&self, vrs: &[Vr], out: &mut [f64]) -> c_int {
        assert_eq!(vrs.len(), out.len());
        // SAFETY: arrays of vrs.len() elements.
        unsafe { (self.unit.f.get_real)(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) }
    }

    pub fn reals(&self, vrs: &[Vr]) -> Vec<f64> {
        let mut out = vec![f64::NAN; vrs.len()];
        assert_eq!(self.get_reals(vrs, &mut out), OK, "{:?}", self.take_log());
        out
    }

    pub fn last_successful_time(&self) -> (c_int, f64) {
        let mut t = f64::NAN;
        // SAFETY: live component, one writable f64.
        let s = unsafe { (self.unit.f.get_real_status)(self.c, 2, &mut t) };
        (s, t)
    }

    /// fmi2GetFMUstate into a new state.
    pub fn get_state(&self) -> StatePtr {
        let mut p: StatePtr = std::ptr::null_mut();
        // SAFETY: live component, writable pointer.
        assert_eq!(unsafe { (self.unit.f.get_fmu_state)(self.c, &mut p) }, OK);
        p
    }

    pub fn serialize(&self, p: StatePtr) -> Vec<u8> {
        let mut n = 0usize;
        // SAFETY: live component and one of its states.
        assert_eq!(
            unsafe { (self.unit.f.serialized_fmu_state_size)(self.c, p, &mut n) },
            OK
        );
        let mut buf = vec![0u8; n];
        // SAFETY: buffer of n bytes.
        assert_eq!(
            unsafe { (self.unit.f.serialize_fmu_state)(self.c, p, buf.as_mut_ptr().cast(), n) },
            OK
        );
        buf
    }

    /// fmi2DeSerializeFMUstate: the status and the new state (NULL on failure).
    pub fn deserialize(&self, bytes: &[u8]) -> (c_int, StatePtr) {
        let mut p: StatePtr = std::ptr::null_mut();
        // SAFETY: `bytes` holds bytes.len() bytes; p is writable.
        let s = unsafe {
            (self.unit.f.de_serialize_fmu_state)(self.c, bytes.as_ptr().cast(), bytes.len(), &mut p)
        };
        (s, p)
    }

    pub fn set_state(&self, p: StatePtr) -> c_int {
        // SAFETY: live component; the runtime looks the pointer up among its states.
        unsafe { (self.unit.f.set_fmu_state)(self.c, p) }
    }

    pub fn free_state(&self, mut p: StatePtr) -> c_int {
        // SAFETY: live component; readable/writable pointer variable.
        unsafe { (self.unit.f.free_fmu_state)(self.c, &mut p) }
    }
}

impl Drop for Inst<'_> {
    fn drop(&mut self) {
        self.free();
    }
}

/// The outputs of a unit (Real outputs, in value-reference order).
pub fn outputs(u: &Unit) -> Vec<Vr> {
    u.with_causality(model_description::Causality::Output)
}

/// A deterministic reference run: defaults, `steps` steps of 1 ms with inputs driven by a
/// fixed pattern; every output of every communication point, as bit patterns.
pub fn reference_run(u: &Unit, params: &[(&str, f64)], steps: usize) -> Vec<u64> {
    let inst = u.instance("reference", false);
    for (name, v) in params {
        assert_eq!(
            inst.set_reals(&[u.vr(name)], &[*v]),
            OK,
            "{name}: {:?}",
            inst.take_log()
        );
    }
    inst.init();
    let inputs = u.with_causality(model_description::Causality::Input);
    let outs = outputs(u);
    let mut trace = Vec::new();
    let h = 1e-3;
    let mut y = vec![0.0; outs.len()];
    for k in 0..steps {
        let t = k as f64 * h;
        let u_in: Vec<f64> = inputs
            .iter()
            .enumerate()
            .map(|(i, _)| 0.1 * ((i + 1) as f64 * t * 3.0).sin())
            .collect();
        assert_eq!(inst.set_reals(&inputs, &u_in), OK, "{:?}", inst.take_log());
        assert_eq!(inst.get_reals(&outs, &mut y), OK);
        trace.extend(y.iter().map(|x| x.to_bits()));
        assert_eq!(inst.step(t, h), OK, "{:?}", inst.take_log());
    }
    assert_eq!(inst.get_reals(&outs, &mut y), OK);
    trace.extend(y.iter().map(|x| x.to_bits()));
    trace
}

/// Rewrites the trailing CRC-32 of an envelope.
pub fn reseal(b: &mut [u8]) {
    let n = b.len();
    let crc = crc32(&b[..n - 4]);
    b[n - 4..].copy_from_slice(&crc.to_le_bytes());
}

pub fn crc32(data: &[u8]) -> u32 {
    let mut crc = 0xFFFF_FFFFu32;
    for &byte in data {
        crc ^= byte as u32;
        for _ in 0..8 {
            crc = if crc & 1 != 0 {
                (crc >> 1) ^ 0xEDB8_8320
            } else {
                crc >> 1
            };
        }
    }
    !crc
}
