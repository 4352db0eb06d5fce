//! `fmu-build study`: one base system run once per row of a parameter table, in parallel, with
//! the metrics of each run (docs/MODEL.md section 4, by the same analysis `run` uses) in one
//! results table, plus a summary.
//!
//! The base is the paper loop configured as `run` configures it, or any SSP file (`--ssp`); a
//! system that is not the paper loop gets the final value of every output instead of the
//! metrics. Each run is a fresh system (the base's bindings, then the row's) with instances of
//! its own, made from units loaded once per process; rayon spreads the runs over the threads and
//! the rows are kept in run order, so the table does not depend on the number of threads or the
//! order in which runs finish. A run that a unit refuses (a value out of range, a discarded
//! step) is recorded with the reason and the study goes on; a table that cannot be a study (an
//! unknown column, a value that is not of the variable's type) is an error before any run.

pub mod design;

use crate::run::{SystemArgs, bindings_of, paper_loop_controller, parse_sets, ssp_system};
use crate::scenario::{FmuSet, Scenario};
use crate::{analysis, write_json};
use anyhow::{Context, Result, anyhow, bail};
pub use design::Table;
use fmi_master::{Endpoint, Experiment, RunOptions, System};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use robotarm::metrics::{JointMetrics, RunMetrics};
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(clap::Args)]
#[command(group(
    clap::ArgGroup::new("design").args(["table", "grid", "random", "lhs"]).required(true)
))]
pub struct StudyArgs {
    /// The base system (each run's bindings go over its own).
    #[command(flatten)]
    pub system: SystemArgs,
    /// The parameter sets: a CSV file, header `Instance.variable` names, one row per run.
    #[arg(long, value_name = "FILE")]
    pub table: Option<PathBuf>,
    /// A full-grid axis, `NAME=LO:HI:N` (N values, both ends) or `NAME=V1,V2,...`;
    /// repeatable, the first varying slowest.
    #[arg(long, value_name = "NAME=LO:HI:N|NAME=V1,V2")]
    pub grid: Vec<String>,
    /// N runs drawn uniformly over the --range flags (seeded).
    #[arg(long, value_name = "N", requires = "range")]
    pub random: Option<usize>,
    /// A Latin hypercube of N runs over the --range flags (seeded).
    #[arg(long, value_name = "N", requires = "range")]
    pub lhs: Option<usize>,
    /// A range of --random or --lhs, `NAME=LO:HI`; repeatable.
    #[arg(long = "range", value_name = "NAME=LO:HI")]
    pub range: Vec<String>,
    /// The seed of --random and --lhs.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// The results table (CSV, one row per run, in run order).
    #[arg(long, default_value = "target/study/results.csv")]
    pub out: PathBuf,
    /// The summary (JSON) [default: summary.json beside --out].
    #[arg(long)]
    pub summary: Option<PathBuf>,
    /// Also write each run's trajectories as DIR/run_<n>.csv.
    #[arg(long, value_name = "DIR")]
    pub trajectories: Option<PathBuf>,
    /// Worker threads [default: all cores].
    #[arg(long)]
    pub threads: Option<usize>,
    /// An SVG figure: the joints' mean RMS e (log10) against the table's first column (paper
    /// loop).
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
    /// With --plot: one curve per value of this column of the table.
    #[arg(long, value_name = "COLUMN", requires = "plot")]
    pub plot_by: Option<String>,
}

/// The system every run starts from, with the units it was made of.
pub struct Base {
    pub system: System,
    pub experiment: Experiment,
    /// The controller unit when the system is the paper loop (then each run gets its metrics).
    pub controller: Option<String>,
    pub fmus: FmuSet,
}

impl Base {
    /// The paper loop as `fmu-build run` configures it.
    pub fn paper(scenario: &Scenario, fmus: FmuSet) -> Result<Self> {
        Ok(Self {
            system: scenario.system(&fmus)?,
            experiment: scenario.experiment(),
            controller: Some(scenario.controller.unit().to_owned()),
            fmus,
        })
    }

    /// The system of an SSP file, as `fmu-build run --ssp` reads it.
    pub fn ssp(
        path: &Path,
        parameters: &[(String, String)],
        duration: Option<f64>,
        step: Option<f64>,
    ) -> Result<Self> {
        let (system, experiment) = ssp_system(path, parameters, duration, step)?;
        Ok(Self {
            controller: paper_loop_controller(&system).ok(),
            fmus: FmuSet::of_system(&system),
            system,
            experiment,
        })
    }

