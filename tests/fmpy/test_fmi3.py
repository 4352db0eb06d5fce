"""The FMI 3.0 units (target/fmu3, `FMU3_DIR`) under third-party tools: fmpy (validate, simulate
CS and ME, FMU3Slave against FMU2Slave), xmllint against the FMI 3.0 schema, fmusim 0.8 (CS), and
VanDerPol against the Modelica Reference FMU's FMI 3.0 build."""

import os
import shutil
import subprocess
from pathlib import Path

import fmpy
import numpy as np
import pytest
from fmpy import extract, read_csv, read_model_description, simulate_fmu
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave
from fmpy.validation import validate_fmu

from conftest import CHECKERS, JOINTS, MODELS3, again3_path, fmu3_dir, fmu3_path, fmu_path

REFERENCE3 = CHECKERS / "reference-fmus-fmi3"


def fmu3(name: str) -> str:
    return fmu3_path(name)


ME3 = [m for m in MODELS3 if read_model_description(fmu3(f"{m}.fmu")).modelExchange]


def max_difference(a, b, names):
    """The largest difference between two structured results over `names` (arrays elementwise)."""
    return max(float(np.max(np.abs(np.asarray(a[n]) - np.asarray(b[n])))) for n in names)


@pytest.mark.parametrize("model", MODELS3)
def test_fmpy_validate_fmu_reports_no_problem(model):
    assert validate_fmu(fmu3(f"{model}.fmu")) == []


@pytest.mark.parametrize("model", MODELS3)
def test_model_description_passes_xmllint_against_the_fmi3_schema(model, tmp_path):
    if shutil.which("xmllint") is None:
        pytest.fail("xmllint (Debian libxml2-utils) is missing: tools/test.sh installs it")
    schema = Path(fmpy.__file__).parent / "schema" / "fmi3" / "fmi3ModelDescription.xsd"
    xml = Path(extract(fmu3(f"{model}.fmu"), str(tmp_path))) / "modelDescription.xml"
    run = subprocess.run(["xmllint", "--noout", "--schema", str(schema), str(xml)],
                         capture_output=True, text=True)
    assert run.returncode == 0, run.stderr


@pytest.mark.parametrize("model", MODELS3)
def test_every_family_is_one_array_variable(model):
    """Each FMI 2.0 family `x[1]..x[n]` is one FMI 3.0 variable `x` with n elements, at the value
    reference of its first element; a scalar keeps its FMI 2.0 name and value reference."""
    md2 = read_model_description(fmu_path(model))
    md3 = read_model_description(fmu3(f"{model}.fmu"))
    by_vr3 = {v.valueReference: v for v in md3.modelVariables}
    for v in md2.modelVariables:
        base = v.name.split("[")[0] if not v.name.startswith("der(") else None
        if base is None:
            continue
        v3 = by_vr3.get(v.valueReference)
        if "[" not in v.name:
            assert v3 is not None and v3.name == v.name, v.name
        elif v.name.endswith("[1]") or v.name.endswith("[1,1]"):
            assert v3 is not None and v3.name == base and v3.dimensions, v.name
    assert any(v.name == "time" and v.causality == "independent" for v in md3.modelVariables)


@pytest.mark.parametrize("model", MODELS3)
def test_cross_check_input_reproduces_the_reference(model):
    """fmpy's simulate_fmu (FMI 3.0 CS) on the array-form cross-check files: the reference to
    1e-12."""
    ref = read_csv(fmu3(f"{model}_ref.csv"))
    has_inputs = (fmu3_dir() / f"{model}_in.csv").is_file()
    inputs = read_csv(fmu3(f"{model}_in.csv")) if has_inputs else None
    names = list(ref.dtype.names[1:])
    result = simulate_fmu(fmu3(f"{model}.fmu"), fmi_type="CoSimulation", input=inputs,
                          output=names, stop_time=ref["time"][-1],
                          output_interval=ref["time"][1] - ref["time"][0], validate=True)
    assert len(result) == len(ref)
    assert max_difference(result, ref, names) <= 1e-12


@pytest.mark.parametrize("model", MODELS3)
def test_fmusim_runs_the_cross_check_input_to_the_reference(model, tmp_path):
    fmusim = Path(os.environ.get("FMUSIM", CHECKERS / "bin" / "fmusim"))
    if not fmusim.is_file():
        pytest.skip(f"skipped: fmusim not found at {fmusim} (see tools/test.sh)")
    ref = read_csv(fmu3(f"{model}_ref.csv"))
    out = tmp_path / "out.csv"
    args = [str(fmusim), "simulate", "--interface-type", "cs", "--stop-time",
            repr(float(ref["time"][-1])), "--output-interval",
            repr(float(ref["time"][1] - ref["time"][0])), "--output-file", str(out)]
    if (fmu3_dir() / f"{model}_in.csv").is_file():
        args += ["--input-file", fmu3(f"{model}_in.csv")]
    run = subprocess.run(args + [fmu3(f"{model}.fmu")], capture_output=True, text=True,
                         timeout=600)
    assert run.returncode == 0, run.stdout + run.stderr
    theirs = read_csv(str(out))
    assert len(theirs) == len(ref)
    assert max_difference(theirs, ref, ref.dtype.names[1:]) <= 1e-12


