//! The in-process side of the paper loop's rows: the `robotarm` model's own step, called
//! directly in this binary (`bench --calls-child`, run under callgrind), with the same inputs
//! the harness sets through the C ABI. As in the harness, `warm_up` and `bench_loop` are the
//! same inlined loop and callgrind counts only `bench_loop`.

use anyhow::{Context, Result, bail};
use nalgebra::Vector3;
use robotarm::control::{Controller, RbfParams, RbfSmc, Reference};
use robotarm::plant::{Arm, ArmParams};
use std::hint::black_box;

/// The function callgrind counts (`--toggle-collect`, a pattern on the demangled name).
pub const MEASURED: &str = "fmu_build::bench::calls::in_process::bench_loop*";

/// Which model step a child runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// `Arm::step` with the torque held at 0, then the state read (RobotArm3's fmi2DoStep +
    /// fmi2GetReal of q, dq with tau at its start value).
    Plant,
    /// The same with every torque advanced by `du` before the step (fmi2SetReal of tau first).
    PlantTorque,
    /// The closed loop's controller step, `Controller::step` of the RBF-NN SMC at the internal
    /// reference, with every q and dq advanced by `du` first (RbfSmc's fmi2SetReal of q, dq,
    /// fmi2GetReal of tau and fmi2DoStep).
    Rbf,
}

impl Kind {
    fn name(self) -> &'static str {
        match self {
            Self::Plant => "plant",
            Self::PlantTorque => "plant-torque",
            Self::Rbf => "rbf",
        }
    }

    /// The child's argument: `KIND:H:WARM:STEPS:DU`.
    pub fn spec(self, h: f64, warm_up: u32, steps: u32, du: f64) -> String {
        format!("{}:{h}:{warm_up}:{steps}:{du}", self.name())
    }
}

/// A model and the values its loop reads. (Unboxed on purpose, as the closed loop keeps its
/// controller: a box would add a load to the measured step.)
#[allow(clippy::large_enum_variant)]
enum Loop {
    Arm {
        arm: Arm,
        tau: Vector3<f64>,
        du: f64,
        state: [f64; 6],
    },
    Rbf {
        ctrl: RbfSmc,
        reference: Reference,
        q: Vector3<f64>,
        dq: Vector3<f64>,
        du: f64,
        tau: Vector3<f64>,
    },
}

impl Loop {
    /// Steps `first .. first + n` of `h`.
    #[inline(always)]
    fn steps(&mut self, h: f64, first: u32, n: u32) -> Result<()> {
        match self {
            Self::Arm {
                arm,
                tau,
                du,
                state,
            } => {
                let zero = Vector3::zeros();
                for k in first..first + n {
                    *tau += Vector3::repeat(*du);
                    arm.step(f64::from(k) * h, h, tau, &zero)?;
                    *state = arm.state();
                    black_box(&*state);
                }
            }
            Self::Rbf {
                ctrl,
                reference,
                q,
                dq,
                du,
                tau,
            } => {
                for k in first..first + n {
                    *q += Vector3::repeat(*du);
                    *dq += Vector3::repeat(*du);
                    let rf = reference.at(f64::from(k) * h);
                    *tau = Controller::step(ctrl, h, q, dq, &rf).tau;
                    black_box(&*tau);
                }
            }
        }
        Ok(())
    }

    /// What the FMU's read after the measured loop gives: q, dq; or tau at the end time with
    /// the inputs of the last step.
    fn values(&self, t: f64) -> Vec<f64> {
        match self {
            Self::Arm { arm, .. } => arm.state().to_vec(),
            Self::Rbf {
                ctrl,
                reference,
                q,
                dq,
                ..
            } => Controller::output(ctrl, q, dq, &reference.at(t))
                .tau
                .as_slice()
                .to_vec(),
        }
    }
}

#[inline(never)]
fn warm_up(model: &mut Loop, h: f64, n: u32) -> Result<()> {
    model.steps(h, 0, n)
}

#[inline(never)]
fn bench_loop(model: &mut Loop, h: f64, first: u32, n: u32) -> Result<()> {
    model.steps(h, first, n)
}

/// `bench --calls-child KIND:H:WARM:STEPS:DU`: runs the loop and prints `values: ...` as the
/// harness does.
pub fn child(spec: &str) -> Result<()> {
    let bad = || format!("--calls-child {spec}: expected KIND:H:WARM:STEPS:DU");
    let [kind, h, warm, steps, du] = spec.split(':').collect::<Vec<_>>()[..] else {
        bail!(bad());
    };
    let (h, du): (f64, f64) = (h.parse().with_context(bad)?, du.parse().with_context(bad)?);
    let (warm, steps): (u32, u32) = (warm.parse().with_context(bad)?, steps.parse()?);
    let mut model = match kind {
        "plant" | "plant-torque" => Loop::Arm {
            arm: Arm::new(ArmParams::default())?,
            tau: Vector3::zeros(),
            du: if kind == "plant" { 0.0 } else { du },
            state: [0.0; 6],
        },
        "rbf" => Loop::Rbf {
            ctrl: RbfSmc::new(RbfParams::default())?,
            reference: Reference::default(),
            q: Vector3::zeros(),
            dq: Vector3::zeros(),
            du,
            tau: Vector3::zeros(),
        },
        other => bail!("--calls-child: unknown kind {other}"),
    };
    // On a thread of its own: its stack is a fresh mapping, so the stack buffers of the step
    // sit at the same offsets whatever the size of the environment (the harness aligns its
    // stack for the same reason).
    let values = std::thread::scope(|scope| {
        scope
            .spawn(|| -> Result<Vec<f64>> {
                warm_up(&mut model, h, warm)?;
                bench_loop(&mut model, h, warm, steps)?;
                Ok(model.values(f64::from(warm + steps) * h))
            })
            .join()
            .map_err(|_| anyhow::anyhow!("the measuring thread panicked"))?
    })?;
    let text: Vec<String> = values.iter().map(|v| format!("{v:?}")).collect();
    println!("values: {}", text.join(" "));
    Ok(())
}
