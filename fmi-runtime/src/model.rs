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
    /// [`check_real_fast_paths`] tests that the two paths agree.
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
    /// [`check_real_fast_paths`] tests.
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

    /// d(output)/d(input) for the value references given, at the current point:
    /// `dv_unknown[i] = sum_j d unknown_i / d known_j * dv_known[j]`.
    ///
    /// The default is a central finite difference through the table, which is right for any
    /// model whose outputs are pure functions of state and inputs; override it with the exact
    /// derivative where one is known.
    fn directional_derivative(
        &self,
        unknowns: &[usize],
        knowns: &[usize],
        dv_known: &[f64],
        dv_unknown: &mut [f64],
    ) -> Result<(), String> {
        crate::derivative::central_difference(self, unknowns, knowns, dv_known, dv_unknown)
    }
}

/// Checks that a model's [`CoSimModel::get_real_fast`] and [`CoSimModel::set_real_fast`] agree
/// with the getters and setters of its table on `model`: for every Real row the fast getter (when
/// it answers) returns the getter's value bit for bit, and the fast setter (when it answers),
/// given each of `probes` that the runtime lets through (finite, within the row's `min`/`max`:
/// the only values it ever hands to the fast setter), answers as the setter does and leaves the
/// same model (compared through serde) behind. Meant for a unit's tests; the error names the first row that differs.
pub fn check_real_fast_paths<M: CoSimModel>(model: &M, probes: &[f64]) -> Result<(), String> {
    let rows = M::variables();
    for (vr, var) in rows.iter().enumerate() {
        if !matches!(var.var_type, VarType::Real { .. }) {
            continue;
        }
        if let Some(x) = model.get_real_fast(vr) {
            match (var.get)(model, var.index) {
                Value::Real(y) if y.to_bits() == x.to_bits() => {}
                other => {
                    return Err(format!(
                        "{} (vr {vr}): get_real_fast gives {x}, the getter {other:?}",
                        var.name
                    ));
                }
            }
        }
        // The values the runtime lets through: its own packed check of the row.
        let access = crate::access::Access::of(var);
        for &p in probes.iter().filter(|p| access.accepts(**p)) {
            let mut fast = model.clone();
            let Some(r_fast) = fast.set_real_fast(vr, p) else {
                continue;
            };
            let Some(set) = var.set else {
                return Err(format!(
                    "{} (vr {vr}): set_real_fast answers for a row without a setter",
                    var.name
                ));
            };
            let mut slow = model.clone();
            let r_slow = set(&mut slow, var.index, Value::Real(p));
            if r_fast != r_slow {
                return Err(format!(
                    "{} (vr {vr}) = {p}: set_real_fast answers {r_fast:?}, the setter {r_slow:?}",
                    var.name
                ));
            }
            if state_bytes(&fast)? != state_bytes(&slow)? {
                return Err(format!(
                    "{} (vr {vr}) = {p}: set_real_fast leaves a different model than the setter",
                    var.name
                ));
            }
        }
    }
    check_real_blocks(model, probes)
}

/// The model's serialized state, to compare two models by.
fn state_bytes<M: CoSimModel>(m: &M) -> Result<Vec<u8>, String> {
    postcard::to_allocvec(m).map_err(|e| format!("serialize: {e}"))
}

/// Every Real row's value as its getter reads it, bit for bit.
fn real_readings<M: CoSimModel>(model: &M, rows: &[Variable<M>]) -> Vec<u64> {
    rows.iter()
        .filter_map(|var| match (var.get)(model, var.index) {
            Value::Real(x) => Some(x.to_bits()),
            _ => None,
        })
        .collect()
}

/// The block half of [`check_real_fast_paths`]: for every run `first..first + len` of Real rows
/// where [`CoSimModel::real_block`] answers, the slice is `len` long and each value is the
/// getter's, bit for bit; where [`CoSimModel::real_block_mut`] answers, writing each probe the
/// runtime lets through into each slot leaves the same model, and after a calculation the same
/// readings of every Real row, as the row's setter.
fn check_real_blocks<M: CoSimModel>(model: &M, probes: &[f64]) -> Result<(), String> {
    let rows = M::variables();
    let is_real = |vr: usize| matches!(rows[vr].var_type, VarType::Real { .. });
    for first in 0..rows.len() {
        let reals = (first..rows.len()).take_while(|&vr| is_real(vr)).count();
        for len in 1..=reals {
            let name = |k: usize| &rows[first + k].name;
            if let Some(block) = model.real_block(first, len) {
                if block.len() != len {
                    return Err(format!(
                        "real_block({first}, {len}) is {} long",
                        block.len()
                    ));
                }
                for (k, &x) in block.iter().enumerate() {
                    let var = &rows[first + k];
                    match (var.get)(model, var.index) {
                        Value::Real(y) if y.to_bits() == x.to_bits() => {}
                        other => {
                            return Err(format!(
                                "{} (vr {}): real_block({first}, {len}) gives {x}, the getter {other:?}",
                                name(k),
                                first + k
                            ));
                        }
                    }
                }
            }
            let mut probe_model = model.clone();
            let Some(slots) = probe_model.real_block_mut(first, len).map(|b| b.len()) else {
                continue;
            };
            if slots != len {
                return Err(format!("real_block_mut({first}, {len}) is {slots} long"));
            }
            for k in 0..len {
                let var = &rows[first + k];
                let Some(set) = var.set else {
                    return Err(format!(
                        "{} (vr {}): real_block_mut answers for a row without a setter",
                        var.name,
                        first + k
                    ));
                };
                let access = crate::access::Access::of(var);
                for &p in probes.iter().filter(|p| access.accepts(**p)) {
                    let mut fast = model.clone();
                    if let Some(block) = fast.real_block_mut(first, len) {
                        block[k] = p;
                    }
                    let mut slow = model.clone();
                    let r_slow = set(&mut slow, var.index, Value::Real(p));
                    // The runtime calculates before the next read: the readings must agree too
                    // (they depend on fields the serialized state may leave out).
                    fast.calculate();
                    slow.calculate();
                    if r_slow.is_err()
                        || state_bytes(&fast)? != state_bytes(&slow)?
                        || real_readings(&fast, &rows) != real_readings(&slow, &rows)
                    {
                        return Err(format!(
                            "{} (vr {}) = {p}: a real_block_mut({first}, {len}) write differs \
                             from the setter ({r_slow:?})",
                            var.name,
                            first + k
                        ));
                    }
                }
            }
        }
    }
    Ok(())
}
