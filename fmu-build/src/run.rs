//! `fmu-build run`: one closed loop through the FMUs with our master, configured by flags or
//! read from an SSP file, and optionally written to one.

use crate::scenario::{ControllerKind, Disturbance, FmuSet, PlantInterface, Scenario, UnitVersion};
use crate::{analysis, closed_loop_report, write_json};
use anyhow::{Context, Result, anyhow, bail};
use fmi_master::ssp::{self, SspExperiment};
use fmi_master::{Experiment, Recording, RunOptions, System};
use std::path::{Path, PathBuf};

/// The system a run or a study starts from: the paper loop the flags configure, or an SSP file.
#[derive(clap::Args, Clone, Debug)]
pub struct SystemArgs {
    #[arg(long, value_enum, default_value = "rbf", conflicts_with = "ssp")]
    pub controller: ControllerKind,
    #[arg(long, value_enum, default_value = "general", conflicts_with = "ssp")]
    pub disturbance: Disturbance,
    /// Simulated time [s] [default: 20, or the SSP's default experiment].
    #[arg(long)]
    pub duration: Option<f64>,
    /// Communication step = controller sample [s] [default: 1e-3, or the SSP's step].
    #[arg(long)]
    pub step: Option<f64>,
    /// Run the system of this SSP file (units, wiring, bindings, default experiment) instead
    /// of the paper loop the flags configure; --set, --duration and --step override it.
    #[arg(long, value_name = "FILE", conflicts_with = "fmu_dir")]
    pub ssp: Option<PathBuf>,
    /// A parameter of a unit, `Instance.variable=value` (e.g. `RbfSmc.Gamma=50`,
    /// `RobotArm3.model=planar`); repeatable.
    #[arg(long = "set", value_name = "INSTANCE.VAR=VALUE")]
    pub set: Vec<String>,
    /// The plant's interface: `cs` (its own RK4 in fmi2DoStep) or `me` (Model Exchange,
    /// integrated by the master with the same fixed-step RK4, inputs held over the step).
    #[arg(long, value_enum, default_value = "cs", conflicts_with = "ssp")]
    pub plant_interface: PlantInterface,
    /// The FMI version of the units: 2 (the FMUs of <target>/fmu) or 3 (those of
    /// <target>/fmu3, the same binaries); --fmu-dir must hold units of that version.
    #[arg(long, value_enum, default_value = "2", conflicts_with = "ssp")]
    pub fmi_version: UnitVersion,
    /// Folder of the .fmu files [default: <target>/fmu, or <target>/fmu3 with --fmi-version 3].
    #[arg(long)]
    pub fmu_dir: Option<PathBuf>,
}

impl SystemArgs {
    /// The paper loop of `controller` under `disturbance`, 20 s at 1 ms, units from `fmu_dir`.
    pub fn paper(
        controller: ControllerKind,
        disturbance: Disturbance,
        fmu_dir: Option<PathBuf>,
    ) -> Self {
        Self {
            controller,
            disturbance,
            duration: None,
            step: None,
            ssp: None,
            set: Vec::new(),
            plant_interface: PlantInterface::default(),
            fmi_version: UnitVersion::default(),
            fmu_dir,
        }
    }

    /// The paper loop the flags configure (with `--set` as its extra parameters).
    pub fn scenario(&self) -> Result<Scenario> {
        Ok(Scenario {
            controller: self.controller,
            disturbance: self.disturbance,
            duration: self.duration.unwrap_or(20.0),
            step: self.step.unwrap_or(1e-3),
            parameters: parse_sets(&self.set)?,
            plant_interface: self.plant_interface,
        })
    }

    /// The units of `--fmu-dir` (default: the folder of `--fmi-version`), each loaded once.
    pub fn fmus(&self) -> Result<FmuSet> {
        FmuSet::load_version(
            &self
                .fmu_dir
                .clone()
                .unwrap_or_else(|| self.fmi_version.folder()),
            self.fmi_version,
        )
    }
}

#[derive(clap::Args)]
pub struct RunArgs {
    #[command(flatten)]
    pub system: SystemArgs,
    /// Also write the configured run (units, wiring, every binding, duration and step) as an
    /// SSP file, for OMSimulator, fmpy or `run --ssp`.
    #[arg(long, value_name = "FILE")]
    pub write_ssp: Option<PathBuf>,
    /// CSV of every output of both units.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// SVG figure: desired vs actual, error and torque per joint.
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// JSON of the metrics.
    #[arg(long)]
    pub metrics: Option<PathBuf>,
}

