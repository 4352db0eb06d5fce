//! A co-simulation system: named instances of units, connections `instance.var -> instance.var`
//! and parameter bindings `instance.var = value`, run with a fixed communication step.
//!
//! Ordering (Gauss–Seidel within a macro step): an output that depends directly on an input
//! (direct feedthrough, from `ModelStructure/Outputs`) is read only after that input has been set
//! from its producer's already-updated output. So at `t_k` every output is read, and every input
//! set, in dependency order, then every unit steps from `t_k` to `t_k + h`: a controller's torque
//! at `t_k` uses the plant's `q(t_k)` with no one-step delay. A cycle through feedthrough
//! dependencies is an algebraic loop, which this master refuses.

use std::collections::{BTreeSet, HashMap};
use std::fmt;
use std::num::NonZeroUsize;
use std::path::PathBuf;
use std::str::FromStr;

use crate::describe::{Causality, UnitInfo, VariableType};
use crate::error::{Error, Result};
use crate::fmu::{Fmu, Instance, InstanceOptions, parse_value};
use crate::record::Recording;
use crate::status::ValueReference;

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

/// One step of the per-macro-step evaluation plan.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Action {
    /// Read output `variable` (an index into the unit's variables) of `instance`.
    Get { instance: usize, variable: usize },
    /// Set the input at the end of connection `connection` from its source's last value.
    Set { connection: usize },
}

/// A connection resolved to (instance, variable index) pairs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Link {
    pub from: (usize, usize),
    pub to: (usize, usize),
}

/// Orders outputs and inputs for one macro step (see the module documentation).
/// `units[i]` is the description and name of instance `i`.
pub fn plan(units: &[(&str, &UnitInfo)], links: &[Link]) -> Result<Vec<Action>> {
    // Nodes: the distinct outputs that feed a connection.
    let mut nodes: Vec<(usize, usize)> = links.iter().map(|l| l.from).collect();
    nodes.sort_unstable();
    nodes.dedup();
    let node_of: HashMap<(usize, usize), usize> =
        nodes.iter().enumerate().map(|(i, &n)| (n, i)).collect();
    let into: HashMap<(usize, usize), usize> =
        links.iter().enumerate().map(|(c, l)| (l.to, c)).collect();

    // For each node, the connections whose inputs it depends on directly.
    let feeding: Vec<Vec<usize>> = nodes
        .iter()
        .map(|&(instance, output)| {
            units[instance]
                .1
                .feedthrough_inputs(output)
                .into_iter()
                .filter_map(|input| into.get(&(instance, input)).copied())
                .collect()
        })
        .collect();
    let mut predecessors: Vec<Vec<usize>> = vec![Vec::new(); nodes.len()];
    let mut successors: Vec<Vec<usize>> = vec![Vec::new(); nodes.len()];
    for (node, connections) in feeding.iter().enumerate() {
        for &c in connections {
            let source = node_of[&links[c].from];
            predecessors[node].push(source);
            successors[source].push(node);
        }
    }

    // Kahn's algorithm; ready nodes taken in (instance, variable) order so one unit's calls group.
    let mut missing: Vec<usize> = predecessors.iter().map(Vec::len).collect();
    let mut ready: BTreeSet<(usize, usize)> = nodes
        .iter()
        .enumerate()
        .filter(|(i, _)| missing[*i] == 0)
        .map(|(_, &n)| n)
        .collect();
    let mut order = Vec::with_capacity(nodes.len());
    while let Some(next) = ready.pop_first() {
        let node = node_of[&next];
        order.push(node);
        for &s in &successors[node] {
            missing[s] -= 1;
            if missing[s] == 0 {
                ready.insert(nodes[s]);
            }
        }
    }
    if order.len() < nodes.len() {
        return Err(Error::AlgebraicLoop(describe_cycle(
            units,
            &nodes,
            &predecessors,
            &missing,
        )));
    }

    let mut actions = Vec::new();
    let mut set = vec![false; links.len()];
    for node in order {
        for &c in &feeding[node] {
            if !set[c] {
                set[c] = true;
                actions.push(Action::Set { connection: c });
            }
        }
        let (instance, variable) = nodes[node];
        actions.push(Action::Get { instance, variable });
    }
    for (c, done) in set.iter().enumerate() {
        if !done {
            actions.push(Action::Set { connection: c });
        }
    }
    Ok(actions)
}

/// Names the outputs around one cycle, starting and ending at the same one.
fn describe_cycle(
    units: &[(&str, &UnitInfo)],
    nodes: &[(usize, usize)],
    predecessors: &[Vec<usize>],
    missing: &[usize],
) -> Vec<String> {
    let name = |node: usize| {
        let (instance, variable) = nodes[node];
        let (unit_name, info) = units[instance];
        format!("{unit_name}.{}", info.variables[variable].name)
    };
    // Walk back through unresolved predecessors until a node repeats: that closes a cycle.
    let Some(start) = (0..nodes.len()).find(|&n| missing[n] > 0) else {
        return Vec::new();
    };
    let mut path = vec![start];
    let mut seen = HashMap::from([(start, 0usize)]);
    let mut current = start;
    loop {
        let next = predecessors[current]
            .iter()
            .copied()
            .find(|&p| missing[p] > 0)
            .expect("an unresolved node has an unresolved predecessor");
        if let Some(&at) = seen.get(&next) {
            let mut cycle: Vec<String> = path[at..].iter().rev().map(|&n| name(n)).collect();
            cycle.insert(0, name(next));
            return cycle;
        }
        seen.insert(next, path.len());
        path.push(next);
        current = next;
    }
}

