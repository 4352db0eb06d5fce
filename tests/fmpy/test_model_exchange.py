"""The Model Exchange side of RobotArm3 and VanDerPol under fmpy's own integrators.

- both validate, declare `<ModelExchange>` beside `<CoSimulation>` (same modelIdentifier) with one
  derivative per state, RobotArm3 with one event indicator per joint (where its friction mode
  stops holding), VanDerPol with none;
- the shipped RobotArm3 (`fc = 3`, `friction_events` true: the Coulomb sign held between events,
  a stuck joint held at `dq = 0` while its friction can hold it) integrated by CVODE (relative
  tolerance 1e-8) with the cross-check input held over each 1 ms step (as the co-simulation holds
  it: a step function, so fmpy restarts CVODE at each jump) follows the converged co-simulation
  run (1000 RK4 substeps per step) to 1e-5 rad; joint 3 sticks from 0 to 0.043 s;
- without Coulomb friction (`fc = 0`) it follows the co-simulation run at its default 1 substep;
- VanDerPol under fmpy's forward Euler (step 1e-3) equals the Modelica Reference FMU run the same
  way.
"""

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.util import read_csv
from fmpy.validation import validate_fmu

from conftest import CHECKERS, built_file, fmu_path

ME_UNITS = ["RobotArm3", "VanDerPol"]
REFERENCE_VDP = CHECKERS / "reference-fmus" / "VanDerPol.fmu"


@pytest.mark.parametrize("model", ME_UNITS)
def test_model_exchange_is_declared_and_validates(model):
    assert validate_fmu(fmu_path(model)) == []
    md = read_model_description(fmu_path(model))
    assert md.modelExchange is not None and md.coSimulation is not None
    assert md.modelExchange.modelIdentifier == md.coSimulation.modelIdentifier == model
    assert md.numberOfEventIndicators == (3 if model == "RobotArm3" else 0)
    states = [d.variable.derivative for d in md.derivatives]
    assert len(states) == len(set(states)) > 0
    for d in md.derivatives:
        assert d.variable.name == f"der({d.variable.derivative.name})"


def on_grid(result, times):
    """fmpy records both sides of every event (input jumps, indicator crossings): keep the first
    row at each output time."""
    _, first = np.unique(result["time"], return_index=True)
    result = result[first]
    return result[np.isin(result["time"], times)]


def held(inputs):
    """The cross-check input as the co-simulation applies it: row k from t_k until t_{k+1}, where
    it jumps (a repeated time is a discontinuity to fmpy)."""
    rows = []
    for k in range(len(inputs)):
        if k > 0:
            rows.append((inputs["time"][k],) + tuple(inputs[k - 1])[1:])
        rows.append(tuple(inputs[k]))
    return np.array(rows, dtype=inputs.dtype)


def test_robot_arm3_without_coulomb_friction_under_cvode_follows_the_co_simulation_unit():
    inputs = read_csv(built_file("RobotArm3_in.csv"))
    outputs = list(read_csv(built_file("RobotArm3_ref.csv")).dtype.names[1:])
    no_coulomb = {f"fc[{i}]": 0.0 for i in (1, 2, 3)}
    common = dict(output=outputs, stop_time=2.0, output_interval=1e-3, start_values=no_coulomb)
    cs = simulate_fmu(fmu_path("RobotArm3"), fmi_type="CoSimulation", input=inputs, **common)
    me = on_grid(simulate_fmu(fmu_path("RobotArm3"), fmi_type="ModelExchange", solver="CVode",
                                     relative_tolerance=1e-8, input=held(inputs), validate=True,
                                     **common), cs["time"])
    assert len(me) == len(cs) == 2001
    np.testing.assert_array_equal(me["time"], cs["time"])
    # Measured: q within 1.3e-5 rad, dq within 2.0e-5 rad/s (the CVODE error at this tolerance:
    # 3e-7 at 1e-10).
    for name in outputs:
        worst = np.max(np.abs(me[name] - cs[name]))
        assert worst <= (2e-5 if name.startswith("q") else 3e-5), f"{name} differs by {worst}"
    assert max(np.max(np.abs(cs[f"q[{i}]"])) for i in (1, 2, 3)) > 0.1, "the arm must move"


