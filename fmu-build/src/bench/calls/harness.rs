//! The C harness (`fmu-build/bench-calls/harness.c`, compiled here with the system `cc -O2`),
//! the unit binaries it loads, and the callgrind runs that count its measured loop.

use anyhow::{Context, Result, bail};
use std::collections::HashMap;
use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::process::Command;

const SOURCE: &str = include_str!("../../../bench-calls/harness.c");

/// The function callgrind counts in the harness (`--toggle-collect`): the measured loop alone.
const MEASURED: &str = "bench_loop";

/// The FMI version of a unit binary.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Fmi {
    V2,
    V3,
}

impl Fmi {
    fn arg(self) -> &'static str {
        match self {
            Self::V2 => "2",
            Self::V3 => "3",
        }
    }

    pub fn label(self) -> &'static str {
        match self {
            Self::V2 => "FMI 2.0",
            Self::V3 => "FMI 3.0",
        }
    }
}

/// One call sequence of a step, as the harness takes it.
#[derive(Clone, Copy, Debug)]
pub struct Calls {
    /// The harness's SEQUENCE (`cs-step-get`, `me-euler`, ...).
    pub sequence: &'static str,
    /// Communication step (co-simulation) or Euler step (Model Exchange).
    pub h: f64,
    /// Continuous states and event indicators (Model Exchange).
    pub states: usize,
    pub indicators: usize,
    /// The variables set at each step, each advanced by `du` first; the variables read.
    pub inputs: &'static [&'static str],
    pub du: f64,
    pub outputs: &'static [&'static str],
    /// Steps before the measured loop (the first calls bind symbols and fill caches).
    pub warm_up: u32,
    /// Steps of the measured loop.
    pub steps: u32,
}

/// A unit binary ready for the harness: the library, its resources, its token and value
/// references, with the unpacked files kept as long as this lives.
pub struct Binary {
    fmi: Fmi,
    library: PathBuf,
    resources: String,
    token: String,
    references: HashMap<String, u32>,
    _files: Box<dyn std::any::Any>,
}

impl Binary {
    /// Unpacks `fmu` (with the master's safe unzip) and reads what the harness needs from its
    /// description.
    pub fn open(fmu: &Path, fmi: Fmi) -> Result<Self> {
        match fmi {
            Fmi::V2 => {
                let unit = fmi_master::Fmu::load(fmu)
                    .with_context(|| format!("cannot load {}", fmu.display()))?;
                let info = unit.info();
                Ok(Self {
                    fmi,
                    library: unit
                        .root()
                        .join("binaries/linux64")
                        .join(format!("{}.so", info.model_identifier)),
                    resources: unit.resource_uri(),
                    token: info.guid.clone(),
                    references: info
                        .variables
                        .iter()
                        .map(|v| (v.name.clone(), v.value_reference))
                        .collect(),
                    _files: Box::new(unit),
                })
            }
            Fmi::V3 => {
                let files = fmi_master::Unpacked::open(fmu)
                    .with_context(|| format!("cannot unpack {}", fmu.display()))?;
                let path = files.root().join("modelDescription.xml");
                let xml = std::fs::read_to_string(&path)
                    .with_context(|| format!("cannot read {}", path.display()))?;
                let attribute = |name| {
                    attribute(&xml, name)
                        .with_context(|| format!("{}: no {name}", path.display()))
                        .map(str::to_owned)
                };
                let identifier = attribute("modelIdentifier")?;
                let token = attribute("instantiationToken")?;
                Ok(Self {
                    fmi,
                    library: files
                        .root()
                        .join("binaries/x86_64-linux")
                        .join(format!("{identifier}.so")),
                    resources: format!("{}/", files.resources().display()),
                    token,
                    references: fmi3_value_references(&xml),
                    _files: Box::new(files),
                })
            }
        }
    }

    /// The value references of `names`, as the harness takes them: `1,3`, or `-` for none. An
    /// FMI 3.0 array is named with its number of elements, `q*3`, and passed on as `VR*3`.
    fn references(&self, names: &[&str]) -> Result<String> {
        if names.is_empty() {
            return Ok("-".into());
        }
        let list: Vec<String> = names
            .iter()
            .map(|name| {
                let (variable, elements) = split_elements(name);
                self.references
                    .get(variable)
                    .map(|vr| format!("{vr}{elements}"))
                    .with_context(|| format!("{}: no variable {variable}", self.library.display()))
            })
            .collect::<Result<_>>()?;
        Ok(list.join(","))
    }
}

/// `q*3` -> (`q`, `*3`): a variable and the element count the harness is told; `x0` -> (`x0`,
/// ``).
fn split_elements(name: &str) -> (&str, &str) {
    match name.find('*') {
        Some(i) => name.split_at(i),
        None => (name, ""),
    }
}

/// The value of the first attribute `name="..."` in `xml` (FMI 3.0 descriptions: the bench
/// reads only plain identifiers, tokens and numbers, no entities).
fn attribute<'a>(xml: &'a str, name: &str) -> Option<&'a str> {
    let start = xml
        .match_indices(&format!("{name}=\""))
        .map(|(i, _)| i)
        .find(|&i| xml[..i].ends_with(char::is_whitespace))?
        + name.len()
        + 2;
    xml[start..].split('"').next()
}

/// Every element of an FMI 3.0 description with a `name` and a `valueReference`.
fn fmi3_value_references(xml: &str) -> HashMap<String, u32> {
    xml.split('<')
        .filter_map(|element| {
            let tag = element.split('>').next()?;
            let name = attribute(tag, "name")?;
            let reference = attribute(tag, "valueReference")?.parse().ok()?;
            Some((name.to_owned(), reference))
        })
        .collect()
}