/// A system of named instances, connections and parameter bindings.
#[derive(Debug, Clone, Default)]
pub struct System {
    pub name: String,
    elements: Vec<(String, Fmu)>,
    connections: Vec<Connection>,
    parameters: Vec<ParameterBinding>,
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
    /// text parsed per the variable's type.
    pub fn set_parameter(&mut self, target: &str, value: &str) -> Result<()> {
        let target: Endpoint = target.parse()?;
        let (instance, variable) = self.resolve(&target)?;
        let info = self.info(instance);
        let var = &info.variables[variable];
        if matches!(
            var.causality,
            Causality::CalculatedParameter | Causality::Output | Causality::Independent
        ) || var.variability == "constant"
        {
            return Err(Error::BadValue {
                unit: info.model_identifier.clone(),
                name: var.name.clone(),
                value: value.to_owned(),
                reason: format!(
                    "a {} {} variable cannot be set",
                    var.variability, var.causality
                ),
            });
        }
        parse_value(&var.ty, value).map_err(|reason| Error::BadValue {
            unit: info.model_identifier.clone(),
            name: var.name.clone(),
            value: value.to_owned(),
            reason,
        })?;
        self.parameters.retain(|p| p.target != target);
        self.parameters.push(ParameterBinding {
            target,
            value: value.to_owned(),
        });
        Ok(())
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
        match &options.record {
            Some(list) => list
                .iter()
                .map(|endpoint| {
                    let (instance, variable) = self.resolve(endpoint)?;
                    let var = &self.info(instance).variables[variable];
                    if var.ty == VariableType::String {
                        return Err(Error::WrongType {
                            unit: self.info(instance).model_identifier.clone(),
                            name: var.name.clone(),
                            actual: "String",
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
                        .filter(|&v| info.variables[v].ty != VariableType::String)
                        .map(move |v| (i, v))
                })
                .collect()),
        }
    }

    /// Runs the system from `start_time` to `stop_time` with a fixed step and records every
    /// communication point (including the start and the stop), or every
    /// [`RunOptions::record_every`]-th and the stop. On a status worse than fmi2Warning the run stops, every instance is freed, and the error is
    /// [`Error::RunStopped`] carrying the rows recorded so far (marked partial) and the unit's
    /// messages; the CSV, if asked for, holds those rows too.
    pub fn run(&self, experiment: &Experiment, options: &RunOptions) -> Result<Recording> {
        let steps = experiment.check()?;
        let links = self.links()?;
        let actions = self.plan()?;
        let recorded = self.recorded(options)?;
        let columns = recorded
            .iter()
            .map(|&(i, v)| format!("{}.{}", self.elements[i].0, self.info(i).variables[v].name))
            .collect();
        // Room for every row up front (bounded, so a huge step count cannot reserve unbounded
        // memory: a longer run grows as it goes).
        let every = options.record_every.map_or(1, NonZeroUsize::get);
        let rows = (steps / every)
            .saturating_add(2)
            .min(MAX_RESERVED_VALUES / (recorded.len() + 1));
        let mut recording = Recording::with_capacity(columns, rows);
        let mut time = experiment.start_time;
        let outcome = self.simulate(
            experiment,
            steps,
            options,
            &links,
            &actions,
            &recorded,
            &mut recording,
            &mut time,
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
                partial: Box::new(recording),
            });
        }
        if let Some(path) = &options.csv {
            recording.write_csv(path)?;
        }
        Ok(recording)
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
        );

        // Dropped on every path out of here: each instance is terminated (if stepping) and freed.
        let mut instances: Vec<Instance> = Vec::with_capacity(self.elements.len());
        for (name, fmu) in &self.elements {
            instances.push(fmu.instantiate(name, &options.instance)?);
        }
        for instance in &mut instances {
            instance.setup_experiment(
                experiment.tolerance,
                experiment.start_time,
                Some(experiment.stop_time),
            )?;
        }
        for binding in &self.parameters {
            let index = self.instance_index(&binding.target.instance)?;
            instances[index].set_from_str(&binding.target.variable, &binding.value)?;
        }
        for instance in &mut instances {
            instance.enter_initialization_mode()?;
        }
        for instance in &mut instances {
            instance.exit_initialization_mode()?;
        }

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
        for k in 0..=steps {
            *time = now;
            program.exchange(&mut instances)?;
            if until_recorded == 0 || k == steps {
                program.record(&mut instances, recording, now)?;
                until_recorded = every;
            }
            until_recorded -= 1;
            if k < steps {
                let next = at(k + 1);
                for instance in &mut instances {
                    instance.do_step(now, next - now)?;
                }
                now = next;
            }
        }
        for instance in &mut instances {
            instance.terminate()?;
        }
        Ok(())
    }
}

/// The FMI base type a batched call moves (enumerations travel as integers).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Real,
    Integer,
    Boolean,
    String,
}

impl Kind {
    fn of(ty: &VariableType) -> Self {
        match ty {
            VariableType::Real => Self::Real,
            VariableType::Integer | VariableType::Enumeration(_) => Self::Integer,
            VariableType::Boolean => Self::Boolean,
            VariableType::String => Self::String,
        }
    }
}

