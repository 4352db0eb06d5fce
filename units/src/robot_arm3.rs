//! The RobotArm3 unit: the 3-joint arm plant of [`robotarm::plant`] (docs/MODEL.md section 1) as
//! an FMI 2.0 co-simulation unit.
//!
//! Inputs `tau[i]`, `tau_ext[i]` [N.m] are held over each communication step; outputs `q[i]`
//! \[rad\], `dq[i]` [rad/s] are the state at the communication point (no direct feedthrough).
//!
//! Variability: `model`, `substeps`, `disturbance`, `m`, `l`, `J`, `q0`, `dq0` are fixed (set
//! before exitInitializationMode); `g`, `fv`, `fc`, `alpha`, `beta` are tunable and may change
//! between steps (they take effect at the next doStep). `disturbance` is applied once, at
//! exitInitializationMode: 0 (custom) keeps `alpha`/`beta` as set, 1-3 overwrite them with the
//! preset none/general/large. The start of `alpha`/`beta` is the general preset.

use fmi_runtime::{
    CoSimModel, Declaration, Enumeration, RealType, StateVector, StepOutcome, VarType, Variable,
};
use robotarm::plant::{
    Arm, ArmModel, ArmParams, DisturbancePreset, FrictionModes, MAX_SUBSTEPS, PlantError,
    STATE_LIMIT,
};
use serde::{Deserialize, Serialize};
use std::borrow::Cow;

/// The plant unit: parameters as set through the table, the plant, and the held inputs.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct RobotArm3 {
    /// The parameters as set (alpha/beta replaced by the preset at exit_initialization; q0,
    /// dq0 taken from `start` then).
    params: ArmParams,
    /// `[q0, dq0]` as set: the outputs q, dq until the run is prepared.
    start: [f64; 6],
    /// The `disturbance` preset; `None`: custom.
    disturbance: Option<DisturbancePreset>,
    arm: Arm,
    tau: [f64; 3],
    tau_ext: [f64; 3],
    /// True after exit_initialization: the outputs come from `arm`.
    initialized: bool,
    /// Model Exchange: the friction modes held between events, set by the first event update
    /// (fmi2NewDiscreteStates after initialization) when `friction_events`; `None` before it,
    /// without `friction_events` and in co-simulation, where every evaluation takes `sgn(dq)`
    /// as it is.
    modes: Option<FrictionModes>,
    /// Model Exchange only: Coulomb friction by events (modes held between them, stick-slip)
    /// if true; `sgn(dq)` at every evaluation and no events if false.
    friction_events: bool,
}

static ARM_MODEL: Enumeration<ArmModel, 3> = Enumeration::new(
    "ArmModel",
    "Which equations of the arm the plant uses",
    [
        (
            1,
            "paper",
            "the paper's equations as printed (docs/MODEL.md 1a)",
            ArmModel::Paper,
        ),
        (
            2,
            "planar",
            "consistent vertical-plane 3R arm with point masses (docs/MODEL.md 1b)",
            ArmModel::Planar,
        ),
        (
            3,
            "elbow",
            "consistent spatial elbow arm: base yaw, shoulder and elbow pitch (docs/MODEL.md 1c)",
            ArmModel::Elbow,
        ),
    ],
);

/// The presets, and custom (`None`): alpha and beta as set.
static DISTURBANCE: Enumeration<Option<DisturbancePreset>, 4> = Enumeration::new(
    "DisturbancePreset",
    "Disturbance preset applied to alpha and beta at initialization",
    [
        (0, "custom", "use alpha and beta as set", None),
        (1, "none", "alpha = 0", Some(DisturbancePreset::None)),
        (
            2,
            "general",
            "alpha = (0.8, 4.5, 4.5) N.m, beta = 1",
            Some(DisturbancePreset::General),
        ),
        (
            3,
            "large",
            "alpha = (37, 118, 118) N.m, beta = 1",
            Some(DisturbancePreset::Large),
        ),
    ],
);

impl RobotArm3 {
    /// The plant, for in-process users and tests.
    pub fn arm(&self) -> &Arm {
        &self.arm
    }

    /// The parameters the run takes: as set, with the start state and the disturbance preset.
    fn prepared(&self) -> ArmParams {
        let mut params = self.params.clone();
        params.q0.copy_from_slice(&self.start[..3]);
        params.dq0.copy_from_slice(&self.start[3..]);
        match self.disturbance {
            Some(preset) => params.with_disturbance(preset),
            None => params,
        }
    }

