//! FMI 3.0's variables over the table's rows: a declared family `q[3]` is one array variable
//! whose value reference is the row of its first element, `time` and the event indicators are
//! variables of their own after the rows. A get or set of whole variables becomes the same
//! call on the rows of their elements.

use crate::status::Vr;

/// The row references a call on array variables expands to, kept per instance so that the
/// expansion allocates only until the buffer has grown to the largest call.
#[derive(Default)]
pub(crate) struct Scratch {
    pub rows: Vec<Vr>,
}
