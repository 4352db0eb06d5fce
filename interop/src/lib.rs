//! No library: the tests in `tests/` import the built units with the `fmi` crate.
