//! What the tests need from the test command's setup (`bash tools/test.sh`): the built FMUs,
//! the fmpy venv, the FMI and SSP schemas, the third-party FMI tools.
//!
//! A plain `cargo test` on a fresh clone has none of them: a test that needs one says that it
//! skipped and what to run, and passes. Under the test command, which sets everything up and
//! exports `ROBOTARM_TEST_COMMAND=1`, a missing piece fails the test instead. The third-party
//! tools are the exception: they come from beside the repository (`../shared/tools`, or the
//! paths in `FMUSIM`, `FMU_CHECK`, `OMSIMULATOR`), and where a machine has none of them the
//! test command itself says so and the tests that use them skip.
//!
//! The built units are reachable only through a [`Built`], which [`built_units`] and
//! [`built_fmus`] hand out after that rule: there is no other way to their folder.
//!
//! [`mutate`]: the seeded mutations the reader fuzz tests share.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

pub mod mutate;

/// The workspace root.
pub fn workspace() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
}

/// Whether the test command runs us: then no prerequisite of its setup may be missing.
pub fn required() -> bool {
    std::env::var_os("ROBOTARM_TEST_COMMAND").is_some_and(|v| v == "1")
}

/// Reports that the calling test skipped for want of `what`; fails instead under the test
/// command. Returns `true`, for `if testkit::skip(...) { return; }`.
pub fn skip(what: &str) -> bool {
    assert!(!required(), "missing under the test command: {what}");
    say(&format!(
        "skipped: {what} missing; `bash tools/test.sh` sets it up and runs this test"
    ));
    true
}

/// Writes a line to the real stderr: libtest captures `eprintln!` of passing tests, and a skip
/// must be seen.
fn say(line: &str) {
    use std::io::Write;
    let _ = writeln!(std::io::stderr(), "{line}");
}

/// Reports a skip for want of a third-party tool. Unlike [`skip`] this passes under the test
/// command too, which announces the absent tools itself.
pub fn skip_tool(what: &str) -> bool {
    say(&format!(
        "skipped: {what} not found (see tools/test.sh: third-party FMI tools)"
    ));
    true
}

/// The built FMUs of one folder, as a test may use them. The only way to one is through the
/// skip-or-fail rule ([`built_units`], [`built_fmus`]): without the files it names a test
/// skips (fails under the test command), so no test reaches a built unit without that rule.
/// The folder is a field, not a global: each build (FMI 2.0 in `target/fmu`, FMI 3.0 in
/// `target/fmu3`) has its own constructor.
#[derive(Debug, Clone)]
pub struct Built {
    dir: PathBuf,
    units: Vec<&'static str>,
    systems: Vec<&'static str>,
}

impl Built {
    /// The folder, for a reader that takes one (the project's `FmuSet`, a tool's command line)
    /// and for the files the build writes beside the units (the cross-check files).
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The units (model identifiers) this token was checked for, in build order.
    pub fn units(&self) -> &[&'static str] {
        &self.units
    }

    /// The SSP files this token was checked for (file names in [`Built::dir`]).
    pub fn systems(&self) -> &[&'static str] {
        &self.systems
    }

    /// `<dir>/<id>.fmu`; panics, naming `id`, when this token was not checked for it.
    pub fn fmu(&self, id: &str) -> PathBuf {
        self.listed("units", &self.units, id, format!("{id}.fmu"))
    }

    /// `<dir>/<name>` of an SSP file; panics, naming it, when this token was not checked for it.
    pub fn system(&self, name: &str) -> PathBuf {
        self.listed("systems", &self.systems, name, name.to_owned())
    }

    /// `<dir>/<file>`, after checking that `name` is in `list` (the token's `what`).
    fn listed(&self, what: &str, list: &[&str], name: &str, file: String) -> PathBuf {
        assert!(
            list.contains(&name),
            "{name} is not among the built {what} of {} checked for this test: {list:?}",
            self.dir.display()
        );
        self.dir.join(file)
    }
}

/// A folder of built units: where it is (an environment variable, else a folder in the cargo
/// target folder, where `fmu-build build` writes it) and its manifest, read once per test process (the names then live here, as long
/// as the tests that iterate them).
struct Folder {
    env: &'static str,
    in_target: &'static str,
    manifest: OnceLock<Result<Lists, String>>,
}

