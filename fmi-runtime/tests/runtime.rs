//! The runtime through its C signatures: `export_fmu!(Toy)` emits the `fmi2*` functions into
//! this test binary, and the tests call them as a master would.
#![cfg(all(
    unix,
    any(target_arch = "x86_64", target_arch = "aarch64"),
    not(target_vendor = "apple")
))]

mod common;

use common::*;
use fmi_runtime::c_types::*;
use fmi_runtime::envelope::FORMAT_VERSION;
use fmi_runtime::state::State;
use std::ffi::{CStr, c_char};
use std::ptr::{null, null_mut};

fmi_runtime::export_fmu!(common::Toy);

struct Fmu {
    c: fmi2Component,
    env: Env,
}

impl Fmu {
    fn with(name: &str, location: Option<&str>, logging_on: bool) -> Fmu {
        let env = Env::new();
        let name = cstring(name);
        let location = location.map(cstring);
        let guid = guid();
        // SAFETY: every pointer is valid for the call; the callbacks outlive the instance.
        let c = unsafe {
            fmi2Instantiate(
                name.as_ptr(),
                fmi2CoSimulation,
                guid.as_ptr(),
                location.as_ref().map_or(null(), |l| l.as_ptr()),
                &*env.callbacks,
                fmi2False,
                logging_on as fmi2Boolean,
            )
        };
        assert!(!c.is_null(), "instantiate failed: {:?}", env.entries());
        Fmu { c, env }
    }

    fn new() -> Fmu {
        Fmu::with("toy", None, false)
    }

    fn state(&self) -> State {
        // SAFETY: a live instance of Toy.
        unsafe { fmi_runtime::ffi::state::<Toy>(self.c) }.unwrap()
    }

    fn last_error(&self) -> String {
        // SAFETY: a live instance of Toy.
        unsafe { fmi_runtime::ffi::last_error::<Toy>(self.c) }.unwrap_or_default()
    }

    fn set_r(&self, vr: u32, v: f64) -> fmi2Status {
        // SAFETY: one value reference, one value.
        unsafe { fmi2SetReal(self.c, &vr, 1, &v) }
    }

    fn set_i(&self, vr: u32, v: i32) -> fmi2Status {
        // SAFETY: one value reference, one value.
        unsafe { fmi2SetInteger(self.c, &vr, 1, &v) }
    }

    fn set_b(&self, vr: u32, v: bool) -> fmi2Status {
        let v = v as fmi2Boolean;
        // SAFETY: one value reference, one value.
        unsafe { fmi2SetBoolean(self.c, &vr, 1, &v) }
    }

    fn set_s(&self, vr: u32, v: &str) -> fmi2Status {
        let s = cstring(v);
        let p = s.as_ptr();
        // SAFETY: one value reference, one string.
        unsafe { fmi2SetString(self.c, &vr, 1, &p) }
    }

    fn try_r(&self, vr: u32) -> (fmi2Status, f64) {
        let mut v = f64::NAN;
        // SAFETY: one value reference, room for one value.
        let s = unsafe { fmi2GetReal(self.c, &vr, 1, &mut v) };
        (s, v)
    }

    fn r(&self, vr: u32) -> f64 {
        let (s, v) = self.try_r(vr);
        assert_eq!(s, fmi2OK, "{}", self.last_error());
        v
    }

    fn i(&self, vr: u32) -> i32 {
        let mut v = 0;
        // SAFETY: one value reference, room for one value.
        assert_eq!(unsafe { fmi2GetInteger(self.c, &vr, 1, &mut v) }, fmi2OK);
        v
    }

    fn s(&self, vr: u32) -> String {
        let mut p: fmi2String = null();
        // SAFETY: one value reference, room for one pointer.
        assert_eq!(unsafe { fmi2GetString(self.c, &vr, 1, &mut p) }, fmi2OK);
        // SAFETY: valid until the next fmi2GetString.
        unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
    }

    fn setup(&self, stop: Option<f64>) -> fmi2Status {
        // SAFETY: a live instance.
        unsafe {
            fmi2SetupExperiment(
                self.c,
                fmi2False,
                0.0,
                0.0,
                stop.is_some() as fmi2Boolean,
                stop.unwrap_or(0.0),
            )
        }
    }

    fn enter(&self) -> fmi2Status {
        // SAFETY: a live instance.
        unsafe { fmi2EnterInitializationMode(self.c) }
    }

    fn exit(&self) -> fmi2Status {
        // SAFETY: a live instance.
        unsafe { fmi2ExitInitializationMode(self.c) }
    }

    fn init(&self) {
        assert_eq!(self.setup(None), fmi2OK);
        assert_eq!(self.enter(), fmi2OK);
        assert_eq!(self.exit(), fmi2OK, "{}", self.last_error());
        assert_eq!(self.state(), State::StepComplete);
    }

    fn step(&self, t: f64, h: f64) -> fmi2Status {
        // SAFETY: a live instance.
        unsafe { fmi2DoStep(self.c, t, h, fmi2True) }
    }

    fn get_state(&self) -> fmi2FMUstate {
        let mut s: fmi2FMUstate = null_mut();
        // SAFETY: a live instance, a writable pointer.
        assert_eq!(unsafe { fmi2GetFMUstate(self.c, &mut s) }, fmi2OK);
        s
    }

    fn serialize(&self, s: fmi2FMUstate) -> Vec<u8> {
        let mut n = 0usize;
        // SAFETY: a live instance and state, writable size.
        assert_eq!(
            unsafe { fmi2SerializedFMUstateSize(self.c, s, &mut n) },
            fmi2OK
        );
        let mut buf = vec![0u8; n];
        // SAFETY: the buffer holds n bytes.
        assert_eq!(
            unsafe { fmi2SerializeFMUstate(self.c, s, buf.as_mut_ptr().cast(), n) },
            fmi2OK
        );
        buf
    }

    fn deserialize(&self, bytes: &[u8]) -> (fmi2Status, fmi2FMUstate) {
        let mut s: fmi2FMUstate = null_mut();
        // SAFETY: the buffer holds bytes.len() bytes.
        let st =
            unsafe { fmi2DeSerializeFMUstate(self.c, bytes.as_ptr().cast(), bytes.len(), &mut s) };
        (st, s)
    }
}

