"""Aerodynamic coefficient tables of the car body against the relative yaw angle β.

Coefficient sign convention (body axes: x forward, y left, z up; β > 0 when the relative wind
moves towards +y, i.e. the lee side is +y):

* C_D  drag, positive rearward (Fx = −q·A·C_D);                        even in β
* C_S  side force, positive towards the lee side (Fy = +q·A·C_S);        odd
* C_L  lift, positive upwards (Fz = +q·A·C_L);                           even
* C_Mx roll moment, positive overturning towards the lee side
  (Mx = −q·A·L·C_Mx);                                                  odd
* C_My pitch moment, positive nose-up (My = −q·A·L·C_My);                even
* C_Mz yaw moment, positive turning the nose towards the lee side
  (Mz = +q·A·L·C_Mz);                                                  odd

with q = ½·ρ·|V+U|² (Pa), A the reference area (m²), L the reference length (m), moments about the
table's stated reference point. Tables are given for 0 ≤ β ≤ β_max ≤ 90° and extended to β < 0 by
these parities; the interpolant (PCHIP on the mirrored data) is C¹ across β = 0.

CSV format (see aero/data/README.md): ``# key: value`` metadata lines (``area_m2``, ``length_m``,
``rho_kg_m3`` required; ``ref_point``, ``source`` recommended), other ``#`` lines are comments, then
a header ``beta_deg,C_D,C_S,C_L,C_Mx,C_My,C_Mz`` (any column order) and one row per β.
"""

from __future__ import annotations

import csv
import functools
import io
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import numpy as np
from scipy.interpolate import PchipInterpolator

from wheelrail.textfile import read_text

__all__ = [
    "COEFFICIENTS", "ODD", "BETA_COLUMN", "DEFAULT_TABLE", "AeroTable", "load_table", "save_table",
    "default_table"
]

COEFFICIENTS = ("C_D", "C_S", "C_L", "C_Mx", "C_My", "C_Mz")
ODD = np.array([False, True, False, True, False, True])
"""Which coefficients are odd in β (the others are even)."""

BETA_COLUMN = "beta_deg"
_META_FLOAT = {"area_m2": "area", "length_m": "length", "rho_kg_m3": "rho"}
_META_TEXT = ("ref_point", "source")
_ODD_ZERO_TOL = 1e-9
DEFAULT_TABLE = "representative_high_speed.csv"


