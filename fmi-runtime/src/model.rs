//! What a unit author writes: a model type and its variable table.
//!
//! This is the only part of the runtime a unit declaration sees. It names no C type and holds no
//! `unsafe`; the exported `fmi2*` functions (emitted by [`crate::export_fmu!`]) drive a
//! [`CoSimModel`] through it. The same table generates modelDescription.xml, so what the tools
//! read and what the unit does at run time cannot drift apart.

use serde::{Serialize, de::DeserializeOwned};

/// FMI 2.0 causality of a variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Causality {
    Parameter,
    CalculatedParameter,
    Input,
    Output,
    Local,
    Independent,
}

/// FMI 2.0 variability of a variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Variability {
    Constant,
    Fixed,
    Tunable,
    Discrete,
    Continuous,
}

/// One item of an enumeration type: its FMI value and its name.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct EnumItem {
    pub value: i32,
    pub name: &'static str,
    pub description: &'static str,
}

/// The type of a variable, with what the model description says about its values.
#[derive(Clone, Debug, PartialEq)]
pub enum VarType {
    /// `declared_type` names one of [`CoSimModel::real_types`] (e.g. "Angle"); `unit` is the
    /// variable's own unit when it has no declared type (e.g. "kg").
    Real {
        declared_type: Option<&'static str>,
        unit: Option<&'static str>,
        min: Option<f64>,
        max: Option<f64>,
    },
    Integer {
        min: Option<i32>,
        max: Option<i32>,
    },
    Boolean,
    String,
    /// Stored and exchanged as an Integer (fmi2Get/SetInteger).
    Enumeration {
        declared_type: &'static str,
    },
}

impl VarType {
    /// The FMI element name of the type (`Real`, `Integer`, ...).
    pub fn type_name(&self) -> &'static str {
        match self {
            VarType::Real { .. } => "Real",
            VarType::Integer { .. } => "Integer",
            VarType::Boolean => "Boolean",
            VarType::String => "String",
            VarType::Enumeration { .. } => "Enumeration",
        }
    }
}

/// A value crossing the boundary, typed as FMI types it.
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    Real(f64),
    Integer(i32),
    Boolean(bool),
    String(String),
}

/// Reads a variable; `index` is the [`Variable::index`] of the row, so one function serves a whole
/// array of variables (`q[1]`, `q[2]`, `q[3]` share one getter).
pub type Getter<M> = fn(&M, usize) -> Value;
/// Writes a variable; an `Err` carries the reason shown to the user (name the allowed range).
pub type Setter<M> = fn(&mut M, usize, Value) -> Result<(), String>;

/// One row of a unit's variable table.
///
/// The value reference of a row is its position in the table returned by
/// [`CoSimModel::variables`]; keep the order stable, since tools and SSP files store them.
pub struct Variable<M> {
    /// Structured name, e.g. `q[1]`, `c[2,5]`, `Gamma`.
    pub name: String,
    pub description: String,
    pub causality: Causality,
    pub variability: Variability,
    pub var_type: VarType,
    /// Passed to [`Variable::get`] and [`Variable::set`].
    pub index: usize,
    pub get: Getter<M>,
    /// `None` for outputs and calculated values, which the master can only read.
    pub set: Option<Setter<M>>,
    /// For outputs: the names of the inputs this output depends on directly (the
    /// ModelStructure dependencies; empty means it depends on no input).
    pub depends_on: Vec<String>,
    /// For outputs computed at initialization: the inputs and parameters its value depends on
    /// in Initialization Mode (the InitialUnknowns dependencies). `None` states nothing, which
    /// FMI reads as "depends on every known": importers then see algebraic loops through it.
    pub initial_depends_on: Option<Vec<String>>,
}

/// A declared type of Real variables (a TypeDefinitions entry), e.g. Angle in rad shown in deg.
#[derive(Clone, Debug, PartialEq)]
pub struct RealType {
    pub name: &'static str,
    pub quantity: &'static str,
    pub unit: &'static str,
    pub display_unit: Option<&'static str>,
}

