//! The per-model data built once per process: the variable table, the GUID, and what the
//! run-time checks need from them.
//!
//! A `static` inside a generic function is shared by every instantiation of it, so the cache is
//! one process-wide map from `TypeId` to an immutable, boxed `Table<M>`. It is written once per
//! model type and only read afterwards; instances hold a `&'static Table<M>`, valid until the
//! library is unloaded, when the tables are freed.

use crate::access::{Access, pack};
use crate::model::{CoSimModel, EnumType, VarType, Variable};
use std::any::{Any, TypeId};
use std::collections::HashMap;
use std::sync::{Mutex, OnceLock};

/// What the runtime knows about a model type.
pub struct Table<M: CoSimModel> {
    pub variables: Vec<Variable<M>>,
    pub enum_types: Vec<EnumType>,
    /// One entry per row of `variables`: what the hot get/set checks read.
    pub(crate) access: Vec<Access>,
    guid: OnceLock<String>,
}

impl<M: CoSimModel> Table<M> {
    #[inline]
    pub fn variable(&self, vr: usize) -> Option<&Variable<M>> {
        self.variables.get(vr)
    }

    #[inline]
    pub(crate) fn access(&self, vr: usize) -> Option<&Access> {
        self.access.get(vr)
    }

    /// The GUID the model description carries (computed on first use, outside any lock, so the
    /// generator may itself read [`table`]).
    pub fn guid(&self) -> &str {
        self.guid.get_or_init(model_guid::<M>)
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

fn model_guid<M: CoSimModel>() -> String {
    crate::describe::guid::<M>()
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
            let variables = crate::model_exchange::all_rows::<M>();
            let access = pack(&variables);
            let built: Box<dyn Any + Send + Sync> = Box::new(Table::<M> {
                variables,
                access,
                enum_types: M::enum_types(),
                guid: OnceLock::new(),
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
