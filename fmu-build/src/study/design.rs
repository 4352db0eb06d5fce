//! The parameter table of a study: columns `Instance.variable`, one row of values (as text, parsed
//! per the variable's type like `--set`) per run. Read from a CSV file or generated: a full
//! grid, or seeded uniform random or Latin hypercube samples over stated ranges.

use anyhow::{Context, Result, anyhow, bail};
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::{RngCore, SeedableRng};
use std::path::Path;

/// The parameter sets of a study: `rows[k][c]` is the value of `columns[c]` in run `k + 1`.
#[derive(Clone, Debug, PartialEq)]
pub struct Table {
    pub columns: Vec<String>,
    pub rows: Vec<Vec<String>>,
    /// Where the table came from (a file name or the design), for error messages.
    pub source: String,
    /// The line of the source each row starts on (CSV), for error messages.
    pub lines: Vec<u64>,
}

impl Table {
    /// A table from its parts (rows of `columns.len()` values each). `source` names it in errors.
    pub fn new(source: &str, columns: Vec<String>, rows: Vec<Vec<String>>) -> Result<Self> {
        if columns.is_empty() {
            bail!("{source}: no columns");
        }
        for (c, name) in columns.iter().enumerate() {
            if name.trim().is_empty() {
                bail!("{source}: column {} has no name", c + 1);
            }
            if columns[..c].contains(name) {
                bail!("{source}: column {name} appears twice");
            }
        }
        for (k, row) in rows.iter().enumerate() {
            if row.len() != columns.len() {
                bail!(
                    "{source}: row {} has {} values for {} columns",
                    k + 1,
                    row.len(),
                    columns.len()
                );
            }
            if let Some(c) = row.iter().position(|v| v.trim().is_empty()) {
                bail!(
                    "{source}: row {}, column {}: empty value",
                    k + 1,
                    columns[c]
                );
            }
        }
        if rows.is_empty() {
            bail!("{source}: no rows (a study needs at least one run)");
        }
        Ok(Self {
            columns,
            lines: (0..rows.len() as u64).map(|k| k + 2).collect(),
            rows,
            source: source.to_owned(),
        })
    }

    /// Reads a CSV file: a header of `Instance.variable` names, then one row per run.
    pub fn read_csv(path: &Path) -> Result<Self> {
        let name = path.display().to_string();
        let mut reader = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .from_path(path)
            .with_context(|| format!("cannot read {name}"))?;
        let columns: Vec<String> = reader
            .headers()
            .with_context(|| format!("{name}: malformed header"))?
            .iter()
            .map(str::to_owned)
            .collect();
        let mut rows = Vec::new();
        let mut lines = Vec::new();
        for (k, record) in reader.records().enumerate() {
            let record = record.map_err(|e| {
                let line = e
                    .position()
                    .map_or(String::new(), |p| format!(" (line {})", p.line()));
                anyhow!("{name}: row {}{line}: malformed CSV: {e}", k + 1)
            })?;
            lines.push(record.position().map_or(k as u64 + 2, |p| p.line()));
            rows.push(record.iter().map(str::to_owned).collect());
        }
        let mut table = Self::new(&name, columns, rows)?;
        table.lines = lines;
        Ok(table)
    }

    /// Where row `k` (0-based) is, for an error message: `row 3 (line 4)` for a CSV file.
    pub fn row_label(&self, k: usize) -> String {
        match self.lines.get(k) {
            Some(line) if self.source.ends_with(".csv") => format!("row {} (line {line})", k + 1),
            _ => format!("row {}", k + 1),
        }
    }

    /// Rows `range` as a table of their own (a chunk of a distributed study).
    pub fn slice(&self, range: std::ops::Range<usize>) -> Self {
        Self {
            columns: self.columns.clone(),
            rows: self.rows[range.clone()].to_vec(),
            source: self.source.clone(),
            lines: self.lines[range].to_vec(),
        }
    }

    /// The full grid of `axes` (`NAME=LO:HI:N` or `NAME=V1,V2,...`), the first axis varying
    /// slowest.
    pub fn grid(axes: &[String]) -> Result<Self> {
        let axes = axes
            .iter()
            .map(|a| parse_axis(a).with_context(|| format!("--grid {a}")))
            .collect::<Result<Vec<_>>>()?;
        let mut rows: Vec<Vec<String>> = vec![Vec::new()];
        for (_, values) in &axes {
            rows = rows
                .into_iter()
                .flat_map(|row| {
                    values.iter().map(move |v| {
                        let mut next = row.clone();
                        next.push(v.clone());
                        next
                    })
                })
                .collect();
        }
        let columns = axes.into_iter().map(|(name, _)| name).collect();
        Self::new("--grid", columns, rows)
    }

