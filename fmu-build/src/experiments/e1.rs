//! E1: the three controllers under the general disturbance (the paper's Figs. 3-20), and the
//! comparison E2 reuses for the large disturbance.

use super::report::{self, Claim, Outcome, Quantity, joints_below, joints3, num, per_joint};
use super::{Context, FmuRun};
use crate::scenario::{ControllerKind, Disturbance};
use anyhow::Result;
use std::path::Path;

/// The three controllers, in plot order.
pub const CONTROLLERS: [(ControllerKind, &str, &str); 3] = [
    (ControllerKind::Fuzzy, "fuzzy", "fuzzy SMC"),
    (ControllerKind::RbfPlain, "rbf_plain", "plain RBF-NN SMC"),
    (
        ControllerKind::Rbf,
        "rbf_improved",
        "improved RBF-NN SMC (PSO)",
    ),
];

/// Runs the three controllers under `disturbance` through the FMUs, writes their CSVs, the
/// metrics and the overlay figure into `dir`; returns [fuzzy, plain, improved].
pub fn compare(ctx: &Context, dir: &Path, disturbance: Disturbance) -> Result<[FmuRun; 3]> {
    let mut runs = Vec::new();
    for (kind, key, label) in CONTROLLERS {
        let scenario = ctx.scenario(kind, disturbance, Vec::new());
        runs.push(ctx.run(Some(dir), key, label, &scenario)?);
    }
    let runs: [FmuRun; 3] = runs.try_into().map_err(|_| anyhow::anyhow!("three runs"))?;
    let refs: Vec<&FmuRun> = runs.iter().collect();
    report::write_metrics(dir, &refs)?;
    let title = format!(
        "{disturbance:?} disturbance: fuzzy SMC vs plain vs improved RBF-NN SMC, {} s at 1 ms (FMUs + fmi-master)",
        ctx.duration()
    );
    report::overlay_figure(
        &dir.join("comparison.svg"),
        &title,
        &refs,
        &[Quantity::Position, Quantity::Error, Quantity::Torque],
        None,
    )?;
    // the error after the transient, where the three differ by orders of magnitude less than
    // the first second shows
    report::overlay_figure(
        &dir.join("comparison_after_5s.svg"),
        &format!("{title}, t >= 5 s"),
        &refs,
        &[Quantity::Error, Quantity::Torque],
        Some((5.0, ctx.duration())),
    )?;
    Ok(runs)
}

/// The one-line summary of a comparison: joint-mean RMS e and TV of [fuzzy, plain, improved].
pub fn headline(runs: &[FmuRun; 3]) -> String {
    let mean = |v: [f64; 3]| num((v[0] + v[1] + v[2]) / 3.0);
    let [fz, pl, im] = runs;
    format!(
        "joint-mean RMS e [rad]: fuzzy {}, plain {}, improved {}; joint-mean TV [N m/s]: fuzzy {}, plain {}, improved {}",
        mean(rms_e(fz)),
        mean(rms_e(pl)),
        mean(rms_e(im)),
        mean(tv(fz)),
        mean(tv(pl)),
        mean(tv(im))
    )
}

/// The error and chattering numbers of a comparison, as text.
pub fn rms_e(r: &FmuRun) -> [f64; 3] {
    per_joint(&r.metrics, |j| j.rms_e)
}

pub fn tv(r: &FmuRun) -> [f64; 3] {
    per_joint(&r.metrics, |j| j.tv_tau)
}

/// "improved has the smallest RMS e on every joint": the claim of both E1 and E2.
pub fn smallest_error_claim(id: &str, paper: &str, runs: &[FmuRun; 3]) -> Claim {
    let [fz, pl, im] = runs;
    let below = (0..3)
        .filter(|&i| rms_e(im)[i] < rms_e(fz)[i] && rms_e(im)[i] < rms_e(pl)[i])
        .count();
    Claim {
        id: id.into(),
        paper: paper.into(),
        ours: format!(
            "RMS e (t >= 5 s, joints 1/2/3) [rad]: fuzzy {}; plain {}; improved {}",
            joints3(rms_e(fz)),
            joints3(rms_e(pl)),
            joints3(rms_e(im))
        ),
        test: format!("improved RMS e < both others on all 3 joints (holds on {below})"),
        holds: below == 3,
    }
}

