"""VanDerPol, the fourth unit, against the Modelica Reference FMU of the same model under fmpy: the
same x0 and x1 at every output point, for output intervals of 0.1 s (ten internal Euler steps per
communication step) and 0.01 s (one)."""

import numpy as np
import pytest
from fmpy import simulate_fmu

from conftest import CHECKERS, fmu_path

REFERENCE = CHECKERS / "reference-fmus" / "VanDerPol.fmu"


@pytest.mark.parametrize("interval", [0.1, 0.01])
def test_van_der_pol_equals_the_reference_fmu(interval):
    if not REFERENCE.is_file():
        pytest.skip(f"the Reference FMUs are not here ({REFERENCE}): a third-party tool")
    runs = [simulate_fmu(str(path), fmi_type="CoSimulation", stop_time=20.0, output_interval=interval,
                         output=["x0", "x1"]) for path in (fmu_path("VanDerPol"), REFERENCE)]
    ours, theirs = runs
    assert len(ours) == len(theirs) == int(round(20.0 / interval)) + 1
    np.testing.assert_array_equal(ours["time"], theirs["time"])
    for name in ("x0", "x1"):
        worst = np.max(np.abs(ours[name] - theirs[name]))
        assert worst <= 1e-12, f"{name} differs by {worst} at interval {interval}"
    # The oscillator really oscillates: x0 changes sign over 20 s.
    assert np.min(ours["x0"]) < -1.0 < 1.0 < np.max(ours["x0"])