/// One fmi2Get* or fmi2Set* call of the macro step: `vrs` of `instance`, and where the values
/// come from or go (`slots`: indices into the [`Store`] vector of the kind).
#[derive(Debug, Clone)]
struct Call {
    instance: usize,
    kind: Kind,
    get: bool,
    vrs: Vec<ValueReference>,
    slots: Vec<usize>,
    /// What the loop does, decided once from `kind`, `get` and whether `slots` are `first,
    /// first + 1, ...` (then the values move straight between the instance and the store,
    /// without the bounce buffer).
    op: Op,
}

/// The work of one [`Call`], so that the loop makes one dispatch per call.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Op {
    /// fmi2GetReal straight into the store's Reals `first..`.
    GetRealRun(usize),
    /// fmi2SetReal straight from the store's Reals `first..`.
    SetRealRun(usize),
    GetReal,
    SetReal,
    GetInteger,
    SetInteger,
    GetBoolean,
    SetBoolean,
    GetString,
    SetString,
}

impl Op {
    fn of(kind: Kind, get: bool, run: Option<usize>) -> Self {
        match (kind, get, run) {
            (Kind::Real, true, Some(first)) => Self::GetRealRun(first),
            (Kind::Real, false, Some(first)) => Self::SetRealRun(first),
            (Kind::Real, true, None) => Self::GetReal,
            (Kind::Real, false, None) => Self::SetReal,
            (Kind::Integer, true, _) => Self::GetInteger,
            (Kind::Integer, false, _) => Self::SetInteger,
            (Kind::Boolean, true, _) => Self::GetBoolean,
            (Kind::Boolean, false, _) => Self::SetBoolean,
            (Kind::String, true, _) => Self::GetString,
            (Kind::String, false, _) => Self::SetString,
        }
    }
}

/// The latest value of every connected output, by type.
#[derive(Debug, Default)]
struct Store {
    real: Vec<f64>,
    integer: Vec<i32>,
    boolean: Vec<bool>,
    string: Vec<String>,
}

impl Store {
    fn allocate(&mut self, kind: Kind) -> usize {
        match kind {
            Kind::Real => push_index(&mut self.real, 0.0),
            Kind::Integer => push_index(&mut self.integer, 0),
            Kind::Boolean => push_index(&mut self.boolean, false),
            Kind::String => push_index(&mut self.string, String::new()),
        }
    }
}

fn push_index<T>(values: &mut Vec<T>, value: T) -> usize {
    values.push(value);
    values.len() - 1
}

/// One read of the recorded variables of an instance: `vrs` of one kind, into `columns` of the
/// row.
#[derive(Debug, Clone)]
struct RecordCall {
    instance: usize,
    kind: Kind,
    vrs: Vec<ValueReference>,
    columns: Vec<usize>,
    /// `Some(first)` when `columns` are `first, first + 1, ...`: read straight into the row.
    run: Option<usize>,
}

/// `values[k]` into `store[slots[k]]`, for every value.
#[inline]
fn scatter<T: Copy>(values: &[T], slots: &[usize], store: &mut [T]) {
    for (&slot, &v) in slots.iter().zip(values) {
        store[slot] = v;
    }
}

/// `store[slots[k]]` into `values[k]`, for every value.
#[inline]
fn gather<T: Copy>(values: &mut [T], slots: &[usize], store: &[T]) {
    for (value, &slot) in values.iter_mut().zip(slots) {
        *value = store[slot];
    }
}

/// `pairs` of (column, slot) merged into (first column, first slot, count) wherever both go up
/// by one from a pair to the next.
fn runs(pairs: &[(usize, usize)]) -> Vec<(usize, usize, usize)> {
    let mut runs: Vec<(usize, usize, usize)> = Vec::new();
    for &(column, slot) in pairs {
        match runs.last_mut() {
            Some((c, s, n)) if *c + *n == column && *s + *n == slot => *n += 1,
            _ => runs.push((column, slot, 1)),
        }
    }
    runs
}

/// `Some(first)` when `indices` are `first, first + 1, ...` (and not empty).
fn consecutive(indices: &[usize]) -> Option<usize> {
    let first = *indices.first()?;
    indices
        .iter()
        .enumerate()
        .all(|(k, &i)| i == first + k)
        .then_some(first)
}

/// The plan's actions in dependency levels: reads that need no write first, then every write
/// whose output has been read, then every read whose feedthrough inputs have all been written,
/// and so on; within a level, in plan order. Each read still comes after every write its output
/// depends on (the declared dependencies the plan itself is built from) and each write after
/// the read of its source, but the calls of one unit in a level sit together and can be
/// batched: a controller's three joints' inputs go in one fmi2SetReal, not three.
fn schedule(units: &[&UnitInfo], links: &[Link], actions: &[Action]) -> Vec<Action> {
    let mut level_of_get: HashMap<(usize, usize), usize> = HashMap::new();
    let mut level_of_set: HashMap<usize, usize> = HashMap::new();
    let into: HashMap<(usize, usize), usize> =
        links.iter().enumerate().map(|(c, l)| (l.to, c)).collect();
    // The plan is a topological order, so every level a step needs is known when it is reached.
    let mut levelled: Vec<(usize, usize, Action)> = actions
        .iter()
        .enumerate()
        .map(|(position, action)| {
            let level = match *action {
                Action::Get { instance, variable } => {
                    let level = units[instance]
                        .feedthrough_inputs(variable)
                        .into_iter()
                        .filter_map(|input| into.get(&(instance, input)))
                        .filter_map(|c| level_of_set.get(c))
                        .map(|l| l + 1)
                        .max()
                        .unwrap_or(0);
                    level_of_get.insert((instance, variable), level);
                    level
                }
                Action::Set { connection } => {
                    let level = level_of_get
                        .get(&links[connection].from)
                        .map_or(0, |l| l + 1);
                    level_of_set.insert(connection, level);
                    level
                }
            };
            (level, position, *action)
        })
        .collect();
    levelled.sort_unstable_by_key(|&(level, position, _)| (level, position));
    levelled.into_iter().map(|(_, _, action)| action).collect()
}

