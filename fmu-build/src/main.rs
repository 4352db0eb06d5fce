//! `fmu-build`: the project's command. With no subcommand it builds and packages every FMU.

mod analysis;
mod bench;
mod cargo_build;
mod closed_loop_report;
mod crosscheck;
mod experiments;
mod fmu;
mod package;
mod plot;
mod scenario;
mod timestamp;
mod tune;
mod units;

use anyhow::{Context, Result, anyhow, bail};
use clap::{Parser, Subcommand};
use fmi_master::ssp::{self, SspExperiment};
use fmi_master::{Experiment, Recording, RunOptions, System};
use scenario::{ControllerKind, Disturbance, FmuSet, Scenario};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Parser)]
#[command(version, about = "Build, package and run the robot-arm FMUs")]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// Build every unit's cdylib and write <target>/fmu/<id>.fmu (the default).
    Build(BuildArgs),
    /// The main job: build the FMUs, then run the paper's closed loop through them with the
    /// master (improved RBF-NN SMC, general disturbance, 20 s at 1 ms): CSV, plot, summary.
    Main(MainArgs),
    /// Run one closed loop (arm + a controller) through the FMUs with the master.
    Run(RunArgs),
    /// Tune the RBF centres and widths by particle swarm optimisation (docs/MODEL.md section 3).
    Tune(tune::TuneArgs),
    /// Run the paper's experiments E1..E5 through the FMUs (docs/EXPERIMENTS.md).
    Experiment(experiments::ExperimentArgs),
    /// Measure the performance figures of issue 6 (ratios from interleaved rounds).
    Bench(bench::BenchArgs),
}

#[derive(clap::Args, Default)]
struct BuildArgs {
    /// Where the .fmu files go [default: <target>/fmu].
    #[arg(long)]
    out: Option<PathBuf>,
    /// Cargo profile for the units' binaries [default: this command's own profile].
    #[arg(long)]
    profile: Option<String>,
}

#[derive(clap::Args)]
struct MainArgs {
    /// Where the CSV, the plot and the metrics go.
    #[arg(long, default_value = "target/main")]
    out: PathBuf,
}

#[derive(clap::Args)]
struct RunArgs {
    #[arg(long, value_enum, default_value = "rbf", conflicts_with = "ssp")]
    controller: ControllerKind,
    #[arg(long, value_enum, default_value = "general", conflicts_with = "ssp")]
    disturbance: Disturbance,
    /// Simulated time [s] [default: 20, or the SSP's default experiment].
    #[arg(long)]
    duration: Option<f64>,
    /// Communication step = controller sample [s] [default: 1e-3, or the SSP's step].
    #[arg(long)]
    step: Option<f64>,
    /// Run the system of this SSP file (units, wiring, bindings, default experiment) instead
    /// of the paper loop the flags configure; --set, --duration and --step override it.
    #[arg(long, value_name = "FILE", conflicts_with = "fmu_dir")]
    ssp: Option<PathBuf>,
    /// Also write the configured run (units, wiring, every binding, duration and step) as an
    /// SSP file, for OMSimulator, fmpy or `run --ssp`.
    #[arg(long, value_name = "FILE")]
    write_ssp: Option<PathBuf>,
    /// A parameter of a unit, `Instance.variable=value` (e.g. `RbfSmc.Gamma=50`,
    /// `RobotArm3.model=planar`); repeatable.
    #[arg(long = "set", value_name = "INSTANCE.VAR=VALUE")]
    set: Vec<String>,
    /// Folder of the .fmu files [default: <target>/fmu].
    #[arg(long)]
    fmu_dir: Option<PathBuf>,
    /// CSV of every output of both units.
    #[arg(long)]
    out: Option<PathBuf>,
    /// SVG figure: desired vs actual, error and torque per joint.
    #[arg(long)]
    plot: Option<PathBuf>,
    /// JSON of the metrics.
    #[arg(long)]
    metrics: Option<PathBuf>,
}

/// A user error (a bad file, value or refused call: anything returned as an `Err`) is printed as
/// `error: <message>` and one `  caused by: <cause>` line per cause, and exits with 1 whatever
/// `RUST_BACKTRACE` says; only an internal fault, a panic, shows a backtrace (Rust's own).
fn main() -> ExitCode {
    match run_command(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(error) => {
            eprint!("{}", report(&error));
            ExitCode::from(1)
        }
    }
}

