//! A loaded unit ([`Fmu`]: its files, description and library) and a safe instance of it
//! ([`Instance`]): every status worse than fmi2Warning becomes an [`Error::Call`] naming the
//! function, the status and what the unit logged; a warning is logged and the call counts as done.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};

use crate::archive::{Limits, Unpacked};
use crate::binding::{Component, InstantiateArgs, Library, RawState};
use crate::describe::{UnitInfo, VariableType};
use crate::error::{Error, Result};
use crate::log::{LogMessage, LogSink};
use crate::record::EndRequest;
use crate::status::{Status, StatusKind, ValueReference};

/// How many earlier messages an error carries when the unit logged nothing during the failing
/// call itself (an earlier warning often explains a later error).
const CONTEXT_MESSAGES: usize = 10;

struct Loaded {
    info: UnitInfo,
    description: model_description::ModelDescription,
    library: Arc<Library>,
    // Declared last: the files (resources) outlive the library and every instance.
    files: Unpacked,
    /// The unpacked archive `files` lie in, when the unit came out of one (an `.ssp`): it lives
    /// as long as any handle to the unit.
    _container: Option<Arc<Unpacked>>,
}

/// A unit loaded from an `.fmu` file (or an unpacked folder): description read, binary loaded
/// with every FMI 2.0 co-simulation function resolved. Cheap to clone.
#[derive(Clone)]
pub struct Fmu {
    loaded: Arc<Loaded>,
}

impl std::fmt::Debug for Fmu {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Fmu")
            .field("model_identifier", &self.loaded.info.model_identifier)
            .field("source", &self.loaded.files.source())
            .finish()
    }
}

impl Fmu {
    /// Loads `path` (an `.fmu` or an unpacked folder) with default archive limits.
    pub fn load(path: impl AsRef<Path>) -> Result<Self> {
        Self::load_with(path.as_ref(), Limits::default())
    }

    /// Loads `path` with explicit archive limits.
    pub fn load_with(path: &Path, limits: Limits) -> Result<Self> {
        Self::load_from(path, limits, None)
    }

    /// Loads `path`, a unit inside the unpacked archive `container`, which is kept as long as
    /// the unit is.
    pub(crate) fn load_within(path: &Path, container: Arc<Unpacked>) -> Result<Self> {
        Self::load_from(path, Limits::default(), Some(container))
    }

