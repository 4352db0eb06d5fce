"""RobotArm3 + RbfSmc in a closed loop driven by fmpy's low-level FMU2Slave, as a third-party master
would wire them (by the names of docs/FMI.md section 1 only), compared with the project's own
master (`fmu-build run --controller rbf`)."""

import csv
import math
import os
import shutil
import subprocess

import numpy as np
import pytest
from fmpy.fmi2 import FMU2Slave
from fmpy import extract

from conftest import JOINTS, REPO, close, fmu_dir, fmu_path, read_md, variables, vrs

H = 1e-3
DURATION = 2.0
PLANT_OUT = ["q", "dq"]
CTRL_OUT = ["tau", "e", "r", "fhat"]


def slave(model, name):
    """The unit as fmpy loads it: its model description, the archive unpacked, FMU2Slave (the
    library dlopen'ed); not instantiated."""
    md = read_md(model)
    unzipdir = extract(fmu_path(model))
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir,
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
    return md, fmu, unzipdir


def set_text(md, fmu, name, text):
    """Sets the variable `name` from its text, by the variable's type (an enumeration by number)."""
    v = variables(md)[name]
    if v.type == "Real":
        fmu.setReal([v.valueReference], [float(text)])
    elif v.type in ("Integer", "Enumeration"):
        fmu.setInteger([v.valueReference], [int(text)])
    elif v.type == "Boolean":
        fmu.setBoolean([v.valueReference], [text in ("true", "1")])
    else:
        fmu.setString([v.valueReference], [text])


def load_loop():
    """The loop's two units loaded by fmpy: ((plant md, FMU2Slave), (controller md, FMU2Slave)),
    each runnable by `run_loop` any number of times; `unload_loop` frees them."""
    pmd, plant, pdir = slave("RobotArm3", "RobotArm3")
    cmd, ctrl, cdir = slave("RbfSmc", "RbfSmc")
    return (pmd, plant, pdir), (cmd, ctrl, cdir)


def unload_loop(units):
    """Unloads the libraries and removes the unpacked archives."""
    for _, fmu, unzipdir in units:
        fmu.freeLibrary()
        shutil.rmtree(unzipdir, ignore_errors=True)


def run_loop(units, duration=DURATION, h=H, bindings=None):
    """One run of the loaded units (instantiated, run, their instances freed). Columns
    `<instance>.<variable>` sampled at t_k = k h, k = 0..n, each row after the exchange at t_k:
    plant q, dq -> controller inputs -> controller tau -> plant tau; then doStep both.
    `bindings` maps an instance name to (variable, text) pairs set before initialization."""
    bindings = bindings or {}
    (pmd, plant, _), (cmd, ctrl, _) = units
    for fmu in (plant, ctrl):
        fmu.instantiate()
    p_q, p_dq, p_tau = vrs(pmd, "q"), vrs(pmd, "dq"), vrs(pmd, "tau")
    c_q, c_dq = vrs(cmd, "q"), vrs(cmd, "dq")
    c_out = [vr for base in CTRL_OUT for vr in vrs(cmd, base)]
    for name, md, fmu in (("RobotArm3", pmd, plant), ("RbfSmc", cmd, ctrl)):
        for variable, text in bindings.get(name, []):
            set_text(md, fmu, variable, text)
    for fmu in (plant, ctrl):
        fmu.setupExperiment(startTime=0.0, stopTime=duration)
        fmu.enterInitializationMode()
    for fmu in (plant, ctrl):
        fmu.exitInitializationMode()
    n = int(round(duration / h))
    rows = []
    for k in range(n + 1):
        t = k * h
        x = plant.getReal(p_q + p_dq)
        ctrl.setReal(c_q + c_dq, x)
        y = ctrl.getReal(c_out)
        plant.setReal(p_tau, y[:3])
        rows.append([t] + x + y)
        if k == n:
            break
        plant.doStep(t, h)
        ctrl.doStep(t, h)
    for fmu in (plant, ctrl):
        fmu.terminate()
        # fmpy's freeInstance also unloads the library; the loop's units stay loaded.
        fmu.fmi2FreeInstance(fmu.component)
    names = (["time"] + [f"RobotArm3.{b}[{i}]" for b in PLANT_OUT for i in JOINTS]
             + [f"RbfSmc.{b}[{i}]" for b in CTRL_OUT for i in JOINTS])
    data = np.array(rows)
    return {name: data[:, j] for j, name in enumerate(names)}


def closed_loop(duration=DURATION, h=H, bindings=None):
    """`run_loop` once on units loaded for it (and unloaded after)."""
    units = load_loop()
    try:
        return run_loop(units, duration, h, bindings)
    finally:
        unload_loop(units)


def read_columns(path):
    with open(path, newline="") as f:
        reader = csv.reader(f)
        header = [h.strip() for h in next(reader)]
        rows = [[float(v) for v in row] for row in reader if row]
    data = np.array(rows)
    return {name: data[:, j] for j, name in enumerate(header)}


