//! Calls on consecutive value references, through the C ABI of the three built units.
//!
//! The runtime moves such a run as one block when the rows are alike and the unit stores them
//! together (`Instance::read_block` / `write_block` in the runtime); these tests hold that path to the same answers as the
//! value-by-value one: every run of Real rows reads what its rows read one at a time, and a
//! run with one refused value (not finite, out of range, not settable now) is an fmi2Error
//! naming that row that writes nothing.
#![cfg(all(
    target_os = "linux",
    any(target_arch = "x86_64", target_arch = "aarch64")
))]

mod reliability_common;

use reliability_common::*;

/// Every run `first..first + len` (len 2..=16: up to the controllers' 15 inputs and past them)
/// of Real value references reads, bit for bit, what its references read one at a time.
fn runs_read_as_their_rows(u: &Unit, inst: &Inst<'_>, when: &str) {
    let reals = u.of_kind("Real");
    let max = *reals.iter().max().unwrap();
    for first in 0..=max {
        for len in 2..=16 {
            let run: Vec<Vr> = (first..first + len).collect();
            if !run.iter().all(|vr| reals.contains(vr)) {
                continue;
            }
            let alone: Vec<u64> = run
                .iter()
                .map(|&vr| inst.reals(&[vr])[0].to_bits())
                .collect();
            let together: Vec<u64> = inst.reals(&run).iter().map(|x| x.to_bits()).collect();
            assert_eq!(
                together,
                alone,
                "{} {when}: run {first}..{}",
                u.model,
                first + len
            );
        }
    }
}

#[test]
fn every_run_of_reals_reads_what_its_rows_read() {
    let Some(built) = testkit::built_units() else {
        return;
    };
    for &model in built.units() {
        let u = Unit::load(&built, model);
        let inst = u.instance("runs", false);
        assert_eq!(inst.setup(0.0), OK);
        assert_eq!(inst.enter(), OK);
        runs_read_as_their_rows(&u, &inst, "in initialization mode");
        assert_eq!(inst.exit(), OK);
        // Inputs away from zero, then a step, so that every output has its own value.
        let inputs = u.with_causality(model_description::Causality::Input);
        let values: Vec<f64> = (0..inputs.len()).map(|k| 0.01 * (k + 1) as f64).collect();
        assert_eq!(
            inst.set_reals(&inputs, &values),
            OK,
            "{:?}",
            inst.take_log()
        );
        runs_read_as_their_rows(&u, &inst, "after the inputs are set");
        assert_eq!(inst.step(0.0, 1e-3), OK, "{:?}", inst.take_log());
        runs_read_as_their_rows(&u, &inst, "after a step");
    }
}

/// A run set in one call leaves the unit as the same values set one at a time: the same
/// outputs, and after a step the same state, bit for bit.
#[test]
fn a_run_set_at_once_acts_as_its_values_set_one_by_one() {
    let Some(built) = testkit::built_units() else {
        return;
    };
    for &model in built.units() {
        let u = Unit::load(&built, model);
        let inputs = u.with_causality(model_description::Causality::Input);
        let values: Vec<f64> = (0..inputs.len()).map(|k| 0.3 - 0.05 * k as f64).collect();
        let (together, alone) = (u.instance("together", false), u.instance("alone", false));
        for inst in [&together, &alone] {
            inst.init();
        }
        assert_eq!(together.set_reals(&inputs, &values), OK);
        for (&vr, &x) in inputs.iter().zip(&values) {
            assert_eq!(alone.set_reals(&[vr], &[x]), OK);
        }
        let outputs = outputs(&u);
        let bits = |inst: &Inst<'_>| -> Vec<u64> {
            inst.reals(&outputs).iter().map(|x| x.to_bits()).collect()
        };
        assert_eq!(bits(&together), bits(&alone), "{model}: outputs");
        for inst in [&together, &alone] {
            assert_eq!(inst.step(0.0, 1e-3), OK, "{:?}", inst.take_log());
        }
        assert_eq!(bits(&together), bits(&alone), "{model}: after a step");
    }
}

/// An initialized instance of `u` whose inputs `run` hold `values` (an fmi2Error leaves an
/// instance in the Error state, where it may still be read but no longer set: each refusal
/// gets a fresh one).
fn holding<'u>(u: &'u Unit, run: &[Vr], values: &[f64]) -> Inst<'u> {
    let inst = u.instance("refused", true);
    inst.init();
    assert_eq!(inst.set_reals(run, values), OK);
    inst.take_log();
    inst
}

/// Each refused value at each place of a consecutive run of inputs: fmi2Error, a message that
/// names the row, and not one of the run's values written (read back in the Error state).
#[test]
fn a_refused_value_anywhere_in_a_run_writes_nothing() {
    let Some(built) = testkit::built_units() else {
        return;
    };
    for model in ["RbfSmc", "FuzzySmc", "RobotArm3"] {
        let u = Unit::load(&built, model);
        // Every input of the unit, one run (the controllers' 15, the plant's tau and tau_ext).
        let run = u.with_causality(model_description::Causality::Input);
        assert!(
            run.windows(2).all(|w| w[1] == w[0] + 1),
            "{model}: inputs {run:?} are not one run"
        );
        let good: Vec<f64> = (0..run.len()).map(|k| 0.1 * (k + 1) as f64).collect();
        for k in 0..run.len() {
            for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                let inst = holding(&u, &run, &good);
                let mut values: Vec<f64> = good.iter().map(|x| x + 1.0).collect();
                values[k] = bad;
                assert_eq!(inst.set_reals(&run, &values), ERROR, "{model} {k} {bad}");
                let name = &u.vars.iter().find(|v| v.vr == run[k]).unwrap().name;
                let log = inst.take_log();
                assert!(
                    log.iter()
                        .any(|m| m.status == ERROR && m.text.contains(name.as_str())),
                    "{model}: {name} = {bad}: {log:?}"
                );
                assert_eq!(inst.reals(&run), good, "{model}: {name} = {bad} wrote");
            }
        }
    }
}