@dataclass(frozen=True, eq=False)
class AeroTable:
    """Steady aerodynamic coefficients of a car body against the relative yaw angle.

    beta: yaw angles (rad), strictly increasing, starting at 0, at most π/2; C_D … C_Mz:
    dimensionless coefficients at beta (sign convention in the module docstring); area: reference
    area A (m²); length: reference length L (m); rho: air density (kg/m³); ref_point: description of
    the moment reference point; source: where the numbers come from.
    """

    beta: np.ndarray
    C_D: np.ndarray
    C_S: np.ndarray
    C_L: np.ndarray
    C_Mx: np.ndarray
    C_My: np.ndarray
    C_Mz: np.ndarray
    area: float
    length: float
    rho: float
    ref_point: str
    source: str
    _interp: PchipInterpolator = field(init=False, repr=False)

    def __post_init__(self):
        beta = _array("beta", self.beta)
        if beta.size < 2:
            raise ValueError(f"AeroTable.beta: needs at least 2 angles, got {beta.size}")
        if beta[0] != 0.0:
            raise ValueError(f"AeroTable.beta must start at 0 (got {beta[0]!r} rad); negative angles "
                             "follow from symmetry")
        steps = np.diff(beta)
        if np.any(steps <= 0):
            i = int(np.argmax(steps <= 0)) + 1
            raise ValueError(f"AeroTable.beta must be strictly increasing: beta[{i}] = {beta[i]!r} "
                             f"<= beta[{i - 1}] = {beta[i - 1]!r} rad")
        if beta[-1] > np.pi / 2 + 1e-12:
            raise ValueError(f"AeroTable.beta must lie in [0, pi/2] rad (0..90 deg), "
                             f"got max {beta[-1]!r} rad")
        object.__setattr__(self, "beta", _readonly(beta))
        values = []
        for name, odd in zip(COEFFICIENTS, ODD):
            c = _array(name, getattr(self, name))
            if c.shape != beta.shape:
                raise ValueError(f"AeroTable.{name}: {c.size} values for {beta.size} angles")
            if odd and abs(c[0]) > _ODD_ZERO_TOL:
                raise ValueError(f"AeroTable.{name} is odd in beta and must be 0 at beta = 0, got "
                                 f"{c[0]!r} (symmetrise the measured data)")
            object.__setattr__(self, name, _readonly(c))
            values.append(c)
        for name in ("area", "length", "rho"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float, np.floating)) and np.isfinite(v) and v > 0):
                raise ValueError(f"AeroTable.{name} = {v!r}: must be a finite number > 0")
            object.__setattr__(self, name, float(v))
        for name in _META_TEXT:
            if not isinstance(getattr(self, name), str) or "\n" in getattr(self, name):
                raise ValueError(f"AeroTable.{name} must be a one-line string")
        c = np.column_stack(values)
        sign = np.where(ODD, -1.0, 1.0)
        mirrored_beta = np.concatenate([-beta[:0:-1], beta])
        mirrored = np.concatenate([sign * c[:0:-1], c])
        object.__setattr__(self, "_interp", PchipInterpolator(mirrored_beta, mirrored, axis=0))

    @property
    def beta_max(self) -> float:
        """Largest tabulated |β| (rad)."""
        return float(self.beta[-1])

    @property
    def coefficients(self) -> np.ndarray:
        """Tabulated coefficients, shape (n, 6), columns in COEFFICIENTS order."""
        return np.column_stack([getattr(self, name) for name in COEFFICIENTS])

    def at(self, beta, nu: int = 0) -> np.ndarray:
        """The six coefficients (C_D, C_S, C_L, C_Mx, C_My, C_Mz) at signed β (rad); nu = 1: their
        slopes d/dβ (1/rad).

        Scalar β gives shape (6,), an array of shape s gives s + (6,). |β| beyond the table raises.
        """
        b = np.asarray(beta, dtype=float)
        largest = abs(float(b)) if b.ndim == 0 else float(np.max(np.abs(b), initial=0.0))
        if not largest <= self.beta_max * (1 + 1e-12):  # also catches NaN
            if not np.all(np.isfinite(b)):
                raise ValueError(f"beta = {beta!r}: must be finite")
            raise ValueError(f"|beta| = {largest!r} rad is outside the table "
                             f"[0, {self.beta_max!r}] rad ({np.degrees(self.beta_max):g} deg)")
        return self._interp(b, nu)


