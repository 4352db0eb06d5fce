//! `fmu-build tune`: the particle swarm of docs/MODEL.md section 3 with every setting on the
//! command line, a progress bar, the history and best set as JSON/CSV, and optionally the result
//! written into the RbfSmc defaults (with its record shipped in the unit's resources/).

use crate::cargo_build::workspace_root;
use anyhow::{Context, Result};
use indicatif::{ProgressBar, ProgressStyle};
use robotarm::plant::DisturbancePreset;
use robotarm::tuner::{self, TuneResult, TunerSettings};
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Where `--write-defaults` puts the tuned set (read by `robotarm::control::improved_centre_set`).
pub const DEFAULT_SET_FILE: &str = "src/control/improved_centres.json";
/// The record shipped in RbfSmc.fmu's resources/.
pub const RECORD_FILE: &str = "units/RbfSmc/resources/pso_tuning_record.json";

#[derive(clap::Args, Clone)]
pub struct TuneArgs {
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    #[arg(long, default_value_t = 20)]
    pub particles: usize,
    #[arg(long, default_value_t = 30)]
    pub iterations: usize,
    /// Hidden nodes m.
    #[arg(long, default_value_t = 9)]
    pub nodes: usize,
    /// Length of each fitness run [s].
    #[arg(long, default_value_t = 10.0)]
    pub horizon: f64,
    /// Start of the fitness window [s].
    #[arg(long, default_value_t = 2.0)]
    pub window_start: f64,
    /// Communication step of the fitness runs [s].
    #[arg(long, default_value_t = 1e-3)]
    pub step: f64,
    /// Smallest and largest width b_j.
    #[arg(long, num_args = 2, value_names = ["MIN", "MAX"], default_values_t = [0.05, 10.0])]
    pub width_bounds: Vec<f64>,
    /// Half-ranges of the centres per input (e, de, q_d, dq_d, ddq_d).
    #[arg(long, num_args = 5, default_values_t = [0.5, 2.0, 0.3, 0.3, 0.3])]
    pub centre_bounds: Vec<f64>,
    #[arg(long, default_value_t = 0.9)]
    pub inertia_start: f64,
    #[arg(long, default_value_t = 0.4)]
    pub inertia_end: f64,
    #[arg(long, default_value_t = 2.0)]
    pub c1: f64,
    #[arg(long, default_value_t = 2.0)]
    pub c2: f64,
    /// Velocity limit as a fraction of each dimension's span.
    #[arg(long, default_value_t = 0.2)]
    pub vmax_fraction: f64,
    /// Gamma of the fitness runs.
    #[arg(long, default_value_t = 100.0)]
    pub gamma: f64,
    /// Worker threads (0 = one per core). The result does not depend on it.
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Output folder for history.csv and result.json.
    #[arg(long, default_value = "target/tune")]
    pub out: PathBuf,
    /// Also write the best set as RbfSmc's default centres/widths and ship the record.
    #[arg(long)]
    pub write_defaults: bool,
}

impl TuneArgs {
    pub fn settings(&self) -> TunerSettings {
        let mut s = TunerSettings {
            seed: self.seed,
            particles: self.particles,
            iterations: self.iterations,
            nodes: self.nodes,
            horizon: self.horizon,
            window_start: self.window_start,
            h: self.step,
            inertia_start: self.inertia_start,
            inertia_end: self.inertia_end,
            c1: self.c1,
            c2: self.c2,
            vmax_fraction: self.vmax_fraction,
            disturbances: vec![DisturbancePreset::General, DisturbancePreset::Large],
            ..TunerSettings::default()
        };
        s.width_bounds = [self.width_bounds[0], self.width_bounds[1]];
        s.centre_bounds.copy_from_slice(&self.centre_bounds);
        s.controller.gamma = self.gamma;
        s
    }
}

/// The record of a run: what was asked, what was found, what it cost.
#[derive(Serialize)]
pub struct TuneRecord<'a> {
    pub command: String,
    pub threads: usize,
    pub wall_seconds: f64,
    /// J of the untuned grid of the same size, for comparison.
    pub grid_j: f64,
    pub result: &'a TuneResult,
}

/// Runs the tuner and writes its outputs; returns the result and the wall time.
pub fn run(args: &TuneArgs) -> Result<(TuneResult, f64)> {
    let settings = args.settings();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(args.threads)
        .build()?;
    let threads = pool.current_num_threads();
    let bar = ProgressBar::new(settings.iterations as u64 + 1);
    bar.set_style(
        ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {pos}/{len} iterations  {msg}")?
            .progress_chars("=> "),
    );
    let started = Instant::now();
    let result = pool.install(|| {
        tuner::tune(&settings, |iteration, best| {
            bar.set_position(iteration as u64 + 1);
            bar.set_message(format!("best J = {best:.2}"));
        })
    })?;
    let wall = started.elapsed().as_secs_f64();
    bar.finish();
    let grid_j =
        pool.install(|| tuner::fitness(&settings, &tuner::grid_centres(settings.nodes)))?;
    println!(
        "PSO: best J = {:.3} after {} evaluations in {wall:.2} s on {threads} threads (untuned grid: J = {grid_j:.3})",
        result.best_j, result.evaluations
    );
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create {}", args.out.display()))?;
    let mut history = csv::Writer::from_path(args.out.join("history.csv"))?;
    history.write_record(["iteration", "best_J", "mean_J"])?;
    for (i, best, mean) in &result.history {
        history.write_record([i.to_string(), best.to_string(), mean.to_string()])?;
    }
    history.flush()?;
    let record = TuneRecord {
        command: std::env::args().collect::<Vec<_>>().join(" "),
        threads,
        wall_seconds: wall,
        grid_j,
        result: &result,
    };
    crate::write_json(&args.out.join("result.json"), &record)?;
    println!("wrote {}/history.csv and result.json", args.out.display());
    if args.write_defaults {
        let root = workspace_root();
        crate::write_json(&root.join(DEFAULT_SET_FILE), &result.best)?;
        let record_path = root.join(RECORD_FILE);
        std::fs::create_dir_all(record_path.parent().unwrap_or(Path::new(".")))?;
        crate::write_json(&record_path, &record)?;
        println!("wrote {DEFAULT_SET_FILE} and {RECORD_FILE}: rebuild the units to ship them");
    }
    Ok((result, wall))
}
