//! The toy model and the harness shared by the runtime's integration tests.
//!
//! The logger: Rust cannot define a C-variadic function, so the test logger is a plain
//! `extern "C" fn(env, name, status, category, fmt, arg)` transmuted to the variadic
//! `fmi2CallbackLogger` type. That is valid where variadic and fixed arguments of pointer and
//! integer type are passed alike, in the same registers in the same order: the System V
//! x86-64 ABI (the caller also sets %al, which a non-variadic callee ignores) and the Linux
//! AArch64 ABI. The runtime always calls the logger with exactly one variadic argument (the
//! `char*` for `"%s"`), which the sixth parameter receives. The tests are compiled only there.
#![allow(dead_code)]

use fmi_runtime::c_types::*;
use fmi_runtime::{
    Causality, CoSimModel, EnumItem, EnumType, Place, StepOutcome, VarType, Variability, Variable,
};
use serde::{Deserialize, Serialize};
use std::ffi::{CStr, CString, c_char, c_void};
use std::sync::Mutex;

// ---- the toy: a discrete integrator x' = gain * u, output y = x + gain * u ----

pub const X0: u32 = 0;
pub const GAIN: u32 = 1;
pub const U: u32 = 2;
pub const Y: u32 = 3;
pub const X: u32 = 4;
pub const STEPS: u32 = 5;
pub const MODE: u32 = 6;
pub const ENABLED: u32 = 7;
pub const LABEL: u32 = 8;
pub const EXPLODE: u32 = 9;
pub const DISCARD: u32 = 10;
pub const LIMIT: u32 = 11;
pub const RESOURCES: u32 = 12;

/// The label that makes the toy's calculation panic.
pub const PANIC_IN_CALCULATE: &str = "panic in calculate";

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Toy {
    pub x0: f64,
    pub gain: f64,
    pub u: f64,
    pub x: f64,
    pub y: f64,
    pub steps: i32,
    pub mode: i32,
    pub enabled: bool,
    pub label: String,
    pub explode: bool,
    pub discard: bool,
    pub limit: i32,
    pub resources: String,
    /// The time the runtime passed to the last `calculate`.
    pub calculated_at: f64,
}

static MODES: [EnumItem; 2] = [
    EnumItem::new(1, "slow", "slow mode"),
    EnumItem::new(2, "fast", "fast mode"),
];

fn var(
    name: &str,
    causality: Causality,
    variability: Variability,
    var_type: VarType,
    place: Place<Toy>,
) -> Variable<Toy> {
    Variable {
        name: name.into(),
        description: format!("toy variable {name}"),
        template: format!("toy variable {name}"),
        causality,
        variability,
        var_type,
        index: 0,
        place,
        family: 0,
        depends_on: if name == "y" {
            vec!["u".into()]
        } else {
            vec![]
        },
        initial_depends_on: None,
    }
}

fn real(read: fn(&Toy) -> &f64, write: Option<fn(&mut Toy) -> &mut f64>) -> Place<Toy> {
    Place::Real { read, write }
}

fn int(read: fn(&Toy, usize) -> i32, write: Option<fn(&mut Toy, usize, i32)>) -> Place<Toy> {
    Place::Integer { read, write }
}

fn boolean(read: fn(&Toy, usize) -> bool, write: fn(&mut Toy, usize, bool)) -> Place<Toy> {
    Place::Boolean {
        read,
        write: Some(write),
    }
}

impl CoSimModel for Toy {
    const MODEL_IDENTIFIER: &'static str = "Toy";
    const DESCRIPTION: &'static str = "A discrete integrator for the runtime's tests";

    fn variables() -> Vec<Variable<Self>> {
        use Causality as C;
        use Variability as V;
        let mut rows = vec![
            var(
                "x0",
                C::Parameter,
                V::Fixed,
                VarType::real(),
                real(|m| &m.x0, Some(|m| &mut m.x0)),
            ),
            var(
                "gain",
                C::Parameter,
                V::Tunable,
                VarType::real(),
                real(|m| &m.gain, Some(|m| &mut m.gain)),
            ),
            var(
                "u",
                C::Input,
                V::Continuous,
                VarType::real(),
                real(|m| &m.u, Some(|m| &mut m.u)),
            ),
            var(
                "y",
                C::Output,
                V::Continuous,
                VarType::real(),
                real(|m| &m.y, None),
            ),
            var(
                "x",
                C::Output,
                V::Continuous,
                VarType::real(),
                real(|m| &m.x, None),
            ),
            var(
                "steps",
                C::Output,
                V::Discrete,
                VarType::Integer {
                    min: None,
                    max: None,
                },
                int(|m, _| m.steps, None),
            ),
            var(
                "mode",
                C::Parameter,
                V::Fixed,
                VarType::Enumeration {
                    declared_type: "Mode",
                },
                int(|m, _| m.mode, Some(|m, _, v| m.mode = v)),
            ),
            var(
                "enabled",
                C::Parameter,
                V::Tunable,
                VarType::Boolean,
                boolean(|m, _| m.enabled, |m, _, v| m.enabled = v),
            ),
            var(
                "label",
                C::Parameter,
                V::Fixed,
                VarType::String,
                Place::String {
                    read: |m| &m.label,
                    write: Some(|m| &mut m.label),
                },
            ),
            var(
                "explode",
                C::Parameter,
                V::Tunable,
                VarType::Boolean,
                boolean(|m, _| m.explode, |m, _, v| m.explode = v),
            ),
            var(
                "discard",
                C::Parameter,
                V::Tunable,
                VarType::Boolean,
                boolean(|m, _| m.discard, |m, _, v| m.discard = v),
            ),
            var(
                "limit",
                C::Parameter,
                V::Fixed,
                VarType::Integer {
                    min: Some(0),
                    max: Some(100),
                },
                int(|m, _| m.limit, Some(|m, _, v| m.limit = v)),
            ),
            var(
                "resources",
                C::Output,
                V::Discrete,
                VarType::String,
                Place::String {
                    read: |m| &m.resources,
                    write: None,
                },
            ),
        ];
        for (family, row) in rows.iter_mut().enumerate() {
            row.family = family as u32;
        }
        rows
    }