/// The manifest's (units, systems).
type Lists = (Vec<String>, Vec<String>);

/// The FMI 2.0 units `fmu-build build` writes: `FMU_DIR`, else `<target>/fmu`.
static FMI2: Folder = Folder {
    env: "FMU_DIR",
    in_target: "fmu",
    manifest: OnceLock::new(),
};

/// The FMI 3.0 units (the same binaries) `fmu-build build` writes: `FMU3_DIR`, else
/// `<target>/fmu3`.
static FMI3: Folder = Folder {
    env: "FMU3_DIR",
    in_target: "fmu3",
    manifest: OnceLock::new(),
};

impl Folder {
    fn dir(&self) -> PathBuf {
        std::env::var_os(self.env)
            .map(PathBuf::from)
            .unwrap_or_else(|| target_dir().join(self.in_target))
    }

    /// The units and SSP files of the folder's `manifest.json` (the one registry of units
    /// outside the build itself), or why there is none.
    fn manifest(&'static self) -> Result<(Vec<&'static str>, Vec<&'static str>), String> {
        let (units, systems) = self
            .manifest
            .get_or_init(|| read_manifest(&self.dir()))
            .as_ref()
            .map_err(Clone::clone)?;
        let names = |list: &'static [String]| list.iter().map(String::as_str).collect();
        Ok((names(units), names(systems)))
    }

    /// Every unit and SSP file of the manifest, as a [`Built`], or `None` after the skip.
    fn built_units(&'static self) -> Option<Built> {
        match self.manifest() {
            Ok((units, systems)) => self.checked(units, systems),
            Err(why) => skip_built(&why),
        }
    }

    /// A [`Built`] of `units` and `systems` if every one of their files is in the folder.
    fn checked(&self, units: Vec<&'static str>, systems: Vec<&'static str>) -> Option<Built> {
        let dir = self.dir();
        let missing: Vec<String> = units
            .iter()
            .map(|u| format!("{u}.fmu"))
            .chain(systems.iter().map(|s| s.to_string()))
            .map(|f| dir.join(f))
            .filter(|p| !p.is_file())
            .map(|p| p.display().to_string())
            .collect();
        if !missing.is_empty() {
            return skip_built(&missing.join(", "));
        }
        Some(Built {
            dir,
            units,
            systems,
        })
    }
}

/// The cargo target folder, as `fmu-build` takes it: `CARGO_TARGET_DIR` (a relative one in the
/// workspace), else `<workspace>/target`.
fn target_dir() -> PathBuf {
    workspace().join(std::env::var_os("CARGO_TARGET_DIR").unwrap_or_else(|| "target".into()))
}

fn read_manifest(dir: &Path) -> Result<Lists, String> {
    let path = dir.join("manifest.json");
    let text = std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    let json: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?;
    let names = |key: &str| -> Result<Vec<String>, String> {
        json[key]
            .as_array()
            .ok_or_else(|| format!("{}: no `{key}` list", path.display()))?
            .iter()
            .map(|v| {
                v.as_str()
                    .map(str::to_owned)
                    .ok_or_else(|| format!("{}: `{key}` holds a non-string", path.display()))
            })
            .collect()
    };
    Ok((names("units")?, names("systems")?))
}

/// Reports the skip for want of built units (`why`: what is missing) and returns `None`.
fn skip_built(why: &str) -> Option<Built> {
    skip(&format!(
        "the built units ({why}; `cargo run --release -p fmu-build -- build` writes them)"
    ));
    None
}

/// Every unit and SSP file `fmu-build build` wrote (`FMU_DIR`, else `<target>/fmu`, as its
/// `manifest.json` lists them; `<target>` is `CARGO_TARGET_DIR`, else `<workspace>/target`);
/// `None` after reporting the skip (a failure under the test command) when the manifest or one
/// of its files is missing. A test that loads built units opens with
/// `let Some(built) = testkit::built_units() else { return };`.
pub fn built_units() -> Option<Built> {
    FMI2.built_units()
}

