//! What a unit author writes: a model type and its variable table.
//!
//! This is the only part of the runtime a unit declaration sees. It names no C type and holds no
//! `unsafe`; the exported `fmi2*` functions (emitted by [`crate::export_fmu!`]) drive a
//! [`CoSimModel`] through it. The same table generates modelDescription.xml, so what the tools
//! read and what the unit does at run time cannot drift apart.

use serde::{Serialize, de::DeserializeOwned};
use std::any::Any;

/// FMI 2.0 causality and variability of a variable: the model description's own types, so the
/// description states a row's attributes as the table declares them.
pub use model_description::{Causality, Variability};

/// One item of an enumeration type: its FMI value and its name.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct EnumItem {
    /// The item's value, as the importer sets and gets it.
    pub value: i32,
    /// The item's name.
    pub name: &'static str,
    /// What the item means.
    pub description: &'static str,
}

impl EnumItem {
    /// The item `value`, `name`, `description`.
    pub const fn new(value: i32, name: &'static str, description: &'static str) -> Self {
        Self {
            value,
            name,
            description,
        }
    }
}

/// An enumeration type bound to the Rust type `E`: each of its `N` items states its FMI value,
/// name and description and the Rust value it stands for, once. A unit declares it as a
/// `static` and binds a field of type `E` to a row with [`crate::Family::enumerated`]; the
/// runtime then reads and writes the field as the item's value, and the type definition comes
/// with the table ([`crate::table::Table::enum_types`]).
pub struct Enumeration<E: 'static, const N: usize> {
    /// The type's name.
    pub name: &'static str,
    /// What it is.
    pub description: &'static str,
    items: [EnumItem; N],
    values: [E; N],
}

impl<E: Copy, const N: usize> Enumeration<E, N> {
    /// The type `name` with its items `(value, name, description, Rust value)`, in the order
    /// the model description lists them (at least one).
    pub const fn new(
        name: &'static str,
        description: &'static str,
        items: [(i32, &'static str, &'static str, E); N],
    ) -> Self {
        let mut listed = [EnumItem::new(0, "", ""); N];
        let mut values = [items[0].3; N];
        let mut k = 0;
        while k < N {
            let (value, name, description, rust) = items[k];
            listed[k] = EnumItem::new(value, name, description);
            values[k] = rust;
            k += 1;
        }
        Self {
            name,
            description,
            items: listed,
            values,
        }
    }
}

/// What the runtime needs of an [`Enumeration`] to read and write a field bound to it, with the
/// field's type erased.
pub trait EnumBinding: Sync {
    /// The type definition (a TypeDefinitions entry).
    fn enum_type(&'static self) -> EnumType;
    /// The item value of the field `x` (0 for a value no item lists).
    fn value_of(&self, x: &dyn Any) -> i32;
    /// Stores in the field `x` the Rust value of the item `value` (one the runtime has checked).
    fn store(&self, x: &mut dyn Any, value: i32);
}

impl<E: Copy + PartialEq + Sync + 'static, const N: usize> EnumBinding for Enumeration<E, N> {
    fn enum_type(&'static self) -> EnumType {
        EnumType {
            name: self.name,
            description: self.description,
            items: &self.items,
        }
    }

    fn value_of(&self, x: &dyn Any) -> i32 {
        let x: &E = x.downcast_ref().expect(OWN_TYPE);
        let k = self.values.iter().position(|v| v == x);
        k.map_or(0, |k| self.items[k].value)
    }

    fn store(&self, x: &mut dyn Any, value: i32) {
        let x: &mut E = x.downcast_mut().expect(OWN_TYPE);
        if let Some(k) = self.items.iter().position(|item| item.value == value) {
            *x = self.values[k];
        }
    }
}

/// Why a field bound to an [`Enumeration`] is of its Rust type ([`crate::Family::enumerated`]).
const OWN_TYPE: &str = "an enumeration is bound to a field of its Rust type";

