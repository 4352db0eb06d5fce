//! What the controller units ([`crate::rbf_smc`], [`crate::fuzzy_smc`]) share: one copy of
//! their inputs, reference, output rows, gain rows, fast paths and directional derivatives.
//!
//! A *controller unit* is a co-simulation unit that wraps one sliding-mode control law of
//! [`robotarm::control`] for the 3-joint arm: a struct with the fields `ctrl` (the law's
//! controller, whose `params` carry `kv` and `lambda`), `io` ([`Io`]), `out` (the
//! [`ControlOutput`] of the last `calculate`) and `fresh` (whether `out` belongs to the current
//! state, parameters, inputs and communication point). [`impl_controller_unit!`] implements
//! [`ControllerUnit`] for such a struct; [`controller_model_items!`] adds the
//! [`CoSimModel`] items every controller unit implements alike. The outputs are a pure function
//! of the law's state and the current inputs, calculated in `calculate`; the state changes only
//! in doStep.
//!
//! Every controller table starts with the same rows, in this order (value references):
//!
//! | rows | value references | built by |
//! |---|---|---|
//! | inputs `q[i]`, `dq[i]`, `qd[i]`, `dqd[i]`, `ddqd[i]` | `0..15` | [`io_rows`] |
//! | outputs `tau[i]`, `e[i]`, `r[i]` and (RbfSmc) `fhat[i]` | `15..24` or `15..27` | [`io_rows`] |
//! | parameters `Kv[i]`, `Lambda[i]` (tunable) | next 6 | [`gain_rows`] |
//!
//! then the law's own parameters, and it ends with the reference rows `A[i]`, `omega`
//! (tunable) and `reference` (fixed, the `ReferenceSource` enumeration of
//! [`reference_enum`]), built by [`reference_rows`].

use crate::table::{
    NON_NEGATIVE, bounded, check_derivative_lengths, elem, finite_real, integer, per_joint,
    real_in, real_type, row,
};
use fmi_runtime::{
    Causality, CoSimModel, EnumItem, EnumType, StepOutcome, Value, VarType, Variability, Variable,
};
use robotarm::control::{ControlOutput, JointSensitivity, RefPoint, SineReference};
use serde::{Deserialize, Serialize};

/// Inputs, reference settings and the current communication point of a controller unit.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Io {
    /// The inputs q, dq, qd, dqd, ddqd (index with [`Q`] ... [`DDQD`]), in the order of their
    /// rows, value references `0..15`: one block, so that a call on consecutive references
    /// moves them with one copy ([`io_block`]).
    pub inputs: [[f64; 3]; 5],
    /// A[i] of the internal reference [rad].
    pub amplitude: [f64; 3],
    /// omega of the internal reference [rad/s].
    pub omega: f64,
    /// The `reference` enumeration: 1 internal, 2 external.
    pub reference: i32,
    /// The current communication point [s]: 0 until exitInitializationMode sets the start
    /// time, then advanced by every completed doStep.
    pub t: f64,
    /// True after exitInitializationMode: fixed parameters are frozen.
    pub initialized: bool,
}

impl Default for Io {
    fn default() -> Self {
        let s = SineReference::default();
        Self {
            inputs: [[0.0; 3]; 5],
            amplitude: s.amplitude,
            omega: s.omega,
            reference: REFERENCE_INTERNAL,
            t: 0.0,
            initialized: false,
        }
    }
}

/// The families of [`Io::inputs`] (measured angles and rates, reference angles, rates and
/// accelerations): the model's own column indices, so that the directional derivative's
/// sensitivities and the inputs share one numbering.
pub use robotarm::control::sens::{DDQD, DQ, DQD, Q, QD};

/// `reference` = internal.
pub const REFERENCE_INTERNAL: i32 = 1;
/// `reference` = external.
pub const REFERENCE_EXTERNAL: i32 = 2;

impl Io {
    pub fn external(&self) -> bool {
        self.reference == REFERENCE_EXTERNAL
    }