    /// `runs` parameter sets drawn uniformly from `ranges` (`NAME=LO:HI`) by a ChaCha8 stream
    /// seeded by `seed` (row by row, column by column): the same seed gives the same table.
    pub fn random(ranges: &[String], runs: usize, seed: u64) -> Result<Self> {
        let ranges = parse_ranges(ranges)?;
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let rows = (0..runs)
            .map(|_| {
                ranges
                    .iter()
                    .map(|(_, lo, hi)| number(lo + (hi - lo) * unit(&mut rng)))
                    .collect()
            })
            .collect();
        Self::new("--random", names(&ranges), rows)
    }

    /// A Latin hypercube of `runs` points over `ranges`: each range cut into `runs` equal strata,
    /// each stratum used once per column, a uniform point inside it; strata shuffled per column by
    /// a ChaCha8 stream seeded by `seed`.
    pub fn latin_hypercube(ranges: &[String], runs: usize, seed: u64) -> Result<Self> {
        let ranges = parse_ranges(ranges)?;
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut columns: Vec<Vec<String>> = Vec::with_capacity(ranges.len());
        for (_, lo, hi) in &ranges {
            let mut strata: Vec<usize> = (0..runs).collect();
            for i in (1..runs).rev() {
                strata.swap(i, (rng.next_u64() % (i as u64 + 1)) as usize);
            }
            columns.push(
                strata
                    .into_iter()
                    .map(|s| {
                        let x = (s as f64 + unit(&mut rng)) / runs as f64;
                        number(lo + (hi - lo) * x)
                    })
                    .collect(),
            );
        }
        let rows = (0..runs)
            .map(|k| columns.iter().map(|c| c[k].clone()).collect())
            .collect();
        Self::new("--lhs", names(&ranges), rows)
    }
}

/// A uniform number in [0, 1) from 53 random bits.
fn unit(rng: &mut ChaCha8Rng) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// A value as the table holds it: the shortest text that reads back as the same f64.
fn number(x: f64) -> String {
    x.to_string()
}

fn names(ranges: &[(String, f64, f64)]) -> Vec<String> {
    ranges.iter().map(|(n, _, _)| n.clone()).collect()
}

fn split_spec(spec: &str) -> Result<(String, &str)> {
    let (name, values) = spec
        .split_once('=')
        .ok_or_else(|| anyhow!("expected NAME=..."))?;
    let name = name.trim();
    if !name.contains('.') {
        bail!("{name} is not Instance.variable");
    }
    Ok((name.to_owned(), values.trim()))
}

fn finite(text: &str, what: &str) -> Result<f64> {
    match text.trim().parse::<f64>() {
        Ok(x) if x.is_finite() => Ok(x),
        _ => bail!("{what} {text:?} is not a finite number"),
    }
}

/// `NAME=LO:HI:N` (N evenly spaced values, both ends included) or `NAME=V1,V2,...`.
fn parse_axis(spec: &str) -> Result<(String, Vec<String>)> {
    let (name, values) = split_spec(spec)?;
    let parts: Vec<&str> = values.split(':').collect();
    let list = match parts.as_slice() {
        [lo, hi, n] => {
            let (lo, hi) = (finite(lo, "low end")?, finite(hi, "high end")?);
            let n: usize = n
                .trim()
                .parse()
                .ok()
                .filter(|&n| n >= 1)
                .ok_or_else(|| anyhow!("count {n:?} is not a whole number >= 1"))?;
            if hi < lo {
                bail!("high end {hi} is below low end {lo}");
            }
            (0..n)
                .map(|i| match i {
                    0 => number(lo),
                    i if i == n - 1 => number(hi),
                    i => number(lo + (hi - lo) * i as f64 / (n - 1) as f64),
                })
                .collect()
        }
        [list] => list
            .split(',')
            .map(|v| v.trim().to_owned())
            .collect::<Vec<_>>(),
        _ => bail!("expected LO:HI:N or V1,V2,..."),
    };
    if list.iter().any(String::is_empty) {
        bail!("an empty value");
    }
    Ok((name, list))
}

