//! Tests of the plan, the compiled program and the wiring.

use super::*;
use crate::describe::{DefaultExperiment, OutputDependencies, Variable};

fn var(name: &str, causality: Causality) -> Variable {
    Variable {
        name: name.into(),
        value_reference: 0,
        ty: VariableType::Real,
        causality,
        variability: "continuous".into(),
        start: None,
        description: None,
        element: None,
    }
}

/// A unit with inputs `u`, outputs `y`, where `deps[j]` lists the inputs output `j`
/// depends on (by input number).
pub(super) fn unit(inputs: usize, deps: &[&[usize]]) -> UnitInfo {
    let mut variables: Vec<Variable> = (0..inputs)
        .map(|i| var(&format!("u{i}"), Causality::Input))
        .collect();
    let mut outputs = Vec::new();
    for (j, d) in deps.iter().enumerate() {
        outputs.push(OutputDependencies {
            output: variables.len(),
            dependencies: Some(d.to_vec()),
        });
        variables.push(var(&format!("y{j}"), Causality::Output));
    }
    UnitInfo::new(
        "m".into(),
        "M".into(),
        "{g}".into(),
        variables,
        outputs,
        DefaultExperiment::default(),
    )
}

#[test]
fn feedthrough_consumer_is_evaluated_after_its_producer() {
    // plant: input 0 (tau), output q without feedthrough; controller: input 0 (q), output tau
    // depends on it. Controller listed first to show the order is not the listing order.
    let controller = unit(1, &[&[0]]);
    let plant = unit(1, &[&[]]);
    let units = [("ctrl", &controller), ("plant", &plant)];
    let links = [
        Link {
            from: (1, 1),
            to: (0, 0),
        }, // plant.q -> ctrl.u
        Link {
            from: (0, 1),
            to: (1, 0),
        }, // ctrl.tau -> plant.u
    ];
    let actions = plan(&units, &links).unwrap();
    assert_eq!(
        actions,
        [
            Action::Get {
                instance: 1,
                variable: 1
            },
            Action::Set { connection: 0 },
            Action::Get {
                instance: 0,
                variable: 1
            },
            Action::Set { connection: 1 },
        ]
    );
}

#[test]
fn cycle_through_feedthrough_is_an_algebraic_loop_naming_its_outputs() {
    let a = unit(1, &[&[0]]);
    let b = unit(1, &[&[0]]);
    let units = [("a", &a), ("b", &b)];
    let links = [
        Link {
            from: (0, 1),
            to: (1, 0),
        },
        Link {
            from: (1, 1),
            to: (0, 0),
        },
    ];
    match plan(&units, &links) {
        Err(Error::AlgebraicLoop(cycle)) => {
            assert_eq!(cycle.len(), 3, "{cycle:?}");
            assert_eq!(cycle.first(), cycle.last());
            assert!(cycle.contains(&"a.y0".to_owned()) && cycle.contains(&"b.y0".to_owned()));
        }
        other => panic!("expected an algebraic loop, got {other:?}"),
    }
}

#[test]
fn unit_level_cycle_without_variable_level_loop_is_scheduled() {
    // a: u0 -> y0 (feedthrough), y1 free; b: u0 -> y0 (feedthrough); c: input only.
    // a.y1 -> b.u0, b.y0 -> a.u0, a.y0 -> c.u0: the units feed each other both ways, but
    // no variable cycle exists, so the plan interleaves them.
    let a = unit(1, &[&[0], &[]]);
    let b = unit(1, &[&[0]]);
    let c = unit(1, &[]);
    let units = [("a", &a), ("b", &b), ("c", &c)];
    let links = [
        Link {
            from: (0, 2),
            to: (1, 0),
        },
        Link {
            from: (1, 1),
            to: (0, 0),
        },
        Link {
            from: (0, 1),
            to: (2, 0),
        },
    ];
    let actions = plan(&units, &links).unwrap();
    assert_eq!(
        actions,
        [
            Action::Get {
                instance: 0,
                variable: 2
            },
            Action::Set { connection: 0 },
            Action::Get {
                instance: 1,
                variable: 1
            },
            Action::Set { connection: 1 },
            Action::Get {
                instance: 0,
                variable: 1
            },
            Action::Set { connection: 2 },
        ]
    );
}

#[test]
fn missing_dependencies_attribute_means_depends_on_every_input() {
    let mut a = unit(2, &[&[]]);
    a.outputs[0].dependencies = None;
    assert_eq!(a.feedthrough_inputs(2), vec![0, 1]);
    let b = unit(1, &[&[]]);
    let units = [("a", &a), ("b", &b)];
    let links = [
        Link {
            from: (0, 2),
            to: (1, 0),
        },
        Link {
            from: (1, 1),
            to: (0, 0),
        },
    ];
    // b.y0 has no feedthrough: no loop, and a.y0 waits for a.u0 to be set.
    let actions = plan(&units, &links).unwrap();
    assert_eq!(
        actions,
        [
            Action::Get {
                instance: 1,
                variable: 1
            },
            Action::Set { connection: 1 },
            Action::Get {
                instance: 0,
                variable: 2
            },
            Action::Set { connection: 0 },
        ]
    );
}

/// The paper loop's wiring between instance 0 (controller: inputs 0..3, outputs from 3)
/// and instance 1 (plant: the same layout): plant output i -> controller input i and
/// controller output i -> plant input i.
pub(super) fn paper_links() -> Vec<Link> {
    (0..3)
        .flat_map(|i| {
            [
                Link {
                    from: (1, 3 + i),
                    to: (0, i),
                },
                Link {
                    from: (0, 3 + i),
                    to: (1, i),
                },
            ]
        })
        .collect()
}

#[test]
fn endpoints_split_at_the_first_dot() {
    let e: Endpoint = "ctrl.c[1,2].x".parse().unwrap();
    assert_eq!(e, Endpoint::new("ctrl", "c[1,2].x"));
    assert!("nodot".parse::<Endpoint>().is_err());
    assert!(".x".parse::<Endpoint>().is_err());
}

#[test]
fn experiment_counts_steps_and_refuses_bad_times() {
    let e = |start, stop, step| Experiment {
        start_time: start,
        stop_time: stop,
        step_size: step,
        tolerance: None,
    };
    assert_eq!(e(0.0, 20.0, 1e-3).check().unwrap(), 20_000);
    assert_eq!(e(0.0, 1.0, 0.3).check().unwrap(), 4);
    assert_eq!(e(0.0, 0.0, 0.1).check().unwrap(), 0);
    assert!(e(0.0, 1.0, 0.0).check().is_err());
    assert!(e(1.0, 0.0, 0.1).check().is_err());
    assert!(e(0.0, f64::NAN, 0.1).check().is_err());
}
