//! E4: PSO tuning of the centres and widths (docs/MODEL.md section 3): convergence history, the
//! tuned set, and the closed loop before (untuned 9-node grid) and after (tuned) through the
//! FMUs.

use super::report::{self, Claim, Outcome, Quantity, joints3, num, per_joint};
use super::{Context, FmuRun, network_parameters};
use crate::plot;
use crate::scenario::{ControllerKind, Disturbance};
use crate::tune::{self, TuneArgs};
use anyhow::Result;
use robotarm::control::{CentreSet, improved_centre_set};
use robotarm::tuner::{self, TunerSettings};
use std::fmt::Write as _;

/// J of the shipped set as recorded when it was shipped (src/control/rbf.rs, doc of
/// `IMPROVED_CENTRES_JSON`): a reference the fresh run is compared with, not a result.
const RECORDED_SHIPPED_J: f64 = 213.2;

fn args(ctx: &Context) -> TuneArgs {
    let d = TunerSettings::default();
    TuneArgs {
        seed: d.seed,
        particles: if ctx.quick { 6 } else { d.particles },
        iterations: if ctx.quick { 4 } else { d.iterations },
        nodes: d.nodes,
        horizon: d.horizon,
        window_start: d.window_start,
        step: d.h,
        width_bounds: d.width_bounds.to_vec(),
        centre_bounds: d.centre_bounds.to_vec(),
        inertia_start: d.inertia_start,
        inertia_end: d.inertia_end,
        c1: d.c1,
        c2: d.c2,
        vmax_fraction: d.vmax_fraction,
        gamma: d.controller.gamma,
        threads: 0,
        out: ctx.out.join("e4").join("tune"),
        write_defaults: false,
    }
}

fn write_set_csv(path: &std::path::Path, set: &CentreSet) -> Result<()> {
    let mut w = csv::Writer::from_path(path)?;
    w.write_record(["node", "c_e", "c_de", "c_qd", "c_dqd", "c_ddqd", "b"])?;
    for j in 0..set.nodes {
        let mut row = vec![(j + 1).to_string()];
        row.extend(set.centres.iter().map(|c| c[j].to_string()));
        row.push(set.widths[j].to_string());
        w.write_record(&row)?;
    }
    w.flush()?;
    Ok(())
}

/// The largest absolute difference of a centre or width of two sets (over the used nodes);
/// infinite if the node counts differ.
fn set_difference(a: &CentreSet, b: &CentreSet) -> f64 {
    if a.nodes != b.nodes {
        return f64::INFINITY;
    }
    let mut d = 0.0f64;
    for j in 0..a.nodes {
        for (ca, cb) in a.centres.iter().zip(&b.centres) {
            d = d.max((ca[j] - cb[j]).abs());
        }
        d = d.max((a.widths[j] - b.widths[j]).abs());
    }
    d
}

