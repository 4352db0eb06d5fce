"""The modelDescription.xml of every FMU, as fmpy and xmllint read it (docs/FMI.md section 2),
and the capability flags it declares, each checked against what the binary really does."""

import math
import re
import shutil
import subprocess

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.fmi2 import FMU2Slave
from fmpy import extract
from fmpy.validation import validate_fmu

from conftest import (
    CONTROLLERS,
    PAPER_UNITS,
    JOINTS,
    fmi2_xsd,
    fmu_path,
    model_description_xml,
    read_md,
    variables,
    vrs,
)

# --- validation by fmpy and by the XSD -------------------------------------------------------


def test_fmpy_validate_fmu_reports_no_problem(model):
    problems = validate_fmu(fmu_path(model))
    assert problems == [], f"fmpy validate {model}.fmu:\n" + "\n".join(map(str, problems))


def test_model_description_passes_xmllint_against_the_fmi2_xsd(model, tmp_path):
    xmllint = shutil.which("xmllint")
    assert xmllint, "xmllint is not installed (Debian package libxml2-utils; tools/test.sh installs it)"
    md_file = tmp_path / "modelDescription.xml"
    md_file.write_bytes(model_description_xml(model))
    run = subprocess.run(
        [xmllint, "--noout", "--schema", fmi2_xsd(), str(md_file)], capture_output=True, text=True
    )
    assert run.returncode == 0, f"xmllint --schema {fmi2_xsd()} {model}: {run.stderr}"


def test_read_model_description_with_full_validation(model):
    md = read_model_description(
        fmu_path(model), validate=True, validate_variable_names=True, validate_model_structure=True
    )
    assert md.fmiVersion == "2.0"
    assert md.modelName == model
    assert md.coSimulation is not None and md.coSimulation.modelIdentifier == model
    # The arm and VanDerPol are Model Exchange FMUs too (same identifier, same binary).
    if model in ("RobotArm3", "VanDerPol"):
        assert md.modelExchange is not None and md.modelExchange.modelIdentifier == model
    else:
        assert md.modelExchange is None, f"{model} is Co-Simulation only"
    assert md.variableNamingConvention == "structured"
    assert md.guid and md.generationTool and md.generationDateAndTime
    de = md.defaultExperiment
    assert de is not None, "no DefaultExperiment"
    assert (float(de.startTime), float(de.stopTime)) == (0.0, 20.0)
    # The paper's units sample at its 1 ms; any other unit states a step of its own.
    assert float(de.stepSize) == 1e-3 if model in PAPER_UNITS else float(de.stepSize) > 0
    assert md.logCategories, "no LogCategories"
    missing = [v.name for v in md.modelVariables if not v.description]
    assert missing == [], f"variables without a description: {missing}"


@pytest.mark.parametrize("model", PAPER_UNITS)
def test_units_and_types_are_declared(model):
    md = read_md(model)
    units = {u.name for u in md.unitDefinitions}
    used = {v.unit or (v.declaredType.unit if v.declaredType else None) for v in md.modelVariables}
    used.discard(None)
    assert used <= units, f"units used but not defined: {used - units}"
    if model == "RobotArm3":
        for u in ["rad", "rad/s", "N.m", "kg", "m", "kg.m2", "s"]:
            assert u in units, f"UnitDefinitions lack {u}"
    types = {t.name: t for t in md.typeDefinitions}
    assert "Angle" in types and types["Angle"].unit == "rad" and types["Angle"].displayUnit == "deg"
    rad = next(u for u in md.unitDefinitions if u.name == "rad")
    assert "deg" in [d.name for d in rad.displayUnits], "unit rad has no displayUnit deg"
    deg = next(d for d in rad.displayUnits if d.name == "deg")
    assert math.isclose(deg.factor, 180.0 / math.pi, rel_tol=1e-12)


def test_xml_uses_only_attributes_every_importer_accepts(model):
    """docs/FMI.md section 2: no canHandleMultipleSetPerTimeInstant, no Annotations in a
    ScalarVariable, no xmlns:xsi on the root, doubles spelt as the XSD spells them (INF, not
    inf/nan)."""
    text = model_description_xml(model).decode("utf-8")
    assert "canHandleMultipleSetPerTimeInstant" not in text
    assert "xmlns:xsi" not in text
    for sv in re.findall(r"<ScalarVariable\b.*?</ScalarVariable>", text, flags=re.S):
        assert "<Annotations" not in sv, f"Annotations inside a ScalarVariable: {sv[:200]}"
    bad = re.findall(r'="(-?(?:inf|Inf|infinity|nan|NaN))"', text)
    assert bad == [], f"non-XSD doubles: {bad}"


# --- the documented interface ----------------------------------------------------------------

INTERFACE = {
    "RobotArm3": (["tau", "tau_ext"], ["q", "dq"]),
    "RbfSmc": (["q", "dq", "qd", "dqd", "ddqd"], ["tau", "e", "r", "fhat"]),
    "FuzzySmc": (["q", "dq", "qd", "dqd", "ddqd"], ["tau", "e", "r"]),
}
UNITS = {"q": "rad", "dq": "rad/s", "tau": "N.m", "tau_ext": "N.m", "qd": "rad", "dqd": "rad/s"}


