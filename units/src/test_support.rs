//! Helpers shared by the tests of every unit (compiled for tests only): a unit's variables
//! read and written by name through its table, with the runtime's checks of each value.

use fmi_runtime::{Causality, CoSimModel, Value, VarType, Variability, Variable};

/// The name `base[i + 1]` as a String, as the tests compare and look up names.
pub fn elem(base: &str, i: usize) -> String {
    format!("{base}[{}]", i + 1)
}

/// The row called `name` of a table.
pub fn find<'a, M>(t: &'a [Variable<M>], name: &str) -> &'a Variable<M> {
    t.iter()
        .find(|v| v.name == name)
        .unwrap_or_else(|| panic!("no variable {name}"))
}

/// The value reference (the row number) of the variable called `name`.
pub fn vr<M: CoSimModel>(name: &str) -> usize {
    M::variables()
        .iter()
        .position(|v| v.name == name)
        .unwrap_or_else(|| panic!("no variable {name}"))
}

/// The value of the variable called `name`, through its getter.
pub fn get<M: CoSimModel>(m: &M, name: &str) -> Value {
    let t = M::variables();
    find(&t, name).get(m)
}

/// Sets the variable called `name` as the runtime does, apart from the instance's permissions:
/// the value checked against the declaration, then stored.
pub fn set<M: CoSimModel>(m: &mut M, name: &str, x: Value) -> Result<(), String> {
    let table = fmi_runtime::table::table::<M>();
    let vr = table
        .reference(name)
        .unwrap_or_else(|| panic!("no variable {name}"));
    table.set(m, vr, x)
}

/// Sets through the table and recalculates at time `t`, as the runtime does before the next
/// read.
pub fn set_and_calculate_at<M: CoSimModel>(
    m: &mut M,
    t: f64,
    name: &str,
    x: Value,
) -> Result<(), String> {
    let r = set(m, name, x);
    m.calculate(t);
    r
}

/// [`set_and_calculate_at`] the tests' start time, 0.
pub fn set_and_calculate<M: CoSimModel>(m: &mut M, name: &str, x: Value) -> Result<(), String> {
    set_and_calculate_at(m, 0.0, name, x)
}

/// The value of the Real variable called `name`.
pub fn real<M: CoSimModel>(m: &M, name: &str) -> f64 {
    match get(m, name) {
        Value::Real(x) => x,
        other => panic!("{name}: {other:?}"),
    }
}

/// The value of the Integer or Enumeration variable called `name`.
pub fn int<M: CoSimModel>(m: &M, name: &str) -> i32 {
    match get(m, name) {
        Value::Integer(x) => x,
        other => panic!("{name}: {other:?}"),
    }
}

/// Sets the measured inputs `q[i]`, `dq[i]` of a controller unit at time `t`
/// ([`set_and_calculate_at`]).
pub fn set_inputs_at<M: CoSimModel>(m: &mut M, t: f64, q: [f64; 3], dq: [f64; 3]) {
    for i in 0..3 {
        set_and_calculate_at(m, t, &elem("q", i), Value::Real(q[i])).unwrap();
        set_and_calculate_at(m, t, &elem("dq", i), Value::Real(dq[i])).unwrap();
    }
}

/// [`set_inputs_at`] the tests' start time, 0.
pub fn set_inputs<M: CoSimModel>(m: &mut M, q: [f64; 3], dq: [f64; 3]) {
    set_inputs_at(m, 0.0, q, dq)
}

/// The directional derivative of a controller unit's outputs `outs` with respect to each of
/// its inputs (value references `0..N_INPUT_ROWS`, at the values `inputs`, at time `now`), against a central
/// difference of step `d` through the table (relative tolerance `tol`); exactly 0 for an
/// output of another joint and for an input `unused` says does not enter the law. `context`
/// starts every failure message.
pub fn directional_matches_central_difference<M: crate::controller::ControllerUnit>(
    m: &M,
    now: f64,
    outs: &[usize],
    inputs: &[f64],
    (d, tol): (f64, f64),
    unused: impl Fn(usize) -> bool,
    context: &str,
) {
    use crate::controller::N_INPUT_ROWS;
    let t = M::variables();
    for known in 0..N_INPUT_ROWS {
        let mut dv = vec![0.0; outs.len()];
        m.directional_derivative(now, outs, &[known], &[1.0], &mut dv)
            .expect("an exact derivative")
            .unwrap();
        let shifted = |sg: f64| {
            let mut mm = m.clone();
            set_and_calculate_at(
                &mut mm,
                now,
                &t[known].name,
                Value::Real(inputs[known] + sg * d),
            )
            .unwrap();
            outs.iter()
                .map(|&o| real(&mm, &t[o].name))
                .collect::<Vec<_>>()
        };
        let (p, q) = (shifted(1.0), shifted(-1.0));
        for (n, &o) in outs.iter().enumerate() {
            let fd = (p[n] - q[n]) / (2.0 * d);
            assert!(
                (dv[n] - fd).abs() < tol * (1.0 + fd.abs()),
                "{context}: d {} / d {} = {} vs {fd}",
                t[o].name,
                t[known].name,
                dv[n]
            );
            if (o - N_INPUT_ROWS) % 3 != known % 3 || unused(known) {
                assert_eq!(dv[n], 0.0, "{} / {}", t[o].name, t[known].name);
            }
        }
    }
}

