//! What the experiments hand back and write: claims with computed verdicts, metrics tables
//! (JSON, CSV, Markdown), overlay figures and the joined report.

use super::{Context, FmuRun};
use crate::plot::{self, Row, Series};
use anyhow::{Context as _, Result};
use robotarm::closed_loop::Sample;
use robotarm::metrics::{JointMetrics, RunMetrics};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// One claim of the paper, with our number and whether it holds.
pub struct Claim {
    /// e.g. "E1.a".
    pub id: String,
    /// What the paper says (quoted or paraphrased, with its number if it gives one).
    pub paper: String,
    /// What we measured, with numbers.
    pub ours: String,
    /// The test applied to our numbers.
    pub test: String,
    pub holds: bool,
}

impl Claim {
    pub fn verdict(&self) -> &'static str {
        if self.holds {
            "reproduces"
        } else {
            "does not reproduce"
        }
    }
}

/// What an experiment produced.
pub struct Outcome {
    pub id: &'static str,
    pub title: String,
    /// Its REPORT.md.
    pub report: PathBuf,
    pub claims: Vec<Claim>,
    /// One-line key numbers for the joined report.
    pub headline: Vec<String>,
    pub wall_seconds: f64,
}

/// A compact number: 3 significant digits, scientific when small or large.
pub fn num(x: f64) -> String {
    if !x.is_finite() {
        return format!("{x}");
    }
    let a = x.abs();
    if a != 0.0 && !(1e-2..1e4).contains(&a) {
        format!("{x:.3e}")
    } else if a >= 100.0 {
        format!("{x:.1}")
    } else if a >= 1.0 {
        format!("{x:.3}")
    } else {
        format!("{x:.4}")
    }
}

/// Per-joint numbers as "a / b / c".
pub fn joints3(v: [f64; 3]) -> String {
    format!("{} / {} / {}", num(v[0]), num(v[1]), num(v[2]))
}

/// A metric of the three joints of a run.
pub fn per_joint(m: &RunMetrics, f: impl Fn(&JointMetrics) -> f64) -> [f64; 3] {
    [f(&m.joints[0]), f(&m.joints[1]), f(&m.joints[2])]
}

/// On how many joints `a[i] < b[i]`.
pub fn joints_below(a: [f64; 3], b: [f64; 3]) -> usize {
    (0..3).filter(|&i| a[i] < b[i]).count()
}

#[derive(Serialize)]
struct MetricsEntry<'a> {
    case: &'a str,
    label: &'a str,
    disturbance: String,
    csv: Option<String>,
    wall_seconds: f64,
    bindings: Vec<String>,
    metrics: &'a RunMetrics,
}

const METRIC_COLUMNS: [&str; 9] = [
    "rms_e",
    "max_abs_e",
    "iae",
    "ise",
    "rms_tau",
    "tv_tau",
    "hf_tau",
    "r_flips",
    "corr_f_fhat",
];

fn metric_values(j: &JointMetrics) -> [Option<f64>; 9] {
    [
        Some(j.rms_e),
        Some(j.max_abs_e),
        Some(j.iae),
        Some(j.ise),
        Some(j.rms_tau),
        Some(j.tv_tau),
        Some(j.hf_tau),
        Some(j.r_flips),
        j.corr_f_fhat,
    ]
}

/// `metrics.json` (one entry per run, docs/MODEL.md section 4 per joint) and `metrics.csv` (one
/// row per run and joint).
pub fn write_metrics(dir: &Path, runs: &[&FmuRun]) -> Result<()> {
    let entries: Vec<MetricsEntry> = runs
        .iter()
        .map(|r| MetricsEntry {
            case: &r.key,
            label: &r.label,
            disturbance: format!("{:?}", r.disturbance).to_lowercase(),
            csv: r
                .csv
                .as_ref()
                .and_then(|p| p.file_name())
                .map(|f| f.to_string_lossy().into_owned()),
            wall_seconds: r.wall_seconds,
            bindings: r
                .bindings
                .iter()
                // the 54 network values of a loaded set are in the CSV of the set, not here
                .filter(|(k, _)| !k.contains(".c[") && !k.contains(".b["))
                .map(|(k, v)| format!("{k}={v}"))
                .collect(),
            metrics: &r.metrics,
        })
        .collect();
    crate::write_json(&dir.join("metrics.json"), &entries)?;
    let path = dir.join("metrics.csv");
    let mut w = csv::Writer::from_path(&path)
        .with_context(|| format!("cannot write {}", path.display()))?;
    let mut header = vec!["case", "label", "disturbance", "joint"];
    header.extend(METRIC_COLUMNS);
    w.write_record(&header)?;
    for r in runs {
        for (i, j) in r.metrics.joints.iter().enumerate() {
            let mut row = vec![
                r.key.clone(),
                r.label.clone(),
                format!("{:?}", r.disturbance).to_lowercase(),
                (i + 1).to_string(),
            ];
            row.extend(
                metric_values(j)
                    .iter()
                    .map(|v| v.map_or(String::new(), |x| x.to_string())),
            );
            w.write_record(&row)?;
        }
    }
    w.flush()?;
    Ok(())
}