/// The built units `ids` only (`<id>.fmu` in the same folder as [`built_units`]; the manifest
/// is not needed), with the same skip-or-fail rule.
pub fn built_fmus(ids: &[&'static str]) -> Option<Built> {
    FMI2.checked(ids.to_vec(), Vec::new())
}

/// As [`built_units`], for the FMI 3.0 units (`FMU3_DIR`, else `<target>/fmu3`).
pub fn built_units3() -> Option<Built> {
    FMI3.built_units()
}

/// As [`built_fmus`], for the FMI 3.0 units.
pub fn built_fmus3(ids: &[&'static str]) -> Option<Built> {
    FMI3.checked(ids.to_vec(), Vec::new())
}

/// The Python with fmpy: `FMPY_PYTHON`, else `<workspace>/target/venv/bin/python`, if it
/// imports fmpy.
pub fn fmpy_python() -> Option<PathBuf> {
    let python = std::env::var_os("FMPY_PYTHON")
        .map(PathBuf::from)
        .unwrap_or_else(|| workspace().join("target/venv/bin/python"));
    let ok = std::process::Command::new(&python)
        .args(["-c", "import fmpy"])
        .output()
        .is_ok_and(|o| o.status.success());
    ok.then_some(python)
}

/// The third-party tools folder: `FMI_CHECKERS`, else `<workspace>/../shared/tools/fmi-checkers`.
pub fn checkers_dir() -> PathBuf {
    std::env::var_os("FMI_CHECKERS")
        .map(PathBuf::from)
        .unwrap_or_else(|| workspace().join("../shared/tools/fmi-checkers"))
}

/// A third-party tool: the path in `env`, else `relative` inside [`checkers_dir`]; `None` when
/// neither is a file.
pub fn tool(env: &str, relative: &str) -> Option<PathBuf> {
    std::env::var_os(env)
        .map(PathBuf::from)
        .or_else(|| Some(checkers_dir().join(relative)))
        .filter(|p| p.is_file())
}

/// `true` (after reporting the skip) when `xmllint` (Debian libxml2-utils) cannot be run.
pub fn skip_without_xmllint() -> bool {
    let runs = std::process::Command::new("xmllint")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    !runs && skip("xmllint (Debian libxml2-utils)")
}

/// The Modelica Association's fmusim.
pub fn fmusim() -> Option<PathBuf> {
    tool("FMUSIM", "bin/fmusim")
}

/// The FMI Compliance Checker.
pub fn fmu_check() -> Option<PathBuf> {
    tool("FMU_CHECK", "bin/fmuCheck.linux64")
}

/// OpenModelica's OMSimulator (keep its `share/` beside its `bin/`: it reads its schemas there).
pub fn omsimulator() -> Option<PathBuf> {
    tool("OMSIMULATOR", "omsimulator/bin/OMSimulator")
}

/// Runs `command` and returns what it printed (stdout, then stderr), after checking it exited
/// with 0.
pub fn run(command: &mut std::process::Command) -> String {
    let out = command
        .output()
        .unwrap_or_else(|e| panic!("cannot run {command:?}: {e}"));
    let log = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.status.success(), "{command:?}: {}\n{log}", out.status);
    log
}

/// Runs OMSimulator with `args` (its temp folder inside `dir`) and returns what it printed,
/// after checking that it logged nothing ([`omsimulator_clean_run`]).
pub fn omsimulator_clean(oms: &Path, args: &[&str], dir: &Path) -> String {
    omsimulator_clean_run(
        std::process::Command::new(oms)
            .args(args)
            .arg(format!("--tempDir={}", dir.join("oms-temp").display()))
            .current_dir(dir),
    )
}

/// Runs an OMSimulator `command` and returns what it printed, after checking that it logged
/// nothing: exit 0, no `error:` or `warning:` line, no algebraic loop, and `info: N warnings` /
/// `info: N errors` (printed only when not zero) absent or 0. Its exit code hides errors, so the
/// log is what is read.
pub fn omsimulator_clean_run(command: &mut std::process::Command) -> String {
    let log = run(command);
    let noisy = |line: &str| {
        let line = line.trim_start();
        line.starts_with("error:")
            || line.starts_with("warning:")
            || line.contains("Alg. loop")
            || ((line.ends_with(" warnings") || line.ends_with(" errors")) && !line.contains(" 0 "))
    };
    assert!(!log.lines().any(noisy), "{command:?} logged:\n{log}");
    log
}

/// A numeric CSV table (header of names, rows of numbers), as the FMI tools write them: names
/// unquoted and trimmed.
pub struct Table {
    pub names: Vec<String>,
    pub rows: Vec<Vec<f64>>,
}

impl Table {
    pub fn read(path: &Path) -> Self {
        let text = std::fs::read_to_string(path)
            .unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
        let mut lines = text.lines().filter(|l| !l.trim().is_empty());
        let names = lines
            .next()
            .unwrap_or_default()
            .split(',')
            .map(|n| n.trim().trim_matches('"').to_owned())
            .collect();
        let rows = lines
            .map(|l| {
                l.split(',')
                    .map(|x| {
                        x.trim()
                            .parse()
                            .unwrap_or_else(|_| panic!("{}: `{x}` is not a number", path.display()))
                    })
                    .collect()
            })
            .collect();
        Self { names, rows }
    }

    /// The column named `name`.
    pub fn column(&self, name: &str) -> Vec<f64> {
        let k = self
            .names
            .iter()
            .position(|n| n == name)
            .unwrap_or_else(|| panic!("no column {name} in {:?}", self.names));
        self.rows.iter().map(|r| r[k]).collect()
    }

    /// The last row of each time (OMSimulator writes a communication point of a system twice:
    /// before and after the exchange).
    pub fn last_per_time(self) -> Self {
        self.one_per_time(true)
    }

    /// The first row of each time. OMSimulator ends a run of one unit with an extra step of the
    /// float remainder of its accumulated time (printed as the stop time again); the rows
    /// after the regular last step come first.
    pub fn first_per_time(self) -> Self {
        self.one_per_time(false)
    }

    fn one_per_time(mut self, keep_last: bool) -> Self {
        let mut rows: Vec<Vec<f64>> = Vec::with_capacity(self.rows.len());
        for row in self.rows.drain(..) {
            match rows.last_mut() {
                Some(last) if last[0] == row[0] => {
                    if keep_last {
                        *last = row;
                    }
                }
                _ => rows.push(row),
            }
        }
        self.rows = rows;
        self
    }

    /// Names with `prefix` taken off (OMSimulator prefixes each signal with its model and
    /// system).
    pub fn strip_prefix(mut self, prefix: &str) -> Self {
        for n in &mut self.names {
            if let Some(rest) = n.strip_prefix(prefix) {
                *n = rest.to_owned();
            }
        }
        self
    }
}

/// Where two tables differ most: the scaled difference, its column and time.
#[derive(Debug, Clone, PartialEq)]
pub struct Difference {
    pub value: f64,
    pub column: String,
    pub time: f64,
}

impl std::fmt::Display for Difference {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{:e} ({} at t = {})", self.value, self.column, self.time)
    }
}