impl Drop for Fmu {
    fn drop(&mut self) {
        // SAFETY: freed once.
        unsafe { fmi2FreeInstance(self.c) };
    }
}

/// Runs `n` steps of `h` from `t` with input u = sin(k), recording y and x bit patterns.
fn run(f: &Fmu, t0: f64, h: f64, n: usize) -> Vec<(u64, u64)> {
    let mut out = Vec::new();
    let mut t = t0;
    for k in 0..n {
        assert_eq!(f.set_r(U, ((k as f64) * 0.37 + t).sin()), fmi2OK);
        assert_eq!(f.step(t, h), fmi2OK, "{}", f.last_error());
        t += h;
        out.push((f.r(Y).to_bits(), f.r(X).to_bits()));
    }
    out
}

#[test]
fn version_and_platform() {
    // SAFETY: static strings.
    unsafe {
        assert_eq!(CStr::from_ptr(fmi2GetVersion()).to_str().unwrap(), "2.0");
        assert_eq!(
            CStr::from_ptr(fmi2GetTypesPlatform()).to_str().unwrap(),
            "default"
        );
    }
}

#[test]
fn full_legal_sequence() {
    let f = Fmu::with("seq", None, true);
    assert_eq!(f.state(), State::Instantiated);
    assert_eq!(f.setup(Some(10.0)), fmi2OK);
    assert_eq!(f.set_r(X0, 2.0), fmi2OK);
    assert_eq!(f.set_r(GAIN, 3.0), fmi2OK);
    assert_eq!(f.set_i(MODE, 2), fmi2OK);
    assert_eq!(f.set_s(LABEL, "hello"), fmi2OK);
    assert_eq!(f.enter(), fmi2OK);
    assert_eq!(f.set_r(U, 1.0), fmi2OK);
    assert_eq!(f.set_i(LIMIT, 100), fmi2OK);
    assert_eq!(f.exit(), fmi2OK);
    assert_eq!(f.state(), State::StepComplete);
    // Direct feedthrough, calculated lazily after the set.
    assert_eq!(f.r(Y), 2.0 + 3.0 * 1.0);
    assert_eq!(f.set_r(U, 0.5), fmi2OK);
    assert_eq!(f.r(Y), 2.0 + 3.0 * 0.5);
    let mut x = 2.0;
    let mut t = 0.0;
    for k in 0..10 {
        let u = k as f64 * 0.1;
        assert_eq!(f.set_r(U, u), fmi2OK);
        assert_eq!(f.step(t, 0.1), fmi2OK);
        x += 0.1 * 3.0 * u;
        t += 0.1;
        assert_eq!(f.r(X), x);
        assert_eq!(f.r(Y), x + 3.0 * u);
    }
    assert_eq!(f.i(STEPS), 10);
    assert_eq!(f.i(MODE), 2);
    assert_eq!(f.s(LABEL), "hello");
    // Tunable parameter during the run.
    assert_eq!(f.set_r(GAIN, -1.0), fmi2OK);
    assert_eq!(f.r(Y), x - 0.9);
    // Status queries.
    let mut last = 0.0;
    // SAFETY: a live instance, writable outputs.
    unsafe {
        assert_eq!(
            fmi2GetRealStatus(f.c, fmi2LastSuccessfulTime, &mut last),
            fmi2OK
        );
        assert!((last - 1.0).abs() < 1e-12);
        let mut st = fmi2Fatal;
        assert_eq!(fmi2GetStatus(f.c, fmi2DoStepStatus, &mut st), fmi2OK);
        assert_eq!(st, fmi2OK);
        let mut b = fmi2True;
        assert_eq!(fmi2GetBooleanStatus(f.c, fmi2Terminated, &mut b), fmi2OK);
        assert_eq!(b, fmi2False);
        let mut p: fmi2String = null();
        assert_eq!(
            fmi2GetStringStatus(f.c, fmi2PendingStatus, &mut p),
            fmi2Discard
        );
        let mut i = 0;
        assert_eq!(
            fmi2GetIntegerStatus(f.c, fmi2DoStepStatus, &mut i),
            fmi2Discard
        );
        assert_eq!(fmi2GetStatus(f.c, fmi2PendingStatus, &mut st), fmi2Discard);
    }
    assert_eq!(
        f.state(),
        State::StepComplete,
        "a Discard query changes no state"
    );
    // SAFETY: a live instance.
    assert_eq!(unsafe { fmi2Terminate(f.c) }, fmi2OK);
    assert_eq!(f.state(), State::Terminated);
    assert_eq!(f.r(X), x, "outputs stay readable after terminate");
    // SAFETY: a live instance.
    assert_eq!(unsafe { fmi2Reset(f.c) }, fmi2OK);
    assert_eq!(f.state(), State::Instantiated);
    f.init();
    assert_eq!(f.r(X0), 1.0, "reset restores the start values");
    assert_eq!(f.r(X), 1.0);
    assert_eq!(f.i(STEPS), 0);
    // Logging was on: calls were traced under logCalls, all as "%s" + text.
    let entries = f.env.entries();
    assert!(
        entries
            .iter()
            .any(|e| e.category == "logCalls" && e.message.starts_with("fmi2DoStep(")),
        "{entries:?}"
    );
    assert!(
        entries
            .iter()
            .all(|e| e.format == "%s" && e.instance == "seq")
    );
    assert!(entries.iter().all(|e| e.status != fmi2Error));
}

#[test]
fn discard_keeps_the_last_good_state() {
    let f = Fmu::new();
    f.init();
    assert_eq!(f.set_r(U, 1.0), fmi2OK);
    assert_eq!(f.step(0.0, 0.5), fmi2OK);
    let x = f.r(X);
    assert_eq!(f.set_b(DISCARD, true), fmi2OK);
    assert_eq!(f.step(0.5, 0.5), fmi2Discard);
    assert_eq!(f.state(), State::StepFailed);
    assert_eq!(f.r(X), x);
    let mut last = 0.0;
    let mut st = fmi2OK;
    // SAFETY: a live instance, writable outputs.
    unsafe {
        assert_eq!(
            fmi2GetRealStatus(f.c, fmi2LastSuccessfulTime, &mut last),
            fmi2OK
        );
        assert_eq!(fmi2GetStatus(f.c, fmi2DoStepStatus, &mut st), fmi2OK);
    }
    assert_eq!(last, 0.5);
    assert_eq!(st, fmi2Discard);
    // Only terminate (or reset, free, FMU states) from StepFailed.
    assert_eq!(f.step(0.5, 0.5), fmi2Error);
    assert!(
        f.last_error()
            .contains("illegal call sequence (state StepFailed)")
    );
}