    /// The base of the command line's flags.
    pub fn of_args(args: &SystemArgs) -> Result<Self> {
        if let Some(path) = &args.ssp {
            return Self::ssp(path, &parse_sets(&args.set)?, args.duration, args.step);
        }
        Self::paper(&args.scenario()?, args.fmus()?)
    }

    /// Checks that every column of `table` names a variable of the system that can be bound
    /// and every value is of its type; errors name the table, the row and the column.
    pub fn check(&self, table: &Table) -> Result<()> {
        let source = &table.source;
        let mut system = self.system.clone();
        for (c, column) in table.columns.iter().enumerate() {
            let known = column.parse::<Endpoint>().ok().and_then(|e| {
                let (_, fmu) = system.elements().iter().find(|(n, _)| *n == e.instance)?;
                fmu.info().variable(&e.variable)
            });
            if known.is_none() {
                let instances: Vec<&str> =
                    system.elements().iter().map(|(n, _)| n.as_str()).collect();
                bail!(
                    "{source}: column {column} is no variable of the system (Instance.variable, \
                     instances {})",
                    instances.join(", ")
                );
            }
            for (k, row) in table.rows.iter().enumerate() {
                system.set_parameter(column, &row[c]).map_err(|e| {
                    anyhow!("{source}: {}, column {column}: {e}", table.row_label(k))
                })?;
            }
        }
        Ok(())
    }

    /// The names of the values each run yields: the metrics of the paper loop, or the final
    /// value of every recorded output.
    pub fn value_columns(&self) -> Result<Vec<String>> {
        if self.controller.is_some() {
            return Ok(metric_columns());
        }
        let mut columns = Vec::new();
        for (name, fmu) in self.system.elements() {
            let info = fmu.info();
            for v in info.output_indices() {
                let var = &info.variables[v];
                if var.ty != fmi_master::VariableType::String {
                    columns.push(format!("final.{name}.{}", var.name));
                }
            }
        }
        Ok(columns)
    }

    /// One run: the base with `row` bound over it. `Err` is why a unit refused it.
    fn run(
        &self,
        columns: &[String],
        row: &[String],
        csv: Option<PathBuf>,
    ) -> std::result::Result<Vec<f64>, String> {
        let mut system = self.system.clone();
        // One line, for the table: the master's message of several lines (the unit's log) joined.
        let refused = |e: anyhow::Error| {
            let text = format!("{e:#}");
            text.lines().map(str::trim).collect::<Vec<_>>().join(" ")
        };
        for (column, value) in columns.iter().zip(row) {
            system
                .set_parameter(column, value)
                .map_err(|e| refused(e.into()))?;
        }
        // The unit's messages are kept in the error (the reason), not echoed over the progress bar.
        let options = RunOptions {
            csv,
            instance: fmi_master::InstanceOptions {
                echo_log: false,
                ..Default::default()
            },
            ..RunOptions::default()
        };
        KEPT.with_borrow_mut(|(rec, scratch)| {
            let mut outcome = system.run_into(&self.experiment, &options, rec);
            // A stopped run takes the recording into its error: its values' buffer comes back
            // (the time points stay, for the message's row count), for the thread's next run.
            if let Err(fmi_master::Error::RunStopped { partial, .. }) = outcome.as_mut() {
                std::mem::swap(&mut rec.values, &mut partial.values);
            }
            outcome.map_err(|e| refused(e.into()))?;
            // Metrics or final values of a shorter run would not compare with the others'.
            if let Some(end) = &rec.ended_by {
                return Err(format!("{end}, before the stop time"));
            }
            match &self.controller {
                Some(controller) => {
                    let bindings = bindings_of(&system);
                    let metrics =
                        analysis::metrics_bound(rec, controller, &bindings, &self.fmus, scratch)
                            .map_err(refused)?;
                    Ok(metric_values(&metrics))
                }
                None => Ok(rec.row(rec.len() - 1).to_vec()),
            }
        })
    }
}

