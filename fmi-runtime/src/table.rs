//! The per-model data built once per process: the variable table, the GUID, and what the
//! run-time checks need from them.
//!
//! A `static` inside a generic function is shared by every instantiation of it, so the cache is
//! one process-wide map from `TypeId` to a leaked, immutable `Table<M>`. It is written once per
//! model type and only read afterwards; instances hold the `&'static Table<M>`.

use crate::model::{CoSimModel, EnumType, VarType, Variable};
use std::any::{Any, TypeId};
use std::collections::HashMap;
use std::sync::{Mutex, OnceLock};

/// What the runtime knows about a model type.
pub struct Table<M: CoSimModel> {
    pub variables: Vec<Variable<M>>,
    pub enum_types: Vec<EnumType>,
    guid: OnceLock<String>,
}

impl<M: CoSimModel> Table<M> {
    pub fn variable(&self, vr: usize) -> Option<&Variable<M>> {
        self.variables.get(vr)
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

type Registry = Mutex<HashMap<TypeId, &'static (dyn Any + Send + Sync)>>;

fn registry() -> &'static Registry {
    static REGISTRY: OnceLock<Registry> = OnceLock::new();
    REGISTRY.get_or_init(|| Mutex::new(HashMap::new()))
}

fn lookup(id: TypeId) -> Option<&'static (dyn Any + Send + Sync)> {
    let map = match registry().lock() {
        Ok(m) => m,
        Err(poisoned) => poisoned.into_inner(),
    };
    map.get(&id).copied()
}

/// The table of `M`, built on first use.
pub fn table<M: CoSimModel>() -> &'static Table<M> {
    let id = TypeId::of::<M>();
    let entry = match lookup(id) {
        Some(e) => e,
        None => {
            // Built without the lock held: `M::variables()` is the unit's code. Two threads may
            // race to build; the first insert wins and the other copy is dropped.
            let built = Box::new(Table::<M> {
                variables: M::variables(),
                enum_types: M::enum_types(),
                guid: OnceLock::new(),
            });
            let mut map = match registry().lock() {
                Ok(m) => m,
                Err(poisoned) => poisoned.into_inner(),
            };
            *map.entry(id)
                .or_insert_with(|| Box::leak(built) as &'static (dyn Any + Send + Sync))
        }
    };
    match entry.downcast_ref::<Table<M>>() {
        Some(t) => t,
        None => unreachable!("the registry entry of a TypeId holds that type"),
    }
}
