//! FMI 3.0's get, set and derivative calls on an instance, in safe Rust: the references name
//! whole variables ([`crate::arrays`]), which become the rows of their elements; from there
//! the calls are the ones FMI 2.0's run, with every check of theirs. What FMI 3.0 adds is
//! checked here: `nValues` (and a derivative's seed and sensitivity counts) is the total
//! number of elements, an Int32 call names Int32 variables and an Int64 call enumerations.

use crate::access::Kind;
use crate::arrays::{Expansion, Layout, Source};
use crate::instance::Instance;
use crate::model::{CoSimModel, Value, VarType};
use crate::status::Vr;

/// The FMI 3.0 type of a get or set of integers, Booleans or strings.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Typed {
    Int32,
    /// Enumerations: FMI 3.0 exchanges them as Int64.
    Int64,
    Boolean,
    String,
}

impl Typed {
    fn kind(self) -> Kind {
        match self {
            Typed::Int32 | Typed::Int64 => Kind::Integer,
            Typed::Boolean => Kind::Boolean,
            Typed::String => Kind::String,
        }
    }

    fn name(self) -> &'static str {
        match self {
            Typed::Int32 => "Int32",
            Typed::Int64 => "Int64 (an Enumeration)",
            Typed::Boolean => "Boolean",
            Typed::String => "String",
        }
    }

    fn admits(self, t: &VarType) -> bool {
        match self {
            Typed::Int32 => matches!(t, VarType::Integer { .. }),
            Typed::Int64 => matches!(t, VarType::Enumeration { .. }),
            Typed::Boolean => matches!(t, VarType::Boolean),
            Typed::String => matches!(t, VarType::String),
        }
    }
}

/// The FMI 3.0 type name of a table row.
fn type3(t: &VarType) -> &'static str {
    match t {
        VarType::Real { .. } => "Float64",
        VarType::Integer { .. } => "Int32",
        VarType::Boolean => "Boolean",
        VarType::String => "String",
        VarType::Enumeration { .. } => "Enumeration",
    }
}

