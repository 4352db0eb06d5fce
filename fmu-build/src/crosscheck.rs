//! The files the FMI cross-check convention wants beside each FMU (`<Model>_in.csv`,
//! `<Model>_ref.csv`, `<Model>_ref.opt`) and the closed loop as an SSP file, all produced by
//! running the built units themselves through the master.

use crate::scenario::{ControllerKind, Disturbance, FmuSet, Scenario};
use anyhow::{Context, Result, anyhow};
use fmi_master::Recording;
use fmi_master::ssp::{self, SspExperiment};
use std::path::{Path, PathBuf};

/// Length of the cross-check runs [s] (the paper's step, a short horizon: 2001 rows).
const DURATION: f64 = 2.0;
const STEP: f64 = 1e-3;

/// Writes the cross-check files of every unit and the two SSP files into `dir`.
pub fn write_all(dir: &Path) -> Result<Vec<PathBuf>> {
    let fmus = FmuSet {
        folder: dir.to_path_buf(),
    };
    let mut written = Vec::new();
    for controller in [ControllerKind::Rbf, ControllerKind::Fuzzy] {
        let scenario = Scenario {
            duration: DURATION,
            step: STEP,
            ..Scenario::paper(controller, Disturbance::General)
        };
        let rec = scenario.run(&fmus, None)?;
        let unit = controller.unit();
        // The plant's files come from the first closed loop (with the improved controller).
        if controller == ControllerKind::Rbf {
            written.extend(unit_files(
                dir,
                "RobotArm3",
                &rec,
                &[(unit, "tau")],
                &["q", "dq"],
            )?);
        }
        let outputs: &[&str] = match controller {
            ControllerKind::Fuzzy => &["tau", "e", "r"],
            _ => &["tau", "e", "r", "fhat"],
        };
        written.extend(unit_files(
            dir,
            unit,
            &rec,
            &[("RobotArm3", "q"), ("RobotArm3", "dq")],
            outputs,
        )?);
        let full = Scenario::paper(controller, Disturbance::General);
        let path = dir.join(format!("RobotArm3_{unit}.ssp"));
        let experiment = SspExperiment {
            start_time: Some(0.0),
            stop_time: Some(full.duration),
        };
        ssp::write(&full.system(&fmus)?, experiment, &path)
            .with_context(|| format!("cannot write {}", path.display()))?;
        written.push(path);
    }
    Ok(written)
}

/// `<id>_in.csv` from the recorded `sources` (instance, variable base) that feed the unit's
/// inputs of the same base name, `<id>_ref.csv` from its recorded `outputs`, and `<id>_ref.opt`.
fn unit_files(
    dir: &Path,
    id: &str,
    rec: &Recording,
    sources: &[(&str, &str)],
    outputs: &[&str],
) -> Result<Vec<PathBuf>> {
    let columns = |list: Vec<(String, String)>| -> Result<Vec<(String, Vec<f64>)>> {
        list.into_iter()
            .map(|(column, name)| {
                rec.column(&column)
                    .map(|v| (name, v))
                    .ok_or_else(|| anyhow!("no column {column}"))
            })
            .collect()
    };
    let inputs = columns(
        sources
            .iter()
            .flat_map(|(inst, base)| per_joint(inst, base))
            .collect(),
    )?;
    let refs = columns(
        outputs
            .iter()
            .flat_map(|base| per_joint(id, base))
            .collect(),
    )?;
    let (in_path, ref_path, opt_path) = (
        dir.join(format!("{id}_in.csv")),
        dir.join(format!("{id}_ref.csv")),
        dir.join(format!("{id}_ref.opt")),
    );
    write_table(&in_path, &rec.time, &inputs)?;
    write_table(&ref_path, &rec.time, &refs)?;
    let opt = format!(
        "StartTime,    0.0\nStopTime,     {DURATION:?}\nStepSize,     {STEP:?}\nRelTol,       1e-6\n"
    );
    std::fs::write(&opt_path, opt)
        .with_context(|| format!("cannot write {}", opt_path.display()))?;
    Ok(vec![in_path, ref_path, opt_path])
}

/// (recording column, unit variable) of the three joints of `instance.base[i]`.
fn per_joint(instance: &str, base: &str) -> Vec<(String, String)> {
    (1..=3)
        .map(|i| (format!("{instance}.{base}[{i}]"), format!("{base}[{i}]")))
        .collect()
}

fn write_table(path: &Path, time: &[f64], columns: &[(String, Vec<f64>)]) -> Result<()> {
    let mut w =
        csv::Writer::from_path(path).with_context(|| format!("cannot write {}", path.display()))?;
    w.write_record(std::iter::once("time").chain(columns.iter().map(|c| c.0.as_str())))?;
    for (k, t) in time.iter().enumerate() {
        w.write_record(
            std::iter::once(*t)
                .chain(columns.iter().map(|c| c.1[k]))
                .map(|v| v.to_string()),
        )?;
    }
    w.flush()?;
    Ok(())
}
