//! The RbfSmc FMU (in progress).