#[test]
fn debug_logging_is_honoured_and_errors_always_logged() {
    let f = Fmu::with("quiet", None, false);
    f.init();
    assert!(f.env.entries().is_empty(), "{:?}", f.env.entries());
    let cats = [cstring("logCalls")];
    let ptrs: Vec<*const c_char> = cats.iter().map(|c| c.as_ptr()).collect();
    // SAFETY: one category string.
    assert_eq!(
        unsafe { fmi2SetDebugLogging(f.c, fmi2True, 1, ptrs.as_ptr()) },
        fmi2OK
    );
    assert_eq!(f.step(0.0, 0.1), fmi2OK);
    let e = f.env.entries();
    assert!(e.iter().any(|e| e.category == "logCalls"));
    assert!(!e.iter().any(|e| e.category == "logEvents"));
    // All off: nothing but errors.
    // SAFETY: no categories.
    assert_eq!(
        unsafe { fmi2SetDebugLogging(f.c, fmi2False, 0, null()) },
        fmi2OK
    );
    f.env.clear();
    assert_eq!(f.step(0.1, 0.1), fmi2OK);
    assert!(f.env.entries().is_empty());
    assert_eq!(f.step(5.0, 0.1), fmi2Error);
    let last = f.env.last().unwrap();
    assert_eq!(
        (last.status, last.category.as_str()),
        (fmi2Error, "logStatusError")
    );
    // Unknown category.
    let bad = [cstring("logNoSuchThing")];
    let ptrs: Vec<*const c_char> = bad.iter().map(|c| c.as_ptr()).collect();
    // SAFETY: one category string.
    assert_eq!(
        unsafe { fmi2SetDebugLogging(f.c, fmi2True, 1, ptrs.as_ptr()) },
        fmi2Error
    );
    assert!(
        f.last_error()
            .contains("unknown log category \"logNoSuchThing\"")
    );
}

/// Brings a fresh instance into a state.
#[derive(Clone, Copy, Debug)]
enum Pre {
    Instantiated,
    Init,
    Running,
    Terminated,
    Errored,
}

fn prepared(pre: Pre) -> Fmu {
    let f = Fmu::new();
    match pre {
        Pre::Instantiated => {}
        Pre::Init => {
            assert_eq!(f.enter(), fmi2OK);
        }
        Pre::Running => f.init(),
        Pre::Terminated => {
            f.init();
            // SAFETY: a live instance.
            assert_eq!(unsafe { fmi2Terminate(f.c) }, fmi2OK);
        }
        Pre::Errored => {
            f.init();
            assert_eq!(f.step(0.0, -1.0), fmi2Error);
        }
    }
    f.env.clear();
    f
}

type Call = fn(&Fmu) -> fmi2Status;

