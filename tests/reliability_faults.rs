//! Numerical faults and hostile state bytes on the three built units, through their C ABI
//! (issue 5).
//!
//! Numerical faults: a step that would make the state non-finite or leave its bounds answers
//! fmi2Discard with a logged message, keeps the last good state, and fmi2GetRealStatus
//! (fmi2LastSuccessfulTime) answers the time of that state; no output is ever non-finite with
//! an fmi2OK answer, whatever finite value an input gets.
//!
//! Hostile state bytes: every truncation, every single-bit flip, a foreign format version, a
//! foreign model, trailing bytes and an oversized count are refused with fmi2Error and a
//! message; a seeded loop of payload mutations re-sealed with a valid checksum (what an
//! attacker who knows the format can write) never crashes the unit, never brings it to
//! fmi2Fatal and never gives a non-finite output with fmi2OK.
#![cfg(all(
    target_os = "linux",
    any(target_arch = "x86_64", target_arch = "aarch64")
))]

mod reliability_common;

use fmi_runtime::envelope::FORMAT_VERSION;
use reliability_common::*;
use std::sync::atomic::{AtomicUsize, Ordering};
use testkit::mutate::Rng;

static HOSTILE: AtomicUsize = AtomicUsize::new(0);

fn has(log: &[Msg], status: i32, needle: &str) -> bool {
    log.iter()
        .any(|m| m.status == status && m.text.contains(needle))
}

/// Steps `inst` from `t` by `h` until a step is discarded (at most `max` steps); checks the
/// discard contract and returns the time it stopped at.
fn step_until_discard(inst: &Inst<'_>, outs: &[Vr], h: f64, max: usize) -> f64 {
    let mut t = 0.0;
    let mut before = inst.reals(outs);
    for _ in 0..max {
        let s = inst.step(t, h);
        let log = inst.take_log();
        match s {
            OK => {
                t += h;
                let y = inst.reals(outs);
                assert!(
                    y.iter().all(|x| x.is_finite()),
                    "{}: OK step with outputs {y:?}",
                    inst.unit.model
                );
                before = y;
            }
            DISCARD => {
                assert!(
                    has(&log, DISCARD, "discarded"),
                    "{}: discard without a message: {log:?}",
                    inst.unit.model
                );
                // The last good state is kept: the same outputs, the same time.
                let after = inst.reals(outs);
                assert_eq!(
                    before.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
                    after.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
                    "{}: outputs changed by a discarded step",
                    inst.unit.model
                );
                assert_eq!(inst.last_successful_time(), (OK, t), "{}", inst.unit.model);
                // StepFailed: no further step, but terminate is fine.
                assert_eq!(inst.step(t, h), ERROR);
                assert!(has(&inst.take_log(), ERROR, "illegal call sequence"));
                return t;
            }
            other => panic!("{}: step at {t} answered {other}: {log:?}", inst.unit.model),
        }
    }
    panic!("{}: no discard within {max} steps", inst.unit.model);
}

/// The weights grow linearly in Gamma (W' = Gamma phi r): with Gamma at the top of the range
/// they overflow after some steps, and that step is discarded. (An absurd but finite torque, as
/// Gamma = 1e12 gives, is not refused: the controllers have no physical torque bound.)
#[test]
fn rbfsmc_with_an_absurd_gamma_discards_and_keeps_the_last_good_state() {
    let Some(built) = testkit::built_units() else {
        return;
    };
    let u = Unit::load(&built, "RbfSmc");
    let inst = u.instance("gamma", true);
    assert_eq!(inst.set_reals(&[u.vr("Gamma")], &[f64::MAX]), OK);
    inst.init();
    // A large tracking error drives the adaptation.
    let q = [u.vr("q[1]"), u.vr("q[2]"), u.vr("q[3]")];
    assert_eq!(inst.set_reals(&q, &[1.0, -1.0, 0.5]), OK);
    let t = step_until_discard(&inst, &outputs(&u), 0.5, 2000);
    eprintln!("RbfSmc Gamma=MAX: discarded after t = {t}");
}

