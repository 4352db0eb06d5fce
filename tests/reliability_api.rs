//! Generated API misuse against the three built units through their C ABI (issue 5).
//!
//! proptest draws sequences of every exported `fmi2*` function with hostile arguments (NULL
//! arrays with counts, nvr 0 and huge, unknown and mistyped value references, NaN/Inf/huge
//! values, h <= 0, out-of-order times, foreign and bogus FMU states, mutated state bytes,
//! instantiation with a wrong GUID, empty name, no callbacks or Model Exchange) on two
//! instances at once, one of which is freed and re-created along the way. The test keeps its
//! own model of the FMI 2.0 state machine (docs/FMI.md section 4) and checks each answer against
//! it: nothing crashes, no fmi2Fatal (that would mean a caught panic), a call outside its states
//! is an fmi2Error, every fmi2Error comes with a logged message, valid reads are fmi2OK, and
//! fmi2LastSuccessfulTime is the model's time. Afterwards a fresh instance reproduces the
//! reference run bit for bit.
//!
//! `PROPTEST_CASES` raises the count; `cargo test --release --test reliability_api -- --ignored`
//! runs the long loop.
#![cfg(all(
    target_os = "linux",
    any(target_arch = "x86_64", target_arch = "aarch64")
))]

mod reliability_common;

use proptest::prelude::*;
use proptest::test_runner::{Config, TestCaseError, TestRunner};
use reliability_common::*;
use std::ffi::{CString, c_char, c_int};
use std::ptr::{null, null_mut};
use std::sync::OnceLock;
use std::sync::atomic::{AtomicUsize, Ordering};