/// The names `base[1]`, `base[2]`, `base[3]` of each family `bases`, in order.
pub fn per_joint_names(bases: &[&str]) -> Vec<String> {
    bases
        .iter()
        .flat_map(|base| (1..=3).map(move |i| format!("{base}[{i}]")))
        .collect()
}

/// The names of a table, in order.
pub fn names<M>(t: &[Variable<M>]) -> Vec<String> {
    t.iter().map(|v| v.name.clone()).collect()
}

/// Every row is described; an output has no writer, every other row has one and depends on
/// no input.
pub fn check_rows_are_described<M>(t: &[Variable<M>]) {
    for v in t {
        assert!(v.description.len() > 3, "{}: no description", v.name);
        match v.causality {
            Causality::Output => assert!(!v.writable(), "{}", v.name),
            _ => {
                assert!(v.writable(), "{}", v.name);
                assert!(v.depends_on.is_empty(), "{}", v.name);
            }
        }
    }
}

/// The variability of each named row.
pub fn check_variabilities<M>(t: &[Variable<M>], want: &[(&str, Variability)]) {
    for &(name, variability) in want {
        assert_eq!(find(t, name).variability, variability, "{name}");
    }
}

/// Every declared type a unit's table names is among its type definitions, and the table
/// describes as legal FMI 2.0.
pub fn check_declared_types_exist<M: CoSimModel>() {
    let reals: Vec<&str> = M::real_types().iter().map(|r| r.name).collect();
    let table = fmi_runtime::table::table::<M>();
    let enums: Vec<&str> = table.enum_types.iter().map(|e| e.name).collect();
    for v in &M::variables() {
        match &v.var_type {
            VarType::Real {
                declared_type: Some(d),
                ..
            } => assert!(reals.contains(d), "{}: {d}", v.name),
            VarType::Enumeration { declared_type } => {
                assert!(enums.contains(declared_type), "{}", v.name)
            }
            _ => {}
        }
    }
    fmi_runtime::describe::try_model_description::<M>("").unwrap();
}

/// The declared type of each named Real row.
pub fn check_declared_types<M>(t: &[Variable<M>], want: &[(&str, &str)]) {
    for &(name, declared) in want {
        assert!(
            matches!(find(t, name).var_type, VarType::Real { declared_type: Some(d), .. } if d == declared),
            "{name}: {declared}"
        );
    }
}

/// The refusal a caller meets setting `name` to `value` on an initialized `M`: through a
/// [`fmi_runtime::Session`], the rules every caller meets (the fixed parameters' freeze is the
/// runtime's, not the unit's).
pub fn refused_after_initialization<M: CoSimModel>(name: &str, value: Value) -> String {
    let mut s = fmi_runtime::Session::<M>::new("refused", None);
    s.setup_experiment(0.0, None).unwrap();
    s.enter_initialization_mode().unwrap();
    s.exit_initialization_mode().unwrap();
    s.set(name, value)
        .expect_err("a set the runtime lets through")
}

/// The value references of each family of `M`'s table, by the first row's name: the runs a
/// get or set moves with one copy.
pub fn families<M: CoSimModel>() -> Vec<(String, std::ops::Range<usize>)> {
    let t = M::variables();
    let mut out: Vec<(String, std::ops::Range<usize>)> = Vec::new();
    for (vr, v) in t.iter().enumerate() {
        match out.last_mut() {
            Some((_, r)) if t[r.start].family == v.family => r.end = vr + 1,
            _ => out.push((v.name.clone(), vr..vr + 1)),
        }
    }
    out
}

/// A bare model driven as the runtime drives an instance: outputs calculated before a step and
/// after any change (the runtime calculates before the next read), at the time the runtime
/// would pass (the start, then `t + h` after a completed step, `t` after any other outcome),
/// so that a test may read them straight from the model.
pub trait Drive: CoSimModel {
    fn exit(&mut self, start_time: f64) -> Result<(), String> {
        self.exit_initialization(start_time)?;
        self.calculate(start_time);
        Ok(())
    }

    fn step(&mut self, t: f64, h: f64) -> Result<fmi_runtime::StepOutcome, String> {
        self.calculate(t);
        let outcome = self.do_step(t, h);
        let completed = outcome == Ok(fmi_runtime::StepOutcome::Ok);
        self.calculate(if completed { t + h } else { t });
        outcome
    }
}

impl<M: CoSimModel> Drive for M {}