#[test]
fn illegal_sequences_and_bad_arguments() {
    let cases: Vec<(&str, Pre, Call, fmi2Status, &str)> = vec![
        // ---- state machine ----
        (
            "doStep before init",
            Pre::Instantiated,
            |f| f.step(0.0, 0.1),
            fmi2Error,
            "fmi2DoStep: illegal call sequence (state Instantiated)",
        ),
        (
            "doStep in init mode",
            Pre::Init,
            |f| f.step(0.0, 0.1),
            fmi2Error,
            "fmi2DoStep: illegal call sequence (state InitializationMode)",
        ),
        (
            "exit without enter",
            Pre::Instantiated,
            |f| f.exit(),
            fmi2Error,
            "fmi2ExitInitializationMode: illegal call sequence (state Instantiated)",
        ),
        (
            "enter twice",
            Pre::Running,
            |f| f.enter(),
            fmi2Error,
            "fmi2EnterInitializationMode: illegal call sequence (state StepComplete)",
        ),
        (
            "setup after init",
            Pre::Running,
            |f| f.setup(None),
            fmi2Error,
            "fmi2SetupExperiment: illegal call sequence (state StepComplete)",
        ),
        (
            "get before init",
            Pre::Instantiated,
            |f| f.try_r(Y).0,
            fmi2Error,
            "fmi2GetReal: illegal call sequence (state Instantiated)",
        ),
        // SAFETY (all unsafe calls below): live instances, valid or deliberately NULL pointers
        // with the counts the runtime must check.
        (
            "terminate before init",
            Pre::Instantiated,
            |f| unsafe { fmi2Terminate(f.c) },
            fmi2Error,
            "fmi2Terminate: illegal call sequence (state Instantiated)",
        ),
        (
            "cancelStep",
            Pre::Running,
            |f| unsafe { fmi2CancelStep(f.c) },
            fmi2Error,
            "fmi2CancelStep: illegal call sequence (state StepComplete)",
        ),
        (
            "status before init",
            Pre::Instantiated,
            |f| {
                let mut s = fmi2OK;
                unsafe { fmi2GetStatus(f.c, fmi2DoStepStatus, &mut s) }
            },
            fmi2Error,
            "fmi2GetStatus: illegal call sequence (state Instantiated)",
        ),
        (
            "set after terminate",
            Pre::Terminated,
            |f| f.set_r(U, 1.0),
            fmi2Error,
            "fmi2SetReal: illegal call sequence (state Terminated)",
        ),
        (
            "doStep after terminate",
            Pre::Terminated,
            |f| f.step(0.0, 0.1),
            fmi2Error,
            "fmi2DoStep: illegal call sequence (state Terminated)",
        ),
        (
            "doStep in Error",
            Pre::Errored,
            |f| f.step(0.0, 0.1),
            fmi2Error,
            "fmi2DoStep: illegal call sequence (state Error)",
        ),
        (
            "output derivatives",
            Pre::Running,
            |f| {
                let (vr, o, mut v) = (Y, 1, 0.0);
                unsafe { fmi2GetRealOutputDerivatives(f.c, &vr, 1, &o, &mut v) }
            },
            fmi2Error,
            "fmi2GetRealOutputDerivatives: not supported (maxOutputDerivativeOrder=0)",
        ),
        (
            "input derivatives",
            Pre::Running,
            |f| {
                let (vr, o, v) = (U, 1, 0.0);
                unsafe { fmi2SetRealInputDerivatives(f.c, &vr, 1, &o, &v) }
            },
            fmi2Error,
            "fmi2SetRealInputDerivatives: not supported (canInterpolateInputs=false)",
        ),
        (
            "output derivatives before init",
            Pre::Instantiated,
            |f| {
                let (vr, o, mut v) = (Y, 1, 0.0);
                unsafe { fmi2GetRealOutputDerivatives(f.c, &vr, 1, &o, &mut v) }
            },
            fmi2Error,
            "fmi2GetRealOutputDerivatives: illegal call sequence (state Instantiated)",
        ),
        // ---- NULL pointers ----
        (
            "NULL vr",
            Pre::Running,
            |f| {
                let mut v = 0.0;
                unsafe { fmi2GetReal(f.c, null(), 1, &mut v) }
            },
            fmi2Error,
            "fmi2GetReal: vr is NULL but 1 element(s) were announced",
        ),
        (
            "NULL value",
            Pre::Running,
            |f| {
                let vr = Y;
                unsafe { fmi2GetReal(f.c, &vr, 1, null_mut()) }
            },
            fmi2Error,
            "fmi2GetReal: value is NULL",
        ),
        (
            "NULL set value",
            Pre::Running,
            |f| {
                let vr = U;
                unsafe { fmi2SetReal(f.c, &vr, 1, null()) }
            },
            fmi2Error,
            "fmi2SetReal: value is NULL",
        ),
        (
            "NULL string element",
            Pre::Running,
            |f| {
                let vr = LABEL;
                let p: fmi2String = null();
                unsafe { fmi2SetString(f.c, &vr, 1, &p) }
            },
            fmi2Error,
            "fmi2SetString: value[0] is NULL",
        ),
        (
            "NULL status out",
            Pre::Running,
            |f| unsafe { fmi2GetRealStatus(f.c, fmi2LastSuccessfulTime, null_mut()) },
            fmi2Error,
            "fmi2GetRealStatus: value is NULL",
        ),
        (
            "NULL FMUstate out",
            Pre::Running,
            |f| unsafe { fmi2GetFMUstate(f.c, null_mut()) },
            fmi2Error,
            "fmi2GetFMUstate: FMUstate is NULL",
        ),
        // ---- value references and types ----
        (
            "unknown vr",
            Pre::Running,
            |f| f.try_r(999).0,
            fmi2Error,
            "fmi2GetReal: unknown value reference 999",
        ),
        (
            "unknown vr set",
            Pre::Init,
            |f| f.set_r(13, 1.0),
            fmi2Error,
            "fmi2SetReal: unknown value reference 13",
        ),
        (
            "Integer of a Real",
            Pre::Running,
            |f| {
                let (vr, mut v) = (X0, 0);
                unsafe { fmi2GetInteger(f.c, &vr, 1, &mut v) }
            },
            fmi2Error,
            "variable x0 (vr 0) is of type Real, not Integer",
        ),
        (
            "Real of an Enumeration",
            Pre::Init,
            |f| f.set_r(MODE, 1.0),
            fmi2Error,
            "variable mode (vr 6) is of type Enumeration, not Real",
        ),
        (
            "Boolean as Integer",
            Pre::Init,
            |f| f.set_i(ENABLED, 1),
            fmi2Error,
            "variable enabled (vr 7) is of type Boolean, not Integer",
        ),
        // ---- permissions and values ----
        (
            "fixed parameter after init",
            Pre::Running,
            |f| f.set_r(X0, 5.0),
            fmi2Error,
            "variable x0 (vr 0) is a Fixed parameter and cannot be set after initialization",
        ),
        (
            "fixed enum after init",
            Pre::Running,
            |f| f.set_i(MODE, 2),
            fmi2Error,
            "variable mode (vr 6) is a Fixed parameter",
        ),
        (
            "output set",
            Pre::Init,
            |f| f.set_r(Y, 1.0),
            fmi2Error,
            "variable y (vr 3) has causality Output and cannot be set",
        ),
        (
            "NaN input",
            Pre::Running,
            |f| f.set_r(U, f64::NAN),
            fmi2Error,
            "variable u (vr 2): value NaN is not finite",
        ),
        (
            "infinite parameter",
            Pre::Instantiated,
            |f| f.set_r(GAIN, f64::INFINITY),
            fmi2Error,
            "variable gain (vr 1): value inf is not finite",
        ),
        (
            "setter refuses",
            Pre::Running,
            |f| f.set_r(GAIN, 100.0),
            fmi2Error,
            "fmi2SetReal: the parameters are refused: gain 100 is outside [-10, 10]; nothing changed",
        ),
        (
            "enum item",
            Pre::Init,
            |f| f.set_i(MODE, 7),
            fmi2Error,
            "7 is not an item of Mode; allowed: 1 (slow), 2 (fast)",
        ),
        (
            "integer range",
            Pre::Instantiated,
            |f| f.set_i(LIMIT, 101),
            fmi2Error,
            "variable limit (vr 11): value 101 is out of range: must be an integer in 0..=100",
        ),
        // ---- stepping ----
        (
            "h = 0",
            Pre::Running,
            |f| f.step(0.0, 0.0),
            fmi2Error,
            "fmi2DoStep: communicationStepSize 0 is not a positive finite number",
        ),
        (
            "h < 0",
            Pre::Running,
            |f| f.step(0.0, -0.1),
            fmi2Error,
            "communicationStepSize -0.1 is not a positive finite number",
        ),
        (
            "h NaN",
            Pre::Running,
            |f| f.step(0.0, f64::NAN),
            fmi2Error,
            "communicationStepSize NaN is not a positive finite number",
        ),
        (
            "t NaN",
            Pre::Running,
            |f| f.step(f64::NAN, 0.1),
            fmi2Error,
            "currentCommunicationPoint NaN is not finite",
        ),
        (
            "skipped point",
            Pre::Running,
            |f| {
                assert_eq!(f.step(0.0, 0.1), fmi2OK);
                f.step(0.2, 0.1)
            },
            fmi2Error,
            "currentCommunicationPoint 0.2 is not the end of the previous step (0.1)",
        ),
        (
            "repeated point",
            Pre::Running,
            |f| {
                assert_eq!(f.step(0.0, 0.1), fmi2OK);
                f.step(0.0, 0.1)
            },
            fmi2Error,
            "currentCommunicationPoint 0 is not the end of the previous step (0.1)",
        ),
        (
            "past stopTime",
            Pre::Instantiated,
            |f| {
                assert_eq!(f.setup(Some(0.15)), fmi2OK);
                f.enter();
                f.exit();
                assert_eq!(f.step(0.0, 0.1), fmi2OK);
                f.step(0.1, 0.1)
            },
            fmi2Error,
            "a step from 0.1 by 0.1 ends after stopTime 0.15",
        ),
        (
            "exit refuses",
            Pre::Init,
            |f| {
                assert_eq!(f.set_s(LABEL, "bad"), fmi2OK);
                f.exit()
            },
            fmi2Error,
            "fmi2ExitInitializationMode: label \"bad\" is refused at initialization",
        ),
        (
            "stop before start",
            Pre::Instantiated,
            |f| unsafe { fmi2SetupExperiment(f.c, fmi2False, 0.0, 1.0, fmi2True, 0.5) },
            fmi2Error,
            "stopTime 0.5 is not a time after startTime 1",
        ),
        // ---- FMU states ----
        (
            "foreign FMU state",
            Pre::Running,
            |f| {
                let mut x = 0u64;
                unsafe { fmi2SetFMUstate(f.c, (&mut x as *mut u64).cast()) }
            },
            fmi2Error,
            "is not a live FMU state of this instance",
        ),
        (
            "free foreign FMU state",
            Pre::Running,
            |f| {
                let mut x = 0u64;
                let mut p: fmi2FMUstate = (&mut x as *mut u64).cast();
                unsafe { fmi2FreeFMUstate(f.c, &mut p) }
            },
            fmi2Error,
            "is not a live FMU state of this instance",
        ),
        (
            "deserialize nothing",
            Pre::Running,
            |f| f.deserialize(&[]).0,
            fmi2Error,
            "not a serialized FMU state of this runtime",
        ),
        (
            "serialize into a short buffer",
            Pre::Running,
            |f| {
                let s = f.get_state();
                let mut b = [0u8; 4];
                unsafe { fmi2SerializeFMUstate(f.c, s, b.as_mut_ptr().cast(), 4) }
            },
            fmi2Error,
            "size 4 is too small",
        ),
        // ---- derivatives ----
        (
            "derivative of an input",
            Pre::Running,
            |f| {
                let (u, k, dk, mut du) = (U, U, 1.0, 0.0);
                unsafe { fmi2GetDirectionalDerivative(f.c, &u, 1, &k, 1, &dk, &mut du) }
            },
            fmi2Error,
            "vUnknown_ref[0] = 2 (u) is not an output",
        ),
        (
            "derivative wrt a parameter",
            Pre::Running,
            |f| {
                let (u, k, dk, mut du) = (Y, GAIN, 1.0, 0.0);
                unsafe { fmi2GetDirectionalDerivative(f.c, &u, 1, &k, 1, &dk, &mut du) }
            },
            fmi2Error,
            "vKnown_ref[0] = 1 (gain) is not an input",
        ),
        (
            "derivative wrt a String",
            Pre::Running,
            |f| {
                let (u, k, dk, mut du) = (Y, LABEL, 1.0, 0.0);
                unsafe { fmi2GetDirectionalDerivative(f.c, &u, 1, &k, 1, &dk, &mut du) }
            },
            fmi2Error,
            "vKnown_ref[0]: variable label (vr 8) is of type String, not Real",
        ),
        (
            "derivative NULL seeds",
            Pre::Running,
            |f| {
                let (u, k, mut du) = (Y, U, 0.0);
                unsafe { fmi2GetDirectionalDerivative(f.c, &u, 1, &k, 1, null(), &mut du) }
            },
            fmi2Error,
            "dvKnown is NULL",
        ),
    ];
    for (what, pre, call, want, text) in cases {
        let f = prepared(pre);
        let got = call(&f);
        assert_eq!(got, want, "{what}: {}", f.last_error());
        let last = f
            .env
            .last()
            .unwrap_or_else(|| panic!("{what}: nothing logged"));
        assert!(
            last.message.contains(text),
            "{what}: logged {:?}, wanted {text:?}",
            last.message
        );
        assert_eq!(last.format, "%s", "{what}");
        assert_eq!(
            (last.status, last.category.as_str()),
            (fmi2Error, "logStatusError"),
            "{what}"
        );
        assert!(f.last_error().contains(text), "{what}: {}", f.last_error());
        assert_eq!(
            f.state(),
            State::Error,
            "{what}: an fmi2Error moves to Error"
        );
    }
}

