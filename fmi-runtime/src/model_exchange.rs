//! The Model Exchange contract (docs/FMI.md section 4a): what a unit declares so that the same
//! binary is also an FMI 2.0 Model Exchange FMU, whose importer integrates it.
//!
//! A unit names its continuous states (rows of its variable table, in the order of the state
//! vector) and gives the derivative function: at the time set last ([`ModelExchange::set_time`]),
//! the states set last and the inputs held, `der(x)`. The runtime derives everything else from
//! that: the rows `der(<state>)` (value references after the unit's own rows, `derivative=`
//! pointing at the state), `ModelStructure/Derivatives`, the `<ModelExchange>` element, the ME
//! state machine and every ME function. A unit whose equations switch (a sign, a mode) declares
//! event indicators ([`ModelExchange::EVENT_INDICATORS`], [`ModelExchange::event_indicators`]):
//! the importer locates their zero crossings and calls fmi2NewDiscreteStates there, which runs
//! [`ModelExchange::event_update`]; by default a unit has none (`nz = 0`) and no discrete
//! states. Like [`crate::model`], this module holds no C and no `unsafe`.

use crate::model::{
    Causality, CoSimModel, ModelExchangeHooks, Place, VarType, Variability, Variable,
};
pub use crate::model::{EventUpdate, StateVector};
pub use crate::rows::{all_rows, derivative_name};

/// The message of a co-simulation call on a Model Exchange instance.
pub const NOT_CO_SIMULATION: &str =
    "the instance was instantiated for Model Exchange; this is a co-simulation function";
/// The message of a Model Exchange call on a co-simulation instance.
pub const NOT_MODEL_EXCHANGE: &str =
    "the instance was instantiated for Co-Simulation; this is a Model Exchange function";

/// What the description says about the derivative of one continuous state.
#[derive(Clone, Debug, PartialEq)]
pub struct StateDerivative {
    /// The description of the row `der(<state>)`.
    pub description: String,
    /// Its type (declared type, unit). With neither, the description gives it the unit of its
    /// state divided by s (`m` -> `m/s`, `degC` -> `K/s`).
    pub var_type: VarType,
    /// The states and inputs it depends on (ModelStructure/Derivatives), by name.
    pub depends_on: Vec<String>,
    /// The inputs and parameters its value depends on in Initialization Mode (its
    /// InitialUnknowns entry), by name.
    pub initial_depends_on: Vec<String>,
}

impl StateDerivative {
    /// A derivative with no declared type or unit of its own (so in its state's unit per
    /// second), depending on `depends_on` (states and inputs) and, in Initialization Mode, on
    /// `initially`.
    pub fn new(description: &str, depends_on: &[&str], initially: &[&str]) -> Self {
        let names = |v: &[&str]| v.iter().map(|s| (*s).to_owned()).collect();
        Self {
            description: description.to_owned(),
            var_type: VarType::real(),
            depends_on: names(depends_on),
            initial_depends_on: names(initially),
        }
    }
}