/// `NAME=LO:HI` with LO < HI, both finite.
fn parse_ranges(specs: &[String]) -> Result<Vec<(String, f64, f64)>> {
    if specs.is_empty() {
        bail!("a random design needs at least one --range NAME=LO:HI");
    }
    specs
        .iter()
        .map(|spec| {
            let parse = || -> Result<(String, f64, f64)> {
                let (name, values) = split_spec(spec)?;
                let (lo, hi) = values
                    .split_once(':')
                    .ok_or_else(|| anyhow!("expected LO:HI"))?;
                let (lo, hi) = (finite(lo, "low end")?, finite(hi, "high end")?);
                if hi <= lo {
                    bail!("high end {hi} is not above low end {lo}");
                }
                Ok((name, lo, hi))
            };
            parse().with_context(|| format!("--range {spec}"))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn strings(v: &[&str]) -> Vec<String> {
        v.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn grid_is_the_product_first_axis_slowest() {
        let t = Table::grid(&strings(&[
            "RobotArm3.m[1]=1:2:3",
            "RobotArm3.disturbance=none,large",
        ]))
        .unwrap();
        assert_eq!(
            t.columns,
            strings(&["RobotArm3.m[1]", "RobotArm3.disturbance"])
        );
        let rows: Vec<Vec<&str>> = t
            .rows
            .iter()
            .map(|r| r.iter().map(String::as_str).collect())
            .collect();
        assert_eq!(
            rows,
            [
                ["1", "none"],
                ["1", "large"],
                ["1.5", "none"],
                ["1.5", "large"],
                ["2", "none"],
                ["2", "large"]
            ]
        );
    }

    #[test]
    fn random_designs_are_seeded_and_inside_their_ranges() {
        let ranges = strings(&["A.x=1:2", "B.y=-5:5"]);
        for make in [Table::random, Table::latin_hypercube] {
            let a = make(&ranges, 50, 7).unwrap();
            assert_eq!(a, make(&ranges, 50, 7).unwrap());
            assert_ne!(a.rows, make(&ranges, 50, 8).unwrap().rows);
            for row in &a.rows {
                let x: f64 = row[0].parse().unwrap();
                let y: f64 = row[1].parse().unwrap();
                assert!(
                    (1.0..2.0).contains(&x) && (-5.0..5.0).contains(&y),
                    "{row:?}"
                );
            }
        }
        // Latin hypercube: each of the 50 strata of each column holds exactly one point.
        let t = Table::latin_hypercube(&ranges, 50, 3).unwrap();
        let mut strata: Vec<usize> = t
            .rows
            .iter()
            .map(|r| ((r[0].parse::<f64>().unwrap() - 1.0) * 50.0) as usize)
            .collect();
        strata.sort_unstable();
        assert_eq!(strata, (0..50).collect::<Vec<_>>());
    }

    #[test]
    fn bad_designs_say_what_is_wrong() {
        for (spec, says) in [
            ("A.x=2:1:3", "high end 1 is below low end 2"),
            ("A.x=1:2:0", "count \"0\" is not a whole number >= 1"),
            ("A.x=1:inf:3", "high end \"inf\" is not a finite number"),
            ("A.x", "expected NAME=..."),
            ("x=1:2:3", "x is not Instance.variable"),
            ("A.x=1,,2", "an empty value"),
        ] {
            let err = format!("{:#}", Table::grid(&strings(&[spec])).unwrap_err());
            assert!(err.contains(&format!("--grid {spec}")), "{err}");
            assert!(err.contains(says), "{spec}: {err}");
        }
        for (spec, says) in [
            ("A.x=2:1", "high end 1 is not above low end 2"),
            ("A.x=1:1", "high end 1 is not above low end 1"),
            ("A.x=1", "expected LO:HI"),
            ("A.x=a:2", "low end \"a\" is not a finite number"),
        ] {
            let err = format!("{:#}", Table::random(&strings(&[spec]), 3, 1).unwrap_err());
            assert!(
                err.contains(&format!("--range {spec}")) && err.contains(says),
                "{err}"
            );
        }
    }

    #[test]
    fn csv_errors_name_the_file_row_and_column() {
        let dir = tempfile::tempdir().unwrap();
        let file = |name: &str, text: &str| {
            let p = dir.path().join(name);
            std::fs::write(&p, text).unwrap();
            p
        };
        let good = file("good.csv", "RobotArm3.m[1], RbfSmc.Gamma\n2,50\n2.5,100\n");
        let t = Table::read_csv(&good).unwrap();
        assert_eq!(t.columns, strings(&["RobotArm3.m[1]", "RbfSmc.Gamma"]));
        assert_eq!(t.rows[1], strings(&["2.5", "100"]));
        assert_eq!(t.row_label(1), "row 2 (line 3)");
        for (name, text, says) in [
            (
                "ragged.csv",
                "A.x,B.y\n1,2\n3\n",
                "ragged.csv: row 2 (line 3): malformed CSV",
            ),
            (
                "empty.csv",
                "A.x,B.y\n1,\n",
                "empty.csv: row 1, column B.y: empty value",
            ),
            (
                "twice.csv",
                "A.x,A.x\n1,2\n",
                "twice.csv: column A.x appears twice",
            ),
            ("norows.csv", "A.x\n", "norows.csv: no rows"),
        ] {
            let err = format!("{:#}", Table::read_csv(&file(name, text)).unwrap_err());
            assert!(err.contains(says), "{name}: {err}");
        }
        let err = format!(
            "{:#}",
            Table::read_csv(&dir.path().join("absent.csv")).unwrap_err()
        );
        assert!(
            err.contains("cannot read") && err.contains("absent.csv"),
            "{err}"
        );
    }
}
