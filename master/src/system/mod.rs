//! A co-simulation system: named instances of units, connections `instance.var -> instance.var`
//! and parameter bindings `instance.var = value`, run with a fixed communication step.
//!
//! Ordering (Gauss–Seidel within a macro step): an output that depends directly on an input
//! (direct feedthrough, from `ModelStructure/Outputs`) is read only after that input has been set
//! from its producer's already-updated output. So at `t_k` every output is read, and every input
//! set, in dependency order, then every unit steps from `t_k` to `t_k + h`: a controller's torque
//! at `t_k` uses the plant's `q(t_k)` with no one-step delay. A cycle through feedthrough
//! dependencies is an algebraic loop, which this master refuses.

use std::fmt;
use std::num::NonZeroUsize;
use std::path::PathBuf;
use std::str::FromStr;

use crate::describe::{Causality, UnitInfo, VariableType};
use crate::error::{Error, Result};
use crate::fmu::{Fmu, Instance, InstanceOptions, parse_value};
use crate::inputs::InputSignals;
use crate::me::{Solver, close};
use crate::record::Recording;

mod plan;
mod program;
#[cfg(test)]
mod tests;

pub use plan::{Action, Link, plan};
use program::Program;

/// `instance.variable`; the instance name ends at the first dot (variable names may hold dots).
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Endpoint {
    pub instance: String,
    pub variable: String,
}

impl Endpoint {
    /// Builds an endpoint from its parts.
    pub fn new(instance: &str, variable: &str) -> Self {
        Self {
            instance: instance.to_owned(),
            variable: variable.to_owned(),
        }
    }
}

impl FromStr for Endpoint {
    type Err = Error;

    fn from_str(text: &str) -> Result<Self> {
        match text.split_once('.') {
            Some((instance, variable)) if !instance.is_empty() && !variable.is_empty() => {
                Ok(Self::new(instance, variable))
            }
            _ => Err(Error::BadEndpoint(text.to_owned())),
        }
    }
}

impl fmt::Display for Endpoint {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}.{}", self.instance, self.variable)
    }
}

/// A connection from an output to an input.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Connection {
    pub from: Endpoint,
    pub to: Endpoint,
}

/// A parameter binding: `target` gets `value` (text, parsed per the variable's type) before
/// initialization.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ParameterBinding {
    pub target: Endpoint,
    pub value: String,
}

/// The experiment: times in seconds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Experiment {
    pub start_time: f64,
    pub stop_time: f64,
    /// Fixed communication step, seconds.
    pub step_size: f64,
    /// Passed to fmi2SetupExperiment when given.
    pub tolerance: Option<f64>,
}

impl Experiment {
    fn check(&self) -> Result<usize> {
        let Experiment {
            start_time,
            stop_time,
            step_size,
            ..
        } = *self;
        if !(start_time.is_finite() && stop_time.is_finite() && step_size.is_finite()) {
            return Err(Error::BadExperiment("times must be finite".into()));
        }
        if step_size <= 0.0 {
            return Err(Error::BadExperiment(format!(
                "communication step {step_size} s must be positive"
            )));
        }
        if stop_time < start_time {
            return Err(Error::BadExperiment(format!(
                "stop time {stop_time} s is before start time {start_time} s"
            )));
        }
        // A last step shorter than 1e-9 of a step is rounding, not a step.
        Ok(((stop_time - start_time) / step_size - 1e-9)
            .ceil()
            .max(0.0) as usize)
    }
}

/// At most this many recorded values, times included, are reserved before a run (256 MiB).
const MAX_RESERVED_VALUES: usize = 1 << 25;

/// What to record and where.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RunOptions {
    /// Variables to record; `None` records every output of every instance.
    pub record: Option<Vec<Endpoint>>,
    /// Also write the recording (even a partial one) to this CSV file.
    pub csv: Option<PathBuf>,
    /// Record every k-th communication point (counted from the start, which is always
    /// recorded) and the stop point; `None` records every point. A parameter study that wants
    /// end values, or a coarser output grid than the communication step, records only those
    /// rows: a skipped point makes no read of its own (outputs the exchange reads anyway are
    /// still read by it). A run that stops early ends its rows at the last recorded point; the
    /// error says where it stopped.
    pub record_every: Option<NonZeroUsize>,
    /// How instances are created (logging).
    pub instance: InstanceOptions,
}