pub fn run(ctx: &Context) -> Result<Outcome> {
    let dir = ctx.dir("e1")?;
    let runs = compare(ctx, &dir, Disturbance::General)?;
    let [fz, pl, im] = &runs;
    let mut claims = vec![smallest_error_claim(
        "E1.a",
        "general disturbance: \"the tracking effect of improved RBF is the best\"",
        &runs,
    )];
    let fz_vs_im = joints_below(rms_e(im), rms_e(fz));
    let fz_vs_pl = joints_below(rms_e(pl), rms_e(fz));
    claims.push(Claim {
        id: "E1.b".into(),
        paper: "FSMC: \"the error of system is larger\" (than the RBF methods)".into(),
        ours: format!(
            "RMS e fuzzy {} vs plain {} vs improved {}",
            joints3(rms_e(fz)),
            joints3(rms_e(pl)),
            joints3(rms_e(im))
        ),
        test: format!(
            "fuzzy RMS e > both RBF methods on all 3 joints (fuzzy > improved on {fz_vs_im}, fuzzy > plain on {fz_vs_pl})"
        ),
        holds: (0..3).all(|i| rms_e(fz)[i] > rms_e(pl)[i] && rms_e(fz)[i] > rms_e(im)[i]),
    });
    let im_least = (0..3)
        .filter(|&i| tv(im)[i] < tv(fz)[i] && tv(im)[i] < tv(pl)[i])
        .count();
    claims.push(Claim {
        id: "E1.c".into(),
        paper: "the improved method \"reduces the chattering effectively\"; FSMC chattering \"very obvious\" (FSMC at its default Phi_d = Kf here; Phi_d = 50 in E5)".into(),
        ours: format!(
            "TV of tau [N m/s]: fuzzy {}; plain {}; improved {}",
            joints3(tv(fz)),
            joints3(tv(pl)),
            joints3(tv(im))
        ),
        test: format!("improved TV < both others on all 3 joints (holds on {im_least})"),
        holds: im_least == 3,
    });
    let pl_below = joints_below(tv(pl), tv(fz));
    claims.push(Claim {
        id: "E1.d".into(),
        paper: "\"the control input of RBF neural network sliding mode control is superior to fuzzy sliding mode\"".into(),
        ours: format!(
            "TV of tau: plain {} vs fuzzy {}; RMS tau plain {} vs fuzzy {}",
            joints3(tv(pl)),
            joints3(tv(fz)),
            joints3(per_joint(&pl.metrics, |j| j.rms_tau)),
            joints3(per_joint(&fz.metrics, |j| j.rms_tau))
        ),
        test: format!("plain TV < fuzzy TV on all 3 joints (holds on {pl_below})"),
        holds: pl_below == 3,
    });
    let refs: Vec<&FmuRun> = runs.iter().collect();
    let mut text = report::header(
        ctx,
        "E1",
        "three controllers under the general disturbance",
        &format!(
            "Paper plant, general disturbance alpha = (0.8, 4.5, 4.5), beta = 1; q_d = 0.2 sin t; \
             {} s at h = 1 ms through RobotArm3.fmu + RbfSmc.fmu / FuzzySmc.fmu with fmi-master. \
             Controllers: FuzzySmc at its defaults (Kf = (150, 250, 180), Phi_d = Kf); plain \
             RBF-NN SMC = RbfSmc with m = 7, flat centres, b = 10, Gamma = 15 (docs/MODEL.md 2a); \
             improved = RbfSmc at its defaults (shipped PSO-tuned 9-node set, Gamma = 100, sgn). \
             Kv = 50 and Lambda = 5 for all three.",
            ctx.duration()
        ),
    );
    text.push_str("## Claims\n\n");
    text.push_str(&report::claims_markdown(&claims));
    text.push_str("\n## Metrics (docs/MODEL.md section 4; RMS/max/TV/HF/flips/R on t >= 5 s, IAE over the run)\n\n");
    text.push_str(&report::metrics_markdown(&refs));
    text.push_str(
        "\n## Files\n\n- `fuzzy.csv`, `rbf_plain.csv`, `rbf_improved.csv`: every output of both \
         units at every communication point, as the master writes it\n- `metrics.json`, \
         `metrics.csv`\n- `comparison.svg`: per joint, desired vs the three positions, the three \
         errors, the three torques; `comparison_after_5s.svg`: error and torque on t >= 5 s\n",
    );
    let report = report::write_report(&dir, &text)?;
    Ok(Outcome {
        id: "E1",
        title: "three controllers, general disturbance".into(),
        report,
        claims,
        headline: vec![headline(&runs)],
        wall_seconds: 0.0,
    })
}