    fn load_from(path: &Path, limits: Limits, container: Option<Arc<Unpacked>>) -> Result<Self> {
        let files = Unpacked::open_with(path, limits)?;
        let description_path = files.root().join("modelDescription.xml");
        // Real descriptions are kilobytes; a huge one is refused before it is read and parsed.
        const MAX_DESCRIPTION_BYTES: u64 = 16 << 20;
        if let Ok(meta) = std::fs::metadata(&description_path)
            && meta.len() > MAX_DESCRIPTION_BYTES
        {
            return Err(Error::ModelDescription {
                path: path.to_owned(),
                message: format!(
                    "the file is {} bytes, more than the limit of {MAX_DESCRIPTION_BYTES}",
                    meta.len()
                ),
            });
        }
        let xml = match std::fs::read(&description_path) {
            Ok(xml) => xml,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                return Err(Error::MissingModelDescription {
                    path: path.to_owned(),
                });
            }
            Err(source) => {
                return Err(Error::Io {
                    path: description_path,
                    source,
                });
            }
        };
        let (info, description) = crate::describe::from_bytes(&xml, path)?;
        let binary = files
            .root()
            .join("binaries")
            .join("linux64")
            .join(format!("{}.so", info.model_identifier));
        if !binary.is_file() {
            return Err(Error::MissingBinary {
                unit: info.model_identifier.clone(),
                path: binary,
            });
        }
        let library = Library::load(&binary, &info.model_identifier)?;
        let version = library.version();
        if version != "2.0" {
            return Err(Error::WrongVersion {
                unit: info.model_identifier.clone(),
                version,
            });
        }
        Ok(Self {
            loaded: Arc::new(Loaded {
                info,
                description,
                library: Arc::new(library),
                files,
                _container: container,
            }),
        })
    }

    /// What the description declares.
    pub fn info(&self) -> &UnitInfo {
        &self.loaded.info
    }

    /// The full model description.
    pub fn model_description(&self) -> &model_description::ModelDescription {
        &self.loaded.description
    }

    /// The co-simulation model identifier.
    pub fn model_identifier(&self) -> &str {
        &self.loaded.info.model_identifier
    }

    /// The `.fmu` file (or folder) this was loaded from.
    pub fn source(&self) -> &Path {
        self.loaded.files.source()
    }

    /// The folder the unit's files are in.
    pub fn root(&self) -> &Path {
        self.loaded.files.root()
    }

    /// `fmi2GetTypesPlatform` of the binary.
    pub fn types_platform(&self) -> String {
        self.loaded.library.types_platform()
    }

    /// The `file:///...` URI of the unit's resources folder, percent-encoded.
    pub fn resource_uri(&self) -> String {
        file_uri(&self.loaded.files.resources())
    }

    /// Instantiates the unit as `instance_name` (`fmi2Instantiate`, co-simulation, not visible).
    pub fn instantiate(&self, instance_name: &str, options: &InstanceOptions) -> Result<Instance> {
        self.instantiate_as(instance_name, options, None)
    }

    /// Instantiates the unit for Model Exchange (`fmi2ModelExchange`): the instance steps by
    /// integrating the unit's states with `substeps` classic RK4 steps per [`Instance::do_step`],
    /// its inputs held over the step ([`crate::me`]). An error when the unit has no
    /// `<ModelExchange>` or its binary lacks the functions.
    pub fn instantiate_model_exchange(
        &self,
        instance_name: &str,
        options: &InstanceOptions,
        substeps: u32,
    ) -> Result<Instance> {
        let nx = self.continuous_state_count()?;
        let nz = self.event_indicator_count();
        self.instantiate_as(
            instance_name,
            options,
            Some(crate::me::Integrator::new(nx, nz, substeps)),
        )
    }

    /// The number of continuous states (its `ModelStructure/Derivatives`), or why the unit
    /// cannot be integrated here.
    pub(crate) fn continuous_state_count(&self) -> Result<usize> {
        let md = self.model_description();
        if md.model_exchange.is_none() {
            return Err(Error::NotModelExchange {
                path: self.source().to_owned(),
                unit: self.model_identifier().to_owned(),
            });
        }
        Ok(md.model_structure.derivatives.len())
    }

    /// The number of event indicators (`numberOfEventIndicators`, 0 when absent).
    fn event_indicator_count(&self) -> usize {
        let n = self.model_description().number_of_event_indicators;
        n.map_or(0, |n| n as usize)
    }

    fn instantiate_as(
        &self,
        instance_name: &str,
        options: &InstanceOptions,
        me: Option<crate::me::Integrator>,
    ) -> Result<Instance> {
        let unit = self.model_identifier().to_owned();
        let sink = Arc::new(Mutex::new(LogSink::new(&unit, options.echo_log)));
        let resources = self.resource_uri();
        let args = InstantiateArgs {
            instance_name,
            guid: &self.loaded.info.guid,
            resource_location: &resources,
            visible: false,
            logging_on: options.debug_logging,
            model_exchange: me.is_some(),
        };
        let logged = lock(&sink).counter();
        match Component::instantiate(self.loaded.library.clone(), &args, sink.clone()) {
            Some(component) => Ok(Instance {
                fmu: self.clone(),
                name: instance_name.to_owned(),
                component: Some(component),
                phase: Phase::Instantiated,
                logged,
                me: me.map(Box::new),
                ended: None,
            }),
            None => Err(Error::Instantiate {
                unit,
                instance: instance_name.to_owned(),
                messages: lock(&sink).messages(),
            }),
        }
    }
}

/// Options of [`Fmu::instantiate`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct InstanceOptions {
    /// `loggingOn` of `fmi2Instantiate`: debug logging in every category.
    pub debug_logging: bool,
    /// Print every message to stderr as it arrives (they are kept either way).
    pub echo_log: bool,
}