def _array(name: str, values) -> np.ndarray:
    try:
        a = np.array(values, dtype=float)
    except (TypeError, ValueError) as err:
        raise ValueError(f"AeroTable.{name}: must be an array of numbers ({err})") from None
    if a.ndim != 1:
        raise ValueError(f"AeroTable.{name}: must be one-dimensional, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        i = int(np.argmax(~np.isfinite(a)))
        raise ValueError(f"AeroTable.{name}[{i}] = {a[i]!r}: must be finite (no NaN or inf)")
    return a


def _readonly(a: np.ndarray) -> np.ndarray:
    a.flags.writeable = False
    return a


def load_table(path) -> AeroTable:
    """Read an AeroTable from a CSV file (format in the module docstring); errors name the field."""
    path = Path(path)
    return _parse(read_text(path, "aerodynamic coefficient table"), str(path))


def _parse(text: str, where: str) -> AeroTable:
    meta: dict[str, str] = {}
    data_lines = []
    for number, line in enumerate(text.splitlines(), start=1):
        stripped = line.strip()
        if not stripped:
            continue
        if stripped.startswith("#"):
            key, sep, value = stripped[1:].partition(":")
            key = key.strip()
            if sep and key in (*_META_FLOAT, *_META_TEXT):
                if key in meta:
                    raise ValueError(f"{where}:{number}: metadata '{key}' given twice")
                meta[key] = value.strip()
            continue
        data_lines.append((number, line))
    if not data_lines:
        raise ValueError(f"{where}: no header line '{BETA_COLUMN},{','.join(COEFFICIENTS)}'")
    kwargs = {}
    for key, attr in _META_FLOAT.items():
        if key not in meta:
            raise ValueError(f"{where}: missing metadata line '# {key}: <number>'")
        try:
            kwargs[attr] = float(meta[key])
        except ValueError:
            raise ValueError(f"{where}: metadata {key} = {meta[key]!r} is not a number") from None
    for key in _META_TEXT:
        kwargs[key] = meta.get(key, "not stated")
    rows = list(csv.reader(io.StringIO("\n".join(line for _, line in data_lines))))
    header = [h.strip() for h in rows[0]]
    required = (BETA_COLUMN, *COEFFICIENTS)
    missing = [c for c in required if c not in header]
    if missing:
        raise ValueError(f"{where}: missing column(s) {missing}; the header must hold {list(required)}")
    unknown = [c for c in header if c not in required]
    if unknown or len(set(header)) != len(header):
        raise ValueError(f"{where}: unknown or repeated column(s) {unknown or header}; allowed "
                         f"{list(required)}")
    values = np.empty((len(rows) - 1, len(header)))
    for i, (row, (number, _)) in enumerate(zip(rows[1:], data_lines[1:])):
        if len(row) != len(header):
            raise ValueError(f"{where}:{number}: {len(row)} fields, the header has {len(header)}")
        for j, cell in enumerate(row):
            try:
                values[i, j] = float(cell)
            except ValueError:
                raise ValueError(f"{where}:{number}: {header[j]} = {cell!r} is not a number") from None
            if not np.isfinite(values[i, j]):
                raise ValueError(f"{where}:{number}: {header[j]} = {cell!r}: must be finite "
                                 "(no NaN or inf)")
    column = {name: values[:, header.index(name)] for name in required}
    beta_deg = column.pop(BETA_COLUMN)
    steps = np.diff(beta_deg)
    if np.any(steps <= 0):
        i = int(np.argmax(steps <= 0)) + 1
        raise ValueError(f"{where}:{data_lines[i + 1][0]}: beta_deg must be strictly increasing "
                         f"({beta_deg[i]!r} after {beta_deg[i - 1]!r})")
    if beta_deg[-1] > 90.0:
        raise ValueError(f"{where}: beta_deg must lie in [0, 90], got {beta_deg[-1]!r}")
    return AeroTable(beta=np.radians(beta_deg), **column, **kwargs)


def save_table(table: AeroTable, path) -> None:
    """Write table as CSV (β in degrees, floats in shortest round-trip form)."""
    lines = [
        "# railhunt aerodynamic coefficient table",
        f"# source: {table.source}",
        f"# ref_point: {table.ref_point}",
        f"# area_m2: {table.area!r}",
        f"# length_m: {table.length!r}",
        f"# rho_kg_m3: {table.rho!r}",
        "# signs (body axes x forward, y left, z up; beta > 0 = relative wind towards +y, lee side +y):",
        "#   C_D + rearward, C_S + towards lee, C_L + up, C_Mx + overturning towards lee,",
        "#   C_My + nose-up, C_Mz + nose towards lee; C_S, C_Mx, C_Mz odd in beta, the others even",
        ",".join((BETA_COLUMN, *COEFFICIENTS)),
    ]
    data = np.column_stack([np.degrees(table.beta), table.coefficients])
    lines += [",".join(repr(float(v)) for v in row) for row in data]
    Path(path).write_text("\n".join(lines) + "\n", encoding="utf-8")


@functools.lru_cache(maxsize=1)
def default_table() -> AeroTable:
    """The shipped REPRESENTATIVE high-speed leading-car table (not measured; see aero/data/README.md)."""
    text = resources.files("aero").joinpath("data", DEFAULT_TABLE).read_text(encoding="utf-8")
    return _parse(text, f"aero/data/{DEFAULT_TABLE}")