// ---- the state machine, independently of the runtime's table ----

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum S {
    Instantiated,
    Init,
    StepComplete,
    StepFailed,
    Terminated,
    Error,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum F {
    SetDebugLogging,
    Setup,
    Enter,
    Exit,
    Terminate,
    Reset,
    Get,
    Set,
    StateOps,
    GetDirDer,
    SetInDer,
    GetOutDer,
    DoStep,
    CancelStep,
    Status,
}

fn allowed(f: F, s: S) -> bool {
    use S::*;
    match f {
        F::SetDebugLogging | F::StateOps | F::Reset => true,
        F::Setup | F::Enter => s == Instantiated,
        F::Exit => s == Init,
        F::Terminate => matches!(s, StepComplete | StepFailed),
        F::Get | F::GetDirDer => s != Instantiated,
        F::Set | F::SetInDer => matches!(s, Instantiated | Init | StepComplete),
        F::GetOutDer => !matches!(s, Instantiated | Init),
        F::DoStep => s == StepComplete,
        F::CancelStep => false,
        F::Status => matches!(s, StepComplete | StepFailed | Terminated),
    }
}

/// What the test knows of one instance.
#[derive(Clone, Copy, Debug)]
struct Model {
    s: S,
    /// Time of the last successful communication point (meaningful from Init on).
    t: f64,
    start: f64,
    stop: Option<f64>,
}

impl Model {
    fn fresh() -> Model {
        Model {
            s: S::Instantiated,
            t: 0.0,
            start: 0.0,
            stop: None,
        }
    }
}

// ---- generated operations ----

#[derive(Clone, Debug)]
enum VrPick {
    /// Index into the variables of the call's type.
    Right(usize),
    /// Index into the variables of another type.
    Wrong(usize),
    Unknown(u32),
}

#[derive(Clone, Debug)]
struct Refs {
    picks: Vec<VrPick>,
    null_vr: bool,
    null_values: bool,
    /// nvr = 2^40 with both arrays NULL.
    huge: bool,
}

#[derive(Clone, Copy, Debug)]
enum TimePick {
    Current,
    WithinTolerance,
    Past,
    Future,
    NaN,
}

#[derive(Clone, Copy, Debug)]
enum Ty {
    Real,
    Integer,
    Boolean,
    String,
}

#[derive(Clone, Debug)]
enum Op {
    SetDebugLogging {
        on: bool,
        cats: Vec<usize>,
        unknown: bool,
        null: bool,
    },
    Setup {
        tol: Option<f64>,
        start: f64,
        stop: Option<f64>,
    },
    Enter,
    Exit,
    Terminate,
    Reset,
    Get(Ty, Refs),
    SetReal(Refs, Vec<f64>),
    SetInteger(Refs, Vec<i32>),
    SetBoolean(Refs, Vec<i32>),
    SetString(Refs, bool),
    GetState {
        overwrite: usize,
        null: bool,
    },
    SetState(usize),
    FreeState(usize),
    BogusState,
    ForeignState,
    StateSize(usize, bool),
    Serialize(usize, usize),
    Deserialize(usize, Vec<(usize, u8)>, Option<usize>),
    DeserializeGarbage(Vec<u8>),
    DirDer(Refs, Refs, Vec<f64>),
    SetInDer(usize),
    GetOutDer(usize),
    DoStep(TimePick, f64),
    CancelStep,
    Status(u8, c_int, bool),
    Versions,
    FreeAndRecreate,
    BadInstantiate(u8),
}

fn real_value() -> impl Strategy<Value = f64> {
    prop_oneof![
        3 => -2.0..2.0f64,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => Just(1e308),
        1 => Just(-1e300),
        1 => Just(0.0),
        1 => Just(-0.0),
        1 => Just(f64::MIN_POSITIVE),
        1 => any::<f64>(),
    ]
}

fn step_size() -> impl Strategy<Value = f64> {
    prop_oneof![
        6 => Just(1e-3),
        1 => Just(0.0),
        1 => Just(-1e-3),
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(1e-300),
        1 => Just(5.0),
    ]
}

fn refs() -> impl Strategy<Value = Refs> {
    let pick = prop_oneof![
        6 => (0usize..64).prop_map(VrPick::Right),
        1 => (0usize..64).prop_map(VrPick::Wrong),
        1 => prop_oneof![Just(u32::MAX), 300u32..100_000].prop_map(VrPick::Unknown),
    ];
    (
        prop::collection::vec(pick, 0..5),
        prop::bool::weighted(0.05),
        prop::bool::weighted(0.05),
        prop::bool::weighted(0.03),
    )
        .prop_map(|(picks, null_vr, null_values, huge)| Refs {
            picks,
            null_vr,
            null_values,
            huge,
        })
}

fn ty() -> impl Strategy<Value = Ty> {
    prop_oneof![
        4 => Just(Ty::Real),
        2 => Just(Ty::Integer),
        1 => Just(Ty::Boolean),
        1 => Just(Ty::String),
    ]
}

fn op() -> impl Strategy<Value = Op> {
    let time_pick = prop_oneof![
        8 => Just(TimePick::Current),
        1 => Just(TimePick::WithinTolerance),
        1 => Just(TimePick::Past),
        1 => Just(TimePick::Future),
        1 => Just(TimePick::NaN),
    ];
    prop_oneof![
        1 => (any::<bool>(), prop::collection::vec(0usize..16, 0..3), prop::bool::weighted(0.2), prop::bool::weighted(0.1))
            .prop_map(|(on, cats, unknown, null)| Op::SetDebugLogging { on, cats, unknown, null }),
        2 => (
            prop::option::weighted(0.3, real_value()),
            prop_oneof![4 => Just(0.0), 1 => real_value()],
            prop::option::weighted(0.3, prop_oneof![Just(10.0), Just(0.002), real_value()]),
        )
            .prop_map(|(tol, start, stop)| Op::Setup { tol, start, stop }),
        3 => Just(Op::Enter),
        3 => Just(Op::Exit),
        1 => Just(Op::Terminate),
        1 => Just(Op::Reset),
        6 => (ty(), refs()).prop_map(|(t, r)| Op::Get(t, r)),
        4 => (refs(), prop::collection::vec(real_value(), 5)).prop_map(|(r, v)| Op::SetReal(r, v)),
        2 => (refs(), prop::collection::vec(prop_oneof![0i32..5, Just(i32::MIN), Just(i32::MAX), Just(-1)], 5))
            .prop_map(|(r, v)| Op::SetInteger(r, v)),
        1 => (refs(), prop::collection::vec(prop_oneof![Just(0), Just(1), Just(7)], 5))
            .prop_map(|(r, v)| Op::SetBoolean(r, v)),
        1 => (refs(), any::<bool>()).prop_map(|(r, null)| Op::SetString(r, null)),
        2 => (0usize..4, prop::bool::weighted(0.1)).prop_map(|(overwrite, null)| Op::GetState { overwrite, null }),
        2 => (0usize..4).prop_map(Op::SetState),
        1 => (0usize..4).prop_map(Op::FreeState),
        1 => Just(Op::BogusState),
        1 => Just(Op::ForeignState),
        1 => (0usize..4, prop::bool::weighted(0.2)).prop_map(|(i, n)| Op::StateSize(i, n)),
        1 => (0usize..4, 0usize..3).prop_map(|(i, s)| Op::Serialize(i, s)),
        2 => (0usize..4, prop::collection::vec((any::<usize>(), any::<u8>()), 0..3), prop::option::weighted(0.2, any::<usize>()))
            .prop_map(|(i, flips, cut)| Op::Deserialize(i, flips, cut)),
        1 => prop::collection::vec(any::<u8>(), 0..64).prop_map(Op::DeserializeGarbage),
        2 => (refs(), refs(), prop::collection::vec(real_value(), 5)).prop_map(|(u, k, s)| Op::DirDer(u, k, s)),
        1 => (0usize..3).prop_map(Op::SetInDer),
        1 => (0usize..3).prop_map(Op::GetOutDer),
        8 => (time_pick, step_size()).prop_map(|(t, h)| Op::DoStep(t, h)),
        1 => Just(Op::CancelStep),
        3 => (0u8..5, prop_oneof![0..4, Just(-1), Just(99)], prop::bool::weighted(0.1))
            .prop_map(|(f, k, null)| Op::Status(f, k, null)),
        1 => Just(Op::Versions),
        1 => Just(Op::FreeAndRecreate),
        1 => (0u8..7).prop_map(Op::BadInstantiate),
    ]
}

// ---- the driver ----

static SEQUENCES: AtomicUsize = AtomicUsize::new(0);
static CALLS: AtomicUsize = AtomicUsize::new(0);

/// The units of `built`, loaded once per test process.
fn units(built: &Built) -> &'static [Unit] {
    static U: OnceLock<Vec<Unit>> = OnceLock::new();
    U.get_or_init(|| built.units().iter().map(|m| Unit::load(built, m)).collect())
}