impl Default for InstanceOptions {
    fn default() -> Self {
        Self {
            debug_logging: false,
            echo_log: true,
        }
    }
}

/// Percent-encodes an absolute path into a `file:///` URI (RFC 3986 unreserved characters and
/// `/` are kept).
pub fn file_uri(path: &Path) -> String {
    let mut uri = String::from("file://");
    let text = path.to_string_lossy();
    if !text.starts_with('/') {
        uri.push('/');
    }
    for byte in text.as_bytes() {
        match byte {
            b'A'..=b'Z' | b'a'..=b'z' | b'0'..=b'9' | b'-' | b'.' | b'_' | b'~' | b'/' => {
                uri.push(*byte as char)
            }
            other => uri.push_str(&format!("%{other:02X}")),
        }
    }
    uri
}

fn lock(sink: &Mutex<LogSink>) -> std::sync::MutexGuard<'_, LogSink> {
    sink.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// Where an instance is in the FMI 2.0 co-simulation life cycle, as far as the master knows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    Instantiated,
    InitializationMode,
    StepComplete,
    Terminated,
    /// The unit answered fmi2Error (or fmi2Discard on a step).
    Error,
    /// The unit discarded a step to end the simulation: fmi2Terminate is still due.
    Ended,
    /// The unit answered fmi2Fatal: no further call is allowed, not even fmi2FreeInstance.
    Fatal,
}

/// A value of any FMI 2.0 base type.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    Real(f64),
    Integer(i32),
    Boolean(bool),
    String(String),
}

impl std::fmt::Display for Value {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Real(v) => write!(f, "{v}"),
            Self::Integer(v) => write!(f, "{v}"),
            Self::Boolean(v) => write!(f, "{v}"),
            Self::String(v) => f.write_str(v),
        }
    }
}

/// Parses `text` as a value of type `ty`: reals as decimal or `INF`/`NaN`, booleans as
/// `true`/`false`/`1`/`0`, enumerations by item name or by item value.
pub fn parse_value(ty: &VariableType, text: &str) -> std::result::Result<Value, String> {
    let trimmed = text.trim();
    match ty {
        VariableType::Real => match trimmed {
            "INF" | "+INF" => Ok(Value::Real(f64::INFINITY)),
            "-INF" => Ok(Value::Real(f64::NEG_INFINITY)),
            _ => trimmed
                .parse::<f64>()
                .map(Value::Real)
                .map_err(|_| "not a real number".to_owned()),
        },
        VariableType::Integer => trimmed
            .parse::<i32>()
            .map(Value::Integer)
            .map_err(|_| "not a 32-bit integer".to_owned()),
        VariableType::Boolean => match trimmed {
            "true" | "1" => Ok(Value::Boolean(true)),
            "false" | "0" => Ok(Value::Boolean(false)),
            _ => Err("not a boolean (true, false, 1 or 0)".to_owned()),
        },
        VariableType::String => Ok(Value::String(text.to_owned())),
        VariableType::Enumeration(enumeration) => {
            if let Some(value) = enumeration.value_of(trimmed) {
                return Ok(Value::Integer(value));
            }
            let items = &enumeration.items;
            match trimmed.parse::<i32>() {
                Ok(number) if items.iter().any(|(_, v)| *v == number) => Ok(Value::Integer(number)),
                _ => {
                    let allowed: Vec<String> =
                        items.iter().map(|(n, v)| format!("{n} ({v})")).collect();
                    Err(format!(
                        "not an item of the enumeration: {}",
                        allowed.join(", ")
                    ))
                }
            }
        }
    }
}

/// An FMU state taken with [`Instance::get_state`]; it can only be used with (and is freed by)
/// the instance that produced it.
#[derive(Debug)]
pub struct FmuState {
    raw: RawState,
}

