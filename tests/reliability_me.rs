//! The Model Exchange calls of the built units that declare it, through their C ABI: every ME
//! function in every state an ME instance reaches (allowed where docs/FMI.md section 4a says,
//! else fmi2Error with "illegal call sequence"), ME functions on a co-simulation instance and
//! co-simulation functions on an ME instance, NULL, wrongly counted and non-finite arguments
//! (fmi2Error with a message, the instance then recoverable by fmi2Reset), states outside the
//! model's domain (fmi2Discard, states kept), FMU states get/set/serialize on the ME side, and
//! the event indicators (their count as declared, their values where the model switches) and
//! the event update fmi2NewDiscreteStates reports.
#![cfg(all(
    target_os = "linux",
    any(target_arch = "x86_64", target_arch = "aarch64")
))]

mod reliability_common;

use reliability_common::*;
use std::ptr::{null, null_mut};

const MODEL_EXCHANGE: i32 = 0;

/// The states an ME instance is driven to.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Mode {
    Instantiated,
    Initialization,
    Event,
    ContinuousTime,
    Terminated,
}

const MODES: [Mode; 5] = [
    Mode::Instantiated,
    Mode::Initialization,
    Mode::Event,
    Mode::ContinuousTime,
    Mode::Terminated,
];

/// The ME functions, each called with valid arguments.
#[derive(Clone, Copy, Debug)]
enum Call {
    SetTime,
    SetContinuousStates,
    GetDerivatives,
    GetEventIndicators,
    GetContinuousStates,
    GetNominals,
    EnterEventMode,
    NewDiscreteStates,
    EnterContinuousTimeMode,
    CompletedIntegratorStep,
}

const CALLS: [Call; 10] = [
    Call::SetTime,
    Call::SetContinuousStates,
    Call::GetDerivatives,
    Call::GetEventIndicators,
    Call::GetContinuousStates,
    Call::GetNominals,
    Call::EnterEventMode,
    Call::NewDiscreteStates,
    Call::EnterContinuousTimeMode,
    Call::CompletedIntegratorStep,
];

/// Where FMI 2.0 (and docs/FMI.md section 4a) allows each call.
fn allowed(call: Call, mode: Mode) -> bool {
    use Mode::*;
    match call {
        Call::SetTime | Call::EnterEventMode => matches!(mode, Event | ContinuousTime),
        Call::SetContinuousStates | Call::CompletedIntegratorStep => mode == ContinuousTime,
        Call::GetDerivatives | Call::GetEventIndicators | Call::GetContinuousStates => {
            mode != Instantiated
        }
        Call::GetNominals => true,
        Call::NewDiscreteStates | Call::EnterContinuousTimeMode => mode == Event,
    }
}

/// The units of `built` that declare Model Exchange.
fn me_units(built: &Built) -> Vec<Unit> {
    built
        .units()
        .iter()
        .map(|m| Unit::load(built, m))
        .filter(|u| u.model_exchange)
        .collect()
}

fn me(u: &Unit) -> MeFns {
    u.me.unwrap_or_else(|| panic!("{}: declares ME but lacks the functions", u.model))
}

/// The number of continuous states (the derivative rows `der(...)`).
fn nx(u: &Unit) -> usize {
    u.vars.iter().filter(|v| v.name.starts_with("der(")).count()
}

fn instance<'u>(u: &'u Unit, mode: Mode) -> Inst<'u> {
    let inst = u
        .try_instance_as("me", false, MODEL_EXCHANGE)
        .unwrap_or_else(|log| panic!("{}: ME instantiate failed: {log:?}", u.model));
    let f = me(u);
    if mode == Mode::Instantiated {
        return inst;
    }
    assert_eq!(inst.setup(0.0), OK);
    assert_eq!(inst.enter(), OK);
    if mode == Mode::Initialization {
        return inst;
    }
    assert_eq!(inst.exit(), OK, "{}: {:?}", u.model, inst.take_log());
    if mode == Mode::Event {
        return inst;
    }
    // SAFETY: live component.
    assert_eq!(unsafe { (f.enter_continuous_time_mode)(inst.c) }, OK);
    if mode == Mode::ContinuousTime {
        return inst;
    }
    // SAFETY: live component.
    assert_eq!(unsafe { (u.f.terminate)(inst.c) }, OK);
    inst
}