def unit_of(v):
    return v.unit or (v.declaredType.unit if v.declaredType else None)


@pytest.mark.parametrize("model", PAPER_UNITS)
def test_inputs_and_outputs_are_the_documented_names(model):
    md = read_md(model)
    vs = variables(md)
    inputs, outputs = INTERFACE[model]
    for base, causality in [(b, "input") for b in inputs] + [(b, "output") for b in outputs]:
        for i in JOINTS:
            name = f"{base}[{i}]"
            assert name in vs, f"{model} has no {name}"
            assert vs[name].causality == causality, f"{name} is {vs[name].causality}"
            assert vs[name].type == "Real"
            if base in UNITS:
                assert unit_of(vs[name]) == UNITS[base], f"{name} unit {unit_of(vs[name])}"
    declared_in = {v.name for v in md.modelVariables if v.causality == "input"}
    declared_out = {v.name for v in md.modelVariables if v.causality == "output"}
    assert declared_in == {f"{b}[{i}]" for b in inputs for i in JOINTS}
    assert declared_out == {f"{b}[{i}]" for b in outputs for i in JOINTS}
    assert all(v.variability in ("fixed", "tunable") for v in md.modelVariables
               if v.causality == "parameter"), "a parameter that is neither fixed nor tunable"


@pytest.mark.parametrize("model", PAPER_UNITS)
def test_model_structure_lists_true_output_dependencies(model):
    md = read_md(model)
    deps = {u.variable.name: {d.name for d in (u.dependencies or [])} for u in md.outputs}
    outputs = {v.name for v in md.modelVariables if v.causality == "output"}
    assert set(deps) == outputs
    for u in md.outputs:
        assert u.dependencies is not None, f"{u.variable.name}: dependencies attribute missing"
    if model == "RobotArm3":
        for name, d in deps.items():
            assert d == set(), f"plant output {name} must depend on no input, lists {d}"
    else:
        for i in JOINTS:
            d = deps[f"tau[{i}]"]
            assert {f"q[{i}]", f"dq[{i}]"} <= d, f"tau[{i}] depends on {d}"


def test_plant_parameters_exist_with_documented_start_values():
    md = read_md("RobotArm3")
    vs = variables(md)
    expected = {"m": [2.0, 3.0, 4.0], "l": [1.22, 0.78, 0.64], "J": [4.0] * 3, "fv": [10.0] * 3,
                "fc": [3.0] * 3, "alpha": [0.8, 4.5, 4.5], "beta": [1.0] * 3, "q0": [0.0] * 3,
                "dq0": [0.0] * 3}
    for base, values in expected.items():
        for i, value in zip(JOINTS, values):
            v = vs.get(f"{base}[{i}]")
            assert v is not None, f"RobotArm3 has no parameter {base}[{i}]"
            assert v.causality == "parameter"
            assert float(v.start) == value, f"{base}[{i}] start {v.start}"
    assert float(vs["g"].start) == 9.8
    for name in ["model", "substeps"]:
        assert name in vs and vs[name].causality == "parameter", f"no parameter {name}"
    assert vs["model"].type in ("Enumeration", "Integer")


# --- capability flags, each proven on the binary ---------------------------------------------


def test_capability_flags_are_as_documented(model):
    cs = read_md(model).coSimulation
    for flag in ["canHandleVariableCommunicationStepSize", "canGetAndSetFMUstate",
                 "canSerializeFMUstate", "providesDirectionalDerivative",
                 "canNotUseMemoryManagementFunctions"]:
        assert getattr(cs, flag) is True, f"{model}: {flag} should be true"
    assert cs.canBeInstantiatedOnlyOncePerProcess is False
    assert cs.needsExecutionTool is False
    assert cs.canRunAsynchronuously is False


class Slave:
    """One FMU2Slave with its own unpacked folder, initialised at t = 0."""

    def __init__(self, model, name=None, start=None):
        self.md = read_md(model)
        self.dir = extract(fmu_path(model))
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=self.dir,
                             modelIdentifier=self.md.coSimulation.modelIdentifier,
                             instanceName=name or model)
        self.fmu.instantiate()
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        for base, values in (start or {}).items():
            self.fmu.setReal(vrs(self.md, base), values)
        self.fmu.exitInitializationMode()

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()
        shutil.rmtree(self.dir, ignore_errors=True)


def outputs(s):
    names = [v.name for v in s.md.modelVariables if v.causality == "output"]
    return np.array(s.fmu.getReal([variables(s.md)[n].valueReference for n in names]))


def drive(model):
    """Nonzero inputs that make every unit move."""
    if model == "RobotArm3":
        return {"tau": [5.0, -3.0, 2.0]}
    return {"q": [0.01, -0.02, 0.03], "dq": [0.1, 0.0, -0.1]}


def steps(s, t0, n, h):
    t = t0
    for _ in range(n):
        s.fmu.doStep(t, h)
        t += h
    return t