/// The type of a variable, with what the model description says about its values.
#[derive(Clone, Debug, PartialEq)]
pub enum VarType {
    /// `declared_type` names one of [`CoSimModel::real_types`] (e.g. "Angle"); `unit` is the
    /// variable's own unit when it has no declared type (e.g. "kg").
    Real {
        /// A type of [`CoSimModel::real_types`].
        declared_type: Option<&'static str>,
        /// A unit of its own (else the declared type's).
        unit: Option<&'static str>,
        /// The least value a set may bring.
        min: Option<f64>,
        /// The greatest value a set may bring.
        max: Option<f64>,
        /// `min` itself is refused (a value must be above it); FMI's `min` is inclusive, so the
        /// description still states `min` and the runtime refuses it.
        min_exclusive: bool,
        /// The magnitude of the values (`nominal=`; 1 when absent): for a continuous state,
        /// what fmi2GetNominalsOfContinuousStates returns, and so an importer's absolute
        /// tolerance (docs/UNITS.md section 11).
        nominal: Option<f64>,
    },
    /// An Integer.
    Integer {
        /// The least value a set may bring.
        min: Option<i32>,
        /// The greatest value a set may bring.
        max: Option<i32>,
    },
    /// A Boolean.
    Boolean,
    /// A String.
    String,
    /// Stored and exchanged as an Integer (fmi2Get/SetInteger).
    Enumeration {
        /// The enumeration type.
        declared_type: &'static str,
    },
}

impl VarType {
    /// A Real with no declared type, unit or bounds.
    pub const fn real() -> VarType {
        VarType::Real {
            declared_type: None,
            unit: None,
            min: None,
            max: None,
            min_exclusive: false,
            nominal: None,
        }
    }

    /// A Real of the declared type `name`, with no bounds of its own.
    pub const fn declared(name: &'static str) -> VarType {
        VarType::Real {
            declared_type: Some(name),
            unit: None,
            min: None,
            max: None,
            min_exclusive: false,
            nominal: None,
        }
    }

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
    /// A Real.
    Real(f64),
    /// An Integer (or an enumeration item's value).
    Integer(i32),
    /// A Boolean.
    Boolean(bool),
    /// A String.
    String(String),
}

/// Where the value of a variable lives in the model: the declaration names the storage, and the
/// runtime reads and writes it (a consecutive run of one family is one slice copy).
///
/// A writer receives only values the runtime has checked (type, finite, range, enumeration
/// item, permission), so it cannot fail.
pub enum Place<M> {
    /// Element `index` of a slice of Reals; `write` is absent for values the master only reads.
    Reals {
        /// The slice.
        read: fn(&M) -> &[f64],
        /// The slice, to write (none: read only).
        write: Option<fn(&mut M) -> &mut [f64]>,
    },
    /// One Real.
    Real {
        /// The value.
        read: fn(&M) -> &f64,
        /// The value, to write (none: read only).
        write: Option<fn(&mut M) -> &mut f64>,
    },
    /// An Integer or Enumeration (stored however the model likes; `index` is passed on).
    Integer {
        /// The value at an index.
        read: fn(&M, usize) -> i32,
        /// Writes the value at an index (none: read only).
        write: Option<fn(&mut M, usize, i32)>,
    },
    /// Booleans, read and written by index.
    Boolean {
        /// The value at an index.
        read: fn(&M, usize) -> bool,
        /// Writes the value at an index (none: read only).
        write: Option<fn(&mut M, usize, bool)>,
    },
    /// A String field.
    String {
        /// The text.
        read: fn(&M) -> &str,
        /// The text, to write (none: read only).
        write: Option<fn(&mut M) -> &mut String>,
    },
    /// A Real the model computes when read (element `index` of what `read` computes), e.g. a
    /// derivative of a Model Exchange unit; never set.
    Computed {
        /// The value at an index, computed from the model.
        read: fn(&M, usize) -> f64,
    },
    /// An Enumeration held in a field of the Rust type `binding` lists the items of (an
    /// [`Enumeration`]): `read`/`write` give the field.
    Bound {
        /// The Rust field holding the item.
        read: fn(&M) -> &dyn Any,
        /// The field, to write (none: read only).
        write: Option<fn(&mut M) -> &mut dyn Any>,
        /// The enumeration: its items and their Rust values.
        binding: &'static dyn EnumBinding,
    },
}

