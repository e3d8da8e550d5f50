"""Model scripts and their parameters.

A model script is a Python module (in ``models/`` or any file) that defines

* ``PARAMETERS``: dict name → :class:`Parameter` (default value, unit, source), and
* ``build(p) -> VehicleSpec`` taking a dict name → value.

Every model also accepts the :data:`COMMON` contact and verification parameters (a model may change
their defaults by listing them in its own PARAMETERS), so that any vehicle can be run as a linear
textbook model: ``--set contact=cone --set conicity=0.15 --set creep=linear --set f11=1e7 --set f22=1e7``.
"""
from __future__ import annotations

import importlib
import importlib.util
import math
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType
from typing import Any

from .spec import ContactSpec, VehicleSpec


@dataclass(frozen=True)
class Parameter:
    """A model parameter: default ``value`` (SI), ``unit``, ``source`` (where the number comes from;
    'typical' when it is an assumed typical value) and a one-line ``doc``. ``choices`` restricts
    string values."""

    value: Any
    unit: str = ""
    source: str = ""
    doc: str = ""
    choices: tuple[str, ...] | None = None


COMMON: dict[str, Parameter] = {
    "contact": Parameter("profiles", "", "railhunt", "contact model: profiles (S1002/UIC60 or files) or cone (knife-edge rails)",
                         ("profiles", "cone")),
    "conicity": Parameter(0.15, "-", "verification", "cone conicity λ for contact=cone"),
    "wheel_profile": Parameter("", "", "EN 13715 S1002 (shipped)", "wheel profile file; empty = shipped S1002"),
    "rail_profile": Parameter("", "", "UIC60 1:40 (shipped)", "rail profile file; empty = shipped UIC60 1:40"),
    "rail_inclination": Parameter(1 / 40, "-", "UIC/EN 13674 standard inclination 1:40",
                                  "rail inclination in the track (0.025 = 1:40; the shipped rail is inclined already)"),
    "contact_y_max": Parameter(0.012, "m", "railhunt", "half width of the contact table"),
    "contact_step": Parameter(1e-4, "m", "railhunt", "grid step of the contact table"),
    "contact_blend": Parameter("region", "", "Piotrowski & Kik 2008 (region)",
                               "profile contact: region (quasi-elastic), minima or rigid", ("region", "minima", "rigid")),
    "contact_approach": Parameter(0.0, "m", "0 = half the Hertz approach at the static wheel load",
                                  "virtual penetration δ0 of the quasi-elastic contact table"),
    "contact_linearization": Parameter("describing", "", "EN 15302 / UIC 518 practice (describing)",
                                       "linearization of the contact for the eigenvalues: describing (first-harmonic "
                                       "gain at contact_amplitude) or local (slope at the equilibrium)",
                                       ("describing", "local")),
    "contact_amplitude": Parameter(0.003, "m", "EN 14363 / UIC 518: 3 mm",
                                   "lateral amplitude A of the describing-function linearization"),
    "gauge": Parameter(1.435, "m", "EN 13848 nominal", "track gauge, measured 14 mm below the rail top"),
    "back_to_back": Parameter(1.360, "m", "EN 13260 nominal", "wheel back-to-back distance"),
    "creep": Parameter("kalker", "", "railhunt", "creep coefficients: kalker (Hertz ellipse) or linear (f11, f22)",
                       ("kalker", "linear")),
    "f11": Parameter(1.0e7, "N", "verification", "longitudinal creep coefficient for creep=linear"),
    "f22": Parameter(1.0e7, "N", "verification", "lateral creep coefficient for creep=linear"),
    "saturation": Parameter(True, "", "paper eqs. 12-15", "Shen-Hedrick-Elkins saturation on/off"),
    "mu": Parameter(0.3, "-", "typical (dry rail)", "wheel-rail friction coefficient"),
    "c33": Parameter("kalker", "-", "Kalker's linear theory, solved by railhunt (wheelrail/data/kalker_c33.csv)",
                     "Kalker spin-spin coefficient C33: kalker (of each Hertz ellipse) or a number (0 sets f33 = 0)"),
    "dof_set": Parameter("full", "", "DESIGN.md", "full (bounce/pitch free) or paper17 (fixed, as in the paper)",
                         ("full", "paper17")),
}


@dataclass(frozen=True)
class Model:
    """A loaded model: its name, the spec, and the parameter values actually used (name → value)."""

    name: str
    spec: VehicleSpec
    parameters: dict[str, Any]
    module: ModuleType