/// The plan of one macro step compiled to batched calls with preallocated buffers: the actions
/// taken in [`schedule`]'s level order, each run of consecutive reads grouped into one call per
/// (instance, type), and so each run of writes. Reads never change a unit and a write changes
/// only its own unit, so grouping within such a run keeps the order where it matters (every
/// input is set before the outputs that depend on it are read).
#[derive(Debug)]
struct Program {
    calls: Vec<Call>,
    store: Store,
    records: Vec<RecordCall>,
    /// Recorded Reals the exchange has read already, copied from the store: (first column,
    /// first store slot, count), consecutive columns from consecutive slots merged.
    copy_runs: Vec<(usize, usize, usize)>,
    /// The recorded row of the current communication point.
    row: Vec<f64>,
    /// `Some(first)` when the whole row is the store's Reals `first..` (one copy run, no record
    /// call): it is recorded from there.
    whole_row: Option<usize>,
    /// Scratch buffers, as long as the longest call of their kind.
    real: Vec<f64>,
    integer: Vec<i32>,
    boolean: Vec<bool>,
}

impl Program {
    fn compile(
        units: &[&UnitInfo],
        links: &[Link],
        actions: &[Action],
        recorded: &[(usize, usize)],
    ) -> Self {
        let variable = |(instance, index): (usize, usize)| &units[instance].variables[index];
        let mut store = Store::default();
        let mut slot_of: HashMap<(usize, usize), usize> = HashMap::new();
        let mut calls: Vec<Call> = Vec::new();
        // The call that reads each output read, and every write (call, input) in call order.
        let mut read_by: HashMap<(usize, usize), usize> = HashMap::new();
        let mut written: Vec<(usize, (usize, usize))> = Vec::new();
        // Start of the current run of reads (or of writes) in `calls`.
        let mut run_start = 0;
        let mut run_is_get = None;
        for action in schedule(units, links, actions) {
            // The variable called, and for a write the output its value comes from.
            let (target, source) = match action {
                Action::Get { instance, variable } => ((instance, variable), None),
                Action::Set { connection } => (links[connection].to, Some(links[connection].from)),
            };
            let (get, instance) = (source.is_none(), target.0);
            if run_is_get != Some(get) {
                run_start = calls.len();
                run_is_get = Some(get);
            }
            let var = variable(target);
            let kind = Kind::of(&var.ty);
            // The plan reads every output before any write that uses it.
            let slot = match source {
                None => *slot_of
                    .entry(target)
                    .or_insert_with(|| store.allocate(kind)),
                Some(from) => slot_of[&from],
            };
            let position = calls[run_start..]
                .iter()
                .position(|c| c.instance == instance && c.kind == kind)
                .map(|p| run_start + p);
            let index = match position {
                Some(p) => p,
                None => {
                    calls.push(Call {
                        instance,
                        kind,
                        get,
                        vrs: Vec::new(),
                        slots: Vec::new(),
                        // Decided once the slots are known.
                        op: Op::GetReal,
                    });
                    calls.len() - 1
                }
            };
            if get {
                read_by.insert(target, index);
            } else {
                written.push((index, target));
            }
            let call = &mut calls[index];
            call.vrs.push(var.value_reference);
            call.slots.push(slot);
        }

        // Whether variable `index` of `instance`, read by call `read`, still has the value it
        // read after the whole exchange: no later call writes an input it depends on (its
        // declared dependencies; every input when it declares none).
        let unchanged_after = |read: usize, (instance, index): (usize, usize)| -> bool {
            let depends = units[instance].feedthrough_inputs(index);
            !written
                .iter()
                .any(|&(c, (i, input))| c > read && i == instance && depends.contains(&input))
        };

        // A recorded Real output the exchange does not read joins its unit's last Real read of
        // the exchange when it would have the same value there as after the exchange: one call
        // fewer per step than a separate record call. It then has a store slot and is copied to
        // the row like the outputs the exchange reads anyway (below).
        for &(instance, index) in recorded {
            let var = variable((instance, index));
            if var.causality != Causality::Output
                || Kind::of(&var.ty) != Kind::Real
                || read_by.contains_key(&(instance, index))
            {
                continue;
            }
            let Some(last) = calls
                .iter()
                .rposition(|c| c.instance == instance && c.kind == Kind::Real && c.get)
            else {
                continue;
            };
            if !unchanged_after(last, (instance, index)) {
                continue;
            }
            let slot = store.allocate(Kind::Real);
            slot_of.insert((instance, index), slot);
            read_by.insert((instance, index), last);
            let call = &mut calls[last];
            call.vrs.push(var.value_reference);
            call.slots.push(slot);
        }

        // A recorded Real output the exchange has read already, with no write after that read
        // to an input it depends on (its declared dependencies), has that same value at this
        // communication point: it is copied from the store instead of being read again.
        let from_store = |(instance, index): (usize, usize)| -> Option<usize> {
            if Kind::of(&variable((instance, index)).ty) != Kind::Real {
                return None;
            }
            let read = *read_by.get(&(instance, index))?;
            unchanged_after(read, (instance, index)).then(|| slot_of[&(instance, index)])
        };
        let mut copies: Vec<(usize, usize)> = Vec::new();

        let mut records: Vec<RecordCall> = Vec::new();
        for (column, &(instance, index)) in recorded.iter().enumerate() {
            if let Some(slot) = from_store((instance, index)) {
                copies.push((column, slot));
                continue;
            }
            let var = variable((instance, index));
            let kind = Kind::of(&var.ty);
            let call = match records
                .iter()
                .position(|r| r.instance == instance && r.kind == kind)
            {
                Some(p) => &mut records[p],
                None => {
                    records.push(RecordCall {
                        instance,
                        kind,
                        vrs: Vec::new(),
                        columns: Vec::new(),
                        run: None,
                    });
                    records.last_mut().expect("just pushed")
                }
            };
            call.vrs.push(var.value_reference);
            call.columns.push(column);
        }

        for call in &mut calls {
            if !call.get {
                // A write's order within one fmi2Set* call has no meaning (each input takes
                // its own value), so it goes in value-reference order: the references are
                // then often consecutive, which lets a unit take them as one block, and the
                // slots follow (the plan lists a unit's inputs by joint, q1 dq1 q2 ...).
                let mut pairs: Vec<(ValueReference, usize)> = call
                    .vrs
                    .iter()
                    .copied()
                    .zip(call.slots.iter().copied())
                    .collect();
                pairs.sort_by_key(|&(vr, _)| vr);
                (call.vrs, call.slots) = pairs.into_iter().unzip();
            }
            call.op = Op::of(call.kind, call.get, consecutive(&call.slots));
        }
        let copy_runs = runs(&copies);
        let whole_row = match copy_runs[..] {
            [(0, first, n)] if n == recorded.len() && records.is_empty() => Some(first),
            _ => None,
        };
        for record in &mut records {
            record.run = consecutive(&record.columns);
        }

        let longest = |kind: Kind| {
            let calls = calls.iter().filter(|c| c.kind == kind).map(|c| c.vrs.len());
            let records = records
                .iter()
                .filter(|r| r.kind == kind)
                .map(|r| r.vrs.len());
            calls.chain(records).max().unwrap_or(0)
        };
        Self {
            real: vec![0.0; longest(Kind::Real)],
            integer: vec![0; longest(Kind::Integer)],
            boolean: vec![false; longest(Kind::Boolean)],
            row: vec![0.0; recorded.len()],
            whole_row,
            calls,
            store,
            records,
            copy_runs,
        }
    }