impl<T: CoSimModel> Instance<T> {
    fn layout(&self) -> Result<&'static Layout, String> {
        let table: &'static crate::table::Table<T> = self.table;
        table.layout.as_ref().map_err(Clone::clone)
    }

    /// The rows of `vrs` when they are all variables of rows: `Ok(None)` when the references
    /// are their own rows, else the rows are in the scratch buffer. A call that names `time` or
    /// an event indicator is `Err` with `special`'s message.
    fn rows_of(
        &mut self,
        vrs: &[Vr],
        n_values: usize,
        special: &str,
    ) -> Result<Option<Vec<Vr>>, String> {
        let layout = self.layout()?;
        let mut rows = std::mem::take(&mut self.scratch.rows);
        match layout.expand(vrs, n_values, &mut rows) {
            Ok(Expansion::Same) => {
                self.scratch.rows = rows;
                Ok(None)
            }
            Ok(Expansion::Rows) => Ok(Some(rows)),
            Ok(Expansion::Special) => {
                self.scratch.rows = rows;
                Err(special.to_owned())
            }
            Err(e) => {
                self.scratch.rows = rows;
                Err(e)
            }
        }
    }

    /// fmi3GetFloat64: `out` has `nValues` elements. The first non-finite value read, if
    /// any, is returned with its row (the caller refuses it).
    #[inline]
    pub(crate) fn get_float64(
        &mut self,
        vrs: &[Vr],
        out: &mut [f64],
    ) -> Result<Option<(Vr, f64)>, String> {
        // Scalars on consecutive rows: FMI 2.0's block read, the references checked in the copy
        // (calculated first, as FMI 2.0's: a refused call costs one calculation, no more).
        if vrs.len() == out.len() {
            self.calculate_if_dirty();
            if self.read_scalars(vrs, out) {
                return Ok(None);
            }
        // Variables whose elements are consecutive rows (an array, several one after another):
        // one block read of those rows, the references checked once.
        } else if let Some(first) = self.table.run3(vrs, out.len()) {
            self.calculate_if_dirty();
            if self.read_run(first, out, None) {
                return Ok(None);
            }
        }
        let layout = self.layout()?;
        let mut rows = std::mem::take(&mut self.scratch.rows);
        let read = match layout.expand(vrs, out.len(), &mut rows) {
            Ok(Expansion::Same) => self.get_reals(vrs, out),
            Ok(Expansion::Rows) => self.get_reals(&rows, out),
            Ok(Expansion::Special) => self.get_float64_by_variable(layout, vrs, out),
            Err(e) => Err(e),
        };
        self.scratch.rows = rows;
        read
    }

    /// [`Self::get_float64`] variable by variable, for calls that name `time` or an event
    /// indicator.
    #[cold]
    #[inline(never)]
    fn get_float64_by_variable(
        &mut self,
        layout: &'static Layout,
        vrs: &[Vr],
        out: &mut [f64],
    ) -> Result<Option<(Vr, f64)>, String> {
        let mut at = 0;
        for &vr in vrs {
            let v = layout
                .variable(vr)
                .ok_or_else(|| format!("unknown value reference {vr}"))?;
            let n = v.count();
            let chunk = &mut out[at..at + n];
            match v.source {
                Source::Rows { first } => {
                    let rows: Vec<Vr> = (first as Vr..(first + n) as Vr).collect();
                    if let Some(bad) = self.get_reals(&rows, chunk)? {
                        return Ok(Some(bad));
                    }
                }
                Source::Time => chunk[0] = self.time,
                Source::EventIndicators { first } => {
                    let me = T::MODEL_EXCHANGE
                        .ok_or("internal error: event indicators without Model Exchange")?;
                    let mut z = vec![0.0; self.table.event_indicators];
                    self.calculate_if_dirty();
                    (me.get_event_indicators)(&self.model, &mut z).map_err(|msg| {
                        format!("{} cannot be evaluated at t = {}: {msg}", v.name, self.time)
                    })?;
                    chunk.copy_from_slice(&z[first..first + n]);
                }
            }
            at += n;
        }
        Ok(None)
    }

    /// fmi3SetFloat64: `values` has `nValues` elements.
    #[inline]
    pub(crate) fn set_float64(&mut self, vrs: &[Vr], values: &[f64]) -> Result<(), String> {
        // As for a get: consecutive rows are one block write.
        if vrs.len() == values.len() {
            if self.write_scalars(vrs, values) {
                return Ok(());
            }
        } else if let Some(first) = self.table.run3(vrs, values.len())
            && self.write_run(first, values, None)
        {
            return Ok(());
        }
        let rows = self.rows_of(
            vrs,
            values.len(),
            "time and the event indicators cannot be set (time moves by fmi3SetTime or \
             fmi3DoStep)",
        )?;
        match rows {
            None => self.set_reals(vrs, values),
            Some(rows) => {
                let set = self.set_reals(&rows, values);
                self.scratch.rows = rows;
                set
            }
        }
    }

    /// Refuses rows that are not of `typed` (before anything is read or written).
    fn check_typed(&self, rows: &[Vr], typed: Typed) -> Result<(), String> {
        for &row in rows {
            let Some(var) = self.table.variable(row as usize) else {
                return Err(format!("unknown value reference {row}"));
            };
            if !typed.admits(&var.var_type) {
                let (v, _) = self
                    .layout()?
                    .of_row(row as usize)
                    .ok_or_else(|| format!("unknown value reference {row}"))?;
                return Err(format!(
                    "variable {} (vr {}) is of type {}, not {}",
                    v.name,
                    v.vr,
                    type3(&var.var_type),
                    typed.name()
                ));
            }
        }
        Ok(())
    }

    /// Runs `f` on the rows of `vrs` once they are checked to be of `typed` (nothing is read
    /// or written before).
    fn on_typed_rows<R>(
        &mut self,
        vrs: &[Vr],
        n_values: usize,
        typed: Typed,
        f: impl FnOnce(&mut Self, &[Vr]) -> Result<R, String>,
    ) -> Result<R, String> {
        let rows = self.rows_of(vrs, n_values, &not_of(typed))?;
        let result = {
            let list = rows.as_deref().unwrap_or(vrs);
            self.check_typed(list, typed).and_then(|()| f(self, list))
        };
        if let Some(rows) = rows {
            self.scratch.rows = rows;
        }
        result
    }

    /// fmi3Get{Int32, Int64, Boolean, String}: each element's value to `put(position, value)`.
    pub(crate) fn get_typed(
        &mut self,
        vrs: &[Vr],
        n_values: usize,
        typed: Typed,
        put: impl FnMut(usize, Value),
    ) -> Result<(), String> {
        self.on_typed_rows(vrs, n_values, typed, |i, rows| {
            i.get_values(rows, typed.kind(), put)
        })
    }

    /// fmi3Set{Int32, Int64, Boolean, String}: `values` (already of the call's kind), one
    /// per element.
    pub(crate) fn set_typed(
        &mut self,
        vrs: &[Vr],
        typed: Typed,
        values: Vec<Value>,
    ) -> Result<(), String> {
        let n = values.len();
        self.on_typed_rows(vrs, n, typed, |i, rows| {
            i.set_values(rows, typed.kind(), values)
        })
    }

    /// fmi3GetDirectionalDerivative: `sensitivity = J seed`, J the derivative of the unknowns'
    /// elements by the knowns' (outputs by inputs, as FMI 2.0's).
    pub(crate) fn directional_derivative3(
        &mut self,
        unknowns: &[Vr],
        knowns: &[Vr],
        seed: &[f64],
        sensitivity: &mut [f64],
    ) -> Result<(), String> {
        let (u, k) = self.derivative_rows(unknowns, sensitivity.len(), knowns, seed.len())?;
        self.directional_derivative(&u, &k, seed, sensitivity)
    }

    /// fmi3GetAdjointDerivative: `sensitivity = seed^T J`, from one directional derivative per
    /// known element (the columns of J), so exact wherever those are.
    pub(crate) fn adjoint_derivative(
        &mut self,
        unknowns: &[Vr],
        knowns: &[Vr],
        seed: &[f64],
        sensitivity: &mut [f64],
    ) -> Result<(), String> {
        let (u, k) = self.derivative_rows(unknowns, seed.len(), knowns, sensitivity.len())?;
        let mut unit = vec![0.0; k.len()];
        let mut column = vec![0.0; u.len()];
        for j in 0..k.len() {
            unit.fill(0.0);
            unit[j] = 1.0;
            self.directional_derivative(&u, &k, &unit, &mut column)?;
            sensitivity[j] = column.iter().zip(seed).map(|(c, s)| c * s).sum();
        }
        Ok(())
    }

    /// The rows of a derivative's unknowns and knowns, their element counts checked.
    fn derivative_rows(
        &mut self,
        unknowns: &[Vr],
        n_unknown: usize,
        knowns: &[Vr],
        n_known: usize,
    ) -> Result<(Vec<Vr>, Vec<Vr>), String> {
        let why = "derivatives are offered of outputs by inputs only";
        let u = self
            .rows_of(unknowns, n_unknown, why)
            .map_err(|e| format!("unknowns: {e}"))?
            .unwrap_or_else(|| unknowns.to_vec());
        let k = self
            .rows_of(knowns, n_known, why)
            .map_err(|e| format!("knowns: {e}"))?
            .unwrap_or_else(|| knowns.to_vec());
        Ok((u, k))
    }
}

fn not_of(typed: Typed) -> String {
    format!(
        "time and the event indicators are Float64 variables, not {}",
        typed.name()
    )
}