/// The chain of `error`'s causes, one line each. A cause whose text ends the line before is not
/// repeated (the master's errors show their source and also return it as `source()`); a
/// message of several lines keeps them, indented under its own; an empty one (a bug) shows its
/// Debug form rather than nothing.
fn report(error: &anyhow::Error) -> String {
    use std::fmt::Write as _;
    let mut out = String::new();
    let mut previous = String::new();
    for (depth, cause) in error.chain().enumerate() {
        let mut text = cause.to_string();
        if text.trim().is_empty() {
            text = format!("(empty message) {cause:?}");
        } else if depth > 0 && previous.ends_with(text.as_str()) {
            continue;
        }
        let label = if depth == 0 { "error" } else { "  caused by" };
        let _ = writeln!(out, "{label}: {}", text.replace('\n', "\n    "));
        previous = text;
    }
    out
}

fn run_command(cli: Cli) -> Result<()> {
    match cli.command.unwrap_or(Command::Build(BuildArgs::default())) {
        Command::Build(args) => {
            build(&args)?;
        }
        Command::Main(args) => {
            let fmu_dir = build(&BuildArgs::default())?;
            std::fs::create_dir_all(&args.out)
                .with_context(|| format!("cannot create {}", args.out.display()))?;
            run(&RunArgs {
                controller: ControllerKind::Rbf,
                disturbance: Disturbance::General,
                duration: None,
                step: None,
                ssp: None,
                write_ssp: None,
                set: Vec::new(),
                fmu_dir: Some(fmu_dir),
                out: Some(args.out.join("closed_loop.csv")),
                plot: Some(args.out.join("closed_loop.svg")),
                metrics: Some(args.out.join("metrics.json")),
            })?;
        }
        Command::Run(args) => run(&args)?,
        Command::Tune(args) => {
            tune::run(&args)?;
        }
        Command::Experiment(args) => {
            experiments::run(&args)?;
        }
        Command::Bench(args) => bench::run(&args)?,
    }
    Ok(())
}

fn build(args: &BuildArgs) -> Result<PathBuf> {
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| cargo_build::target_dir().join("fmu"));
    let profile = args
        .profile
        .as_deref()
        .unwrap_or(cargo_build::own_profile());
    for path in fmu::build_all(&out, profile)? {
        println!("wrote {}", path.display());
    }
    for path in crosscheck::write_all(&out)? {
        println!("wrote {}", path.display());
    }
    Ok(out)
}

fn run(args: &RunArgs) -> Result<()> {
    let parameters = args
        .set
        .iter()
        .map(|s| {
            s.split_once('=')
                .map(|(k, v)| (k.trim().to_string(), v.trim().to_string()))
                .ok_or_else(|| anyhow!("--set {s}: expected INSTANCE.VAR=VALUE"))
        })
        .collect::<Result<Vec<_>>>()?;
    if let Some(path) = &args.ssp {
        return run_ssp(path, parameters, args);
    }
    let scenario = Scenario {
        controller: args.controller,
        disturbance: args.disturbance,
        duration: args.duration.unwrap_or(20.0),
        step: args.step.unwrap_or(1e-3),
        parameters,
    };
    let fmus = FmuSet::load(
        &args
            .fmu_dir
            .clone()
            .unwrap_or_else(|| cargo_build::target_dir().join("fmu")),
    )?;
    if let Some(path) = &args.write_ssp {
        write_ssp(
            &scenario.system(&fmus)?,
            0.0,
            scenario.duration,
            scenario.step,
            path,
        )?;
    }
    let rec = scenario.run(&fmus, args.out.as_deref())?;
    let title = format!(
        "{} + RobotArm3, {:?} disturbance, {} s at h = {} s (FMUs, fmi-master)",
        args.controller.label(),
        args.disturbance,
        scenario.duration,
        scenario.step
    );
    let analysis = analysis::analyse(&rec, &scenario, &fmus)?;
    report(&title, &rec, &analysis, args)
}