/// Calls `call` with valid arguments.
fn call(u: &Unit, inst: &Inst, call: Call) -> i32 {
    let f = me(u);
    let n = nx(u);
    let mut x = vec![0.0; n];
    let mut z = vec![0.0; u.event_indicators];
    let mut info = EventInfo::default();
    let (mut enter, mut stop) = (0, 0);
    // SAFETY: a live component and arrays of the counts given.
    unsafe {
        match call {
            Call::SetTime => (f.set_time)(inst.c, 0.0),
            Call::SetContinuousStates => (f.set_continuous_states)(inst.c, x.as_ptr(), n),
            Call::GetDerivatives => (f.get_derivatives)(inst.c, x.as_mut_ptr(), n),
            Call::GetEventIndicators => {
                (f.get_event_indicators)(inst.c, z.as_mut_ptr(), u.event_indicators)
            }
            Call::GetContinuousStates => (f.get_continuous_states)(inst.c, x.as_mut_ptr(), n),
            Call::GetNominals => (f.get_nominals)(inst.c, x.as_mut_ptr(), n),
            Call::EnterEventMode => (f.enter_event_mode)(inst.c),
            Call::NewDiscreteStates => (f.new_discrete_states)(inst.c, &mut info),
            Call::EnterContinuousTimeMode => (f.enter_continuous_time_mode)(inst.c),
            Call::CompletedIntegratorStep => {
                (f.completed_integrator_step)(inst.c, 1, &mut enter, &mut stop)
            }
        }
    }
}

fn logged(inst: &Inst, needle: &str) -> bool {
    inst.take_log()
        .iter()
        .any(|m| m.status == ERROR && m.text.contains(needle))
}

#[test]
fn every_model_exchange_call_is_allowed_exactly_where_fmi_says() {
    let Some(built) = testkit::built_units() else {
        return;
    };
    let units = me_units(&built);
    assert_eq!(units.len(), 2, "RobotArm3 and VanDerPol declare ME");
    for u in &units {
        for mode in MODES {
            for c in CALLS {
                let inst = instance(u, mode);
                let status = call(u, &inst, c);
                if allowed(c, mode) {
                    assert_eq!(
                        status,
                        OK,
                        "{} {c:?} in {mode:?}: {:?}",
                        u.model,
                        inst.take_log()
                    );
                } else {
                    assert_eq!(status, ERROR, "{} {c:?} in {mode:?}", u.model);
                    assert!(
                        logged(&inst, "illegal call sequence"),
                        "{} {c:?} in {mode:?}: no message",
                        u.model
                    );
                }
            }
            // Co-simulation calls are not part of an ME instance's life.
            let inst = instance(u, mode);
            // SAFETY: live component.
            assert_eq!(unsafe { (u.f.do_step)(inst.c, 0.0, 1e-3, 1) }, ERROR);
            let inst = instance(u, mode);
            let mut status = OK;
            // SAFETY: live component, valid out pointer.
            let answer = unsafe { (u.f.get_status)(inst.c, 0, &mut status) };
            assert_eq!(answer, ERROR, "{} fmi2GetStatus in {mode:?}", u.model);
        }
    }
}

