//! The Model Exchange part of the generated modelDescription.xml (docs/FMI.md section 4a): the
//! `<ModelExchange>` element, `numberOfEventIndicators` (as the unit declares), the `derivative=` attribute of the
//! rows `der(<state>)` and `ModelStructure/Derivatives`. Nothing here for a co-simulation-only
//! unit.

use super::common::{DescribeError, Row, dependency_indices, is_input};
use crate::model::CoSimModel;
use crate::units_of_measure;
use model_description as md;
use std::collections::HashMap;

/// `<ModelExchange>` beside `<CoSimulation>`, same modelIdentifier (one binary).
pub(crate) fn model_exchange<M: CoSimModel>() -> Option<md::ModelExchange> {
    M::MODEL_EXCHANGE?;
    Some(md::ModelExchange {
        model_identifier: M::MODEL_IDENTIFIER.to_owned(),
        needs_execution_tool: false,
        completed_integrator_step_not_needed: true,
        can_be_instantiated_only_once_per_process: false,
        can_not_use_memory_management_functions: true,
        can_get_and_set_fmu_state: true,
        can_serialize_fmu_state: true,
        provides_directional_derivative: false,
        source_files: Vec::new(),
    })
}

/// The number of event indicators a Model Exchange unit declares, absent otherwise.
pub(crate) fn number_of_event_indicators<M: CoSimModel>() -> Option<u32> {
    M::MODEL_EXCHANGE
        .map(|me| u32::try_from((me.event_indicator_names)().len()).expect("fewer than 2^32"))
}

fn is_continuous_real(v: &md::ScalarVariable) -> bool {
    v.variability == md::Variability::Continuous && matches!(v.kind, md::VariableKind::Real(_))
}

/// Sets `derivative=` on the last rows (the derivative rows) to the 1-based index of their
/// state; each state must be a continuous Real output or local. A derivative declared with
/// neither a type nor a unit gets the unit of its state divided by s (`m` -> `m/s`).
pub(crate) fn link_derivatives<M: CoSimModel>(rows: &mut [Row]) -> Result<(), DescribeError> {
    let Some(me) = M::MODEL_EXCHANGE else {
        return Ok(());
    };
    let real_types = M::real_types();
    let first = rows.len() - me.states.len();
    for (k, state) in me.states.iter().enumerate() {
        let bad = |reason| DescribeError::BadDependency {
            output: crate::rows::derivative_name(state),
            dependency: (*state).to_owned(),
            reason,
        };
        let j = rows[..first]
            .iter()
            .position(|r| r.scalar.name == *state)
            .ok_or_else(|| bad("the state is not a variable of the table"))?;
        let s = &rows[j].scalar;
        if !(is_continuous_real(s)
            && matches!(s.causality, md::Causality::Output | md::Causality::Local))
        {
            return Err(bad("a state must be a continuous Real output or local"));
        }
        let index = u32::try_from(j + 1).expect("fewer than 2^32 variables");
        let state_unit = match &s.kind {
            md::VariableKind::Real(r) => r.unit.as_deref().or_else(|| {
                let t = real_types
                    .iter()
                    .find(|t| Some(t.name) == r.declared_type.as_deref());
                t.map(|t| t.unit)
            }),
            _ => None,
        };
        let unit = state_unit.and_then(units_of_measure::per_second);
        if let md::VariableKind::Real(r) = &mut rows[first + k].scalar.kind {
            r.derivative = Some(index);
            if r.declared_type.is_none() && r.unit.is_none() {
                r.unit = unit;
            }
        }
    }
    Ok(())
}