#[test]
fn empty_arrays_need_no_pointers() {
    let f = prepared(Pre::Running);
    // SAFETY: nvr = 0: no pointer is read.
    unsafe {
        assert_eq!(fmi2GetReal(f.c, null(), 0, null_mut()), fmi2OK);
        assert_eq!(fmi2SetReal(f.c, null(), 0, null()), fmi2OK);
        assert_eq!(fmi2GetString(f.c, null(), 0, null_mut()), fmi2OK);
        assert_eq!(fmi2SetBoolean(f.c, null(), 0, null()), fmi2OK);
        assert_eq!(
            fmi2GetDirectionalDerivative(f.c, null(), 0, null(), 0, null(), null_mut()),
            fmi2OK
        );
        // A NULL instance is an error, never a crash.
        assert_eq!(fmi2DoStep(null_mut(), 0.0, 0.1, fmi2True), fmi2Error);
        assert_eq!(fmi2GetReal(null_mut(), null(), 0, null_mut()), fmi2Error);
        fmi2FreeInstance(null_mut());
        // FreeFMUstate of a NULL state is fine.
        let mut s: fmi2FMUstate = null_mut();
        assert_eq!(fmi2FreeFMUstate(f.c, &mut s), fmi2OK);
    }
    assert_eq!(f.state(), State::StepComplete);
}