/// The metrics of the runs as one Markdown table (a row per run and joint).
pub fn metrics_markdown(runs: &[&FmuRun]) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "| run | joint | RMS e [rad] | max abs e [rad] | IAE [rad s] | RMS tau [N m] | TV tau [N m/s] | HF tau [N m] | r flips [1/s] | R(f, fhat) |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|");
    for r in runs {
        for (i, j) in r.metrics.joints.iter().enumerate() {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
                r.label,
                i + 1,
                num(j.rms_e),
                num(j.max_abs_e),
                num(j.iae),
                num(j.rms_tau),
                num(j.tv_tau),
                num(j.hf_tau),
                num(j.r_flips),
                j.corr_f_fhat.map_or("-".into(), num)
            );
        }
    }
    s
}

/// The claims as a Markdown table.
pub fn claims_markdown(claims: &[Claim]) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "| claim | the paper | ours | test | verdict |");
    let _ = writeln!(s, "|---|---|---|---|---|");
    for c in claims {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | **{}** |",
            c.id,
            c.paper,
            c.ours,
            c.test,
            c.verdict()
        );
    }
    s
}

/// A quantity of the overlay figure.
#[derive(Clone, Copy)]
pub enum Quantity {
    /// q_d and every run's q.
    Position,
    Error,
    Torque,
    Sliding,
}

impl Quantity {
    fn name(self) -> &'static str {
        match self {
            Self::Position => "position [rad]",
            Self::Error => "tracking error e = q_d - q [rad]",
            Self::Torque => "control torque tau [N m]",
            Self::Sliding => "sliding variable r [rad/s]",
        }
    }

    fn value(self, s: &Sample, i: usize) -> f64 {
        match self {
            Self::Position => s.q[i],
            Self::Error => s.e[i],
            Self::Torque => s.tau[i],
            Self::Sliding => s.r[i],
        }
    }
}

/// One figure, a row per quantity and a column per joint, every run overlaid; `window` limits the
/// time axis (e.g. a 1 s zoom).
pub fn overlay_figure(
    path: &Path,
    title: &str,
    runs: &[&FmuRun],
    rows: &[Quantity],
    window: Option<(f64, f64)>,
) -> Result<()> {
    let samples = |r: &FmuRun| -> Vec<Sample> {
        r.trace
            .samples
            .iter()
            .filter(|s| window.is_none_or(|(a, b)| s.t >= a - 1e-9 && s.t <= b + 1e-9))
            .copied()
            .collect()
    };
    let picked: Vec<Vec<Sample>> = runs.iter().map(|r| samples(r)).collect();
    let time: Vec<f64> = picked
        .first()
        .map_or(Vec::new(), |s| s.iter().map(|s| s.t).collect());
    let rows: Vec<Row> = rows
        .iter()
        .map(|&q| Row {
            quantity: q.name().to_string(),
            joints: std::array::from_fn(|i| {
                // the runs first, so each run has the same colour in every row
                let mut curves: Vec<Series> = runs
                    .iter()
                    .zip(&picked)
                    .map(|(run, s)| Series {
                        label: run.label.clone(),
                        values: s.iter().map(|s| q.value(s, i)).collect(),
                    })
                    .collect();
                if matches!(q, Quantity::Position)
                    && let Some(first) = picked.first()
                {
                    curves.push(Series {
                        label: "desired q_d".into(),
                        values: first.iter().map(|s| s.qd[i]).collect(),
                    });
                }
                curves
            }),
        })
        .collect();
    plot::joint_figure(path, title, &time, &rows)
}