/// One instance of a unit. Freed (after fmi2Terminate when it was stepping) on drop.
pub struct Instance {
    fmu: Fmu,
    name: String,
    // `Option` only so that Drop can hand it to `abandon` after fmi2Fatal.
    component: Option<Component>,
    phase: Phase,
    /// The message count of the component's log sink ([`LogSink::counter`]): the mark taken
    /// before each call, without locking the sink.
    logged: Arc<AtomicU64>,
    /// A Model Exchange instance's integrator (taken out while it steps).
    me: Option<Box<crate::me::Integrator>>,
    /// The unit asked to end the simulation: where, and whether its last step completed.
    ended: Option<(f64, bool)>,
}

impl std::fmt::Debug for Instance {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Instance")
            .field("unit", &self.fmu.model_identifier())
            .field("name", &self.name)
            .field("phase", &self.phase)
            .finish()
    }
}

impl Instance {
    /// The instance name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The unit.
    pub fn fmu(&self) -> &Fmu {
        &self.fmu
    }

    /// Where the instance is in its life cycle.
    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// Every message the unit logged for this instance (the most recent ones).
    pub fn messages(&self) -> Vec<LogMessage> {
        lock(self.component().sink()).messages()
    }

    fn component(&self) -> &Component {
        self.component
            .as_ref()
            .expect("the component lives until drop")
    }

    /// Runs one FMI call, turning a status worse than fmi2Warning into an error with the unit's
    /// messages. Inlined into each wrapper: the call itself is a few instructions; refusing it
    /// and wording an error are out of line.
    #[inline]
    fn call<T>(
        &mut self,
        function: &'static str,
        run: impl FnOnce(&mut Component) -> (Status, T),
    ) -> Result<T> {
        if self.phase == Phase::Fatal {
            return Err(self.after_fatal(function));
        }
        let component = self
            .component
            .as_mut()
            .expect("the component lives until drop");
        let mark = self.logged.load(Ordering::Acquire);
        let (status, value) = run(component);
        // fmi2Warning means the call did its work: the unit's message has reached the log sink
        // (and stderr when echoing); the run goes on.
        if status.is_success() {
            return Ok(value);
        }
        Err(self.failed(function, status, mark))
    }

    /// The refusal of any call after fmi2Fatal.
    #[cold]
    #[inline(never)]
    fn after_fatal(&self, function: &'static str) -> Error {
        Error::IllegalCall {
            unit: self.fmu.model_identifier().to_owned(),
            instance: self.name.clone(),
            function,
            after: "fmi2Fatal",
        }
    }

    /// The error of call `function` that answered `status` (worse than fmi2Warning), with the
    /// messages logged since `mark` (or the latest ones when it logged none); moves the phase to
    /// Error or Fatal as the status says.
    #[cold]
    #[inline(never)]
    fn failed(&mut self, function: &'static str, status: Status, mark: u64) -> Error {
        let sink = lock(self.component().sink());
        let mut messages = sink.since(mark);
        if messages.is_empty() {
            let all = sink.messages();
            messages = all[all.len().saturating_sub(CONTEXT_MESSAGES)..].to_vec();
        }
        drop(sink);
        self.phase = match status {
            Status::Fatal | Status::Invalid(_) => Phase::Fatal,
            Status::Error | Status::Discard => Phase::Error,
            _ => self.phase,
        };
        Error::Call {
            unit: self.fmu.model_identifier().to_owned(),
            instance: self.name.clone(),
            function,
            status,
            messages,
        }
    }

    #[inline]
    fn status_only(
        &mut self,
        function: &'static str,
        run: impl FnOnce(&mut Component) -> Status,
    ) -> Result<()> {
        self.call(function, |c| (run(c), ()))
    }

    /// `fmi2SetDebugLogging`; empty `categories` means every category.
    pub fn set_debug_logging(&mut self, on: bool, categories: &[&str]) -> Result<()> {
        self.status_only("fmi2SetDebugLogging", |c| {
            c.set_debug_logging(on, categories)
        })
    }

