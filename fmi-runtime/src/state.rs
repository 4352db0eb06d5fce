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

            /// The name FMI writes, e.g. `StepComplete`.
            pub fn name(self) -> &'static str {
                match self {
                    $($name::$variant => concat!($prefix, stringify!($variant)),)*
                }
            }
        }
    };
}

/// Declares [`Func`] from one list of the functions of both standards: `Variant` where the
/// function is `fmi2Variant` and `fmi3Variant`, `Variant = "fmi3Name"` where FMI 3.0 spells it
/// otherwise (`GetReal = "fmi3GetFloat64"`), `Variant = ""` where one version lacks it.
macro_rules! functions {
    ($(#[$meta:meta])* pub enum $name:ident {
        $($(#[$vmeta:meta])* $variant:ident $(= $fmi2:literal, $fmi3:literal)?,)*
    }) => {
        $(#[$meta])*
        pub enum $name {
            $($(#[$vmeta])* $variant,)*
        }

        impl $name {
            /// Every function, in the order of the list.
            pub const ALL: [$name; [$(stringify!($variant)),*].len()] = [$($name::$variant),*];

            /// The C name of the function in `version` (empty where that version lacks it).
            pub fn name(self, version: Version) -> &'static str {
                match (self, version) {
                    $(
                        ($name::$variant, Version::Fmi2) => functions!(@name fmi2, $variant $(, $fmi2)?),
                        ($name::$variant, Version::Fmi3) => functions!(@name fmi3, $variant $(, $fmi3)?),
                    )*
                }
            }
        }
    };
    (@name fmi2, $variant:ident) => { concat!("fmi2", stringify!($variant)) };
    (@name fmi3, $variant:ident) => { concat!("fmi3", stringify!($variant)) };
    (@name $v:ident, $variant:ident, $given:literal) => { $given };
}

/// The FMI version an instance was made through: it names the functions in messages and picks
/// the rules that differ (none of the state table's).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum Version {
    /// FMI 2.0.
    #[default]
    Fmi2,
    /// FMI 3.0.
    Fmi3,
}

listed_enum! {
    /// States of a co-simulation slave.
    #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
    #[repr(u8)]
    pub enum State, prefix "" {
        // In the order of their discriminants (0, 1, ...): `from_u8` reads `ALL`.
        /// Before instantiation and after freeing: no instance.
        StartAndEnd,
        /// After instantiation, before initialization.
        Instantiated,
        /// Between entering and exiting Initialization Mode.
        InitializationMode,
        /// Co-simulation: after initialization and after each completed step.
        StepComplete,
        /// Asynchronous steps only: these units never enter it.
        StepInProgress,
        /// After fmi2DoStep answered fmi2Discard.
        StepFailed,
        /// After fmi2CancelStep (asynchronous steps only).
        StepCanceled,
        /// After fmi2Terminate.
        Terminated,
        /// After a call answered Error: only get, free and reset remain.
        Error,
        /// After a call answered Fatal: only free remains.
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

    /// The state's bit in a set of states (`1 << index`).
    #[inline]
    pub const fn bit(self) -> u16 {
        1 << (self as u8)
    }

    /// The state's bit in the gate of an instance of the interface given
    /// ([`Func::allowed_by_interface`]).
    #[inline]
    pub const fn gate_bit(self, model_exchange: bool) -> u32 {
        (self.bit() as u32) << if model_exchange { 16 } else { 0 }
    }

    /// The state of index `v`, if there is one.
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

functions! {
    /// Every function of the FMI 2.0 and FMI 3.0 interfaces (co-simulation and Model Exchange):
    /// the rows of the one state table. A row serves both versions where the two functions do
    /// the same thing in the same states.
    #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
    pub enum Func {
        /// `fmi2GetTypesPlatform` (FMI 2.0 only).
        GetTypesPlatform = "fmi2GetTypesPlatform", "",
        /// `fmi2GetVersion` and `fmi3GetVersion`.
        GetVersion,
        /// `fmi2SetDebugLogging` and `fmi3SetDebugLogging`.
        SetDebugLogging,
        /// `fmi2Instantiate` and `fmi3InstantiateCoSimulation`.
        Instantiate = "fmi2Instantiate", "fmi3InstantiateCoSimulation",
        /// `fmi2FreeInstance` and `fmi3FreeInstance`.
        FreeInstance,
        /// `fmi2SetupExperiment` (FMI 2.0 only).
        SetupExperiment = "fmi2SetupExperiment", "",
        /// `fmi2EnterInitializationMode` and `fmi3EnterInitializationMode`.
        EnterInitializationMode,
        /// `fmi2ExitInitializationMode` and `fmi3ExitInitializationMode`.
        ExitInitializationMode,
        /// `fmi2Terminate` and `fmi3Terminate`.
        Terminate,
        /// `fmi2Reset` and `fmi3Reset`.
        Reset,
        /// `fmi2GetReal` and `fmi3GetFloat64`.
        GetReal = "fmi2GetReal", "fmi3GetFloat64",
        /// `fmi2GetInteger` and `fmi3GetInt32`.
        GetInteger = "fmi2GetInteger", "fmi3GetInt32",
        /// `fmi2GetBoolean` and `fmi3GetBoolean`.
        GetBoolean,
        /// `fmi2GetString` and `fmi3GetString`.
        GetString,
        /// `fmi2SetReal` and `fmi3SetFloat64`.
        SetReal = "fmi2SetReal", "fmi3SetFloat64",
        /// `fmi2SetInteger` and `fmi3SetInt32`.
        SetInteger = "fmi2SetInteger", "fmi3SetInt32",
        /// `fmi2SetBoolean` and `fmi3SetBoolean`.
        SetBoolean,
        /// `fmi2SetString` and `fmi3SetString`.
        SetString,
        /// `fmi2GetFMUstate` and `fmi3GetFMUState`.
        GetFMUstate = "fmi2GetFMUstate", "fmi3GetFMUState",
        /// `fmi2SetFMUstate` and `fmi3SetFMUState`.
        SetFMUstate = "fmi2SetFMUstate", "fmi3SetFMUState",
        /// `fmi2FreeFMUstate` and `fmi3FreeFMUState`.
        FreeFMUstate = "fmi2FreeFMUstate", "fmi3FreeFMUState",
        /// `fmi2SerializedFMUstateSize` and `fmi3SerializedFMUStateSize`.
        SerializedFMUstateSize = "fmi2SerializedFMUstateSize", "fmi3SerializedFMUStateSize",
        /// `fmi2SerializeFMUstate` and `fmi3SerializeFMUState`.
        SerializeFMUstate = "fmi2SerializeFMUstate", "fmi3SerializeFMUState",
        /// `fmi2DeSerializeFMUstate` and `fmi3DeserializeFMUState`.
        DeSerializeFMUstate = "fmi2DeSerializeFMUstate", "fmi3DeserializeFMUState",
        /// `fmi2GetDirectionalDerivative` and `fmi3GetDirectionalDerivative`.
        GetDirectionalDerivative,
        /// `fmi2SetRealInputDerivatives` (FMI 2.0 only).
        SetRealInputDerivatives = "fmi2SetRealInputDerivatives", "",
        /// `fmi2GetRealOutputDerivatives` and `fmi3GetOutputDerivatives`.
        GetRealOutputDerivatives = "fmi2GetRealOutputDerivatives", "fmi3GetOutputDerivatives",
        /// `fmi2DoStep` and `fmi3DoStep`.
        DoStep,
        /// `fmi2CancelStep` (FMI 2.0 only).
        CancelStep = "fmi2CancelStep", "",
        /// `fmi2GetStatus` (FMI 2.0 only).
        GetStatus = "fmi2GetStatus", "",
        /// `fmi2GetRealStatus` (FMI 2.0 only).
        GetRealStatus = "fmi2GetRealStatus", "",
        /// `fmi2GetIntegerStatus` (FMI 2.0 only).
        GetIntegerStatus = "fmi2GetIntegerStatus", "",
        /// `fmi2GetBooleanStatus` (FMI 2.0 only).
        GetBooleanStatus = "fmi2GetBooleanStatus", "",
        /// `fmi2GetStringStatus` (FMI 2.0 only).
        GetStringStatus = "fmi2GetStringStatus", "",
        // Model Exchange
        /// `fmi2SetTime` and `fmi3SetTime`.
        SetTime,
        /// `fmi2SetContinuousStates` and `fmi3SetContinuousStates`.
        SetContinuousStates,
        /// `fmi2GetDerivatives` and `fmi3GetContinuousStateDerivatives`.
        GetDerivatives = "fmi2GetDerivatives", "fmi3GetContinuousStateDerivatives",
        /// `fmi2GetEventIndicators` and `fmi3GetEventIndicators`.
        GetEventIndicators,
        /// `fmi2GetContinuousStates` and `fmi3GetContinuousStates`.
        GetContinuousStates,
        /// `fmi2GetNominalsOfContinuousStates` and `fmi3GetNominalsOfContinuousStates`.
        GetNominalsOfContinuousStates,
        /// `fmi2EnterEventMode` and `fmi3EnterEventMode`.
        EnterEventMode,
        /// `fmi2NewDiscreteStates` and `fmi3UpdateDiscreteStates`.
        NewDiscreteStates = "fmi2NewDiscreteStates", "fmi3UpdateDiscreteStates",
        /// `fmi2EnterContinuousTimeMode` and `fmi3EnterContinuousTimeMode`.
        EnterContinuousTimeMode,
        /// `fmi2CompletedIntegratorStep` and `fmi3CompletedIntegratorStep`.
        CompletedIntegratorStep,
        // FMI 3.0 only
        /// `fmi3InstantiateModelExchange` (FMI 3.0 only).
        InstantiateModelExchange = "", "fmi3InstantiateModelExchange",
        /// `fmi3InstantiateScheduledExecution` (FMI 3.0 only).
        InstantiateScheduledExecution = "", "fmi3InstantiateScheduledExecution",
        /// Enumerations travel as Int64 in FMI 3.0.
        GetInt64 = "", "fmi3GetInt64",
        /// `fmi3SetInt64` (FMI 3.0 only).
        SetInt64 = "", "fmi3SetInt64",
        /// `fmi3GetFloat32` (FMI 3.0 only).
        GetFloat32 = "", "fmi3GetFloat32",
        /// `fmi3SetFloat32` (FMI 3.0 only).
        SetFloat32 = "", "fmi3SetFloat32",
        /// `fmi3GetInt8` (FMI 3.0 only).
        GetInt8 = "", "fmi3GetInt8",
        /// `fmi3SetInt8` (FMI 3.0 only).
        SetInt8 = "", "fmi3SetInt8",
        /// `fmi3GetUInt8` (FMI 3.0 only).
        GetUInt8 = "", "fmi3GetUInt8",
        /// `fmi3SetUInt8` (FMI 3.0 only).
        SetUInt8 = "", "fmi3SetUInt8",
        /// `fmi3GetInt16` (FMI 3.0 only).
        GetInt16 = "", "fmi3GetInt16",
        /// `fmi3SetInt16` (FMI 3.0 only).
        SetInt16 = "", "fmi3SetInt16",
        /// `fmi3GetUInt16` (FMI 3.0 only).
        GetUInt16 = "", "fmi3GetUInt16",
        /// `fmi3SetUInt16` (FMI 3.0 only).
        SetUInt16 = "", "fmi3SetUInt16",
        /// `fmi3GetUInt32` (FMI 3.0 only).
        GetUInt32 = "", "fmi3GetUInt32",
        /// `fmi3SetUInt32` (FMI 3.0 only).
        SetUInt32 = "", "fmi3SetUInt32",
        /// `fmi3GetUInt64` (FMI 3.0 only).
        GetUInt64 = "", "fmi3GetUInt64",
        /// `fmi3SetUInt64` (FMI 3.0 only).
        SetUInt64 = "", "fmi3SetUInt64",
        /// `fmi3GetBinary` (FMI 3.0 only).
        GetBinary = "", "fmi3GetBinary",
        /// `fmi3SetBinary` (FMI 3.0 only).
        SetBinary = "", "fmi3SetBinary",
        /// `fmi3GetClock` (FMI 3.0 only).
        GetClock = "", "fmi3GetClock",
        /// `fmi3SetClock` (FMI 3.0 only).
        SetClock = "", "fmi3SetClock",
        /// `fmi3GetIntervalDecimal` (FMI 3.0 only).
        GetIntervalDecimal = "", "fmi3GetIntervalDecimal",
        /// `fmi3GetIntervalFraction` (FMI 3.0 only).
        GetIntervalFraction = "", "fmi3GetIntervalFraction",
        /// `fmi3GetShiftDecimal` (FMI 3.0 only).
        GetShiftDecimal = "", "fmi3GetShiftDecimal",
        /// `fmi3GetShiftFraction` (FMI 3.0 only).
        GetShiftFraction = "", "fmi3GetShiftFraction",
        /// `fmi3SetIntervalDecimal` (FMI 3.0 only).
        SetIntervalDecimal = "", "fmi3SetIntervalDecimal",
        /// `fmi3SetIntervalFraction` (FMI 3.0 only).
        SetIntervalFraction = "", "fmi3SetIntervalFraction",
        /// `fmi3SetShiftDecimal` (FMI 3.0 only).
        SetShiftDecimal = "", "fmi3SetShiftDecimal",
        /// `fmi3SetShiftFraction` (FMI 3.0 only).
        SetShiftFraction = "", "fmi3SetShiftFraction",
        /// `fmi3ActivateModelPartition` (FMI 3.0 only).
        ActivateModelPartition = "", "fmi3ActivateModelPartition",
        /// `fmi3GetNumberOfVariableDependencies` (FMI 3.0 only).
        GetNumberOfVariableDependencies = "", "fmi3GetNumberOfVariableDependencies",
        /// `fmi3GetVariableDependencies` (FMI 3.0 only).
        GetVariableDependencies = "", "fmi3GetVariableDependencies",
        /// `fmi3GetAdjointDerivative` (FMI 3.0 only).
        GetAdjointDerivative = "", "fmi3GetAdjointDerivative",
        /// `fmi3EnterConfigurationMode` (FMI 3.0 only).
        EnterConfigurationMode = "", "fmi3EnterConfigurationMode",
        /// `fmi3ExitConfigurationMode` (FMI 3.0 only).
        ExitConfigurationMode = "", "fmi3ExitConfigurationMode",
        /// `fmi3EvaluateDiscreteStates` (FMI 3.0 only).
        EvaluateDiscreteStates = "", "fmi3EvaluateDiscreteStates",
        /// `fmi3GetNumberOfEventIndicators` (FMI 3.0 only).
        GetNumberOfEventIndicators = "", "fmi3GetNumberOfEventIndicators",
        /// `fmi3GetNumberOfContinuousStates` (FMI 3.0 only).
        GetNumberOfContinuousStates = "", "fmi3GetNumberOfContinuousStates",
        /// `fmi3EnterStepMode` (FMI 3.0 only).
        EnterStepMode = "", "fmi3EnterStepMode",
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

    /// The states in which the function may be called, as a bitmask of [`State::bit`]: one
    /// load from a table computed at compile time (a known function folds to a constant).
    #[inline]
    pub const fn allowed(self) -> u16 {
        let by_interface = self.allowed_by_interface();
        (by_interface | by_interface >> 16) as u16
    }

    /// The rule [`Self::allowed_by_interface`] tabulates.
    const fn rule(self) -> u16 {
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
            Func::InstantiateModelExchange | Func::InstantiateScheduledExecution => {
                StartAndEnd.bit()
            }
            Func::GetInt64
            | Func::GetFloat32
            | Func::GetInt8
            | Func::GetUInt8
            | Func::GetInt16
            | Func::GetUInt16
            | Func::GetUInt32
            | Func::GetUInt64
            | Func::GetBinary
            | Func::GetAdjointDerivative => READABLE,
            Func::SetInt64
            | Func::SetFloat32
            | Func::SetInt8
            | Func::SetUInt8
            | Func::SetInt16
            | Func::SetUInt16
            | Func::SetUInt32
            | Func::SetUInt64
            | Func::SetBinary => SETTABLE,
            Func::GetClock
            | Func::SetClock
            | Func::GetIntervalDecimal
            | Func::GetIntervalFraction
            | Func::GetShiftDecimal
            | Func::GetShiftFraction
            | Func::SetIntervalDecimal
            | Func::SetIntervalFraction
            | Func::SetShiftDecimal
            | Func::SetShiftFraction
            | Func::ActivateModelPartition
            | Func::GetNumberOfVariableDependencies
            | Func::GetVariableDependencies
            | Func::GetNumberOfEventIndicators
            | Func::GetNumberOfContinuousStates => LIVE,
            Func::EnterConfigurationMode => mask(&[Instantiated, StepComplete]),
            // No unit enters Configuration Mode (none has a structural parameter).
            Func::ExitConfigurationMode => 0,
            Func::EvaluateDiscreteStates => mask(&[EventMode, ContinuousTimeMode, StepComplete]),
            Func::EnterStepMode => EventMode.bit(),
        }
    }

    /// [`Self::allowed`] per interface, for the gate of an instance ([`State::gate_bit`]): the
    /// states for a co-simulation instance in the low 16 bits, for a Model Exchange one in the
    /// high 16, a function of one interface only having none in the other's half. One test of
    /// the gate so proves the interface too.
    #[inline]
    pub const fn allowed_by_interface(self) -> u32 {
        const ALLOWED: [u32; Func::ALL.len()] = {
            let mut table = [0; Func::ALL.len()];
            let mut i = 0;
            while i < table.len() {
                let f = Func::ALL[i];
                let states = f.rule() as u32;
                let cs = if f.is_model_exchange_only() {
                    0
                } else {
                    states
                };
                let me = if f.is_co_simulation_only() { 0 } else { states };
                table[i] = cs | me << 16;
                i += 1;
            }
            table
        };
        ALLOWED[self as usize]
    }

    /// Whether the function may be called in `state`.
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
            let (two, three) = (f.name(Version::Fmi2), f.name(Version::Fmi3));
            assert!(two.starts_with("fmi2") || three.starts_with("fmi3"));
            assert!(two.is_empty() || two.starts_with("fmi2"), "{two}");
            assert!(three.is_empty() || three.starts_with("fmi3"), "{three}");
            // Nothing but the version queries is allowed once Fatal.
            let every = matches!(f, Func::GetTypesPlatform | Func::GetVersion);
            assert_eq!(f.is_allowed_in(Fatal), every, "{}", f.name(Version::Fmi2));
        }
        for (i, s) in State::ALL.iter().enumerate() {
            assert_eq!(State::from_u8(i as u8), Some(*s));
        }
        assert_eq!(State::from_u8(12), None);
        // A function of one interface is never allowed in a state only the other reaches.
        for f in Func::ALL {
            for s in State::ALL {
                if f.is_allowed_in(s) && f.is_model_exchange_only() {
                    assert!(
                        !s.is_co_simulation_only(),
                        "{} in {s}",
                        f.name(Version::Fmi2)
                    );
                }
                if f.is_allowed_in(s) && f.is_co_simulation_only() {
                    assert!(
                        !s.is_model_exchange_only(),
                        "{} in {s}",
                        f.name(Version::Fmi2)
                    );
                }
            }
        }
        // The gate's table: a state of the table, in an interface the function belongs to.
        for f in Func::ALL {
            for s in State::ALL {
                for me in [false, true] {
                    let other = if me {
                        f.is_co_simulation_only()
                    } else {
                        f.is_model_exchange_only()
                    };
                    assert_eq!(
                        f.allowed_by_interface() & s.gate_bit(me) != 0,
                        f.is_allowed_in(s) && !other,
                        "{} in {s}, Model Exchange {me}",
                        f.name(Version::Fmi2)
                    );
                }
            }
        }
        assert!(Func::GetDerivatives.is_allowed_in(ContinuousTimeMode));
        assert!(!Func::SetContinuousStates.is_allowed_in(EventMode));
        assert!(!Func::DoStep.is_allowed_in(EventMode));
    }
}