/// `<out>/REPORT.md`: every experiment's claims next to the paper's, and the key numbers.
pub fn write_joined(ctx: &Context, outcomes: &[Outcome], wall: f64) -> Result<PathBuf> {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# The paper's experiments, reproduced through the FMUs\n"
    );
    if ctx.quick {
        let _ = writeln!(
            s,
            "**QUICK MODE**: 7 s runs, few Table-1 seeds and a small swarm. These numbers only show \
             that the pipeline works; they are not the experiments' results.\n"
        );
    }
    let (n, secs) = ctx.run_stats();
    let _ = writeln!(
        s,
        "Command: `{}`. Wall time {:.1} s in all; {n} closed-loop runs through the FMUs with \
         fmi-master took {secs:.1} s; the three FMUs were loaded once ({:.3} s) and reused.\n",
        std::env::args().collect::<Vec<_>>().join(" "),
        wall,
        ctx.units.load_seconds
    );
    let _ = writeln!(
        s,
        "Setup (docs/EXPERIMENTS.md): paper plant, q(0) = dq(0) = 0, q_d = 0.2 sin t, {} s \
         at h = 1 ms, RK4 with one substep; metrics of docs/MODEL.md section 4 on t >= 5 s. Every \
         verdict below is computed from the measured numbers by the test stated next to it.\n",
        ctx.duration()
    );
    let all: Vec<&Claim> = outcomes.iter().flat_map(|o| &o.claims).collect();
    let held = all.iter().filter(|c| c.holds).count();
    let _ = writeln!(
        s,
        "**{held} of {} claims reproduce; {} do not.**\n",
        all.len(),
        all.len() - held
    );
    let _ = writeln!(s, "## Claim by claim\n");
    let _ = writeln!(s, "| claim | the paper | ours | test | verdict |");
    let _ = writeln!(s, "|---|---|---|---|---|");
    for c in &all {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | **{}** |",
            c.id,
            c.paper,
            c.ours,
            c.test,
            c.verdict()
        );
    }
    let _ = writeln!(s, "\n## Per experiment\n");
    for o in outcomes {
        let rel = o
            .report
            .strip_prefix(&ctx.out)
            .unwrap_or(&o.report)
            .display()
            .to_string();
        let _ = writeln!(
            s,
            "### {}: {} ({:.1} s)\n\n[{rel}]({rel})\n",
            o.id, o.title, o.wall_seconds
        );
        for line in &o.headline {
            let _ = writeln!(s, "- {line}");
        }
        let _ = writeln!(s);
    }
    let path = ctx.out.join("REPORT.md");
    std::fs::write(&path, s).with_context(|| format!("cannot write {}", path.display()))?;
    Ok(path)
}

/// Writes an experiment's REPORT.md.
pub fn write_report(dir: &Path, text: &str) -> Result<PathBuf> {
    let path = dir.join("REPORT.md");
    std::fs::write(&path, text).with_context(|| format!("cannot write {}", path.display()))?;
    Ok(path)
}

/// The standard head of an experiment's report.
pub fn header(ctx: &Context, id: &str, title: &str, setup: &str) -> String {
    let mut s = format!("# {id}: {title}\n\n");
    if ctx.quick {
        s.push_str(
            "**QUICK MODE** (7 s runs, reduced sampling): the numbers only show that the pipeline \
             works; they are not the experiment's results.\n\n",
        );
    }
    s.push_str(setup);
    s.push_str("\n\n");
    s
}

/// A row of [`grouped_figure`]: a quantity of a chosen subset of runs.
pub struct Group<'a> {
    pub label: String,
    pub quantity: Quantity,
    pub runs: Vec<&'a FmuRun>,
}

/// Like [`overlay_figure`] but each row overlays its own runs (e.g. sgn vs sat in one row,
/// Phi_d = Kf vs 50 in the next).
pub fn grouped_figure(
    path: &Path,
    title: &str,
    groups: &[Group],
    window: Option<(f64, f64)>,
) -> Result<()> {
    let inside = |s: &&Sample| window.is_none_or(|(a, b)| s.t >= a - 1e-9 && s.t <= b + 1e-9);
    let time: Vec<f64> = groups
        .first()
        .and_then(|g| g.runs.first())
        .map_or(Vec::new(), |r| {
            r.trace.samples.iter().filter(inside).map(|s| s.t).collect()
        });
    let rows: Vec<Row> = groups
        .iter()
        .map(|g| Row {
            quantity: g.label.clone(),
            joints: std::array::from_fn(|i| {
                g.runs
                    .iter()
                    .map(|r| Series {
                        label: r.label.clone(),
                        values: r
                            .trace
                            .samples
                            .iter()
                            .filter(inside)
                            .map(|s| g.quantity.value(s, i))
                            .collect(),
                    })
                    .collect()
            }),
        })
        .collect();
    plot::joint_figure(path, title, &time, &rows)
}
