//! One FMU instance and the logic of every call, in safe Rust over slices, for both FMI
//! versions. The C boundary (pointers, panics) is [`crate::abi`] and the version's ABI layer.

use crate::access::{Access, may_set_in};
use crate::envelope;
use crate::logging::{self, Logger};
use crate::model::{Causality, CoSimModel, Place, StepOutcome, Value, Variability, Variable};
use crate::state::{Func, State, Version};
use crate::status::{Status, Vr};
use crate::table::{self, Table};
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::ffi::CString;
use std::path::PathBuf;

/// Marks a live instance (first field of the `repr(C)` struct), one mark per FMI version the
/// instance was made through ("FMI2RST1", "FMI3RST1"): the test of a live handle also tells
/// whether the call came through the instance's own version.
#[inline]
pub(crate) const fn magic(version: Version) -> u64 {
    match version {
        Version::Fmi2 => 0x464d_4932_5253_5431,
        Version::Fmi3 => 0x464d_4933_5253_5431,
    }
}

/// Relative tolerance on the communication point: `|t - t_prev| <= TIME_TOLERANCE *
/// max(1, |t_prev|)`.
pub const TIME_TOLERANCE: f64 = 1e-9;

/// Why a call failed: an Status::Error with its message, or the instance is already Fatal (the
/// message was logged already). The message is boxed, so that a call's result ([`Res`]) is
/// two words the hot paths keep in registers (a refusal pays for the box).
#[derive(Debug)]
pub(crate) enum Fail {
    // A thin pointer (a `Box<str>` is two words): `Res` stays two words.
    #[allow(clippy::box_collection)]
    Error(Box<String>),
    Fatal,
}

impl From<String> for Fail {
    #[cold]
    fn from(s: String) -> Self {
        Fail::Error(Box::new(s))
    }
}

impl From<&str> for Fail {
    #[cold]
    fn from(s: &str) -> Self {
        Fail::Error(Box::new(s.to_string()))
    }
}

pub(crate) type Res = Result<Status, Fail>;

/// Why the arguments of a doStep are refused ([`Instance::check_step`]).
#[derive(Clone, Copy, Debug)]
enum BadStep {
    Time,
    Size,
    NotAtEnd,
    PastStop(f64),
}

use crate::access::Kind;

/// The run settings of fmi2SetupExperiment.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub(crate) struct Experiment {
    pub start_time: f64,
    pub stop_time: Option<f64>,
    pub tolerance: Option<f64>,
}

impl Default for Experiment {
    fn default() -> Self {
        Self {
            start_time: 0.0,
            stop_time: None,
            tolerance: None,
        }
    }
}

/// Everything an FMU state holds, and what a serialized state carries.
#[derive(Clone, Serialize, Deserialize)]
pub(crate) struct SnapshotData<T> {
    pub model: T,
    pub time: f64,
    pub experiment: Experiment,
    pub state: u8,
    pub dirty: bool,
    pub last_step_discarded: bool,
}

/// An FMU state handed to the master (as the address of the box).
pub(crate) struct Snapshot<T> {
    pub data: SnapshotData<T>,
    /// The envelope, made on the first size/serialize request.
    pub serialized: Option<Vec<u8>>,
}

#[repr(C)]
pub struct Instance<T: CoSimModel> {
    pub(crate) magic: u64,
    pub(crate) table: &'static Table<T>,
    pub(crate) model: T,
    /// The state-machine state: read with [`Self::state`], written only by [`Self::set_state`],
    /// which keeps `gate` with it.
    current: State,
    /// The bit of the current state in the instance's interface ([`State::gate_bit`]) while
    /// logCalls is off and the state is not Fatal, else 0: a call allowed there needs neither
    /// the trace nor the state and interface checks ([`Self::opens`]); any other goes through
    /// them.
    gate: u32,
    pub(crate) name: String,
    pub(crate) logger: Logger,
    pub(crate) resources: Option<PathBuf>,
    pub(crate) experiment: Experiment,
    /// Current time = last successful communication point.
    pub(crate) time: f64,
    /// The outputs may be stale: an input, parameter or state changed (a set, a completed step)
    /// since the last `calculate`; the next read or step calculates first. A restored FMU state
    /// brings its own flag.
    pub(crate) dirty: bool,
    pub(crate) last_step_discarded: bool,
    /// What fmi2GetString returned last; valid until the next fmi2GetString.
    pub(crate) strings: Vec<CString>,
    /// Live FMU states, by the address handed out.
    pub(crate) snapshots: HashMap<usize, Box<Snapshot<T>>>,
    pub(crate) last_error: Option<String>,
    /// Whether the instance was made for Model Exchange (the logic is in `instance_me`):
    /// written only by [`Self::set_model_exchange`], which keeps `gate` with it.
    for_model_exchange: bool,
    /// The FMI version the instance was made through (its functions' names, its rules).
    pub(crate) version: Version,
    /// FMI 3.0: the element values an array get or set expands to, kept so that a call
    /// allocates nothing once the buffers have grown.
    pub(crate) scratch: crate::arrays::Scratch,
}