/// A system of named instances, connections and parameter bindings.
#[derive(Debug, Clone, Default)]
pub struct System {
    pub name: String,
    elements: Vec<(String, Fmu)>,
    connections: Vec<Connection>,
    parameters: Vec<ParameterBinding>,
    /// Instances run through their Model Exchange interface, with their solvers.
    model_exchange: Vec<(String, Solver)>,
    /// Record text outputs too ([`System::record_text`]).
    record_text: bool,
    /// Input signals from files ([`System::set_inputs`]).
    inputs: Vec<InputSignals>,
}

impl System {
    /// An empty system.
    pub fn new(name: &str) -> Self {
        Self {
            name: name.to_owned(),
            ..Self::default()
        }
    }

    /// Adds instance `name` of `fmu`.
    pub fn add_instance(&mut self, name: &str, fmu: Fmu) -> Result<()> {
        if name.is_empty() || name.contains('.') {
            return Err(Error::BadEndpoint(name.to_owned()));
        }
        if self.elements.iter().any(|(n, _)| n == name) {
            return Err(Error::DuplicateInstance(name.to_owned()));
        }
        self.elements.push((name.to_owned(), fmu));
        Ok(())
    }

    /// Runs instance `name` through its Model Exchange interface: the master integrates its
    /// states with `substeps` classic RK4 steps per communication step, inputs held
    /// ([`crate::me`]). The unit must declare `<ModelExchange>`.
    pub fn use_model_exchange(&mut self, name: &str, substeps: u32) -> Result<()> {
        self.integrate(name, Solver::rk4(substeps))
    }

    /// Runs instance `name` through its Model Exchange interface, integrated by `solver`
    /// ([`crate::me`]).
    pub fn integrate(&mut self, name: &str, solver: Solver) -> Result<()> {
        let index = self.instance_index(name)?;
        self.elements[index].1.continuous_state_count()?;
        self.model_exchange.retain(|(n, _)| n != name);
        self.model_exchange.push((name.to_owned(), solver));
        Ok(())
    }

    /// Records text outputs too (String, FMI 3.0 Binary as hexadecimal) when the run records
    /// every output, and lets a record list name them: their values are in
    /// [`Recording::texts`]. Off by default (a numeric recording).
    pub fn record_text(&mut self, on: bool) {
        self.record_text = on;
    }

    /// Drives the inputs of `signals.instance` from `signals` (replacing earlier signals of
    /// that instance): their values at the start are set in Initialization Mode, and at each
    /// communication point after it is recorded, before the step, as fmusim sets them (so a
    /// row shows the inputs of the point before). Where a unit takes a variable communication
    /// step (or is integrated by the master), the signals' events are communication points
    /// too, recorded like the others.
    pub fn set_inputs(&mut self, signals: InputSignals) -> Result<()> {
        let index = self.instance_index(&signals.instance)?;
        let info = self.info(index);
        if let Some(&bad) = signals.variables.iter().find(|&&v| {
            info.variables
                .get(v)
                .is_none_or(|v| v.causality != Causality::Input)
        }) {
            return Err(Error::Input {
                path: signals.source.clone(),
                message: format!("variable {bad} of `{}` is not an input", signals.instance),
            });
        }
        if let Some(c) = self.connections.iter().find(|c| {
            c.to.instance == signals.instance
                && info
                    .index_of(&c.to.variable)
                    .is_some_and(|v| signals.variables.contains(&v))
        }) {
            return Err(Error::InputConnectedTwice(c.to.to_string()));
        }
        self.inputs.retain(|s| s.instance != signals.instance);
        self.inputs.push(signals);
        Ok(())
    }

    /// The instances, in the order they were added.
    pub fn elements(&self) -> &[(String, Fmu)] {
        &self.elements
    }

    /// The connections.
    pub fn connections(&self) -> &[Connection] {
        &self.connections
    }

    /// The parameter bindings.
    pub fn parameters(&self) -> &[ParameterBinding] {
        &self.parameters
    }

    fn instance_index(&self, name: &str) -> Result<usize> {
        self.elements
            .iter()
            .position(|(n, _)| n == name)
            .ok_or_else(|| Error::UnknownInstance(name.to_owned()))
    }

