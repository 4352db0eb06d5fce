//! Per-call costs through the built FMUs, with fmi-master's `Instance` (the master's own call
//! path: the C ABI, the status check, the unit's runtime): fmi2DoStep of each unit at the
//! paper's 1 ms step, and fmi2GetReal / fmi2SetReal of 6 values.
//!
//! Needs the built units (`cargo run --release -p fmu-build`), in `FMU_DIR` or `<target>/fmu`,
//! taken as the tests take them (`testkit::built_units`).
//! Run: `cargo bench -p fmu-build --bench per_call`.

use criterion::{Criterion, black_box, criterion_group, criterion_main};
use fmi_master::{Fmu, Instance, InstanceOptions};
use testkit::Built;

const H: f64 = 1e-3;

/// The built units, by testkit's rule (a bench without them has nothing to measure: it stops).
fn built() -> Built {
    testkit::built_units()
        .expect("the bench needs the built units: cargo run --release -p fmu-build -- build")
}

fn load(built: &Built, id: &str) -> Fmu {
    let path = built.fmu(id);
    Fmu::load(&path).unwrap_or_else(|e| panic!("cannot load {}: {e}", path.display()))
}

/// An initialised instance with no stop time, so it can step for as long as criterion wants.
fn instance(fmu: &Fmu, name: &str) -> Instance {
    let options = InstanceOptions {
        debug_logging: false,
        echo_log: false,
    };
    let mut instance = fmu.instantiate(name, &options).unwrap();
    instance.setup_experiment(None, 0.0, None).unwrap();
    instance.enter_initialization_mode().unwrap();
    instance.exit_initialization_mode().unwrap();
    instance
}

fn vrs(fmu: &Fmu, names: &[&str]) -> Vec<u32> {
    names
        .iter()
        .map(|n| {
            fmu.info()
                .variable(n)
                .unwrap_or_else(|| panic!("no variable {n}"))
                .value_reference
        })
        .collect()
}

const Q_DQ: [&str; 6] = ["q[1]", "q[2]", "q[3]", "dq[1]", "dq[2]", "dq[3]"];

fn do_step(c: &mut Criterion) {
    let mut group = c.benchmark_group("fmi2DoStep");
    let built = built();
    for &id in built.units() {
        let fmu = load(&built, id);
        // One instance steps on for the whole measurement (no stop time): the arm swings
        // under gravity with friction, the controllers see constant inputs; all stay finite.
        let mut inst = instance(&fmu, "bench");
        let mut t = 0.0f64;
        group.bench_function(id, |b| {
            b.iter(|| {
                inst.do_step(t, H).unwrap();
                t += H;
            })
        });
    }
    group.finish();
}

fn get_set(c: &mut Criterion) {
    let built = built();
    let plant = load(&built, "RobotArm3");
    let ctrl = load(&built, "RbfSmc");
    let mut group = c.benchmark_group("6 values");
    {
        let mut inst = instance(&plant, "get");
        let vr = vrs(&plant, &Q_DQ);
        let mut values = [0.0; 6];
        group.bench_function("fmi2GetReal RobotArm3 q, dq", |b| {
            b.iter(|| {
                inst.get_real_into(black_box(&vr), &mut values).unwrap();
                black_box(&values);
            })
        });
    }
    {
        let mut inst = instance(&ctrl, "set");
        let vr = vrs(&ctrl, &Q_DQ);
        let values = [0.01, -0.02, 0.03, 0.1, -0.2, 0.3];
        group.bench_function("fmi2SetReal RbfSmc q, dq", |b| {
            b.iter(|| inst.set_real(black_box(&vr), black_box(&values)).unwrap())
        });
    }
    {
        // The controller's outputs after new inputs: the get pays for the recalculation.
        let mut inst = instance(&ctrl, "set-get");
        let input = vrs(&ctrl, &Q_DQ);
        let output = vrs(
            &ctrl,
            &["tau[1]", "tau[2]", "tau[3]", "e[1]", "e[2]", "e[3]"],
        );
        let values = [0.01, -0.02, 0.03, 0.1, -0.2, 0.3];
        let mut out = [0.0; 6];
        group.bench_function("fmi2SetReal + fmi2GetReal RbfSmc (recalculates)", |b| {
            b.iter(|| {
                inst.set_real(&input, black_box(&values)).unwrap();
                inst.get_real_into(&output, &mut out).unwrap();
                black_box(&out);
            })
        });
    }
    group.finish();
}

criterion_group!(benches, do_step, get_set);
criterion_main!(benches);
