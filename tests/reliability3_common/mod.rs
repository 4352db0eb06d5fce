//! Raw C-ABI access to the built FMI 3.0 units for their reliability tests: each `.fmu` of
//! `target/fmu3` is unpacked (by the master's archive layer), its binary dlopened, and the
//! `fmi3*` functions the tests call resolved with the signatures of the FMI 3.0 headers, so a
//! test can pass what no safe wrapper would. The logMessage callback records every message in
//! the `Log` its instanceEnvironment points to.
#![allow(dead_code)]

use std::ffi::{CStr, CString, c_char, c_int, c_void};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

pub type Inst = *mut c_void;
pub type Vr = u32;

pub const OK: c_int = 0;
pub const DISCARD: c_int = 2;
pub const ERROR: c_int = 3;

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

/// The `fmi3LogMessageCallback` of the tests: `env` is a `&Log`.
pub extern "C" fn log_message(
    env: *mut c_void,
    status: c_int,
    category: *const c_char,
    message: *const c_char,
) {
    if env.is_null() {
        return;
    }
    // SAFETY: every instance of these tests is made with a `&Log` as its environment, which
    // outlives it.
    let log = unsafe { &*(env as *const Log) };
    log.lock().unwrap().push(Msg {
        status,
        category: lossy(category),
        text: lossy(message),
    });
}

type LogFn = Option<extern "C" fn(*mut c_void, c_int, *const c_char, *const c_char)>;

/// Declares the struct of resolved functions: `name: fn(args) -> ret;`.
macro_rules! functions {
    ($($name:ident: fn($($arg:ty),*) -> $ret:ty;)*) => {
        #[allow(non_snake_case)]
        pub struct Api {
            $(pub $name: unsafe extern "C" fn($($arg),*) -> $ret,)*
        }

        impl Api {
            fn resolve(lib: &libloading::Library) -> Result<Api, String> {
                Ok(Api {
                    $($name: {
                        // SAFETY: the symbol has the FMI 3.0 header's signature, declared here.
                        let f: libloading::Symbol<unsafe extern "C" fn($($arg),*) -> $ret> =
                            unsafe { lib.get(concat!(stringify!($name), "\0").as_bytes()) }
                                .map_err(|e| format!("{}: {e}", stringify!($name)))?;
                        *f
                    },)*
                })
            }
        }
    };
}