    /// The reference point at time `t`: the inputs (external) or the sine (internal).
    pub fn ref_point_at(&self, t: f64) -> RefPoint {
        if self.external() {
            RefPoint {
                qd: self.inputs[QD].into(),
                dqd: self.inputs[DQD].into(),
                ddqd: self.inputs[DDQD].into(),
            }
        } else {
            SineReference {
                amplitude: self.amplitude,
                omega: self.omega,
            }
            .at(t)
        }
    }

    /// The reference point at the current communication point.
    pub fn ref_point(&self) -> RefPoint {
        self.ref_point_at(self.t)
    }
}

/// What the shared rows and the directional derivative need from a controller unit.
pub trait ControllerUnit: CoSimModel {
    /// Output families in the table, in the order tau, e, r[, fhat] (the rows of
    /// [`JointSensitivity`]).
    const OUTPUT_FAMILIES: usize;
    fn io(&self) -> &Io;
    fn io_mut(&mut self) -> &mut Io;
    /// The outputs as the last `calculate` computed them.
    fn outputs(&self) -> &ControlOutput;
    /// Per-joint sensitivities of `[tau, e, r, fhat]` to `[q, dq, qd, dqd, ddqd]` at the current
    /// state, inputs and communication point.
    fn sensitivities(&self) -> [JointSensitivity; 3];
    /// The sliding-surface gains `(Kv, Lambda)`.
    fn gains(&self) -> (&[f64; 3], &[f64; 3]);
    /// The sliding-surface gains for writing through the table (the outputs are no longer
    /// those of the current parameters, as with [`ControllerUnit::io_mut`]).
    fn gains_mut(&mut self) -> (&mut [f64; 3], &mut [f64; 3]);
    /// Whether the outputs belong to the current state, parameters, inputs and communication
    /// point (set by `calculate`, cleared by every write through the table and by doStep).
    fn fresh(&self) -> bool;

    /// The start of every controller's doStep: refused before exitInitializationMode; the
    /// outputs of the current communication point (the sample the step uses) calculated unless
    /// fresh; `Some(discard)` when they are not finite (the step is discarded, the state kept).
    #[inline]
    fn step_sample(&mut self) -> Result<Option<StepOutcome>, String> {
        if !self.io().initialized {
            return Err("doStep before exitInitializationMode".into());
        }
        if !self.fresh() {
            self.calculate();
        }
        if !finite_output(self.outputs()) {
            return Ok(Some(StepOutcome::Discard(format!(
                "the outputs at t = {} are not finite; state kept",
                self.io().t
            ))));
        }
        Ok(None)
    }
}

/// The inputs come first in every controller table: 5 families of 3 (q, dq, qd, dqd, ddqd),
/// value references `0..15`, then the outputs, 3 per family, from value reference 15 on.
pub const N_INPUT_ROWS: usize = 15;
/// Input families, in the order of the table and of the columns of [`JointSensitivity`].
pub const INPUT_FAMILIES: [&str; 5] = ["q", "dq", "qd", "dqd", "ddqd"];

pub const REFERENCE_ITEMS: &[EnumItem] = &[
    EnumItem {
        value: REFERENCE_INTERNAL,
        name: "internal",
        description: "q_d,i = A_i sin(omega t)",
    },
    EnumItem {
        value: REFERENCE_EXTERNAL,
        name: "external",
        description: "q_d, dq_d, ddq_d from the inputs qd, dqd, ddqd",
    },
];

/// The `ReferenceSource` enumeration type.
pub fn reference_enum() -> EnumType {
    EnumType {
        name: "ReferenceSource",
        description: "Where the controller takes its reference trajectory from",
        items: REFERENCE_ITEMS,
    }
}

/// Variables a controller output depends on: `per_joint` families (`Kv` means `Kv[i]` for
/// the output of joint i) and `shared` scalars.
#[derive(Clone, Copy)]
pub struct TauTerms {
    pub per_joint: &'static [&'static str],
    pub shared: &'static [&'static str],
}

