"""The shared libraries inside the FMUs export only fmi2 and fmi3 symbols (all of them) and depend
on nothing beyond the C runtime, and two builds of the same sources give the same bytes."""
import os
import re
import subprocess
import zipfile
from pathlib import Path

import fmpy

import pytest
from fmpy import read_model_description

from conftest import MODELS as UNITS, again_path, fmu_path

# Every function of the FMI 2.0 common and co-simulation API.
FMI2_FUNCTIONS = {
    "fmi2GetTypesPlatform", "fmi2GetVersion", "fmi2SetDebugLogging", "fmi2Instantiate",
    "fmi2FreeInstance", "fmi2SetupExperiment", "fmi2EnterInitializationMode",
    "fmi2ExitInitializationMode", "fmi2Terminate", "fmi2Reset", "fmi2GetReal", "fmi2GetInteger",
    "fmi2GetBoolean", "fmi2GetString", "fmi2SetReal", "fmi2SetInteger", "fmi2SetBoolean",
    "fmi2SetString", "fmi2GetFMUstate", "fmi2SetFMUstate", "fmi2FreeFMUstate",
    "fmi2SerializedFMUstateSize", "fmi2SerializeFMUstate", "fmi2DeSerializeFMUstate",
    "fmi2GetDirectionalDerivative", "fmi2SetRealInputDerivatives", "fmi2GetRealOutputDerivatives",
    "fmi2DoStep", "fmi2CancelStep", "fmi2GetStatus", "fmi2GetRealStatus", "fmi2GetIntegerStatus",
    "fmi2GetBooleanStatus", "fmi2GetStringStatus",
}
# Every function of the FMI 2.0 Model Exchange API, exported besides by the units whose model
# description has a <ModelExchange> element (one binary for both interfaces).
FMI2_ME_FUNCTIONS = {
    "fmi2SetTime", "fmi2SetContinuousStates", "fmi2GetDerivatives", "fmi2GetEventIndicators",
    "fmi2GetContinuousStates", "fmi2GetNominalsOfContinuousStates", "fmi2EnterEventMode",
    "fmi2NewDiscreteStates", "fmi2EnterContinuousTimeMode", "fmi2CompletedIntegratorStep",
}
# Every function of FMI 3.0, as the standard's header (fmpy's copy) lists them: one binary serves
# both versions, and importers load every fmi3 symbol.
FMI3_HEADER = Path(fmpy.__file__).parent / "c-code" / "fmi3Functions.h"
FMI3_FUNCTIONS = set(re.findall(r"^#define (fmi3[A-Za-z0-9]+)\s+fmi3FullName",
                                FMI3_HEADER.read_text(), re.M))
# The C runtime, and libgcc_s (Rust's unwinder, which glibc itself needs): see the README.
ALLOWED_LIBRARIES = {"libc.so.6", "libm.so.6", "libpthread.so.0", "libdl.so.2", "libgcc_s.so.1",
                     "ld-linux-x86-64.so.2", "linux-vdso.so.1"}


def binary(unit, tmp_path):
    with zipfile.ZipFile(fmu_path(unit)) as z:
        return z.extract(f"binaries/linux64/{unit}.so", tmp_path)


@pytest.mark.parametrize("unit", UNITS)
def test_only_and_all_fmi2_and_fmi3_functions_are_exported(unit, tmp_path):
    out = subprocess.run(["nm", "-D", "--defined-only", binary(unit, tmp_path)],
                         check=True, capture_output=True, text=True).stdout
    symbols = {line.split()[-1] for line in out.splitlines() if line.strip()}
    model_exchange = read_model_description(fmu_path(unit)).modelExchange
    assert len(FMI3_FUNCTIONS) == 75, sorted(FMI3_FUNCTIONS)
    assert symbols == (FMI2_FUNCTIONS | FMI3_FUNCTIONS
                       | (FMI2_ME_FUNCTIONS if model_exchange else set()))


@pytest.mark.parametrize("unit", UNITS)
def test_depends_only_on_the_c_runtime(unit, tmp_path):
    out = subprocess.run(["ldd", binary(unit, tmp_path)], check=True, capture_output=True, text=True).stdout
    libraries = {os.path.basename(line.split()[0]) for line in out.splitlines() if line.strip()}
    assert libraries <= ALLOWED_LIBRARIES, libraries - ALLOWED_LIBRARIES


def test_a_second_build_gives_identical_bytes():
    for unit in UNITS:
        with open(fmu_path(unit), "rb") as a, open(again_path(unit), "rb") as b:
            assert a.read() == b.read(), f"{unit}.fmu differs between two builds"