@pytest.mark.parametrize("model", ME3)
def test_model_exchange_under_cvode_equals_the_fmi2_unit(model):
    """The same derivative function through both versions: fmpy's CVODE takes the same steps."""
    opts = dict(fmi_type="ModelExchange", stop_time=1.0, output_interval=1e-2,
                relative_tolerance=1e-8)
    if model == "RobotArm3":
        opts["input"] = read_csv(fmu3("RobotArm3_in.csv"))
        opts["stop_time"] = 1.0
    three = simulate_fmu(fmu3(f"{model}.fmu"), **opts)
    if "input" in opts:
        two_in = read_csv(str(Path(fmu_path("RobotArm3")).with_name("RobotArm3_in.csv")))
        opts["input"] = two_in
    two = simulate_fmu(fmu_path(model), **opts)
    assert len(three) == len(two)
    for name in three.dtype.names[1:]:
        v3 = np.asarray(three[name])
        if v3.ndim == 2:
            v2 = np.stack([two[f"{name}[{i + 1}]"] for i in range(v3.shape[1])], axis=1)
        else:
            v2 = two[name]
        assert float(np.max(np.abs(v3 - v2))) <= 1e-12, name


@pytest.mark.parametrize("settings", [
    dict(fmi_type="CoSimulation", output_interval=0.1),
    dict(fmi_type="CoSimulation", output_interval=0.01),
    dict(fmi_type="ModelExchange", solver="Euler", step_size=1e-3, output_interval=1e-3),
], ids=["cs-0.1", "cs-0.01", "me-euler-1e-3"])
def test_van_der_pol_equals_the_reference_fmu(settings):
    reference = REFERENCE3 / "VanDerPol.fmu"
    if not reference.is_file():
        pytest.skip(f"skipped: {reference} not found (the Reference FMUs, see tools/test.sh)")
    ours = simulate_fmu(fmu3("VanDerPol.fmu"), stop_time=20, **settings)
    theirs = simulate_fmu(str(reference), stop_time=20, **settings)
    assert len(ours) == len(theirs) > 200
    np.testing.assert_array_equal(ours["time"], theirs["time"])
    assert max_difference(ours, theirs, ["x0", "x1"]) <= 1e-12


# --- the paper loop driven by fmpy's FMU3Slave against the same loop on FMU2Slave ----------

H = 1e-3
DURATION = 2.0


def loop2():
    """RobotArm3 + RbfSmc, FMI 2.0, by element value references."""
    units = []
    for model in ("RobotArm3", "RbfSmc"):
        md = read_model_description(fmu_path(model))
        fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(fmu_path(model)),
                        modelIdentifier=model, instanceName=model)
        vr = {v.name: v.valueReference for v in md.modelVariables}
        units.append((fmu, vr))
    (plant, pv), (ctrl, cv) = units
    el = lambda vr, base: [vr[f"{base}[{i}]"] for i in JOINTS]
    for fmu in (plant, ctrl):
        fmu.instantiate()
        fmu.setupExperiment(startTime=0.0, stopTime=DURATION)
        fmu.enterInitializationMode()
    for fmu in (plant, ctrl):
        fmu.exitInitializationMode()
    rows = []
    n = int(round(DURATION / H))
    for k in range(n + 1):
        x = plant.getReal(el(pv, "q") + el(pv, "dq"))
        ctrl.setReal(el(cv, "q") + el(cv, "dq"), x)
        tau = ctrl.getReal(el(cv, "tau"))
        plant.setReal(el(pv, "tau"), tau)
        rows.append(x + tau)
        if k < n:
            plant.doStep(k * H, H)
            ctrl.doStep(k * H, H)
    for fmu in (plant, ctrl):
        fmu.terminate()
        fmu.freeInstance()
    return np.array(rows)


def loop3():
    """The same loop through FMI 3.0: whole arrays by one value reference each."""
    units = []
    for model in ("RobotArm3", "RbfSmc"):
        md = read_model_description(fmu3(f"{model}.fmu"))
        fmu = FMU3Slave(guid=md.guid, unzipDirectory=extract(fmu3(f"{model}.fmu")),
                        modelIdentifier=model, instanceName=model)
        vr = {v.name: v.valueReference for v in md.modelVariables}
        units.append((fmu, vr))
    (plant, pv), (ctrl, cv) = units
    for fmu in (plant, ctrl):
        fmu.instantiate()
        fmu.enterInitializationMode(startTime=0.0, stopTime=DURATION)
    for fmu in (plant, ctrl):
        fmu.exitInitializationMode()
    rows = []
    n = int(round(DURATION / H))
    for k in range(n + 1):
        x = plant.getFloat64([pv["q"], pv["dq"]], 6)
        ctrl.setFloat64([cv["q"], cv["dq"]], x)
        tau = ctrl.getFloat64([cv["tau"]], 3)
        plant.setFloat64([pv["tau"]], tau)
        rows.append(x + tau)
        if k < n:
            for fmu in (plant, ctrl):
                event, terminate, early, last = fmu.doStep(k * H, H)
                assert not (event or terminate or early) and abs(last - (k + 1) * H) < 1e-12
    for fmu in (plant, ctrl):
        fmu.terminate()
        fmu.freeInstance()
    return np.array(rows)


def test_the_paper_loop_on_fmu3slave_equals_it_on_fmu2slave():
    two, three = loop2(), loop3()
    assert two.shape == three.shape == (int(round(DURATION / H)) + 1, 9)
    assert np.abs(three[:, :3]).max() > 1e-3, "the arm moves"
    assert float(np.max(np.abs(three - two))) <= 1e-12


def test_a_second_build_gives_identical_bytes():
    """tools/test.sh packs the same binaries twice (FMU_DIR_AGAIN, and its FMI 3.0 sibling)."""
    for model in MODELS3:
        assert Path(fmu3(f"{model}.fmu")).read_bytes() == Path(again3_path(model)).read_bytes(), model