#[test]
fn instantiate_refusals() {
    struct Case {
        what: &'static str,
        name: Option<&'static str>,
        fmu_type: fmi2Type,
        guid: Option<&'static str>,
        callbacks: bool,
        logger: bool,
        text: Option<&'static str>,
    }
    let ok_guid = fmi_runtime::describe::guid::<Toy>();
    let ok_guid: &'static str = Box::leak(ok_guid.into_boxed_str());
    let base = || Case {
        what: "",
        name: Some("x"),
        fmu_type: fmi2CoSimulation,
        guid: Some(ok_guid),
        callbacks: true,
        logger: true,
        text: None,
    };
    let cases = vec![
        Case {
            what: "wrong GUID",
            guid: Some("{00000000-0000-0000-0000-000000000000}"),
            text: Some(
                "fmi2Instantiate: fmuGUID \"{00000000-0000-0000-0000-000000000000}\" does not match",
            ),
            ..base()
        },
        Case {
            what: "NULL GUID",
            guid: None,
            text: Some("fmi2Instantiate: fmuGUID is NULL"),
            ..base()
        },
        Case {
            what: "empty name",
            name: Some(""),
            text: Some("fmi2Instantiate: instanceName is empty"),
            ..base()
        },
        Case {
            what: "NULL name",
            name: None,
            text: Some("fmi2Instantiate: instanceName is NULL"),
            ..base()
        },
        Case {
            what: "Model Exchange",
            fmu_type: fmi2ModelExchange,
            text: Some("fmuType 0 requested, but Toy supports Co-Simulation"),
            ..base()
        },
        Case {
            what: "bogus type",
            fmu_type: fmi2Type(7),
            text: Some("fmuType 7 requested"),
            ..base()
        },
        Case {
            what: "NULL callbacks",
            callbacks: false,
            ..base()
        },
        Case {
            what: "NULL logger",
            logger: false,
            ..base()
        },
    ];
    for case in cases {
        let env = Env::new();
        let mut cb = *env.callbacks;
        if !case.logger {
            cb.logger = None;
        }
        let name = case.name.map(cstring);
        let guid = case.guid.map(cstring);
        // SAFETY: valid or deliberately NULL pointers.
        let c = unsafe {
            fmi2Instantiate(
                name.as_ref().map_or(null(), |n| n.as_ptr()),
                case.fmu_type,
                guid.as_ref().map_or(null(), |g| g.as_ptr()),
                null(),
                if case.callbacks { &cb } else { null() },
                fmi2False,
                fmi2False,
            )
        };
        assert!(c.is_null(), "{}", case.what);
        let entries = env.entries();
        match case.text {
            Some(t) => {
                let last = entries
                    .last()
                    .unwrap_or_else(|| panic!("{}: no log", case.what));
                assert!(
                    last.message.contains(t),
                    "{}: {:?}",
                    case.what,
                    last.message
                );
                assert_eq!(last.status, fmi2Error, "{}", case.what);
                assert_eq!(last.format, "%s");
            }
            None => assert!(entries.is_empty(), "{}", case.what),
        }
    }
}

#[test]
fn resource_locations_reach_the_model() {
    let cases = [
        (Some("file:///opt/fmu/resources"), "/opt/fmu/resources"),
        (Some("file:///opt/fmu/resources/"), "/opt/fmu/resources"),
        (Some("file:/opt/fmu/resources/"), "/opt/fmu/resources"),
        (Some("file:/opt/fmu/resources"), "/opt/fmu/resources"),
        (
            Some("file://localhost/opt/fmu/resources"),
            "/opt/fmu/resources",
        ),
        (Some("file:///opt/my%20fmu/res%25/"), "/opt/my fmu/res%"),
        (None, ""),
        (Some(""), ""),
    ];
    for (loc, want) in cases {
        let f = Fmu::with("res", loc, false);
        assert_eq!(f.enter(), fmi2OK);
        assert_eq!(f.s(RESOURCES), want, "{loc:?}");
    }
    // A location that is no local folder: instantiated without resources, with a warning.
    let f = Fmu::with("res", Some("http://example.org/resources"), true);
    assert_eq!(f.enter(), fmi2OK);
    assert_eq!(f.s(RESOURCES), "");
    assert!(f.env.entries().iter().any(|e| e.status == fmi2Warning
        && e.category == "logStatusWarning"
        && e.message.contains("fmuResourceLocation ignored")));
}

#[test]
fn fmu_state_reproduces_a_run_bit_for_bit() {
    let f = Fmu::new();
    assert_eq!(f.set_r(GAIN, 1.7), fmi2OK);
    f.init();
    run(&f, 0.0, 0.01, 5);
    let s = f.get_state();
    let first = run(&f, 0.05, 0.01, 20);
    assert_eq!(f.i(STEPS), 25);
    // SAFETY: a state of this instance.
    assert_eq!(unsafe { fmi2SetFMUstate(f.c, s) }, fmi2OK);
    assert_eq!(f.i(STEPS), 5);
    let second = run(&f, 0.05, 0.01, 20);
    assert_eq!(first, second);
    // Overwriting an existing state returns the same handle with the new content.
    let mut s2 = s;
    // SAFETY: a state of this instance, writable pointer.
    assert_eq!(unsafe { fmi2GetFMUstate(f.c, &mut s2) }, fmi2OK);
    assert_eq!(s2, s);
    run(&f, 0.25, 0.01, 3);
    // SAFETY: a state of this instance.
    assert_eq!(unsafe { fmi2SetFMUstate(f.c, s) }, fmi2OK);
    assert_eq!(f.i(STEPS), 25);
    // Restoring from StepFailed returns to the captured StepComplete.
    assert_eq!(f.set_b(DISCARD, true), fmi2OK);
    assert_eq!(f.step(0.25, 0.01), fmi2Discard);
    assert_eq!(f.state(), State::StepFailed);
    // SAFETY: a state of this instance.
    assert_eq!(unsafe { fmi2SetFMUstate(f.c, s) }, fmi2OK);
    assert_eq!(f.state(), State::StepComplete);
    assert_eq!(f.step(0.25, 0.01), fmi2OK);
    let mut p = s;
    // SAFETY: a state of this instance.
    assert_eq!(unsafe { fmi2FreeFMUstate(f.c, &mut p) }, fmi2OK);
    assert!(p.is_null());
    // A freed state is refused, not dereferenced.
    // SAFETY: the runtime looks the handle up; it never dereferences it.
    assert_eq!(unsafe { fmi2SetFMUstate(f.c, s) }, fmi2Error);
    // States still alive at fmi2FreeInstance are released with it (checked by Miri/ASan
    // builds; here it must simply not crash).
    let _leftover = f.get_state();
}