    fn resolve(&self, endpoint: &Endpoint) -> Result<(usize, usize)> {
        let instance = self.instance_index(&endpoint.instance)?;
        let info = self.elements[instance].1.info();
        let variable = info
            .index_of(&endpoint.variable)
            .ok_or_else(|| Error::UnknownVariable {
                unit: format!("{} ({})", info.model_identifier, endpoint.instance),
                name: endpoint.variable.clone(),
            })?;
        Ok((instance, variable))
    }

    fn info(&self, instance: usize) -> &UnitInfo {
        self.elements[instance].1.info()
    }

    /// Connects output `from` to input `to` (both `instance.variable`), checking causalities
    /// and types.
    pub fn connect(&mut self, from: &str, to: &str) -> Result<()> {
        let connection = Connection {
            from: from.parse()?,
            to: to.parse()?,
        };
        self.check_connection(&connection)?;
        self.connections.push(connection);
        Ok(())
    }

    fn check_connection(&self, connection: &Connection) -> Result<Link> {
        let bad = |reason: String| Error::BadConnection {
            from: connection.from.to_string(),
            to: connection.to.to_string(),
            reason,
        };
        let from = self.resolve(&connection.from)?;
        let to = self.resolve(&connection.to)?;
        let source = &self.info(from.0).variables[from.1];
        let target = &self.info(to.0).variables[to.1];
        if source.causality != Causality::Output {
            return Err(bad(format!(
                "the source is {}, not output",
                source.causality
            )));
        }
        if target.causality != Causality::Input {
            return Err(bad(format!(
                "the target is {}, not input",
                target.causality
            )));
        }
        if !source.ty.connectable_to(&target.ty) {
            return Err(bad(format!(
                "a {} output cannot drive a {} input",
                source.ty.name(),
                target.ty.name()
            )));
        }
        if self
            .connections
            .iter()
            .any(|c| c.to == connection.to && c != connection)
        {
            return Err(Error::InputConnectedTwice(connection.to.to_string()));
        }
        if self.connections.contains(connection) {
            return Err(Error::InputConnectedTwice(connection.to.to_string()));
        }
        Ok(Link { from, to })
    }

    /// Binds parameter (or any settable start value) `target` (`instance.variable`) to `value`,
    /// text parsed per the variable's type. An FMI 3.0 array is bound whole by its name, its
    /// elements separated by blanks, or by element (`instance.A[1,2]`); a structural parameter
    /// is set in Configuration Mode and sizes the unit's arrays (the instance's unit is
    /// configured with it: [`Fmu::configured`]).
    pub fn set_parameter(&mut self, target: &str, value: &str) -> Result<()> {
        let target: Endpoint = target.parse()?;
        let instance = self.instance_index(&target.instance)?;
        let info = self.info(instance);
        let bad = |name: &str, reason: String| Error::BadValue {
            unit: info.model_identifier.clone(),
            name: name.to_owned(),
            value: value.to_owned(),
            reason,
        };
        let settable = |var: &crate::describe::Variable| {
            if matches!(
                var.causality,
                Causality::CalculatedParameter | Causality::Output | Causality::Independent
            ) || var.variability == "constant"
            {
                return Err(bad(
                    &var.name,
                    format!(
                        "a {} {} variable cannot be set",
                        var.variability, var.causality
                    ),
                ));
            }
            Ok(())
        };
        let structural = match info.array(&target.variable) {
            Some(array) if info.index_of(&target.variable).is_none() => {
                let first = &info.variables[array.first];
                settable(first)?;
                let texts: Vec<&str> = value.split_whitespace().collect();
                if texts.len() != array.count {
                    return Err(bad(
                        &array.name,
                        format!(
                            "an array of {} elements takes as many values separated by blanks",
                            array.count
                        ),
                    ));
                }
                for text in texts {
                    parse_value(&first.ty, text).map_err(|reason| bad(&array.name, reason))?;
                }
                false
            }
            _ => {
                let (_, variable) = self.resolve(&target)?;
                let var = &info.variables[variable];
                settable(var)?;
                parse_value(&var.ty, value).map_err(|reason| bad(&var.name, reason))?;
                var.causality == Causality::StructuralParameter
            }
        };
        self.parameters.retain(|p| p.target != target);
        self.parameters.push(ParameterBinding {
            target: target.clone(),
            value: value.to_owned(),
        });
        if structural {
            // The unit's arrays take the sizes every structural binding of the instance gives.
            let values = self
                .sizing_bindings(&target.instance)
                .iter()
                .map(|(name, text)| {
                    text.trim()
                        .parse::<u64>()
                        .map(|v| (name.clone(), v))
                        .map_err(|_| Error::BadValue {
                            unit: self.info(instance).model_identifier.clone(),
                            name: name.clone(),
                            value: text.clone(),
                            reason: "a structural parameter that sizes arrays is a UInt64".into(),
                        })
                })
                .collect::<Result<Vec<_>>>()?;
            let configured = self.elements[instance].1.configured(&values);
            match configured {
                Ok(fmu) => self.elements[instance].1 = fmu,
                Err(e) => {
                    self.parameters.retain(|p| p.target != target);
                    return Err(e);
                }
            }
        }
        Ok(())
    }