def test_shipped_robot_arm3_under_cvode_follows_the_converged_co_simulation():
    """The issue's CVODE check on the shipped unit. The reference is the co-simulation at 1000
    RK4 substeps per 1 ms step; its own error, estimated by its distance to 500 substeps (the
    convergence is about first order with the Coulomb sgn), is checked to be small beside the
    1e-5 rad bound. `RobotArm3_ref.csv` (RK4 at 1 substep) carries an integration error of
    about 3.5e-4 rad itself (docs/MODEL.md section 1): the distance to it is printed, not
    bounded."""
    inputs = read_csv(built_file("RobotArm3_in.csv"))
    ref = read_csv(built_file("RobotArm3_ref.csv"))
    outputs = list(ref.dtype.names[1:])
    common = dict(output=outputs, stop_time=2.0, output_interval=1e-3)
    cs = {n: simulate_fmu(fmu_path("RobotArm3"), fmi_type="CoSimulation", input=inputs,
                          start_values={"substeps": n}, **common) for n in (500, 1000)}
    me = on_grid(simulate_fmu(fmu_path("RobotArm3"), fmi_type="ModelExchange", solver="CVode",
                              relative_tolerance=1e-8, input=held(inputs), validate=True,
                              **common), cs[1000]["time"])
    assert len(me) == len(cs[1000]) == len(ref) == 2001
    np.testing.assert_array_equal(me["time"], cs[1000]["time"])

    def worst(a, b, family):
        return max(np.max(np.abs(a[f"{family}[{i}]"] - b[f"{family}[{i}]"])) for i in (1, 2, 3))

    for family, bound, converged in (("q", 1e-5, 1e-6), ("dq", 1e-5, 2e-6)):
        # Measured: the CS at 500 vs 1000 substeps 5.7e-7 rad in q, 1.0e-6 rad/s in dq; CVODE
        # vs the CS at 1000: 4.1e-6 rad, 3.0e-6 rad/s; vs RobotArm3_ref.csv: 3.5e-4 rad,
        # 6.3e-4 rad/s.
        own = worst(cs[500], cs[1000], family)
        d = worst(me, cs[1000], family)
        print(f"{family}: CVODE vs CS(1000) {d:.2e}, CS(500) vs CS(1000) {own:.2e}, "
              f"CVODE vs RobotArm3_ref.csv {worst(me, ref, family):.2e}")
        assert own <= converged, f"the CS reference is not converged in {family}: {own}"
        assert d <= bound, f"{family} differs from the converged CS run by {d}"
    stuck = (cs[1000]["time"] > 0.005) & (cs[1000]["time"] < 0.04)
    assert np.all(me["dq[3]"][stuck] == 0.0), "joint 3 sticks (held at dq = 0) early on"
    assert max(np.max(np.abs(cs[1000][f"q[{i}]"])) for i in (1, 2, 3)) > 0.1, "the arm must move"


def test_van_der_pol_under_euler_equals_the_reference_fmu():
    if not REFERENCE_VDP.is_file():
        pytest.skip(f"the Reference FMUs are not here ({REFERENCE_VDP}): a third-party tool")
    ours, theirs = [simulate_fmu(str(path), fmi_type="ModelExchange", solver="Euler", step_size=1e-3,
                                 stop_time=20.0, output_interval=1e-2, output=["x0", "x1"])
                    for path in (fmu_path("VanDerPol"), REFERENCE_VDP)]
    assert len(ours) == len(theirs) == 2001
    np.testing.assert_array_equal(ours["time"], theirs["time"])
    for name in ("x0", "x1"):
        worst = np.max(np.abs(ours[name] - theirs[name]))
        assert worst <= 1e-12, f"{name} differs by {worst}"
    assert np.min(ours["x0"]) < -1.0 < 1.0 < np.max(ours["x0"])