/// The input rows (q, dq, qd, dqd, ddqd) and the output rows tau, e, r and, if `with_fhat`,
/// fhat, with their true per-joint dependencies: `e[i]` on `q[i]`, `qd[i]`; `r[i]` on `q[i]`,
/// `dq[i]`, `qd[i]`, `dqd[i]`; `fhat[i]` on all five inputs of joint i; `tau[i]` on
/// `tau_depends_on` (input family names) of joint i.
///
/// At initialization (the InitialUnknowns dependencies) W is zero, so fhat depends on nothing;
/// e and r depend on their inputs and on the reference settings, r also on Lambda; tau on what
/// r does, on Kv and on `tau_initial` (the unit's own terms of the law).
pub fn io_rows<M: ControllerUnit>(
    with_fhat: bool,
    tau_depends_on: &[&str],
    tau_initial: TauTerms,
) -> Vec<Variable<M>> {
    use Causality::{Input, Output};
    use Variability::Continuous;
    let mut v: Vec<Variable<M>> = Vec::new();
    let angle = || real_type(Some("Angle"), None);
    let vel = || real_type(Some("AngularVelocity"), None);
    let acc = || real_type(Some("AngularAcceleration"), None);
    per_joint(
        &mut v,
        "q",
        "Measured angle",
        "rad",
        Input,
        Continuous,
        angle(),
        |s, i| Value::Real(s.io().inputs[Q][i]),
        Some(|s, i, x| {
            s.io_mut().inputs[Q][i] = finite_real(elem("q", i), x)?;
            Ok(())
        }),
    );
    per_joint(
        &mut v,
        "dq",
        "Measured angular velocity",
        "rad/s",
        Input,
        Continuous,
        vel(),
        |s, i| Value::Real(s.io().inputs[DQ][i]),
        Some(|s, i, x| {
            s.io_mut().inputs[DQ][i] = finite_real(elem("dq", i), x)?;
            Ok(())
        }),
    );
    per_joint(
        &mut v,
        "qd",
        "Desired angle (used when reference = 2, external)",
        "rad",
        Input,
        Continuous,
        angle(),
        |s, i| Value::Real(s.io().inputs[QD][i]),
        Some(|s, i, x| {
            s.io_mut().inputs[QD][i] = finite_real(elem("qd", i), x)?;
            Ok(())
        }),
    );
    per_joint(
        &mut v,
        "dqd",
        "Desired angular velocity (used when reference = 2, external)",
        "rad/s",
        Input,
        Continuous,
        vel(),
        |s, i| Value::Real(s.io().inputs[DQD][i]),
        Some(|s, i, x| {
            s.io_mut().inputs[DQD][i] = finite_real(elem("dqd", i), x)?;
            Ok(())
        }),
    );
    per_joint(
        &mut v,
        "ddqd",
        "Desired angular acceleration (used when reference = 2, external)",
        "rad/s2",
        Input,
        Continuous,
        acc(),
        |s, i| Value::Real(s.io().inputs[DDQD][i]),
        Some(|s, i, x| {
            s.io_mut().inputs[DDQD][i] = finite_real(elem("ddqd", i), x)?;
            Ok(())
        }),
    );
    debug_assert_eq!(v.len(), N_INPUT_ROWS);
    let torque = || real_type(Some("Torque"), None);
    per_joint(
        &mut v,
        "tau",
        "Control torque",
        "N.m",
        Output,
        Continuous,
        torque(),
        |s, i| Value::Real(s.outputs().tau[i]),
        None,
    );
    per_joint(
        &mut v,
        "e",
        "Tracking error e = q_d - q",
        "rad",
        Output,
        Continuous,
        angle(),
        |s, i| Value::Real(s.outputs().e[i]),
        None,
    );
    per_joint(
        &mut v,
        "r",
        "Sliding variable r = (dq_d - dq) + Lambda e",
        "rad/s",
        Output,
        Continuous,
        vel(),
        |s, i| Value::Real(s.outputs().r[i]),
        None,
    );
    if with_fhat {
        per_joint(
            &mut v,
            "fhat",
            "Network estimate of the unknown dynamics f",
            "N.m",
            Output,
            Continuous,
            torque(),
            |s, i| Value::Real(s.outputs().fhat[i]),
            None,
        );
    }
    for out in v.iter_mut().skip(N_INPUT_ROWS) {
        let i = out.index;
        let on: &[&str] = match out.name.split('[').next().unwrap_or_default() {
            "tau" => tau_depends_on,
            "e" => &["q", "qd"],
            "r" => &["q", "dq", "qd", "dqd"],
            _ => &INPUT_FAMILIES,
        };
        out.depends_on = on.iter().map(|b| elem(b, i).to_string()).collect();
        const E: TauTerms = TauTerms {
            per_joint: &["q", "qd"],
            shared: &["reference"],
        };
        const R: TauTerms = TauTerms {
            per_joint: &["q", "qd", "dq", "dqd", "A", "Lambda"],
            shared: &["reference", "omega"],
        };
        let terms: &[TauTerms] = match out.name.split('[').next().unwrap_or_default() {
            "tau" => &[
                R,
                TauTerms {
                    per_joint: &["Kv"],
                    shared: &[],
                },
                tau_initial,
            ],
            "e" => &[E],
            "r" => &[R],
            _ => &[],
        };
        out.initial_depends_on = Some(
            terms
                .iter()
                .flat_map(|t| {
                    t.per_joint
                        .iter()
                        .map(move |b| elem(b, i).to_string())
                        .chain(t.shared.iter().map(|s| s.to_string()))
                })
                .collect(),
        );
    }
    debug_assert_eq!(v.len(), N_INPUT_ROWS + 3 * M::OUTPUT_FAMILIES);
    v
}