/// A declared enumeration type (a TypeDefinitions entry).
#[derive(Clone, Debug, PartialEq)]
pub struct EnumType {
    pub name: &'static str,
    pub description: &'static str,
    pub items: &'static [EnumItem],
}

/// The DefaultExperiment of the model description.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DefaultExperiment {
    pub start_time: f64,
    pub stop_time: f64,
    pub tolerance: Option<f64>,
    pub step_size: f64,
}

impl Default for DefaultExperiment {
    fn default() -> Self {
        Self {
            start_time: 0.0,
            stop_time: 20.0,
            tolerance: None,
            step_size: 1e-3,
        }
    }
}

/// What a step produced.
#[derive(Clone, Debug, PartialEq)]
pub enum StepOutcome {
    /// The step completed; the state advanced to `t + h`.
    Ok,
    /// The step could not be taken (e.g. the state would turn non-finite); the model has kept
    /// its last good state. The string is logged.
    Discard(String),
}

/// The Model Exchange side of a unit, as the runtime calls it: plain function pointers, made
/// by [`crate::model_exchange::hooks`] from a unit's [`crate::ModelExchange`] declaration and
/// handed out by [`CoSimModel::model_exchange`]. `states` names the rows of the continuous
/// states, in the order of the state vector.
pub struct ModelExchangeHooks<M> {
    pub states: &'static [&'static str],
    /// The rows `der(<state>)` the runtime appends to the table (value references after it).
    pub derivative_rows: fn() -> Vec<Variable<M>>,
    /// Per state, the states and inputs its derivative depends on (ModelStructure/Derivatives).
    pub derivative_dependencies: fn() -> Vec<Vec<String>>,
    pub nominals: fn(&mut [f64]),
    pub set_time: fn(&mut M, f64),
    pub get_states: fn(&M, &mut [f64]),
    pub set_states: fn(&mut M, &[f64]) -> Result<(), String>,
    pub derivatives: fn(&M, &mut [f64]) -> Result<(), String>,
}

impl<M> Clone for ModelExchangeHooks<M> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<M> Copy for ModelExchangeHooks<M> {}

