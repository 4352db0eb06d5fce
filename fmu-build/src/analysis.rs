//! Turns a recording of a closed loop run through the FMUs into the `robotarm` trace, so the
//! FMU path and the in-process path are measured by the same metric code.
//!
//! The trace needs what the recording does not hold: the plant's parameters (for the true f),
//! the controller's Lambda and its reference. [`LoopSettings::of`] takes them from the units'
//! own declarations with the run's parameter bindings applied, so that a run with
//! `--set RobotArm3.disturbance=large` or `--set RbfSmc.A[1]=0.3` is analysed with those values.

use anyhow::{Context, Result, anyhow, bail};
use fmi_master::Recording;
use fmi_runtime::{CoSimModel, Value, VarType};
use fmu_units::controller::{ControllerUnit, Io};
use fmu_units::fuzzy_smc::FuzzySmc;
use fmu_units::rbf_smc::RbfSmc;
use fmu_units::robot_arm3::RobotArm3;
use nalgebra::Vector3;
use robotarm::closed_loop::{Sample, Trace, true_f};
use robotarm::metrics::{MetricSettings, RunMetrics};
use robotarm::plant::ArmParams;

/// The parameters of a run that its analysis needs, as the units hold them after
/// exitInitializationMode.
#[derive(Clone, Debug)]
pub struct LoopSettings {
    /// The plant's parameters (disturbance preset applied).
    pub plant: ArmParams,
    /// The controller's sliding-surface gain Lambda.
    pub lambda: [f64; 3],
    /// The controller's reference settings and inputs (its reference point at any t).
    pub io: Io,
}

impl LoopSettings {
    /// The settings of a run of `RobotArm3` + `controller` (a unit's model identifier) with
    /// `bindings` (`Instance.variable` = value, as [`crate::scenario::Scenario::bindings`]):
    /// the units' declarations, created in-process, take the bindings of their instance through
    /// their variable tables and are initialized, as the FMUs of the run were. Bindings of other
    /// instances are left to the master, which refuses unknown ones.
    pub fn of(controller: &str, bindings: &[(String, String)]) -> Result<Self> {
        let mut arm = RobotArm3::new(None);
        configure(&mut arm, "RobotArm3", bindings)?;
        let plant = arm.arm().params().clone();
        let (lambda, io) = match controller {
            "RbfSmc" => controller_settings::<RbfSmc>(bindings)?,
            "FuzzySmc" => controller_settings::<FuzzySmc>(bindings)?,
            other => bail!("no analysis for a controller unit named {other}"),
        };
        Ok(Self { plant, lambda, io })
    }
}

fn controller_settings<M: ControllerUnit>(bindings: &[(String, String)]) -> Result<([f64; 3], Io)> {
    let mut unit = M::new(None);
    configure(&mut unit, M::MODEL_IDENTIFIER, bindings)?;
    Ok((*unit.gains().1, unit.io().clone()))
}

/// Applies the bindings of `instance` to `model` through its variable table, then initializes
/// it (exitInitializationMode at t = 0, which validates the whole set).
fn configure<M: CoSimModel>(
    model: &mut M,
    instance: &str,
    bindings: &[(String, String)],
) -> Result<()> {
    let rows = M::variables();
    let enums = M::enum_types();
    let prefix = format!("{instance}.");
    for (target, text) in bindings {
        let Some(name) = target.strip_prefix(&prefix) else {
            continue;
        };
        let row = rows
            .iter()
            .find(|r| r.name == name)
            .ok_or_else(|| anyhow!("{instance} has no variable {name}"))?;
        let set = row
            .set
            .ok_or_else(|| anyhow!("{target} cannot be set (an output or calculated value)"))?;
        let value = parse(&row.var_type, &enums, text)
            .map_err(|why| anyhow!("{target} = {text}: {why}"))?;
        set(model, row.index, value).map_err(|why| anyhow!("{target} = {text}: {why}"))?;
    }
    model
        .exit_initialization(0.0)
        .map_err(|why| anyhow!("{instance}: {why}"))
}

/// A value of a row's type from its text: a number, or for an enumeration an item's name or
/// value (the forms the master's `--set` accepts).
fn parse(
    ty: &VarType,
    enums: &[fmi_runtime::EnumType],
    text: &str,
) -> std::result::Result<Value, String> {
    let text = text.trim();
    match ty {
        VarType::Real { .. } => text
            .parse()
            .map(Value::Real)
            .map_err(|_| "not a real number".into()),
        VarType::Integer { .. } => text
            .parse()
            .map(Value::Integer)
            .map_err(|_| "not a 32-bit integer".into()),
        VarType::Boolean => match text {
            "true" | "1" => Ok(Value::Boolean(true)),
            "false" | "0" => Ok(Value::Boolean(false)),
            _ => Err("not a boolean".into()),
        },
        VarType::String => Ok(Value::String(text.into())),
        VarType::Enumeration { declared_type } => {
            let items = enums
                .iter()
                .find(|e| e.name == *declared_type)
                .map_or(&[][..], |e| e.items);
            items
                .iter()
                .find(|item| item.name == text)
                .map(|item| item.value)
                .or_else(|| text.parse().ok())
                .map(Value::Integer)
                .ok_or_else(|| format!("not an item of {declared_type}"))
        }
    }
}

/// The three columns `instance.name[1..3]` of a recording.
fn joints(rec: &Recording, instance: &str, name: &str) -> Result<[Vec<f64>; 3]> {
    let col = |i: usize| {
        let c = format!("{instance}.{name}[{i}]");
        rec.column(&c)
            .ok_or_else(|| anyhow!("the recording has no column {c}"))
    };
    Ok([col(1)?, col(2)?, col(3)?])
}