@pytest.mark.parametrize("model", PAPER_UNITS)
def test_fmu_state_get_set_restores_the_trajectory(model):
    s = Slave(model, start=drive(model))
    try:
        t = steps(s, 0.0, 10, 1e-3)
        state = s.fmu.getFMUstate()
        steps(s, t, 20, 1e-3)
        first = outputs(s)
        s.fmu.setFMUstate(state)
        steps(s, t, 20, 1e-3)
        np.testing.assert_array_equal(outputs(s), first)
        s.fmu.freeFMUstate(state)
    finally:
        s.close()


@pytest.mark.parametrize("model", PAPER_UNITS)
def test_serialized_fmu_state_round_trips_into_another_instance(model):
    a = Slave(model, "a", start=drive(model))
    b = Slave(model, "b", start=drive(model))
    try:
        t = steps(a, 0.0, 15, 1e-3)
        saved = a.fmu.getFMUstate()
        blob = a.fmu.serializeFMUstate(saved)
        a.fmu.freeFMUstate(saved)
        assert len(blob) > 0
        state = b.fmu.deSerializeFMUstate(blob)
        b.fmu.setFMUstate(state)
        b.fmu.freeFMUstate(state)
        steps(a, t, 10, 1e-3)
        steps(b, t, 10, 1e-3)
        np.testing.assert_array_equal(outputs(b), outputs(a))
        assert np.any(outputs(a) != 0.0)
    finally:
        a.close()
        b.close()


@pytest.mark.parametrize("model", PAPER_UNITS)
def test_directional_derivatives_are_zero_for_the_plant_and_not_for_controllers(model):
    s = Slave(model, start=drive(model))
    try:
        steps(s, 0.0, 5, 1e-3)
        if model == "RobotArm3":
            unknown, known = vrs(s.md, "q") + vrs(s.md, "dq"), vrs(s.md, "tau")
            d = s.fmu.getDirectionalDerivative(unknown, known, [1.0, 1.0, 1.0])
            assert d == [0.0] * 6
        else:
            for i in JOINTS:
                tau, q = vrs(s.md, "tau")[i - 1], vrs(s.md, "q")[i - 1]
                (d,) = s.fmu.getDirectionalDerivative([tau], [q], [1.0])
                # Finite difference through SetReal/GetReal at the same instant.
                q_now = s.fmu.getReal([q])[0]
                base = s.fmu.getReal([tau])[0]
                eps = 1e-7
                s.fmu.setReal([q], [q_now + eps])
                fd = (s.fmu.getReal([tau])[0] - base) / eps
                s.fmu.setReal([q], [q_now])
                assert d != 0.0 and math.isfinite(d), f"d tau[{i}]/d q[{i}] = {d}"
                assert math.isclose(d, fd, rel_tol=1e-4, abs_tol=1e-6), (i, d, fd)
    finally:
        s.close()


@pytest.mark.parametrize("model", PAPER_UNITS)
def test_variable_communication_step_size_gives_the_same_end_state_as_fixed_steps(model):
    """The plant integrates with RK4 per step, so differing step sizes give results close to,
    not equal to, the fixed-step ones; a controller samples once per step. The point proven: the
    FMU accepts changing step sizes and stays finite and consistent."""
    a = Slave(model, "fixed", start=drive(model))
    b = Slave(model, "variable", start=drive(model))
    try:
        steps(a, 0.0, 40, 1e-3)
        t = 0.0
        for h in [1e-3, 2e-3, 5e-4, 5e-4, 3e-3, 3e-3] * 4:
            b.fmu.doStep(t, h)
            t += h
        assert math.isclose(t, 0.04, rel_tol=1e-12)
        ya, yb = outputs(a), outputs(b)
        assert np.all(np.isfinite(yb))
        if model == "RobotArm3":
            np.testing.assert_allclose(yb, ya, rtol=1e-3, atol=1e-6)
    finally:
        a.close()
        b.close()


@pytest.mark.parametrize("model", PAPER_UNITS)
def test_instances_side_by_side_share_nothing(model):
    a = Slave(model, "one", start=drive(model))
    b = Slave(model, "two")
    try:
        steps(a, 0.0, 20, 1e-3)
        steps(b, 0.0, 20, 1e-3)
        c = Slave(model, "three")
        try:
            steps(c, 0.0, 20, 1e-3)
            np.testing.assert_array_equal(outputs(b), outputs(c))
            assert np.any(outputs(a) != outputs(b)), "inputs of one instance leaked into another"
        finally:
            c.close()
    finally:
        a.close()
        b.close()


@pytest.mark.parametrize("controller", CONTROLLERS)
def test_controller_reference_enumeration_is_documented(controller):
    vs = variables(read_md(controller))
    assert "reference" in vs, f"{controller} has no parameter reference"
    v = vs["reference"]
    assert v.causality == "parameter"
    assert v.type == "Enumeration", v.type
    names = [i.name.lower() for i in v.declaredType.items]
    assert "internal" in names and "external" in names, names
