"""The FMI 3.0 FMUs' model descriptions (docs/model.md §10), read by fmpy: schema and consistency
validation, vectors as arrays with <Dimension>, the continuous states and the event indicators.

The FMUs are built by `cargo xtask fmu` into target/fmu/fmi3/. fmpy's validate_fmu reads only
the model description (it does not load the binary), so none of this needs the fmi3* exports.
"""

import math
import zipfile
from pathlib import Path

import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

REPO_ROOT = Path(__file__).resolve().parents[2]
FMI3_DIR = REPO_ROOT / "target" / "fmu" / "fmi3"
MODELS = ["PneumaticRobotPlant", "PneumaticRobotController", "PneumaticRobot"]


def fmu_path(model):
    path = FMI3_DIR / f"{model}.fmu"
    if not path.is_file():
        pytest.fail(f"FMI 3.0 FMU not found at {path}: build it first with `cargo xtask fmu`", pytrace=False)
    return path


@pytest.fixture(scope="module", params=MODELS)
def model(request):
    return request.param


@pytest.fixture(scope="module")
def descriptions():
    return {m: read_model_description(str(fmu_path(m))) for m in MODELS}


def variables(md):
    return {v.name: v for v in md.modelVariables}


def test_fmpy_validates_the_fmu(model):
    assert validate_fmu(str(fmu_path(model))) == []


def test_fmi_version_and_token(descriptions, model):
    md = descriptions[model]
    assert md.fmiVersion == "3.0"
    assert md.modelExchange.modelIdentifier == model
    assert md.coSimulation.modelIdentifier == model
    token = md.instantiationToken
    assert token.startswith("{") and token.endswith("}") and len(token) == 38


def test_the_fmu_holds_the_linux_binary(model):
    with zipfile.ZipFile(fmu_path(model)) as zf:
        names = set(zf.namelist())
    assert f"binaries/x86_64-linux/{model}.so" in names
    assert "documentation/index.html" in names


def test_plant_vectors_are_arrays(descriptions):
    md = descriptions["PneumaticRobotPlant"]
    v = variables(md)
    assert v["phi"].shape == (2,)
    assert v["omega"].shape == (2,)
    assert v["p"].shape == (3,)
    assert v["mdot"].shape == (3,)
    assert v["mdot"].causality == "input"
    assert v["mdot"].start == "0.0 0.0 0.0"
    assert v["F"].shape == (3,)
    assert v["dX10"].shape == ()
    assert v["time"].causality == "independent"
    assert v["plant.phi_start"].shape == (2,)
    assert v["phi"].unit == "rad" and v["phi"].displayUnit == "deg"
    assert v["p"].displayUnit == "bar"
    for name in ["phi[1]", "mdot[1]", "der(phi[1])"]:
        assert name not in v, f"{name} should be an element of an FMI 3 array"


def test_plant_state_derivatives(descriptions):
    md = descriptions["PneumaticRobotPlant"]
    v = variables(md)
    assert v["der(phi)"].derivative is v["phi"]
    assert v["der(omega)"].derivative is v["omega"]
    assert v["der(p)"].derivative is v["p"]
    assert [d.variable.name for d in md.derivatives] == ["der(phi)", "der(omega)", "der(p)"]
    assert md.numberOfContinuousStates == 7
    # dependencies of the angle derivatives: the angular velocities
    der_phi = next(d for d in md.derivatives if d.variable.name == "der(phi)")
    assert [x.name for x in der_phi.dependencies] == ["omega"]


def test_plant_event_indicators(descriptions):
    md = descriptions["PneumaticRobotPlant"]
    assert [u.variable.name for u in md.eventIndicators] == ["eventIndicator"]
    assert md.numberOfEventIndicators == 14
    assert variables(md)["eventIndicator"].shape == (14,)


def test_outputs_and_their_dependencies(descriptions):
    md = descriptions["PneumaticRobotPlant"]
    outputs = {u.variable.name: u for u in md.outputs}
    assert {"phi", "omega", "F", "p", "dl", "p_meas", "tau", "tau_f", "mdot_eff"} <= set(outputs)
    assert sorted(x.name for x in outputs["F"].dependencies) == ["p", "phi"]
    assert sorted(x.name for x in outputs["mdot_eff"].dependencies) == ["mdot", "p"]


@pytest.mark.parametrize("name, arrays, states, indicators", [
    ("PneumaticRobotController", {"p_meas": ((3,), "input"), "mdot": ((3,), "output")}, 0, 0),
    ("PneumaticRobot", {"phi_ref": ((2,), "input"), "mdot": ((3,), "output")}, 7, 14),
])
def test_controller_and_closed_loop(descriptions, name, arrays, states, indicators):
    md = descriptions[name]
    v = variables(md)
    for array, (shape, causality) in arrays.items():
        assert v[array].shape == shape and v[array].causality == causality, array
    assert md.numberOfContinuousStates == states
    assert md.numberOfEventIndicators == indicators


def test_every_fmi2_scalar_is_one_fmi3_element(descriptions, model):
    """The FMI 2.0 FMU of the same model has as many scalars as the FMI 3 one has elements."""
    fmi2 = REPO_ROOT / "target" / "fmu" / f"{model}.fmu"
    if not fmi2.is_file():
        pytest.fail(f"FMI 2.0 FMU not found at {fmi2}: build it with `cargo xtask fmu`", pytrace=False)
    md2 = read_model_description(str(fmi2))
    md3 = descriptions[model]
    elements = sum(math.prod(v.shape) for v in md3.modelVariables)
    assert elements == len(md2.modelVariables)