#[test]
fn model_exchange_calls_on_a_co_simulation_instance_are_refused() {
    let Some(built) = testkit::built_units() else {
        return;
    };
    for u in &me_units(&built) {
        // In a state both interfaces share, the interface is what refuses.
        let inst = u.instance("cs", false);
        assert_eq!(inst.setup(0.0), OK);
        assert_eq!(inst.enter(), OK);
        assert_eq!(call(u, &inst, Call::GetDerivatives), ERROR);
        assert!(
            logged(&inst, "instantiated for Co-Simulation"),
            "{}",
            u.model
        );
        // After initialization, the state machine.
        let inst = u.instance("cs", false);
        inst.init();
        assert_eq!(call(u, &inst, Call::SetTime), ERROR);
        assert!(logged(&inst, "illegal call sequence"), "{}", u.model);
    }
}

#[test]
fn null_wrongly_counted_and_non_finite_arguments_are_refused() {
    let Some(built) = testkit::built_units() else {
        return;
    };
    for u in &me_units(&built) {
        let f = me(u);
        let n = nx(u);
        let good = vec![0.1; n];
        let mut out = vec![0.0; n + 1];
        type Bad = Box<dyn Fn(&Inst) -> i32>;
        let cases: Vec<(&str, &str, Bad)> = vec![
            // SAFETY (every case): a live component; the arrays hold what the count says
            // unless the case is about a NULL array.
            (
                "SetTime NaN",
                "not finite",
                Box::new(move |i| unsafe { (f.set_time)(i.c, f64::NAN) }),
            ),
            (
                "SetTime inf",
                "not finite",
                Box::new(move |i| unsafe { (f.set_time)(i.c, f64::INFINITY) }),
            ),
            (
                "SetContinuousStates NULL",
                "NULL",
                Box::new(move |i| unsafe { (f.set_continuous_states)(i.c, null(), n) }),
            ),
            ("SetContinuousStates nx + 1", "continuous states", {
                let x = vec![0.0; n + 1];
                Box::new(move |i| unsafe { (f.set_continuous_states)(i.c, x.as_ptr(), n + 1) })
            }),
            ("SetContinuousStates NaN", "not finite", {
                let mut x = good.clone();
                x[n - 1] = f64::NAN;
                Box::new(move |i| unsafe { (f.set_continuous_states)(i.c, x.as_ptr(), n) })
            }),
            ("SetContinuousStates -inf", "not finite", {
                let mut x = good.clone();
                x[0] = f64::NEG_INFINITY;
                Box::new(move |i| unsafe { (f.set_continuous_states)(i.c, x.as_ptr(), n) })
            }),
            (
                "GetDerivatives NULL",
                "NULL",
                Box::new(move |i| unsafe { (f.get_derivatives)(i.c, null_mut(), n) }),
            ),
            (
                "GetDerivatives nx 0",
                "continuous states",
                Box::new(move |i| unsafe { (f.get_derivatives)(i.c, null_mut(), 0) }),
            ),
            (
                "GetContinuousStates NULL",
                "NULL",
                Box::new(move |i| unsafe { (f.get_continuous_states)(i.c, null_mut(), n) }),
            ),
            (
                "GetNominals nx - 1",
                "continuous states",
                Box::new(move |i| {
                    let mut x = vec![0.0; n];
                    unsafe { (f.get_nominals)(i.c, x.as_mut_ptr(), n - 1) }
                }),
            ),
            ("GetEventIndicators ni + 1", "event indicators", {
                let nz = u.event_indicators;
                Box::new(move |i| {
                    let mut z = vec![0.0; nz + 1];
                    unsafe { (f.get_event_indicators)(i.c, z.as_mut_ptr(), nz + 1) }
                })
            }),
            (
                "CompletedIntegratorStep NULL",
                "NULL",
                Box::new(move |i| unsafe {
                    (f.completed_integrator_step)(i.c, 1, null_mut(), null_mut())
                }),
            ),
        ];
        for (what, needle, bad) in &cases {
            let inst = instance(u, Mode::ContinuousTime);
            assert_eq!(bad(&inst), ERROR, "{} {what}", u.model);
            assert!(
                logged(&inst, needle),
                "{} {what}: no message naming `{needle}`",
                u.model
            );
            // Error state: only the recovery functions; fmi2Reset starts over.
            assert_eq!(call(u, &inst, Call::SetTime), ERROR, "{} {what}", u.model);
            // SAFETY: live component.
            assert_eq!(unsafe { (u.f.reset)(inst.c) }, OK, "{} {what}", u.model);
            assert_eq!(call(u, &inst, Call::GetNominals), OK);
        }
        if u.event_indicators > 0 {
            let nz = u.event_indicators;
            for (what, status) in [
                // SAFETY: a live component; the NULL array is the case.
                ("NULL", unsafe {
                    let inst = instance(u, Mode::ContinuousTime);
                    let s = (f.get_event_indicators)(inst.c, null_mut(), nz);
                    assert!(logged(&inst, "NULL"), "{} GetEventIndicators NULL", u.model);
                    s
                }),
                // SAFETY: a live component; the count 0 is the case (NULL allowed then).
                ("ni 0", unsafe {
                    let inst = instance(u, Mode::ContinuousTime);
                    let s = (f.get_event_indicators)(inst.c, null_mut(), 0);
                    assert!(logged(&inst, "event indicators"), "{} ni 0", u.model);
                    s
                }),
            ] {
                assert_eq!(status, ERROR, "{} GetEventIndicators {what}", u.model);
            }
        }
        let inst = instance(u, Mode::Event);
        // SAFETY: a live component; the NULL event info is the case.
        assert_eq!(
            unsafe { (f.new_discrete_states)(inst.c, null_mut()) },
            ERROR
        );
        assert!(logged(&inst, "NULL"), "{}", u.model);
        // A NULL or freed component.
        // SAFETY: NULL is answered without being dereferenced.
        assert_eq!(unsafe { (f.set_time)(null_mut(), 0.0) }, ERROR);
        // SAFETY: as above.
        assert_eq!(
            unsafe { (f.get_derivatives)(null_mut(), out.as_mut_ptr(), n) },
            ERROR
        );
    }
}