#[test]
fn serialized_state_moves_between_instances() {
    let a = Fmu::with("a", None, false);
    assert_eq!(a.set_r(GAIN, -0.3), fmi2OK);
    assert_eq!(a.set_s(LABEL, "from a"), fmi2OK);
    a.init();
    run(&a, 0.0, 0.02, 7);
    let s = a.get_state();
    let bytes = a.serialize(s);
    assert_eq!(&bytes[..8], b"FMI2RTST");
    let tail_a = run(&a, 0.14, 0.02, 10);

    let b = Fmu::with("b", None, false);
    let (st, sb) = b.deserialize(&bytes);
    assert_eq!(st, fmi2OK, "{}", b.last_error());
    // SAFETY: a state of b.
    assert_eq!(unsafe { fmi2SetFMUstate(b.c, sb) }, fmi2OK);
    assert_eq!(b.state(), State::StepComplete);
    assert_eq!(b.s(LABEL), "from a");
    assert_eq!(b.i(STEPS), 7);
    let tail_b = run(&b, 0.14, 0.02, 10);
    assert_eq!(tail_a, tail_b);
    // The serialized bytes are a function of the state: re-serializing gives the same bytes.
    assert_eq!(b.serialize(sb), bytes);
}

#[test]
fn corrupted_serialized_states_are_refused() {
    let f = prepared(Pre::Running);
    run(&f, 0.0, 0.1, 3);
    let s = f.get_state();
    let good = f.serialize(s);
    let guid = fmi_runtime::table::table::<Toy>()
        .state_identity()
        .to_owned();
    let payload = fmi_runtime::envelope::open(&good, "Toy", &guid)
        .unwrap()
        .to_vec();
    let mut bad: Vec<(String, Vec<u8>, String)> = Vec::new();
    for n in [
        0,
        7,
        8,
        12,
        20,
        good.len() / 2,
        good.len() - 5,
        good.len() - 1,
    ] {
        bad.push((
            format!("truncated to {n}"),
            good[..n].to_vec(),
            String::new(),
        ));
    }
    for i in [0, 9, 14, 40, good.len() / 2, good.len() - 6, good.len() - 1] {
        let mut b = good.clone();
        b[i] ^= 0x10;
        bad.push((format!("bit flip at {i}"), b, String::new()));
    }
    let mut flipped = good.clone();
    let mid = good.len() - 8;
    flipped[mid] ^= 0x01;
    bad.push(("payload bit flip".into(), flipped, "checksum".into()));
    let mut long = good.clone();
    long.extend_from_slice(&[0; 16]);
    bad.push((
        "trailing bytes".into(),
        long,
        "declares a payload of".into(),
    ));
    bad.push((
        "foreign model".into(),
        fmi_runtime::envelope::seal("Other", &guid, &payload).unwrap(),
        "belongs to model \"Other\"".into(),
    ));
    bad.push((
        "foreign GUID".into(),
        fmi_runtime::envelope::seal("Toy", "{other}", &payload).unwrap(),
        "different build".into(),
    ));
    // Another format version (the next one, and the one before), with a valid checksum.
    for version in [FORMAT_VERSION + 1, FORMAT_VERSION - 1] {
        let mut other = good.clone();
        other[8..12].copy_from_slice(&version.to_le_bytes());
        let n = other.len();
        let crc = crc32(&other[..n - 4]);
        other[n - 4..].copy_from_slice(&crc.to_le_bytes());
        let text = format!("format version {version}");
        bad.push((format!("version {version}"), other, text));
    }
    // A valid envelope around a payload that is not a Toy state.
    bad.push((
        "garbage payload".into(),
        fmi_runtime::envelope::seal("Toy", &guid, &[0xff; 9]).unwrap(),
        "payload cannot be read".into(),
    ));
    // Well-formed states whose values no set could have made: the declaration refuses them.
    // The payload starts with the Toy's fields in order, postcard's f64 being 8 bytes LE.
    for (at, x, says) in [
        (16, f64::NAN, "variable u (vr 2): value NaN is not finite"),
        (8, f64::INFINITY, "variable gain"),
    ] {
        let mut forged = payload.clone();
        forged[at..at + 8].copy_from_slice(&x.to_le_bytes());
        bad.push((
            format!("field at {at} = {x}"),
            fmi_runtime::envelope::seal("Toy", &guid, &forged).unwrap(),
            says.into(),
        ));
    }
    for (what, bytes, text) in bad {
        let g = prepared(Pre::Running);
        let (st, p) = g.deserialize(&bytes);
        assert_eq!(st, fmi2Error, "{what}");
        assert!(p.is_null(), "{what}");
        assert!(
            g.last_error().starts_with("fmi2DeSerializeFMUstate: "),
            "{what}"
        );
        assert!(g.last_error().contains(&text), "{what}: {}", g.last_error());
    }
    // Oversized: refused on the size alone, before the bytes are touched.
    let g = prepared(Pre::Running);
    let mut p: fmi2FMUstate = null_mut();
    // SAFETY: the size exceeds the limit, so the runtime reads nothing from the buffer.
    let st = unsafe { fmi2DeSerializeFMUstate(g.c, good.as_ptr().cast(), usize::MAX / 2, &mut p) };
    assert_eq!(st, fmi2Error);
    assert!(g.last_error().contains("exceeds the limit"));
}