#[test]
fn rbfsmc_with_gamma_1e12_never_gives_non_finite_outputs() {
    let Some(built) = testkit::built_units() else {
        return;
    };
    let u = Unit::load(&built, "RbfSmc");
    let inst = u.instance("gamma12", true);
    assert_eq!(inst.set_reals(&[u.vr("Gamma")], &[1e12]), OK);
    inst.init();
    let q = [u.vr("q[1]"), u.vr("q[2]"), u.vr("q[3]")];
    assert_eq!(inst.set_reals(&q, &[3.0, -3.0, 2.0]), OK);
    let outs = outputs(&u);
    let mut t = 0.0;
    for _ in 0..2000 {
        match inst.step(t, 1e-2) {
            OK => {
                t += 1e-2;
                let y = inst.reals(&outs);
                assert!(y.iter().all(|x| x.is_finite()), "{y:?}");
            }
            DISCARD => {
                assert_eq!(inst.last_successful_time(), (OK, t));
                break;
            }
            s => panic!("{s}: {:?}", inst.take_log()),
        }
    }
}

#[test]
fn robotarm3_with_a_huge_torque_discards_and_keeps_the_last_good_state() {
    let Some(built) = testkit::built_units() else {
        return;
    };
    let u = Unit::load(&built, "RobotArm3");
    let inst = u.instance("tau", true);
    inst.init();
    let outs = outputs(&u);
    // A few good steps first, so the kept state is not the start.
    for k in 0..5 {
        assert_eq!(inst.step(k as f64 * 1e-3, 1e-3), OK);
    }
    let tau = [u.vr("tau[1]"), u.vr("tau[2]"), u.vr("tau[3]")];
    assert_eq!(inst.set_reals(&tau, &[1e12, -1e12, 1e12]), OK);
    let before = inst.reals(&outs);
    let t = 5e-3;
    assert_eq!(inst.step(t, 1e-3), DISCARD);
    let log = inst.take_log();
    assert!(has(&log, DISCARD, "discarded"), "{log:?}");
    assert_eq!(inst.reals(&outs), before);
    assert_eq!(inst.last_successful_time(), (OK, t));
    // The kept state is usable: an FMU state taken now restores and steps on with sane input.
    let p = inst.get_state();
    assert_eq!(inst.set_state(p), OK);
    assert_eq!(inst.free_state(p), OK);
    // SAFETY: live component.
    assert_eq!(unsafe { (u.f.terminate)(inst.c) }, OK);
}

#[test]
fn robotarm3_diverging_parameters_discard() {
    let Some(built) = testkit::built_units() else {
        return;
    };
    // A featherweight arm with a large disturbance: the state leaves |x| <= 1000.
    let u = Unit::load(&built, "RobotArm3");
    let inst = u.instance("light", true);
    for name in ["m[1]", "m[2]", "m[3]", "J[1]", "J[2]", "J[3]"] {
        assert_eq!(inst.set_reals(&[u.vr(name)], &[1e-9]), OK, "{name}");
    }
    assert_eq!(inst.set_int(u.vr("disturbance"), 3), OK);
    inst.init();
    let t = step_until_discard(&inst, &outputs(&u), 1e-2, 1000);
    eprintln!("RobotArm3 light arm: discarded after t = {t}");
}