functions! {
    fmi3InstantiateCoSimulation: fn(*const c_char, *const c_char, *const c_char, u8, u8, u8, u8,
        *const Vr, usize, *mut c_void, LogFn, *const c_void) -> Inst;
    fmi3InstantiateModelExchange: fn(*const c_char, *const c_char, *const c_char, u8, u8,
        *mut c_void, LogFn) -> Inst;
    fmi3InstantiateScheduledExecution: fn(*const c_char, *const c_char, *const c_char, u8, u8,
        *mut c_void, LogFn, *const c_void, *const c_void, *const c_void) -> Inst;
    fmi3FreeInstance: fn(Inst) -> ();
    fmi3EnterInitializationMode: fn(Inst, u8, f64, f64, u8, f64) -> c_int;
    fmi3ExitInitializationMode: fn(Inst) -> c_int;
    fmi3EnterEventMode: fn(Inst) -> c_int;
    fmi3EnterStepMode: fn(Inst) -> c_int;
    fmi3EnterContinuousTimeMode: fn(Inst) -> c_int;
    fmi3EnterConfigurationMode: fn(Inst) -> c_int;
    fmi3Terminate: fn(Inst) -> c_int;
    fmi3Reset: fn(Inst) -> c_int;
    fmi3GetFloat64: fn(Inst, *const Vr, usize, *mut f64, usize) -> c_int;
    fmi3SetFloat64: fn(Inst, *const Vr, usize, *const f64, usize) -> c_int;
    fmi3GetInt32: fn(Inst, *const Vr, usize, *mut i32, usize) -> c_int;
    fmi3GetInt64: fn(Inst, *const Vr, usize, *mut i64, usize) -> c_int;
    fmi3SetInt64: fn(Inst, *const Vr, usize, *const i64, usize) -> c_int;
    fmi3GetInt8: fn(Inst, *const Vr, usize, *mut i8, usize) -> c_int;
    fmi3GetBoolean: fn(Inst, *const Vr, usize, *mut u8, usize) -> c_int;
    fmi3SetBoolean: fn(Inst, *const Vr, usize, *const u8, usize) -> c_int;
    fmi3GetClock: fn(Inst, *const Vr, usize, *mut u8) -> c_int;
    fmi3GetBinary: fn(Inst, *const Vr, usize, *mut usize, *mut *const u8, usize) -> c_int;
    fmi3GetNumberOfVariableDependencies: fn(Inst, Vr, *mut usize) -> c_int;
    fmi3GetOutputDerivatives: fn(Inst, *const Vr, usize, *const i32, *mut f64, usize) -> c_int;
    fmi3EvaluateDiscreteStates: fn(Inst) -> c_int;
    fmi3ActivateModelPartition: fn(Inst, Vr, f64) -> c_int;
    fmi3DoStep: fn(Inst, f64, f64, u8, *mut u8, *mut u8, *mut u8, *mut f64) -> c_int;
    fmi3GetFMUState: fn(Inst, *mut *mut c_void) -> c_int;
    fmi3SetFMUState: fn(Inst, *mut c_void) -> c_int;
    fmi3FreeFMUState: fn(Inst, *mut *mut c_void) -> c_int;
    fmi3SerializedFMUStateSize: fn(Inst, *mut c_void, *mut usize) -> c_int;
    fmi3SerializeFMUState: fn(Inst, *mut c_void, *mut u8, usize) -> c_int;
    fmi3DeserializeFMUState: fn(Inst, *const u8, usize, *mut *mut c_void) -> c_int;
    fmi3GetDirectionalDerivative: fn(Inst, *const Vr, usize, *const Vr, usize, *const f64, usize,
        *mut f64, usize) -> c_int;
    fmi3GetAdjointDerivative: fn(Inst, *const Vr, usize, *const Vr, usize, *const f64, usize,
        *mut f64, usize) -> c_int;
    fmi3UpdateDiscreteStates: fn(Inst, *mut u8, *mut u8, *mut u8, *mut u8, *mut u8, *mut f64)
        -> c_int;
    fmi3SetTime: fn(Inst, f64) -> c_int;
    fmi3SetContinuousStates: fn(Inst, *const f64, usize) -> c_int;
    fmi3GetContinuousStates: fn(Inst, *mut f64, usize) -> c_int;
    fmi3GetContinuousStateDerivatives: fn(Inst, *mut f64, usize) -> c_int;
    fmi3GetEventIndicators: fn(Inst, *mut f64, usize) -> c_int;
    fmi3GetNumberOfEventIndicators: fn(Inst, *mut usize) -> c_int;
    fmi3GetNumberOfContinuousStates: fn(Inst, *mut usize) -> c_int;
    fmi3CompletedIntegratorStep: fn(Inst, u8, *mut u8, *mut u8) -> c_int;
}

/// One built FMI 3.0 unit, unpacked and loaded.
pub struct Unit {
    pub id: String,
    pub api: Api,
    pub token: CString,
    pub resources: CString,
    pub description: model_description::fmi3::ModelDescription,
    // The library before the files it was loaded from: fields drop in order.
    _lib: libloading::Library,
    _dir: fmi_master::Unpacked,
}

impl Unit {
    /// Unpacks `fmu` and loads its binary.
    pub fn load(fmu: &Path) -> Unit {
        let dir =
            fmi_master::Unpacked::open(fmu).unwrap_or_else(|e| panic!("{}: {e}", fmu.display()));
        let xml = std::fs::read_to_string(dir.root().join("modelDescription.xml")).unwrap();
        let description = model_description::fmi3::ModelDescription::from_xml(&xml).unwrap();
        let id = description.model_identifier().unwrap().to_owned();
        let so: PathBuf = dir.root().join(format!("binaries/x86_64-linux/{id}.so"));
        // SAFETY: the unit's own binary, loaded once per Unit.
        let lib = unsafe { libloading::Library::new(&so) }.unwrap();
        let api = Api::resolve(&lib).unwrap();
        let resources = format!("{}/", dir.resources().display());
        Unit {
            token: CString::new(description.instantiation_token.clone()).unwrap(),
            resources: CString::new(resources).unwrap(),
            description,
            id,
            api,
            _lib: lib,
            _dir: dir,
        }
    }