fn states(u: &Unit, inst: &Inst) -> Vec<f64> {
    let mut x = vec![0.0; nx(u)];
    // SAFETY: live component, `x` holds nx values.
    assert_eq!(
        unsafe { (me(u).get_continuous_states)(inst.c, x.as_mut_ptr(), x.len()) },
        OK
    );
    x
}

fn derivatives(u: &Unit, inst: &Inst) -> Vec<f64> {
    let mut dx = vec![0.0; nx(u)];
    // SAFETY: live component, `dx` holds nx values.
    let status = unsafe { (me(u).get_derivatives)(inst.c, dx.as_mut_ptr(), dx.len()) };
    assert_eq!(status, OK, "{}: {:?}", u.model, inst.take_log());
    dx
}

fn set(u: &Unit, inst: &Inst, t: f64, x: &[f64]) {
    let f = me(u);
    // SAFETY: live component, `x` holds nx values.
    unsafe {
        assert_eq!((f.set_time)(inst.c, t), OK);
        assert_eq!((f.set_continuous_states)(inst.c, x.as_ptr(), x.len()), OK);
    }
}

#[test]
fn states_outside_the_domain_are_discarded_and_the_states_kept() {
    let Some(built) = testkit::built_units() else {
        return;
    };
    let arm = Unit::load(&built, "RobotArm3");
    let inst = instance(&arm, Mode::ContinuousTime);
    let before = states(&arm, &inst);
    let far = vec![2000.0; nx(&arm)];
    // SAFETY: live component, `far` holds nx values.
    let status = unsafe { (me(&arm).set_continuous_states)(inst.c, far.as_ptr(), far.len()) };
    assert_eq!(status, DISCARD);
    assert!(inst.take_log().iter().any(|m| m.status == DISCARD));
    assert_eq!(states(&arm, &inst), before);
    // The instance goes on.
    derivatives(&arm, &inst);
}

