"""fmpy's own master (`simulate_fmu`) on each FMU: the plant under a constant torque, each controller
alone, the FMI cross-check files beside the FMUs, and a run with every log channel on."""

import math

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.util import read_csv

from conftest import (
    CONTROLLERS,
    JOINTS,
    MODELS,
    built_file,
    close,
    constant_input,
    enum_value,
    fmu_path,
    read_md,
    variables,
)

STATE_LIMIT = 1e3  # the plant refuses a step past |x_i| <= 1e3 (src/plant.rs)


def names(base):
    return [f"{base}[{i}]" for i in JOINTS]


def test_plant_under_constant_torque_stays_finite_and_moves():
    stop = 2.0
    tau = {"tau[1]": 5.0, "tau[2]": -3.0, "tau[3]": 2.0, "tau_ext[1]": 0.0, "tau_ext[2]": 0.0,
           "tau_ext[3]": 0.0}
    result = simulate_fmu(fmu_path("RobotArm3"), fmi_type="CoSimulation",
                          input=constant_input(tau, stop), output_interval=1e-3, stop_time=stop,
                          validate=True)
    assert len(result) == 2001
    np.testing.assert_allclose(result["time"], np.linspace(0.0, stop, 2001), atol=1e-12)
    for n in names("q") + names("dq"):
        y = result[n]
        assert np.all(np.isfinite(y)), n
        assert np.all(np.abs(y) <= STATE_LIMIT), n
        assert y[0] == 0.0, f"{n} starts at {y[0]}, its start value is 0"
    # Torques and gravity act on the arm: it must move (the exact trajectory is compared with the
    # in-process plant in tests/fmi_rs_import.rs and tests/fmi_crate_import.rs).
    assert max(abs(result[n][-1]) for n in names("q")) > 1e-3


CONTROLLER_INPUTS = [n for b in ["q", "dq", "qd", "dqd", "ddqd"] for n in names(b)]


def controller_alone(model, stop=0.01, **start):
    """q = dq = 0 (and the unused external reference inputs 0): the internal reference acts."""
    zeros = {n: 0.0 for n in CONTROLLER_INPUTS}
    return simulate_fmu(fmu_path(model), fmi_type="CoSimulation",
                        input=constant_input(zeros, stop), output_interval=1e-3, stop_time=stop,
                        validate=True, start_values=start)


def test_rbf_smc_check_value_at_t0_is_10_4():
    """docs/MODEL.md section 2a: at t = 0 with q = dq = 0 and W = 0, r_i = 0.2 and
    tau_i = 50 * 0.2 + 0.4 = 10.4."""
    md = read_md("RbfSmc")
    start = {}
    assert variables(md)["reference"].type == "Enumeration"
    start["reference"] = enum_value(md, "reference", "internal")
    result = controller_alone("RbfSmc", **start)
    row0 = result[0]
    assert row0["time"] == 0.0
    for i in JOINTS:
        assert math.isclose(row0[f"r[{i}]"], 0.2, rel_tol=1e-12), row0
        assert math.isclose(row0[f"tau[{i}]"], 10.4, rel_tol=1e-12), row0
        assert row0[f"e[{i}]"] == 0.0
        assert row0[f"fhat[{i}]"] == 0.0
    for n in result.dtype.names:
        assert np.all(np.isfinite(result[n])), n


def test_fuzzy_smc_alone_runs_and_is_finite():
    result = controller_alone("FuzzySmc", stop=0.5)
    assert len(result) == 501
    for n in names("tau") + names("e") + names("r"):
        assert np.all(np.isfinite(result[n])), n
    # The internal reference moves away from q = 0, so the controller must act.
    assert np.any(np.abs(result["tau[1]"]) > 0.0)


# --- FMI cross-check files (<Model>_in.csv, <Model>_ref.csv, <Model>_ref.opt) -----------------


def read_opt(path):
    """The cross-check .opt file: `Key, value` lines (StartTime, StopTime, StepSize, RelTol...)."""
    opts = {}
    with open(path) as f:
        for line in f:
            if "," in line:
                k, v = line.split(",", 1)
                opts[k.strip()] = float(v)
    return opts