thread_local! {
    /// Each worker thread's recording and analysis buffers, reused by its runs: a run then
    /// writes into memory the previous one faulted in, instead of the allocator mapping (and
    /// the kernel zeroing) about 10 MB afresh for every 20 s run.
    static KEPT: std::cell::RefCell<(fmi_master::Recording, analysis::Scratch)> =
        Default::default();
}

/// What a study does besides running: threads, trajectories, a progress bar.
#[derive(Clone, Debug, Default)]
pub struct Options {
    /// Worker threads (`None`: rayon's default, all cores).
    pub threads: Option<usize>,
    /// Write each run's recording as `<dir>/run_<n>.csv`.
    pub trajectories: Option<PathBuf>,
    /// Show a progress bar with an ETA (on stderr, when it is a terminal).
    pub progress: bool,
    /// The number of the table's first row (a chunk of a larger table starts further on).
    pub first_run: usize,
}

/// The outcome of one run: its values, or why a unit refused it.
#[derive(Clone, Debug, PartialEq)]
pub struct RunResult {
    /// The run's number, 1-based: its row in the table.
    pub run: usize,
    pub values: std::result::Result<Vec<f64>, String>,
}

/// Every run of a study, in run order.
#[derive(Clone, Debug, PartialEq)]
pub struct Results {
    pub table: Table,
    /// The names of each run's values.
    pub columns: Vec<String>,
    pub runs: Vec<RunResult>,
}

/// Runs `table` on `base` (after [`Base::check`]).
pub fn run_study(base: &Base, table: &Table, options: &Options) -> Result<Results> {
    base.check(table)?;
    let columns = base.value_columns()?;
    if let Some(dir) = &options.trajectories {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    }
    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(n) = options.threads {
        builder = builder.num_threads(n);
    }
    let pool = builder.build()?;
    let bar = if options.progress {
        let bar = ProgressBar::new(table.rows.len() as u64);
        bar.set_style(
            ProgressStyle::with_template(
                "{elapsed_precise} [{bar:40}] {pos}/{len} runs  ETA {eta}  {per_sec}",
            )?
            .progress_chars("=> "),
        );
        bar
    } else {
        ProgressBar::hidden()
    };
    let runs = pool.install(|| {
        table
            .rows
            .par_iter()
            .enumerate()
            .map(|(k, row)| {
                let run = options.first_run + k;
                let csv = options
                    .trajectories
                    .as_ref()
                    .map(|d| d.join(format!("run_{run}.csv")));
                let values = base.run(&table.columns, row, csv);
                bar.inc(1);
                RunResult { run, values }
            })
            .collect()
    });
    bar.finish_and_clear();
    Ok(Results {
        table: table.clone(),
        columns,
        runs,
    })
}

