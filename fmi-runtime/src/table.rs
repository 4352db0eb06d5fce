//! The per-model data built once per process: the variable table, the GUID, and what the
//! run-time checks need from them.
//!
//! The tables are kept in the process-wide registry of `abi::registry`, extended once per
//! model type and only read afterwards, without a lock (code that holds no instance, such as the
//! default nominals, looks its table up there); instances hold a
//! `&'static Table<M>`, valid until the library is unloaded, when the tables are freed.

use crate::access::{Access, pack};
use crate::model::{Causality, CoSimModel, EnumType, Place, Value, VarType, Variable};
use std::sync::OnceLock;

/// What the runtime knows about a model type.
pub struct Table<M: CoSimModel> {
    /// Every row, in value-reference order (the unit's, then the derivatives').
    pub variables: Vec<Variable<M>>,
    /// [`CoSimModel::enum_types`], then the types of the rows bound with
    /// [`crate::Family::enumerated`], each once, in the order of their first rows.
    pub enum_types: Vec<EnumType>,
    /// One entry per row of `variables`: what the hot get/set checks read.
    pub(crate) access: Vec<Access<M>>,
    /// The number of event indicators a Model Exchange unit declares
    /// ([`crate::ModelExchange::EVENT_INDICATORS`], expanded once).
    pub(crate) event_indicators: usize,
    /// For a Model Exchange unit, the row of each continuous state, in state-vector order.
    pub(crate) states: Vec<usize>,
    /// The continuous states as consecutive elements of one declared slice, when they are: the
    /// runtime then copies the states of [`crate::StateVector::Rows`] as one block.
    pub(crate) state_block: Option<StateBlock<M>>,
    /// The FMI 3.0 variables over the rows, or why the rows do not form them.
    pub layout: Result<crate::arrays::Layout, String>,
    guid: OnceLock<String>,
    token: OnceLock<String>,
    identity: OnceLock<String>,
}

/// Where the continuous states are when they are consecutive elements of one declared slice:
/// the slice's reader and writer (`None`: the states have none) and the first state's element.
pub(crate) struct StateBlock<M> {
    read: fn(&M) -> &[f64],
    write: Option<fn(&mut M) -> &mut [f64]>,
    start: usize,
}

impl<M> StateBlock<M> {
    /// The block of the state rows `states`, if they are consecutive elements of one slice:
    /// rows of one declaration (so of one place) with consecutive indices.
    fn of(variables: &[Variable<M>], states: &[usize]) -> Option<Self> {
        let first = variables.get(*states.first()?)?;
        let Place::Reals { read, write } = first.place else {
            return None;
        };
        let consecutive = states.iter().enumerate().all(|(k, &row)| {
            variables.get(row).is_some_and(|v| {
                v.family == first.family
                    && v.index == first.index + k
                    && matches!(v.place, Place::Reals { .. })
            })
        });
        consecutive.then_some(Self {
            read,
            write,
            start: first.index,
        })
    }
}

impl<M: CoSimModel> Table<M> {
    /// The row of value reference `vr`.
    #[inline]
    pub fn variable(&self, vr: usize) -> Option<&Variable<M>> {
        self.variables.get(vr)
    }

    #[inline]
    pub(crate) fn access(&self, vr: usize) -> Option<&Access<M>> {
        self.access.get(vr)
    }

    /// FMI 3.0: the first row of the variables `vrs` when their elements are consecutive rows,
    /// `n_values` in all (a scalar, an array, or several variables one after another): the
    /// call is then one on the rows `first..first + n_values`. `None` for every other call (an
    /// unknown reference, an element of an array, `time`, an event indicator, a wrong count),
    /// which [`crate::arrays::Layout::expand`] then takes and words.
    #[inline]
    pub(crate) fn run3(&self, vrs: &[u32], n_values: usize) -> Option<u32> {
        let &first = vrs.first()?;
        let mut next = first as usize;
        for &vr in vrs {
            let n = self.access.get(vr as usize)?.elements as usize;
            if n == 0 || vr as usize != next {
                return None;
            }
            next += n;
        }
        (next - first as usize == n_values).then_some(first)
    }

    /// The GUID the model description carries (computed on first use, outside any lock, so the
    /// generator may itself read [`table`]).
    pub fn guid(&self) -> &str {
        self.guid.get_or_init(crate::describe::guid::<M>)
    }

    /// What a serialized FMU state of this build carries to be recognised: the GUID and the
    /// fingerprint of the state's layout (a build with another state type, same description,
    /// has another one).
    pub fn state_identity(&self) -> &str {
        self.identity.get_or_init(|| {
            let layout = crate::fingerprint::layout(&M::new(None));
            format!("{} layout {layout:08x}", self.guid())
        })
    }