    /// The bindings of instance `name` to its structural parameters that size arrays (the
    /// UInt64 ones), as (variable, value).
    fn sizing_bindings(&self, name: &str) -> Vec<(String, String)> {
        let Ok(index) = self.instance_index(name) else {
            return Vec::new();
        };
        let info = self.info(index);
        self.structural_bindings(name)
            .into_iter()
            .filter(|(variable, _)| {
                info.variable(variable)
                    .is_some_and(|v| v.ty == VariableType::Int(crate::describe::IntType::UInt64))
            })
            .collect()
    }

    /// The bindings of instance `name` to its structural parameters, as (variable, value).
    fn structural_bindings(&self, name: &str) -> Vec<(String, String)> {
        let Ok(index) = self.instance_index(name) else {
            return Vec::new();
        };
        let info = self.info(index);
        self.parameters
            .iter()
            .filter(|p| p.target.instance == name)
            .filter(|p| {
                info.variable(&p.target.variable)
                    .is_some_and(|v| v.causality == Causality::StructuralParameter)
            })
            .map(|p| (p.target.variable.clone(), p.value.clone()))
            .collect()
    }

    fn links(&self) -> Result<Vec<Link>> {
        let mut links = Vec::with_capacity(self.connections.len());
        for (i, c) in self.connections.iter().enumerate() {
            if self.connections[..i]
                .iter()
                .any(|earlier| earlier.to == c.to)
            {
                return Err(Error::InputConnectedTwice(c.to.to_string()));
            }
            let from = self.resolve(&c.from)?;
            let to = self.resolve(&c.to)?;
            links.push(Link { from, to });
        }
        Ok(links)
    }

    /// The evaluation plan of one macro step (fails on an algebraic loop).
    pub fn plan(&self) -> Result<Vec<Action>> {
        let units: Vec<(&str, &UnitInfo)> = self
            .elements
            .iter()
            .map(|(n, f)| (n.as_str(), f.info()))
            .collect();
        plan(&units, &self.links()?)
    }

    /// The instance names in the order their outputs are first read in a macro step (units
    /// without connected outputs last).
    pub fn evaluation_order(&self) -> Result<Vec<String>> {
        let mut order: Vec<String> = Vec::new();
        for action in self.plan()? {
            if let Action::Get { instance, .. } = action {
                let name = &self.elements[instance].0;
                if !order.contains(name) {
                    order.push(name.clone());
                }
            }
        }
        for (name, _) in &self.elements {
            if !order.contains(name) {
                order.push(name.clone());
            }
        }
        Ok(order)
    }

    fn recorded(&self, options: &RunOptions) -> Result<Vec<(usize, usize)>> {
        // Clocks have no value to record; text only when asked for.
        let recordable =
            |ty: &VariableType| *ty != VariableType::Clock && (self.record_text || !ty.is_text());
        match &options.record {
            Some(list) => list
                .iter()
                .map(|endpoint| {
                    let (instance, variable) = self.resolve(endpoint)?;
                    let var = &self.info(instance).variables[variable];
                    if !recordable(&var.ty) {
                        return Err(Error::WrongType {
                            unit: self.info(instance).model_identifier.clone(),
                            name: var.name.clone(),
                            actual: var.ty.name(),
                            expected: "a number to record",
                        });
                    }
                    Ok((instance, variable))
                })
                .collect(),
            None => Ok((0..self.elements.len())
                .flat_map(|i| {
                    let info = self.info(i);
                    info.output_indices()
                        .into_iter()
                        .filter(|&v| recordable(&info.variables[v].ty))
                        .map(move |v| (i, v))
                })
                .collect()),
        }
    }