/// `ModelStructure/Derivatives`: each derivative row with the states and inputs it depends on.
pub(crate) fn derivatives<M: CoSimModel>(
    rows: &[Row],
    index_of: &HashMap<&str, usize>,
) -> Result<Vec<md::Unknown>, DescribeError> {
    let Some(me) = M::MODEL_EXCHANGE else {
        return Ok(Vec::new());
    };
    let first = rows.len() - me.states.len();
    // Only states (of this unit's list, which link_derivatives checked) and inputs.
    let is_state_or_input = |v: &md::ScalarVariable| is_input(v) || me.states.contains(&&*v.name);
    let mut out = Vec::new();
    for (k, on) in (me.derivative_dependencies)().iter().enumerate() {
        let of = first + k;
        let dependencies = dependency_indices(
            rows,
            index_of,
            of,
            on,
            &is_state_or_input,
            "a derivative can depend only on states and inputs",
        )?;
        out.push(md::Unknown {
            index: u32::try_from(of + 1).expect("fewer than 2^32 variables"),
            dependencies: Some(dependencies),
            dependencies_kind: None,
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use crate::model::{RealType, StepOutcome, VarType, Variable};
    use crate::{CoSimModel, Declaration, ModelExchange, StateDerivative};
    use model_description as md;
    use serde::{Deserialize, Serialize};

    /// The mass-spring-damper of docs/UNITS.md section 11, with the damper's temperature and the
    /// angle of a wheel the mass turns as two more states. `V` 1 declares der(v)'s type, 2 gives
    /// T a nominal of 0, 3 declares x, v and T without a writer.
    #[derive(Clone, Serialize, Deserialize)]
    struct Spring<const V: u8> {
        x: [f64; 3],
        phi: f64,
        f: f64,
        p: [f64; 3],
    }

    impl<const V: u8> CoSimModel for Spring<V> {
        const MODEL_IDENTIFIER: &'static str = "Spring";
        const DESCRIPTION: &'static str = "m x'' = F - k x - c x'";

        fn variables() -> Vec<Variable<Self>> {
            let mut d = Declaration::<Self>::new();
            let x = d
                .output("x", "position")
                .unit("m")
                .nominal(0.1)
                .initially(&[])
                .and("v", "velocity")
                .unit("m/s")
                .nominal(2.0)
                .and("T", "damper temperature")
                .unit("degC")
                .nominal(if V == 2 { 0.0 } else { 1.0 });
            if V == 3 {
                x.view(|s| &s.x);
            } else {
                x.slice(|s| &s.x, |s| &mut s.x);
            }
            d.output("phi", "wheel angle")
                .of("Angle")
                .initially(&[])
                .scalar(|s| &s.phi, |s| &mut s.phi);
            d.input("F", "force")
                .unit("N")
                .scalar(|s| &s.f, |s| &mut s.f);
            d.fixed("m", "mass")
                .unit("kg")
                .and("k", "stiffness")
                .unit("N/m")
                .and("c", "damping")
                .unit("N.s/m")
                .slice(|s| &s.p, |s| &mut s.p);
            d.rows()
        }

        fn real_types() -> Vec<RealType> {
            vec![
                RealType::named("Angle", "rad"),
                RealType::named("Acceleration", "m/s2"),
            ]
        }

        fn new(_resources: Option<&std::path::Path>) -> Self {
            Self {
                x: [0.1, 0.0, 20.0],
                phi: 0.0,
                f: 0.0,
                p: [1.0, 100.0, 0.5],
            }
        }

        fn exit_initialization(&mut self, _start_time: f64) -> Result<(), String> {
            Ok(())
        }

        fn do_step(&mut self, _t: f64, _h: f64) -> Result<StepOutcome, String> {
            Ok(StepOutcome::Ok)
        }

        const MODEL_EXCHANGE: Option<crate::ModelExchangeHooks<Self>> =
            Some(crate::model_exchange::hooks::<Self>());
    }

    impl<const V: u8> ModelExchange for Spring<V> {
        const STATES: &'static [&'static str] = &["x", "v", "T", "phi"];

        fn state_derivatives() -> Vec<StateDerivative> {
            let mut dv = StateDerivative::new("acceleration", &["x", "v", "F"], &[]);
            if V == 1 {
                dv.var_type = VarType::declared("Acceleration");
            }
            vec![
                StateDerivative::new("velocity", &["v"], &[]),
                dv,
                StateDerivative::new("heating", &["v"], &[]),
                StateDerivative::new("wheel speed", &["v"], &[]),
            ]
        }

        fn derivatives(&self, dx: &mut [f64]) -> Result<(), String> {
            let ([x, v, _], [m, k, c]) = (self.x, self.p);
            dx.copy_from_slice(&[v, (self.f - k * x - c * v) / m, c * v * v, v / 0.2]);
            Ok(())
        }
    }

    #[test]
    fn state_rows_not_one_block_are_copied_row_by_row_and_need_writers() {
        // x, v, T are one slice and phi a scalar of its own: not one block.
        let table = crate::table::table::<Spring<0>>();
        let mut m = Spring::<0>::new(None);
        table
            .set_continuous_states(&mut m, &[1.0, 2.0, 3.0, 4.0])
            .unwrap();
        assert_eq!((m.x, m.phi), ([1.0, 2.0, 3.0], 4.0));
        let mut x = [0.0; 4];
        table.continuous_states(&m, &mut x);
        assert_eq!(x, [1.0, 2.0, 3.0, 4.0]);
        // Rows without a writer: refused by name, the states kept.
        let table = crate::table::table::<Spring<3>>();
        let mut m = Spring::<3>::new(None);
        let err = table
            .set_continuous_states(&mut m, &[1.0, 2.0, 3.0, 4.0])
            .unwrap_err();
        assert!(
            err.contains("the state x is declared without a writer"),
            "{err}"
        );
        assert!(err.contains("StateVector::Own"), "{err}");
        assert_eq!((m.x, m.phi), ([0.1, 0.0, 20.0], 0.0));
    }

    fn unit_of(d: &md::ModelDescription, name: &str) -> Option<String> {
        d.unit_of(d.variable(name).unwrap()).map(str::to_owned)
    }

    /// A derivative declared without type or unit is in its state's unit per second, in FMI's
    /// syntax; one with a declared type keeps the type's.
    #[test]
    fn a_derivative_is_in_its_states_unit_per_second() {
        let d = crate::describe::model_description::<Spring<0>>("");
        let units: Vec<_> = ["der(x)", "der(v)", "der(T)", "der(phi)"]
            .iter()
            .map(|n| unit_of(&d, n))
            .collect();
        let want = ["m/s", "m/s2", "K/s", "rad/s"].map(|u| Some(u.to_owned()));
        assert_eq!(units, want);
        let per_kelvin = d.unit("K/s").unwrap().base_unit.clone().unwrap();
        assert_eq!(
            (per_kelvin.k, per_kelvin.s, per_kelvin.offset),
            (1, -1, 0.0)
        );
        let d = crate::describe::model_description::<Spring<1>>("");
        let dv = d.variable("der(v)").unwrap();
        match &dv.kind {
            md::VariableKind::Real(r) => {
                assert_eq!(
                    (r.declared_type.as_deref(), r.unit.as_deref()),
                    (Some("Acceleration"), None)
                );
            }
            other => panic!("{other:?}"),
        }
        assert_eq!(unit_of(&d, "der(v)").as_deref(), Some("m/s2"));
        assert!(d.unit("m/s2").is_some());
        let html = crate::documentation::documentation_html::<Spring<0>>();
        let row = html
            .lines()
            .find(|l| l.contains("<code>der(T)</code>"))
            .unwrap();
        assert!(row.contains("<td>Real</td><td>K/s</td>"), "{row}");
        let d3 = crate::describe::try_model_description3::<Spring<0>>("").unwrap();
        let unit3 = |name| d3.unit_of(d3.variable(name).unwrap());
        assert_eq!(["der(x)", "der(T)"].map(unit3), [Some("m/s"), Some("K/s")]);
    }

    /// A declared nominal other than 1 is the row's `nominal=` in both descriptions; 1 is left
    /// out (it is what an absent attribute means); one that is not positive is refused.
    #[test]
    fn a_declared_nominal_is_described() {
        let d = crate::describe::model_description::<Spring<0>>("");
        let nominal = |name: &str| match &d.variable(name).unwrap().kind {
            md::VariableKind::Real(r) => r.nominal,
            other => panic!("{other:?}"),
        };
        let got = ["x", "v", "T", "phi", "der(x)"].map(nominal);
        assert_eq!(got, [Some(0.1), Some(2.0), None, None, None]);
        let xml = d.to_xml().unwrap();
        assert!(xml.contains("<Real unit=\"m\" nominal=\"0.1\"/>"), "{xml}");
        let d3 = crate::describe::try_model_description3::<Spring<0>>("").unwrap();
        let nominal3 = |name| match &d3.variable(name).unwrap().kind {
            md::fmi3::VariableKind::Float64(f) => f.nominal,
            other => panic!("{other:?}"),
        };
        let got = ["x", "v", "T", "phi", "der(x)"].map(nominal3);
        assert_eq!(got, [Some(0.1), Some(2.0), None, None, None]);
        let e = crate::describe::try_model_description::<Spring<2>>("").unwrap_err();
        assert_eq!(
            e.to_string(),
            "variable `T`: nominal 0 is not a positive finite number"
        );
    }

    /// fmi2GetNominalsOfContinuousStates answers by default what the states' rows declare, the
    /// description's `nominal=`, 1 where they declare none.
    #[test]
    fn the_states_nominals_are_their_rows() {
        let me = Spring::<0>::MODEL_EXCHANGE.unwrap();
        let mut nominals = [0.0; 4];
        (me.nominals)(&mut nominals);
        assert_eq!(nominals, [0.1, 2.0, 1.0, 1.0]);
    }
}