fn at(cols: &[Vec<f64>; 3], k: usize) -> Vector3<f64> {
    Vector3::new(cols[0][k], cols[1][k], cols[2][k])
}

/// The trace of a recorded run of `RobotArm3` + `controller`, with the reference and the true f
/// computed from the recorded state for the run's `settings`. A controller without an `fhat`
/// output (the fuzzy SMC) gets fhat = 0.
pub fn trace(rec: &Recording, controller: &str, settings: &LoopSettings) -> Result<Trace> {
    let q = joints(rec, "RobotArm3", "q")?;
    let dq = joints(rec, "RobotArm3", "dq")?;
    let tau = joints(rec, controller, "tau")?;
    let e = joints(rec, controller, "e")?;
    let r = joints(rec, controller, "r")?;
    let fhat = joints(rec, controller, "fhat").ok();
    let h = match rec.time.as_slice() {
        [t0, t1, ..] => t1 - t0,
        _ => return Err(anyhow!("a recording of fewer than two points has no step")),
    };
    let samples = (0..rec.len())
        .map(|k| {
            let t = rec.time[k];
            let rf = settings.io.ref_point_at(t);
            let (qk, dqk) = (at(&q, k), at(&dq, k));
            Sample {
                t,
                q: qk,
                dq: dqk,
                qd: rf.qd,
                dqd: rf.dqd,
                tau: at(&tau, k),
                e: at(&e, k),
                r: at(&r, k),
                fhat: fhat.as_ref().map_or(Vector3::zeros(), |f| at(f, k)),
                f: true_f(&settings.plant, t, &qk, &dqk, &rf, &settings.lambda),
            }
        })
        .collect();
    Ok(Trace { h, samples })
}

/// The metrics of MODEL.md section 4 for a recorded run; the window is t >= 5 s, or the whole
/// run when it is shorter than that (the summary states which).
pub fn metrics(rec: &Recording, controller: &str, settings: &LoopSettings) -> Result<RunMetrics> {
    let trace = trace(rec, controller, settings)?;
    let mut settings = MetricSettings::default();
    if rec.time.last().is_none_or(|t| *t < settings.window_start) {
        settings.window_start = rec.time.first().copied().unwrap_or(0.0);
    }
    RunMetrics::compute(&trace, settings).context("metrics of the run")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::{ControllerKind, Disturbance, Scenario};
    use robotarm::control::SineReference;
    use robotarm::plant::DisturbancePreset;

    fn bindings(extra: &[(&str, &str)]) -> Vec<(String, String)> {
        let mut s = Scenario::paper(ControllerKind::Rbf, Disturbance::Large);
        s.parameters = extra
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        s.bindings()
    }

    #[test]
    fn paper_run_settings_are_the_model_defaults() {
        for unit in ["RbfSmc", "FuzzySmc"] {
            let kind = if unit == "RbfSmc" {
                ControllerKind::Rbf
            } else {
                ControllerKind::Fuzzy
            };
            let s = LoopSettings::of(
                unit,
                &Scenario::paper(kind, Disturbance::General).bindings(),
            )
            .unwrap();
            assert_eq!(
                s.plant,
                ArmParams::default().with_disturbance(DisturbancePreset::General)
            );
            assert_eq!(s.lambda, [5.0; 3]);
            let want = SineReference::default().at(1.25);
            let got = s.io.ref_point_at(1.25);
            assert_eq!((got.qd, got.dqd, got.ddqd), (want.qd, want.dqd, want.ddqd));
        }
    }

    #[test]
    fn bindings_reach_the_analysis() {
        let s = LoopSettings::of(
            "RbfSmc",
            &bindings(&[
                ("RbfSmc.Lambda[2]", "7.5"),
                ("RbfSmc.A[1]", "0.3"),
                ("RbfSmc.omega", "2"),
                ("RobotArm3.m[1]", "1.5"),
            ]),
        )
        .unwrap();
        let mut plant = ArmParams::default().with_disturbance(DisturbancePreset::Large);
        plant.m[0] = 1.5;
        assert_eq!(s.plant, plant);
        assert_eq!(s.lambda, [5.0, 7.5, 5.0]);
        let want = SineReference {
            amplitude: [
                0.3,
                SineReference::default().amplitude[1],
                SineReference::default().amplitude[2],
            ],
            omega: 2.0,
        }
        .at(0.7);
        assert_eq!(s.io.ref_point_at(0.7).qd, want.qd);
        assert_eq!(s.io.ref_point_at(0.7).ddqd, want.ddqd);
        // An external reference is the unit's inputs (unconnected in these runs: their starts).
        let ext = LoopSettings::of(
            "FuzzySmc",
            &[("FuzzySmc.reference".into(), "external".into())],
        )
        .unwrap();
        assert_eq!(ext.io.ref_point_at(3.0).qd, Vector3::zeros());
    }

    #[test]
    fn bad_bindings_are_refused_by_name() {
        for (target, value, says) in [
            ("RbfSmc.nosuch", "1", "RbfSmc has no variable nosuch"),
            ("RbfSmc.tau[1]", "1", "cannot be set"),
            ("RbfSmc.Gamma", "fast", "not a real number"),
            ("RbfSmc.Gamma", "-1", "RbfSmc.Gamma = -1"),
            (
                "RbfSmc.reference",
                "sideways",
                "not an item of ReferenceSource",
            ),
            ("RobotArm3.disturbance", "9", "RobotArm3"),
        ] {
            let err = LoopSettings::of("RbfSmc", &[(target.into(), value.into())])
                .unwrap_err()
                .to_string();
            assert!(err.contains(says), "{target} = {value}: {err}");
        }
        assert!(LoopSettings::of("Pid", &[]).is_err());
    }
}
