"""Icons and terminals in the FMUs that `cargo xtask fmu` packs.

* Every FMI 2.0 FMU has a PNG `model.png` at the archive root; every FMI 3.0 FMU has
  `terminalsAndIcons/icon.png` and `terminalsAndIcons/terminalsAndIcons.xml`, valid against the
  FMI 3.0 schema `fmi3TerminalsAndIcons.xsd` that fmpy ships.
* The terminals name variables of the FMU's own modelDescription.xml, and the plant's and the
  controller's terminals fit each other: same names and kinds, members that are outputs on one
  side and inputs on the other, carrying the eight signals between the two FMUs.
"""
import io
import os
import zipfile
from pathlib import Path

import fmpy
import pytest
from lxml import etree
from PIL import Image

from conftest import FMU_DIR

MODELS = ("PneumaticRobotPlant", "PneumaticRobotController", "PneumaticRobot")
SCHEMA = Path(os.path.dirname(fmpy.__file__)) / "schema" / "fmi3" / "fmi3TerminalsAndIcons.xsd"


def fmu(model, fmi3):
    path = FMU_DIR / "fmi3" / f"{model}.fmu" if fmi3 else FMU_DIR / f"{model}.fmu"
    if not path.is_file():
        pytest.fail(f"{path} not found: build it with `cargo xtask fmu`", pytrace=False)
    return zipfile.ZipFile(path)


def png(data):
    image = Image.open(io.BytesIO(data))
    assert image.format == "PNG"
    assert min(image.size) >= 64
    # Drawn, not a blank square: many colours.
    assert len(image.convert("RGB").getcolors(maxcolors=1 << 16) or []) > 50
    return image


@pytest.mark.parametrize("model", MODELS)
def test_fmi2_fmu_has_a_model_png(model):
    with fmu(model, fmi3=False) as archive:
        png(archive.read("model.png"))


def terminals(model):
    """{terminal name: (kind, [(member variable, causality in modelDescription.xml)])}."""
    with fmu(model, fmi3=True) as archive:
        description = etree.fromstring(archive.read("modelDescription.xml"))
        causality = {v.get("name"): v.get("causality") for v in description.find("ModelVariables")}
        document = etree.fromstring(archive.read("terminalsAndIcons/terminalsAndIcons.xml"))
    out = {}
    for terminal in document.iter("Terminal"):
        members = []
        for member in terminal.iter("TerminalMemberVariable"):
            name = member.get("variableName")
            assert name in causality, f"{model}: terminal {terminal.get('name')} names no variable {name}"
            assert member.get("memberName") == name
            members.append((name, causality[name]))
        out[terminal.get("name")] = (terminal.get("terminalKind"), members)
    return out


@pytest.mark.parametrize("model", MODELS)
def test_fmi3_terminals_and_icons_are_schema_valid(model):
    schema = etree.XMLSchema(etree.parse(str(SCHEMA)))
    with fmu(model, fmi3=True) as archive:
        names = archive.namelist()
        assert "terminalsAndIcons/icon.png" in names
        document = etree.fromstring(archive.read("terminalsAndIcons/terminalsAndIcons.xml"))
        png(archive.read("terminalsAndIcons/icon.png"))
    assert schema.validate(document), schema.error_log
    assert document.find("GraphicalRepresentation/Icon") is not None
    terminals(model)


def test_plant_and_controller_terminals_fit_with_two_connections_for_eight_signals():
    plant, controller = terminals("PneumaticRobotPlant"), terminals("PneumaticRobotController")
    assert set(plant) == set(controller) == {"valveCommands", "sensorSignals"}
    flipped = {"input": "output", "output": "input"}
    for name in plant:
        kind_p, members_p = plant[name]
        kind_c, members_c = controller[name]
        assert kind_p == kind_c
        assert [m for m, _ in members_p] == [m for m, _ in members_c]
        assert [flipped[c] for _, c in members_p] == [c for _, c in members_c]
    # Which side sends: the controller commands the valves, the plant sends its sensors.
    assert all(c == "output" for _, c in controller["valveCommands"][1])
    assert all(c == "output" for _, c in plant["sensorSignals"][1])
    # The scalars joined: the array lengths of the members in the plant's description.
    description = fmpy.read_model_description(str(FMU_DIR / "fmi3" / "PneumaticRobotPlant.fmu"))
    length = {v.name: (int(v.dimensions[0].start) if v.dimensions else 1) for v in description.modelVariables}
    scalars = sum(length[m] for name in plant for m, _ in plant[name][1])
    assert (len(plant), scalars) == (2, 8)