@pytest.mark.parametrize("model", MODELS)
def test_cross_check_input_reproduces_the_reference(model):
    fmu = fmu_path(model)
    # The build writes the reference of every unit, and the input file of every unit with
    # inputs: a missing one is a failure.
    has_inputs = any(v.causality == "input" for v in read_md(model).modelVariables)
    ref_csv, opt = built_file(f"{model}_ref.csv"), built_file(f"{model}_ref.opt")
    in_csv = built_file(f"{model}_in.csv") if has_inputs else None
    ref = read_csv(ref_csv)
    opts = read_opt(opt)
    stop = opts["StopTime"]
    step = opts["StepSize"]
    inputs = read_csv(in_csv) if has_inputs else None
    outputs = [n for n in ref.dtype.names[1:]]
    result = simulate_fmu(fmu, fmi_type="CoSimulation", input=inputs, output=outputs,
                          start_time=opts.get("StartTime", 0.0), stop_time=stop,
                          output_interval=step, validate=True)
    assert len(result) == len(ref), (len(result), len(ref))
    np.testing.assert_allclose(result["time"], ref["time"], atol=1e-9)
    for n in outputs:
        ok = close(result[n], ref[n], 1e-9)
        if not ok.all():
            k = int(np.argmin(ok))
            pytest.fail(f"{model} {n} at t={ref['time'][k]}: {result[n][k]!r} vs reference "
                        f"{ref[n][k]!r}")


# --- logging: debug logging and FMI call logging on, nothing above OK ------------------------

LOG_LABEL = ["OK", "WARNING", "DISCARD", "ERROR", "FATAL", "PENDING"]


def run_logged(model, stop=0.2):
    messages, calls = [], []

    def logger(env, instance, status, category, message):
        messages.append((status, (category or b"<null>").decode(), (message or b"").decode()))

    if model == "RobotArm3":
        inputs = constant_input({"tau[1]": 5.0, "tau[2]": 1.0, "tau[3]": -1.0, "tau_ext[1]": 0.0,
                                 "tau_ext[2]": 0.0, "tau_ext[3]": 0.0}, stop)
    elif model in CONTROLLERS:
        inputs = constant_input({n: 0.0 for n in CONTROLLER_INPUTS}, stop)
    else:
        inputs = None  # a unit with no inputs
    result = simulate_fmu(fmu_path(model), fmi_type="CoSimulation", input=inputs,
                          output_interval=1e-3, stop_time=stop, validate=True,
                          debug_logging=True, logger=logger, fmi_call_logger=calls.append)
    return result, messages, calls


@pytest.mark.parametrize("model", MODELS)
def test_simulation_with_fmi_logging_logs_no_error_or_warning(model):
    result, messages, calls = run_logged(model)
    assert len(result) == 201
    bad = [m for m in messages if m[0] != 0]
    assert bad == [], [f"[{LOG_LABEL[s]}] [{c}] {m}" for s, c, m in bad]
    status_calls = [c for c in calls if " -> " in c and not c.split(" -> ")[-1].startswith("0x")]
    assert len(status_calls) > 200, f"too few logged FMI calls: {calls[:5]}"
    bad_calls = [c for c in status_calls if not c.endswith("-> OK")]
    assert bad_calls == [], bad_calls[:10]
    # A null instance would show as "-> 0x0" after fmi2Instantiate.
    inst = [c for c in calls if c.startswith("fmi2Instantiate")]
    assert len(inst) == 1 and not inst[0].endswith("-> 0x0"), inst


@pytest.mark.parametrize("model", MODELS)
def test_debug_logging_messages_come_with_declared_categories(model):
    md = read_md(model)
    declared = {c.name for c in md.logCategories}
    _, messages, _ = run_logged(model, stop=0.01)
    assert messages, f"{model} logged nothing with debug logging on"
    undeclared = {c for _, c, _ in messages} - declared
    assert undeclared == set(), f"messages in undeclared categories {undeclared}; declared {declared}"