    /// The instantiationToken the FMI 3.0 description carries (computed on first use, as the
    /// GUID).
    pub fn instantiation_token(&self) -> &str {
        self.token
            .get_or_init(crate::describe::instantiation_token::<M>)
    }

    /// The items of an enumeration variable's declared type, if it has one the table declares.
    pub fn enum_type(&self, var: &Variable<M>) -> Option<&EnumType> {
        match var.var_type {
            VarType::Enumeration { declared_type } => {
                self.enum_types.iter().find(|e| e.name == declared_type)
            }
            _ => None,
        }
    }
}

impl<M: CoSimModel> Table<M> {
    /// The current continuous states into `x` (one value per state) from the state rows:
    /// [`crate::StateVector::Rows`].
    #[inline]
    pub(crate) fn continuous_states(&self, model: &M, x: &mut [f64]) {
        if let Some(b) = &self.state_block
            && let Some(block) = (b.read)(model).get(b.start..b.start + x.len())
        {
            copy_states(x, block);
            return;
        }
        for (x, &row) in x.iter_mut().zip(&self.states) {
            *x = self.variables.get(row).map_or(f64::NAN, |v| v.real(model));
        }
    }

    /// Stores new continuous states (one value per state) through the writers of the state
    /// rows: [`crate::StateVector::Rows`]. `Err` when a state row has no writer.
    #[inline]
    pub(crate) fn set_continuous_states(&self, model: &mut M, x: &[f64]) -> Result<(), String> {
        if let Some(StateBlock {
            write: Some(write),
            start,
            ..
        }) = self.state_block
            && let Some(block) = write(model).get_mut(start..start + x.len())
        {
            copy_states(block, x);
            return Ok(());
        }
        self.store_states(model, x)
    }

    /// [`Self::set_continuous_states`] row by row (out of line: states that are not one block,
    /// or a refusal). Cold: a unit whose states are one block, the usual declaration, never
    /// comes here, and one whose states are not pays for the rows' writers far more than for
    /// the branch.
    #[cold]
    #[inline(never)]
    fn store_states(&self, model: &mut M, x: &[f64]) -> Result<(), String> {
        let rows = || self.states.iter().map(|&row| &self.variables[row]);
        if let Some(fixed) = rows().find(|v| !v.writable()) {
            return Err(format!(
                "the state {} is declared without a writer: a unit whose states are not \
                 written through their rows declares ModelExchange::STATE_VECTOR as \
                 StateVector::Own",
                fixed.name
            ));
        }
        for (&x, var) in x.iter().zip(rows()) {
            var.store(model, &Value::Real(x));
        }
        Ok(())
    }

    /// Whether `v` is a value the row `var` (value reference `vr`) accepts: of its type,
    /// finite, within its range, an item of its enumeration. The one check of every value set,
    /// whoever sets it; the refusal names the variable and what it allows.
    pub fn check_value(&self, vr: u32, var: &Variable<M>, v: &Value) -> Result<(), String> {
        let who = || format!("variable {} (vr {vr})", var.name);
        match (&var.var_type, v) {
            (
                VarType::Real {
                    min,
                    max,
                    min_exclusive,
                    ..
                },
                Value::Real(x),
            ) => {
                if !x.is_finite() {
                    return Err(format!("{}: value {x} is not finite", who()));
                }
                let low = min.is_some_and(|m| *x < m || (*min_exclusive && *x <= m));
                if low || max.is_some_and(|m| *x > m) {
                    let (lo, hi) = (min.map(short), max.map(short));
                    let rule = match (lo, hi) {
                        (Some(lo), Some(hi)) if *min_exclusive => format!("in ({lo}, {hi}]"),
                        (Some(lo), Some(hi)) => format!("in [{lo}, {hi}]"),
                        (Some(lo), None) if *min_exclusive => format!("> {lo}"),
                        (Some(lo), None) => format!(">= {lo}"),
                        (None, Some(hi)) => format!("<= {hi}"),
                        (None, None) => "finite".to_owned(),
                    };
                    return Err(format!(
                        "{}: value {} is out of range: must be {rule}",
                        who(),
                        short(*x)
                    ));
                }
            }
            (VarType::Integer { min, max }, Value::Integer(x)) => {
                if min.is_some_and(|m| *x < m) || max.is_some_and(|m| *x > m) {
                    let bound = |b: &Option<i32>| b.map_or(String::new(), |b| b.to_string());
                    return Err(format!(
                        "{}: value {x} is out of range: must be an integer in {}..={}",
                        who(),
                        bound(min),
                        bound(max)
                    ));
                }
            }
            (VarType::Enumeration { declared_type }, Value::Integer(x)) => {
                if let Some(e) = self.enum_type(var)
                    && !e.items.iter().any(|it| it.value == *x)
                {
                    let allowed: Vec<String> = e
                        .items
                        .iter()
                        .map(|it| format!("{} ({})", it.value, it.name))
                        .collect();
                    return Err(format!(
                        "{}: {x} is not an item of {declared_type}; allowed: {}",
                        who(),
                        allowed.join(", ")
                    ));
                }
            }
            (VarType::Boolean, Value::Boolean(_)) | (VarType::String, Value::String(_)) => {}
            (VarType::Enumeration { .. }, _) => {
                return Err(format!(
                    "{} is an Enumeration (Integer) variable, got {v:?}",
                    who()
                ));
            }
            (t, _) => {
                return Err(format!(
                    "{} is a {} variable, got {v:?}",
                    who(),
                    t.type_name()
                ));
            }
        }
        Ok(())
    }

