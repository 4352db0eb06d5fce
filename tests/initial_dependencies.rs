//! The `InitialUnknowns` dependencies each unit declares are exactly the knowns (inputs and
//! parameters) its initial outputs really depend on, found by probing the built units through
//! the C ABI: in Initialization Mode, each known is moved away from a base point and the
//! outputs read again. An undeclared dependency would let an importer compute a wrong initial
//! value; a declared one that is not real makes importers see algebraic loops that are not
//! there (OMSimulator reports the plant and a controller as a loop without them).
//!
//! A dependency can hide at one point (W = 0 hides the RBF centres, the `sign` robust term hides
//! `phi`, t = 0 hides the reference amplitude in e), so every base point is probed: two input
//! magnitudes, two start times, every combination of the enumeration parameters' items, and
//! with the Real parameters that start at 0 (the arm's start at rest) kept there or moved off.

mod common;

use std::collections::{BTreeMap, BTreeSet};

use fmi_master::describe::{Causality, VariableType};
use fmi_master::fmu::{Instance, InstanceOptions, Value};
use testkit::Built;

/// One base point: a start time, an input magnitude, parameter overrides, and whether the Real
/// parameters that start at 0 are moved off it (a start at rest, `dq0 = 0`, hides friction).
struct Base {
    start_time: f64,
    input_scale: f64,
    overrides: Vec<(String, i32)>,
    off_zero: bool,
}

/// A value of the known `name` other than `value`, inside the variable's range.
fn moved(fmu: &fmi_master::Fmu, name: &str, value: &Value) -> Value {
    let md = fmu.model_description();
    let variable = md.model_variables.iter().find(|v| v.name == name).unwrap();
    match (value, &variable.kind) {
        (Value::Real(x), model_description::VariableKind::Real(r)) => {
            let max = r.max.unwrap_or(f64::INFINITY);
            let min = r.min.unwrap_or(f64::NEG_INFINITY);
            let up = x + 0.25 * x.abs() + 0.05;
            if up <= max {
                Value::Real(up)
            } else {
                let down = x - 0.25 * x.abs() - 0.05;
                Value::Real(if down >= min { down } else { (x + min) / 2.0 })
            }
        }
        (Value::Integer(n), _) => match &fmu.info().variable(name).unwrap().ty {
            VariableType::Enumeration(e) => Value::Integer(
                e.items
                    .iter()
                    .map(|(_, v)| *v)
                    .find(|v| v != n)
                    .expect("an enumeration of two items or more"),
            ),
            _ => {
                let (min, max) = match &variable.kind {
                    model_description::VariableKind::Integer(i) => {
                        (i.min.unwrap_or(i32::MIN), i.max.unwrap_or(i32::MAX))
                    }
                    _ => (i32::MIN, i32::MAX),
                };
                Value::Integer(if *n > min { n - 1 } else { (n + 1).min(max) })
            }
        },
        (Value::Boolean(b), _) => Value::Boolean(!b),
        (other, _) => panic!("{name}: cannot move {other:?}"),
    }
}

fn read_all(instance: &mut Instance, names: &[String]) -> Vec<Value> {
    names
        .iter()
        .map(|n| instance.get_value(n).unwrap())
        .collect()
}