impl<T: CoSimModel> Instance<T> {
    pub(crate) fn new(
        name: &str,
        logger: Logger,
        resources: Option<PathBuf>,
        model: T,
        version: Version,
    ) -> Self {
        let mut inst = Self {
            magic: magic(version),
            table: table::table::<T>(),
            model,
            current: State::Instantiated,
            gate: 0,
            name: name.to_string(),
            logger,
            resources,
            experiment: Experiment::default(),
            time: 0.0,
            dirty: true,
            last_step_discarded: false,
            strings: Vec::new(),
            snapshots: HashMap::new(),
            last_error: None,
            for_model_exchange: false,
            version,
            scratch: Default::default(),
        };
        inst.refresh_gate();
        inst
    }

    #[inline]
    pub fn state(&self) -> State {
        self.current
    }

    /// Moves to `state`, and keeps [`Self::opens`] in step with it.
    #[inline]
    pub(crate) fn set_state(&mut self, state: State) {
        self.current = state;
        self.refresh_gate();
    }

    /// The gate of the current state and call logging (see the field).
    #[inline]
    fn refresh_gate(&mut self) {
        self.gate = if self.logger.calls_enabled() || self.current == State::Fatal {
            0
        } else {
            self.current.gate_bit(self.for_model_exchange)
        };
    }

    /// Makes the instance one for Model Exchange (when its model has it) or for co-simulation.
    pub(crate) fn set_model_exchange(&mut self, model_exchange: bool) {
        self.for_model_exchange = model_exchange && T::MODEL_EXCHANGE.is_some();
        self.refresh_gate();
    }

    /// Whether a call of `func` may go straight to its body: allowed in the current state and
    /// the instance's interface, with logCalls off (one bit test). `false` says nothing: the
    /// call then takes [`Self::trace`], [`Self::check_state`] and [`Self::check_interface`].
    #[inline]
    pub(crate) fn opens(&self, func: Func) -> bool {
        func.allowed_by_interface() & self.gate != 0
    }

    /// Whether the instance was made for Model Exchange.
    #[inline]
    pub(crate) fn model_exchange(&self) -> bool {
        self.for_model_exchange
    }

    pub fn last_error(&self) -> Option<&str> {
        self.last_error.as_deref()
    }

    pub fn model(&self) -> &T {
        &self.model
    }

    // ---- logging and state checks ----

    pub(crate) fn log(&self, status: Status, category: &str, msg: &str) {
        self.logger.log(status, category, msg);
    }

    /// Logs the call under logCalls when that is on; when it is off (the usual case) this is
    /// one load and the arguments are never formatted.
    #[inline]
    pub(crate) fn trace(&self, func: Func, args: impl FnOnce() -> String) {
        if self.logger.calls_enabled() {
            self.trace_with(func, args);
        }
    }

    /// The traced call (out of line with its arguments' formatting: the hot path only tests
    /// the flag).
    #[cold]
    #[inline(never)]
    fn trace_with(&self, func: Func, args: impl FnOnce() -> String) {
        self.trace_call(func, args());
    }

    #[cold]
    #[inline(never)]
    fn trace_call(&self, func: Func, args: String) {
        self.logger.emit(
            Status::Ok,
            logging::LOG_CALLS,
            &format!("{}({})", func.name(self.version), args),
        );
    }

    /// Whether `func` may be called now, the refusal out of line. Only calls [`Self::opens`]
    /// does not let through come here (the usual call never does).
    #[inline]
    pub(crate) fn check_state(&self, func: Func) -> Result<(), Fail> {
        if self.allows(func) {
            return Ok(());
        }
        self.state_refusal(func)
    }

    /// Whether `func` may be called in the current state.
    #[inline]
    fn allows(&self, func: Func) -> bool {
        // Fatal is a state of the table's, but only the functions whose states include it
        // (those a Fatal instance still answers) need the second test.
        func.is_allowed_in(self.state())
            && (func.allowed() & State::Fatal.bit() == 0 || self.state() != State::Fatal)
    }

    #[cold]
    #[inline(never)]
    fn state_refusal(&self, func: Func) -> Result<(), Fail> {
        if self.state() == State::Fatal {
            self.logger.emit(
                Status::Fatal,
                logging::LOG_STATUS_FATAL,
                &format!(
                    "{}: the instance is in state Fatal after an earlier fatal error; \
                     only {} is possible",
                    func.name(self.version),
                    Func::FreeInstance.name(self.version)
                ),
            );
            return Err(Fail::Fatal);
        }
        if !func.is_allowed_in(self.state()) {
            return Err(format!("illegal call sequence (state {})", self.state()).into());
        }
        Ok(())
    }

    /// An Status::Error answer: log, remember, move to Error.
    pub(crate) fn fail(&mut self, func: Func, msg: &str) {
        let full = format!("{}: {}", func.name(self.version), msg);
        self.logger
            .emit(Status::Error, logging::LOG_STATUS_ERROR, &full);
        self.last_error = Some(full);
        if self.state() != State::Fatal {
            self.set_state(State::Error);
        }
    }

    /// A caught panic: log, remember, move to Fatal for good.
    pub(crate) fn fatal(&mut self, func: Func, msg: &str) {
        let full = format!(
            "{}: internal error (panic): {}",
            func.name(self.version),
            msg
        );
        self.logger
            .emit(Status::Fatal, logging::LOG_STATUS_FATAL, &full);
        self.last_error = Some(full);
        self.set_state(State::Fatal);
    }

