//! The values FMI 2.0 calls answer with and are addressed by: `fmi2Status`, `fmi2StatusKind`
//! and `fmi2ValueReference`. A leaf: errors, logs and the C binding all speak of these.

/// `fmi2ValueReference`.
pub type ValueReference = std::ffi::c_uint;

/// `fmi2Status`, plus a catch-all for a value no FMI 2.0 library may return.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    Ok,
    Warning,
    Discard,
    Error,
    Fatal,
    Pending,
    /// A value outside the `fmi2Status` enumeration.
    Invalid(i32),
}

impl Status {
    /// Whether the call did its work: fmi2OK, or fmi2Warning (the unit's message, if any, is in
    /// the log sink).
    #[inline]
    pub fn is_success(self) -> bool {
        matches!(self, Self::Ok | Self::Warning)
    }

    /// The status a C function returned.
    #[inline]
    pub(crate) fn from_raw(raw: std::ffi::c_int) -> Self {
        match raw {
            0 => Self::Ok,
            1 => Self::Warning,
            2 => Self::Discard,
            3 => Self::Error,
            4 => Self::Fatal,
            5 => Self::Pending,
            other => Self::Invalid(other),
        }
    }
}

impl Status {
    /// The status named as FMI `major` (2 or 3) names it: `fmi3Error` for 3.
    pub fn named(self, major: u8) -> String {
        let text = self.to_string();
        match (major, text.strip_prefix("fmi2")) {
            (3, Some(rest)) => format!("fmi3{rest}"),
            _ => text,
        }
    }
}

impl std::fmt::Display for Status {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Ok => f.write_str("fmi2OK"),
            Self::Warning => f.write_str("fmi2Warning"),
            Self::Discard => f.write_str("fmi2Discard"),
            Self::Error => f.write_str("fmi2Error"),
            Self::Fatal => f.write_str("fmi2Fatal"),
            Self::Pending => f.write_str("fmi2Pending"),
            Self::Invalid(v) => write!(f, "invalid status {v}"),
        }
    }
}

/// `fmi2StatusKind`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(i32)]
pub enum StatusKind {
    DoStepStatus = 0,
    PendingStatus = 1,
    LastSuccessfulTime = 2,
    Terminated = 3,
}