/// For each initial unknown, the knowns whose change moved it at some base point.
fn observed(built: &Built, model: &str) -> BTreeMap<String, BTreeSet<String>> {
    let fmu = common::load(built, model);
    let info = fmu.info().clone();
    let md = fmu.model_description().clone();
    let name_at = |index: u32| md.model_variables[index as usize - 1].name.clone();
    let unknowns: Vec<String> = md
        .model_structure
        .initial_unknowns
        .iter()
        .map(|u| name_at(u.index))
        .collect();
    let knowns: Vec<&fmi_master::describe::Variable> = info
        .variables
        .iter()
        .filter(|v| matches!(v.causality, Causality::Input | Causality::Parameter))
        .collect();
    let enumerations: Vec<(String, Vec<i32>)> = info
        .variables
        .iter()
        .filter(|v| v.causality == Causality::Parameter)
        .filter_map(|v| match &v.ty {
            VariableType::Enumeration(e) => {
                Some((v.name.clone(), e.items.iter().map(|(_, x)| *x).collect()))
            }
            _ => None,
        })
        .collect();
    // Every combination of the enumeration parameters' items.
    let mut combinations: Vec<Vec<(String, i32)>> = vec![Vec::new()];
    for (name, items) in &enumerations {
        combinations = combinations
            .iter()
            .flat_map(|c| {
                items.iter().map(move |item| {
                    let mut c = c.clone();
                    c.push((name.clone(), *item));
                    c
                })
            })
            .collect();
    }
    let mut bases = Vec::new();
    for start_time in [0.0, 0.37] {
        for input_scale in [1e-3, 0.3] {
            for overrides in &combinations {
                for off_zero in [false, true] {
                    bases.push(Base {
                        start_time,
                        input_scale,
                        overrides: overrides.clone(),
                        off_zero,
                    });
                }
            }
        }
    }
    let mut seen: BTreeMap<String, BTreeSet<String>> = unknowns
        .iter()
        .map(|u| (u.clone(), BTreeSet::new()))
        .collect();
    for base in &bases {
        let mut instance = fmu
            .instantiate(
                "probe",
                &InstanceOptions {
                    debug_logging: false,
                    echo_log: false,
                },
            )
            .unwrap();
        instance
            .setup_experiment(None, base.start_time, None)
            .unwrap();
        instance.enter_initialization_mode().unwrap();
        for (name, item) in &base.overrides {
            instance.set_value(name, &Value::Integer(*item)).unwrap();
        }
        if base.off_zero {
            for known in knowns
                .iter()
                .filter(|v| v.causality == Causality::Parameter)
            {
                let value = instance.get_value(&known.name).unwrap();
                if value == Value::Real(0.0) {
                    let other = moved(&fmu, &known.name, &value);
                    instance.set_value(&known.name, &other).unwrap();
                }
            }
        }
        // Inputs at a generic point: every one different, none zero.
        for (k, v) in knowns
            .iter()
            .filter(|v| v.causality == Causality::Input)
            .enumerate()
        {
            let x =
                base.input_scale * (1.0 + 0.37 * k as f64) * if k % 2 == 0 { 1.0 } else { -1.0 };
            instance.set_value(&v.name, &Value::Real(x)).unwrap();
        }
        let before = read_all(&mut instance, &unknowns);
        for known in &knowns {
            let value = instance.get_value(&known.name).unwrap();
            let other = moved(&fmu, &known.name, &value);
            instance.set_value(&known.name, &other).unwrap();
            let after = read_all(&mut instance, &unknowns);
            instance.set_value(&known.name, &value).unwrap();
            for ((unknown, a), b) in unknowns.iter().zip(&after).zip(&before) {
                if a != b {
                    seen.get_mut(unknown).unwrap().insert(known.name.clone());
                }
            }
        }
        assert_eq!(
            read_all(&mut instance, &unknowns),
            before,
            "{model}: restoring changed the outputs"
        );
    }
    seen
}

/// The declared dependencies of each initial unknown, by name.
fn declared(built: &Built, model: &str) -> BTreeMap<String, BTreeSet<String>> {
    let fmu = common::load(built, model);
    let md = fmu.model_description();
    let name_at = |index: u32| md.model_variables[index as usize - 1].name.clone();
    md.model_structure
        .initial_unknowns
        .iter()
        .map(|u| {
            let deps = u.dependencies.as_ref().unwrap_or_else(|| {
                panic!(
                    "{model}: initial unknown {} states no dependencies",
                    name_at(u.index)
                )
            });
            (name_at(u.index), deps.iter().map(|&d| name_at(d)).collect())
        })
        .collect()
}

fn check(model: &'static str) {
    let Some(built) = testkit::built_fmus(&[model]) else {
        return;
    };
    let observed = observed(&built, model);
    let declared = declared(&built, model);
    assert!(!declared.is_empty(), "{model} lists no InitialUnknowns");
    for (unknown, deps) in &declared {
        let seen = &observed[unknown];
        let missing: Vec<_> = seen.difference(deps).collect();
        let spurious: Vec<_> = deps.difference(seen).collect();
        assert!(
            missing.is_empty() && spurious.is_empty(),
            "{model}.{unknown}: undeclared {missing:?}, declared but not real {spurious:?}"
        );
    }
}

#[test]
fn robot_arm3_declares_its_initial_dependencies_exactly() {
    check("RobotArm3");
}

#[test]
fn rbf_smc_declares_its_initial_dependencies_exactly() {
    check("RbfSmc");
}

#[test]
fn fuzzy_smc_declares_its_initial_dependencies_exactly() {
    check("FuzzySmc");
}

#[test]
fn van_der_pol_declares_its_initial_dependencies_exactly() {
    check("VanDerPol");
}