#[test]
fn fmu_states_restore_the_model_exchange_time_and_states() {
    let Some(built) = testkit::built_units() else {
        return;
    };
    for u in &me_units(&built) {
        let inst = instance(u, Mode::ContinuousTime);
        let x1: Vec<f64> = (0..nx(u)).map(|k| 0.1 + 0.05 * k as f64).collect();
        set(u, &inst, 0.37, &x1);
        let d1 = derivatives(u, &inst);
        let saved = inst.get_state();
        let bytes = inst.serialize(saved);
        let x2: Vec<f64> = x1.iter().map(|v| -v).collect();
        set(u, &inst, 1.5, &x2);
        assert_ne!(states(u, &inst), x1);
        assert_eq!(inst.set_state(saved), OK);
        assert_eq!(states(u, &inst), x1, "{}", u.model);
        assert_eq!(
            derivatives(u, &inst),
            d1,
            "{}: time or inputs not restored",
            u.model
        );
        // Still in Continuous-Time Mode.
        set(u, &inst, 0.4, &x1);
        assert_eq!(inst.free_state(saved), OK);
        // Serialized: into a fresh ME instance, before initialization.
        let other = instance(u, Mode::Instantiated);
        let (status, p) = other.deserialize(&bytes);
        assert_eq!(status, OK, "{}: {:?}", u.model, other.take_log());
        assert_eq!(other.set_state(p), OK);
        assert_eq!(states(u, &other), x1);
        assert_eq!(derivatives(u, &other), d1, "{}", u.model);
        set(u, &other, 0.5, &x2);
        assert_eq!(other.free_state(p), OK);
        // Not into a co-simulation instance: the state is one only ME reaches.
        let cs = u.instance("cs", false);
        let (status, _) = cs.deserialize(&bytes);
        assert_eq!(status, ERROR, "{}", u.model);
        assert!(logged(&cs, "other interface"), "{}", u.model);
    }
}

/// A tunable parameter set in Event Mode reaches the derivatives, as a set between
/// co-simulation steps reaches the next step (the runtime calls the model's `tuned`): RobotArm3
/// with g = 0 set after initialization has the derivatives of one initialized with g = 0.
#[test]
fn a_tunable_set_in_event_mode_reaches_the_derivatives() {
    let Some(built) = testkit::built_units() else {
        return;
    };
    let u = Unit::load(&built, "RobotArm3");
    assert!(u.model_exchange, "RobotArm3 declares ME");
    let f = me(&u);
    let derivatives = |inst: &Inst| {
        let mut dx = vec![0.0; nx(&u)];
        // SAFETY: live component, dx holds nx values.
        assert_eq!(
            unsafe { (f.get_derivatives)(inst.c, dx.as_mut_ptr(), dx.len()) },
            OK
        );
        dx
    };
    let g = u.vr("g");
    let late = instance(&u, Mode::Event);
    let before = derivatives(&late);
    assert_eq!(late.set_reals(&[g], &[0.0]), OK, "{:?}", late.take_log());
    let after = derivatives(&late);
    let early = u
        .try_instance_as("me", false, MODEL_EXCHANGE)
        .unwrap_or_else(|log| panic!("ME instantiate failed: {log:?}"));
    assert_eq!(early.setup(0.0), OK);
    assert_eq!(early.set_reals(&[g], &[0.0]), OK);
    assert_eq!(early.enter(), OK);
    assert_eq!(early.exit(), OK);
    assert_ne!(before, after, "g enters the accelerations");
    assert_eq!(after, derivatives(&early));
}

fn event_indicators(u: &Unit, inst: &Inst) -> Vec<f64> {
    let mut z = vec![0.0; u.event_indicators];
    // SAFETY: live component, `z` holds ni values.
    let status = unsafe { (me(u).get_event_indicators)(inst.c, z.as_mut_ptr(), z.len()) };
    assert_eq!(status, OK, "{}: {:?}", u.model, inst.take_log());
    z
}