impl<M> Clone for Place<M> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<M> Copy for Place<M> {}

/// One row of a unit's variable table, as [`crate::Declaration`] builds it.
///
/// The value reference of a row is its position in the table returned by
/// [`CoSimModel::variables`]; keep the order stable, since tools and SSP files store them.
pub struct Variable<M> {
    /// Structured name, e.g. `q[1]`, `c[2,5]`, `Gamma`.
    pub name: String,
    /// Its description.
    pub description: String,
    /// The description as its family declares it, before `{i}` and `{j}` are filled in: what
    /// FMI 3.0 says of the whole array.
    pub template: String,
    /// Its causality.
    pub causality: Causality,
    /// Its variability.
    pub variability: Variability,
    /// Its type, declared type, unit and range.
    pub var_type: VarType,
    /// The element of the [`Place`] this row is (0 for scalars).
    pub index: usize,
    /// Where its value lives in the model.
    pub place: Place<M>,
    /// The declaration this row came from: rows of one family with consecutive indices are
    /// consecutive elements of one slice.
    pub family: u32,
    /// For outputs: the names of the inputs this output depends on directly (the
    /// ModelStructure dependencies; empty means it depends on no input).
    pub depends_on: Vec<String>,
    /// For outputs computed at initialization: the inputs and parameters its value depends on
    /// in Initialization Mode (the InitialUnknowns dependencies). `None` states nothing, which
    /// FMI reads as "depends on every known": importers then see algebraic loops through it.
    pub initial_depends_on: Option<Vec<String>>,
}

impl<M> Variable<M> {
    /// The value now.
    pub fn get(&self, m: &M) -> Value {
        match self.place {
            Place::Reals { read, .. } => Value::Real(read(m)[self.index]),
            Place::Real { read, .. } => Value::Real(*read(m)),
            Place::Integer { read, .. } => Value::Integer(read(m, self.index)),
            Place::Boolean { read, .. } => Value::Boolean(read(m, self.index)),
            Place::String { read, .. } => Value::String(read(m).to_owned()),
            Place::Computed { read } => Value::Real(read(m, self.index)),
            Place::Bound { read, binding, .. } => Value::Integer(binding.value_of(read(m))),
        }
    }

    /// A Real row's value (`NaN` for other rows, which the callers have excluded).
    #[inline]
    pub fn real(&self, m: &M) -> f64 {
        match self.place {
            Place::Reals { read, .. } => read(m)[self.index],
            Place::Real { read, .. } => *read(m),
            Place::Computed { read } => read(m, self.index),
            _ => f64::NAN,
        }
    }

    /// Whether the declaration gives the row a writer (the master may set it in some state).
    pub fn writable(&self) -> bool {
        match self.place {
            Place::Reals { write, .. } => write.is_some(),
            Place::Real { write, .. } => write.is_some(),
            Place::Integer { write, .. } => write.is_some(),
            Place::Boolean { write, .. } => write.is_some(),
            Place::String { write, .. } => write.is_some(),
            Place::Computed { .. } => false,
            Place::Bound { write, .. } => write.is_some(),
        }
    }

    /// Stores a value of the row's type that the caller has checked (see
    /// [`crate::table::Table::check_value`]); `false` when the row has no writer or the value
    /// is of another type.
    pub(crate) fn store(&self, m: &mut M, v: &Value) -> bool {
        match (self.place, v) {
            (Place::Reals { write: Some(w), .. }, Value::Real(x)) => w(m)[self.index] = *x,
            (Place::Real { write: Some(w), .. }, Value::Real(x)) => *w(m) = *x,
            (Place::Integer { write: Some(w), .. }, Value::Integer(x)) => w(m, self.index, *x),
            (Place::Boolean { write: Some(w), .. }, Value::Boolean(x)) => w(m, self.index, *x),
            (Place::String { write: Some(w), .. }, Value::String(x)) => x.clone_into(w(m)),
            (
                Place::Bound {
                    write: Some(w),
                    binding,
                    ..
                },
                Value::Integer(x),
            ) => binding.store(w(m), *x),
            _ => return false,
        }
        true
    }
}

