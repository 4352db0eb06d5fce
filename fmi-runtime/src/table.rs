//! The per-model data built once per process: the variable table, the GUID, and what the
//! run-time checks need from them.
//!
//! A `static` inside a generic function is shared by every instantiation of it, so the cache is
//! one process-wide map from `TypeId` to an immutable, boxed `Table<M>`. It is written once per
//! model type and only read afterwards; instances hold a `&'static Table<M>`, valid until the
//! library is unloaded, when the tables are freed.

use crate::access::{Access, pack};
use crate::model::{Causality, CoSimModel, EnumType, Place, Value, VarType, Variable};
use std::any::{Any, TypeId};
use std::collections::HashMap;
use std::sync::{Mutex, OnceLock};

/// What the runtime knows about a model type.
pub struct Table<M: CoSimModel> {
    /// Every row, in value-reference order (the unit's, then the derivatives').
    pub variables: Vec<Variable<M>>,
    /// [`CoSimModel::enum_types`], then the types of the rows bound with
    /// [`crate::Family::enumerated`], each once, in the order of their first rows.
    pub enum_types: Vec<EnumType>,
    /// One entry per row of `variables`: what the hot get/set checks read.
    pub(crate) access: Vec<Access<M>>,
    /// For a Model Exchange unit, the row of each continuous state, in state-vector order.
    pub(crate) states: Vec<usize>,
    /// The FMI 3.0 variables over the rows, or why the rows do not form them.
    pub layout: Result<crate::arrays::Layout, String>,
    guid: OnceLock<String>,
    token: OnceLock<String>,
    identity: OnceLock<String>,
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

/// Every table built in this process (one per model type), owned here until the library is
/// unloaded. Nothing in it allocates until the first table is built.
static REGISTRY: Mutex<Option<HashMap<TypeId, Box<dyn Any + Send + Sync>>>> = Mutex::new(None);

fn with_registry<R>(f: impl FnOnce(&mut HashMap<TypeId, Box<dyn Any + Send + Sync>>) -> R) -> R {
    let mut guard = match REGISTRY.lock() {
        Ok(g) => g,
        Err(poisoned) => poisoned.into_inner(),
    };
    f(guard.get_or_insert_with(HashMap::new))
}

/// Frees every table when the library is unloaded (dlclose) or the process ends, so a master
/// that loads and unloads a unit many times leaks nothing. By then no instance exists: a master
/// frees its instances before it unloads the library, and no code of the library runs after.
#[cfg(target_os = "linux")]
#[used]
#[unsafe(link_section = ".fini_array")]
static RELEASE_TABLES: extern "C" fn() = release_tables;

#[cfg(target_os = "linux")]
extern "C" fn release_tables() {
    let taken = match REGISTRY.lock() {
        Ok(mut g) => g.take(),
        Err(poisoned) => poisoned.into_inner().take(),
    };
    drop(taken);
}

/// The table of `M`, built on first use.
pub fn table<M: CoSimModel>() -> &'static Table<M> {
    let id = TypeId::of::<M>();
    let found = with_registry(|map| map.get(&id).map(|e| &**e as *const (dyn Any + Send + Sync)));
    let entry = match found {
        Some(e) => e,
        None => {
            // Built without the lock held: `M::variables()` is the unit's code. Two threads may
            // race to build; the first insert wins and the other copy is dropped.
            let variables = crate::rows::all_rows::<M>();
            let access = pack(&variables);
            let enum_types = crate::rows::bound_enum_types(M::enum_types(), &variables);
            let states = M::model_exchange()
                .map(|me| {
                    let row = |name: &&str| variables.iter().position(|v| v.name == *name);
                    me.states
                        .iter()
                        .map(|s| row(s).unwrap_or(usize::MAX))
                        .collect()
                })
                .unwrap_or_default();
            let indicators = M::model_exchange()
                .map(|me| (me.event_indicator_names)())
                .unwrap_or_default();
            let layout = crate::arrays::Layout::new(&variables, &indicators);
            let built: Box<dyn Any + Send + Sync> = Box::new(Table::<M> {
                layout,
                variables,
                access,
                states,
                enum_types,
                guid: OnceLock::new(),
                token: OnceLock::new(),
                identity: OnceLock::new(),
            });
            with_registry(|map| &**map.entry(id).or_insert(built) as *const (dyn Any + Send + Sync))
        }
    };
    // SAFETY: the entry is boxed, never replaced or removed while the library is loaded (entries
    // are only inserted), so its address stays valid until `release_tables` runs at unload, after
    // which no code of this library, and so no holder of this reference, runs any more.
    let entry: &'static (dyn Any + Send + Sync) = unsafe { &*entry };
    match entry.downcast_ref::<Table<M>>() {
        Some(t) => t,
        None => unreachable!("the registry entry of a TypeId holds that type"),
    }
}