/// The declared number of event indicators: RobotArm3 one per joint, VanDerPol, whose
/// equations do not switch, none. In Initialization Mode the arm's are its velocities (0 at
/// rest); an event update there at rest without gravity and disturbance leaves every joint
/// stuck and raises no flag.
#[test]
fn event_indicators_are_declared_and_an_event_update_at_rest_changes_nothing() {
    let Some(built) = testkit::built_units() else {
        return;
    };
    for u in &me_units(&built) {
        let expected = if u.model == "RobotArm3" { 3 } else { 0 };
        assert_eq!(u.event_indicators, expected, "{}", u.model);
        let inst = instance(u, Mode::Initialization);
        let z0 = event_indicators(u, &inst);
        assert!(z0.iter().all(|z| *z == 0.0), "{}: at rest: {z0:?}", u.model);
        let inst = instance(u, Mode::Event);
        let x = states(u, &inst);
        if expected == 3 {
            unforced(u, &inst);
        }
        assert_eq!(new_discrete_states(u, &inst), [0; 5], "{}", u.model);
        assert_eq!(states(u, &inst), x, "{}", u.model);
        if expected == 3 {
            assert_eq!(
                event_indicators(u, &inst),
                [3.0; 3],
                "stuck: fc - |holding torque|"
            );
        }
    }
}

/// RobotArm3 without gravity and disturbance (tunables set in Event Mode).
fn unforced(u: &Unit, inst: &Inst) {
    let vrs: Vec<Vr> = ["g", "alpha[1]", "alpha[2]", "alpha[3]"]
        .iter()
        .map(|n| u.vr(n))
        .collect();
    assert_eq!(inst.set_reals(&vrs, &[0.0; 4]), OK, "{:?}", inst.take_log());
}

/// fmi2EnterEventMode (where not in it) and one fmi2NewDiscreteStates: its flags (discrete
/// states needed, terminate, nominals changed, values changed, next event time defined).
fn new_discrete_states(u: &Unit, inst: &Inst) -> [i32; 5] {
    let f = me(u);
    let mut info = EventInfo {
        values_changed: 7,
        ..EventInfo::default()
    };
    // SAFETY: live component, valid out pointer.
    unsafe {
        assert_eq!((f.enter_event_mode)(inst.c), OK);
        assert_eq!((f.new_discrete_states)(inst.c, &mut info), OK);
    }
    [
        info.new_discrete_states_needed,
        info.terminate_simulation,
        info.nominals_changed,
        info.values_changed,
        info.next_event_time_defined,
    ]
}

fn continuous_time(u: &Unit, inst: &Inst) {
    // SAFETY: live component.
    assert_eq!(unsafe { (me(u).enter_continuous_time_mode)(inst.c) }, OK);
}

