//! Input signals of one instance read from a CSV file in the FMI cross-check convention (the
//! format fmusim and fmpy read and write): a first column of times, then one column per input,
//! named as the unit names it; an FMI 3.0 array either as one column of its elements separated
//! by blanks (`u` = `1 2 3`) or by element (`u[1]`, `u[2]`, ...). Rows are in time order; two
//! rows at one time are a jump there (the second row holds after it).
//!
//! The values are taken at a time `t` as fmusim takes them: a continuous input (a Real, Float64
//! or Float32 of variability continuous) is interpolated linearly between the rows around `t`
//! (after a jump at `t`, from its second row), and held at the first or last row outside
//! them; any other input holds the value of the last row at or before `t`. The events of the
//! signals, where a run must have a communication point, are the jumps and the times where a
//! discrete input changes ([`InputSignals::events`]).

use std::path::{Path, PathBuf};

use crate::describe::{Causality, UnitInfo, VariableType};
use crate::error::{Error, Result};
use crate::me::close;
use crate::value::{Value, parse_value};

/// The input signals of one instance.
#[derive(Debug, Clone, PartialEq)]
pub struct InputSignals {
    /// The file they were read from, for messages.
    pub source: PathBuf,
    /// The instance they drive.
    pub instance: String,
    /// The inputs (variable indices of the instance's unit), one per value of a row.
    pub variables: Vec<usize>,
    /// Whether each is interpolated.
    continuous: Vec<bool>,
    /// Whether each is a Float32 (interpolated in single precision, as fmusim does).
    single: Vec<bool>,
    pub times: Vec<f64>,
    /// One row per time, one value per variable.
    pub rows: Vec<Vec<Value>>,
}

impl InputSignals {
    /// Reads the signals of `instance` (of the unit `info`) from the CSV file at `path`; errors
    /// name the file, and the row and column of a bad cell.
    pub fn read_csv(path: &Path, instance: &str, info: &UnitInfo) -> Result<Self> {
        let bad = |message: String| Error::Input {
            path: path.to_owned(),
            message,
        };
        let mut reader = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .from_path(path)
            .map_err(|source| Error::Csv {
                path: path.to_owned(),
                source,
            })?;
        let header = reader
            .headers()
            .map_err(|e| bad(format!("no header: {e}")))?
            .clone();
        if header.is_empty() {
            return Err(bad(
                "no header: the first line must name the time and the inputs".into(),
            ));
        }
        // Per column: the variables its cells hold.
        let mut columns: Vec<Vec<usize>> = Vec::new();
        let mut variables: Vec<usize> = Vec::new();
        for name in header.iter().skip(1) {
            let indices: Vec<usize> = match info.index_of(name) {
                Some(index) => vec![index],
                None => match info.array(name) {
                    Some(array) => (array.first..array.first + array.count).collect(),
                    None => {
                        return Err(bad(format!(
                            "column `{name}`: {} has no variable of that name",
                            info.model_identifier
                        )));
                    }
                },
            };
            for &index in &indices {
                let variable = &info.variables[index];
                if variable.causality != Causality::Input {
                    return Err(bad(format!(
                        "column `{name}`: `{}` is a {} variable, not an input",
                        variable.name, variable.causality
                    )));
                }
                if variable.ty == VariableType::Clock {
                    return Err(bad(format!(
                        "column `{name}`: a Clock is not an input signal"
                    )));
                }
                if variables.contains(&index) {
                    return Err(bad(format!(
                        "column `{name}`: `{}` is given twice",
                        variable.name
                    )));
                }
                variables.push(index);
            }
            columns.push(indices);
        }
        let mut times = Vec::new();
        let mut rows = Vec::new();
        for (k, record) in reader.records().enumerate() {
            let line = k + 2;
            let record = record.map_err(|e| bad(format!("row {line}: {e}")))?;
            if record.len() != columns.len() + 1 {
                return Err(bad(format!(
                    "row {line} has {} cells, the header {}",
                    record.len(),
                    columns.len() + 1
                )));
            }
            let time: f64 = record[0]
                .parse()
                .ok()
                .filter(|t: &f64| t.is_finite())
                .ok_or_else(|| bad(format!("row {line}: time `{}` is not a number", &record[0])))?;
            if times.last().is_some_and(|&last| time < last) {
                return Err(bad(format!(
                    "row {line}: time {time} is before the row above's: rows go in time order"
                )));
            }
            let mut row = Vec::with_capacity(variables.len());
            for (c, indices) in columns.iter().enumerate() {
                let cell = &record[c + 1];
                let texts: Vec<&str> = if indices.len() == 1 {
                    vec![cell]
                } else {
                    cell.split_whitespace().collect()
                };
                if texts.len() != indices.len() {
                    return Err(bad(format!(
                        "row {line}, column `{}`: {} values for {} elements",
                        &header[c + 1],
                        texts.len(),
                        indices.len()
                    )));
                }
                for (&index, text) in indices.iter().zip(texts) {
                    let variable = &info.variables[index];
                    let value = parse_value(&variable.ty, text).map_err(|reason| {
                        bad(format!(
                            "row {line}, column `{}`: `{text}` for `{}`: {reason}",
                            &header[c + 1],
                            variable.name
                        ))
                    })?;
                    row.push(value);
                }
            }
            times.push(time);
            rows.push(row);
        }
        if times.is_empty() {
            return Err(bad("no rows".into()));
        }
        let continuous = variables
            .iter()
            .map(|&i| {
                let v = &info.variables[i];
                matches!(v.ty, VariableType::Real | VariableType::Float32)
                    && v.variability == "continuous"
            })
            .collect();
        let single = variables
            .iter()
            .map(|&i| info.variables[i].ty == VariableType::Float32)
            .collect();
        Ok(Self {
            source: path.to_owned(),
            instance: instance.to_owned(),
            variables,
            continuous,
            single,
            times,
            rows,
        })
    }