/// A run that runs on into rows that may not be set now (outputs; fixed parameters after
/// initialization), or whose rows have a range a value leaves, is refused and writes nothing.
#[test]
fn a_run_into_rows_that_refuse_writes_nothing() {
    let Some(built) = testkit::built_units() else {
        return;
    };
    let u = Unit::load(&built, "RbfSmc");
    // ddqd[1..3] (inputs, 12..15) then tau[1], tau[2] (outputs).
    let ddqd: Vec<Vr> = (12..15).collect();
    let inst = holding(&u, &ddqd, &[0.5, 0.6, 0.7]);
    let into_outputs: Vec<Vr> = (12..17).collect();
    assert_eq!(inst.set_reals(&into_outputs, &[1.0; 5]), ERROR);
    let log = inst.take_log();
    assert!(log.iter().any(|m| m.text.contains("tau[1]")), "{log:?}");
    assert_eq!(inst.reals(&ddqd), [0.5, 0.6, 0.7]);

    // Kv[1..3] are tunable and >= 0: a run with one negative gain is refused as a whole.
    let kv: Vec<Vr> = ["Kv[1]", "Kv[2]", "Kv[3]"].map(|n| u.vr(n)).to_vec();
    assert!(
        kv.windows(2).all(|w| w[1] == w[0] + 1),
        "Kv rows are consecutive"
    );
    let inst = holding(&u, &kv, &[1.0, 2.0, 3.0]);
    assert_eq!(inst.set_reals(&kv, &[5.0, -1.0, 5.0]), ERROR);
    let log = inst.take_log();
    assert!(log.iter().any(|m| m.text.contains("Kv[2]")), "{log:?}");
    assert_eq!(inst.reals(&kv), [1.0, 2.0, 3.0]);
    let inst = holding(&u, &kv, &[1.0, 2.0, 3.0]);
    assert_eq!(inst.set_reals(&kv, &[5.0, 6.0, 7.0]), OK);
    assert_eq!(inst.reals(&kv), [5.0, 6.0, 7.0]);
}

/// References that span a block but are not in order (or repeat one) are read and written
/// value by value at their own references: the block is asked for by the first reference and
/// the count, so the order must be checked on every call.
#[test]
fn a_run_out_of_order_goes_value_by_value() {
    let Some(built) = testkit::built_units() else {
        return;
    };
    let u = Unit::load(&built, "RbfSmc");
    let inst = u.instance("order", false);
    inst.init();
    let sorted: Vec<Vr> = (0..6).collect();
    let values = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6];
    for vrs in [[1, 0, 2, 3, 4, 5], [0, 1, 2, 3, 5, 4], [0, 2, 4, 1, 3, 5]] {
        let mine: Vec<f64> = vrs.iter().map(|&vr| values[vr as usize]).collect();
        assert_eq!(inst.set_reals(&vrs, &mine), OK);
        assert_eq!(inst.reals(&sorted), values, "{vrs:?} set");
        assert_eq!(inst.reals(&vrs), mine, "{vrs:?} read");
        assert_eq!(inst.set_reals(&sorted, &[0.0; 6]), OK);
    }
    // A repeated reference in place of its neighbour: the last write of it wins (FMI leaves
    // the order within a call to the FMU; here it is the array's order), the neighbour keeps
    // its value.
    assert_eq!(inst.set_reals(&[0, 0, 2], &[7.0, 8.0, 9.0]), OK);
    assert_eq!(inst.reals(&[0, 1, 2]), [8.0, 0.0, 9.0]);
    assert_eq!(inst.reals(&[0, 0, 2]), [8.0, 8.0, 9.0]);
}

/// A block read whose values are not all finite is the error a value-by-value read gives,
/// naming the first such output.
#[test]
fn a_block_with_a_non_finite_output_is_refused_naming_it() {
    let Some(built) = testkit::built_units() else {
        return;
    };
    let u = Unit::load(&built, "RbfSmc");
    let inst = u.instance("overflow", true);
    inst.init();
    // tau[2] = Kv[2] r[2] + ...: a huge gain and a huge rate overflow it; tau[1], tau[3] stay finite.
    assert_eq!(inst.set_reals(&[u.vr("Kv[2]")], &[1e308]), OK);
    assert_eq!(inst.set_reals(&[u.vr("dq[2]")], &[-1e10]), OK);
    inst.take_log();
    let tau: Vec<Vr> = ["tau[1]", "tau[2]", "tau[3]"].map(|n| u.vr(n)).to_vec();
    assert!(
        tau.windows(2).all(|w| w[1] == w[0] + 1),
        "tau rows are consecutive"
    );
    let mut out = [0.0; 3];
    assert_eq!(inst.get_reals(&tau, &mut out), ERROR);
    let log = inst.take_log();
    assert!(
        log.iter()
            .any(|m| m.status == ERROR && m.text.contains("tau[2]") && m.text.contains("inf")),
        "{log:?}"
    );
}