/// `run --ssp`: the system of an SSP file, with the command line's overrides.
fn run_ssp(path: &Path, parameters: Vec<(String, String)>, args: &RunArgs) -> Result<()> {
    let read = ssp::read(path).with_context(|| format!("cannot read {}", path.display()))?;
    let mut system = read.system;
    for (target, value) in &parameters {
        system
            .set_parameter(target, value)
            .with_context(|| format!("--set {target}={value}"))?;
    }
    let start = read.experiment.start_time.unwrap_or(0.0);
    let stop = match (args.duration, read.experiment.stop_time) {
        (Some(d), _) => start + d,
        (None, Some(stop)) => stop,
        (None, None) => bail!("{} has no stop time: pass --duration", path.display()),
    };
    let step = args.step.or(read.experiment.step_size).ok_or_else(|| {
        anyhow!(
            "{} gives no step size (SSP 1.0 has none; ours carry it in OMSimulator's \
             annotation): pass --step",
            path.display()
        )
    })?;
    if let Some(out) = &args.write_ssp {
        write_ssp(&system, start, stop - start, step, out)?;
    }
    let experiment = Experiment {
        start_time: start,
        stop_time: stop,
        step_size: step,
        tolerance: None,
    };
    let options = RunOptions {
        csv: args.out.clone(),
        ..RunOptions::default()
    };
    let rec = system.run(&experiment, &options)?;
    let title = format!(
        "{} ({}), {} s at h = {step} s (FMUs, fmi-master)",
        system.name,
        path.display(),
        stop - start
    );
    match paper_loop_controller(&system) {
        Ok(controller) => {
            let bindings: Vec<(String, String)> = system
                .parameters()
                .iter()
                .map(|p| (p.target.to_string(), p.value.clone()))
                .collect();
            let fmus = FmuSet::of_system(&system);
            let analysis = analysis::analyse_bound(&rec, &controller, &bindings, &fmus)?;
            report(&title, &rec, &analysis, args)
        }
        // Any other system runs too; only the paper loop's metrics and figure need the loop.
        Err(why) if args.plot.is_none() && args.metrics.is_none() => {
            println!("{title}: {} points; no metrics: {why}", rec.len());
            if let Some(p) = &args.out {
                println!("wrote {}", p.display());
            }
            Ok(())
        }
        Err(why) => Err(why.context("--plot and --metrics need the paper loop")),
    }
}

/// The controller unit of a paper loop: an instance `RobotArm3` of RobotArm3 and one
/// instance of a controller unit named after it (the analysis reads the recording by those
/// names).
fn paper_loop_controller(system: &System) -> Result<String> {
    let elements = system.elements();
    let named_after_unit = |name: &str| {
        elements
            .iter()
            .any(|(instance, fmu)| instance == name && fmu.model_identifier() == name)
    };
    let controllers: Vec<&str> = ["RbfSmc", "FuzzySmc"]
        .into_iter()
        .filter(|c| named_after_unit(c))
        .collect();
    match (
        elements.len(),
        named_after_unit("RobotArm3"),
        controllers.as_slice(),
    ) {
        (2, true, [controller]) => Ok((*controller).to_owned()),
        _ => bail!(
            "{} is not the paper loop (an instance RobotArm3 of RobotArm3 and one of RbfSmc or \
             FuzzySmc named after its unit)",
            system.name
        ),
    }
}

fn write_ssp(system: &System, start: f64, duration: f64, step: f64, path: &Path) -> Result<()> {
    let experiment = SspExperiment {
        start_time: Some(start),
        stop_time: Some(start + duration),
        step_size: Some(step),
    };
    ssp::write(system, experiment, path)
        .with_context(|| format!("cannot write {}", path.display()))?;
    println!("wrote {}", path.display());
    Ok(())
}

/// The summary, and the CSV, figure and metrics the flags ask for.
fn report(
    title: &str,
    rec: &Recording,
    analysis: &analysis::Analysis,
    args: &RunArgs,
) -> Result<()> {
    println!(
        "{}",
        closed_loop_report::summary(title, rec, &analysis.metrics)
    );
    if let Some(path) = &args.plot {
        closed_loop_report::figure(path, title, &analysis.trace)?;
    }
    if let Some(path) = &args.metrics {
        write_json(path, &analysis.metrics)?;
    }
    for p in [&args.out, &args.plot, &args.metrics].into_iter().flatten() {
        println!("wrote {}", p.display());
    }
    Ok(())
}

fn write_json(path: &Path, value: &impl serde::Serialize) -> Result<()> {
    let text = serde_json::to_string_pretty(value)?;
    std::fs::write(path, text + "\n").with_context(|| format!("cannot write {}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn report_lists_each_cause_once() {
        let io = std::io::Error::other("stream did not contain valid UTF-8");
        let master = fmi_master::Error::Io {
            path: "RobotArm3.fmu".into(),
            source: io,
        };
        let error = anyhow::Error::new(master).context("cannot load RobotArm3.fmu");
        assert_eq!(
            report(&error),
            "error: cannot load RobotArm3.fmu\n  \
             caused by: RobotArm3.fmu: stream did not contain valid UTF-8\n"
        );
        let plain = anyhow!("first line\nsecond line").context("outer");
        assert_eq!(
            report(&plain),
            "error: outer\n  caused by: first line\n    second line\n"
        );
    }
}