/// The metrics of a run as the results table's columns, per joint.
fn joint_fields(m: &JointMetrics) -> [(&'static str, f64); 9] {
    [
        ("rms_e", m.rms_e),
        ("max_abs_e", m.max_abs_e),
        ("iae", m.iae),
        ("ise", m.ise),
        ("rms_tau", m.rms_tau),
        ("tv_tau", m.tv_tau),
        ("hf_tau", m.hf_tau),
        ("r_flips", m.r_flips),
        ("corr_f_fhat", m.corr_f_fhat.unwrap_or(f64::NAN)),
    ]
}

/// `rms_e[1]`, `rms_e[2]`, `rms_e[3]`, `max_abs_e[1]`, ...: every metric of docs/MODEL.md
/// section 4 per joint (a missing R is NaN).
pub fn metric_columns() -> Vec<String> {
    let any = JointMetrics {
        rms_e: 0.0,
        max_abs_e: 0.0,
        iae: 0.0,
        ise: 0.0,
        rms_tau: 0.0,
        tv_tau: 0.0,
        hf_tau: 0.0,
        r_flips: 0.0,
        corr_f_fhat: None,
    };
    joint_fields(&any)
        .iter()
        .flat_map(|(name, _)| (1..=3).map(move |i| format!("{name}[{i}]")))
        .collect()
}

fn metric_values(m: &RunMetrics) -> Vec<f64> {
    let joints = m.joints.each_ref().map(joint_fields);
    (0..joints[0].len())
        .flat_map(|f| joints.iter().map(move |j| j[f].1))
        .collect()
}

impl Results {
    /// The results table as CSV: `run`, the table's columns, `status` (ok or refused),
    /// `reason`, then the values; every number in the shortest text that reads back as the
    /// same f64 (so equal tables are equal bytes).
    pub fn to_csv(&self) -> Result<String> {
        let mut w = csv::Writer::from_writer(Vec::new());
        let header = ["run"]
            .into_iter()
            .chain(self.table.columns.iter().map(String::as_str))
            .chain(["status", "reason"])
            .chain(self.columns.iter().map(String::as_str));
        w.write_record(header)?;
        for (r, row) in self.runs.iter().zip(&self.table.rows) {
            let mut record = vec![r.run.to_string()];
            record.extend(row.iter().cloned());
            match &r.values {
                Ok(values) => {
                    record.extend(["ok".to_owned(), String::new()]);
                    record.extend(values.iter().map(f64::to_string));
                }
                Err(why) => {
                    record.extend(["refused".to_owned(), why.clone()]);
                    record.extend(self.columns.iter().map(|_| String::new()));
                }
            }
            w.write_record(&record)?;
        }
        Ok(String::from_utf8(w.into_inner()?)?)
    }

    /// Per value column, min / mean / max over the runs that completed; the refused runs; the
    /// best run by the joints' mean RMS e (paper loop).
    pub fn summary(&self) -> Summary {
        let ok: Vec<(usize, &Vec<f64>)> = self
            .runs
            .iter()
            .filter_map(|r| r.values.as_ref().ok().map(|v| (r.run, v)))
            .collect();
        let columns = self
            .columns
            .iter()
            .enumerate()
            .map(|(c, name)| {
                let xs: Vec<f64> = ok
                    .iter()
                    .map(|(_, v)| v[c])
                    .filter(|x| !x.is_nan())
                    .collect();
                ColumnSummary {
                    name: name.clone(),
                    min: xs.iter().copied().reduce(f64::min),
                    mean: (!xs.is_empty()).then(|| xs.iter().sum::<f64>() / xs.len() as f64),
                    max: xs.iter().copied().reduce(f64::max),
                }
            })
            .collect();
        let rms: Vec<usize> = (1..=3)
            .filter_map(|i| {
                self.columns
                    .iter()
                    .position(|c| *c == format!("rms_e[{i}]"))
            })
            .collect();
        let best = (rms.len() == 3)
            .then(|| {
                ok.iter()
                    .map(|(run, v)| (*run, rms.iter().map(|&c| v[c]).sum::<f64>() / 3.0))
                    .filter(|(_, x)| !x.is_nan())
                    .reduce(|a, b| if b.1 < a.1 { b } else { a })
                    .map(|(run, mean_rms_e)| Best { run, mean_rms_e })
            })
            .flatten();
        Summary {
            source: self.table.source.clone(),
            runs: self.runs.len(),
            completed: ok.len(),
            refused: self
                .runs
                .iter()
                .filter_map(|r| {
                    r.values.as_ref().err().map(|why| Refused {
                        run: r.run,
                        reason: why.clone(),
                    })
                })
                .collect(),
            best,
            columns,
        }
    }
}

impl Results {
    /// The joints' mean RMS e (log10) of every completed run against the table's first column (a
    /// number), one curve per value of the column `by` (all runs in one curve without it).
    pub fn plot(&self, path: &Path, by: Option<&str>) -> Result<()> {
        let column = |name: &str| {
            self.table
                .columns
                .iter()
                .position(|c| c == name)
                .ok_or_else(|| anyhow!("--plot-by {name}: no such column in {}", self.table.source))
        };
        let by = by.map(column).transpose()?;
        let rms: Vec<usize> = (1..=3)
            .map(|i| {
                let name = format!("rms_e[{i}]");
                self.columns
                    .iter()
                    .position(|c| *c == name)
                    .ok_or_else(|| anyhow!("--plot needs the paper loop's metrics (no {name})"))
            })
            .collect::<Result<_>>()?;
        let x_name = &self.table.columns[0];
        let mut curves: Vec<(String, Vec<(f64, f64)>)> = Vec::new();
        for (r, row) in self.runs.iter().zip(&self.table.rows) {
            let Ok(values) = &r.values else { continue };
            let x: f64 = row[0].parse().map_err(|_| {
                anyhow!(
                    "--plot: {x_name} = {} (run {}) is not a number",
                    row[0],
                    r.run
                )
            })?;
            // Log scale: the presets' errors lie decades apart.
            let y = (rms.iter().map(|&c| values[c]).sum::<f64>() / 3.0).log10();
            let label = by.map_or_else(
                || "all runs".to_owned(),
                |c| format!("{} = {}", self.table.columns[c], row[c]),
            );
            match curves.iter_mut().find(|(l, _)| *l == label) {
                Some((_, points)) => points.push((x, y)),
                None => curves.push((label, vec![(x, y)])),
            }
        }
        if curves.is_empty() {
            bail!("--plot: no run completed");
        }
        for (_, points) in &mut curves {
            points.sort_by(|a, b| a.0.total_cmp(&b.0));
        }
        crate::plot::line_chart(
            path,
            &format!("mean RMS e over the joints ({} runs)", self.runs.len()),
            (x_name, "log10 of RMS e, mean of the 3 joints [rad]"),
            &curves,
        )
    }
}

/// What a study's summary file holds (no timings: the same study gives the same bytes).
#[derive(Serialize, Debug)]
pub struct Summary {
    pub source: String,
    pub runs: usize,
    pub completed: usize,
    pub refused: Vec<Refused>,
    /// The run with the lowest mean RMS e over the joints (paper loop).
    pub best: Option<Best>,
    pub columns: Vec<ColumnSummary>,
}

#[derive(Serialize, Debug)]
pub struct Refused {
    pub run: usize,
    pub reason: String,
}

#[derive(Serialize, Debug)]
pub struct Best {
    pub run: usize,
    pub mean_rms_e: f64,
}

#[derive(Serialize, Debug)]
pub struct ColumnSummary {
    pub name: String,
    pub min: Option<f64>,
    pub mean: Option<f64>,
    pub max: Option<f64>,
}

/// The table the flags ask for.
pub fn table_of_args(args: &StudyArgs) -> Result<Table> {
    match (&args.table, args.random, args.lhs) {
        (Some(path), _, _) => Table::read_csv(path),
        (None, Some(n), _) => Table::random(&args.range, n, args.seed),
        (None, None, Some(n)) => Table::latin_hypercube(&args.range, n, args.seed),
        (None, None, None) => Table::grid(&args.grid),
    }
}

/// `fmu-build study`.
pub fn run(args: &StudyArgs) -> Result<()> {
    let table = table_of_args(args)?;
    let base = Base::of_args(&args.system)?;
    let options = Options {
        threads: args.threads,
        trajectories: args.trajectories.clone(),
        progress: true,
        first_run: 1,
    };
    let started = Instant::now();
    let results = run_study(&base, &table, &options)?;
    let wall = started.elapsed().as_secs_f64();
    if let Some(dir) = args.out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    }
    std::fs::write(&args.out, results.to_csv()?)
        .with_context(|| format!("cannot write {}", args.out.display()))?;
    let summary_path = args
        .summary
        .clone()
        .unwrap_or_else(|| args.out.with_file_name("summary.json"));
    let summary = results.summary();
    write_json(&summary_path, &summary)?;
    println!(
        "{} runs of {} ({} completed, {} refused) in {wall:.2} s on {} threads: {:.1} runs/s",
        summary.runs,
        base.system.name,
        summary.completed,
        summary.refused.len(),
        rayon_threads(args.threads),
        summary.runs as f64 / wall
    );
    if let Some(best) = &summary.best {
        println!(
            "best: run {} (mean RMS e {:.4e} rad)",
            best.run, best.mean_rms_e
        );
    }
    for r in summary.refused.iter().take(5) {
        println!("refused: run {}: {}", r.run, r.reason);
    }
    println!("wrote {}", args.out.display());
    println!("wrote {}", summary_path.display());
    if let Some(dir) = &args.trajectories {
        println!("wrote {}/run_<n>.csv", dir.display());
    }
    if let Some(path) = &args.plot {
        results.plot(path, args.plot_by.as_deref())?;
        println!("wrote {}", path.display());
    }
    Ok(())
}

fn rayon_threads(threads: Option<usize>) -> usize {
    threads.unwrap_or_else(rayon::current_num_threads)
}

#[cfg(test)]
mod tests;