pub fn run(ctx: &Context) -> Result<Outcome> {
    let dir = ctx.dir("e4")?;
    let targs = args(ctx);
    let settings = targs.settings();
    let (result, tune_seconds) = tune::run(&targs)?;
    let grid = tuner::grid_centres(settings.nodes);
    let grid_j = tuner::fitness(&settings, &grid)?;
    let shipped = improved_centre_set();
    let shipped_j = tuner::fitness(&settings, &shipped)?;
    crate::write_json(&dir.join("tuned_centres.json"), &result.best)?;
    write_set_csv(&dir.join("tuned_centres.csv"), &result.best)?;

    // convergence history: log10 J when it spans decades (a diverging particle scores 1e12)
    let (lo, hi) = result
        .history
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), h| {
            (a.min(h.1), b.max(h.2))
        });
    let log = hi > 100.0 * lo;
    let scale = |j: f64| if log { j.log10() } else { j };
    let hist = |f: &dyn Fn(&(usize, f64, f64)) -> f64| -> Vec<(f64, f64)> {
        result
            .history
            .iter()
            .map(|h| (h.0 as f64, scale(f(h))))
            .collect()
    };
    plot::line_chart(
        &dir.join("pso_history.svg"),
        &format!(
            "PSO, seed {}, {} particles x {} iterations: J vs iteration (untuned grid J = {})",
            targs.seed,
            targs.particles,
            targs.iterations,
            num(grid_j)
        ),
        ("iteration", if log { "log10 J" } else { "J" }),
        &[
            ("best J so far".into(), hist(&|h| h.1)),
            ("mean J of the swarm".into(), hist(&|h| h.2)),
            (
                "untuned grid".into(),
                vec![
                    (0.0, scale(grid_j)),
                    (targs.iterations as f64, scale(grid_j)),
                ],
            ),
        ],
    )?;
    plot::line_chart(
        &dir.join("pso_best.svg"),
        "PSO: best J so far (linear)",
        ("iteration", "J"),
        &[(
            "best J".into(),
            result.history.iter().map(|h| (h.0 as f64, h.1)).collect(),
        )],
    )?;

    // before / after through the FMUs
    let mut runs: Vec<FmuRun> = Vec::new();
    for dist in [Disturbance::General, Disturbance::Large] {
        let d = format!("{dist:?}").to_lowercase();
        let cases = [
            (
                format!("grid_{d}"),
                "before: untuned 9-node grid",
                network_parameters(&grid, settings.controller.gamma),
            ),
            (
                format!("tuned_{d}"),
                "after: this run's PSO set",
                network_parameters(&result.best, settings.controller.gamma),
            ),
            (
                format!("shipped_{d}"),
                "shipped RbfSmc defaults",
                Vec::new(),
            ),
        ];
        for (key, label, params) in cases {
            let s = ctx.scenario(ControllerKind::Rbf, dist, params);
            runs.push(ctx.run(Some(&dir), &key, label, &s)?);
        }
        let these: Vec<&FmuRun> = runs[runs.len() - 3..].iter().collect();
        report::overlay_figure(
            &dir.join(format!("before_after_{d}.svg")),
            &format!(
                "{dist:?} disturbance: RbfSmc with the untuned grid vs the PSO set ({} s, FMUs)",
                ctx.duration()
            ),
            &these,
            &[Quantity::Position, Quantity::Error, Quantity::Torque],
            None,
        )?;
    }
    let refs: Vec<&FmuRun> = runs.iter().collect();
    report::write_metrics(&dir, &refs)?;

    let rms = |r: &FmuRun| per_joint(&r.metrics, |j| j.rms_e);
    let tv = |r: &FmuRun| per_joint(&r.metrics, |j| j.tv_tau);
    let better: usize = [0, 3]
        .iter()
        .map(|&b| {
            (0..3)
                .filter(|&i| rms(&runs[b + 1])[i] < rms(&runs[b])[i])
                .count()
        })
        .sum();
    let same_as_shipped = (result.best_j - shipped_j).abs() <= 1e-9 * shipped_j.abs();
    let claims = vec![
        Claim {
            id: "E4.a".into(),
            paper: "PSO-optimised c and b \"are close to the optimal value\" (docs/MODEL.md 3: a good run reaches J ~ 200-250, the grid far worse)".into(),
            ours: format!(
                "best J = {} after {} evaluations; untuned grid J = {}",
                num(result.best_j),
                result.evaluations,
                num(grid_j)
            ),
            test: "tuned J < grid J".into(),
            holds: result.best_j < grid_j,
        },
        Claim {
            id: "E4.b".into(),
            paper: "the optimised network improves the closed loop (20 s, through the FMUs)".into(),
            ours: format!(
                "RMS e general: grid {} -> tuned {}; large: grid {} -> tuned {}",
                joints3(rms(&runs[0])),
                joints3(rms(&runs[1])),
                joints3(rms(&runs[3])),
                joints3(rms(&runs[4]))
            ),
            test: format!(
                "tuned RMS e < grid RMS e on all 3 joints under both disturbances (holds on {better} of 6)"
            ),
            holds: better == 6,
        },
        Claim {
            id: "E4.c".into(),
            paper: format!(
                "project: the shipped RbfSmc set is the seed-1 default PSO run (recorded J = {RECORDED_SHIPPED_J})"
            ),
            ours: format!(
                "fresh run ({} x {}): J = {}; the shipped set re-evaluated now: J = {}",
                targs.particles,
                targs.iterations,
                result.best_j,
                shipped_j
            ),
            test: format!(
                "fresh best J equals the shipped set's J (relative 1e-9); largest difference of a centre or width between the two sets: {:e}",
                set_difference(&result.best, &shipped)
            ),
            holds: same_as_shipped,
        },
    ];

    let mut text = report::header(
        ctx,
        "E4",
        "PSO tuning of the RBF centres and widths",
        &format!(
            "`robotarm::tuner::tune` with the settings of docs/MODEL.md section 3{}: seed {}, {} \
             particles, {} iterations, m = {}, fitness runs 2 x {} s (general + large) at h = 1 ms \
             with Gamma = {}, sgn; inertia {} -> {}, c1 = c2 = {}, |v| <= {} span. Tuning took \
             {tune_seconds:.1} s in-process. Before/after: RbfSmc.fmu with the untuned grid \
             (`grid_centres(9)`: centres evenly spaced over the box on every input, b = 1), with \
             this run's set (both loaded by name: nodes, c[d,j], b[j], Gamma), and at its shipped \
             defaults, {} s through the FMUs under the general and the large disturbance.",
            if ctx.quick {
                " except a smaller swarm (quick)"
            } else {
                ""
            },
            targs.seed,
            targs.particles,
            targs.iterations,
            targs.nodes,
            targs.horizon,
            targs.gamma,
            targs.inertia_start,
            targs.inertia_end,
            targs.c1,
            targs.vmax_fraction,
            ctx.duration()
        ),
    );
    text.push_str("## Claims\n\n");
    text.push_str(&report::claims_markdown(&claims));
    text.push_str(
        "\n## Convergence\n\n| iteration | best J | mean J of the swarm |\n|---|---|---|\n",
    );
    for (i, b, m) in &result.history {
        let _ = writeln!(text, "| {i} | {} | {} |", num(*b), num(*m));
    }
    text.push_str("\n## The tuned set (m = 9)\n\n| node | c_e | c_de | c_qd | c_dqd | c_ddqd | b |\n|---|---|---|---|---|---|---|\n");
    let set = &result.best;
    for j in 0..set.nodes {
        let c: Vec<String> = set.centres.iter().map(|c| format!("{:.4}", c[j])).collect();
        let _ = writeln!(
            text,
            "| {} | {} | {:.4} |",
            j + 1,
            c.join(" | "),
            set.widths[j]
        );
    }
    text.push_str("\n## Closed loop before / after, through the FMUs\n\n");
    text.push_str(&report::metrics_markdown(&refs));
    let _ = writeln!(
        text,
        "\nTV of tau general: grid {} -> tuned {}; large: grid {} -> tuned {}.",
        joints3(tv(&runs[0])),
        joints3(tv(&runs[1])),
        joints3(tv(&runs[3])),
        joints3(tv(&runs[4]))
    );
    text.push_str(
        "\n## Files\n\n- `tune/history.csv`, `tune/result.json`: the tuner's own record (history, \
         best set, settings, wall time)\n- `tuned_centres.json` (a `CentreSet`), `tuned_centres.csv`\n- \
         `pso_history.svg` (best and mean J per iteration; log10 if they span decades), `pso_best.svg`\n- \
         `{grid,tuned,shipped}_{general,large}.csv`: the master's CSV of each FMU run; \
         `before_after_{general,large}.svg`\n- `metrics.json`, `metrics.csv`\n",
    );
    let report = report::write_report(&dir, &text)?;
    Ok(Outcome {
        id: "E4",
        title: "PSO tuning, before/after".into(),
        report,
        claims,
        headline: vec![
            format!(
                "PSO {} x {} in {tune_seconds:.1} s: best J = {} vs untuned grid J = {}; shipped set J = {}",
                targs.particles,
                targs.iterations,
                num(result.best_j),
                num(grid_j),
                num(shipped_j)
            ),
            format!(
                "FMU RMS e general grid {} -> tuned {}; large grid {} -> tuned {}",
                joints3(rms(&runs[0])),
                joints3(rms(&runs[1])),
                joints3(rms(&runs[3])),
                joints3(rms(&runs[4]))
            ),
        ],
        wall_seconds: 0.0,
    })
}