    pub(crate) fn discard(&self, func: Func, msg: &str) -> Res {
        self.log(
            Status::Discard,
            logging::LOG_STATUS_DISCARD,
            &format!("{}: {}", func.name(self.version), msg),
        );
        Ok(Status::Discard)
    }

    fn event(&self, msg: impl FnOnce() -> String) {
        if self.logger.is_enabled(logging::LOG_EVENTS) {
            self.logger.emit(Status::Ok, logging::LOG_EVENTS, &msg());
        }
    }

    // ---- life cycle ----

    pub(crate) fn set_debug_logging(&mut self, on: bool, categories: &[&str]) -> Res {
        let set = self.logger.set_debug_logging(on, categories);
        // logCalls may have changed, even on a refusal.
        self.refresh_gate();
        set?;
        Ok(Status::Ok)
    }

    pub(crate) fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> Res {
        if !start.is_finite() {
            return Err(format!("startTime {start} is not finite").into());
        }
        if let Some(stop) = stop
            && (!(stop.is_finite() || stop == f64::INFINITY) || stop < start)
        {
            return Err(format!("stopTime {stop} is not a time after startTime {start}").into());
        }
        if let Some(tol) = tolerance
            && !(tol.is_finite() && tol > 0.0)
        {
            return Err(format!("tolerance {tol} is not a positive number").into());
        }
        self.experiment = Experiment {
            start_time: start,
            stop_time: stop,
            tolerance,
        };
        self.time = start;
        self.me_set_model_time(start);
        Ok(Status::Ok)
    }

    pub(crate) fn enter_initialization_mode(&mut self) -> Res {
        self.set_state(State::InitializationMode);
        self.event(|| "entered initialization mode".into());
        Ok(Status::Ok)
    }

    pub(crate) fn exit_initialization_mode(&mut self) -> Res {
        let start = self.experiment.start_time;
        self.model.exit_initialization(start)?;
        self.time = start;
        self.dirty = true;
        self.calculate_if_dirty();
        self.last_step_discarded = false;
        let state = if self.model_exchange() {
            self.me_set_model_time(start);
            State::EventMode
        } else {
            State::StepComplete
        };
        self.set_state(state);
        self.event(|| format!("initialized at t = {start}"));
        Ok(Status::Ok)
    }

    pub(crate) fn terminate(&mut self) -> Res {
        self.set_state(State::Terminated);
        self.event(|| format!("terminated at t = {}", self.time));
        Ok(Status::Ok)
    }

    pub(crate) fn reset(&mut self) -> Res {
        self.model = T::new(self.resources.as_deref());
        self.experiment = Experiment::default();
        self.time = 0.0;
        self.dirty = true;
        self.last_step_discarded = false;
        self.strings.clear();
        self.set_state(State::Instantiated);
        self.event(|| "reset to the start values".into());
        Ok(Status::Ok)
    }

    pub(crate) fn calculate_if_dirty(&mut self) {
        if self.dirty {
            self.model.calculate(self.time);
            self.dirty = false;
        }
    }

    /// Model Exchange: the time the model's equations are evaluated at (a co-simulation
    /// instance's model sees it too, so its derivative rows read at the start time).
    fn me_set_model_time(&mut self, t: f64) {
        if let Some(me) = T::MODEL_EXCHANGE {
            (me.set_time)(&mut self.model, t);
            self.dirty = true;
        }
    }

    /// A restored state must be one this instance's interface reaches.
    fn me_check_restorable(&self, s: State) -> Result<(), String> {
        if (self.model_exchange() && s.is_co_simulation_only())
            || (!self.model_exchange() && s.is_model_exchange_only())
        {
            return Err(format!(
                "serialized state holds state {s}, which an instance of the other interface \
                 (Co-Simulation / Model Exchange) reaches, not this one"
            ));
        }
        Ok(())
    }

    // ---- get / set ----