/// A declared type of Real variables (a TypeDefinitions entry), e.g. Angle in rad shown in deg.
#[derive(Clone, Debug, PartialEq)]
pub struct RealType {
    /// The type's name, as variables refer to it.
    pub name: &'static str,
    /// Its quantity, e.g. `Angle`.
    pub quantity: &'static str,
    /// Its unit, e.g. `rad`.
    pub unit: &'static str,
    /// The unit importers show it in, e.g. `deg`.
    pub display_unit: Option<&'static str>,
}

impl RealType {
    /// A type whose quantity is its name, in `unit`, with no display unit:
    /// `RealType::named("Angle", "rad")`. Add one with struct update syntax,
    /// `RealType { display_unit: Some("deg"), ..RealType::named("Angle", "rad") }`.
    pub const fn named(name: &'static str, unit: &'static str) -> Self {
        RealType {
            name,
            quantity: name,
            unit,
            display_unit: None,
        }
    }
}

/// A declared enumeration type (a TypeDefinitions entry).
#[derive(Clone, Debug, PartialEq)]
pub struct EnumType {
    /// The type's name.
    pub name: &'static str,
    /// What it is.
    pub description: &'static str,
    /// Its items.
    pub items: &'static [EnumItem],
}

/// The DefaultExperiment of the model description.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DefaultExperiment {
    /// `startTime` \[s\].
    pub start_time: f64,
    /// `stopTime` \[s\].
    pub stop_time: f64,
    /// `tolerance`, if any.
    pub tolerance: Option<f64>,
    /// `stepSize` \[s\].
    pub step_size: f64,
}

impl DefaultExperiment {
    /// The default experiment with another step size.
    pub const fn with_step(step_size: f64) -> Self {
        Self {
            start_time: 0.0,
            stop_time: 20.0,
            tolerance: None,
            step_size,
        }
    }
}

impl Default for DefaultExperiment {
    fn default() -> Self {
        Self::with_step(1e-3)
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

/// What an event update (the unit's `ModelExchange::event_update`) asks of the importer, besides what the
/// runtime finds itself (whether the continuous states changed: it compares them before and
/// after the update, for `valuesOfContinuousStatesChanged`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EventUpdate {
    /// Another fmi2NewDiscreteStates at the same time instant is needed (event iteration).
    pub new_discrete_states_needed: bool,
    /// The simulation should end here.
    pub terminate_simulation: bool,
    /// The nominals of the continuous states changed.
    pub nominals_changed: bool,
    /// The time of the next time event, if any.
    pub next_event_time: Option<f64>,
}

/// The Model Exchange side of a unit, as the runtime calls it: plain function pointers, made
/// by [`crate::model_exchange::hooks`] from a unit's [`crate::ModelExchange`] declaration and
/// held in [`CoSimModel::MODEL_EXCHANGE`]. `states` names the rows of the continuous states,
/// in the order of the state vector.
pub struct ModelExchangeHooks<M> {
    /// The rows of the continuous states, in the order of the state vector.
    pub states: &'static [&'static str],
    /// The rows `der(<state>)` the runtime appends to the table (value references after it).
    pub derivative_rows: fn() -> Vec<Variable<M>>,
    /// Per state, the states and inputs its derivative depends on (ModelStructure/Derivatives).
    pub derivative_dependencies: fn() -> Vec<Vec<String>>,
    /// The nominal values of the states.
    pub nominals: fn(&mut [f64]),
    /// Takes the time the next evaluation is at.
    pub set_time: fn(&mut M, f64),
    /// Where the state vector is read and written.
    pub state_vector: StateVector<M>,
    /// The derivatives of the states.
    pub derivatives: fn(&M, &mut [f64]) -> Result<(), String>,
    /// Each event indicator's (name, description, declared description), in the order of the
    /// vector.
    pub event_indicator_names: fn() -> Vec<(String, String, String)>,
    /// Whether the unit declares event indicators at all: a constant, so that the
    /// GetEventIndicators of a unit that declares none knows the count (0) without reading the
    /// table.
    pub declares_event_indicators: bool,
    /// The event indicators at the current time, states and inputs.
    pub get_event_indicators: fn(&M, &mut [f64]) -> Result<(), String>,
    /// The event update of fmi2NewDiscreteStates.
    pub event_update: fn(&mut M) -> Result<EventUpdate, String>,
}