/// A measured loop: instructions per step and the values the run ended with (the same-work
/// check compares them).
#[derive(Clone, Debug)]
pub struct Count {
    pub per_step: f64,
    pub values: Vec<f64>,
}

/// The compiled harness.
pub struct Harness {
    program: PathBuf,
}

impl Harness {
    /// Writes the harness source into `dir` and compiles it with `cc -O2`.
    pub fn compile(dir: &Path) -> Result<Self> {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
        let source = dir.join("harness.c");
        std::fs::write(&source, SOURCE)?;
        let program = dir.join("harness");
        let out = Command::new("cc")
            .args(["-O2", "-Wall", "-Wextra", "-Werror", "-o"])
            .arg(&program)
            .arg(&source)
            .arg("-ldl")
            .output()
            .context("cannot run cc (Debian gcc) to compile the harness")?;
        if !out.status.success() {
            bail!(
                "cc could not compile {}:\n{}",
                source.display(),
                String::from_utf8_lossy(&out.stderr)
            );
        }
        Ok(Self { program })
    }

    /// Counts `calls` on `binary`, or on the harness's stubs (`None`: the harness's own loop),
    /// keeping callgrind's profile in `profile`.
    pub fn count(
        &self,
        fmi: Fmi,
        binary: Option<&Binary>,
        calls: &Calls,
        profile: &Path,
    ) -> Result<Count> {
        if let Some(binary) = binary
            && binary.fmi != fmi
        {
            bail!(
                "{} is not an {} binary",
                binary.library.display(),
                fmi.label()
            );
        }
        let (library, resources, token, inputs, outputs) = match binary {
            Some(b) => (
                b.library.clone().into_os_string(),
                b.resources.clone(),
                b.token.clone(),
                b.references(calls.inputs)?,
                b.references(calls.outputs)?,
            ),
            None => {
                let stub = |names: &[&str]| {
                    // Any references (with the element counts named): the stubs read none.
                    let list: Vec<String> = (0..names.len())
                        .map(|i| format!("{i}{}", split_elements(names[i]).1))
                        .collect();
                    if list.is_empty() {
                        "-".into()
                    } else {
                        list.join(",")
                    }
                };
                (
                    "-".into(),
                    "-".into(),
                    "-".into(),
                    stub(calls.inputs),
                    stub(calls.outputs),
                )
            }
        };
        let args: Vec<OsString> = vec![
            fmi.arg().into(),
            calls.sequence.into(),
            library,
            resources.into(),
            token.into(),
            calls.h.to_string().into(),
            calls.warm_up.to_string().into(),
            calls.steps.to_string().into(),
            calls.states.to_string().into(),
            calls.indicators.to_string().into(),
            calls.du.to_string().into(),
            inputs.into(),
            outputs.into(),
        ];
        callgrind(&self.program, &args, MEASURED, calls.steps, profile)
    }
}

/// Runs `program args` under callgrind, counting the function `measured` (and all it calls)
/// only, and returns the instructions per step of its `steps` and the `values:` line the
/// program printed.
pub fn callgrind(
    program: &Path,
    args: &[OsString],
    measured: &str,
    steps: u32,
    profile: &Path,
) -> Result<Count> {
    let out = Command::new("valgrind")
        // Every heap block from its own mapping, at the same offset in its page: the paths of
        // memset and memcpy that depend on a buffer's alignment then take the same branch in
        // every run (otherwise the units' set-up leaves their instances at addresses that
        // change from run to run, and RbfSmc's count moves by 7 instructions per step).
        .env("MALLOC_MMAP_THRESHOLD_", "0")
        .arg("--tool=callgrind")
        .arg(format!("--toggle-collect={measured}"))
        .arg(format!("--callgrind-out-file={}", profile.display()))
        .arg(program)
        .args(args)
        .output()
        .context("cannot run valgrind (Debian valgrind)")?;
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    if !out.status.success() {
        bail!(
            "{} {args:?} failed under callgrind:\n{stdout}{stderr}",
            program.display()
        );
    }
    let collected: u64 = stderr
        .lines()
        .find_map(|l| {
            l.split_once("Collected :")
                .and_then(|(_, n)| n.trim().parse().ok())
        })
        .with_context(|| format!("no `Collected :` line in callgrind's output: {stderr}"))?;
    let values = stdout
        .lines()
        .find_map(|l| l.strip_prefix("values:"))
        .with_context(|| format!("{} printed no `values:` line: {stdout}", program.display()))?
        .split_whitespace()
        .map(str::parse)
        .collect::<Result<Vec<f64>, _>>()
        .context("a bad `values:` line")?;
    Ok(Count {
        per_step: collected as f64 / f64::from(steps),
        values,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fmi3_descriptions_give_their_token_and_references() {
        let xml = r#"<fmiModelDescription fmiVersion="3.0" instantiationToken="{BD40}">
  <CoSimulation modelIdentifier="VanDerPol" fixedInternalStepSize="1e-2"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent"/>
    <Float64 name="der(x0)" valueReference="2" derivative="1"/>
    <Float64 name="x1" description="the valueReference" valueReference="3"/>
  </ModelVariables>"#;
        assert_eq!(attribute(xml, "instantiationToken"), Some("{BD40}"));
        assert_eq!(attribute(xml, "modelIdentifier"), Some("VanDerPol"));
        assert_eq!(attribute(xml, "StepSize"), None);
        let refs = fmi3_value_references(xml);
        assert_eq!(refs.len(), 3);
        assert_eq!((refs["der(x0)"], refs["x1"]), (2, 3));
    }
}
