//! Unit declarations (in progress).