/// A unit that is also a Model Exchange FMU. The derivative function must be the model code the
/// co-simulation step integrates, evaluated at the time and states given.
pub trait ModelExchange: CoSimModel {
    /// The rows of the continuous states, in the order of the state vector (e.g. `q[1]`, ...).
    /// Each must be a continuous Real output or local of [`CoSimModel::variables`].
    const STATES: &'static [&'static str];

    /// One entry per state of [`Self::STATES`], in that order.
    fn state_derivatives() -> Vec<StateDerivative>;

    /// The nominal value of each state (fmi2GetNominalsOfContinuousStates): by default the
    /// nominal its row declares ([`crate::Family::nominal`]), else 1.
    fn nominals(nominals: &mut [f64]) {
        let table = crate::table::table::<Self>();
        nominals.fill(1.0);
        for (n, &row) in nominals.iter_mut().zip(&table.states) {
            if let Some(VarType::Real {
                nominal: Some(x), ..
            }) = table.variables.get(row).map(|v| &v.var_type)
            {
                *n = *x;
            }
        }
    }

    /// The time the next derivative is evaluated at (fmi2SetTime, and the start time).
    fn set_time(&mut self, t: f64) {
        let _ = t;
    }

    /// Where the state vector is read and written (fmi2GetContinuousStates,
    /// fmi2SetContinuousStates). By default the rows [`Self::STATES`] names, each value through
    /// its row's declared reader and writer (an output declared with `.slice(read, write)`: the
    /// master still cannot set it, only the integrator); [`StateVector::Own`] for states kept
    /// elsewhere or checked when set (a state outside the model's domain refused with `Err`,
    /// which keeps the old states and is answered fmi2Discard with the message).
    const STATE_VECTOR: StateVector<Self> = StateVector::Rows;

    /// The derivatives of the states at the current time, states and held inputs. An `Err` (the
    /// model cannot be evaluated there) is answered fmi2Discard with the message.
    fn derivatives(&self, dx: &mut [f64]) -> Result<(), String>;

    /// The event indicators, declared as the variable table declares a family: a name
    /// (`s[3]` for three, `s` for one) and a description (`{i}` stands for the index). Their
    /// number is `numberOfEventIndicators`; FMI 3.0 also describes each as a variable. None
    /// by default.
    const EVENT_INDICATORS: &'static [(&'static str, &'static str)] = &[];

    /// The event indicators at the current time, states and held inputs (`z.len()` is the
    /// number [`Self::EVENT_INDICATORS`] declares): functions whose sign changes where the equations switch,
    /// so that the importer can locate the switch and enter Event Mode there. An `Err`, or a
    /// non-finite value, is answered fmi2Discard with the message. Nothing by default.
    fn event_indicators(&self, z: &mut [f64]) -> Result<(), String> {
        let _ = z;
        Ok(())
    }

    /// fmi2NewDiscreteStates in Event Mode (after initialization and at every event): update
    /// the discrete state (a mode the equations hold between events), possibly the continuous
    /// states. An `Err` is answered fmi2Error with the message. By default nothing changes.
    fn event_update(&mut self) -> Result<EventUpdate, String> {
        Ok(EventUpdate::default())
    }
}

/// The function pointers the runtime drives a [`ModelExchange`] unit through, for
/// [`CoSimModel::MODEL_EXCHANGE`].
pub const fn hooks<M: ModelExchange>() -> ModelExchangeHooks<M> {
    ModelExchangeHooks {
        states: M::STATES,
        derivative_rows: derivative_rows::<M>,
        derivative_dependencies: derivative_dependencies::<M>,
        nominals: M::nominals,
        set_time: M::set_time,
        state_vector: M::STATE_VECTOR,
        derivatives: M::derivatives,
        event_indicator_names: event_indicator_names::<M>,
        declares_event_indicators: !M::EVENT_INDICATORS.is_empty(),
        get_event_indicators: M::event_indicators,
        event_update: M::event_update,
    }
}

/// Per state, what its derivative depends on (ModelStructure/Derivatives).
fn derivative_dependencies<M: ModelExchange>() -> Vec<Vec<String>> {
    M::state_derivatives()
        .into_iter()
        .map(|d| d.depends_on)
        .collect()
}

/// The event indicators' (name, description, declared description), one per indicator, in
/// the order of `z`.
fn event_indicator_names<M: ModelExchange>() -> Vec<(String, String, String)> {
    M::EVENT_INDICATORS
        .iter()
        .flat_map(|(name, description)| crate::declaration::expand(name, description))
        .collect()
}

/// The derivative of state `k` as its row reads it (NaN when the model cannot evaluate it:
/// fmi2GetReal then refuses the value with its message).
fn derivative_value<M: CoSimModel>(model: &M, k: usize) -> f64 {
    let Some(me) = M::MODEL_EXCHANGE else {
        return f64::NAN;
    };
    let mut dx = vec![0.0; me.states.len()];
    match (me.derivatives)(model, &mut dx) {
        Ok(()) => dx.get(k).copied().unwrap_or(f64::NAN),
        Err(_) => f64::NAN,
    }
}

/// The rows `der(<state>)` of a [`ModelExchange`] unit, computed from its declaration.
fn derivative_rows<M: ModelExchange>() -> Vec<Variable<M>> {
    M::STATES
        .iter()
        .zip(M::state_derivatives())
        .enumerate()
        .map(|(k, (state, d))| Variable {
            name: derivative_name(state),
            template: d.description.clone(),
            description: d.description,
            causality: Causality::Local,
            variability: Variability::Continuous,
            var_type: d.var_type,
            index: k,
            place: Place::Computed {
                read: derivative_value::<M>,
            },
            family: u32::MAX - k as u32,
            depends_on: Vec::new(),
            initial_depends_on: Some(d.initial_depends_on),
        })
        .collect()
}
