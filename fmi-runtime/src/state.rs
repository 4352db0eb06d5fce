//! The FMI 2.0 co-simulation state machine: the states and, per function, the set of states in
//! which a call is allowed (the table of docs/FMI.md section 4, one bitmask per function).

/// States of a co-simulation slave.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum State {
    StartAndEnd = 0,
    Instantiated = 1,
    InitializationMode = 2,
    StepComplete = 3,
    /// Asynchronous steps only: these units never enter it.
    StepInProgress = 4,
    /// After fmi2DoStep answered fmi2Discard.
    StepFailed = 5,
    StepCanceled = 6,
    Terminated = 7,
    Error = 8,
    Fatal = 9,
}

impl State {
    pub const ALL: [State; 10] = [
        State::StartAndEnd,
        State::Instantiated,
        State::InitializationMode,
        State::StepComplete,
        State::StepInProgress,
        State::StepFailed,
        State::StepCanceled,
        State::Terminated,
        State::Error,
        State::Fatal,
    ];

    #[inline]
    pub const fn bit(self) -> u16 {
        1 << (self as u8)
    }

    pub fn from_u8(v: u8) -> Option<State> {
        State::ALL.get(v as usize).copied()
    }

    pub fn name(self) -> &'static str {
        match self {
            State::StartAndEnd => "StartAndEnd",
            State::Instantiated => "Instantiated",
            State::InitializationMode => "InitializationMode",
            State::StepComplete => "StepComplete",
            State::StepInProgress => "StepInProgress",
            State::StepFailed => "StepFailed",
            State::StepCanceled => "StepCanceled",
            State::Terminated => "Terminated",
            State::Error => "Error",
            State::Fatal => "Fatal",
        }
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
]);
const READABLE: u16 = mask(&[
    InitializationMode,
    StepComplete,
    StepFailed,
    StepCanceled,
    Terminated,
    Error,
]);
const SETTABLE: u16 = mask(&[Instantiated, InitializationMode, StepComplete]);
const STATUS: u16 = mask(&[StepComplete, StepInProgress, StepFailed, Terminated]);

/// Every function of the FMI 2.0 co-simulation interface.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Func {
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
}

impl Func {
    pub const ALL: [Func; 34] = [
        Func::GetTypesPlatform,
        Func::GetVersion,
        Func::SetDebugLogging,
        Func::Instantiate,
        Func::FreeInstance,
        Func::SetupExperiment,
        Func::EnterInitializationMode,
        Func::ExitInitializationMode,
        Func::Terminate,
        Func::Reset,
        Func::GetReal,
        Func::GetInteger,
        Func::GetBoolean,
        Func::GetString,
        Func::SetReal,
        Func::SetInteger,
        Func::SetBoolean,
        Func::SetString,
        Func::GetFMUstate,
        Func::SetFMUstate,
        Func::FreeFMUstate,
        Func::SerializedFMUstateSize,
        Func::SerializeFMUstate,
        Func::DeSerializeFMUstate,
        Func::GetDirectionalDerivative,
        Func::SetRealInputDerivatives,
        Func::GetRealOutputDerivatives,
        Func::DoStep,
        Func::CancelStep,
        Func::GetStatus,
        Func::GetRealStatus,
        Func::GetIntegerStatus,
        Func::GetBooleanStatus,
        Func::GetStringStatus,
    ];

    /// The C name, e.g. "fmi2DoStep".
    pub fn name(self) -> &'static str {
        match self {
            Func::GetTypesPlatform => "fmi2GetTypesPlatform",
            Func::GetVersion => "fmi2GetVersion",
            Func::SetDebugLogging => "fmi2SetDebugLogging",
            Func::Instantiate => "fmi2Instantiate",
            Func::FreeInstance => "fmi2FreeInstance",
            Func::SetupExperiment => "fmi2SetupExperiment",
            Func::EnterInitializationMode => "fmi2EnterInitializationMode",
            Func::ExitInitializationMode => "fmi2ExitInitializationMode",
            Func::Terminate => "fmi2Terminate",
            Func::Reset => "fmi2Reset",
            Func::GetReal => "fmi2GetReal",
            Func::GetInteger => "fmi2GetInteger",
            Func::GetBoolean => "fmi2GetBoolean",
            Func::GetString => "fmi2GetString",
            Func::SetReal => "fmi2SetReal",
            Func::SetInteger => "fmi2SetInteger",
            Func::SetBoolean => "fmi2SetBoolean",
            Func::SetString => "fmi2SetString",
            Func::GetFMUstate => "fmi2GetFMUstate",
            Func::SetFMUstate => "fmi2SetFMUstate",
            Func::FreeFMUstate => "fmi2FreeFMUstate",
            Func::SerializedFMUstateSize => "fmi2SerializedFMUstateSize",
            Func::SerializeFMUstate => "fmi2SerializeFMUstate",
            Func::DeSerializeFMUstate => "fmi2DeSerializeFMUstate",
            Func::GetDirectionalDerivative => "fmi2GetDirectionalDerivative",
            Func::SetRealInputDerivatives => "fmi2SetRealInputDerivatives",
            Func::GetRealOutputDerivatives => "fmi2GetRealOutputDerivatives",
            Func::DoStep => "fmi2DoStep",
            Func::CancelStep => "fmi2CancelStep",
            Func::GetStatus => "fmi2GetStatus",
            Func::GetRealStatus => "fmi2GetRealStatus",
            Func::GetIntegerStatus => "fmi2GetIntegerStatus",
            Func::GetBooleanStatus => "fmi2GetBooleanStatus",
            Func::GetStringStatus => "fmi2GetStringStatus",
        }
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
            Func::Terminate => mask(&[StepComplete, StepFailed]),
            Func::GetReal
            | Func::GetInteger
            | Func::GetBoolean
            | Func::GetString
            | Func::GetDirectionalDerivative => READABLE,
            Func::SetReal | Func::SetInteger | Func::SetBoolean | Func::SetString => SETTABLE,
            Func::SetRealInputDerivatives => SETTABLE,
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
        assert_eq!(State::from_u8(10), None);
    }
}