    fn enum_types() -> Vec<EnumType> {
        vec![EnumType {
            name: "Mode",
            description: "speed",
            items: &MODES,
        }]
    }

    fn new(resources: Option<&std::path::Path>) -> Self {
        Toy {
            x0: 1.0,
            gain: 2.0,
            u: 0.0,
            x: 0.0,
            y: 0.0,
            steps: 0,
            mode: 1,
            enabled: true,
            label: "toy".into(),
            explode: false,
            discard: false,
            limit: 10,
            resources: resources.map_or(String::new(), |p| p.display().to_string()),
            calculated_at: f64::NAN,
        }
    }

    fn exit_initialization(&mut self, _start_time: f64) -> Result<(), String> {
        if self.label == "bad" || self.label.contains("%n") {
            return Err(format!(
                "label {:?} is refused at initialization",
                self.label
            ));
        }
        self.x = self.x0;
        Ok(())
    }

    /// A gain change during the run is refused outside [-10, 10] (and undone by the runtime).
    fn tuned(&mut self) -> Result<(), String> {
        if self.gain.abs() > 10.0 {
            return Err(format!("gain {} is outside [-10, 10]", self.gain));
        }
        Ok(())
    }

    fn calculate(&mut self, t: f64) {
        if self.label == PANIC_IN_CALCULATE {
            panic!("toy calculation exploded");
        }
        self.y = self.x + self.gain * self.u;
        self.calculated_at = t;
    }

    fn do_step(&mut self, t: f64, h: f64) -> Result<StepOutcome, String> {
        if self.explode {
            panic!("toy exploded at t = {t}");
        }
        if self.discard {
            return Ok(StepOutcome::Discard("the toy discards as asked".into()));
        }
        self.x += h * self.gain * self.u;
        self.steps += 1;
        Ok(StepOutcome::Ok)
    }
}

// ---- the logger ----

#[derive(Clone, Debug)]
pub struct Entry {
    pub instance: String,
    pub status: fmi2Status,
    pub category: String,
    pub format: String,
    pub message: String,
}

#[derive(Default)]
pub struct Log(pub Mutex<Vec<Entry>>);

fn text(p: *const c_char) -> String {
    if p.is_null() {
        return "<NULL>".into();
    }
    // SAFETY: the runtime passes NUL-terminated strings valid during the call.
    unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
}

extern "C" fn fixed_logger(
    env: fmi2ComponentEnvironment,
    instance: fmi2String,
    status: fmi2Status,
    category: fmi2String,
    format: fmi2String,
    arg: *const c_char,
) {
    // SAFETY: env is the &Log the harness put in componentEnvironment; it outlives the instance.
    let log = unsafe { &*(env as *const Log) };
    let format = text(format);
    // Only "%s" has a string argument to read; anything else would be a runtime bug, recorded.
    let message = if format == "%s" {
        text(arg)
    } else {
        String::new()
    };
    log.0.lock().unwrap().push(Entry {
        instance: text(instance),
        status,
        category: text(category),
        format,
        message,
    });
}

type FixedLogger = extern "C" fn(
    fmi2ComponentEnvironment,
    fmi2String,
    fmi2Status,
    fmi2String,
    fmi2String,
    *const c_char,
);

pub fn logger() -> fmi2CallbackLogger {
    let f: FixedLogger = fixed_logger;
    // SAFETY: both are function pointers of the same size; calling the variadic type with one
    // `char*` variadic argument reaches `fixed_logger` correctly on the ABIs this file is
    // compiled for (see the module documentation).
    Some(unsafe {
        std::mem::transmute::<
            FixedLogger,
            unsafe extern "C" fn(
                fmi2ComponentEnvironment,
                fmi2String,
                fmi2Status,
                fmi2String,
                fmi2String,
                ...
            ),
        >(f)
    })
}

// ---- the harness ----

/// The callbacks and the log of one instance, at stable addresses.
pub struct Env {
    pub log: Box<Log>,
    pub callbacks: Box<fmi2CallbackFunctions>,
}

impl Env {
    pub fn new() -> Self {
        let log = Box::new(Log::default());
        let callbacks = Box::new(fmi2CallbackFunctions {
            logger: logger(),
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: &*log as *const Log as *mut c_void,
        });
        Env { log, callbacks }
    }

    pub fn entries(&self) -> Vec<Entry> {
        self.log.0.lock().unwrap().clone()
    }

    pub fn last(&self) -> Option<Entry> {
        self.log.0.lock().unwrap().last().cloned()
    }

    pub fn clear(&self) {
        self.log.0.lock().unwrap().clear();
    }
}

impl Default for Env {
    fn default() -> Self {
        Self::new()
    }
}

pub fn guid() -> CString {
    CString::new(fmi_runtime::describe::guid::<Toy>()).unwrap()
}

pub fn cstring(s: &str) -> CString {
    CString::new(s).unwrap()
}