/// The `--set INSTANCE.VAR=VALUE` flags as (target, value) pairs.
pub fn parse_sets(set: &[String]) -> Result<Vec<(String, String)>> {
    set.iter()
        .map(|s| {
            s.split_once('=')
                .map(|(k, v)| (k.trim().to_string(), v.trim().to_string()))
                .ok_or_else(|| anyhow!("--set {s}: expected INSTANCE.VAR=VALUE"))
        })
        .collect()
}

pub fn run(args: &RunArgs) -> Result<()> {
    if let Some(path) = &args.system.ssp {
        return run_ssp(path, parse_sets(&args.system.set)?, args);
    }
    let scenario = args.system.scenario()?;
    let fmus = args.system.fmus()?;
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
        scenario.controller.label(),
        scenario.disturbance,
        scenario.duration,
        scenario.step
    );
    let analysis = analysis::analyse(&rec, &scenario, &fmus)?;
    write_outputs(&title, &rec, &analysis, args)
}

/// The system of an SSP file with `parameters` bound over its own bindings, and its experiment:
/// the file's default experiment, `duration` and `step` overriding it (`run --ssp`, `study --ssp`).
pub fn ssp_system(
    path: &Path,
    parameters: &[(String, String)],
    duration: Option<f64>,
    step: Option<f64>,
) -> Result<(System, Experiment)> {
    let read = ssp::read(path).with_context(|| format!("cannot read {}", path.display()))?;
    bind_ssp(read, path, parameters, duration, step)
}

/// [`ssp_system`] of an SSP file read already (from `path`, which the messages name): for
/// callers that keep files read once.
pub fn bind_ssp(
    read: ssp::SspSystem,
    path: &Path,
    parameters: &[(String, String)],
    duration: Option<f64>,
    step: Option<f64>,
) -> Result<(System, Experiment)> {
    let mut system = read.system;
    for (target, value) in parameters {
        system
            .set_parameter(target, value)
            .with_context(|| format!("--set {target}={value}"))?;
    }
    let start = read.experiment.start_time.unwrap_or(0.0);
    let stop = match (duration, read.experiment.stop_time) {
        (Some(d), _) => start + d,
        (None, Some(stop)) => stop,
        (None, None) => bail!("{} has no stop time: pass --duration", path.display()),
    };
    let step = step.or(read.experiment.step_size).ok_or_else(|| {
        anyhow!(
            "{} gives no step size (SSP 1.0 has none; ours carry it in OMSimulator's \
             annotation): pass --step",
            path.display()
        )
    })?;
    let experiment = Experiment {
        start_time: start,
        stop_time: stop,
        step_size: step,
        tolerance: None,
    };
    Ok((system, experiment))
}

/// `run --ssp`: the system of an SSP file, with the command line's overrides.
fn run_ssp(path: &Path, parameters: Vec<(String, String)>, args: &RunArgs) -> Result<()> {
    let (system, experiment) =
        ssp_system(path, &parameters, args.system.duration, args.system.step)?;
    let (start, stop, step) = (
        experiment.start_time,
        experiment.stop_time,
        experiment.step_size,
    );
    if let Some(out) = &args.write_ssp {
        write_ssp(&system, start, stop - start, step, out)?;
    }
    let options = RunOptions {
        csv: args.out.clone(),
        ..RunOptions::default()
    };
    let rec = system.run(&experiment, &options)?;
    if let Some(end) = &rec.ended_by {
        println!("{end}: the run ends there, before its stop time");
    }
    let title = format!(
        "{} ({}), {} s at h = {step} s (FMUs, fmi-master)",
        system.name,
        path.display(),
        stop - start
    );
    match paper_loop_controller(&system) {
        Ok(controller) => {
            let bindings = bindings_of(&system);
            let fmus = FmuSet::of_system(&system);
            let analysis = analysis::analyse_bound(&rec, &controller, &bindings, &fmus)?;
            write_outputs(&title, &rec, &analysis, args)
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

/// Every parameter binding of `system`, as (`Instance.variable`, value).
pub fn bindings_of(system: &System) -> Vec<(String, String)> {
    system
        .parameters()
        .iter()
        .map(|p| (p.target.to_string(), p.value.clone()))
        .collect()
}

/// The controller unit of a paper loop: an instance `RobotArm3` of RobotArm3 and one
/// instance of a controller unit named after it (the analysis reads the recording by those
/// names).
pub fn paper_loop_controller(system: &System) -> Result<String> {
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
fn write_outputs(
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