/// The fast fmi2GetReal of a controller unit's input and output rows, laid out as [`io_rows`]
/// builds them (inputs `0..15` by family then joint, outputs from 15 on); other rows are left to
/// the table's getters. [`fmi_runtime::check_real_fast_paths`] in the tests keeps the two equal.
#[inline]
pub fn io_get_real_fast<M: ControllerUnit>(m: &M, vr: usize) -> Option<f64> {
    if vr < N_INPUT_ROWS {
        return Some(m.io().inputs.as_flattened()[vr]);
    }
    let (values, start) = output_family::<M>(m.outputs(), vr)?;
    Some(values[vr - start])
}

/// The output family (tau, e, r, fhat: each its own vector) holding the value reference `vr`,
/// and the family's first reference. Ranges rather than `vr / 3`: a compare chain or jump
/// table, no division.
#[inline]
fn output_family<M: ControllerUnit>(out: &ControlOutput, vr: usize) -> Option<(&[f64], usize)> {
    const _: () = assert!(N_INPUT_ROWS == 15, "the families below start at 15");
    Some(match vr {
        15..18 => (out.tau.as_slice(), 15),
        18..21 => (out.e.as_slice(), 18),
        21..24 => (out.r.as_slice(), 21),
        24..27 if M::OUTPUT_FAMILIES == 4 => (out.fhat.as_slice(), 24),
        _ => return None,
    })
}

/// The fast fmi2SetReal of a controller unit's input rows (`0..15`, see [`io_get_real_fast`]):
/// the same write as their setters in [`io_rows`], through [`ControllerUnit::io_mut`]. Their only
/// check (finite) the runtime has made before calling (see [`CoSimModel::set_real_fast`]).
#[inline]
pub fn io_set_real_fast<M: ControllerUnit>(
    m: &mut M,
    vr: usize,
    x: f64,
) -> Option<Result<(), String>> {
    if vr >= N_INPUT_ROWS {
        return None;
    }
    m.io_mut().inputs.as_flattened_mut()[vr] = x;
    Some(Ok(()))
}