    /// The value reference of the variable `name`.
    pub fn vr(&self, name: &str) -> Vr {
        self.description
            .variable(name)
            .unwrap_or_else(|| panic!("{} has no variable {name}", self.id))
            .value_reference
    }

    /// A co-simulation instance logging into `log`.
    pub fn cs(&self, log: &Log) -> Inst {
        let name = CString::new(self.id.clone()).unwrap();
        // SAFETY: valid strings, the test's callback, `log` outliving the instance.
        let i = unsafe {
            (self.api.fmi3InstantiateCoSimulation)(
                name.as_ptr(),
                self.token.as_ptr(),
                self.resources.as_ptr(),
                0,
                0,
                0,
                0,
                std::ptr::null(),
                0,
                log as *const Log as *mut c_void,
                Some(log_message),
                std::ptr::null(),
            )
        };
        assert!(!i.is_null(), "{}: instantiation failed: {:?}", self.id, log);
        i
    }

    /// A co-simulation instance, initialized at t = 0 (stop time `stop`).
    pub fn running(&self, log: &Log, stop: f64) -> Inst {
        let i = self.cs(log);
        // SAFETY: a live instance.
        unsafe {
            assert_eq!(
                (self.api.fmi3EnterInitializationMode)(i, 0, 0.0, 0.0, 1, stop),
                OK
            );
            assert_eq!((self.api.fmi3ExitInitializationMode)(i), OK);
        }
        i
    }

    /// One communication step; the status and (terminateSimulation, lastSuccessfulTime).
    pub fn step(&self, i: Inst, t: f64, h: f64) -> (c_int, bool, f64) {
        let (mut event, mut terminate, mut early, mut last) = (0u8, 0u8, 0u8, f64::NAN);
        // SAFETY: a live instance; every out pointer writable.
        let s = unsafe {
            (self.api.fmi3DoStep)(
                i,
                t,
                h,
                0,
                &mut event,
                &mut terminate,
                &mut early,
                &mut last,
            )
        };
        assert_eq!(
            (event, early),
            (0, 0),
            "{}: no events, no early return",
            self.id
        );
        (s, terminate != 0, last)
    }

    /// The Float64 values of `vrs` (`n` elements in all).
    pub fn floats(&self, i: Inst, vrs: &[Vr], n: usize) -> Vec<f64> {
        let mut out = vec![f64::NAN; n];
        // SAFETY: a live instance; arrays of the counts given.
        let s =
            unsafe { (self.api.fmi3GetFloat64)(i, vrs.as_ptr(), vrs.len(), out.as_mut_ptr(), n) };
        assert_eq!(s, OK, "{}: fmi3GetFloat64", self.id);
        out
    }

    pub fn free(&self, i: Inst) {
        // SAFETY: a live instance, not used afterwards.
        unsafe { (self.api.fmi3FreeInstance)(i) };
    }
}

/// The built FMI 3.0 units, loaded; `None` after the skip (a failure under the test command).
pub fn units() -> Option<Vec<Unit>> {
    let built = testkit::built_units3()?;
    Some(
        built
            .units()
            .iter()
            .map(|id| Unit::load(&built.fmu(id)))
            .collect(),
    )
}

/// One built FMI 3.0 unit, loaded; `None` after the skip.
pub fn unit(id: &'static str) -> Option<Unit> {
    let built = testkit::built_fmus3(&[id])?;
    Some(Unit::load(&built.fmu(id)))
}

/// Whether a message of `log` says `what`.
pub fn logged(log: &Log, what: &str) -> bool {
    log.lock().unwrap().iter().any(|m| m.text.contains(what))
}