/// The arm's state columns of a paper-loop recording: `RobotArm3.q[1..3]`, `RobotArm3.dq[1..3]`.
pub fn arm_states() -> Vec<String> {
    ["q", "dq"]
        .iter()
        .flat_map(|v| (1..=3).map(move |i| format!("RobotArm3.{v}[{i}]")))
        .collect()
}

/// The largest difference over the columns `names` of two tables of the same times, each
/// |a - b| scaled by max(1, |b|): an absolute difference for values below 1 (angles, rates), a
/// relative one above (torques of hundreds of N m, which the tools print to 12 digits).
pub fn max_difference(a: &Table, b: &Table, names: &[String]) -> Difference {
    assert_eq!(a.rows.len(), b.rows.len(), "different numbers of rows");
    let (ta, tb) = (a.column(&a.names[0]), b.column(&b.names[0]));
    for (x, y) in ta.iter().zip(&tb) {
        assert!((x - y).abs() < 1e-9, "times differ: {x} vs {y}");
    }
    let mut worst = Difference {
        value: 0.0,
        column: String::new(),
        time: f64::NAN,
    };
    for n in names {
        for (k, (x, y)) in a.column(n).into_iter().zip(b.column(n)).enumerate() {
            let d = (x - y).abs() / y.abs().max(1.0);
            if d > worst.value || worst.column.is_empty() {
                worst = Difference {
                    value: d,
                    column: n.clone(),
                    time: ta[k],
                };
            }
        }
    }
    worst
}