/// The block fmi2GetReal of a controller unit ([`CoSimModel::real_block`]): any run of the
/// inputs (`0..15`, one block), or a run within one output family (tau, e, r, fhat: each its
/// own vector).
#[inline]
pub fn io_block<M: ControllerUnit>(m: &M, first: usize, len: usize) -> Option<&[f64]> {
    let end = first.checked_add(len)?;
    if end <= N_INPUT_ROWS {
        return Some(&m.io().inputs.as_flattened()[first..end]);
    }
    let (values, start) = output_family::<M>(m.outputs(), first)?;
    values.get(first - start..end - start)
}

/// The block fmi2SetReal of a controller unit ([`CoSimModel::real_block_mut`]): any run of the
/// inputs, whose setters only store (their check, finite, the runtime has made).
#[inline]
pub fn io_block_mut<M: ControllerUnit>(m: &mut M, first: usize, len: usize) -> Option<&mut [f64]> {
    let end = first.checked_add(len)?;
    (end <= N_INPUT_ROWS).then(|| &mut m.io_mut().inputs.as_flattened_mut()[first..end])
}

/// The rows `Kv[i]` and `Lambda[i]` (tunable, >= 0) of the sliding surface
/// `r = de + Lambda e` and the gain `Kv` on `r`, which every control law has.
pub fn gain_rows<M: ControllerUnit>() -> Vec<Variable<M>> {
    use Causality::Parameter;
    use Variability::Tunable;
    let mut v: Vec<Variable<M>> = Vec::new();
    per_joint(
        &mut v,
        "Kv",
        "Gain Kv on the sliding variable r (tunable)",
        "N.m.s/rad, >= 0",
        Parameter,
        Tunable,
        bounded(None, Some("N.m.s/rad"), Some(0.0), None),
        |s, i| Value::Real(s.gains().0[i]),
        Some(|s, i, x| {
            let x = real_in(elem("Kv", i), x, |x| x >= 0.0, NON_NEGATIVE)?;
            s.gains_mut().0[i] = x;
            Ok(())
        }),
    );
    per_joint(
        &mut v,
        "Lambda",
        "Sliding-surface gain Lambda in r = de + Lambda e (tunable)",
        "1/s, >= 0",
        Parameter,
        Tunable,
        bounded(None, Some("1/s"), Some(0.0), None),
        |s, i| Value::Real(s.gains().1[i]),
        Some(|s, i, x| {
            let x = real_in(elem("Lambda", i), x, |x| x >= 0.0, NON_NEGATIVE)?;
            s.gains_mut().1[i] = x;
            Ok(())
        }),
    );
    v
}

/// The rows `A[i]`, `omega` (tunable) and `reference` (fixed).
pub fn reference_rows<M: ControllerUnit>() -> Vec<Variable<M>> {
    use Causality::Parameter;
    use Variability::{Fixed, Tunable};
    let mut v: Vec<Variable<M>> = Vec::new();
    per_joint(
        &mut v,
        "A",
        "Amplitude of the internal reference q_d = A sin(omega t) (tunable)",
        "rad",
        Parameter,
        Tunable,
        real_type(Some("Angle"), None),
        |s, i| Value::Real(s.io().amplitude[i]),
        Some(|s, i, x| {
            s.io_mut().amplitude[i] = finite_real(elem("A", i), x)?;
            Ok(())
        }),
    );
    v.push(row(
        "omega".into(),
        "Angular frequency of the internal reference q_d = A sin(omega t) (tunable) [rad/s]".into(),
        Parameter,
        Tunable,
        real_type(Some("AngularVelocity"), None),
        0,
        |s, _| Value::Real(s.io().omega),
        Some(|s, _, x| {
            s.io_mut().omega = finite_real("omega", x)?;
            Ok(())
        }),
    ));
    v.push(row(
        "reference".into(),
        "Reference source: 1 internal (A sin(omega t)), 2 external (inputs qd, dqd, ddqd) [-]"
            .into(),
        Parameter,
        Fixed,
        VarType::Enumeration {
            declared_type: "ReferenceSource",
        },
        0,
        |s, _| Value::Integer(s.io().reference),
        Some(|s, _, x| {
            let n = integer("reference", x)?;
            if !(REFERENCE_INTERNAL..=REFERENCE_EXTERNAL).contains(&n) {
                return Err(format!(
                    "reference = {n} is out of range: must be 1 (internal) or 2 (external)"
                ));
            }
            s.io_mut().reference = n;
            Ok(())
        }),
    ));
    v
}