    /// `fmi2SetupExperiment`: times in seconds.
    pub fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start_time: f64,
        stop_time: Option<f64>,
    ) -> Result<()> {
        if let Some(rk) = self.me.as_mut() {
            rk.start_time = start_time;
        }
        self.status_only("fmi2SetupExperiment", |c| {
            c.setup_experiment(tolerance, start_time, stop_time)
        })
    }

    /// `fmi2EnterInitializationMode`.
    pub fn enter_initialization_mode(&mut self) -> Result<()> {
        self.status_only("fmi2EnterInitializationMode", |c| {
            c.enter_initialization_mode()
        })?;
        self.phase = Phase::InitializationMode;
        Ok(())
    }

    /// `fmi2ExitInitializationMode`.
    pub fn exit_initialization_mode(&mut self) -> Result<()> {
        self.status_only("fmi2ExitInitializationMode", |c| {
            c.exit_initialization_mode()
        })?;
        self.phase = Phase::StepComplete;
        if let Some(mut rk) = self.me.take() {
            let result = rk.after_initialization(self);
            self.me = Some(rk);
            result?;
        }
        Ok(())
    }

    /// `fmi2DoStep` from `current_time` over `step` seconds. A unit that discards the step
    /// may be ending the simulation (FMI 2.0 section 4.2.3): [`Instance::step_refused`] tells.
    #[inline]
    pub fn do_step(&mut self, current_time: f64, step: f64) -> Result<()> {
        if let Some(mut rk) = self.me.take() {
            let result = rk.step(self, current_time, step);
            self.me = Some(rk);
            return result;
        }
        self.status_only("fmi2DoStep", |c| c.do_step(current_time, step, true))
    }

    /// A refused [`Instance::do_step`]: `Ok` when the unit discarded the step to end the
    /// simulation (then [`Instance::end_request`] says so), else the error.
    #[cold]
    #[inline(never)]
    pub fn step_refused(&mut self, error: Error) -> Result<()> {
        let discarded = matches!(
            error,
            Error::Call {
                status: Status::Discard,
                ..
            }
        );
        // Asked in the state the discard left (fmi2Discard made the phase Error).
        if discarded && self.terminated_status().unwrap_or(false) {
            let time = self.last_successful_time()?;
            self.ended = Some((time, false));
            self.phase = Phase::Ended;
            return Ok(());
        }
        Err(error)
    }

    /// Whether the unit asked to end the simulation (the per-step test: no allocation).
    #[inline]
    pub fn has_ended(&self) -> bool {
        self.ended.is_some()
    }

    /// Whether the unit ended the simulation by discarding its last step (co-simulation).
    pub fn discarded_to_end(&self) -> bool {
        self.ended.is_some_and(|(_, completed)| !completed)
    }

    /// The unit's request to end the simulation, once it made one.
    pub fn end_request(&self) -> Option<EndRequest> {
        self.ended.map(|(time, step_completed)| EndRequest {
            unit: self.fmu.model_identifier().to_owned(),
            instance: self.name.clone(),
            time,
            step_completed,
        })
    }

    /// `fmi2Terminate`.
    pub fn terminate(&mut self) -> Result<()> {
        self.status_only("fmi2Terminate", |c| c.terminate())?;
        self.phase = Phase::Terminated;
        Ok(())
    }

    /// `fmi2Reset`: back to Instantiated with the start values.
    pub fn reset(&mut self) -> Result<()> {
        self.status_only("fmi2Reset", |c| c.reset())?;
        self.phase = Phase::Instantiated;
        Ok(())
    }

    /// `fmi2GetReal`.
    pub fn get_real(&mut self, vrs: &[ValueReference]) -> Result<Vec<f64>> {
        let mut values = vec![0.0; vrs.len()];
        self.get_real_into(vrs, &mut values)?;
        Ok(values)
    }

    /// `fmi2GetReal` into `values` (one per reference): allocates nothing.
    #[inline]
    pub fn get_real_into(&mut self, vrs: &[ValueReference], values: &mut [f64]) -> Result<()> {
        self.status_only("fmi2GetReal", |c| c.get_real(vrs, values))
    }

    /// `fmi2GetInteger`.
    pub fn get_integer(&mut self, vrs: &[ValueReference]) -> Result<Vec<i32>> {
        let mut values = vec![0; vrs.len()];
        self.get_integer_into(vrs, &mut values)?;
        Ok(values)
    }

    /// `fmi2GetInteger` into `values` (one per reference): allocates nothing.
    #[inline]
    pub fn get_integer_into(&mut self, vrs: &[ValueReference], values: &mut [i32]) -> Result<()> {
        self.status_only("fmi2GetInteger", |c| c.get_integer(vrs, values))
    }

    /// `fmi2GetBoolean`.
    pub fn get_boolean(&mut self, vrs: &[ValueReference]) -> Result<Vec<bool>> {
        let mut values = vec![false; vrs.len()];
        self.get_boolean_into(vrs, &mut values)?;
        Ok(values)
    }

    /// `fmi2GetBoolean` into `values` (one per reference).
    pub fn get_boolean_into(&mut self, vrs: &[ValueReference], values: &mut [bool]) -> Result<()> {
        self.status_only("fmi2GetBoolean", |c| c.get_boolean(vrs, values))
    }

    /// `fmi2GetString`.
    pub fn get_string(&mut self, vrs: &[ValueReference]) -> Result<Vec<String>> {
        self.call("fmi2GetString", |c| c.get_string(vrs))
    }

    /// `fmi2SetReal`.
    #[inline]
    pub fn set_real(&mut self, vrs: &[ValueReference], values: &[f64]) -> Result<()> {
        self.status_only("fmi2SetReal", |c| c.set_real(vrs, values))
    }

    /// `fmi2SetInteger`.
    #[inline]
    pub fn set_integer(&mut self, vrs: &[ValueReference], values: &[i32]) -> Result<()> {
        self.status_only("fmi2SetInteger", |c| c.set_integer(vrs, values))
    }

    /// `fmi2SetBoolean`.
    pub fn set_boolean(&mut self, vrs: &[ValueReference], values: &[bool]) -> Result<()> {
        self.status_only("fmi2SetBoolean", |c| c.set_boolean(vrs, values))
    }

    /// `fmi2SetString`.
    pub fn set_string(&mut self, vrs: &[ValueReference], values: &[&str]) -> Result<()> {
        let unit = self.fmu.model_identifier().to_owned();
        let mut nul = false;
        let result = self.status_only("fmi2SetString", |c| {
            c.set_string(vrs, values).unwrap_or_else(|| {
                nul = true;
                Status::Ok
            })
        });
        if nul {
            return Err(Error::NulInString {
                unit,
                name: format!("value reference(s) {vrs:?}"),
            });
        }
        result
    }

    fn lookup(&self, name: &str) -> Result<(ValueReference, VariableType)> {
        let info = self.fmu.info();
        let variable = info.variable(name).ok_or_else(|| Error::UnknownVariable {
            unit: info.model_identifier.clone(),
            name: name.to_owned(),
        })?;
        Ok((variable.value_reference, variable.ty.clone()))
    }

    /// Sets the variable named `name` from text, parsed per its declared type (enumerations by
    /// item name or number).
    pub fn set_from_str(&mut self, name: &str, text: &str) -> Result<()> {
        let (_, ty) = self.lookup(name)?;
        let value = parse_value(&ty, text).map_err(|reason| Error::BadValue {
            unit: self.fmu.model_identifier().to_owned(),
            name: name.to_owned(),
            value: text.to_owned(),
            reason,
        })?;
        self.set_value(name, &value)
    }

    /// Sets the variable named `name`; the value's type must match the variable's (an integer
    /// for an enumeration).
    pub fn set_value(&mut self, name: &str, value: &Value) -> Result<()> {
        let (vr, ty) = self.lookup(name)?;
        let wrong = |expected| Error::WrongType {
            unit: self.fmu.model_identifier().to_owned(),
            name: name.to_owned(),
            actual: ty.name(),
            expected,
        };
        match (&ty, value) {
            (VariableType::Real, Value::Real(v)) => self.set_real(&[vr], &[*v]),
            (VariableType::Integer | VariableType::Enumeration(_), Value::Integer(v)) => {
                self.set_integer(&[vr], &[*v])
            }
            (VariableType::Boolean, Value::Boolean(v)) => self.set_boolean(&[vr], &[*v]),
            (VariableType::String, Value::String(v)) => self.set_string(&[vr], &[v]),
            (_, Value::Real(_)) => Err(wrong("Real")),
            (_, Value::Integer(_)) => Err(wrong("Integer")),
            (_, Value::Boolean(_)) => Err(wrong("Boolean")),
            (_, Value::String(_)) => Err(wrong("String")),
        }
    }

    /// Reads the variable named `name`.
    pub fn get_value(&mut self, name: &str) -> Result<Value> {
        let (vr, ty) = self.lookup(name)?;
        Ok(match ty {
            VariableType::Real => Value::Real(self.get_real(&[vr])?[0]),
            VariableType::Integer | VariableType::Enumeration(_) => {
                Value::Integer(self.get_integer(&[vr])?[0])
            }
            VariableType::Boolean => Value::Boolean(self.get_boolean(&[vr])?[0]),
            VariableType::String => Value::String(self.get_string(&[vr])?.remove(0)),
        })
    }

    /// `fmi2GetBooleanStatus(fmi2Terminated)`: whether the unit wants the simulation to end.
    pub fn terminated_status(&mut self) -> Result<bool> {
        self.call("fmi2GetBooleanStatus", |c| {
            c.get_boolean_status(StatusKind::Terminated)
        })
    }

    /// `fmi2GetRealStatus(fmi2LastSuccessfulTime)`, seconds.
    pub fn last_successful_time(&mut self) -> Result<f64> {
        self.call("fmi2GetRealStatus", |c| {
            c.get_real_status(StatusKind::LastSuccessfulTime)
        })
    }

    /// `fmi2GetDirectionalDerivative`: the change of `unknowns` for a change `d_known` of
    /// `knowns`.
    pub fn directional_derivative(
        &mut self,
        unknowns: &[ValueReference],
        knowns: &[ValueReference],
        d_known: &[f64],
    ) -> Result<Vec<f64>> {
        self.call("fmi2GetDirectionalDerivative", |c| {
            let mut out = vec![0.0; unknowns.len()];
            (
                c.get_directional_derivative(unknowns, knowns, d_known, &mut out),
                out,
            )
        })
    }

    /// `fmi2GetFMUstate` into a new state.
    pub fn get_state(&mut self) -> Result<FmuState> {
        let raw = self.call("fmi2GetFMUstate", |c| c.get_fmu_state())?;
        raw.map(|raw| FmuState { raw })
            .ok_or_else(|| self.null_state("fmi2GetFMUstate"))
    }

    fn null_state(&self, function: &'static str) -> Error {
        Error::Call {
            unit: self.fmu.model_identifier().to_owned(),
            instance: self.name.clone(),
            function,
            status: Status::Ok,
            messages: vec![LogMessage {
                instance: self.name.clone(),
                status: Status::Error,
                category: "master".into(),
                text: "answered success (fmi2OK or fmi2Warning) but returned a NULL FMU state"
                    .into(),
            }],
        }
    }

    fn check_owner(&self, state: &FmuState) -> Result<()> {
        if self.component().owns(&state.raw) {
            Ok(())
        } else {
            Err(Error::ForeignState {
                unit: self.fmu.model_identifier().to_owned(),
                instance: self.name.clone(),
            })
        }
    }

    /// `fmi2GetFMUstate` into an existing state.
    pub fn update_state(&mut self, state: &mut FmuState) -> Result<()> {
        self.check_owner(state)?;
        self.status_only("fmi2GetFMUstate", |c| c.update_fmu_state(&mut state.raw))
    }

    /// `fmi2SetFMUstate`: restores the instance to `state`.
    pub fn set_state(&mut self, state: &FmuState) -> Result<()> {
        self.check_owner(state)?;
        self.status_only("fmi2SetFMUstate", |c| c.set_fmu_state(&state.raw))
    }

    /// `fmi2FreeFMUstate`.
    pub fn free_state(&mut self, state: FmuState) -> Result<()> {
        self.check_owner(&state)?;
        self.status_only("fmi2FreeFMUstate", |c| c.free_fmu_state(state.raw))
    }

    /// `fmi2SerializedFMUstateSize` + `fmi2SerializeFMUstate`.
    pub fn serialize_state(&mut self, state: &FmuState) -> Result<Vec<u8>> {
        self.check_owner(state)?;
        let mut failed_in = "fmi2SerializeFMUstate";
        let result = self.call("fmi2SerializeFMUstate", |c| {
            let (status, function, bytes) = c.serialize_fmu_state(&state.raw);
            failed_in = function;
            (status, bytes)
        });
        result.map_err(|mut e| {
            if let Error::Call { function, .. } = &mut e {
                *function = failed_in;
            }
            e
        })
    }

    /// `fmi2DeSerializeFMUstate` into a new state.
    pub fn deserialize_state(&mut self, bytes: &[u8]) -> Result<FmuState> {
        let raw = self.call("fmi2DeSerializeFMUstate", |c| {
            c.deserialize_fmu_state(bytes)
        })?;
        raw.map(|raw| FmuState { raw })
            .ok_or_else(|| self.null_state("fmi2DeSerializeFMUstate"))
    }

    /// The path of the unit's file, for messages.
    pub fn source(&self) -> PathBuf {
        self.fmu.source().to_owned()
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        let Some(mut component) = self.component.take() else {
            return;
        };
        match self.phase {
            Phase::Fatal => component.abandon(),
            Phase::StepComplete | Phase::Ended => {
                // Terminate before freeing, as the life cycle wants; the status no longer matters.
                let _ = component.terminate();
                component.free();
            }
            _ => component.free(),
        }
    }
}