/// Every input of every unit set to large finite values: each output read with fmi2OK is
/// finite, each step is OK or Discard (never Error or Fatal, never NaN with OK).
#[test]
fn huge_finite_inputs_never_give_non_finite_outputs_with_ok() {
    let Some(built) = testkit::built_units() else {
        return;
    };
    let mut rng = Rng(0x5eed);
    let mut faults = 0;
    for &model in built.units() {
        let u = Unit::load(&built, model);
        let inputs = u.with_causality(model_description::Causality::Input);
        let outs = outputs(&u);
        for case in 0..40 {
            let inst = u.instance("huge", false);
            inst.init();
            let mut t = 0.0;
            for _ in 0..5 {
                let v: Vec<f64> = inputs
                    .iter()
                    .map(|_| match rng.below(6) {
                        0 => 1e308,
                        1 => -1e300,
                        2 => 1e150,
                        3 => f64::MAX,
                        4 => 1e-300,
                        _ => (rng.below(2000) as f64 - 1000.0) * 1e3,
                    })
                    .collect();
                faults += 1;
                assert_eq!(inst.set_reals(&inputs, &v), OK);
                let mut y = vec![0.0; outs.len()];
                let s = inst.get_reals(&outs, &mut y);
                let log = inst.take_log();
                assert!(
                    s == ERROR || s == OK && y.iter().all(|x| x.is_finite()),
                    "{model} case {case}: GetReal {s} with {y:?} for inputs {v:?}; {log:?}"
                );
                if s != OK {
                    assert!(log.iter().any(|m| m.status == ERROR), "{log:?}");
                    break;
                }
                match inst.step(t, 1e-3) {
                    OK => t += 1e-3,
                    DISCARD => {
                        assert_eq!(inst.last_successful_time(), (OK, t));
                        break;
                    }
                    s => panic!("{model}: step {s}: {:?}", inst.take_log()),
                }
            }
        }
    }
    eprintln!("huge inputs: {faults} faults injected");
}

#[test]
fn overflowing_exact_directional_derivatives_are_errors() {
    let Some(built) = testkit::built_units() else {
        return;
    };
    for model in ["RbfSmc", "FuzzySmc"] {
        let u = Unit::load(&built, model);
        let inst = u.instance("dd", false);
        inst.init();
        let (unknown, known, seed) = (u.vr("tau[1]"), u.vr("q[1]"), 1e308);
        let mut d = 0.0;
        // SAFETY: arrays of one element each.
        let s = unsafe {
            (u.f.get_directional_derivative)(inst.c, &unknown, 1, &known, 1, &seed, &mut d)
        };
        let log = inst.take_log();
        assert_eq!(s, ERROR, "{model}: {d}");
        assert!(has(&log, ERROR, "fmi2GetDirectionalDerivative"), "{log:?}");
    }
}

// ---- hostile state bytes ----

/// A serialized state of `u` after a few steps.
fn state_bytes<'u>(u: &'u Unit) -> (Inst<'u>, Vec<u8>) {
    let inst = u.instance("bytes", false);
    inst.init();
    for k in 0..3 {
        assert_eq!(inst.step(k as f64 * 1e-3, 1e-3), OK);
    }
    let p = inst.get_state();
    let bytes = inst.serialize(p);
    assert_eq!(inst.free_state(p), OK);
    (inst, bytes)
}

/// Deserializes on a fresh instance (an fmi2Error moves the instance to Error); returns the
/// status and the log.
fn try_bytes(u: &Unit, bytes: &[u8]) -> (i32, Vec<Msg>) {
    HOSTILE.fetch_add(1, Ordering::Relaxed);
    let inst = u.instance("victim", false);
    let (s, p) = inst.deserialize(bytes);
    if s == OK {
        assert_eq!(inst.free_state(p), OK);
    }
    (s, inst.take_log())
}

fn refused(u: &Unit, bytes: &[u8], what: &str) {
    let (s, log) = try_bytes(u, bytes);
    assert_eq!(s, ERROR, "{}: {what} accepted", u.model);
    assert!(
        log.iter()
            .any(|m| m.status == ERROR && m.text.contains("fmi2DeSerializeFMUstate")),
        "{}: {what}: no message {log:?}",
        u.model
    );
}