/// Where the runtime reads and writes a Model Exchange unit's state vector
/// ([`crate::ModelExchange::STATE_VECTOR`]).
pub enum StateVector<M> {
    /// The rows the unit names as its states, through their declared places: a writer on each
    /// (`.slice(read, write)`, say), or fmi2SetContinuousStates refuses the states. The runtime
    /// copies them itself, as one block when they are consecutive elements of one slice.
    Rows,
    /// The unit's own functions, for states kept elsewhere or checked when set.
    Own {
        /// Fills `x` with the current states (`x.len()` is the number of states).
        get: fn(&M, &mut [f64]),
        /// Takes new states, which the runtime has counted and found finite, or refuses them
        /// with `Err` (fmi2Discard, the old states kept).
        set: fn(&mut M, &[f64]) -> Result<(), String>,
    },
}

impl<M> Clone for StateVector<M> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<M> Copy for StateVector<M> {}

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

    /// Declared enumeration types the table refers to besides those of the rows declared with
    /// [`crate::Family::enumerated`], which the table adds after these
    /// ([`crate::table::Table::enum_types`]).
    fn enum_types() -> Vec<EnumType> {
        Vec::new()
    }

    /// The `DefaultExperiment` (by default 0 to 20 s at 1 ms).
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

    /// Recomputes outputs from the state and the current inputs at `t`, the instance's current
    /// time, which the runtime keeps so that a model need not: in co-simulation the start time
    /// until the first step, then the last communication point (0 again after fmi2Reset); in
    /// Model Exchange the time fmi2SetTime set.
    fn calculate(&mut self, t: f64) {
        let _ = t;
    }

    /// Called after the master changed tunable parameters once the run is prepared (after
    /// exitInitializationMode): validate the set as a whole and apply it. On `Err` the runtime
    /// restores the previous values and refuses the call with the message.
    fn tuned(&mut self) -> Result<(), String> {
        Ok(())
    }

    /// Checks a model read back from a serialized FMU state (fmi2DeSerializeFMUstate): the
    /// bytes passed the envelope's checks but come from outside. The runtime has checked every
    /// declared value as a set would (range, items, finite outputs); here the model checks the
    /// invariants its code relies on that no row states (state it keeps apart, counts within
    /// capacities, parameters as a whole); an `Err` refuses the state with fmi2Error.
    fn check_restored(&self) -> Result<(), String> {
        Ok(())
    }

    /// Advances from `t` to `t + h`. On `Discard` or `Err` the model must keep its last good
    /// state.
    fn do_step(&mut self, t: f64, h: f64) -> Result<StepOutcome, String>;

    /// The Model Exchange side of the unit: `None` (the default) for a co-simulation-only
    /// unit. A unit that implements [`crate::ModelExchange`] declares
    /// `Some(fmi_runtime::model_exchange::hooks::<Self>())`. A constant, so that the runtime's
    /// Model Exchange functions call the unit's equations directly (and inline those marked
    /// `#[inline]`) rather than through pointers read from memory.
    const MODEL_EXCHANGE: Option<ModelExchangeHooks<Self>> = None;

    /// d(output)/d(input) for the value references given, at the current point (state, inputs
    /// and the instance's current time `t`, as [`Self::calculate`] takes it):
    /// `dv_unknown[i] = sum_j d unknown_i / d known_j * dv_known[j]`, where the model knows it
    /// exactly.
    ///
    /// `None` (the default): the model has no derivative of its own, and the runtime takes a
    /// central finite difference through the table, which is right for any model whose outputs
    /// are pure functions of state, inputs and `t`.
    fn directional_derivative(
        &self,
        t: f64,
        unknowns: &[usize],
        knowns: &[usize],
        dv_known: &[f64],
        dv_unknown: &mut [f64],
    ) -> Option<Result<(), String>> {
        let _ = (t, unknowns, knowns, dv_known, dv_unknown);
        None
    }
}
