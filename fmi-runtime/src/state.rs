//! The FMI 2.0 state machines of co-simulation and Model Exchange: the states and, per function,
//! the set of states in which a call is allowed (the tables of docs/FMI.md sections 4 and 4a,
//! one bitmask per function). The two interfaces share Instantiated, InitializationMode,
//! Terminated, Error and Fatal; EventMode and ContinuousTimeMode are Model Exchange's own, the
//! step states co-simulation's, so a function of one interface is never allowed in a state only
//! the other reaches (the shared states are told apart by the instance's interface).

/// Declares a fieldless enum from one list of its variants, with `ALL` (every variant, in
/// order) and `name()` (the variant's name after `prefix`: the name FMI writes).
macro_rules! listed_enum {
    ($(#[$meta:meta])* pub enum $name:ident, prefix $prefix:literal {
        $($(#[$vmeta:meta])* $variant:ident,)*
    }) => {
        $(#[$meta])*
        pub enum $name {
            $($(#[$vmeta])* $variant,)*
        }

        impl $name {
            /// Every variant, in the order of the list.
            pub const ALL: [$name; [$(stringify!($variant)),*].len()] = [$($name::$variant),*];

            /// The name FMI writes, e.g. `fmi2DoStep` or `StepComplete`.
            pub fn name(self) -> &'static str {
                match self {
                    $($name::$variant => concat!($prefix, stringify!($variant)),)*
                }
            }
        }
    };
}

listed_enum! {
    /// States of a co-simulation slave.
    #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
    #[repr(u8)]
    pub enum State, prefix "" {
        // In the order of their discriminants (0, 1, ...): `from_u8` reads `ALL`.
        StartAndEnd,
        Instantiated,
        InitializationMode,
        StepComplete,
        /// Asynchronous steps only: these units never enter it.
        StepInProgress,
        /// After fmi2DoStep answered fmi2Discard.
        StepFailed,
        StepCanceled,
        Terminated,
        Error,
        Fatal,
        /// Model Exchange: after fmi2ExitInitializationMode and fmi2EnterEventMode.
        EventMode,
        /// Model Exchange: after fmi2EnterContinuousTimeMode, while the importer integrates.
        ContinuousTimeMode,
    }
}

impl State {
    /// After exitInitializationMode, while the run goes on (co-simulation steps, or Model
    /// Exchange's event and continuous-time modes): a parameter set now changes a prepared run.
    pub fn is_running(self) -> bool {
        matches!(
            self,
            State::StepComplete | State::EventMode | State::ContinuousTimeMode
        )
    }

    /// Whether only a Model Exchange instance reaches the state.
    pub const fn is_model_exchange_only(self) -> bool {
        matches!(self, State::EventMode | State::ContinuousTimeMode)
    }

    /// Whether only a co-simulation instance reaches the state.
    pub const fn is_co_simulation_only(self) -> bool {
        matches!(
            self,
            State::StepComplete | State::StepInProgress | State::StepFailed | State::StepCanceled
        )
    }

    #[inline]
    pub const fn bit(self) -> u16 {
        1 << (self as u8)
    }

    pub fn from_u8(v: u8) -> Option<State> {
        State::ALL.get(v as usize).copied()
    }
}

impl std::fmt::Display for State {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

const fn mask(states: &[State]) -> u16 {
    let mut m = 0;
    let mut i = 0;
    while i < states.len() {
        m |= states[i].bit();
        i += 1;
    }
    m
}

use State::*;

const EVERY: u16 = mask(&State::ALL);
const LIVE: u16 = mask(&[
    Instantiated,
    InitializationMode,
    StepComplete,
    StepFailed,
    StepCanceled,
    Terminated,
    Error,
    EventMode,
    ContinuousTimeMode,
]);
const READABLE: u16 = mask(&[
    InitializationMode,
    StepComplete,
    StepFailed,
    StepCanceled,
    Terminated,
    Error,
    EventMode,
    ContinuousTimeMode,
]);
const SETTABLE: u16 = mask(&[
    Instantiated,
    InitializationMode,
    StepComplete,
    EventMode,
    ContinuousTimeMode,
]);
/// Model Exchange: where the model's equations may be evaluated (derivatives, states).
const EVALUABLE: u16 = mask(&[
    InitializationMode,
    EventMode,
    ContinuousTimeMode,
    Terminated,
    Error,
]);
const STATUS: u16 = mask(&[StepComplete, StepInProgress, StepFailed, Terminated]);

listed_enum! {
    /// Every function of the FMI 2.0 co-simulation and Model Exchange interfaces.
    #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
    pub enum Func, prefix "fmi2" {
        GetTypesPlatform,
        GetVersion,
        SetDebugLogging,
        Instantiate,
        FreeInstance,
        SetupExperiment,
        EnterInitializationMode,
        ExitInitializationMode,
        Terminate,
        Reset,
        GetReal,
        GetInteger,
        GetBoolean,
        GetString,
        SetReal,
        SetInteger,
        SetBoolean,
        SetString,
        GetFMUstate,
        SetFMUstate,
        FreeFMUstate,
        SerializedFMUstateSize,
        SerializeFMUstate,
        DeSerializeFMUstate,
        GetDirectionalDerivative,
        SetRealInputDerivatives,
        GetRealOutputDerivatives,
        DoStep,
        CancelStep,
        GetStatus,
        GetRealStatus,
        GetIntegerStatus,
        GetBooleanStatus,
        GetStringStatus,
        // Model Exchange
        SetTime,
        SetContinuousStates,
        GetDerivatives,
        GetEventIndicators,
        GetContinuousStates,
        GetNominalsOfContinuousStates,
        EnterEventMode,
        NewDiscreteStates,
        EnterContinuousTimeMode,
        CompletedIntegratorStep,
    }
}

impl Func {
    /// The functions of the Model Exchange interface only.
    pub const fn is_model_exchange_only(self) -> bool {
        matches!(
            self,
            Func::SetTime
                | Func::SetContinuousStates
                | Func::GetDerivatives
                | Func::GetEventIndicators
                | Func::GetContinuousStates
                | Func::GetNominalsOfContinuousStates
                | Func::EnterEventMode
                | Func::NewDiscreteStates
                | Func::EnterContinuousTimeMode
                | Func::CompletedIntegratorStep
        )
    }

    /// The functions of the co-simulation interface only.
    pub const fn is_co_simulation_only(self) -> bool {
        matches!(
            self,
            Func::SetRealInputDerivatives
                | Func::GetRealOutputDerivatives
                | Func::DoStep
                | Func::CancelStep
                | Func::GetStatus
                | Func::GetRealStatus
                | Func::GetIntegerStatus
                | Func::GetBooleanStatus
                | Func::GetStringStatus
        )
    }

    /// The states in which the function may be called, as a bitmask of [`State::bit`].
    #[inline]
    pub const fn allowed(self) -> u16 {
        match self {
            Func::GetTypesPlatform | Func::GetVersion => EVERY,
            Func::SetDebugLogging => EVERY & !StartAndEnd.bit() & !Fatal.bit(),
            Func::Instantiate => StartAndEnd.bit(),
            Func::FreeInstance
            | Func::Reset
            | Func::GetFMUstate
            | Func::SetFMUstate
            | Func::FreeFMUstate
            | Func::SerializedFMUstateSize
            | Func::SerializeFMUstate
            | Func::DeSerializeFMUstate => LIVE,
            Func::SetupExperiment | Func::EnterInitializationMode => Instantiated.bit(),
            Func::ExitInitializationMode => InitializationMode.bit(),
            Func::Terminate => mask(&[StepComplete, StepFailed, EventMode, ContinuousTimeMode]),
            Func::GetReal
            | Func::GetInteger
            | Func::GetBoolean
            | Func::GetString
            | Func::GetDirectionalDerivative => READABLE,
            Func::SetReal | Func::SetInteger | Func::SetBoolean | Func::SetString => SETTABLE,
            Func::SetRealInputDerivatives => {
                mask(&[Instantiated, InitializationMode, StepComplete])
            }
            Func::GetRealOutputDerivatives => {
                mask(&[StepComplete, StepFailed, StepCanceled, Terminated, Error])
            }
            Func::DoStep => StepComplete.bit(),
            Func::CancelStep => StepInProgress.bit(),
            Func::GetStatus
            | Func::GetRealStatus
            | Func::GetIntegerStatus
            | Func::GetBooleanStatus
            | Func::GetStringStatus => STATUS,
            Func::SetTime => mask(&[EventMode, ContinuousTimeMode]),
            Func::SetContinuousStates => ContinuousTimeMode.bit(),
            Func::GetDerivatives | Func::GetEventIndicators | Func::GetContinuousStates => {
                EVALUABLE
            }
            Func::GetNominalsOfContinuousStates => EVALUABLE | Instantiated.bit(),
            Func::EnterEventMode => mask(&[EventMode, ContinuousTimeMode]),
            Func::NewDiscreteStates | Func::EnterContinuousTimeMode => EventMode.bit(),
            Func::CompletedIntegratorStep => ContinuousTimeMode.bit(),
        }
    }

    #[inline]
    pub const fn is_allowed_in(self, state: State) -> bool {
        self.allowed() & state.bit() != 0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spot_checks_of_the_table() {
        assert!(Func::DoStep.is_allowed_in(StepComplete));
        assert!(!Func::DoStep.is_allowed_in(StepFailed));
        assert!(!Func::DoStep.is_allowed_in(Instantiated));
        assert!(Func::GetReal.is_allowed_in(Error));
        assert!(!Func::GetReal.is_allowed_in(Instantiated));
        assert!(!Func::SetReal.is_allowed_in(Terminated));
        assert!(Func::Reset.is_allowed_in(Error));
        assert!(!Func::Reset.is_allowed_in(Fatal));
        assert!(!Func::SetDebugLogging.is_allowed_in(Fatal));
        assert!(Func::SetDebugLogging.is_allowed_in(StepInProgress));
        assert!(Func::CancelStep.allowed() == StepInProgress.bit());
        assert!(Func::Terminate.is_allowed_in(StepFailed));
        assert!(!Func::GetRealOutputDerivatives.is_allowed_in(InitializationMode));
        for f in Func::ALL {
            assert!(f.name().starts_with("fmi2"));
            // Nothing but the version queries is allowed once Fatal.
            let every = matches!(f, Func::GetTypesPlatform | Func::GetVersion);
            assert_eq!(f.is_allowed_in(Fatal), every, "{}", f.name());
        }
        for (i, s) in State::ALL.iter().enumerate() {
            assert_eq!(State::from_u8(i as u8), Some(*s));
        }
        assert_eq!(State::from_u8(12), None);
        // A function of one interface is never allowed in a state only the other reaches.
        for f in Func::ALL {
            for s in State::ALL {
                if f.is_allowed_in(s) && f.is_model_exchange_only() {
                    assert!(!s.is_co_simulation_only(), "{} in {s}", f.name());
                }
                if f.is_allowed_in(s) && f.is_co_simulation_only() {
                    assert!(!s.is_model_exchange_only(), "{} in {s}", f.name());
                }
            }
        }
        assert!(Func::GetDerivatives.is_allowed_in(ContinuousTimeMode));
        assert!(!Func::SetContinuousStates.is_allowed_in(EventMode));
        assert!(!Func::DoStep.is_allowed_in(EventMode));
    }
}