    /// The plant the Model Exchange functions evaluate and the friction modes it holds: the
    /// run's after exitInitializationMode; in Initialization Mode one from the start state and
    /// the parameters as the run will take them (the disturbance preset applied), at the start
    /// time, with no modes.
    fn evaluated(&self) -> Result<(Cow<'_, Arm>, Option<&FrictionModes>), String> {
        if self.initialized {
            return Ok((Cow::Borrowed(&self.arm), self.modes.as_ref()));
        }
        let mut arm = Arm::new(self.prepared()).map_err(|e| e.to_string())?;
        arm.set_time(self.arm.time());
        Ok((Cow::Owned(arm), None))
    }

    /// `[q, dq]`: the start values before the run is prepared, the plant state after.
    fn state(&self) -> &[f64] {
        if self.initialized {
            self.arm.state_ref()
        } else {
            &self.start
        }
    }
}

impl CoSimModel for RobotArm3 {
    const MODEL_IDENTIFIER: &'static str = "RobotArm3";
    const DESCRIPTION: &'static str = "3-joint robot arm plant (paper, planar or elbow model) with viscous and Coulomb friction and a sinusoidal disturbance, integrated by RK4 with the torque held over each step";

    fn variables() -> Vec<Variable<Self>> {
        let mut d = Declaration::<Self>::new();
        d.input("tau[3]", "Control torque of joint {i} (held over the step)")
            .of("Torque")
            .slice(|s| &s.tau, |s| &mut s.tau);
        d.input(
            "tau_ext[3]",
            "External torque added to tau of joint {i} (load or injected disturbance)",
        )
        .of("Torque")
        .slice(|s| &s.tau_ext, |s| &mut s.tau_ext);
        d.output("q[3]", "Angle of joint {i}")
            .of("Angle")
            .initially(&["q0[i]"])
            .and("dq[3]", "Angular velocity of joint {i}")
            .of("AngularVelocity")
            .initially(&["dq0[i]"])
            .view(Self::state);
        d.fixed("model", "Arm model: 1 paper (default), 2 planar, 3 elbow")
            .enumerated(&ARM_MODEL, |s| &s.params.model, |s| &mut s.params.model);
        d.fixed("disturbance", "Disturbance preset applied at initialization: 0 custom (alpha, beta as set), 1 none, 2 general, 3 large")
            .enumerated(&DISTURBANCE, |s| &s.disturbance, |s| &mut s.disturbance);
        d.fixed("substeps", "RK4 substeps per communication step")
            .integer(1, MAX_SUBSTEPS as i32)
            .ints(
                |s, _| s.params.substeps as i32,
                |s, _, v| s.params.substeps = v as u32,
            );
        d.fixed("m[3]", "Mass of link {i}")
            .of("Mass")
            .above(0.0)
            .slice(|s| &s.params.m, |s| &mut s.params.m);
        d.fixed("l[3]", "Length of link {i}")
            .of("Length")
            .above(0.0)
            .slice(|s| &s.params.l, |s| &mut s.params.l);
        d.fixed("J[3]", "Inertia added to M_ii of joint {i}")
            .of("MomentOfInertia")
            .above(0.0)
            .slice(|s| &s.params.j, |s| &mut s.params.j);
        d.tunable("g", "Gravitational acceleration")
            .unit("m/s2")
            .min(0.0)
            .scalar(|s| &s.params.g, |s| &mut s.params.g);
        d.tunable("fv[3]", "Viscous friction coefficient of joint {i}")
            .unit("N.m.s/rad")
            .min(0.0)
            .slice(|s| &s.params.fv, |s| &mut s.params.fv);
        d.tunable("fc[3]", "Coulomb friction torque of joint {i}")
            .unit("N.m")
            .min(0.0)
            .slice(|s| &s.params.fc, |s| &mut s.params.fc);
        d.tunable("alpha[3]", "Disturbance amplitude of joint {i}, tau_d = alpha sin(beta pi t) (overwritten at initialization unless disturbance = 0)")
            .unit("N.m")
            .slice(|s| &s.params.alpha, |s| &mut s.params.alpha);
        d.tunable("beta[3]", "Disturbance frequency factor of joint {i}, tau_d = alpha sin(beta pi t) (overwritten at initialization unless disturbance = 0)")
            .unit("1")
            .slice(|s| &s.params.beta, |s| &mut s.params.beta);
        d.fixed("q0[3]", "Initial angle of joint {i}")
            .of("Angle")
            .within(-STATE_LIMIT, STATE_LIMIT)
            .and("dq0[3]", "Initial angular velocity of joint {i}")
            .of("AngularVelocity")
            .slice(|s| &s.start, |s| &mut s.start);
        d.fixed("friction_events", "Model Exchange: Coulomb friction by events (its sign held between events, stick-slip), for variable-step solvers; false: sgn(dq) at every evaluation, as the co-simulation RK4 stages take it, and no events. Co-simulation ignores it (always sgn(dq) in every RK4 stage)")
            .boolean()
            .bools(|s, _| s.friction_events, |s, _, v| s.friction_events = v);
        d.rows()
    }

