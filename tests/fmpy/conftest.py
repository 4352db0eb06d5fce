"""Shared helpers of the fmpy interop tests.

The FMUs come from `cargo run --release -p fmu-build -- build`; `FMU_DIR` names the folder that
holds them (default: <repo>/target/fmu). A missing FMU is a test failure, never a skip: these tests
exist to prove that the built units work in a third-party importer. The tests reach the built
files only through this module: `fmu_dir()` (the folder, for a reader that takes one), `fmu_path`,
`built_file` and `again_path`, which fail the test, naming the folder, when a file is missing.
"""

import json
import os
import zipfile
from pathlib import Path

import fmpy
import numpy as np
import pytest
from fmpy import read_model_description

REPO = Path(__file__).resolve().parents[2]
# The third-party tools folder (fmusim, the Compliance Checker, the Reference FMUs).
CHECKERS = Path(os.environ.get("FMI_CHECKERS", REPO.parent / "shared" / "tools" / "fmi-checkers"))
CONTROLLERS = ["RbfSmc", "FuzzySmc"]
JOINTS = [1, 2, 3]


def fmu_dir() -> Path:
    return Path(os.environ.get("FMU_DIR", REPO / "target" / "fmu"))


def fmu3_dir() -> Path:
    """The FMI 3.0 units (the same binaries): FMU3_DIR, else <repo>/target/fmu3."""
    return Path(os.environ.get("FMU3_DIR", REPO / "target" / "fmu3"))


def manifest(folder: Path = None) -> dict:
    """The registry `fmu-build build` writes beside the units: `units` and `systems` (SSP files)."""
    folder = fmu_dir() if folder is None else folder
    path = folder / "manifest.json"
    if not path.is_file():
        raise pytest.UsageError(f"{path} does not exist: build the units first "
                                f"(cargo run --release -p fmu-build -- build)")
    return json.loads(path.read_text())


MODELS = manifest()["units"]
SYSTEMS = manifest()["systems"]
MODELS3 = manifest(fmu3_dir())["units"]



def built_file(name: str, folder: Path = None, env: str = "FMU_DIR") -> str:
    """Path of the built file `name` (a unit, an SSP file, a cross-check file) in `folder`
    (default: FMU_DIR); fails the test (with the folder named) when it is missing."""
    folder = fmu_dir() if folder is None else folder
    path = folder / name
    if not path.is_file():
        pytest.fail(
            f"{path} does not exist: {env}={folder} must hold {name} "
            f"(build it with `cargo run --release -p fmu-build -- build --out ${env}`)",
            pytrace=False,
        )
    return str(path)


def fmu_path(model: str) -> str:
    """Path of <model>.fmu in FMU_DIR; fails the test (with the folder named) when it is missing."""
    return built_file(f"{model}.fmu")


def fmu3_path(name: str) -> str:
    """Path of the built FMI 3.0 file `name` (`<model>.fmu`, a cross-check file) in FMU3_DIR;
    fails the test when it is missing."""
    return built_file(name, fmu3_dir(), "FMU3_DIR")


def again_path(model: str) -> str:
    """Path of <model>.fmu in FMU_DIR_AGAIN, the second packaging of the same binaries that
    tools/test.sh writes; fails the test when it is not set or misses the unit."""
    again = os.environ.get("FMU_DIR_AGAIN")
    if not again:
        pytest.fail("FMU_DIR_AGAIN is not set: tools/test.sh builds the units twice and sets it",
                    pytrace=False)
    return built_file(f"{model}.fmu", Path(again), "FMU_DIR_AGAIN")


def again3_path(model: str) -> str:
    """Path of <model>.fmu in the second packaging's FMI 3.0 folder, `<FMU_DIR_AGAIN>3` (where
    `fmu-build build --out DIR` puts them)."""
    again = os.environ.get("FMU_DIR_AGAIN")
    if not again:
        pytest.fail("FMU_DIR_AGAIN is not set: tools/test.sh builds the units twice and sets it",
                    pytrace=False)
    return built_file(f"{model}.fmu", Path(f"{again}3"), "FMU_DIR_AGAIN")


def _variable_names(model: str) -> set:
    return {v.name for v in read_model_description(fmu_path(model), validate=False).modelVariables}


# The units of the paper's loop (they carry the joint angles q), for the tests of its documented
# interface; VanDerPol, outside the robot domain, is in MODELS only.
PAPER_UNITS = [m for m in MODELS if "q[1]" in _variable_names(m)]


def fmi2_xsd() -> str:
    """The FMI 2.0 schema: FMI2_XSD, or the copy fmpy ships."""
    xsd = os.environ.get("FMI2_XSD") or os.path.join(
        os.path.dirname(fmpy.__file__), "schema", "fmi2", "fmi2ModelDescription.xsd"
    )
    if not os.path.isfile(xsd):
        pytest.fail(f"FMI2_XSD={xsd} is not a file", pytrace=False)
    return xsd


def model_description_xml(model: str) -> bytes:
    with zipfile.ZipFile(fmu_path(model)) as zf:
        return zf.read("modelDescription.xml")


def variables(md) -> dict:
    """name -> ScalarVariable."""
    return {v.name: v for v in md.modelVariables}


def vr(md, name: str) -> int:
    vs = variables(md)
    assert name, "empty variable name"
    if name not in vs:
        pytest.fail(f"{md.modelName}: no variable named {name!r}", pytrace=False)
    return vs[name].valueReference


def vrs(md, base: str) -> list:
    """Value references of base[1], base[2], base[3]."""
    return [vr(md, f"{base}[{i}]") for i in JOINTS]


def enum_value(md, var_name: str, item_name: str) -> int:
    """Integer value of the item `item_name` of the Enumeration variable `var_name`."""
    var = variables(md)[var_name]
    assert var.type == "Enumeration", f"{var_name} is a {var.type}, not an Enumeration"
    items = var.declaredType.items
    for k, item in enumerate(items):
        if item.name.lower() == item_name.lower():
            return int(item.value) if item.value is not None else k + 1
    pytest.fail(f"{var_name}: no item {item_name!r} in {[i.name for i in items]}", pytrace=False)


@pytest.fixture(params=MODELS)
def model(request) -> str:
    return request.param


def read_md(model: str):
    return read_model_description(fmu_path(model), validate=True)


def constant_input(names_values: dict, stop_time: float) -> np.ndarray:
    """A structured array for fmpy's `input=`: the values held constant on [0, stop_time]."""
    dtype = [("time", np.float64)] + [(n, np.float64) for n in names_values]
    row = tuple(float(v) for v in names_values.values())
    return np.array([(0.0,) + row, (stop_time,) + row], dtype=dtype)


def close(a, b, tol: float) -> np.ndarray:
    """|a - b| <= tol * (1 + |b|), elementwise."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    return np.abs(a - b) <= tol * (1.0 + np.abs(b))