#[test]
fn truncated_flipped_foreign_and_oversized_states_are_refused() {
    let Some(built) = testkit::built_units() else {
        return;
    };
    let units: Vec<Unit> = built
        .units()
        .iter()
        .map(|m| Unit::load(&built, m))
        .collect();
    for (k, u) in units.iter().enumerate() {
        let (inst, bytes) = state_bytes(u);
        // The intact bytes restore.
        let (s, p) = inst.deserialize(&bytes);
        assert_eq!(s, OK);
        assert_eq!(inst.set_state(p), OK);
        assert_eq!(inst.free_state(p), OK);
        // One instance takes every damaged copy (it stays in Error; DeSerialize is allowed
        // there).
        let victim = u.instance("victim", false);
        let mut n = 0;
        let mut check = |b: &[u8], what: &dyn Fn() -> String| {
            n += 1;
            let (s, _) = victim.deserialize(b);
            assert_eq!(s, ERROR, "{}: {} accepted", u.model, what());
            let log = victim.take_log();
            assert!(log.iter().any(|m| m.status == ERROR), "{log:?}");
        };
        for cut in 0..bytes.len() {
            check(&bytes[..cut], &|| format!("truncation to {cut}"));
        }
        for i in 0..bytes.len() {
            for bit in 0..8 {
                let mut b = bytes.clone();
                b[i] ^= 1 << bit;
                check(&b, &|| format!("flip of byte {i} bit {bit}"));
            }
        }
        let mut long = bytes.clone();
        long.extend_from_slice(&[0; 7]);
        check(&long, &|| "trailing bytes".into());
        HOSTILE.fetch_add(n, Ordering::Relaxed);
        drop(victim);

        // Another format version (the next one, and the one before: an older build's),
        // sealed with a valid checksum.
        for version in [FORMAT_VERSION + 1, FORMAT_VERSION - 1] {
            let mut other = bytes.clone();
            other[8..12].copy_from_slice(&version.to_le_bytes());
            reseal(&mut other);
            let (s, log) = try_bytes(u, &other);
            assert_eq!(s, ERROR);
            let says = format!("format version {version}");
            assert!(has(&log, ERROR, &says), "{log:?}");
        }
        // Another unit's state.
        let other = &units[(k + 1) % units.len()];
        let (_oi, foreign) = state_bytes(other);
        refused(u, &foreign, "a foreign model's state");
        // Not a state at all, and empty.
        refused(u, b"not a state", "garbage");
        refused(u, &[], "no bytes");
        // An oversized count is refused before the bytes are read.
        let victim = u.instance("victim", false);
        let mut p: StatePtr = std::ptr::null_mut();
        for size in [(1usize << 30) + 1, usize::MAX] {
            HOSTILE.fetch_add(1, Ordering::Relaxed);
            // SAFETY: the count is refused before any byte past bytes.len() is read.
            let s = unsafe {
                (u.f.de_serialize_fmu_state)(victim.c, bytes.as_ptr().cast(), size, &mut p)
            };
            assert_eq!(s, ERROR);
            assert!(has(&victim.take_log(), ERROR, "exceeds the limit"));
        }
    }
    eprintln!("hostile states: {}", HOSTILE.load(Ordering::Relaxed));
}

/// Where the payload starts and ends in an envelope (see fmi_runtime::envelope).
fn payload_range(b: &[u8]) -> std::ops::Range<usize> {
    let mut at = 12;
    for _ in 0..2 {
        let n = u16::from_le_bytes([b[at], b[at + 1]]) as usize;
        at += 2 + n;
    }
    at += 8;
    at..b.len() - 4
}