    /// The row of `vr` when it exists and is of `kind`: the hot path, no formatting.
    #[inline]
    fn row(&self, vr: Vr, kind: Kind) -> Option<&'static Variable<T>> {
        let table: &'static Table<T> = self.table;
        table
            .variable(vr as usize)
            .filter(|var| Kind::of(&var.var_type) == kind)
    }

    #[inline]
    fn lookup(&self, vr: Vr, kind: Kind) -> Result<&'static Variable<T>, String> {
        match self.row(vr, kind) {
            Some(var) => Ok(var),
            None => Err(self.lookup_error(vr, kind)),
        }
    }

    /// Why `vr` is not a variable of `kind` (kept out of line: the error path only).
    #[cold]
    #[inline(never)]
    fn lookup_error(&self, vr: Vr, kind: Kind) -> String {
        let table: &'static Table<T> = self.table;
        match table.variable(vr as usize) {
            None => format!(
                "unknown value reference {vr} (this FMU has value references 0..{})",
                table.variables.len()
            ),
            Some(var) => format!(
                "variable {} (vr {vr}) is of type {}, not {}",
                var.name,
                var.var_type.type_name(),
                kind.name()
            ),
        }
    }

    /// Reads the variables `vrs` as `kind`, handing each value to `put(position, value)`.
    pub(crate) fn get_values(
        &mut self,
        vrs: &[Vr],
        kind: Kind,
        mut put: impl FnMut(usize, Value),
    ) -> Result<(), String> {
        // Every reference is checked before the first read; the second lookup is an index and
        // a type compare, cheaper than collecting the rows (no allocation per call).
        for vr in vrs {
            self.lookup(*vr, kind)?;
        }
        self.calculate_if_dirty();
        for (i, vr) in vrs.iter().enumerate() {
            let var = self.lookup(*vr, kind)?;
            let v = var.get(&self.model);
            if Kind::of_value(&v) != kind {
                return Err(getter_mismatch(var, &v, kind));
            }
            put(i, v);
        }
        Ok(())
    }

    /// fmi2GetReal's path: reads the Real variables `vrs` into `out` (same length) from their
    /// places. No allocation, no [`Value`]. A reference that is not a Real row ends the
    /// call with its error (what `out` holds then is unspecified, as FMI leaves it). The first
    /// non-finite value read, if any, is returned with its reference (the caller refuses it).
    #[inline]
    pub(crate) fn get_reals(
        &mut self,
        vrs: &[Vr],
        out: &mut [f64],
    ) -> Result<Option<(Vr, f64)>, String> {
        // Calculated before the references are checked: a refused call then costs one
        // calculation, and the outputs are a pure function of state and inputs, so nothing else
        // changes.
        self.calculate_if_dirty();
        if self.read_block(vrs, out) {
            return Ok(None);
        }
        let table: &'static Table<T> = self.table;
        // One flag; the first non-finite value is looked for only if there is one.
        let mut all_finite = true;
        for (o, &vr) in out.iter_mut().zip(vrs) {
            if !table
                .access(vr as usize)
                .is_some_and(|a| a.kind == Kind::Real)
            {
                return Err(self.lookup_error(vr, Kind::Real));
            }
            let x = table.variables[vr as usize].real(&self.model);
            all_finite &= x.is_finite();
            *o = x;
        }
        if all_finite {
            return Ok(None);
        }
        Ok(first_non_finite(vrs, out))
    }

    /// Reads `vrs` into `out` when they are consecutive Real rows the model holds in declared
    /// slices (one run, or several runs back to back: a unit's output families one after
    /// another) and every value is finite: `true`. Otherwise `false` (and `out` holds
    /// anything): value by value then, which also finds and reports a non-finite value.
    #[inline]
    fn read_block(&self, vrs: &[Vr], out: &mut [f64]) -> bool {
        match vrs.first() {
            Some(&first) => self.read_run(first, out, Some(vrs)),
            None => false,
        }
    }

    /// [`Self::read_block`] of the rows `first, first + 1, ...` (as many as `out` holds).
    /// `order`: the references of an FMI 2.0 call, which must count up from `first` (checked
    /// with the values, in the copy); `None` for rows that do by construction (an FMI 3.0
    /// call's elements).
    #[inline]
    pub(crate) fn read_run(&self, first: Vr, out: &mut [f64], order: Option<&[Vr]>) -> bool {
        let table: &'static Table<T> = self.table;
        let Some(access) = table.access(first as usize) else {
            return false;
        };
        if !access.covers(first as usize, out.len()) {
            return access.read.is_some() && self.read_runs(first, out, order);
        }
        self.read_block_of(access, first, out, order)
    }

    /// FMI 3.0's [`Self::read_block`]: the references `vrs` (as many as `out` holds) are
    /// scalars on consecutive alike rows ([`crate::access::Access::scalars_until`]); `false`
    /// for any other call, which the caller then takes variable by variable.
    #[inline]
    pub(crate) fn read_scalars(&self, vrs: &[Vr], out: &mut [f64]) -> bool {
        let Some(&first) = vrs.first() else {
            return false;
        };
        match self.table.access(first as usize) {
            Some(access) if first as usize + out.len() <= access.scalars_until as usize => {
                self.read_block_of(access, first, out, Some(vrs))
            }
            _ => false,
        }
    }

    /// The copy of [`Self::read_run`] once the rows `first..first + out.len()` are known to be
    /// one run of alike rows, `access` the first's.
    #[inline]
    fn read_block_of(
        &self,
        access: &Access<T>,
        first: Vr,
        out: &mut [f64],
        order: Option<&[Vr]>,
    ) -> bool {
        let Some(read) = access.read else {
            return false;
        };
        let start = access.index as usize;
        match (read(&self.model).get(start..start + out.len()), order) {
            (Some(block), Some(vrs)) => copy_counted_finite(first, vrs, block, out),
            (Some(block), None) => copy_finite(block, out),
            (None, _) => false,
        }
    }

    /// [`Self::read_run`] over several runs (out of line: the one-run case stays small). The
    /// references, if any, are checked to count up once, first; each run then starts at the
    /// row after the last one read (a reference past `u32::MAX` is no row).
    #[inline(never)]
    fn read_runs(&self, first: Vr, out: &mut [f64], order: Option<&[Vr]>) -> bool {
        if order.is_some_and(|vrs| !counts_up(vrs, first)) {
            return false;
        }
        let (mut row, mut out) = (first as usize, out);
        while !out.is_empty() {
            let Some(access) = self.table.access(row) else {
                return false;
            };
            let Some(read) = access.read else {
                return false;
            };
            // The rest of the run from `row`: never empty, a run ends after its first row
            // (`pack` gives every row an end past it; a row at `u32::MAX` would get 0 here).
            let n = (access.alike_until as usize)
                .wrapping_sub(row)
                .min(out.len());
            if n == 0 {
                return false;
            }
            let start = access.index as usize;
            let Some(block) = read(&self.model).get(start..start + n) else {
                return false;
            };
            let (head, rest) = std::mem::take(&mut out).split_at_mut(n);
            if !copy_finite(block, head) {
                return false;
            }
            (row, out) = (row + n, rest);
        }
        true
    }

    /// fmi2SetReal's path: writes `values` to the Real variables `vrs` (same length). Every
    /// reference, permission and value (finite, within the row's range) is checked before the
    /// first write, from the packed [`crate::access::Access`] of each row (every refusal
    /// worded from the row, out of line); then each is stored in its place. A tunable parameter
    /// set during the run passes the model's [`CoSimModel::tuned`] or is undone.
    #[inline]
    pub(crate) fn set_reals(&mut self, vrs: &[Vr], values: &[f64]) -> Result<(), String> {
        if self.write_block(vrs, values) {
            return Ok(());
        }
        let table: &'static Table<T> = self.table;
        let state = self.state();
        // Value by value, every refusal found and worded here.
        for (&vr, &x) in vrs.iter().zip(values) {
            let accepted = table
                .access(vr as usize)
                .is_some_and(|a| a.kind == Kind::Real && a.settable(state) && a.accepts(x));
            if !accepted {
                return Err(self.set_real_refusal(vr, x));
            }
        }
        if vrs.is_empty() {
            return Ok(());
        }
        if self.tunes(vrs) {
            let values: Vec<Value> = values.iter().map(|x| Value::Real(*x)).collect();
            return self.tune(vrs, Kind::Real, values);
        }
        self.dirty = true;
        for (&x, &vr) in values.iter().zip(vrs) {
            match table.variables[vr as usize].place {
                Place::Reals { write: Some(w), .. } => {
                    w(&mut self.model)[table.variables[vr as usize].index] = x
                }
                Place::Real { write: Some(w), .. } => *w(&mut self.model) = x,
                _ => return Err(self.set_real_refusal(vr, x)),
            }
        }
        Ok(())
    }

    /// Whether setting `vrs` now changes a parameter of a prepared run (which
    /// [`CoSimModel::tuned`] must accept).
    fn tunes(&self, vrs: &[Vr]) -> bool {
        self.state().is_running()
            && vrs.iter().any(|vr| {
                self.table
                    .variable(*vr as usize)
                    .is_some_and(|v| v.causality == Causality::Parameter)
            })
    }

    /// Stores checked `values` of a set that changes parameters mid-run, then lets the model
    /// accept the new set; if it refuses, every value is put back and the call refused.
    #[cold]
    #[inline(never)]
    fn tune(&mut self, vrs: &[Vr], kind: Kind, values: Vec<Value>) -> Result<(), String> {
        let mut before = Vec::with_capacity(vrs.len());
        for vr in vrs {
            before.push(self.lookup(*vr, kind)?.get(&self.model));
        }
        self.store_all(vrs, kind, &values)?;
        if let Err(msg) = self.model.tuned() {
            self.store_all(vrs, kind, &before)?;
            return Err(format!(
                "the parameters are refused: {msg}; nothing changed"
            ));
        }
        Ok(())
    }

    /// Stores values already checked, in order.
    fn store_all(&mut self, vrs: &[Vr], kind: Kind, values: &[Value]) -> Result<(), String> {
        self.dirty = true;
        for (v, vr) in values.iter().zip(vrs) {
            let var = self.lookup(*vr, kind)?;
            if !var.store(&mut self.model, v) {
                return Err(format!("variable {} cannot be set", var.name));
            }
        }
        Ok(())
    }

    /// Writes `values` to `vrs` when they are a block of alike rows the model holds, settable
    /// in this state, and every value is accepted: `true`; else `false`, nothing written.
    #[inline]
    fn write_block(&mut self, vrs: &[Vr], values: &[f64]) -> bool {
        match vrs.first() {
            Some(&first) => self.write_run(first, values, Some(vrs)),
            None => false,
        }
    }

    /// [`Self::write_block`] of the rows `first, first + 1, ...` (as many as `values` holds);
    /// `order` as for [`Self::read_run`].
    #[inline]
    pub(crate) fn write_run(&mut self, first: Vr, values: &[f64], order: Option<&[Vr]>) -> bool {
        let table: &'static Table<T> = self.table;
        match table.access(first as usize) {
            Some(access) if access.covers(first as usize, values.len()) => {
                self.write_block_of(access, values, order)
            }
            _ => false,
        }
    }

    /// FMI 3.0's [`Self::write_run`] of scalars (as [`Self::read_scalars`]).
    #[inline]
    pub(crate) fn write_scalars(&mut self, vrs: &[Vr], values: &[f64]) -> bool {
        let Some(&first) = vrs.first() else {
            return false;
        };
        let table: &'static Table<T> = self.table;
        match table.access(first as usize) {
            Some(access) if first as usize + values.len() <= access.scalars_until as usize => {
                self.write_block_of(access, values, Some(vrs))
            }
            _ => false,
        }
    }

    /// The write of [`Self::write_run`] once the rows are known to be one run of alike rows.
    #[inline]
    fn write_block_of(&mut self, access: &Access<T>, values: &[f64], order: Option<&[Vr]>) -> bool {
        if let Some(write) = access.write
            && access.block_settable(self.state())
            && match order {
                Some(vrs) => consecutive_and_accepted(vrs, values, access),
                None => values.iter().all(|&x| access.accepts(x)),
            }
            && let start = access.index as usize
            && let Some(block) = write(&mut self.model).get_mut(start..start + values.len())
        {
            block.copy_from_slice(values);
            self.dirty = true;
            return true;
        }
        false
    }

    /// Why fmi2SetReal refuses `x` for `vr`: the reference, the permission or the value, worded
    /// from the row (the error path only).
    #[cold]
    #[inline(never)]
    fn set_real_refusal(&self, vr: Vr, x: f64) -> String {
        let var = match self.lookup(vr, Kind::Real) {
            Ok(var) => var,
            Err(e) => return e,
        };
        if let Err(e) = self.may_set(vr, var) {
            return e;
        }
        match self.table.check_value(vr, var, &Value::Real(x)) {
            Err(e) => e,
            Ok(()) => format!("variable {} (vr {vr}): value {x} is refused", var.name),
        }
    }

    /// Whether `var` may be set now (variability, causality, setter, state): the rule of
    /// [`may_set_in`] decides; [`Self::may_set_slow`] only words the refusal.
    #[inline]
    fn may_set(&self, vr: Vr, var: &Variable<T>) -> Result<(), String> {
        if may_set_in(var.causality, var.variability, var.writable(), self.state()) {
            Ok(())
        } else {
            self.may_set_slow(vr, var)
        }
    }

    /// The refusal [`may_set_in`] decided, worded from the row (always an error: the rule is
    /// not decided again here).
    #[cold]
    #[inline(never)]
    fn may_set_slow(&self, vr: Vr, var: &Variable<T>) -> Result<(), String> {
        let who = || format!("variable {} (vr {vr})", var.name);
        if var.variability == Variability::Constant {
            return Err(format!("{} is a constant and cannot be set", who()));
        }
        match var.causality {
            Causality::Parameter | Causality::Input => {}
            other => {
                return Err(format!(
                    "{} has causality {other:?} and cannot be set",
                    who()
                ));
            }
        }
        if !var.writable() {
            return Err(format!("{} cannot be set", who()));
        }
        match self.state() {
            State::StepComplete
                if var.causality != Causality::Input && var.variability != Variability::Tunable =>
            {
                Err(format!(
                    "{} is a {:?} parameter and cannot be set after initialization \
                     (state {}); only inputs and tunable parameters can",
                    who(),
                    var.variability,
                    self.state()
                ))
            }
            s => Err(format!("{} cannot be set in state {s}", who())),
        }
    }

    /// Writes `values` (already of `kind`) to `vrs`. Every reference, permission and value is
    /// checked before the first write.
    pub(crate) fn set_values(
        &mut self,
        vrs: &[Vr],
        kind: Kind,
        values: Vec<Value>,
    ) -> Result<(), String> {
        for (vr, v) in vrs.iter().zip(&values) {
            let var = self.lookup(*vr, kind)?;
            self.may_set(*vr, var)?;
            self.table.check_value(*vr, var, v)?;
        }
        if self.tunes(vrs) {
            return self.tune(vrs, kind, values);
        }
        self.store_all(vrs, kind, &values)
    }

    // ---- stepping ----

    #[inline]
    pub(crate) fn do_step(&mut self, t: f64, h: f64) -> Res {
        if let Err(bad) = self.check_step(t, h) {
            return Err(self.step_refusal(bad, t, h).into());
        }
        self.take_step(t, h)
    }

    /// The arguments of a step from `t` by `h`: finite, `h > 0`, `t` the end of the previous
    /// step (within the tolerance), and the step not ending after stopTime.
    #[inline]
    fn check_step(&self, t: f64, h: f64) -> Result<(), BadStep> {
        if !t.is_finite() {
            return Err(BadStep::Time);
        }
        // Two compares: NaN fails the first, infinity the second.
        if !(h > 0.0 && h <= f64::MAX) {
            return Err(BadStep::Size);
        }
        if (t - self.time).abs() > TIME_TOLERANCE * self.time.abs().max(1.0) {
            return Err(BadStep::NotAtEnd);
        }
        if let Some(stop) = self.experiment.stop_time
            && t + h > stop + TIME_TOLERANCE * stop.abs().max(1.0)
        {
            return Err(BadStep::PastStop(stop));
        }
        Ok(())
    }

    #[cold]
    #[inline(never)]
    fn step_refusal(&self, bad: BadStep, t: f64, h: f64) -> String {
        match bad {
            BadStep::Time => format!("currentCommunicationPoint {t} is not finite"),
            BadStep::Size => {
                format!("communicationStepSize {h} is not a positive finite number")
            }
            BadStep::NotAtEnd => format!(
                "currentCommunicationPoint {t} is not the end of the previous step ({}); \
                 the FMU is at t = {}",
                self.time, self.time
            ),
            BadStep::PastStop(stop) => {
                format!("a step from {t} by {h} ends after stopTime {stop}")
            }
        }
    }

    /// Where a step from `t` by `h` that completes leaves the instance's time.
    #[inline(always)]
    pub(crate) fn step_end(t: f64, h: f64) -> f64 {
        t + h
    }

    /// The step itself, once its arguments are checked.
    #[inline]
    fn take_step(&mut self, t: f64, h: f64) -> Res {
        self.calculate_if_dirty();
        match self.model.do_step(t, h)? {
            StepOutcome::Ok => {
                self.time = Self::step_end(t, h);
                // The outputs are recalculated when next read (after the master has set the new
                // inputs), not here: a master that sets inputs before reading would otherwise
                // pay for two calculations per step, the first one thrown away.
                self.dirty = true;
                self.last_step_discarded = false;
                Ok(Status::Ok)
            }
            StepOutcome::Discard(msg) => {
                self.set_state(State::StepFailed);
                self.last_step_discarded = true;
                self.discard(
                    Func::DoStep,
                    &format!(
                        "step from {t} by {h} discarded, the FMU stays at t = {}: {msg}",
                        self.time
                    ),
                )
            }
        }
    }

    // ---- directional derivatives ----

    pub(crate) fn directional_derivative(
        &mut self,
        unknowns: &[Vr],
        knowns: &[Vr],
        dv_known: &[f64],
        dv_unknown: &mut [f64],
    ) -> Result<(), String> {
        let mut u = Vec::with_capacity(unknowns.len());
        for (i, vr) in unknowns.iter().enumerate() {
            let var = self
                .lookup(*vr, Kind::Real)
                .map_err(|e| format!("vUnknown_ref[{i}]: {e}"))?;
            if var.causality != Causality::Output {
                return Err(format!(
                    "vUnknown_ref[{i}] = {vr} ({}) is not an output",
                    var.name
                ));
            }
            u.push(*vr as usize);
        }
        let mut k = Vec::with_capacity(knowns.len());
        for (j, vr) in knowns.iter().enumerate() {
            let var = self
                .lookup(*vr, Kind::Real)
                .map_err(|e| format!("vKnown_ref[{j}]: {e}"))?;
            if var.causality != Causality::Input {
                return Err(format!(
                    "vKnown_ref[{j}] = {vr} ({}) is not an input",
                    var.name
                ));
            }
            if !dv_known[j].is_finite() {
                return Err(format!("dvKnown[{j}] = {} is not finite", dv_known[j]));
            }
            k.push(*vr as usize);
        }
        // What the declaration says: an output that lists none of the knowns among its direct
        // dependencies has derivative 0 with respect to them, exactly.
        let table = self.table;
        let independent = u.iter().all(|&o| {
            k.iter().all(|&i| {
                !table.variables[o]
                    .depends_on
                    .contains(&table.variables[i].name)
            })
        });
        if independent {
            dv_unknown.fill(0.0);
            return Ok(());
        }
        self.calculate_if_dirty();
        let t = self.time;
        self.model
            .directional_derivative(t, &u, &k, dv_known, dv_unknown)
            .unwrap_or_else(|| {
                crate::derivative::central_difference(&self.model, t, &u, &k, dv_known, dv_unknown)
            })
    }

    // ---- FMU states ----

    fn capture(&self) -> SnapshotData<T> {
        SnapshotData {
            model: self.model.clone(),
            time: self.time,
            experiment: self.experiment,
            state: self.state() as u8,
            dirty: self.dirty,
            last_step_discarded: self.last_step_discarded,
        }
    }

    /// fmi2GetFMUstate: a new state, or `existing` (one of ours) overwritten.
    pub(crate) fn get_fmu_state(&mut self, existing: Option<usize>) -> Result<usize, String> {
        let data = self.capture();
        if let Some(p) = existing {
            let snap = self.snapshots.get_mut(&p).ok_or_else(|| {
                format!("*FMUstate = {p:#x} is not a live FMU state of this instance")
            })?;
            snap.data = data;
            snap.serialized = None;
            return Ok(p);
        }
        Ok(self.adopt(data))
    }

    fn adopt(&mut self, data: SnapshotData<T>) -> usize {
        let b = Box::new(Snapshot {
            data,
            serialized: None,
        });
        let p = &*b as *const Snapshot<T> as usize;
        self.snapshots.insert(p, b);
        p
    }

    fn snapshot(&mut self, p: usize) -> Result<&mut Snapshot<T>, String> {
        self.snapshots
            .get_mut(&p)
            .map(|b| &mut **b)
            .ok_or_else(|| format!("FMUstate {p:#x} is not a live FMU state of this instance"))
    }

    pub(crate) fn set_fmu_state(&mut self, p: usize) -> Res {
        let data = self.snapshot(p)?.data.clone();
        let state = State::from_u8(data.state)
            .ok_or_else(|| format!("FMU state holds an unknown state code {}", data.state))?;
        self.model = data.model;
        self.time = data.time;
        self.experiment = data.experiment;
        self.set_state(state);
        // Recalculated before the next read or step, whatever the state says: what a model
        // skips when serialized (a cache of its last calculation) is rebuilt.
        self.dirty = true;
        self.last_step_discarded = data.last_step_discarded;
        Ok(Status::Ok)
    }

    pub(crate) fn free_fmu_state(&mut self, p: usize) -> Res {
        self.snapshots
            .remove(&p)
            .map(|_| Status::Ok)
            .ok_or_else(|| {
                format!("FMUstate {p:#x} is not a live FMU state of this instance").into()
            })
    }

    /// The envelope of a state (made once per state).
    pub(crate) fn serialized(&mut self, p: usize) -> Result<&[u8], String> {
        let guid = self.table.state_identity().to_string();
        let snap = self.snapshot(p)?;
        if snap.serialized.is_none() {
            let payload = postcard::to_allocvec(&snap.data)
                .map_err(|e| format!("the model state cannot be serialized: {e}"))?;
            let sealed =
                envelope::seal(T::MODEL_IDENTIFIER, &guid, &payload).map_err(|e| e.to_string())?;
            snap.serialized = Some(sealed);
        }
        match &snap.serialized {
            Some(v) => Ok(v),
            None => Err("internal error: serialization produced nothing".into()),
        }
    }

    pub(crate) fn deserialize(&mut self, bytes: &[u8]) -> Result<usize, String> {
        let payload = envelope::open(bytes, T::MODEL_IDENTIFIER, self.table.state_identity())
            .map_err(|e| e.to_string())?;
        let (data, rest): (SnapshotData<T>, &[u8]) = postcard::take_from_bytes(payload)
            .map_err(|e| format!("serialized state payload cannot be read: {e}"))?;
        if !rest.is_empty() {
            return Err(format!(
                "serialized state payload has {} unread trailing bytes",
                rest.len()
            ));
        }
        let state = State::from_u8(data.state);
        let restorable = state.is_some_and(|s| Func::SetFMUstate.is_allowed_in(s));
        if !restorable {
            return Err(format!(
                "serialized state holds state code {}, which cannot be restored",
                data.state
            ));
        }
        if let Some(s) = state {
            self.me_check_restorable(s)?;
        }
        if !data.time.is_finite() {
            return Err(format!(
                "serialized state holds a non-finite time {}",
                data.time
            ));
        }
        Ok(self.adopt(data))
    }
}

