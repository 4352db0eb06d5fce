// The body of the `reliability_alloc_*` test binaries (included; each binary defines `Model`,
// `VARIED` and exports the model's fmi2 functions at its root).

use fmi_runtime::c_types::*;
use fmi_runtime::{Causality, VarType};

fn real_vrs(c: Causality) -> Vec<u32> {
    fmi_runtime::table::table::<Model>()
        .variables
        .iter()
        .enumerate()
        .filter(|(_, v)| v.causality == c && matches!(v.var_type, VarType::Real { .. }))
        .map(|(i, _)| i as u32)
        .collect()
}

fn vr_of(name: &str) -> u32 {
    fmi_runtime::table::table::<Model>()
        .variables
        .iter()
        .position(|v| v.name == name)
        .unwrap_or_else(|| panic!("no variable {name}")) as u32
}

/// Allocations counted per function over the stepping loop.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
struct Counts {
    set_real: usize,
    get_real: usize,
    get_integer: usize,
    do_step: usize,
}

/// One run: instantiate, `VARIED` = start value x `factor`, initialise, `steps` steps of 1 ms
/// with inputs from a fixed pattern. Returns every output at every point (bits) and the
/// allocations counted after initialisation.
fn run(factor: f64, steps: usize) -> (Vec<u64>, Counts) {
    let log: Box<Log> = Box::default();
    let cb = callbacks(&log);
    let name = cstring("alloc");
    let guid = cstring(fmi_runtime::table::table::<Model>().guid());
    let inputs = real_vrs(Causality::Input);
    let outputs = real_vrs(Causality::Output);
    let ints: Vec<u32> = fmi_runtime::table::table::<Model>()
        .variables
        .iter()
        .enumerate()
        .filter(|(_, v)| {
            matches!(
                v.var_type,
                VarType::Integer { .. } | VarType::Enumeration { .. }
            )
        })
        .map(|(i, _)| i as u32)
        .collect();
    let varied = vr_of(VARIED);
    let mut trace = Vec::with_capacity((steps + 1) * outputs.len());
    let mut counts = Counts::default();
    // SAFETY (every call below): a live instance of this binary's model; arrays of the
    // announced lengths; callbacks and strings outlive the instance.
    unsafe {
        let c = fmi2Instantiate(
            name.as_ptr(),
            fmi2CoSimulation,
            guid.as_ptr(),
            std::ptr::null(),
            &*cb,
            fmi2False,
            fmi2False,
        );
        assert!(!c.is_null(), "{:?}", log.lock().unwrap());
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), fmi2OK);
        assert_eq!(fmi2EnterInitializationMode(c), fmi2OK);
        let mut start = 0.0;
        assert_eq!(fmi2GetReal(c, &varied, 1, &mut start), fmi2OK);
        let v = if start == 0.0 {
            factor - 1.0
        } else {
            start * factor
        };
        assert_eq!(
            fmi2SetReal(c, &varied, 1, &v),
            fmi2OK,
            "{:?}",
            log.lock().unwrap()
        );
        assert_eq!(fmi2ExitInitializationMode(c), fmi2OK);
        let mut u = vec![0.0; inputs.len()];
        let mut y = vec![0.0; outputs.len()];
        let mut n = vec![0; ints.len()];
        let h = 1e-3;
        for k in 0..steps {
            let t = k as f64 * h;
            for (i, x) in u.iter_mut().enumerate() {
                *x = 0.1 * ((i + 1) as f64 * t * 3.0).sin();
            }
            counts.set_real += allocations(|| {
                assert_eq!(
                    fmi2SetReal(c, inputs.as_ptr(), inputs.len(), u.as_ptr()),
                    fmi2OK
                );
            });
            counts.get_real += allocations(|| {
                assert_eq!(
                    fmi2GetReal(c, outputs.as_ptr(), outputs.len(), y.as_mut_ptr()),
                    fmi2OK
                );
            });
            counts.get_integer += allocations(|| {
                assert_eq!(
                    fmi2GetInteger(c, ints.as_ptr(), ints.len(), n.as_mut_ptr()),
                    fmi2OK
                );
            });
            trace.extend(y.iter().map(|x| x.to_bits()));
            counts.do_step += allocations(|| {
                assert_eq!(fmi2DoStep(c, t, h, fmi2True), fmi2OK);
            });
        }
        assert_eq!(
            fmi2GetReal(c, outputs.as_ptr(), outputs.len(), y.as_mut_ptr()),
            fmi2OK
        );
        trace.extend(y.iter().map(|x| x.to_bits()));
        assert_eq!(fmi2Terminate(c), fmi2OK);
        fmi2FreeInstance(c);
    }
    (trace, counts)
}

#[test]
fn no_heap_allocation_in_do_step_or_get_after_initialisation() {
    let (_, counts) = run(1.0, 300);
    eprintln!("{MODEL}: allocations over 300 steps: {counts:?}");
    assert_eq!(
        (counts.do_step, counts.get_real, counts.get_integer),
        (0, 0, 0),
        "{MODEL}: {counts:?}"
    );
}

#[test]
fn no_heap_allocation_in_set_after_initialisation() {
    let (_, counts) = run(1.0, 300);
    assert_eq!(counts.set_real, 0, "{MODEL}: {counts:?}");
}

#[test]
fn eight_threads_with_their_own_parameters_reproduce_their_single_threaded_results() {
    let factors: Vec<f64> = (0..8).map(|k| 1.0 + 0.05 * k as f64).collect();
    let single: Vec<Vec<u64>> = factors.iter().map(|f| run(*f, 400).0).collect();
    // Different parameters give different runs (so the comparison means something).
    assert_ne!(single[0], single[7], "{MODEL}: {VARIED} changes nothing");
    for _round in 0..2 {
        let threaded: Vec<Vec<u64>> = std::thread::scope(|s| {
            let handles: Vec<_> = factors
                .iter()
                .map(|f| s.spawn(move || run(*f, 400).0))
                .collect();
            handles.into_iter().map(|h| h.join().unwrap()).collect()
        });
        for (k, (a, b)) in single.iter().zip(&threaded).enumerate() {
            assert!(
                a == b,
                "{MODEL}: thread {k} differs from its single-threaded run"
            );
        }
    }
}