    /// Reads the connected outputs and sets the connected inputs, in plan order.
    fn exchange(&mut self, instances: &mut [Instance]) -> Result<()> {
        for call in &self.calls {
            let instance = &mut instances[call.instance];
            let n = call.vrs.len();
            match call.op {
                Op::GetRealRun(first) => {
                    instance.get_real_into(&call.vrs, &mut self.store.real[first..first + n])?;
                }
                Op::SetRealRun(first) => {
                    instance.set_real(&call.vrs, &self.store.real[first..first + n])?;
                }
                Op::GetReal => {
                    let values = &mut self.real[..n];
                    instance.get_real_into(&call.vrs, values)?;
                    scatter(values, &call.slots, &mut self.store.real);
                }
                Op::SetReal => {
                    let values = &mut self.real[..n];
                    gather(values, &call.slots, &self.store.real);
                    instance.set_real(&call.vrs, values)?;
                }
                Op::GetInteger => {
                    let values = &mut self.integer[..n];
                    instance.get_integer_into(&call.vrs, values)?;
                    scatter(values, &call.slots, &mut self.store.integer);
                }
                Op::SetInteger => {
                    let values = &mut self.integer[..n];
                    gather(values, &call.slots, &self.store.integer);
                    instance.set_integer(&call.vrs, values)?;
                }
                Op::GetBoolean => {
                    let values = &mut self.boolean[..n];
                    instance.get_boolean_into(&call.vrs, values)?;
                    scatter(values, &call.slots, &mut self.store.boolean);
                }
                Op::SetBoolean => {
                    let values = &mut self.boolean[..n];
                    gather(values, &call.slots, &self.store.boolean);
                    instance.set_boolean(&call.vrs, values)?;
                }
                // Strings are rare on connections; they allocate, as C strings must be copied.
                Op::GetString => {
                    for (&slot, value) in call.slots.iter().zip(instance.get_string(&call.vrs)?) {
                        self.store.string[slot] = value;
                    }
                }
                Op::SetString => {
                    let values: Vec<&str> = call
                        .slots
                        .iter()
                        .map(|&slot| self.store.string[slot].as_str())
                        .collect();
                    instance.set_string(&call.vrs, &values)?;
                }
            }
        }
        Ok(())
    }

    /// Reads the recorded variables and appends them to `recording` as the row at `time`.
    fn record(
        &mut self,
        instances: &mut [Instance],
        recording: &mut Recording,
        time: f64,
    ) -> Result<()> {
        if let Some(first) = self.whole_row {
            recording.push(time, &self.store.real[first..first + self.row.len()]);
            return Ok(());
        }
        self.read_row(instances)?;
        recording.push(time, &self.row);
        Ok(())
    }