/// Copies `block` into `out` while every value is finite, and whether `vrs` count up from
/// `first` too: `false` at the first value that is not finite, or at the end when a reference
/// is out of order. The run was found from its first reference and the count alone, so the
/// order is checked with the values, in the copy (a loop that stops early, cheaper than a call
/// to memcpy for the few values of a run; the order is collected without a branch).
#[inline]
fn copy_counted_finite(first: Vr, vrs: &[Vr], block: &[f64], out: &mut [f64]) -> bool {
    let mut gaps = 0;
    for (i, ((o, &x), &vr)) in out.iter_mut().zip(block).zip(vrs).enumerate() {
        if !x.is_finite() {
            return false;
        }
        gaps |= vr ^ first.wrapping_add(i as u32);
        *o = x;
    }
    gaps == 0
}

/// Whether `vrs` are `first, first + 1, ...` (counting on past `u32::MAX` to 0).
#[inline]
fn counts_up(vrs: &[Vr], first: Vr) -> bool {
    let mut next = first;
    for &vr in vrs {
        if vr != next {
            return false;
        }
        next = next.wrapping_add(1);
    }
    true
}

/// Copies `block` into `out` while every value is finite: `false` at the first that is not (a
/// loop that stops early, cheaper than a call to memcpy for the few values of a run).
#[inline]
fn copy_finite(block: &[f64], out: &mut [f64]) -> bool {
    for (o, &x) in out.iter_mut().zip(block) {
        if !x.is_finite() {
            return false;
        }
        *o = x;
    }
    true
}

/// Whether `vrs` are `vrs[0], vrs[0] + 1, ...` and `access` accepts every value.
#[inline]
fn consecutive_and_accepted<M>(vrs: &[Vr], values: &[f64], access: &Access<M>) -> bool {
    // A plain loop that stops at the first failure: for the few values of a block it is
    // cheaper than the vector code a branch-free one becomes.
    let mut next = vrs[0];
    for (&vr, &x) in vrs.iter().zip(values) {
        if vr != next || !access.accepts(x) {
            return false;
        }
        next = next.wrapping_add(1);
    }
    true
}

/// The first value of `values` that is not finite, with its reference (the error path only).
#[cold]
#[inline(never)]
fn first_non_finite(vrs: &[Vr], values: &[f64]) -> Option<(Vr, f64)> {
    vrs.iter()
        .zip(values)
        .find(|(_, x)| !x.is_finite())
        .map(|(vr, x)| (*vr, *x))
}

fn getter_mismatch<T>(var: &Variable<T>, v: &Value, kind: Kind) -> String {
    format!(
        "internal error: the getter of {} returned {v:?} for a {} variable",
        var.name,
        kind.name()
    )
}
