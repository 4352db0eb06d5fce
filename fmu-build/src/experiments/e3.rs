//! E3: Table 1, the correlation R of eq. (15) between f and fhat against the number of hidden
//! nodes m = 4..12, 9 runs each with seeded random centres.
//!
//! The 81 runs go in-process (`robotarm::closed_loop`, in parallel); one configuration also runs
//! through the FMUs with its network set by name, and the two trajectories are compared.

use super::report::{self, Claim, Outcome, num};
use super::{Context, network_parameters};
use crate::plot;
use crate::scenario::{ControllerKind, Disturbance};
use anyhow::{Context as _, Result, bail};
use rayon::prelude::*;
use robotarm::closed_loop::{LoopConfig, Trace, run_traced};
use robotarm::control::{AnyController, RbfParams, RbfSmc};
use robotarm::metrics::{MetricSettings, RunMetrics};
use robotarm::plant::{ArmParams, DisturbancePreset};
use robotarm::tuner::random_centres;
use serde::Serialize;
use std::fmt::Write as _;

/// The paper's Table 1: (m, min, max, mean) of R over 9 runs.
pub const PAPER_TABLE_1: [(usize, f64, f64, f64); 9] = [
    (4, 0.3123, 0.4112, 0.3843),
    (5, 0.3672, 0.4252, 0.4062),
    (6, 0.3872, 0.5261, 0.4614),
    (7, 0.7147, 0.7752, 0.7498),
    (8, 0.5723, 0.8292, 0.6837),
    (9, 0.8262, 0.8883, 0.8523),
    (10, 0.7605, 0.8461, 0.8233),
    (11, 0.7317, 0.7773, 0.7545),
    (12, 0.7115, 0.7423, 0.7134),
];

/// Adaptation gain of every run (the paper gives none; the default of docs/MODEL.md section 2a).
pub const GAMMA: f64 = 100.0;

/// The seed of run `k` (1-based) with `m` nodes: distinct for every (m, k).
pub fn seed(m: usize, k: usize) -> u64 {
    (100 * m + k) as u64
}

#[derive(Clone, Serialize)]
struct RunRow {
    m: usize,
    run: usize,
    seed: u64,
    /// R per joint on t >= 5 s; NaN (null) if undefined or the run diverged.
    r: [f64; 3],
    r_mean: f64,
    rms_e: [f64; 3],
    diverged: bool,
}

#[derive(Serialize)]
struct SummaryRow {
    m: usize,
    runs: usize,
    r_min: f64,
    r_max: f64,
    r_mean: f64,
    /// (min, max, mean) of R per joint over the runs.
    r_per_joint: [(f64, f64, f64); 3],
    paper_min: f64,
    paper_max: f64,
    paper_mean: f64,
}

#[derive(Serialize)]
struct CrossCheck {
    m: usize,
    seed: u64,
    samples_compared: usize,
    max_abs_diff_tau: f64,
    max_abs_diff_q: f64,
    r_in_process: [f64; 3],
    r_fmu: [f64; 3],
}

fn config(ctx: &Context) -> LoopConfig {
    LoopConfig {
        h: ctx.step(),
        duration: ctx.duration(),
        ..LoopConfig::default()
    }
}

fn in_process(cfg: &LoopConfig, m: usize, seed: u64) -> Result<(Trace, bool)> {
    let set = random_centres(m, seed);
    let ctrl = RbfSmc::new(RbfParams::with_centre_set(&set, GAMMA))?;
    let params = ArmParams::default().with_disturbance(DisturbancePreset::General);
    let (trace, summary) = run_traced(&params, AnyController::Rbf(ctrl), cfg)?;
    Ok((trace, summary.diverged.is_some()))
}

fn r_of(trace: &Trace) -> Result<[f64; 3]> {
    let m = RunMetrics::compute(trace, MetricSettings::default())?;
    Ok(m.joints.map(|j| j.corr_f_fhat.unwrap_or(f64::NAN)))
}

