//! A [`Recording`] as a CSV file: header `time,instance.variable,...`, then one row per
//! communication point.

use std::path::Path;

use crate::error::{Error, Result};
use crate::record::Recording;

impl Recording {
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
        for (k, (time, row)) in self.time.iter().zip(self.rows()).enumerate() {
            let cells = row
                .iter()
                .enumerate()
                .map(|(column, v)| match self.text(k, column) {
                    Some(text) => text.to_owned(),
                    None => v.to_string(),
                });
            writer
                .write_record(std::iter::once(time.to_string()).chain(cells))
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
    use crate::record::Recording;
    use crate::record::tests::sample;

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
}
