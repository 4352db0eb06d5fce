"""The generated SSP files open in fmpy's SSP support: the SystemStructure.ssd validates against
the SSP 1.0 schemas fmpy ships, and fmpy's own SSP simulation runs them to the end.

fmpy's simulate_ssp is a plain Jacobi loop (inputs start at 0, every connection has a one-step
delay) and applies no ParameterBindings, so its trajectory is not ours: the test checks that it
runs and that q stays close to our master's (the cross-check reference RobotArm3_ref.csv is the
same closed loop run by our master), not equality.
"""
import csv

import numpy as np
import pytest
from fmpy.ssp.ssd import read_ssd
from fmpy.ssp.simulation import simulate_ssp

from conftest import SYSTEMS, built_file as path


@pytest.mark.parametrize("name", SYSTEMS)
def test_ssd_validates_against_the_ssp_schemas(name):
    ssd = read_ssd(path(name), validate=True)
    elements = sorted(e.name for e in ssd.system.elements)
    assert elements == sorted(["RobotArm3", name[len("RobotArm3_"):-len(".ssp")]])
    assert len(ssd.system.connections) == 9


def our_q():
    with open(path("RobotArm3_ref.csv")) as f:
        rows = list(csv.DictReader(f))
    t = np.array([float(r["time"]) for r in rows])
    q = np.array([[float(r[f"q[{i}]"]) for i in (1, 2, 3)] for r in rows])
    return t, q


def test_fmpy_simulates_the_rbf_system_to_the_end_close_to_our_master():
    t_ours, q_ours = our_q()
    result = simulate_ssp(path("RobotArm3_RbfSmc.ssp"), stop_time=t_ours[-1], step_size=1e-3)
    assert result["time"][-1] == pytest.approx(t_ours[-1], abs=1e-9)
    q_fmpy = np.column_stack([np.interp(t_ours, result["time"], result[f"RobotArm3.q[{i}]"]) for i in (1, 2, 3)])
    assert np.all(np.isfinite(q_fmpy))
    # fmpy records each row after its step and delays every connection by one step; over the
    # first 2 s (the transient, |q| up to 0.22 rad) that moves q by up to about 0.043 rad,
    # deterministically. A wrong wiring or a unit misbehaving under fmpy would be off by the
    # size of q itself.
    assert np.max(np.abs(q_fmpy - q_ours)) < 0.05


@pytest.mark.parametrize("name", SYSTEMS)
def test_fmpy_runs_each_system_for_10_s_and_the_arm_tracks_the_reference(name):
    result = simulate_ssp(path(name), stop_time=10.0, step_size=1e-3)
    t = result["time"]
    assert t[-1] == pytest.approx(10.0, abs=1e-9)
    late = t >= 5.0
    for i in (1, 2, 3):
        q = result[f"RobotArm3.q[{i}]"]
        assert np.all(np.isfinite(q))
        # q_d = 0.2 sin t; our master's runs stay within 0.013 rad of it after 5 s.
        assert np.max(np.abs(q[late] - 0.2 * np.sin(t[late]))) < 0.03