def compare_to_reference(ours, ref, tol=1e-12):
    """Every column of `ref` that this loop also records must agree to `tol` (relative to 1 + |ref|)
    at every reference time; the plant's q[1..3] must be among them. Returns the compared names."""
    time_col = next(c for c in ref if c.lower() in ("time", "t"))
    t_ref = ref[time_col]
    index = np.rint(t_ref / H).astype(int)
    assert np.all(index >= 0) and np.all(index < len(ours["time"])), "reference times out of range"
    np.testing.assert_allclose(ours["time"][index], t_ref, atol=1e-9)
    shared = [c for c in ref if c in ours and c != "time"]
    for i in JOINTS:
        assert f"RobotArm3.q[{i}]" in shared, f"reference has no RobotArm3.q[{i}]: {list(ref)}"
    for c in shared:
        ok = close(ours[c][index], ref[c], tol)
        if not ok.all():
            k = int(np.argmin(ok))
            pytest.fail(f"{c} at t={t_ref[k]}: fmpy loop {ours[c][index][k]!r}, project master "
                        f"{ref[c][k]!r} (first of {int((~ok).sum())} mismatches)")
    return shared


def fmu_build_run(*args):
    """`fmu-build run ARGS` with the built units; fails the test if it fails."""
    cargo = shutil.which("cargo") or os.path.expanduser("~/.cargo/bin/cargo")
    cmd = [cargo, "run", "--release", "-q", "-p", "fmu-build", "--", "run",
           "--fmu-dir", str(fmu_dir()), *map(str, args)]
    run = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, timeout=1800)
    if run.returncode != 0:
        pytest.fail(f"{' '.join(cmd)} failed ({run.returncode}):\n{run.stderr[-3000:]}")


def project_reference(tmp_path):
    """The project's master on the same loop (`fmu-build run`)."""
    out = tmp_path / "closed_loop_rbf.csv"
    fmu_build_run("--controller", "rbf", "--duration", DURATION, "--step", H,
                  "--disturbance", "general", "--out", out)
    assert out.is_file(), f"fmu-build run wrote no {out}"
    return read_columns(out)


@pytest.fixture(scope="module")
def loop():
    return closed_loop()


def test_plant_runs_with_the_general_disturbance_by_default():
    vs = variables(read_md("RobotArm3"))
    alpha = [float(vs[f"alpha[{i}]"].start) for i in JOINTS]
    beta = [float(vs[f"beta[{i}]"].start) for i in JOINTS]
    assert alpha == [0.8, 4.5, 4.5] and beta == [1.0, 1.0, 1.0], (alpha, beta)


def test_closed_loop_is_physically_sane(loop):
    vs = variables(read_md("RbfSmc"))
    amp = [float(vs[f"A[{i}]"].start) for i in JOINTS]
    omega = float(vs["omega"].start)
    t = loop["time"]
    assert len(t) == int(round(DURATION / H)) + 1
    for name, y in loop.items():
        assert np.all(np.isfinite(y)), name
    for i in JOINTS:
        q = loop[f"RobotArm3.q[{i}]"]
        qd = amp[i - 1] * np.sin(omega * t)
        # The controller reports the tracking error it acts on: e = q_d - q, internal reference.
        np.testing.assert_allclose(loop[f"RbfSmc.e[{i}]"], qd - q, atol=1e-12)
        # Tracking a 0.2 rad sine: the arm never leaves +-1 rad, and after the first second the
        # error is a fraction of the amplitude (not running away, not standing still).
        assert np.max(np.abs(q)) < 1.0, f"q[{i}] reaches {np.max(np.abs(q))} rad"
        late = t >= 1.0
        err = np.max(np.abs(qd[late] - q[late]))
        assert err < 0.5 * max(abs(amp[i - 1]), 1e-3), f"joint {i}: max |e| on t >= 1 s is {err}"
        assert np.max(np.abs(loop[f"RbfSmc.tau[{i}]"])) < 1e3


def test_closed_loop_matches_the_project_master(loop, tmp_path):
    ref = project_reference(tmp_path)
    shared = compare_to_reference(loop, ref)
    assert len(shared) >= 3


def test_comparison_detects_a_difference(loop):
    """The comparison itself can fail: a reference off by 1e-8 rad in q[2] at one sample is caught."""
    ref = {"time": loop["time"].copy()}
    for i in JOINTS:
        ref[f"RobotArm3.q[{i}]"] = loop[f"RobotArm3.q[{i}]"].copy()
    compare_to_reference(loop, ref)
    ref["RobotArm3.q[2]"][700] += 1e-8
    with pytest.raises(pytest.fail.Exception, match=r"RobotArm3.q\[2\] at t=0.7"):
        compare_to_reference(loop, ref)
    assert math.isclose(loop["time"][700], 0.7)


def test_bindings_of_a_written_ssp_as_fmpy_reads_them_take_effect(loop, tmp_path):
    """`fmu-build run --write-ssp` states a configured run; fmpy reads its bindings (schema-valid)
    and, applied to this loop, they reproduce our master's run of those flags."""
    from fmpy.ssp.ssd import read_ssd

    ssp, ours = tmp_path / "x.ssp", tmp_path / "ours.csv"
    fmu_build_run("--controller", "rbf", "--disturbance", "large", "--set", "RbfSmc.Gamma=50",
                  "--duration", DURATION, "--write-ssp", ssp, "--out", ours)
    ssd = read_ssd(str(ssp), validate=True)
    bindings = {
        c.name: [(p.name, p.value) for b in c.parameterBindings for s in b.parameterValues
                 for p in s.parameters]
        for c in ssd.system.elements
    }
    assert ("Gamma", "50") in bindings["RbfSmc"], bindings
    assert ("disturbance", "3") in bindings["RobotArm3"], bindings
    configured = closed_loop(bindings=bindings)
    compare_to_reference(configured, read_columns(ours))
    moved = np.max(np.abs(configured["RobotArm3.q[1]"] - loop["RobotArm3.q[1]"]))
    assert moved > 1e-3, f"the bindings changed q[1] by only {moved}"