/// Directional derivative of a controller unit.
///
/// Outputs with respect to the inputs (value references `0..15`) are exact, from the
/// controller's per-joint sensitivities: the controllers are decoupled, so an output of joint
/// i has derivative 0 with respect to the inputs of the other joints, and with the internal
/// reference the reference inputs have no effect (derivative 0). Any other pair (a known
/// that is not an input, an unknown that is not an output) is refused, as the runtime refuses
/// it before calling.
pub fn directional<M: ControllerUnit>(
    m: &M,
    unknowns: &[usize],
    knowns: &[usize],
    dv_known: &[f64],
    dv_unknown: &mut [f64],
) -> Result<(), String> {
    check_derivative_lengths(unknowns, knowns, dv_known, dv_unknown)?;
    let out_end = N_INPUT_ROWS + 3 * M::OUTPUT_FAMILIES;
    let is_output = |u: usize| (N_INPUT_ROWS..out_end).contains(&u);
    let is_input = |k: usize| k < N_INPUT_ROWS;
    // The runtime refuses any other pair before calling; this model-level check keeps the
    // function total for in-process callers, rather than guessing at other pairs.
    if let Some(&u) = unknowns.iter().find(|&&u| !is_output(u)) {
        return Err(format!("value reference {u} is not an output"));
    }
    if let Some(&k) = knowns.iter().find(|&&k| !is_input(k)) {
        return Err(format!("value reference {k} is not an input"));
    }
    let s = m.sensitivities();
    let external = m.io().external();
    for (slot, &u) in dv_unknown.iter_mut().zip(unknowns) {
        *slot = 0.0;
        let (family, joint) = ((u - N_INPUT_ROWS) / 3, (u - N_INPUT_ROWS) % 3);
        for (&k, &dv) in knowns.iter().zip(dv_known) {
            let column = k / 3;
            if k % 3 == joint && (external || column < 2) {
                *slot += s[joint][family][column] * dv;
            }
        }
    }
    Ok(())
}

/// The checks of a restored controller's inputs and reference settings (every value a setter
/// would have refused is refused).
pub fn check_io(io: &Io) -> Result<(), String> {
    if io
        .inputs
        .iter()
        .chain([&io.amplitude])
        .flatten()
        .chain([&io.omega, &io.t])
        .any(|x| !x.is_finite())
    {
        return Err("an input or reference value is not finite".into());
    }
    if !matches!(io.reference, 1 | 2) {
        return Err(format!("reference = {} is not 1 or 2", io.reference));
    }
    Ok(())
}

/// Whether every entry of an output is finite.
#[inline]
pub fn finite_output(o: &ControlOutput) -> bool {
    // `x * 0.0` is exactly (+/-) 0 for a finite x and NaN for an infinite or NaN one, so the sum
    // is 0 exactly when every entry is finite: one test per call instead of a branch per entry.
    let mut acc = 0.0;
    for v in [&o.tau, &o.e, &o.r, &o.fhat] {
        for x in v.iter() {
            acc += x * 0.0;
        }
    }
    acc == 0.0
}

