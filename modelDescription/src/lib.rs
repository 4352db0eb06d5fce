//! FMI 2.0 model description (in progress).
