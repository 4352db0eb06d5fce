//! The FuzzySmc FMU (in progress).
