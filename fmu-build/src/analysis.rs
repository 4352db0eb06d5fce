//! Turns a recording of a closed loop run through the FMUs into the `robotarm` trace, so the
//! FMU path and the in-process path are measured by the same metric code.

use anyhow::{Context, Result, anyhow};
use fmi_master::Recording;
use nalgebra::Vector3;
use robotarm::closed_loop::{Sample, Trace, true_f};
use robotarm::control::{RefPoint, SineReference};
use robotarm::metrics::{MetricSettings, RunMetrics};
use robotarm::plant::ArmParams;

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

/// The trace of a recorded run of `RobotArm3` + `controller`, with the true f computed from the
/// recorded state for the plant `params`, the paper's reference and the gain `lambda`.
/// A controller without an `fhat` output (the fuzzy SMC) gets fhat = 0.
pub fn trace(
    rec: &Recording,
    controller: &str,
    params: &ArmParams,
    lambda: [f64; 3],
) -> Result<Trace> {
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
    let reference = SineReference::default();
    let samples = (0..rec.len())
        .map(|k| {
            let t = rec.time[k];
            let rf: RefPoint = reference.at(t);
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
                f: true_f(params, t, &qk, &dqk, &rf, &lambda),
            }
        })
        .collect();
    Ok(Trace { h, samples })
}

/// The metrics of MODEL.md section 4 for a recorded run; the window is t >= 5 s, or the whole
/// run when it is shorter than that (the summary states which).
pub fn metrics(rec: &Recording, controller: &str, params: &ArmParams) -> Result<RunMetrics> {
    let trace = trace(rec, controller, params, [5.0; 3])?;
    let mut settings = MetricSettings::default();
    if rec.time.last().is_none_or(|t| *t < settings.window_start) {
        settings.window_start = rec.time.first().copied().unwrap_or(0.0);
    }
    RunMetrics::compute(&trace, settings).context("metrics of the run")
}