/// A co-simulation model, as the runtime sees it.
///
/// Life of an instance: [`CoSimModel::new`] sets every start value; the master sets parameters
/// and inputs through the table; [`CoSimModel::exit_initialization`] validates the whole
/// parameter set and prepares the run; then each communication step calls
/// [`CoSimModel::do_step`]. Outputs are a pure function of state and current inputs: the
/// runtime calls [`CoSimModel::calculate`] before reading outputs or stepping whenever an
/// input, a parameter or the state changed since the last calculation (after a step, at the
/// next read), so repeated get/set at one communication point always give the same answer.
///
/// `Clone` serves fmi2GetFMUstate/SetFMUstate; serde serves serialization (the runtime adds a
/// versioned, checked envelope around the bytes).
pub trait CoSimModel: Clone + Send + Serialize + DeserializeOwned + 'static {
    /// The modelIdentifier (and the binary's name), e.g. "RobotArm3".
    const MODEL_IDENTIFIER: &'static str;
    /// One sentence for the model description's `description` attribute.
    const DESCRIPTION: &'static str;

    /// The variable table. Called once per process and cached by the runtime.
    fn variables() -> Vec<Variable<Self>>;

    /// Declared Real types the table refers to through `declared_type`.
    fn real_types() -> Vec<RealType> {
        Vec::new()
    }

    /// Declared enumeration types the table refers to.
    fn enum_types() -> Vec<EnumType> {
        Vec::new()
    }

    fn default_experiment() -> DefaultExperiment {
        DefaultExperiment::default()
    }

    /// An HTML fragment for documentation/index.html: what the unit is and its equations.
    /// The variable list is added by the generator from the table.
    fn documentation_html() -> String {
        String::new()
    }

    /// A model with every start value set. `resources` is the unit's resources/ folder when the
    /// master gave one.
    fn new(resources: Option<&std::path::Path>) -> Self;

    /// Validates the parameters as a whole and prepares the run (fmi2ExitInitializationMode).
    /// An `Err` is reported as fmi2Error with its message.
    fn exit_initialization(&mut self, start_time: f64) -> Result<(), String>;

    /// Recomputes outputs from the state and the current inputs.
    fn calculate(&mut self) {}

    /// Checks a model read back from a serialized FMU state (fmi2DeSerializeFMUstate): the
    /// bytes passed the envelope's checks but come from outside, so every invariant the model's
    /// code relies on (counts within capacities, finite state, valid parameters) is checked
    /// here; an `Err` refuses the state with fmi2Error. The default accepts everything.
    fn check_restored(&self) -> Result<(), String> {
        Ok(())
    }

    /// Optional fast path of fmi2GetReal: the value of the Real variable `vr` exactly as the
    /// getter of its row returns it, without the [`Value`] round trip. `None` (the default, and
    /// for any row a unit leaves out) makes the runtime call the row's getter. The runtime has
    /// checked that `vr` is a Real row; the table stays the description of every variable, and
    /// [`crate::check_real_fast_paths`] tests that the two paths agree.
    #[inline]
    fn get_real_fast(&self, vr: usize) -> Option<f64> {
        let _ = vr;
        None
    }

    /// Optional fast path of fmi2SetReal: writes `x` to the Real variable `vr` with the same
    /// effect and the same answer as the setter of its row, without the [`Value`] round trip.
    /// `None` (the default) makes the runtime call the row's setter. The runtime has already
    /// checked the reference, the permission (state, causality, variability), finiteness and the
    /// row's `min`/`max`, and calls it only with a value that passed: a fast setter need not
    /// check those again (a check the table's row does not declare, it must still make).
    #[inline]
    fn set_real_fast(&mut self, vr: usize, x: f64) -> Option<Result<(), String>> {
        let _ = (vr, x);
        None
    }

    /// Optional block path of fmi2GetReal for a call whose value references are consecutive,
    /// `first..first + len`: the values of those rows, in that order, as one slice of the
    /// model's own storage (`None`, the default, when it does not hold them so). The runtime
    /// uses it only for rows it has checked are all Real, and copies the slice out; each value
    /// must be what [`Self::get_real_fast`] (or the row's getter) returns, which
    /// [`crate::check_real_fast_paths`] tests.
    #[inline]
    fn real_block(&self, first: usize, len: usize) -> Option<&[f64]> {
        let _ = (first, len);
        None
    }

    /// Optional block path of fmi2SetReal, as [`Self::real_block`]: the storage of the rows
    /// `first..first + len`, which the runtime overwrites with the call's values. Only for
    /// rows whose setter is that store and nothing else; the runtime has checked the
    /// references, the permission and every value (finite, within the row's `min`/`max`), as
    /// for [`Self::set_real_fast`], and marks the outputs for recalculation.
    #[inline]
    fn real_block_mut(&mut self, first: usize, len: usize) -> Option<&mut [f64]> {
        let _ = (first, len);
        None
    }

    /// Advances from `t` to `t + h`. On `Discard` or `Err` the model must keep its last good
    /// state.
    fn do_step(&mut self, t: f64, h: f64) -> Result<StepOutcome, String>;

    /// The Model Exchange side of the unit: `None` (the default) for a co-simulation-only
    /// unit. A unit that implements [`crate::ModelExchange`] answers
    /// `Some(fmi_runtime::model_exchange::hooks::<Self>())`.
    fn model_exchange() -> Option<ModelExchangeHooks<Self>> {
        None
    }

    /// d(output)/d(input) for the value references given, at the current point:
    /// `dv_unknown[i] = sum_j d unknown_i / d known_j * dv_known[j]`, where the model knows it
    /// exactly.
    ///
    /// `None` (the default): the model has no derivative of its own, and the runtime takes a
    /// central finite difference through the table, which is right for any model whose outputs
    /// are pure functions of state and inputs.
    fn directional_derivative(
        &self,
        unknowns: &[usize],
        knowns: &[usize],
        dv_known: &[f64],
        dv_unknown: &mut [f64],
    ) -> Option<Result<(), String>> {
        let _ = (unknowns, knowns, dv_known, dv_unknown);
        None
    }
}