/// The reference of each unit, taken before any misuse.
fn references(built: &Built) -> &'static [Vec<u64>] {
    static R: OnceLock<Vec<Vec<u64>>> = OnceLock::new();
    R.get_or_init(|| {
        units(built)
            .iter()
            .map(|u| reference_run(u, &[], 50))
            .collect()
    })
}

struct Slot<'u> {
    inst: Inst<'u>,
    m: Model,
    /// FMU states of this instance and what the test knew when each was taken.
    states: Vec<(usize, Model)>,
    /// Serialized states: bytes and the model they hold.
    bytes: Vec<(Vec<u8>, Model)>,
    /// Log categories switched on (loggingOn = true at instantiation: all).
    logging: Vec<bool>,
    /// A huge finite value was set: outputs may overflow, so a read may be an fmi2Error.
    huge: bool,
}

impl<'u> Slot<'u> {
    fn new(u: &'u Unit, name: &str) -> Slot<'u> {
        let inst = u.instance(name, true);
        inst.take_log();
        Slot {
            inst,
            m: Model::fresh(),
            states: Vec::new(),
            bytes: Vec::new(),
            logging: vec![true; u.categories.len()],
            huge: false,
        }
    }

    fn discard_logged(&self, u: &Unit) -> bool {
        u.categories
            .iter()
            .position(|c| c == "logStatusDiscard")
            .is_some_and(|i| self.logging[i])
    }
}

/// The value references, arrays and count of one generated get/set call.
struct Args {
    vrs: Vec<Vr>,
    n: usize,
    null_vr: bool,
    null_values: bool,
    /// Every reference is of the call's type.
    valid: bool,
}

fn args(u: &Unit, kind: &str, r: &Refs) -> Args {
    let right = u.of_kind(kind);
    let wrong: Vec<Vr> = u
        .vars
        .iter()
        .filter(|v| v.kind != kind)
        .map(|v| v.vr)
        .collect();
    let mut valid = !(r.null_vr || r.null_values || r.huge);
    let mut vrs = Vec::new();
    for p in &r.picks {
        match p {
            VrPick::Right(i) if !right.is_empty() => vrs.push(right[i % right.len()]),
            VrPick::Wrong(i) if !wrong.is_empty() => {
                valid = false;
                vrs.push(wrong[i % wrong.len()])
            }
            VrPick::Unknown(v) => {
                valid = false;
                vrs.push(*v)
            }
            _ => {}
        }
    }
    let n = if r.huge { 1usize << 40 } else { vrs.len() };
    Args {
        n,
        null_vr: r.null_vr || r.huge,
        null_values: r.null_values || r.huge,
        vrs,
        valid: valid || n == 0,
    }
}

fn ptr_or_null<X>(is_null: bool, p: *const X) -> *const X {
    if is_null { null() } else { p }
}

fn mut_or_null<X>(is_null: bool, p: *mut X) -> *mut X {
    if is_null { null_mut() } else { p }
}

fn fail(msg: String) -> Result<(), TestCaseError> {
    Err(TestCaseError::fail(msg))
}

/// Checks one answer against the model and moves the model on. `expect_ok`: the arguments are
/// valid, so an allowed call must succeed. `must_fail`: the arguments are invalid, so the call
/// must answer fmi2Error (when allowed; when not allowed it must anyway).
fn check(
    slot: &mut Slot<'_>,
    what: &str,
    f: F,
    status: c_int,
    expect_ok: bool,
    must_fail: bool,
) -> Result<(), TestCaseError> {
    CALLS.fetch_add(1, Ordering::Relaxed);
    let log = slot.inst.take_log();
    let before = slot.m.s;
    if status == FATAL || !(OK..=DISCARD).contains(&status) && status != ERROR {
        return fail(format!(
            "{what} in {before:?}: status {status}; log {log:?}"
        ));
    }
    let is_allowed = allowed(f, before);
    if !is_allowed && status != ERROR {
        return fail(format!(
            "{what} in {before:?} is not allowed but answered {status}; log {log:?}"
        ));
    }
    if !is_allowed && !log.iter().any(|m| m.text.contains("illegal call sequence")) {
        return fail(format!(
            "{what} in {before:?}: no 'illegal call sequence' in {log:?}"
        ));
    }
    if is_allowed && expect_ok && status != OK {
        return fail(format!(
            "{what} in {before:?} with valid arguments answered {status}; log {log:?}"
        ));
    }
    if is_allowed && must_fail && status != ERROR {
        return fail(format!(
            "{what} in {before:?} with invalid arguments answered {status}; log {log:?}"
        ));
    }
    if status == ERROR {
        if !log.iter().any(|m| m.status == ERROR && !m.text.is_empty()) {
            return fail(format!(
                "{what} in {before:?}: fmi2Error without a message: {log:?}"
            ));
        }
        slot.m.s = S::Error;
    }
    if status == DISCARD && f != F::DoStep && f != F::Status {
        return fail(format!(
            "{what}: fmi2Discard from a function that cannot discard"
        ));
    }
    Ok(())
}

fn run_op<'u>(
    u: &'u Unit,
    slots: &mut [Slot<'u>; 2],
    which: usize,
    op: &Op,
) -> Result<(), TestCaseError> {
    let f = &u.f;
    let (a, b) = slots.split_at_mut(1);
    let (slot, other) = if which == 0 {
        (&mut a[0], &mut b[0])
    } else {
        (&mut b[0], &mut a[0])
    };
    let c = slot.inst.c;
    let what = format!("{}: {op:?}", u.model);
    match op {
        Op::SetDebugLogging {
            on,
            cats,
            unknown,
            null,
        } => {
            let mut names: Vec<CString> = cats
                .iter()
                .map(|i| CString::new(u.categories[i % u.categories.len()].clone()).unwrap())
                .collect();
            if *unknown {
                names.push(CString::new("noSuchCategory").unwrap());
            }
            let ptrs: Vec<*const c_char> = names.iter().map(|n| n.as_ptr()).collect();
            let bad = *unknown || (*null && !ptrs.is_empty());
            // SAFETY: ptrs.len() strings or NULL.
            let s = unsafe {
                (f.set_debug_logging)(
                    c,
                    *on as c_int,
                    ptrs.len(),
                    ptr_or_null(*null, ptrs.as_ptr()),
                )
            };
            check(slot, &what, F::SetDebugLogging, s, !bad, bad)?;
            if s == OK {
                if cats.is_empty() {
                    slot.logging.iter_mut().for_each(|l| *l = *on);
                }
                for i in cats {
                    slot.logging[i % u.categories.len()] = *on;
                }
            }
        }
        Op::Setup { tol, start, stop } => {
            let bad = !start.is_finite()
                || tol.is_some_and(|t| !(t.is_finite() && t > 0.0))
                || stop.is_some_and(|s| s.is_nan() || s < *start || s == f64::NEG_INFINITY);
            // SAFETY: live component.
            let s = unsafe {
                (f.setup_experiment)(
                    c,
                    tol.is_some() as c_int,
                    tol.unwrap_or(0.0),
                    *start,
                    stop.is_some() as c_int,
                    stop.unwrap_or(0.0),
                )
            };
            let before = slot.m.s;
            check(slot, &what, F::Setup, s, !bad, bad)?;
            if s == OK && before == S::Instantiated {
                slot.m.start = *start;
                slot.m.stop = *stop;
                slot.m.t = *start;
            }
        }
        Op::Enter => {
            // SAFETY: live component.
            let s = unsafe { (f.enter_initialization_mode)(c) };
            let before = slot.m.s;
            check(slot, &what, F::Enter, s, true, false)?;
            if s == OK && before == S::Instantiated {
                slot.m.s = S::Init;
            }
        }
        Op::Exit => {
            // SAFETY: live component.
            let s = unsafe { (f.exit_initialization_mode)(c) };
            let before = slot.m.s;
            // Random parameters may be inconsistent as a whole: an error is fine then.
            check(slot, &what, F::Exit, s, false, false)?;
            if s == OK && before == S::Init {
                slot.m.s = S::StepComplete;
                slot.m.t = slot.m.start;
            }
        }
        Op::Terminate => {
            // SAFETY: live component.
            let s = unsafe { (f.terminate)(c) };
            let before = slot.m.s;
            check(slot, &what, F::Terminate, s, true, false)?;
            if s == OK && allowed(F::Terminate, before) {
                slot.m.s = S::Terminated;
            }
        }
        Op::Reset => {
            // SAFETY: live component.
            let s = unsafe { (f.reset)(c) };
            check(slot, &what, F::Reset, s, true, false)?;
            if s == OK {
                slot.m = Model::fresh();
                slot.huge = false;
            }
        }
        Op::Get(t, r) => {
            let kind = match t {
                Ty::Real => "Real",
                Ty::Integer => "Integer",
                Ty::Boolean => "Boolean",
                Ty::String => "String",
            };
            let a = args(u, kind, r);
            let vr = ptr_or_null(a.null_vr, a.vrs.as_ptr());
            let n = a.n;
            let mut reals = vec![f64::NAN; a.vrs.len()];
            let mut ints = vec![-7; a.vrs.len()];
            let mut strs: Vec<*const c_char> = vec![null(); a.vrs.len()];
            // SAFETY: arrays of n elements, or NULL (with any count).
            let s = unsafe {
                match t {
                    Ty::Real => {
                        (f.get_real)(c, vr, n, mut_or_null(a.null_values, reals.as_mut_ptr()))
                    }
                    Ty::Integer => {
                        (f.get_integer)(c, vr, n, mut_or_null(a.null_values, ints.as_mut_ptr()))
                    }
                    Ty::Boolean => {
                        (f.get_boolean)(c, vr, n, mut_or_null(a.null_values, ints.as_mut_ptr()))
                    }
                    Ty::String => {
                        (f.get_string)(c, vr, n, mut_or_null(a.null_values, strs.as_mut_ptr()))
                    }
                }
            };
            let must_fail = !a.valid;
            let expect_ok = a.valid && (!slot.huge || !matches!(t, Ty::Real));
            check(slot, &what, F::Get, s, expect_ok, must_fail)?;
            if s == OK && matches!(t, Ty::Real) {
                // Never a NaN output with an OK status.
                if let Some(x) = reals.iter().find(|x| !x.is_finite()) {
                    return fail(format!("{what}: GetReal answered OK with {x}"));
                }
            }
        }
        Op::SetReal(r, v) => {
            let a = args(u, "Real", r);
            let vals: Vec<f64> = (0..a.vrs.len()).map(|i| v[i % v.len()]).collect();
            let bad = !a.valid || vals.iter().any(|x| !x.is_finite());
            if vals.iter().any(|x| x.abs() > 1e100) {
                slot.huge = true;
            }
            // SAFETY: arrays of n elements, or NULL.
            let s = unsafe {
                (f.set_real)(
                    c,
                    ptr_or_null(a.null_vr, a.vrs.as_ptr()),
                    a.n,
                    ptr_or_null(a.null_values, vals.as_ptr()),
                )
            };
            check(slot, &what, F::Set, s, false, bad)?;
        }
        Op::SetInteger(r, v) | Op::SetBoolean(r, v) => {
            let is_int = matches!(op, Op::SetInteger(..));
            let a = args(u, if is_int { "Integer" } else { "Boolean" }, r);
            let vals: Vec<c_int> = (0..a.vrs.len()).map(|i| v[i % v.len()]).collect();
            let p = ptr_or_null(a.null_vr, a.vrs.as_ptr());
            let pv = ptr_or_null(a.null_values, vals.as_ptr());
            // SAFETY: arrays of n elements, or NULL.
            let s = unsafe {
                if is_int {
                    (f.set_integer)(c, p, a.n, pv)
                } else {
                    (f.set_boolean)(c, p, a.n, pv)
                }
            };
            check(slot, &what, F::Set, s, false, !a.valid)?;
        }
        Op::SetString(r, null_elem) => {
            let a = args(u, "String", r);
            let text = CString::new("100% %s %n").unwrap();
            let vals: Vec<*const c_char> = (0..a.vrs.len())
                .map(|_| if *null_elem { null() } else { text.as_ptr() })
                .collect();
            // SAFETY: arrays of n elements, or NULL.
            let s = unsafe {
                (f.set_string)(
                    c,
                    ptr_or_null(a.null_vr, a.vrs.as_ptr()),
                    a.n,
                    ptr_or_null(a.null_values, vals.as_ptr()),
                )
            };
            let bad = !a.valid || (*null_elem && !a.vrs.is_empty());
            check(slot, &what, F::Set, s, false, bad)?;
        }
        Op::GetState { overwrite, null } => {
            let reuse = slot
                .states
                .get(*overwrite)
                .map(|(p, _)| *p)
                .filter(|_| overwrite % 2 == 1);
            let mut p = reuse.map_or(null_mut(), |p| p as StatePtr);
            let m = slot.m;
            // SAFETY: a writable state pointer variable (or NULL).
            let s = unsafe { (f.get_fmu_state)(c, mut_or_null(*null, &mut p)) };
            check(slot, &what, F::StateOps, s, !null, *null)?;
            if s == OK {
                match reuse {
                    Some(r) => {
                        if p as usize != r {
                            return fail(format!("{what}: overwriting moved the state"));
                        }
                        let i = slot.states.iter().position(|(q, _)| *q == r).unwrap();
                        slot.states[i].1 = m;
                    }
                    None => slot.states.push((p as usize, m)),
                }
            }
        }
        Op::SetState(i) => {
            if let Some(&(p, m)) = slot.states.get(*i) {
                let s = slot.inst.set_state(p as StatePtr);
                check(slot, &what, F::StateOps, s, true, false)?;
                if s == OK {
                    slot.m = m;
                }
            }
        }
        Op::FreeState(i) => {
            if *i < slot.states.len() {
                let (p, _) = slot.states.remove(*i);
                let s = slot.inst.free_state(p as StatePtr);
                check(slot, &what, F::StateOps, s, true, false)?;
            }
        }
        Op::BogusState => {
            let mut local = 0u64;
            let bogus = (&mut local as *mut u64).cast();
            let s = slot.inst.set_state(bogus);
            check(slot, &what, F::StateOps, s, false, true)?;
            let s = slot.inst.free_state(bogus);
            check(slot, &what, F::StateOps, s, false, true)?;
            let mut n = 0usize;
            // SAFETY: the runtime looks the pointer up, never dereferences an unknown one.
            let s = unsafe { (f.serialized_fmu_state_size)(c, bogus, &mut n) };
            check(slot, &what, F::StateOps, s, false, true)?;
        }
        Op::ForeignState => {
            // A state of the other instance is not this instance's.
            if let Some(&(p, _)) = other.states.first() {
                let s = slot.inst.set_state(p as StatePtr);
                check(slot, &what, F::StateOps, s, false, true)?;
            }
        }
        Op::StateSize(i, null) => {
            if let Some(&(p, _)) = slot.states.get(*i) {
                let mut n = 0usize;
                // SAFETY: one of our states; writable size or NULL.
                let s = unsafe {
                    (f.serialized_fmu_state_size)(c, p as StatePtr, mut_or_null(*null, &mut n))
                };
                check(slot, &what, F::StateOps, s, !null, *null)?;
            }
        }
        Op::Serialize(i, short) => {
            if let Some(&(p, m)) = slot.states.get(*i) {
                let mut n = 0usize;
                // SAFETY: one of our states.
                let s = unsafe { (f.serialized_fmu_state_size)(c, p as StatePtr, &mut n) };
                check(slot, &what, F::StateOps, s, true, false)?;
                if s == OK {
                    let size = n.saturating_sub(*short);
                    let mut buf = vec![0u8; size];
                    // SAFETY: buffer of `size` bytes.
                    let s = unsafe {
                        (f.serialize_fmu_state)(c, p as StatePtr, buf.as_mut_ptr().cast(), size)
                    };
                    let ok = *short == 0;
                    check(slot, &what, F::StateOps, s, ok, !ok)?;
                    if s == OK {
                        slot.bytes.push((buf, m));
                    }
                }
            }
        }
        Op::Deserialize(i, flips, cut) => {
            // Bytes of either instance (same unit), possibly damaged.
            let pool: Vec<&(Vec<u8>, Model)> =
                slot.bytes.iter().chain(other.bytes.iter()).collect();
            if pool.is_empty() {
                return Ok(());
            }
            let (bytes, m) = pool[i % pool.len()].clone();
            let mut b = bytes.clone();
            for (at, x) in flips {
                let k = at % b.len();
                b[k] ^= x;
            }
            if let Some(cut) = cut {
                b.truncate(cut % b.len());
            }
            let damaged = b != bytes;
            let (s, p) = slot.inst.deserialize(&b);
            check(slot, &what, F::StateOps, s, !damaged, damaged)?;
            if s == OK {
                slot.states.push((p as usize, m));
            }
        }
        Op::DeserializeGarbage(g) => {
            let (s, _) = slot.inst.deserialize(g);
            check(slot, &what, F::StateOps, s, false, true)?;
            // NULL bytes with a count.
            let mut p: StatePtr = null_mut();
            // SAFETY: NULL with a count must be refused, not read.
            let s = unsafe { (f.de_serialize_fmu_state)(c, null(), 16, &mut p) };
            check(slot, &what, F::StateOps, s, false, true)?;
            // A count past the limit.
            // SAFETY: refused on the count before the bytes are looked at.
            let s = unsafe { (f.de_serialize_fmu_state)(c, g.as_ptr().cast(), usize::MAX, &mut p) };
            check(slot, &what, F::StateOps, s, false, true)?;
        }
        Op::DirDer(unk, kn, seeds) => {
            let outs = u.with_causality(model_description::Causality::Output);
            let ins = u.with_causality(model_description::Causality::Input);
            // The references and whether every one is of the right causality.
            let pick = |r: &Refs, from: &[Vr]| -> (Vec<Vr>, bool) {
                let mut ok = true;
                let mut v = Vec::new();
                for p in &r.picks {
                    let x = match p {
                        VrPick::Right(i) if !from.is_empty() => from[i % from.len()],
                        VrPick::Right(_) => continue,
                        VrPick::Wrong(i) => u.vars[i % u.vars.len()].vr,
                        VrPick::Unknown(x) => *x,
                    };
                    ok &= from.contains(&x);
                    v.push(x);
                }
                (v, ok)
            };
            let (uv, uok) = pick(unk, &outs);
            let (kv, kok) = pick(kn, &ins);
            let seed: Vec<f64> = (0..kv.len()).map(|i| seeds[i % seeds.len()]).collect();
            let mut out = vec![f64::NAN; uv.len()];
            let null_u = unk.null_vr || unk.huge;
            let null_out = unk.null_values || unk.huge;
            let null_k = kn.null_vr || kn.huge;
            let null_seed = kn.null_values || kn.huge;
            let nu = if unk.huge { 1 << 40 } else { uv.len() };
            let nk = if kn.huge { 1 << 40 } else { kv.len() };
            // SAFETY: arrays of the announced counts, or NULL.
            let s = unsafe {
                (f.get_directional_derivative)(
                    c,
                    ptr_or_null(null_u, uv.as_ptr()),
                    nu,
                    ptr_or_null(null_k, kv.as_ptr()),
                    nk,
                    ptr_or_null(null_seed, seed.as_ptr()),
                    mut_or_null(null_out, out.as_mut_ptr()),
                )
            };
            let null_bad = (null_u || null_out) && nu > 0 || (null_k || null_seed) && nk > 0;
            let bad = null_bad || !uok || !kok || !seed.iter().all(|x| x.is_finite());
            // Huge finite seeds may overflow the derivative: an error then, never OK with inf.
            let huge_seed = seed.iter().any(|x| x.abs() > 1e100);
            let valid = !bad && !huge_seed;
            check(slot, &what, F::GetDirDer, s, valid, bad)?;
            if s == OK && out.iter().any(|x| !x.is_finite()) {
                return fail(format!("{what}: derivative OK with {out:?}"));
            }
        }
        Op::SetInDer(n) => {
            let vr = [0 as Vr; 2];
            let order = [1 as c_int; 2];
            let v = [0.0; 2];
            // SAFETY: arrays of 2 >= n elements.
            let s = unsafe {
                (f.set_real_input_derivatives)(c, vr.as_ptr(), *n, order.as_ptr(), v.as_ptr())
            };
            check(slot, &what, F::SetInDer, s, false, true)?;
        }
        Op::GetOutDer(n) => {
            let vr = [0 as Vr; 2];
            let order = [1 as c_int; 2];
            let mut v = [0.0; 2];
            // SAFETY: arrays of 2 >= n elements.
            let s = unsafe {
                (f.get_real_output_derivatives)(c, vr.as_ptr(), *n, order.as_ptr(), v.as_mut_ptr())
            };
            check(slot, &what, F::GetOutDer, s, false, true)?;
        }
        Op::DoStep(tp, h) => {
            let now = slot.m.t;
            let t = match tp {
                TimePick::Current => now,
                TimePick::WithinTolerance => now + 1e-12,
                TimePick::Past => now - 0.5,
                TimePick::Future => now + 0.5,
                TimePick::NaN => f64::NAN,
            };
            let bad_time = matches!(tp, TimePick::Past | TimePick::Future | TimePick::NaN);
            let bad_h = !(h.is_finite() && *h > 0.0);
            let past_stop = slot
                .m
                .stop
                .is_some_and(|s| t + h > s + 1e-9 * s.abs().max(1.0));
            let bad = bad_time || bad_h || past_stop;
            let before = slot.m.s;
            let s = slot.inst.step(t, *h);
            // A valid step may be discarded (random parameters can make a unit diverge) but is
            // never an error... unless a tunable parameter made the set inconsistent.
            check(slot, &what, F::DoStep, s, false, bad)?;
            let log_had = slot.discard_logged(u);
            if before == S::StepComplete {
                match s {
                    OK => slot.m.t = t + h,
                    DISCARD => {
                        slot.m.s = S::StepFailed;
                        let _ = log_had;
                    }
                    _ => {}
                }
            }
            // The time the unit reports is the model's.
            if matches!(slot.m.s, S::StepComplete | S::StepFailed) {
                let (st, lt) = slot.inst.last_successful_time();
                CALLS.fetch_add(1, Ordering::Relaxed);
                if st != OK || lt.to_bits() != slot.m.t.to_bits() {
                    return fail(format!(
                        "{what}: LastSuccessfulTime {st} {lt}, model {}",
                        slot.m.t
                    ));
                }
                slot.inst.take_log();
            }
        }
        Op::CancelStep => {
            // SAFETY: live component.
            let s = unsafe { (f.cancel_step)(c) };
            check(slot, &what, F::CancelStep, s, false, true)?;
        }
        Op::Status(func, kind, null) => {
            let mut st: c_int = -1;
            let mut r = f64::NAN;
            let mut i: c_int = -1;
            let mut sp: *const c_char = std::ptr::null();
            // SAFETY: writable outputs or NULL.
            let s = unsafe {
                match func {
                    0 => (f.get_status)(c, *kind, mut_or_null(*null, &mut st)),
                    1 => (f.get_real_status)(c, *kind, mut_or_null(*null, &mut r)),
                    2 => (f.get_integer_status)(c, *kind, mut_or_null(*null, &mut i)),
                    3 => (f.get_boolean_status)(c, *kind, mut_or_null(*null, &mut i)),
                    _ => (f.get_string_status)(c, *kind, mut_or_null(*null, &mut sp)),
                }
            };
            let before = slot.m.s;
            let answered = matches!((func, kind), (0, 0) | (1, 2) | (3, 3));
            check(slot, &what, F::Status, s, answered && !null, *null)?;
            if s == OK && allowed(F::Status, before) {
                match (func, kind) {
                    (1, 2) if r.to_bits() != slot.m.t.to_bits() => {
                        return fail(format!("{what}: LastSuccessfulTime {r} vs {}", slot.m.t));
                    }
                    (3, 3) if (i == 1) != (before == S::Terminated) => {
                        return fail(format!("{what}: Terminated {i} in {before:?}"));
                    }
                    // After SetFMUstate the last step status is the state's: OK or Discard.
                    (0, 0) if !(st == OK || st == DISCARD) => {
                        return fail(format!("{what}: DoStepStatus {st}"));
                    }
                    _ => {}
                }
            }
        }
        Op::Versions => {
            // SAFETY: no arguments; static strings.
            let (v, p) = unsafe { ((f.get_version)(), (f.get_types_platform)()) };
            // SAFETY: NUL-terminated static strings.
            let (v, p) = unsafe { (std::ffi::CStr::from_ptr(v), std::ffi::CStr::from_ptr(p)) };
            if v.to_bytes() != b"2.0" || p.to_bytes() != b"default" {
                return fail(format!("{what}: {v:?} {p:?}"));
            }
        }
        Op::FreeAndRecreate => {
            // States go with the instance; bytes survive (they are the master's).
            slot.states.clear();
            slot.inst.free();
            *slot = Slot {
                bytes: std::mem::take(&mut slot.bytes),
                ..Slot::new(u, "recreated")
            };
        }
        Op::BadInstantiate(k) => {
            let log: Box<Log> = Box::new(std::sync::Mutex::new(Vec::new()));
            let cb = callbacks(&log);
            let name = CString::new("bad").unwrap();
            let empty = CString::new("").unwrap();
            let wrong_guid = CString::new("{00000000-0000-0000-0000-000000000000}").unwrap();
            let loc = CString::new("file:///nonexistent%2G/%%/resources").unwrap();
            let (n, ty, g, l, cbp): (
                *const c_char,
                c_int,
                *const c_char,
                *const c_char,
                *const Callbacks,
            ) = match k {
                0 => (null(), CO_SIMULATION, u.guid.as_ptr(), null(), &*cb),
                1 => (empty.as_ptr(), CO_SIMULATION, u.guid.as_ptr(), null(), &*cb),
                2 => (
                    name.as_ptr(),
                    CO_SIMULATION,
                    wrong_guid.as_ptr(),
                    null(),
                    &*cb,
                ),
                3 => (name.as_ptr(), CO_SIMULATION, null(), null(), &*cb),
                // Model Exchange where the unit has none, else a type that is neither.
                4 => (
                    name.as_ptr(),
                    if u.model_exchange { 2 } else { 0 },
                    u.guid.as_ptr(),
                    null(),
                    &*cb,
                ),
                5 => (
                    name.as_ptr(),
                    CO_SIMULATION,
                    u.guid.as_ptr(),
                    null(),
                    null(),
                ),
                // A malformed resource location is only a warning.
                _ => (
                    name.as_ptr(),
                    CO_SIMULATION,
                    u.guid.as_ptr(),
                    loc.as_ptr(),
                    &*cb,
                ),
            };
            // SAFETY: valid or NULL strings; callbacks valid or NULL.
            let comp = unsafe { (f.instantiate)(n, ty, g, l, cbp, 0, 0) };
            CALLS.fetch_add(1, Ordering::Relaxed);
            let msgs = log.lock().unwrap().clone();
            if *k == 6 {
                if comp.is_null() {
                    return fail(format!("{what}: refused a bad resource location: {msgs:?}"));
                }
                // SAFETY: the component just made.
                unsafe { (f.free_instance)(comp) };
            } else {
                if !comp.is_null() {
                    // SAFETY: the component just made.
                    unsafe { (f.free_instance)(comp) };
                    return fail(format!("{what}: instantiated"));
                }
                if *k != 5 && !msgs.iter().any(|m| m.status == ERROR) {
                    return fail(format!("{what}: refused without a message: {msgs:?}"));
                }
            }
        }
    }
    Ok(())
}

fn sequence(u: &Unit, ops: &[(usize, Op)]) -> Result<(), TestCaseError> {
    SEQUENCES.fetch_add(1, Ordering::Relaxed);
    let mut slots = [Slot::new(u, "a"), Slot::new(u, "b")];
    for (which, op) in ops {
        run_op(u, &mut slots, *which, op)?;
    }
    for slot in &mut slots {
        for (p, _) in std::mem::take(&mut slot.states) {
            let s = slot.inst.free_state(p as StatePtr);
            if s != OK {
                return fail(format!("{}: freeing a live state answered {s}", u.model));
            }
        }
        slot.inst.free();
    }
    Ok(())
}

fn run(built: &Built, cases: u32, seed_name: &str) {
    let refs = references(built);
    for (k, u) in units(built).iter().enumerate() {
        let mut config = Config::with_cases(cases);
        config.failure_persistence = None;
        let mut runner = TestRunner::new_with_rng(
            config,
            proptest::test_runner::TestRng::from_seed(
                proptest::test_runner::RngAlgorithm::ChaCha,
                &seed(&format!("{seed_name}/{}", u.model)),
            ),
        );
        let strategy = prop::collection::vec((0usize..2, op()), 1..60);
        runner
            .run(&strategy, |ops| sequence(u, &ops))
            .unwrap_or_else(|e| panic!("{}: {e}", u.model));
        // A fresh instance still gives the reference.
        assert_eq!(
            reference_run(u, &[], 50),
            refs[k],
            "{}: the reference changed after the misuse",
            u.model
        );
    }
    eprintln!(
        "reliability_api: {} sequences, {} checked calls",
        SEQUENCES.load(Ordering::Relaxed),
        CALLS.load(Ordering::Relaxed)
    );
}

fn seed(name: &str) -> [u8; 32] {
    let mut s = [0u8; 32];
    for (i, b) in name.bytes().enumerate() {
        s[i % 32] = s[i % 32].wrapping_mul(31).wrapping_add(b);
    }
    s
}

fn cases(default: u32) -> u32 {
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

#[test]
fn generated_misuse_never_crashes_and_every_answer_is_allowed() {
    let Some(built) = testkit::built_units() else {
        return;
    };
    run(&built, cases(150), "short");
}

#[test]
#[ignore = "long: about 20000 sequences per unit"]
fn generated_misuse_long() {
    let Some(built) = testkit::built_units() else {
        return;
    };
    run(&built, cases(20_000), "long");
}

#[test]
fn rbfsmc_reference_torque_at_t0() {
    let Some(built) = testkit::built_units() else {
        return;
    };
    let u = Unit::load(&built, "RbfSmc");
    let inst = u.instance("t0", false);
    inst.init();
    let tau = inst.reals(&[u.vr("tau[1]"), u.vr("tau[2]"), u.vr("tau[3]")]);
    eprintln!("RbfSmc tau(0) = {tau:?}");
    assert!((tau[0] - 10.4).abs() < 1e-9, "{tau:?}");
}
