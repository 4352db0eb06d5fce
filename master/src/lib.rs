//! FMI 2.0 master (in progress).