    fn real_types() -> Vec<RealType> {
        crate::common::real_types()
    }

    fn documentation_html() -> String {
        include_str!("../doc/RobotArm3.html").into()
    }

    fn new(_resources: Option<&std::path::Path>) -> Self {
        let params = ArmParams::default();
        let arm = Arm::new(params.clone()).expect("the default parameters are valid");
        let mut start = [0.0; 6];
        start[..3].copy_from_slice(&params.q0);
        start[3..].copy_from_slice(&params.dq0);
        RobotArm3 {
            params,
            start,
            disturbance: None,
            arm,
            tau: [0.0; 3],
            tau_ext: [0.0; 3],
            initialized: false,
            modes: None,
            friction_events: true,
        }
    }

    fn exit_initialization(&mut self, _start_time: f64) -> Result<(), String> {
        let params = self.prepared();
        self.arm = Arm::new(params.clone()).map_err(|e| e.to_string())?;
        self.params = params;
        self.initialized = true;
        self.modes = None;
        Ok(())
    }

    /// A tunable parameter changed between steps: the plant takes the new set, validated.
    fn tuned(&mut self) -> Result<(), String> {
        self.arm
            .set_params(self.params.clone())
            .map_err(|e| e.to_string())
    }

    fn check_restored(&self) -> Result<(), String> {
        self.params.validate().map_err(|e| e.to_string())?;
        // The plant's own parameters, its state and time.
        self.arm.check().map_err(|e| e.to_string())?;
        // After exitInitializationMode the plant runs on the table's parameters (`tuned` keeps
        // them equal); before it, the plant is rebuilt from the table then.
        if self.initialized && self.arm.params() != &self.params {
            return Err("the parameters and the plant's parameters differ".into());
        }
        // Friction modes come from an event update of a run with friction events.
        if let Some(modes) = &self.modes {
            if !self.initialized || !self.friction_events {
                return Err(format!(
                    "friction modes {modes:?} without a run with friction_events"
                ));
            }
            self.arm.check_modes(modes).map_err(|e| e.to_string())?;
        }
        Ok(())
    }

    // Compiled into fmi2DoStep and fmi3DoStep (a function of this crate is inlined into the
    // unit's cdylib only when marked): 23 instructions a step. RbfSmc's step and calculate
    // measured no better marked.
    #[inline]
    fn do_step(&mut self, t: f64, h: f64) -> Result<StepOutcome, String> {
        let tau = self.tau.into();
        let tau_ext = self.tau_ext.into();
        match self.arm.step(t, h, &tau, &tau_ext) {
            Ok(()) => Ok(StepOutcome::Ok),
            // A caller error (bad h, non-finite input): fmi2Error.
            Err(e @ PlantError::InvalidInput { .. }) => Err(e.to_string()),
            // The plant could not take the step; it kept its state: fmi2Discard.
            Err(e) => Ok(StepOutcome::Discard(e.to_string())),
        }
    }

    const MODEL_EXCHANGE: Option<fmi_runtime::ModelExchangeHooks<Self>> =
        Some(fmi_runtime::model_exchange::hooks::<Self>());
}