    /// Reads the recorded variables into `row`.
    fn read_row(&mut self, instances: &mut [Instance]) -> Result<()> {
        for &(column, slot, n) in &self.copy_runs {
            self.row[column..column + n].copy_from_slice(&self.store.real[slot..slot + n]);
        }
        for call in &self.records {
            let instance = &mut instances[call.instance];
            let n = call.vrs.len();
            match call.kind {
                Kind::Real if let Some(first) = call.run => {
                    instance.get_real_into(&call.vrs, &mut self.row[first..first + n])?;
                }
                Kind::Real => {
                    let values = &mut self.real[..n];
                    instance.get_real_into(&call.vrs, values)?;
                    scatter(values, &call.columns, &mut self.row);
                }
                Kind::Integer => {
                    let values = &mut self.integer[..n];
                    instance.get_integer_into(&call.vrs, values)?;
                    for (&column, &v) in call.columns.iter().zip(values.iter()) {
                        self.row[column] = f64::from(v);
                    }
                }
                Kind::Boolean => {
                    let values = &mut self.boolean[..n];
                    instance.get_boolean_into(&call.vrs, values)?;
                    for (&column, &v) in call.columns.iter().zip(values.iter()) {
                        self.row[column] = f64::from(u8::from(v));
                    }
                }
                // Refused when the run is set up (System::recorded).
                Kind::String => {
                    for &column in &call.columns {
                        self.row[column] = f64::NAN;
                    }
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::describe::{DefaultExperiment, OutputDependencies, Variable};

    fn var(name: &str, causality: Causality) -> Variable {
        Variable {
            name: name.into(),
            value_reference: 0,
            ty: VariableType::Real,
            causality,
            variability: "continuous".into(),
            start: None,
            description: None,
        }
    }

    /// A unit with inputs `u`, outputs `y`, where `deps[j]` lists the inputs output `j`
    /// depends on (by input number).
    fn unit(inputs: usize, deps: &[&[usize]]) -> UnitInfo {
        let mut variables: Vec<Variable> = (0..inputs)
            .map(|i| var(&format!("u{i}"), Causality::Input))
            .collect();
        let mut outputs = Vec::new();
        for (j, d) in deps.iter().enumerate() {
            outputs.push(OutputDependencies {
                output: variables.len(),
                dependencies: Some(d.to_vec()),
            });
            variables.push(var(&format!("y{j}"), Causality::Output));
        }
        UnitInfo::new(
            "m".into(),
            "M".into(),
            "{g}".into(),
            variables,
            outputs,
            DefaultExperiment::default(),
        )
    }

    #[test]
    fn feedthrough_consumer_is_evaluated_after_its_producer() {
        // plant: input 0 (tau), output q without feedthrough; controller: input 0 (q), output tau
        // depends on it. Controller listed first to show the order is not the listing order.
        let controller = unit(1, &[&[0]]);
        let plant = unit(1, &[&[]]);
        let units = [("ctrl", &controller), ("plant", &plant)];
        let links = [
            Link {
                from: (1, 1),
                to: (0, 0),
            }, // plant.q -> ctrl.u
            Link {
                from: (0, 1),
                to: (1, 0),
            }, // ctrl.tau -> plant.u
        ];
        let actions = plan(&units, &links).unwrap();
        assert_eq!(
            actions,
            [
                Action::Get {
                    instance: 1,
                    variable: 1
                },
                Action::Set { connection: 0 },
                Action::Get {
                    instance: 0,
                    variable: 1
                },
                Action::Set { connection: 1 },
            ]
        );
    }

    #[test]
    fn cycle_through_feedthrough_is_an_algebraic_loop_naming_its_outputs() {
        let a = unit(1, &[&[0]]);
        let b = unit(1, &[&[0]]);
        let units = [("a", &a), ("b", &b)];
        let links = [
            Link {
                from: (0, 1),
                to: (1, 0),
            },
            Link {
                from: (1, 1),
                to: (0, 0),
            },
        ];
        match plan(&units, &links) {
            Err(Error::AlgebraicLoop(cycle)) => {
                assert_eq!(cycle.len(), 3, "{cycle:?}");
                assert_eq!(cycle.first(), cycle.last());
                assert!(cycle.contains(&"a.y0".to_owned()) && cycle.contains(&"b.y0".to_owned()));
            }
            other => panic!("expected an algebraic loop, got {other:?}"),
        }
    }

    #[test]
    fn unit_level_cycle_without_variable_level_loop_is_scheduled() {
        // a: u0 -> y0 (feedthrough), y1 free; b: u0 -> y0 (feedthrough); c: input only.
        // a.y1 -> b.u0, b.y0 -> a.u0, a.y0 -> c.u0: the units feed each other both ways, but
        // no variable cycle exists, so the plan interleaves them.
        let a = unit(1, &[&[0], &[]]);
        let b = unit(1, &[&[0]]);
        let c = unit(1, &[]);
        let units = [("a", &a), ("b", &b), ("c", &c)];
        let links = [
            Link {
                from: (0, 2),
                to: (1, 0),
            },
            Link {
                from: (1, 1),
                to: (0, 0),
            },
            Link {
                from: (0, 1),
                to: (2, 0),
            },
        ];
        let actions = plan(&units, &links).unwrap();
        assert_eq!(
            actions,
            [
                Action::Get {
                    instance: 0,
                    variable: 2
                },
                Action::Set { connection: 0 },
                Action::Get {
                    instance: 1,
                    variable: 1
                },
                Action::Set { connection: 1 },
                Action::Get {
                    instance: 0,
                    variable: 1
                },
                Action::Set { connection: 2 },
            ]
        );
    }

    #[test]
    fn missing_dependencies_attribute_means_depends_on_every_input() {
        let mut a = unit(2, &[&[]]);
        a.outputs[0].dependencies = None;
        assert_eq!(a.feedthrough_inputs(2), vec![0, 1]);
        let b = unit(1, &[&[]]);
        let units = [("a", &a), ("b", &b)];
        let links = [
            Link {
                from: (0, 2),
                to: (1, 0),
            },
            Link {
                from: (1, 1),
                to: (0, 0),
            },
        ];
        // b.y0 has no feedthrough: no loop, and a.y0 waits for a.u0 to be set.
        let actions = plan(&units, &links).unwrap();
        assert_eq!(
            actions,
            [
                Action::Get {
                    instance: 1,
                    variable: 1
                },
                Action::Set { connection: 1 },
                Action::Get {
                    instance: 0,
                    variable: 2
                },
                Action::Set { connection: 0 },
            ]
        );
    }

    /// The paper loop's wiring between instance 0 (controller: inputs 0..3, outputs from 3)
    /// and instance 1 (plant: the same layout): plant output i -> controller input i and
    /// controller output i -> plant input i.
    fn paper_links() -> Vec<Link> {
        (0..3)
            .flat_map(|i| {
                [
                    Link {
                        from: (1, 3 + i),
                        to: (0, i),
                    },
                    Link {
                        from: (0, 3 + i),
                        to: (1, i),
                    },
                ]
            })
            .collect()
    }

    #[test]
    fn compiled_program_batches_each_units_calls_per_dependency_level() {
        // plant: inputs tau0..2, outputs q0..2 without feedthrough; controller: inputs q0..2,
        // output tau_i depends on q_i only. The plan interleaves the joints; the program needs
        // four calls: read the plant, write the controller, read it, write the plant.
        let ctrl = unit(3, &[&[0], &[1], &[2]]);
        let plant = unit(3, &[&[], &[], &[]]);
        let units = [("ctrl", &ctrl), ("plant", &plant)];
        let links = paper_links();
        let actions = plan(&units, &links).unwrap();
        assert_eq!(actions.len(), 12);
        let program = Program::compile(
            &[&ctrl, &plant],
            &links,
            &actions,
            &[(1, 3), (0, 5), (1, 0), (1, 1)],
        );
        let calls: Vec<(usize, bool, usize)> = program
            .calls
            .iter()
            .map(|c| (c.instance, c.get, c.vrs.len()))
            .collect();
        assert_eq!(
            calls,
            [(1, true, 3), (0, false, 3), (0, true, 3), (1, false, 3)]
        );
        // Every write takes the slot its source's read filled.
        assert_eq!(program.calls[1].slots, program.calls[0].slots);
        assert_eq!(program.calls[3].slots, program.calls[2].slots);
        // Consecutive slots and columns move without the bounce buffer.
        assert!(program.calls.iter().all(|c| matches!(
            c.op,
            Op::GetRealRun(first) | Op::SetRealRun(first) if first == c.slots[0]
        )));
        // The outputs the exchange read are recorded from the store (the plant's q0 does not
        // depend on the torque written after it was read); the plant's inputs are read.
        assert_eq!(
            program.copy_runs,
            [
                (0, program.calls[0].slots[0], 1),
                (1, program.calls[2].slots[2], 1)
            ]
        );
        assert_eq!(program.records.len(), 1);
        assert_eq!(program.records[0].instance, 1);
        assert_eq!(program.records[0].columns, [2, 3]);
        assert_eq!(program.records[0].run, Some(2));
        assert_eq!(consecutive(&[3, 4, 5]), Some(3));
        assert_eq!(consecutive(&[3, 5]), None);
        assert_eq!(consecutive(&[]), None);
        assert_eq!(program.row.len(), 4);
    }

    #[test]
    fn a_write_goes_in_value_reference_order_with_its_slots() {
        // Plant (instance 0): outputs q0..2 then dq0..2, no inputs. Controller (instance 1):
        // inputs q0..2 then dq0..2. The links are listed by joint (q0, dq0, q1, ...), so the
        // plan writes the controller's inputs interleaved; the compiled write is sorted.
        let mut plant = unit(0, &[&[], &[], &[], &[], &[], &[]]);
        let mut ctrl = unit(6, &[]);
        for unit in [&mut plant, &mut ctrl] {
            for (vr, v) in unit.variables.iter_mut().enumerate() {
                v.value_reference = vr as ValueReference;
            }
        }
        let units = [("plant", &plant), ("ctrl", &ctrl)];
        let links: Vec<Link> = (0..3)
            .flat_map(|joint| [joint, 3 + joint])
            .map(|i| Link {
                from: (0, i),
                to: (1, i),
            })
            .collect();
        let actions = plan(&units, &links).unwrap();
        let program = Program::compile(&[&plant, &ctrl], &links, &actions, &[]);
        assert_eq!(program.calls.len(), 2);
        let (read, write) = (&program.calls[0], &program.calls[1]);
        assert!(read.get && !write.get);
        assert_eq!(write.vrs, [0, 1, 2, 3, 4, 5]);
        // Each input still takes the slot its own source filled.
        for (k, &vr) in write.vrs.iter().enumerate() {
            let source = read.vrs.iter().position(|&r| r == vr).unwrap();
            assert_eq!(write.slots[k], read.slots[source], "vr {vr}");
        }
        assert_eq!(write.op, Op::SetRealRun(read.slots[0]));
    }

    /// Controller (instance 0): inputs q0..2, outputs tau0..2 (tau_i depends on q_i), s
    /// (depends on q0) and w (no dependencies list: every input). Plant (instance 1): inputs
    /// tau0..2, outputs q0..2 without feedthrough, z (depends on tau0) and v (no dependencies
    /// list). Every output recorded, the controller's first (columns 0..4, then 5..9).
    fn recorded_pair(recorded: &[(usize, usize)]) -> Program {
        let mut ctrl = unit(3, &[&[0], &[1], &[2], &[0], &[]]);
        ctrl.outputs[4].dependencies = None;
        let mut plant = unit(3, &[&[], &[], &[], &[0], &[]]);
        plant.outputs[4].dependencies = None;
        for (offset, info) in [(0, &mut ctrl), (100, &mut plant)] {
            for (k, v) in info.variables.iter_mut().enumerate() {
                v.value_reference = offset + k as ValueReference;
            }
        }
        let units = [("ctrl", &ctrl), ("plant", &plant)];
        let links = paper_links();
        let actions = plan(&units, &links).unwrap();
        Program::compile(&[&ctrl, &plant], &links, &actions, recorded)
    }

    /// Every output of [`recorded_pair`], the controller's first.
    fn every_output() -> Vec<(usize, usize)> {
        (3..8)
            .map(|v| (0, v))
            .chain((3..8).map(|v| (1, v)))
            .collect()
    }

    #[test]
    fn recorded_outputs_fold_into_their_units_last_read() {
        let program = recorded_pair(&every_output());
        let calls: Vec<(usize, bool, usize)> = program
            .calls
            .iter()
            .map(|c| (c.instance, c.get, c.vrs.len()))
            .collect();
        // The controller's s and w join its torque read: nothing writes the controller after it.
        assert_eq!(
            calls,
            [(1, true, 3), (0, false, 3), (0, true, 5), (1, false, 3)]
        );
        assert_eq!(program.calls[2].vrs, [3, 4, 5, 6, 7]);
        assert_eq!(program.calls[2].slots, [3, 4, 5, 6, 7]);
        assert_eq!(program.calls[2].op, Op::GetRealRun(3));
        // Every controller column and the plant's q come from the store, one copy each
        // (columns 0..4 from slots 3..7, columns 5..7 from slots 0..2).
        assert_eq!(program.copy_runs, [(0, 3, 5), (5, 0, 3)]);
        assert!(program.records.iter().all(|r| r.instance != 0));
        assert_eq!(program.real.len(), 5);
        assert_eq!(program.calls[2].op, Op::GetRealRun(3));
        assert_eq!(program.calls[3].op, Op::SetRealRun(3));
        assert_eq!(
            runs(&[(0, 4), (1, 5), (2, 7), (4, 8)]),
            [(0, 4, 2), (2, 7, 1), (4, 8, 1)]
        );
        assert_eq!(runs(&[]), []);
    }

    #[test]
    fn recorded_output_fed_by_a_later_write_stays_in_a_record_call() {
        let program = recorded_pair(&every_output());
        // The plant's torque is written after its q is read: z (depends on tau0) and v (on every
        // input) would be read too early there, so they stay in a read after the exchange.
        assert_eq!(program.calls[0].vrs, [103, 104, 105]);
        assert_eq!(program.records.len(), 1);
        let record = &program.records[0];
        assert_eq!((record.instance, record.kind), (1, Kind::Real));
        assert_eq!(record.vrs, [106, 107]);
        assert_eq!(record.columns, [8, 9]);
        assert_eq!(record.run, Some(8));
        assert_eq!(program.whole_row, None);
    }

    #[test]
    fn a_row_wholly_in_the_store_is_recorded_from_there() {
        // The controller's outputs only: columns 0..4 are store slots 3..7.
        let program = recorded_pair(&(3..8).map(|v| (0, v)).collect::<Vec<_>>());
        assert!(program.records.is_empty());
        assert_eq!(program.copy_runs, [(0, 3, 5)]);
        assert_eq!(program.whole_row, Some(3));
        // Out of column order: copied column by column, not recorded from the store.
        let program = recorded_pair(&[(0, 4), (0, 3)]);
        assert_eq!(program.copy_runs, [(0, 4, 1), (1, 3, 1)]);
        assert_eq!(program.whole_row, None);
    }

    #[test]
    fn endpoints_split_at_the_first_dot() {
        let e: Endpoint = "ctrl.c[1,2].x".parse().unwrap();
        assert_eq!(e, Endpoint::new("ctrl", "c[1,2].x"));
        assert!("nodot".parse::<Endpoint>().is_err());
        assert!(".x".parse::<Endpoint>().is_err());
    }

    #[test]
    fn experiment_counts_steps_and_refuses_bad_times() {
        let e = |start, stop, step| Experiment {
            start_time: start,
            stop_time: stop,
            step_size: step,
            tolerance: None,
        };
        assert_eq!(e(0.0, 20.0, 1e-3).check().unwrap(), 20_000);
        assert_eq!(e(0.0, 1.0, 0.3).check().unwrap(), 4);
        assert_eq!(e(0.0, 0.0, 0.1).check().unwrap(), 0);
        assert!(e(0.0, 1.0, 0.0).check().is_err());
        assert!(e(1.0, 0.0, 0.1).check().is_err());
        assert!(e(0.0, f64::NAN, 0.1).check().is_err());
    }
}