/// CRC-32 (IEEE), bitwise, to forge a checksum independently of the runtime.
fn crc32(bytes: &[u8]) -> u32 {
    let mut crc = !0u32;
    for b in bytes {
        crc ^= u32::from(*b);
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

#[test]
fn a_panicking_model_answers_fatal_and_nothing_aborts() {
    let f = prepared(Pre::Running);
    assert_eq!(f.step(0.0, 0.1), fmi2OK);
    assert_eq!(f.set_b(EXPLODE, true), fmi2OK);
    assert_eq!(f.step(0.1, 0.1), fmi2Fatal);
    assert_eq!(f.state(), State::Fatal);
    let fatal = f
        .env
        .entries()
        .into_iter()
        .find(|e| e.status == fmi2Fatal)
        .expect("a fatal message");
    assert_eq!(fatal.category, "logStatusFatal");
    assert!(
        fatal
            .message
            .contains("fmi2DoStep: internal error (panic): toy exploded at t = 0.1")
    );
    // From now on: fmi2Fatal, whatever is asked.
    assert_eq!(f.try_r(Y).0, fmi2Fatal);
    assert_eq!(f.set_r(U, 1.0), fmi2Fatal);
    assert_eq!(f.step(0.2, 0.1), fmi2Fatal);
    // SAFETY: a live instance.
    assert_eq!(unsafe { fmi2Reset(f.c) }, fmi2Fatal);
    // SAFETY: a live instance.
    assert_eq!(
        unsafe { fmi2SetDebugLogging(f.c, fmi2True, 0, null()) },
        fmi2Fatal
    );
    assert_eq!(f.state(), State::Fatal);
    // Other instances are unaffected.
    let g = prepared(Pre::Running);
    assert_eq!(g.step(0.0, 0.1), fmi2OK);
    // `f` is freed on drop: FreeInstance works in Fatal.
}

/// A panic in the model's calculation during fmi2GetReal is fmi2Fatal with its message, on the
/// quick path (two consecutive references) as on the general one (one reference).
#[test]
fn a_panic_in_a_read_answers_fatal_on_either_path() {
    for vrs in [&[U, Y][..], &[Y][..]] {
        let f = prepared(Pre::Init);
        assert_eq!(f.set_s(LABEL, PANIC_IN_CALCULATE), fmi2OK);
        let mut out = vec![0.0; vrs.len()];
        // SAFETY: vrs.len() references and room for as many values.
        let status = unsafe { fmi2GetReal(f.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
        assert_eq!(status, fmi2Fatal, "{vrs:?}");
        assert_eq!(f.state(), State::Fatal);
        assert!(
            f.env.entries().iter().any(|e| e.status == fmi2Fatal
                && e.message == "fmi2GetReal: internal error (panic): toy calculation exploded"),
            "{vrs:?}: {:?}",
            f.env.entries()
        );
    }
}

#[test]
fn a_percent_in_a_message_is_never_a_format() {
    let f = prepared(Pre::Init);
    let nasty = "100%s%n%d%x%%";
    assert_eq!(f.set_s(LABEL, nasty), fmi2OK);
    assert_eq!(f.exit(), fmi2Error);
    let last = f.env.last().unwrap();
    assert_eq!(last.format, "%s");
    assert!(last.message.contains("100%s%n%d%x%%"), "{}", last.message);
    // And an instance name with % travels as the instanceName argument, not as a format.
    let g = Fmu::with("50%s", None, false);
    assert_eq!(g.step(0.0, 0.1), fmi2Error);
    let last = g.env.last().unwrap();
    assert_eq!(
        (last.instance.as_str(), last.format.as_str()),
        ("50%s", "%s")
    );
}

#[test]
fn directional_derivative_is_the_gain() {
    let f = Fmu::new();
    assert_eq!(f.set_r(GAIN, 3.25), fmi2OK);
    f.init();
    assert_eq!(f.set_r(U, 0.8), fmi2OK);
    run(&f, 0.0, 0.1, 3);
    let unknowns = [Y, X];
    let known = [U];
    let seed = [2.0];
    let mut out = [f64::NAN; 2];
    let y_before = f.r(Y);
    // SAFETY: arrays of the announced lengths.
    let st = unsafe {
        fmi2GetDirectionalDerivative(
            f.c,
            unknowns.as_ptr(),
            2,
            known.as_ptr(),
            1,
            seed.as_ptr(),
            out.as_mut_ptr(),
        )
    };
    assert_eq!(st, fmi2OK, "{}", f.last_error());
    assert!((out[0] - 3.25 * 2.0).abs() < 1e-7, "{out:?}");
    assert!(
        out[1].abs() < 1e-12,
        "x does not depend on u directly: {out:?}"
    );
    assert_eq!(f.r(Y), y_before, "the instance itself is untouched");
    assert_eq!(f.state(), State::StepComplete);
}

#[test]
fn get_string_pointers_live_until_the_next_get_string() {
    let f = Fmu::new();
    assert_eq!(f.set_s(LABEL, "first"), fmi2OK);
    assert_eq!(f.enter(), fmi2OK);
    let vrs = [LABEL, RESOURCES, LABEL];
    let mut out: [fmi2String; 3] = [null(); 3];
    // SAFETY: three references, room for three pointers.
    assert_eq!(
        unsafe { fmi2GetString(f.c, vrs.as_ptr(), 3, out.as_mut_ptr()) },
        fmi2OK
    );
    // Other calls in between do not invalidate them.
    assert_eq!(f.r(X0), 1.0);
    assert_eq!(f.set_r(U, 1.0), fmi2OK);
    // SAFETY: still valid (no fmi2GetString since).
    let texts: Vec<String> = out
        .iter()
        .map(|p| unsafe { CStr::from_ptr(*p) }.to_string_lossy().into_owned())
        .collect();
    assert_eq!(texts, ["first", "", "first"]);
}

#[test]
fn instances_on_threads_share_nothing() {
    let reference = {
        let f = Fmu::new();
        f.init();
        run(&f, 0.0, 0.01, 200)
    };
    let handles: Vec<_> = (0..4)
        .map(|_| {
            std::thread::spawn(|| {
                let f = Fmu::new();
                f.init();
                run(&f, 0.0, 0.01, 200)
            })
        })
        .collect();
    for h in handles {
        assert_eq!(h.join().unwrap(), reference);
    }
}

#[test]
fn every_category_the_runtime_writes_is_declared() {
    let declared: Vec<&str> = fmi_runtime::describe::LOG_CATEGORIES
        .iter()
        .map(|(n, _)| *n)
        .collect();
    for c in [
        fmi_runtime::logging::LOG_CALLS,
        fmi_runtime::logging::LOG_EVENTS,
        fmi_runtime::logging::LOG_STATUS_WARNING,
        fmi_runtime::logging::LOG_STATUS_DISCARD,
        fmi_runtime::logging::LOG_STATUS_ERROR,
        fmi_runtime::logging::LOG_STATUS_FATAL,
    ] {
        assert!(declared.contains(&c), "{c} is not declared");
    }
}