    /// The events of the signals, in time order: each jump (two rows at one time) and each
    /// time where a discrete input takes a new value.
    pub fn events(&self) -> Vec<f64> {
        let mut events = Vec::new();
        for i in 0..self.times.len().saturating_sub(1) {
            let (t0, t1) = (self.times[i], self.times[i + 1]);
            let changes = || {
                (0..self.variables.len())
                    .any(|j| !self.continuous[j] && self.rows[i][j] != self.rows[i + 1][j])
            };
            if t0 == t1 {
                events.push(t0);
            } else if changes() {
                events.push(t1);
            }
        }
        events
    }

    /// The value of every input at `time` (see the module documentation), with its variable.
    pub fn at(&self, time: f64) -> Vec<(usize, Value)> {
        let n = self.times.len();
        // The times are in order (checked when read), so both rows are found by bisection: a
        // run of many steps over a long file stays linear. Discrete inputs: the last row at or
        // before `time`.
        let held = self.times.partition_point(|&t| t <= time).saturating_sub(1);
        // Continuous inputs: the last row at or before `time`, rounding included, after a
        // jump (the test holds for a first run of the rows after the first, then for none).
        let row = self.times[1..].partition_point(|&t| t <= time || close(t, time));
        let (first, last) = (self.times[0], self.times[n - 1]);
        let inside = time > first && !close(time, first) && time < last && !close(time, last);
        self.variables
            .iter()
            .enumerate()
            .map(|(j, &variable)| {
                let value = if !self.continuous[j] {
                    self.rows[held][j].clone()
                } else if inside {
                    let (t0, t1) = (self.times[row], self.times[row + 1]);
                    let s = (time - t0) / (t1 - t0);
                    let (a, b) = (&self.rows[row][j], &self.rows[row + 1][j]);
                    let (a, b) = (a.as_f64().unwrap_or(0.0), b.as_f64().unwrap_or(0.0));
                    if self.single[j] {
                        let (a, b) = (a as f32, b as f32);
                        Value::Float32(a + s as f32 * (b - a))
                    } else {
                        Value::Real(a + s * (b - a))
                    }
                } else {
                    self.rows[row][j].clone()
                };
                (variable, value)
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::describe::{DefaultExperiment, Variable};

    fn input(name: &str, ty: VariableType, variability: &str) -> Variable {
        Variable {
            name: name.into(),
            value_reference: 0,
            ty,
            causality: Causality::Input,
            variability: variability.into(),
            start: None,
            description: None,
            element: None,
        }
    }

    fn signals(csv: &str) -> InputSignals {
        let info = UnitInfo::new(
            "m".into(),
            "M".into(),
            "{g}".into(),
            vec![
                input("c", VariableType::Real, "continuous"),
                input("d", VariableType::Real, "discrete"),
                input("b", VariableType::Boolean, "discrete"),
            ],
            Vec::new(),
            DefaultExperiment::default(),
        );
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("in.csv");
        std::fs::write(&path, csv).unwrap();
        InputSignals::read_csv(&path, "m", &info).unwrap()
    }

    #[test]
    fn continuous_inputs_are_interpolated_and_discrete_ones_held() {
        let s = signals("time,c,d,b\n1,0,0,false\n1,1,1,true\n2,2,2,true\n");
        let at = |t| {
            s.at(t)
                .into_iter()
                .map(|(_, v)| v.as_f64().unwrap())
                .collect::<Vec<_>>()
        };
        assert_eq!(at(0.0), [0.0, 0.0, 0.0]);
        // At the jump the second row holds.
        assert_eq!(at(1.0), [1.0, 1.0, 1.0]);
        assert_eq!(at(1.5), [1.5, 1.0, 1.0]);
        assert_eq!(at(2.0), [2.0, 2.0, 1.0]);
        assert_eq!(at(9.0), [2.0, 2.0, 1.0]);
        // The jump, and the discrete change at 2.
        assert_eq!(s.events(), [1.0, 2.0]);
    }

    /// The rows `at` takes, found by scanning every row as the definition reads.
    fn rows_by_scan(times: &[f64], time: f64) -> (usize, usize) {
        let held = times.iter().rposition(|&t| t <= time).unwrap_or(0);
        let mut row = 0;
        while row + 1 < times.len() && (times[row + 1] <= time || close(times[row + 1], time)) {
            row += 1;
        }
        (held, row)
    }

    #[test]
    fn the_bisection_takes_the_rows_a_scan_takes() {
        // Steps of 0.1 (not exact in binary), jumps, a repeated time at the start and the end.
        let mut csv = String::from("time,c,d,b\n0,0,0,false\n0,1,1,true\n");
        let mut times = vec![0.0, 0.0];
        for k in 1..=300 {
            let t = f64::from(k) * 0.1;
            let rows = if k % 7 == 0 { 2 } else { 1 };
            for r in 0..rows {
                csv.push_str(&format!("{t},{k}.{r},{k},{}\n", k % 2 == 0));
                times.push(t);
            }
        }
        let s = signals(&csv);
        assert_eq!(s.times, times);
        // Every row time, rounding either side of it, between rows and outside them.
        let mut probes = vec![-1.0, 31.0, 1e300];
        for &t in &times {
            probes.extend([
                t,
                t + 0.05,
                f64::from_bits(t.to_bits() + 1),
                t * (1.0 - f64::EPSILON),
            ]);
        }
        for t in probes {
            let (held, row) = rows_by_scan(&s.times, t);
            let want: Vec<f64> = [
                if t > 0.0 && t < 30.0 && !close(t, 0.0) && !close(t, 30.0) {
                    let (t0, t1) = (s.times[row], s.times[row + 1]);
                    let (a, b) = (
                        s.rows[row][0].as_f64().unwrap(),
                        s.rows[row + 1][0].as_f64().unwrap(),
                    );
                    a + (t - t0) / (t1 - t0) * (b - a)
                } else {
                    s.rows[row][0].as_f64().unwrap()
                },
                s.rows[held][1].as_f64().unwrap(),
                s.rows[held][2].as_f64().unwrap(),
            ]
            .to_vec();
            let got: Vec<f64> = s
                .at(t)
                .into_iter()
                .map(|(_, v)| v.as_f64().unwrap())
                .collect();
            assert_eq!(got, want, "at {t:e}");
        }
    }
}
