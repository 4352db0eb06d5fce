//! Results of a run: one row per communication point, one column per recorded variable, kept in
//! memory and written as CSV (`time` first, then `instance.variable` columns).

use std::path::Path;

use crate::error::{Error, Result};

/// Recorded trajectories. Integers, enumerations and booleans are stored as numbers (booleans
/// as 0 / 1).
///
/// The values are one flat, row-major `Vec<f64>` (`columns.len()` values per row): a run
/// reserves it once (up to a cap on its size), so recording a communication point allocates
/// nothing until the recording outgrows that.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Recording {
    /// Column names, `instance.variable`, without `time`.
    pub columns: Vec<String>,
    /// Communication points, seconds.
    pub time: Vec<f64>,
    /// Row-major values: row `k` is `values[k * width .. (k + 1) * width]` with
    /// `width = columns.len()`; see [`Recording::row`] and [`Recording::rows`].
    pub values: Vec<f64>,
    /// The run stopped early: rows end before the stop time.
    pub partial: bool,
}

impl Recording {
    /// An empty recording of the named columns.
    pub fn new(columns: Vec<String>) -> Self {
        Self {
            columns,
            ..Self::default()
        }
    }

    /// An empty recording with room for `rows` rows.
    pub fn with_capacity(columns: Vec<String>, rows: usize) -> Self {
        let width = columns.len();
        Self {
            columns,
            time: Vec::with_capacity(rows),
            values: Vec::with_capacity(rows.saturating_mul(width)),
            partial: false,
        }
    }

    /// Values per row (the number of columns).
    pub fn width(&self) -> usize {
        self.columns.len()
    }

    /// Appends the row at `time` (one value per column).
    #[inline]
    pub fn push(&mut self, time: f64, row: impl AsRef<[f64]>) {
        let row = row.as_ref();
        assert_eq!(row.len(), self.width(), "one value per column");
        self.time.push(time);
        self.values.extend_from_slice(row);
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.time.len()
    }

    /// No row recorded.
    pub fn is_empty(&self) -> bool {
        self.time.is_empty()
    }

    /// Row `k` (one value per column). Panics when `k >= len()`.
    pub fn row(&self, k: usize) -> &[f64] {
        assert!(k < self.len(), "row {k} of {}", self.len());
        let width = self.width();
        &self.values[k * width..(k + 1) * width]
    }

    /// The rows in order.
    pub fn rows(&self) -> impl ExactSizeIterator<Item = &[f64]> + '_ {
        (0..self.len()).map(|k| self.row(k))
    }

    /// The trajectory of column `name` (`instance.variable`).
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let i = self.columns.iter().position(|c| c == name)?;
        Some(self.rows().map(|row| row[i]).collect())
    }

    /// Writes the CSV file: header `time,instance.variable,...`, then one row per point with
    /// shortest round-trip numbers.
    pub fn write_csv(&self, path: &Path) -> Result<()> {
        let csv_error = |source| Error::Csv {
            path: path.to_owned(),
            source,
        };
        let mut writer = csv::Writer::from_path(path).map_err(csv_error)?;
        writer
            .write_record(std::iter::once("time").chain(self.columns.iter().map(String::as_str)))
            .map_err(csv_error)?;
        for (time, row) in self.time.iter().zip(self.rows()) {
            writer
                .write_record(std::iter::once(time).chain(row).map(|v| v.to_string()))
                .map_err(csv_error)?;
        }
        writer.flush().map_err(|source| Error::Io {
            path: path.to_owned(),
            source,
        })
    }

    /// Reads a CSV written by [`Recording::write_csv`] (or any CSV with a `time` first column
    /// and numeric cells).
    pub fn read_csv(path: &Path) -> Result<Self> {
        let csv_error = |source| Error::Csv {
            path: path.to_owned(),
            source,
        };
        let mut reader = csv::Reader::from_path(path).map_err(csv_error)?;
        let header = reader.headers().map_err(csv_error)?.clone();
        let bad = |message: String| Error::Io {
            path: path.to_owned(),
            source: std::io::Error::new(std::io::ErrorKind::InvalidData, message),
        };
        if header.get(0) != Some("time") {
            return Err(bad("the first column is not `time`".into()));
        }
        let mut recording = Self::new(header.iter().skip(1).map(str::to_owned).collect());
        for (line, record) in reader.records().enumerate() {
            let record = record.map_err(csv_error)?;
            let values = record
                .iter()
                .map(|cell| cell.trim().parse::<f64>())
                .collect::<std::result::Result<Vec<f64>, _>>()
                .map_err(|e| bad(format!("row {}: {e}", line + 2)))?;
            recording.push(values[0], &values[1..]);
        }
        Ok(recording)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Recording {
        let mut r = Recording::new(vec!["plant.q[1]".into(), "ctrl.tau[1]".into()]);
        r.push(0.0, vec![0.0, 1.5]);
        r.push(0.001, vec![1e-7, -2.25]);
        r.push(0.002, vec![0.1 + 0.2, f64::INFINITY]);
        r
    }

    #[test]
    fn csv_has_time_then_instance_variable_columns_and_round_trips() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out.csv");
        let recording = sample();
        recording.write_csv(&path).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(text.lines().next(), Some("time,plant.q[1],ctrl.tau[1]"));
        assert_eq!(text.lines().count(), 4);
        let back = Recording::read_csv(&path).unwrap();
        assert_eq!(back, recording);
    }

    #[test]
    fn column_returns_one_value_per_row() {
        let recording = sample();
        assert_eq!(recording.column("ctrl.tau[1]").unwrap()[..2], [1.5, -2.25]);
        assert_eq!(recording.column("nope"), None);
        assert_eq!(recording.len(), 3);
    }

    #[test]
    fn rows_are_slices_of_the_flat_values() {
        let recording = sample();
        assert_eq!(recording.row(1), [1e-7, -2.25]);
        assert_eq!(recording.rows().len(), 3);
        assert_eq!(recording.rows().last().unwrap(), [0.1 + 0.2, f64::INFINITY]);
        assert_eq!(recording.values.len(), 6);
        let empty = {
            let mut r = Recording::with_capacity(Vec::new(), 4);
            r.push(0.0, []);
            r.push(1.0, []);
            r
        };
        assert_eq!(empty.rows().count(), 2);
        assert!(empty.row(1).is_empty());
    }
}