    /// Runs the system from `start_time` to `stop_time` with a fixed step and records every
    /// communication point (including the start and the stop), or every
    /// [`RunOptions::record_every`]-th and the stop. On a status worse than fmi2Warning the run stops, every instance is freed, and the error is
    /// [`Error::RunStopped`] carrying the rows recorded so far (marked partial) and the unit's
    /// messages; the CSV, if asked for, holds those rows too. A unit that ends the simulation
    /// (FMI 2.0 lets it) ends the run there without an error: [`Recording::ended_by`].
    pub fn run(&self, experiment: &Experiment, options: &RunOptions) -> Result<Recording> {
        let mut recording = Recording::default();
        self.run_into(experiment, options, &mut recording)?;
        Ok(recording)
    }

    /// As [`System::run`], recording into `recording`, whose rows are replaced and whose
    /// buffers are reused: a caller running many systems one after another keeps one
    /// recording's memory instead of allocating (and the allocator mapping) it anew for each
    /// run. On an error the partial rows go into the error, as from `run`, and `recording` is
    /// left empty.
    pub fn run_into(
        &self,
        experiment: &Experiment,
        options: &RunOptions,
        recording: &mut Recording,
    ) -> Result<()> {
        let steps = experiment.check()?;
        let links = self.links()?;
        let actions = self.plan()?;
        let recorded = self.recorded(options)?;
        recording.columns.clear();
        recording.columns.extend(
            recorded.iter().map(|&(i, v)| {
                format!("{}.{}", self.elements[i].0, self.info(i).variables[v].name)
            }),
        );
        // Room for every row up front (bounded, so a huge step count cannot reserve unbounded
        // memory: a longer run grows as it goes).
        let every = options.record_every.map_or(1, NonZeroUsize::get);
        let rows = (steps / every)
            .saturating_add(2)
            .min(MAX_RESERVED_VALUES / (recorded.len() + 1));
        recording.time.clear();
        recording.values.clear();
        recording.partial = false;
        recording.ended_by = None;
        recording.texts.clear();
        // Text, and (a run recording text) the 64-bit integers, exact.
        let exact = |ty: &VariableType| {
            self.record_text
                && matches!(
                    ty,
                    VariableType::Int(
                        crate::describe::IntType::Int64 | crate::describe::IntType::UInt64
                    )
                )
        };
        recording.text_columns = recorded
            .iter()
            .enumerate()
            .filter(|&(_, &(i, v))| {
                let ty = &self.info(i).variables[v].ty;
                ty.is_text() || exact(ty)
            })
            .map(|(column, _)| column)
            .collect();
        recording.time.reserve(rows);
        recording
            .values
            .reserve(rows.saturating_mul(recorded.len()));
        let mut time = experiment.start_time;
        let outcome = self.simulate(
            experiment, steps, options, &links, &actions, &recorded, recording, &mut time,
        );
        if let Err(cause) = outcome {
            recording.partial = true;
            if let Some(path) = &options.csv {
                // The run's own error matters more than a failure to save what it produced.
                let _ = recording.write_csv(path);
            }
            return Err(Error::RunStopped {
                time,
                cause: Box::new(cause),
                partial: Box::new(std::mem::take(recording)),
            });
        }
        if let Some(path) = &options.csv {
            recording.write_csv(path)?;
        }
        Ok(())
    }

    /// Sets the inputs the signals give at `time`.
    fn apply_inputs(&self, instances: &mut [Instance], time: f64) -> Result<()> {
        for signals in &self.inputs {
            let index = self.instance_index(&signals.instance)?;
            instances[index].set_variables(&signals.at(time))?;
        }
        Ok(())
    }

    /// The events of the input signals strictly inside the experiment, in time order, where
    /// every unit the signals drive takes a variable communication step (or is integrated by
    /// the master); none otherwise.
    fn input_events(&self, experiment: &Experiment) -> Vec<f64> {
        let variable = self.inputs.iter().all(|s| {
            self.model_exchange.iter().any(|(n, _)| *n == s.instance)
                || self
                    .instance_index(&s.instance)
                    .is_ok_and(|i| self.info(i).variable_step_size)
        });
        if !variable {
            return Vec::new();
        }
        let mut events: Vec<f64> = self
            .inputs
            .iter()
            .flat_map(InputSignals::events)
            .filter(|&t| {
                t > experiment.start_time
                    && t < experiment.stop_time
                    && !close(t, experiment.start_time)
                    && !close(t, experiment.stop_time)
            })
            .collect();
        events.sort_by(f64::total_cmp);
        events.dedup();
        events
    }