def _module(name_or_path: str) -> ModuleType:
    path = Path(name_or_path)
    if path.suffix == ".py":
        if not path.is_file():
            raise FileNotFoundError(f"model file {path} does not exist")
        spec = importlib.util.spec_from_file_location(path.stem, path)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        return module
    try:
        return importlib.import_module(f"models.{name_or_path}")
    except ModuleNotFoundError:
        known = sorted(p.stem for p in Path(__file__).resolve().parent.parent.joinpath("models").glob("*.py")
                       if not p.stem.startswith("_"))
        raise ValueError(f"unknown model {name_or_path!r}: give a .py file or one of {known}") from None


def parameters_of(module: ModuleType) -> dict[str, Parameter]:
    """The model's parameters: COMMON, overridden and extended by the module's PARAMETERS."""
    return {**COMMON, **module.PARAMETERS}


def _coerce(name: str, value: Any, param: Parameter) -> Any:
    default = param.value
    if isinstance(value, str) and not isinstance(default, str):
        text = value.strip()
        try:
            if isinstance(default, bool):
                if text.lower() not in ("true", "false", "1", "0", "yes", "no", "on", "off"):
                    raise ValueError
                value = text.lower() in ("true", "1", "yes", "on")
            elif isinstance(default, int):
                value = int(text)
            else:
                value = float(text)
        except ValueError:
            raise ValueError(f"parameter {name} = {value!r}: expected {type(default).__name__} "
                             f"(default {default!r} {param.unit})") from None
    if isinstance(default, float) and isinstance(value, (int, float)) and not isinstance(value, bool):
        value = float(value)
        if not math.isfinite(value):
            raise ValueError(f"parameter {name} = {value!r}: must be finite")
    if param.choices is not None and value not in param.choices:
        raise ValueError(f"parameter {name} = {value!r}: must be one of {list(param.choices)}")
    return value


def resolve_parameters(module: ModuleType, overrides: dict[str, Any] | None = None) -> dict[str, Any]:
    """Default values of the model's parameters with ``overrides`` applied (strings are parsed by the
    default's type); unknown names are a ValueError listing the valid ones."""
    params = parameters_of(module)
    overrides = overrides or {}
    unknown = sorted(set(overrides) - set(params))
    if unknown:
        raise ValueError(f"unknown parameter(s) {unknown}; valid: {sorted(params)}")
    return {name: _coerce(name, overrides.get(name, p.value), p) for name, p in params.items()}


def load_model(name_or_path: str, overrides: dict[str, Any] | None = None) -> Model:
    """Load a model script by name (``models/<name>.py``) or file path and build its spec."""
    module = _module(name_or_path)
    values = resolve_parameters(module, overrides)
    return Model(Path(name_or_path).stem, module.build(values), values, module)


def parse_overrides(items: list[str] | None) -> dict[str, str]:
    """``['k=v', ...]`` (CLI ``--set``) → dict; a malformed item is a ValueError."""
    result = {}
    for item in items or []:
        name, sep, value = item.partition("=")
        if not sep or not name.strip():
            raise ValueError(f"--set {item!r}: expected name=value")
        result[name.strip()] = value.strip()
    return result


def contact_spec(p: dict[str, Any], r0: float, half_gauge: float) -> ContactSpec:
    """ContactSpec from the COMMON parameters of a model (r0, half_gauge: the model's wheel radius and
    contact semi-distance in m)."""
    c33 = p["c33"]                      # 'kalker' or a number (a string from --set is parsed)
    if isinstance(c33, str) and c33 != "kalker":
        try:
            c33 = float(c33)
        except ValueError:
            raise ValueError(f"parameter c33 = {c33!r}: expected 'kalker' or a number >= 0") from None
    return ContactSpec(
        model=p["contact"], wheel=p["wheel_profile"] or None, rail=p["rail_profile"] or None,
        inclination=p["rail_inclination"], y_max=p["contact_y_max"], step=p["contact_step"], blend=p["contact_blend"], approach=p["contact_approach"], gauge=p["gauge"], back_to_back=p["back_to_back"],
        r0=r0, half_gauge=half_gauge, conicity=p["conicity"], creep=p["creep"], f11=p["f11"], f22=p["f22"],
        saturation=p["saturation"], mu=p["mu"], c33=c33, linearization=p["contact_linearization"],
        amplitude=p["contact_amplitude"])