/// Implements [`ControllerUnit`] for a controller unit struct (fields `ctrl`, `io`, `out`,
/// `fresh`, see the module documentation) with `$families` output families (3: tau, e, r;
/// 4: also fhat).
macro_rules! impl_controller_unit {
    ($unit:ty, $families:expr) => {
        impl $crate::controller::ControllerUnit for $unit {
            const OUTPUT_FAMILIES: usize = $families;
            #[inline]
            fn io(&self) -> &$crate::controller::Io {
                &self.io
            }
            #[inline]
            fn io_mut(&mut self) -> &mut $crate::controller::Io {
                self.fresh = false;
                &mut self.io
            }
            #[inline]
            fn outputs(&self) -> &::robotarm::control::ControlOutput {
                &self.out
            }
            fn sensitivities(&self) -> [::robotarm::control::JointSensitivity; 3] {
                self.ctrl.sensitivities(
                    &self.io.inputs[$crate::controller::Q].into(),
                    &self.io.inputs[$crate::controller::DQ].into(),
                    &self.io.ref_point(),
                )
            }
            #[inline]
            fn gains(&self) -> (&[f64; 3], &[f64; 3]) {
                (&self.ctrl.params.kv, &self.ctrl.params.lambda)
            }
            #[inline]
            fn gains_mut(&mut self) -> (&mut [f64; 3], &mut [f64; 3]) {
                self.fresh = false;
                (&mut self.ctrl.params.kv, &mut self.ctrl.params.lambda)
            }
            #[inline]
            fn fresh(&self) -> bool {
                self.fresh
            }
        }
    };
}
pub(crate) use impl_controller_unit;

/// The [`CoSimModel`] items every controller unit implements alike, to be invoked inside its
/// `impl CoSimModel` block: `real_types` (the shared declared types), `exit_initialization`
/// (validate the whole parameter set, reset the law's state, take the start time, calculate),
/// the fast fmi2GetReal/SetReal paths of [`io_get_real_fast`] and [`io_set_real_fast`], and
/// the [`directional`] derivative.
macro_rules! controller_model_items {
    () => {
        fn real_types() -> Vec<::fmi_runtime::RealType> {
            $crate::common::real_types()
        }

        fn exit_initialization(&mut self, start_time: f64) -> Result<(), String> {
            self.ctrl.params.validate().map_err(|e| e.to_string())?;
            self.ctrl.reset();
            self.io.t = start_time;
            self.io.initialized = true;
            self.calculate();
            Ok(())
        }

        #[inline]
        fn get_real_fast(&self, vr: usize) -> Option<f64> {
            $crate::controller::io_get_real_fast(self, vr)
        }

        #[inline]
        fn set_real_fast(&mut self, vr: usize, x: f64) -> Option<Result<(), String>> {
            $crate::controller::io_set_real_fast(self, vr, x)
        }

        #[inline]
        fn real_block(&self, first: usize, len: usize) -> Option<&[f64]> {
            $crate::controller::io_block(self, first, len)
        }

        #[inline]
        fn real_block_mut(&mut self, first: usize, len: usize) -> Option<&mut [f64]> {
            $crate::controller::io_block_mut(self, first, len)
        }

        fn directional_derivative(
            &self,
            unknowns: &[usize],
            knowns: &[usize],
            dv_known: &[f64],
            dv_unknown: &mut [f64],
        ) -> Option<Result<(), String>> {
            Some($crate::controller::directional(
                self, unknowns, knowns, dv_known, dv_unknown,
            ))
        }
    };
}
pub(crate) use controller_model_items;

#[cfg(test)]
mod tests {
    use super::*;

    /// Every entry is tested: one infinite or NaN entry anywhere makes the output not finite;
    /// the largest finite values and signed zeros do not.
    #[test]
    fn finite_output_looks_at_every_entry() {
        let base = ControlOutput {
            tau: [f64::MAX, -0.0, 1.0].into(),
            e: [-f64::MAX, 0.0, f64::MIN_POSITIVE].into(),
            r: [1e300, -1e300, 5e-324].into(),
            fhat: [0.5, -2.0, 3.0].into(),
        };
        assert!(finite_output(&base));
        for k in 0..12 {
            for bad in [f64::INFINITY, f64::NEG_INFINITY, f64::NAN] {
                let mut o = base;
                let family = [&mut o.tau, &mut o.e, &mut o.r, &mut o.fhat];
                family.into_iter().nth(k / 3).unwrap()[k % 3] = bad;
                assert!(!finite_output(&o), "entry {k} = {bad}");
            }
        }
    }
}