    /// Whether a model read back from a serialized FMU state holds only values its declaration
    /// allows: every parameter and input as [`Self::check_value`] checks a set, every Real
    /// output finite. The model's own [`CoSimModel::check_restored`] checks the rest.
    pub fn check_restored(&self, model: &M) -> Result<(), String> {
        for (vr, var) in self.variables.iter().enumerate() {
            if matches!(var.place, Place::Computed { .. }) {
                continue; // not state: computed from what the other rows hold
            }
            let v = var.get(model);
            match (&var.causality, &v) {
                (Causality::Parameter | Causality::Input, _) => {
                    self.check_value(vr as u32, var, &v)?
                }
                (_, Value::Real(x)) if !x.is_finite() => {
                    return Err(format!("variable {} holds {x}", var.name));
                }
                _ => {}
            }
        }
        model.check_restored()
    }

    /// The value reference of the variable called `name`.
    pub fn reference(&self, name: &str) -> Option<usize> {
        self.variables.iter().position(|v| v.name == name)
    }

    /// Checks `v` as [`Self::check_value`] does and stores it in the row `vr` of the model: what
    /// a set does apart from the instance's permissions (state, causality, variability), for
    /// in-process callers that hold a bare model (tests, the finite differences).
    pub fn set(&self, model: &mut M, vr: usize, v: Value) -> Result<(), String> {
        let var = self
            .variables
            .get(vr)
            .ok_or_else(|| format!("unknown value reference {vr}"))?;
        self.check_value(vr as u32, var, &v)?;
        if var.store(model, &v) {
            Ok(())
        } else {
            Err(format!("variable {} cannot be set", var.name))
        }
    }
}

/// A bound as a reader wants it: `0`, `1000`, `1.5717277847026288e-162`.
fn short(x: f64) -> String {
    if x.fract() == 0.0 && x.abs() < 1e15 {
        format!("{x}")
    } else {
        format!("{x:?}")
    }
}

/// The table of `M`, built on first use: after that, a walk of a list of one or two entries
/// (the runtime's registry, `abi::registry`).
#[inline]
pub fn table<M: CoSimModel>() -> &'static Table<M> {
    match crate::abi::registry::get::<Table<M>>() {
        Some(table) => table,
        None => build::<M>(),
    }
}

/// Builds the table of `M` and registers it (the first of two racing builds wins).
#[cold]
#[inline(never)]
fn build<M: CoSimModel>() -> &'static Table<M> {
    // Built without the lock held: `M::variables()` is the unit's code.
    let variables = crate::rows::all_rows::<M>();
    let mut access = pack(&variables);
    let enum_types = crate::rows::bound_enum_types(M::enum_types(), &variables);
    let me = M::MODEL_EXCHANGE;
    let states: Vec<usize> = me
        .map(|me| {
            let row = |name: &&str| variables.iter().position(|v| v.name == *name);
            me.states
                .iter()
                .map(|s| row(s).unwrap_or(usize::MAX))
                .collect()
        })
        .unwrap_or_default();
    let indicators = me
        .map(|me| (me.event_indicator_names)())
        .unwrap_or_default();
    let layout = crate::arrays::Layout::new(&variables, &indicators);
    if let Ok(layout) = &layout {
        for v in &layout.vars {
            if let crate::arrays::Source::Rows { first } = v.source {
                access[first].elements = u32::try_from(v.count()).unwrap_or(0);
            }
        }
        crate::access::mark_scalar_runs(&mut access);
    }
    let state_block = StateBlock::of(&variables, &states);
    crate::abi::registry::insert(Table::<M> {
        layout,
        variables,
        access,
        event_indicators: indicators.len(),
        states,
        state_block,
        enum_types,
        guid: OnceLock::new(),
        token: OnceLock::new(),
        identity: OnceLock::new(),
    })
}

/// `from` into `to` (of the same length): a state vector of a few values element by element,
/// which costs less than the call to memcpy a slice copy makes; a long one by that copy.
#[inline]
fn copy_states(to: &mut [f64], from: &[f64]) {
    const FEW: usize = 8;
    if to.len() <= FEW {
        for (t, f) in to.iter_mut().zip(from) {
            *t = *f;
        }
    } else {
        to.copy_from_slice(from);
    }
}