/// Model Exchange (docs/FMI.md section 4a): the states are `q`, `dq`; their derivatives are
/// [`Arm::derivatives`], the function each RK4 stage of the co-simulation step evaluates, at
/// the time and state the importer set, with `tau + tau_ext` as set (held).
impl fmi_runtime::ModelExchange for RobotArm3 {
    const STATES: &'static [&'static str] = &["q[1]", "q[2]", "q[3]", "dq[1]", "dq[2]", "dq[3]"];

    fn state_derivatives() -> Vec<fmi_runtime::StateDerivative> {
        let joints = |family: &'static str| (1..=3).map(move |i| format!("{family}[{i}]"));
        // The disturbance tau_d(t) brings in time.
        let all: Vec<String> = ["q", "dq", "tau", "tau_ext"]
            .iter()
            .flat_map(|f| joints(f))
            .chain([fmi_runtime::TIME.to_owned()])
            .collect();
        // At initialization ddq is computed from the start state and every parameter of the
        // equations (the presets set alpha and beta, `substeps` plays no part).
        let mut initial: Vec<String> = ["q0", "dq0", "tau", "tau_ext", "m", "l", "J"]
            .iter()
            .chain(&["fv", "fc", "alpha", "beta"])
            .flat_map(|f| joints(f))
            .collect();
        initial.extend(["g", "model", "disturbance"].map(String::from));
        let velocity = (1..=3).map(|i| fmi_runtime::StateDerivative {
            description: format!("Derivative of q[{i}]: the angular velocity dq[{i}]"),
            var_type: VarType::declared("AngularVelocity"),
            depends_on: vec![format!("dq[{i}]")],
            initial_depends_on: vec![format!("dq0[{i}]")],
        });
        let acceleration = (1..=3).map(|i| fmi_runtime::StateDerivative {
            description: format!(
                "Derivative of dq[{i}]: the angular acceleration from M ddq = tau + tau_ext - C dq - G - F - tau_d(t)"
            ),
            var_type: VarType::declared("AngularAcceleration"),
            depends_on: all.clone(),
            initial_depends_on: initial.clone(),
        });
        velocity.chain(acceleration).collect()
    }

    fn set_time(&mut self, t: f64) {
        self.arm.set_time(t);
    }

    /// The arm's own state slice; a state outside its domain is refused.
    const STATE_VECTOR: StateVector<Self> = StateVector::Own {
        get: |m, x| x.copy_from_slice(m.state()),
        set: |m, x| {
            let x: [f64; 6] = x
                .try_into()
                .map_err(|_| format!("{} states given, the arm has 6", x.len()))?;
            let t = m.arm.time();
            m.arm.set_state(x, t).map_err(|e| e.to_string())
        },
    };

    /// One per joint. With `friction_events`: where its friction mode stops holding
    /// ([`Arm::mode_switching_functions`]), before the first event update where its Coulomb
    /// friction switches (`dq[i]`). Without: 1, never crossing (no events).
    const EVENT_INDICATORS: &'static [(&'static str, &'static str)] = &[(
        "friction_switch[3]",
        "Friction event function of joint {i}: its sign changes where the friction mode of \
         joint {i} switches (1, never crossing, without friction_events)",
    )];

    fn event_indicators(&self, z: &mut [f64]) -> Result<(), String> {
        if !self.friction_events {
            z.fill(1.0);
            return Ok(());
        }
        let (arm, modes) = self.evaluated()?;
        let s = arm
            .event_functions(&self.tau.into(), &self.tau_ext.into(), modes)
            .map_err(|e| e.to_string())?;
        z.copy_from_slice(&s);
        Ok(())
    }

    fn derivatives(&self, dx: &mut [f64]) -> Result<(), String> {
        let (arm, modes) = self.evaluated()?;
        let d = arm
            .derivatives_with(&self.tau.into(), &self.tau_ext.into(), modes)
            .map_err(|e| e.to_string())?;
        for (o, v) in dx.iter_mut().zip(d) {
            *o = v;
        }
        Ok(())
    }

    /// With `friction_events`, the friction modes at the event ([`Arm::update_modes`]): a
    /// joint that stops sticks if its friction holds it (its velocity set to 0), one whose
    /// holding torque passes fc breaks away. Without, nothing.
    fn event_update(&mut self) -> Result<fmi_runtime::EventUpdate, String> {
        if !self.friction_events {
            return Ok(fmi_runtime::EventUpdate::default());
        }
        let (tau, tau_ext) = (self.tau.into(), self.tau_ext.into());
        self.arm
            .update_modes(&tau, &tau_ext, &mut self.modes)
            .map_err(|e| e.to_string())?;
        Ok(fmi_runtime::EventUpdate::default())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::Drive;
    use fmi_runtime::{Causality, Value, Variability};
    type Row = Variable<RobotArm3>;
    use crate::test_support::{
        check_declared_types, check_declared_types_exist, check_rows_are_described,
        check_variabilities, find, int, names, per_joint_names, real, refused_after_initialization,
        set,
    };

    fn table() -> Vec<Row> {
        RobotArm3::variables()
    }

    #[test]
    fn a_restored_state_whose_parameters_and_plant_differ_is_refused() {
        let mut m = RobotArm3::new(None);
        m.exit(0.0).unwrap();
        assert_eq!(m.check_restored(), Ok(()));
        // What a crafted state could hold: the table says g = 1, the plant runs on 9.81.
        m.params.g = 1.0;
        assert_eq!(
            m.check_restored(),
            Err("the parameters and the plant's parameters differ".to_string())
        );
        // Before initialization the plant is rebuilt from the parameters, so they may differ.
        let mut fresh = RobotArm3::new(None);
        fresh.params.g = 1.0;
        assert_eq!(fresh.check_restored(), Ok(()));
    }

    #[test]
    fn table_has_the_public_names_once_each_with_unit_descriptions() {
        let t = table();
        let mut want = per_joint_names(&["tau", "tau_ext", "q", "dq"]);
        want.extend(["model", "disturbance", "substeps"].map(String::from));
        want.extend(per_joint_names(&["m", "l", "J"]));
        want.push("g".into());
        want.extend(per_joint_names(&["fv", "fc", "alpha", "beta", "q0", "dq0"]));
        want.push("friction_events".into());
        assert_eq!(names(&t), want);
        check_rows_are_described(&t);
        for v in &t {
            assert!(v.depends_on.is_empty(), "{} depends on inputs", v.name);
        }
        for name in ["tau[1]", "tau_ext[3]"] {
            assert_eq!(find(&t, name).causality, Causality::Input);
        }
        check_declared_types(
            &t,
            &[
                ("tau[1]", "Torque"),
                ("tau_ext[3]", "Torque"),
                ("q[2]", "Angle"),
                ("dq[3]", "AngularVelocity"),
            ],
        );
        check_variabilities(
            &t,
            &[
                ("model", Variability::Fixed),
                ("substeps", Variability::Fixed),
                ("m[1]", Variability::Fixed),
                ("q0[2]", Variability::Fixed),
                ("fv[1]", Variability::Tunable),
                ("alpha[3]", Variability::Tunable),
                ("g", Variability::Tunable),
                ("friction_events", Variability::Fixed),
            ],
        );
        assert_eq!(find(&t, "friction_events").var_type, VarType::Boolean);
        check_declared_types_exist::<RobotArm3>();
    }

    #[test]
    fn start_values_equal_plant_defaults() {
        let m = RobotArm3::new(None);
        let d = ArmParams::default();
        for i in 0..3 {
            let n = |b: &str| format!("{b}[{}]", i + 1);
            assert_eq!(real(&m, &n("m")), d.m[i]);
            assert_eq!(real(&m, &n("l")), d.l[i]);
            assert_eq!(real(&m, &n("J")), d.j[i]);
            assert_eq!(real(&m, &n("fv")), d.fv[i]);
            assert_eq!(real(&m, &n("fc")), d.fc[i]);
            assert_eq!(real(&m, &n("alpha")), DisturbancePreset::General.alpha()[i]);
            assert_eq!(real(&m, &n("beta")), 1.0);
            assert_eq!(real(&m, &n("q0")), 0.0);
            assert_eq!(real(&m, &n("dq0")), 0.0);
            assert_eq!(real(&m, &n("tau")), 0.0);
            assert_eq!(real(&m, &n("tau_ext")), 0.0);
            assert_eq!(real(&m, &n("q")), 0.0);
            assert_eq!(real(&m, &n("dq")), 0.0);
        }
        assert_eq!(real(&m, "g"), 9.8);
        assert_eq!(int(&m, "model"), 1);
        assert_eq!(int(&m, "disturbance"), 0);
        assert_eq!(int(&m, "substeps"), 1);
        let t = table();
        assert_eq!(find(&t, "friction_events").get(&m), Value::Boolean(true));
    }

    /// Model Exchange with `friction_events = false`: the plain derivatives, indicators that
    /// never cross, and an event update that changes nothing; with the default, the first
    /// update sets the modes and the derivatives then hold them.
    #[test]
    fn friction_events_choose_the_model_exchange_friction() {
        use fmi_runtime::ModelExchange;
        for events in [false, true] {
            let mut m = RobotArm3::new(None);
            m.friction_events = events;
            m.start[3..].copy_from_slice(&[0.5, -0.2, 1e-3]);
            m.tau = [10.0, 40.0, -5.0];
            m.exit(0.0).unwrap();
            m.event_update().unwrap();
            assert_eq!(m.modes.is_some(), events);
            let (mut dx, mut z) = ([0.0; 6], [0.0; 3]);
            m.derivatives(&mut dx).unwrap();
            m.event_indicators(&mut z).unwrap();
            let (tau, zero) = (m.tau.into(), [0.0; 3].into());
            let plain = m.arm.derivatives(&tau, &zero).unwrap();
            if events {
                let modes = m.modes.unwrap();
                assert_eq!(modes, [1, -1, 1]);
                assert_eq!(dx, m.arm.derivatives_in_modes(&tau, &zero, &modes).unwrap());
                assert_eq!(z, [0.5, 0.2, 1e-3]);
            } else {
                assert_eq!((dx, z), (plain, [1.0; 3]));
            }
            assert_eq!(m.check_restored(), Ok(()));
        }
    }

    /// A restored state whose modes could not come from a run is refused.
    #[test]
    fn a_restored_state_with_impossible_friction_modes_is_refused() {
        use fmi_runtime::ModelExchange;
        let mut m = RobotArm3::new(None);
        m.exit(0.0).unwrap();
        m.event_update().unwrap();
        assert_eq!(
            m.modes,
            Some([-1, -1, -1]),
            "at rest, gravity breaks every joint away"
        );
        assert_eq!(m.check_restored(), Ok(()));
        for (modes, x, events, needle) in [
            ([2, 0, 0], [0.0; 6], true, "each must be -1, 0 or 1"),
            (
                [0, 0, 0],
                [0.0, 0.0, 0.0, 0.0, 0.3, 0.0],
                true,
                "joint 2 is stuck",
            ),
            (
                [1, 0, 0],
                [0.0; 6],
                false,
                "without a run with friction_events",
            ),
        ] {
            let mut bad = m.clone();
            bad.modes = Some(modes);
            bad.friction_events = events;
            bad.arm.set_state(x, 0.0).unwrap();
            let e = bad.check_restored().unwrap_err();
            assert!(e.contains(needle), "{modes:?} {x:?} {events}: {e}");
        }
    }

    #[test]
    fn bad_values_are_refused_with_name_and_range() {
        let mut m = RobotArm3::new(None);
        let before = m.params.clone();
        for (name, x, needle) in [
            ("tau[1]", Value::Real(f64::NAN), "finite"),
            ("tau_ext[2]", Value::Real(f64::INFINITY), "finite"),
            ("m[1]", Value::Real(0.0), "> 0"),
            ("l[2]", Value::Real(-1.0), "> 0"),
            ("J[3]", Value::Real(f64::NAN), "finite"),
            ("g", Value::Real(-1.0), ">= 0"),
            ("fv[2]", Value::Real(-0.5), ">= 0"),
            ("fc[3]", Value::Real(f64::NEG_INFINITY), "finite"),
            ("alpha[1]", Value::Real(f64::NAN), "finite"),
            ("beta[2]", Value::Real(f64::INFINITY), "finite"),
            ("q0[1]", Value::Real(1e4), "1000"),
            ("dq0[3]", Value::Real(-2e3), "1000"),
            ("substeps", Value::Integer(0), "1..=1000"),
            ("substeps", Value::Integer(1001), "1..=1000"),
            ("model", Value::Integer(0), "1 (paper)"),
            ("model", Value::Integer(4), "3 (elbow)"),
            ("disturbance", Value::Integer(-1), "0 (custom)"),
            ("disturbance", Value::Integer(4), "3 (large)"),
            ("m[2]", Value::Integer(3), "Real"),
            ("model", Value::Real(1.0), "Integer"),
        ] {
            let err = set(&mut m, name, x).unwrap_err();
            assert!(err.contains(name) && err.contains(needle), "{name}: {err}");
        }
        assert_eq!(m.params, before);
        assert_eq!(
            (m.tau, m.tau_ext, m.disturbance),
            ([0.0; 3], [0.0; 3], None)
        );
    }

    #[test]
    fn set_then_get_by_name_and_exit_initialization_builds_the_plant() {
        let mut m = RobotArm3::new(None);
        set(&mut m, "model", Value::Integer(3)).unwrap();
        set(&mut m, "substeps", Value::Integer(4)).unwrap();
        set(&mut m, "m[2]", Value::Real(2.5)).unwrap();
        set(&mut m, "J[1]", Value::Real(1.5)).unwrap();
        set(&mut m, "q0[2]", Value::Real(0.3)).unwrap();
        set(&mut m, "dq0[3]", Value::Real(-0.2)).unwrap();
        set(&mut m, "alpha[2]", Value::Real(2.0)).unwrap();
        assert_eq!(int(&m, "model"), 3);
        assert_eq!(real(&m, "m[2]"), 2.5);
        // Before initialization the outputs show the initial state.
        assert_eq!(real(&m, "q[2]"), 0.3);
        assert_eq!(real(&m, "dq[3]"), -0.2);
        m.exit(0.0).unwrap();
        let p = m.arm().params();
        assert_eq!(p.model, ArmModel::Elbow);
        assert_eq!((p.substeps, p.m[1], p.j[0]), (4, 2.5, 1.5));
        // disturbance = 0 (custom) keeps alpha as set.
        assert_eq!(p.alpha, [0.8, 2.0, 4.5]);
        assert_eq!(m.arm().state(), [0.0, 0.3, 0.0, 0.0, 0.0, -0.2]);
        assert_eq!(real(&m, "q[2]"), 0.3);
    }

    #[test]
    fn disturbance_preset_overwrites_alpha_beta_at_initialization() {
        let mut m = RobotArm3::new(None);
        set(&mut m, "alpha[1]", Value::Real(9.0)).unwrap();
        set(&mut m, "beta[1]", Value::Real(2.0)).unwrap();
        set(&mut m, "disturbance", Value::Integer(3)).unwrap();
        m.exit(0.0).unwrap();
        assert_eq!(m.arm().params().alpha, [37.0, 118.0, 118.0]);
        assert_eq!(m.arm().params().beta, [1.0; 3]);
        assert_eq!(real(&m, "alpha[2]"), 118.0);
        let mut n = RobotArm3::new(None);
        set(&mut n, "disturbance", Value::Integer(1)).unwrap();
        n.exit(0.0).unwrap();
        assert_eq!(n.arm().params().alpha, [0.0; 3]);
    }

    #[test]
    fn steps_equal_arm_step_exactly() {
        let mut m = RobotArm3::new(None);
        set(&mut m, "substeps", Value::Integer(2)).unwrap();
        set(&mut m, "dq0[1]", Value::Real(0.4)).unwrap();
        m.exit(0.0).unwrap();
        let mut arm = Arm::new(ArmParams {
            substeps: 2,
            dq0: [0.4, 0.0, 0.0],
            ..ArmParams::default()
        })
        .unwrap();
        let h = 1e-3;
        for k in 0..5 {
            let t = k as f64 * h;
            let tau = [10.0 + k as f64, -3.0, 2.0];
            let ext = [0.0, 0.5 * k as f64, -1.0];
            for i in 0..3 {
                set(&mut m, &format!("tau[{}]", i + 1), Value::Real(tau[i])).unwrap();
                set(&mut m, &format!("tau_ext[{}]", i + 1), Value::Real(ext[i])).unwrap();
            }
            assert_eq!(m.step(t, h), Ok(StepOutcome::Ok));
            arm.step(t, h, &tau.into(), &ext.into()).unwrap();
            let x = arm.state();
            for i in 0..3 {
                assert_eq!(real(&m, &format!("q[{}]", i + 1)), x[i]);
                assert_eq!(real(&m, &format!("dq[{}]", i + 1)), x[3 + i]);
            }
        }
        assert_ne!(arm.state()[3], 0.4);
    }

    #[test]
    fn fixed_parameters_refused_and_tunables_take_effect_after_initialization() {
        let mut m = RobotArm3::new(None);
        m.exit(0.0).unwrap();
        for (name, x) in [
            ("m[1]", Value::Real(3.0)),
            ("model", Value::Integer(2)),
            ("substeps", Value::Integer(2)),
            ("q0[1]", Value::Real(0.1)),
            ("disturbance", Value::Integer(2)),
        ] {
            let err = refused_after_initialization::<RobotArm3>(name, x);
            assert!(
                err.contains(name) && err.contains("Fixed parameter"),
                "{err}"
            );
        }
        let mut a = m.clone();
        set(&mut a, "fv[1]", Value::Real(0.0)).unwrap();
        set(&mut a, "alpha[1]", Value::Real(50.0)).unwrap();
        a.tuned().unwrap(); // what the runtime calls after a set during the run
        assert_eq!(a.arm().params().fv[0], 0.0);
        assert_eq!(a.arm().params().alpha[0], 50.0);
        set(&mut a, "tau[1]", Value::Real(5.0)).unwrap();
        set(&mut m, "tau[1]", Value::Real(5.0)).unwrap();
        a.step(0.0, 1e-3).unwrap();
        m.step(0.0, 1e-3).unwrap();
        assert_ne!(a.arm().state(), m.arm().state());
    }

    #[test]
    fn diverging_step_is_discarded_and_state_kept() {
        let mut m = RobotArm3::new(None);
        m.exit(0.0).unwrap();
        m.step(0.0, 1e-3).unwrap();
        let before = m.arm().clone();
        set(&mut m, "tau[2]", Value::Real(1e12)).unwrap();
        match m.step(1e-3, 1e-3) {
            Ok(StepOutcome::Discard(msg)) => assert!(msg.contains("state kept"), "{msg}"),
            other => panic!("expected Discard, got {other:?}"),
        }
        assert_eq!(m.arm(), &before);
        // A bad step size is a caller error.
        assert!(m.step(1e-3, 0.0).is_err());
        assert_eq!(m.arm(), &before);
    }

    /// No output depends directly on an input: the runtime answers every directional
    /// derivative with 0 from that declaration.
    #[test]
    fn outputs_depend_on_no_input() {
        assert!(table().iter().all(|v| v.depends_on.is_empty()));
        let mut s = fmi_runtime::Session::<RobotArm3>::new("d", None);
        s.setup_experiment(0.0, None).unwrap();
        s.enter_initialization_mode().unwrap();
        s.exit_initialization_mode().unwrap();
        let mut out = [7.0; 6];
        s.directional_derivative(&[6, 7, 8, 9, 10, 11], &[0, 3], &[1.0, 1.0], &mut out)
            .unwrap();
        assert_eq!(out, [0.0; 6]);
    }

    #[test]
    fn enum_types_list_every_value_the_setters_accept() {
        let types = &fmi_runtime::table::table::<RobotArm3>().enum_types;
        let model = types.iter().find(|e| e.name == "ArmModel").unwrap();
        let values: Vec<i32> = model.items.iter().map(|i| i.value).collect();
        assert_eq!(values, [1, 2, 3]);
        let mut m = RobotArm3::new(None);
        for (item, model) in model.items.iter().zip(ArmModel::ALL) {
            assert_eq!(model.to_string(), item.name);
            set(&mut m, "model", Value::Integer(item.value)).unwrap();
            assert_eq!((m.params.model, int(&m, "model")), (model, item.value));
        }
        let dist = types
            .iter()
            .find(|e| e.name == "DisturbancePreset")
            .unwrap();
        let names: Vec<&str> = dist.items.iter().map(|i| i.name).collect();
        assert_eq!(names, ["custom", "none", "general", "large"]);
        assert!(RobotArm3::documentation_html().contains("RK4"));
    }
    /// The runs a master moves in the paper's loop are one slice each: tau in, q and dq out.
    #[test]
    fn the_loops_runs_are_blocks() {
        let f = crate::test_support::families::<RobotArm3>();
        assert_eq!(f[0], ("tau[1]".to_owned(), 0..3));
        assert_eq!(f[2], ("q[1]".to_owned(), 6..12));
    }
}