/// One mutation of the payload; the length field and the checksum are fixed up afterwards so
/// the envelope is valid and the payload reader is what gets tested.
fn mutate(rng: &mut Rng, bytes: &[u8]) -> Vec<u8> {
    let r = payload_range(bytes);
    let mut payload = bytes[r.clone()].to_vec();
    for _ in 0..1 + rng.below(4) {
        if payload.is_empty() {
            payload.push(0);
        }
        let i = rng.below(payload.len());
        match rng.below(7) {
            0 => payload[i] ^= 1 << rng.below(8),
            1 => payload[i] = rng.next() as u8,
            2 => payload[i] = 0xFF,
            3 => {
                // An f64 somewhere becomes NaN, Inf or huge (postcard writes f64 as 8 LE bytes).
                let v: f64 = [f64::NAN, f64::INFINITY, 1e300, -1e300][rng.below(4)];
                let end = (i + 8).min(payload.len());
                payload[i..end].copy_from_slice(&v.to_le_bytes()[..end - i]);
            }
            4 => {
                let n = rng.below(16).min(payload.len() - i);
                payload.drain(i..i + n);
            }
            5 => {
                let n = rng.below(16);
                for _ in 0..n {
                    payload.insert(i, rng.next() as u8);
                }
            }
            _ => {
                // A varint (lengths, counts, usize fields) made huge.
                payload[i] = 0xFF;
                if i + 1 < payload.len() {
                    payload[i + 1] = 0xFF;
                }
            }
        }
    }
    let mut out = bytes[..r.start - 8].to_vec();
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(&payload);
    out.extend_from_slice(&[0; 4]);
    reseal(&mut out);
    out
}

/// Restores a state that passed the checks and uses it: no Fatal, no NaN with OK.
fn exercise(u: &Unit, bytes: &[u8], outs: &[Vr]) -> (bool, bool) {
    let inst = u.instance("mutant", false);
    let (s, p) = inst.deserialize(bytes);
    assert!(
        s == OK || s == ERROR,
        "{}: deserialize answered {s}",
        u.model
    );
    if s != OK {
        assert!(inst.take_log().iter().any(|m| m.status == ERROR));
        return (false, false);
    }
    let s = inst.set_state(p);
    assert!(s == OK || s == ERROR, "{}: set state answered {s}", u.model);
    let mut y = vec![0.0; outs.len()];
    let s = inst.get_reals(outs, &mut y);
    let log = inst.take_log();
    assert_ne!(
        s, FATAL,
        "{}: a restored mutant state panicked: {log:?}",
        u.model
    );
    assert!(
        s != OK || y.iter().all(|x| x.is_finite()),
        "{}: a restored state gives outputs {y:?} with fmi2OK",
        u.model
    );
    let (_, t) = inst.last_successful_time();
    let s = inst.step(t, 1e-3);
    let log = inst.take_log();
    assert_ne!(
        s, FATAL,
        "{}: a step from a mutant state panicked: {log:?}",
        u.model
    );
    if s == OK {
        let s = inst.get_reals(outs, &mut y);
        assert!(s != OK || y.iter().all(|x| x.is_finite()), "{y:?}");
    }
    assert_ne!(inst.free_state(p), FATAL);
    (true, s == OK)
}

fn mutation_loop(built: &Built, iterations: usize, seed: u64) {
    let mut accepted = 0;
    let mut stepped = 0;
    for (k, model) in built.units().iter().enumerate() {
        let u = Unit::load(built, model);
        let outs = outputs(&u);
        let (_inst, bytes) = state_bytes(&u);
        let mut rng = Rng(seed ^ k as u64);
        for _ in 0..iterations {
            let m = mutate(&mut rng, &bytes);
            HOSTILE.fetch_add(1, Ordering::Relaxed);
            let (a, s) = exercise(&u, &m, &outs);
            accepted += a as usize;
            stepped += s as usize;
        }
    }
    eprintln!(
        "state mutations: {} tried, {accepted} accepted by the payload reader, {stepped} stepped",
        3 * iterations
    );
}

#[test]
fn resealed_payload_mutations_never_crash_or_give_nan_with_ok() {
    let Some(built) = testkit::built_units() else {
        return;
    };
    mutation_loop(&built, 3000, 0xfeed);
}

#[test]
#[ignore = "long: 100000 mutations per unit"]
fn resealed_payload_mutations_long() {
    let Some(built) = testkit::built_units() else {
        return;
    };
    mutation_loop(&built, 100_000, 0xbeef);
}