/// RobotArm3's friction events (docs/MODEL.md section 1, docs/FMI.md section 4a): a stuck
/// joint's indicator is its friction reserve `fc - |holding torque|`; past it the joint breaks
/// away in the direction of the torque; a sliding joint's indicator is its velocity in the
/// direction of its mode; where it crosses 0 with a torque the friction can hold, the joint
/// sticks and the update sets its velocity to 0 (valuesOfContinuousStatesChanged). The modes
/// are in the FMU state: restored by fmi2SetFMUstate and through a serialized state, and a
/// serialized state with impossible modes is refused.
#[test]
fn friction_modes_stick_break_away_and_survive_fmu_states() {
    let Some(built) = testkit::built_units() else {
        return;
    };
    let u = Unit::load(&built, "RobotArm3");
    assert!(u.model_exchange, "RobotArm3 declares ME");
    let u = &u;
    let tau3 = u.vr("tau[3]");
    let inst = instance(u, Mode::Event);
    unforced(u, &inst);
    assert_eq!(new_discrete_states(u, &inst), [0; 5]);
    continuous_time(u, &inst);
    // Stuck, 4 N m on joint 3 (fc = 3): its indicator goes negative, it does not move yet.
    assert_eq!(inst.set_reals(&[tau3], &[4.0]), OK);
    assert_eq!(event_indicators(u, &inst), [3.0, 3.0, -1.0]);
    assert_eq!(derivatives(u, &inst), [0.0; 6]);
    // The event: joint 3 breaks away forwards, at dq = 0 (its new indicator 0).
    assert_eq!(new_discrete_states(u, &inst), [0; 5]);
    let z = event_indicators(u, &inst);
    assert_eq!(z[2], 0.0);
    assert!(z[0] > 0.0 && z[1] > 0.0, "{z:?}");
    let d = derivatives(u, &inst);
    assert!(d[5] > 0.0 && d[3] == 0.0 && d[4] == 0.0, "{d:?}");
    continuous_time(u, &inst);
    let mut x = states(u, &inst);
    x[5] = 0.2;
    set(u, &inst, 0.1, &x);
    assert_eq!(event_indicators(u, &inst)[2], 0.2);
    let (saved_z, saved_d) = (event_indicators(u, &inst), derivatives(u, &inst));
    let saved = inst.get_state();
    let bytes = inst.serialize(saved);
    // It slows to a stop against 1 N m forwards... and sticks: dq[3] set to 0.
    assert_eq!(inst.set_reals(&[tau3], &[1.0]), OK);
    let mut y = x.clone();
    y[5] = -1e-9;
    set(u, &inst, 0.2, &y);
    assert!(event_indicators(u, &inst)[2] < 0.0);
    assert_eq!(new_discrete_states(u, &inst), [0, 0, 0, 1, 0]);
    y[5] = 0.0;
    assert_eq!(states(u, &inst), y);
    assert_eq!(event_indicators(u, &inst)[2], 2.0, "stuck, holding 1 N m");
    // fmi2SetFMUstate brings back the sliding mode (and the input).
    assert_eq!(inst.set_state(saved), OK);
    assert_eq!(
        (event_indicators(u, &inst), derivatives(u, &inst)),
        (saved_z.clone(), saved_d.clone())
    );
    assert_eq!(inst.free_state(saved), OK);
    // So does a serialized state, in a fresh instance.
    let other = instance(u, Mode::Instantiated);
    let (status, p) = other.deserialize(&bytes);
    assert_eq!(status, OK, "{:?}", other.take_log());
    assert_eq!(other.set_state(p), OK);
    assert_eq!(
        (event_indicators(u, &other), derivatives(u, &other)),
        (saved_z, saved_d)
    );
    assert_eq!(other.free_state(p), OK);
    // The modes [0, 0, 1] (postcard: Some, three i8) and friction_events = true, once in the
    // payload: altered and resealed, they are refused.
    let modes = [1u8, 0, 0, 1, 1];
    let at: Vec<usize> = (0..bytes.len() - 5)
        .filter(|&i| bytes[i..i + 5] == modes)
        .collect();
    assert_eq!(at.len(), 1, "the modes are not found once in the state");
    for (with, needle) in [
        ([1u8, 0, 0, 5, 1], "each must be -1, 0 or 1"),
        ([1, 0, 0, 0, 1], "joint 3 is stuck but dq[3] = 0.2"),
        ([1, 0, 0, 1, 0], "without a run with friction_events"),
    ] {
        let mut b = bytes.clone();
        b[at[0]..at[0] + 5].copy_from_slice(&with);
        reseal(&mut b);
        let victim = instance(u, Mode::Instantiated);
        let (status, _) = victim.deserialize(&b);
        assert_eq!(status, ERROR, "{with:?} accepted");
        assert!(
            logged(&victim, needle),
            "{with:?}: no message with {needle:?}"
        );
    }
}
