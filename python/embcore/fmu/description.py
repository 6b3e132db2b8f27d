"""``modelDescription.xml`` of FMI 3.0 and 2.0 co-simulation FMUs, from the variable list."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass
from datetime import datetime, timezone

from embcore import _core

__all__ = ["FmuVariable", "ModelInfo", "model_description"]

#: FMI's base-unit attributes, in the order of the exponents the core gives.
_BASE_UNITS = ("kg", "m", "s", "A", "rad")


@dataclass(frozen=True)
class FmuVariable:
    """One variable of an FMU.

    Attributes
    ----------
    name : str
    value_reference : int
    causality : {"parameter", "input", "output"}
    variability : {"fixed", "continuous", "discrete"}
    unit : str
        FMI's spelling ("N.m", "rad/s"); "" for none.
    start : float or None
        Start value of parameters and inputs; outputs are calculated.
    description : str
    feedthrough : bool
        For an output: whether it depends on the inputs at the same instant.
    """

    name: str
    value_reference: int
    causality: str
    variability: str
    unit: str
    start: float | None
    description: str
    feedthrough: bool


@dataclass(frozen=True)
class ModelInfo:
    """What the description says about the model besides its variables."""

    model_name: str
    model_identifier: str
    token: str
    description: str
    version: str
    step_size: float
    stop_time: float
    base_period: float


def _float(value: float) -> str:
    return repr(float(value))


def _units(parent: ET.Element, variables: Sequence[FmuVariable]) -> None:
    used = {v.unit for v in variables if v.unit} | {"s"}
    if not used:
        return
    definitions = ET.SubElement(parent, "UnitDefinitions")
    for name, exponents in _core.fmu_units():
        if name in used:
            unit = ET.SubElement(definitions, "Unit", name=name)
            ET.SubElement(unit, "BaseUnit", {b: str(e) for b, e in zip(_BASE_UNITS, exponents) if e})


def _header(version: str, info: ModelInfo) -> ET.Element:
    attributes = {
        "fmiVersion": version,
        "modelName": info.model_name,
        "description": info.description,
        "generationTool": f"embcore {info.version}",
        "generationDateAndTime": datetime.now(timezone.utc).replace(microsecond=0).isoformat().replace("+00:00", "Z"),
        "variableNamingConvention": "flat",
        "version": info.version,
        "license": "MIT",
    }
    attributes["instantiationToken" if version == "3.0" else "guid"] = info.token
    return ET.Element("fmiModelDescription", attributes)


def _common(root: ET.Element, variables: Sequence[FmuVariable], info: ModelInfo) -> None:
    _units(root, variables)
    categories = ET.SubElement(root, "LogCategories")
    for name, text in (("logStatusError", "errors: bad arguments, calls out of order, failed steps"), ("logStatusFatal", "internal errors")):
        ET.SubElement(categories, "Category", name=name, description=text)
    ET.SubElement(root, "DefaultExperiment", startTime="0.0", stopTime=_float(info.stop_time), stepSize=_float(info.step_size))


def _fmi3(variables: Sequence[FmuVariable], info: ModelInfo) -> ET.Element:
    root = _header("3.0", info)
    ET.SubElement(
        root,
        "CoSimulation",
        modelIdentifier=info.model_identifier,
        canHandleVariableCommunicationStepSize="true",
        fixedInternalStepSize=_float(info.base_period),
        canGetAndSetFMUState="true",
        canSerializeFMUState="true",
        hasEventMode="false",
        providesIntermediateUpdate="false",
    )
    _common(root, variables, info)
    model_variables = ET.SubElement(root, "ModelVariables")
    ET.SubElement(model_variables, "Float64", name="time", valueReference="0", causality="independent", variability="continuous", unit="s", description="simulation time")
    for v in variables:
        attributes = {"name": v.name, "valueReference": str(v.value_reference), "causality": v.causality, "variability": v.variability}
        if v.description:
            attributes["description"] = v.description
        if v.causality == "output":
            attributes["initial"] = "calculated"
        if v.start is not None:
            attributes["start"] = _float(v.start)
        if v.unit:
            attributes["unit"] = v.unit
        ET.SubElement(model_variables, "Float64", attributes)
    structure = ET.SubElement(root, "ModelStructure")
    inputs = " ".join(str(v.value_reference) for v in variables if v.causality == "input")
    outputs = [v for v in variables if v.causality == "output"]
    for v in outputs:
        ET.SubElement(structure, "Output", valueReference=str(v.value_reference), dependencies=inputs if v.feedthrough else "")
    for v in outputs:
        ET.SubElement(structure, "InitialUnknown", valueReference=str(v.value_reference))
    return root


def _fmi2(variables: Sequence[FmuVariable], info: ModelInfo) -> ET.Element:
    root = _header("2.0", info)
    root.set("numberOfEventIndicators", "0")
    ET.SubElement(
        root,
        "CoSimulation",
        modelIdentifier=info.model_identifier,
        canHandleVariableCommunicationStepSize="true",
        canGetAndSetFMUstate="true",
        canSerializeFMUstate="true",
        canNotUseMemoryManagementFunctions="true",
        canInterpolateInputs="false",
        maxOutputDerivativeOrder="0",
    )
    _common(root, variables, info)
    model_variables = ET.SubElement(root, "ModelVariables")
    for v in variables:
        attributes = {"name": v.name, "valueReference": str(v.value_reference), "causality": v.causality, "variability": v.variability}
        if v.description:
            attributes["description"] = v.description
        attributes["initial"] = "calculated" if v.causality == "output" else "exact"
        if v.causality == "input":
            del attributes["initial"]
        scalar = ET.SubElement(model_variables, "ScalarVariable", attributes)
        real = {"unit": v.unit} if v.unit else {}
        if v.start is not None:
            real["start"] = _float(v.start)
        ET.SubElement(scalar, "Real", real)
    structure = ET.SubElement(root, "ModelStructure")
    index = {v.value_reference: i + 1 for i, v in enumerate(variables)}
    inputs = " ".join(str(index[v.value_reference]) for v in variables if v.causality == "input")
    outputs = [v for v in variables if v.causality == "output"]
    listed = ET.SubElement(structure, "Outputs")
    for v in outputs:
        ET.SubElement(listed, "Unknown", index=str(index[v.value_reference]), dependencies=inputs if v.feedthrough else "")
    initial = ET.SubElement(structure, "InitialUnknowns")
    for v in outputs:
        ET.SubElement(initial, "Unknown", index=str(index[v.value_reference]))
    return root


def model_description(variables: Sequence[FmuVariable], info: ModelInfo, fmi_version: int) -> bytes:
    """The ``modelDescription.xml`` of an FMU of FMI ``fmi_version`` (3 or 2), UTF-8."""
    root = (_fmi3 if fmi_version == 3 else _fmi2)(variables, info)
    ET.indent(root)
    text: bytes = ET.tostring(root, encoding="UTF-8", xml_declaration=True)
    return text