fn one_run(cfg: &LoopConfig, m: usize, k: usize) -> Result<RunRow> {
    let s = seed(m, k);
    let (trace, diverged) = in_process(cfg, m, s)?;
    let (r, rms_e) = if diverged {
        ([f64::NAN; 3], [f64::NAN; 3])
    } else {
        let metrics = RunMetrics::compute(&trace, MetricSettings::default())?;
        (
            metrics.joints.map(|j| j.corr_f_fhat.unwrap_or(f64::NAN)),
            metrics.joints.map(|j| j.rms_e),
        )
    };
    Ok(RunRow {
        m,
        run: k,
        seed: s,
        r,
        r_mean: (r[0] + r[1] + r[2]) / 3.0,
        rms_e,
        diverged,
    })
}

fn stats(values: &[f64]) -> (f64, f64, f64) {
    let finite: Vec<f64> = values.iter().copied().filter(|v| v.is_finite()).collect();
    if finite.is_empty() {
        return (f64::NAN, f64::NAN, f64::NAN);
    }
    let min = finite.iter().copied().fold(f64::INFINITY, f64::min);
    let max = finite.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    (min, max, finite.iter().sum::<f64>() / finite.len() as f64)
}

pub fn run(ctx: &Context) -> Result<Outcome> {
    let dir = ctx.dir("e3")?;
    let runs_per_m = if ctx.quick { 2 } else { 9 };
    let jobs: Vec<(usize, usize)> = (4..=12)
        .flat_map(|m| (1..=runs_per_m).map(move |k| (m, k)))
        .collect();
    let cfg = config(ctx);
    let started = std::time::Instant::now();
    let rows: Vec<RunRow> = jobs
        .par_iter()
        .map(|&(m, k)| one_run(&cfg, m, k))
        .collect::<Result<_>>()?;
    let sweep_seconds = started.elapsed().as_secs_f64();
    let diverged = rows.iter().filter(|r| r.diverged).count();

    let summary: Vec<SummaryRow> = PAPER_TABLE_1
        .iter()
        .map(|&(m, pmin, pmax, pmean)| {
            let of_m: Vec<&RunRow> = rows.iter().filter(|r| r.m == m).collect();
            let (r_min, r_max, r_mean) = stats(&of_m.iter().map(|r| r.r_mean).collect::<Vec<_>>());
            let per_joint =
                std::array::from_fn(|i| stats(&of_m.iter().map(|r| r.r[i]).collect::<Vec<_>>()));
            SummaryRow {
                m,
                runs: of_m.len(),
                r_min,
                r_max,
                r_mean,
                r_per_joint: per_joint,
                paper_min: pmin,
                paper_max: pmax,
                paper_mean: pmean,
            }
        })
        .collect();

    // the FMU cross-check: the first 9-node configuration, network and Gamma set by name
    let (cm, ck) = (9, 1);
    let cseed = seed(cm, ck);
    let (trace, _) = in_process(&cfg, cm, cseed)?;
    let mut parameters = network_parameters(&random_centres(cm, cseed), GAMMA);
    parameters.push(("RbfSmc.robust".into(), "sign".into()));
    let fmu = ctx.run(
        Some(&dir),
        "crosscheck_fmu_m9_seed901",
        "RbfSmc through the FMUs",
        &ctx.scenario(ControllerKind::Rbf, Disturbance::General, parameters),
    )?;
    let n = trace.samples.len();
    if fmu.trace.samples.len() < n {
        bail!(
            "the FMU run has {} points, the in-process one {n}",
            fmu.trace.samples.len()
        );
    }
    let (mut dtau, mut dq) = (0.0f64, 0.0f64);
    for (a, b) in trace.samples.iter().zip(&fmu.trace.samples) {
        dtau = dtau.max((a.tau - b.tau).abs().max());
        dq = dq.max((a.q - b.q).abs().max());
    }
    let fmu_same_span = Trace {
        h: fmu.trace.h,
        samples: fmu.trace.samples[..n].to_vec(),
    };
    let cross = CrossCheck {
        m: cm,
        seed: cseed,
        samples_compared: n,
        max_abs_diff_tau: dtau,
        max_abs_diff_q: dq,
        r_in_process: r_of(&trace)?,
        r_fmu: r_of(&fmu_same_span)?,
    };
    println!(
        "E3 cross-check (m = {cm}, seed {cseed}): max |tau_inproc - tau_fmu| = {dtau:e} N m, max |q diff| = {dq:e} rad over {n} samples"
    );
    // The cross-check is a check: Table 1's in-process figures stand for the FMUs only if the
    // two runs agree (they do to about 1e-13).
    if !(dtau <= 1e-9 && dq <= 1e-9) {
        bail!(
            "E3 cross-check failed: the FMU run differs from the in-process one by {dtau:e} N m, {dq:e} rad"
        );
    }

    // files
    let mut w = csv::Writer::from_path(dir.join("runs.csv"))?;
    w.write_record([
        "m", "run", "seed", "R1", "R2", "R3", "R_mean", "rms_e1", "rms_e2", "rms_e3", "diverged",
    ])?;
    for r in &rows {
        let mut rec = vec![r.m.to_string(), r.run.to_string(), r.seed.to_string()];
        rec.extend(r.r.iter().map(f64::to_string));
        rec.push(r.r_mean.to_string());
        rec.extend(r.rms_e.iter().map(f64::to_string));
        rec.push(r.diverged.to_string());
        w.write_record(&rec)?;
    }
    w.flush()?;
    let mut w = csv::Writer::from_path(dir.join("metrics.csv"))?;
    w.write_record([
        "m",
        "runs",
        "R_min",
        "R_max",
        "R_mean",
        "R1_min",
        "R1_max",
        "R1_mean",
        "R2_min",
        "R2_max",
        "R2_mean",
        "R3_min",
        "R3_max",
        "R3_mean",
        "paper_min",
        "paper_max",
        "paper_mean",
    ])?;
    for s in &summary {
        let mut rec = vec![s.m.to_string(), s.runs.to_string()];
        rec.extend(
            [s.r_min, s.r_max, s.r_mean]
                .iter()
                .chain(s.r_per_joint.iter().flat_map(|(a, b, c)| [a, b, c]))
                .chain(&[s.paper_min, s.paper_max, s.paper_mean])
                .map(f64::to_string),
        );
        w.write_record(&rec)?;
    }
    w.flush()?;
    #[derive(Serialize)]
    struct All<'a> {
        gamma: f64,
        duration: f64,
        step: f64,
        disturbance: &'static str,
        window_start: f64,
        seeds: &'static str,
        centres: &'static str,
        sweep_seconds: f64,
        summary: &'a [SummaryRow],
        runs: &'a [RunRow],
        crosscheck: &'a CrossCheck,
    }
    crate::write_json(
        &dir.join("metrics.json"),
        &All {
            gamma: GAMMA,
            duration: ctx.duration(),
            step: ctx.step(),
            disturbance: "general",
            window_start: 5.0,
            seeds: "seed = 100 m + k for run k = 1..9",
            centres: "robotarm::tuner::random_centres(m, seed): centres uniform in |c_d| <= (0.5, 2, 0.3, 0.3, 0.3), widths log-uniform in [0.05, 10]",
            sweep_seconds,
            summary: &summary,
            runs: &rows,
            crosscheck: &cross,
        },
    )?;
    let curve = |f: &dyn Fn(&SummaryRow) -> f64| -> Vec<(f64, f64)> {
        summary
            .iter()
            .filter(|s| f(s).is_finite())
            .map(|s| (s.m as f64, f(s)))
            .collect()
    };
    plot::line_chart(
        &dir.join("r_vs_nodes.svg"),
        &format!(
            "Table 1: R(f, fhat), joint-averaged, t >= 5 s, {runs_per_m} seeded runs per m (Gamma = 100, general)"
        ),
        ("hidden nodes m", "correlation R"),
        &[
            ("ours: mean".into(), curve(&|s| s.r_mean)),
            ("ours: min".into(), curve(&|s| s.r_min)),
            ("ours: max".into(), curve(&|s| s.r_max)),
            ("paper: mean".into(), curve(&|s| s.paper_mean)),
        ],
    )
    .context("Table 1 chart")?;

    // claims
    let best = summary
        .iter()
        .filter(|s| s.r_mean.is_finite())
        .max_by(|a, b| a.r_mean.total_cmp(&b.r_mean));
    let best_m = best.map_or(0, |s| s.m);
    let at = |m: usize| {
        summary
            .iter()
            .find(|s| s.m == m)
            .map_or(f64::NAN, |s| s.r_mean)
    };
    let means: String = summary
        .iter()
        .map(|s| format!("{}: {}", s.m, num(s.r_mean)))
        .collect::<Vec<_>>()
        .join(", ");
    let claims = vec![
        Claim {
            id: "E3.a".into(),
            paper: "Table 1: the mean R is largest at m = 9 hidden nodes".into(),
            ours: format!("mean R by m = {means}; largest at m = {best_m}"),
            test: "argmax over m of our mean R is 9".into(),
            holds: best_m == 9,
        },
        Claim {
            id: "E3.b".into(),
            paper: "Table 1: mean R at m = 9 is 0.8523 (min 0.8262, max 0.8883)".into(),
            ours: format!(
                "mean R at m = 9: {} (min {}, max {})",
                num(at(9)),
                num(summary[5].r_min),
                num(summary[5].r_max)
            ),
            test: "abs(ours - 0.8523) <= 0.05".into(),
            holds: (at(9) - 0.8523).abs() <= 0.05,
        },
        Claim {
            id: "E3.c".into(),
            paper: "Table 1: R grows from m = 4 (0.3843) to m = 9 (0.8523)".into(),
            ours: format!("mean R at m = 4: {}, at m = 9: {}", num(at(4)), num(at(9))),
            test: "our mean R at m = 9 > at m = 4".into(),
            holds: at(9) > at(4),
        },
    ];

    let mut text = report::header(
        ctx,
        "E3",
        "Table 1, correlation R against the number of hidden nodes",
        &format!(
            "For each m = 4..12, {runs_per_m} runs with random centres and widths \
             `robotarm::tuner::random_centres(m, seed)` (centres uniform in the tuner's box \
             |c_d| <= (0.5, 2, 0.3, 0.3, 0.3), widths log-uniform in [0.05, 10]), seed = 100 m + k \
             for run k = 1..{runs_per_m}. RbfSmc law with **Gamma = {GAMMA}**, sgn robust term, Kv = 50, \
             Lambda = 5; paper plant, general disturbance, {} s at h = 1 ms. R = Pearson(f_i, fhat_i) \
             on t >= 5 s per joint (f from docs/MODEL.md 2a incl. tau_d), averaged over the joints; min / \
             max / mean over the runs. The {} runs ran in-process ({} diverged) in {sweep_seconds:.1} s.",
            ctx.duration(),
            rows.len(),
            diverged
        ),
    );
    let _ = writeln!(
        text,
        "**FMU cross-check** (m = {cm}, seed {cseed}: nodes, c[d,j], b[j], Gamma and robust set by \
         name on RbfSmc.fmu, run with fmi-master): over {n} communication points, max |tau \
         in-process - tau FMU| = {dtau:e} N m, max |q diff| = {dq:e} rad; R per joint in-process \
         {:?}, through the FMUs {:?}.\n",
        cross.r_in_process, cross.r_fmu
    );
    text.push_str("## Claims\n\n");
    text.push_str(&report::claims_markdown(&claims));
    text.push_str("\n## Table 1, ours next to the paper's\n\n");
    text.push_str("| m | ours min | ours max | ours mean | mean R joint 1 / 2 / 3 | paper min | paper max | paper mean |\n|---|---|---|---|---|---|---|---|\n");
    for s in &summary {
        let _ = writeln!(
            text,
            "| {} | {} | {} | {} | {} | {} | {} | {} |",
            s.m,
            num(s.r_min),
            num(s.r_max),
            num(s.r_mean),
            report::joints3(s.r_per_joint.map(|j| j.2)),
            s.paper_min,
            s.paper_max,
            s.paper_mean
        );
    }
    text.push_str(
        "\n## Files\n\n- `runs.csv`: every run (m, seed, R per joint, RMS e per joint)\n- \
         `metrics.csv` / `metrics.json`: the table above (JSON also holds every run and the \
         cross-check)\n- `r_vs_nodes.svg`: our mean / min / max R vs m next to the paper's mean\n- \
         `crosscheck_fmu_m9_seed901.csv`: the master's CSV of the FMU run of the cross-check\n",
    );
    let report = report::write_report(&dir, &text)?;
    Ok(Outcome {
        id: "E3",
        title: "Table 1: R vs hidden nodes".into(),
        report,
        claims,
        headline: vec![
            format!("mean R by m: {means} (paper: 0.3843 .. 0.8523 at m = 9)"),
            format!(
                "FMU vs in-process (m = 9, seed {cseed}): max |delta tau| = {dtau:e} N m over {n} points"
            ),
        ],
        wall_seconds: 0.0,
    })
}