/// The Model Exchange calls of [`crate::me`]'s integrator, through the FMI 2.0 functions.
impl crate::me::Unit for Instance {
    #[inline]
    fn set_time(&mut self, time: f64) -> Result<()> {
        self.status_only("fmi2SetTime", |c| c.set_time(time))
    }

    #[inline]
    fn set_continuous_states(&mut self, x: &[f64]) -> Result<()> {
        self.status_only("fmi2SetContinuousStates", |c| c.set_continuous_states(x))
    }

    #[inline]
    fn get_derivatives(&mut self, dx: &mut [f64]) -> Result<()> {
        self.status_only("fmi2GetDerivatives", |c| c.get_derivatives(dx))
    }

    fn get_event_indicators(&mut self, z: &mut [f64]) -> Result<()> {
        self.status_only("fmi2GetEventIndicators", |c| c.get_event_indicators(z))
    }

    fn get_continuous_states(&mut self, x: &mut [f64]) -> Result<()> {
        self.status_only("fmi2GetContinuousStates", |c| c.get_continuous_states(x))
    }

    fn enter_event_mode(&mut self) -> Result<()> {
        self.status_only("fmi2EnterEventMode", |c| c.enter_event_mode())
    }

    fn update_discrete_states(&mut self) -> Result<crate::me::EventUpdate> {
        let info = self.call("fmi2NewDiscreteStates", |c| c.new_discrete_states())?;
        Ok(crate::me::EventUpdate {
            new_discrete_states_needed: info.new_discrete_states_needed != 0,
            terminate_simulation: info.terminate_simulation != 0,
            next_event_time: (info.next_event_time_defined != 0).then_some(info.next_event_time),
        })
    }

    fn enter_continuous_time_mode(&mut self) -> Result<()> {
        self.status_only("fmi2EnterContinuousTimeMode", |c| {
            c.enter_continuous_time_mode()
        })
    }

    fn completed_integrator_step(&mut self) -> Result<(bool, bool)> {
        self.call("fmi2CompletedIntegratorStep", |c| {
            let (status, enter, stop) = c.completed_integrator_step(true);
            (status, (enter, stop))
        })
    }

    fn ended_at(&mut self, time: f64) {
        self.ended = Some((time, true));
    }

    fn unsettled(&self, when: String, iterations: u32) -> Error {
        Error::EventIterationUnsettled {
            unit: self.fmu.model_identifier().to_owned(),
            instance: self.name.clone(),
            when,
            iterations,
        }
    }
}