    #[allow(clippy::too_many_arguments)]
    fn simulate(
        &self,
        experiment: &Experiment,
        steps: usize,
        options: &RunOptions,
        links: &[Link],
        actions: &[Action],
        recorded: &[(usize, usize)],
        recording: &mut Recording,
        time: &mut f64,
    ) -> Result<()> {
        // Names resolved to value references and calls batched once, before any instance
        // exists: the loop below only indexes preallocated buffers.
        let mut program = Program::compile(
            &self
                .elements
                .iter()
                .map(|(_, f)| f.info())
                .collect::<Vec<_>>(),
            links,
            actions,
            recorded,
        )
        .with_text_columns(&recording.text_columns);

        // Dropped on every path out of here: each instance is terminated (if stepping) and freed.
        let mut instances: Vec<Instance> = Vec::with_capacity(self.elements.len());
        for (name, fmu) in &self.elements {
            instances.push(match self.model_exchange.iter().find(|(n, _)| n == name) {
                Some((_, solver)) => {
                    fmu.instantiate_integrated(name, &options.instance, *solver)?
                }
                None => fmu.instantiate(name, &options.instance)?,
            });
        }
        for instance in &mut instances {
            instance.setup_experiment(
                experiment.tolerance,
                experiment.start_time,
                Some(experiment.stop_time),
            )?;
        }
        // FMI 3.0 structural parameters first, in Configuration Mode; then the others.
        for (index, (name, _)) in self.elements.iter().enumerate() {
            let structural = self.structural_bindings(name);
            if !structural.is_empty() {
                instances[index].configure(&structural)?;
            }
        }
        for binding in &self.parameters {
            let index = self.instance_index(&binding.target.instance)?;
            let info = self.info(index);
            if info
                .variable(&binding.target.variable)
                .is_some_and(|v| v.causality == Causality::StructuralParameter)
            {
                continue;
            }
            instances[index].set_from_str(&binding.target.variable, &binding.value)?;
        }
        for instance in &mut instances {
            instance.enter_initialization_mode()?;
        }
        self.apply_inputs(&mut instances, experiment.start_time)?;
        for instance in &mut instances {
            instance.exit_initialization_mode()?;
        }
        program.prime(&mut instances)?;
        // The inputs' events, as communication points between the regular ones.
        let events = self.input_events(experiment);
        let mut event = 0;

        // Communication point `k` (each computed once: a step ends where the next begins).
        let at = |k: usize| {
            if k == steps {
                experiment.stop_time
            } else {
                experiment.start_time + k as f64 * experiment.step_size
            }
        };
        let every = options.record_every.map_or(1, NonZeroUsize::get);
        // Points until the next recorded one (a countdown: no division per step).
        let mut until_recorded = 0;
        let mut now = at(0);
        // A unit may end the simulation early (Model Exchange: already at its initial event).
        let mut ending = instances.iter().any(Instance::has_ended);
        // Regular point `k`, or (not `regular`) an event point after it.
        let (mut k, mut regular) = (0, true);
        loop {
            *time = now;
            program.exchange(&mut instances)?;
            if !regular || until_recorded == 0 || k == steps || ending {
                program.record(&mut instances, recording, now)?;
                if regular {
                    until_recorded = every;
                }
            }
            if regular {
                until_recorded -= 1;
            }
            // A unit ended the simulation: this point, where it ended, is the last.
            if ending || regular && k == steps {
                break;
            }
            self.apply_inputs(&mut instances, now)?;
            let mut next = at(k + 1);
            while events
                .get(event)
                .is_some_and(|&e| e <= now || close(e, now))
            {
                event += 1;
            }
            regular = !events
                .get(event)
                .is_some_and(|&e| e < next && !close(e, next));
            if regular {
                k += 1;
            } else {
                next = events[event];
                event += 1;
            }
            for instance in &mut instances {
                if let Err(e) = instance.do_step(now, next - now) {
                    instance.step_refused(e)?;
                }
                ending |= instance.has_ended();
            }
            // A discarded step leaves nothing to exchange or record at its end.
            if ending && instances.iter().any(Instance::discarded_to_end) {
                break;
            }
            now = next;
        }
        recording.ended_by = instances.iter().find_map(Instance::end_request);
        for instance in &mut instances {
            instance.terminate()?;
        }
        Ok(())
    }
}
