"""One critical-speed case as a plain function of a dict, for studies in a process pool or a cluster.

A case is a dict of scalars: ``model`` (name or .py path), ``radius`` (m, or "inf" for straight
track), ``cant`` (m), the wind — either ``wind`` ('none', 'outer', 'inner', 'left', 'right') with
``wind_speed`` its speed (m/s, default 10.7), or ``wind_speed`` alone, signed (+ towards the outer
rail, − towards the inner one, as the paper's Table 4; on straight track + blows to the left) —,
optional ``direction`` ('left'), ``v_min_kmh``, ``v_max_kmh``, ``step_kmh``; every other key is a
model parameter override.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from aero.wind import Wind, lateral_air_velocity
from vehicle.builder import BuiltVehicle, build
from vehicle.model import Model, load_model
from vehicle.spec import Track

from .critical import CriticalSpeed, critical_speed
from .equilibrium import KMH

CASE_KEYS = ("model", "radius", "cant", "wind", "wind_speed", "direction", "v_min_kmh", "v_max_kmh", "step_kmh")
WIND_SPEED = 10.7  # m/s, the paper's crosswind: the default speed of a named wind
DEFAULT_SCAN_KMH = (100.0, 600.0, 20.0)  # v_min, v_max, scan step


def wind_of(case: dict, track: Track) -> Wind:
    """The case's wind (see module doc)."""
    name = case.get("wind")
    if name is not None:
        return Wind(0.0) if name == "none" else Wind(abs(float(case.get("wind_speed", WIND_SPEED))), name)
    value = float(case.get("wind_speed", 0.0))
    if math.isinf(track.radius):
        return Wind(abs(value), "left" if value >= 0 else "right")
    return Wind.from_signed(value)


def track_of(case: dict, model: Model) -> Track:
    radius = case.get("radius", math.inf)
    radius = math.inf if isinstance(radius, str) and radius.lower() == "inf" else float(radius)
    return Track(radius=radius, direction=case.get("direction", "left"), cant=float(case.get("cant", 0.0)),
                 cant_base=model.parameters.get("half_gauge", 0.7465))


@dataclass
class CaseRun:
    """A computed case: the model, its track and wind, the built system and the result."""

    model: Model
    track: Track
    wind: Wind
    built: BuiltVehicle
    result: CriticalSpeed


def run_case(case: dict) -> CaseRun:
    """Critical speed of one case (see module doc)."""
    overrides = {k: v for k, v in case.items() if k not in CASE_KEYS}
    model = load_model(case["model"], overrides)
    track = track_of(case, model)
    wind = wind_of(case, track)
    built = build(model.spec, track)
    v_min, v_max, step = (case.get(k, d) for k, d in zip(("v_min_kmh", "v_max_kmh", "step_kmh"), DEFAULT_SCAN_KMH))
    result = critical_speed(built, lateral_air_velocity(wind, track.curvature),
                            v_min=v_min / KMH, v_max=v_max / KMH, step=step / KMH)
    return CaseRun(model, track, wind, built, result)


CENSORED = ("stable", "equilibrium_limit", "amplitude_limit")  # statuses whose response is only a lower bound: limit_kmh


def critical_speed_case(case: dict) -> dict:
    """Scalar results of one case (for run_study): status (stability.critical.STATUSES), critical
    speed (km/h, None unless status is 'critical'), hunting frequency (Hz), limit_kmh (the speed up to
    which the vehicle was found stable when the response is censored: v_max for 'stable', the
    equilibrium limit for 'equilibrium_limit', the highest speed with a describing function for
    'amplitude_limit'; the equilibrium limit above a critical speed, if any),
    the further crossings, the contact linearization and its amplitude (mm)."""
    r = run_case(case).result
    s = r.summary()
    return {
        "status": s["status"],
        "critical_speed_kmh": s["critical_speed_kmh"],
        "frequency_hz": s["frequency_hz"],
        "limit_kmh": r.scan[-1].speed * KMH if r.status == "stable" else s["no_equilibrium_above_kmh"],
        "crossings": ";".join(f"{c['speed_kmh']:.2f}:{c['becomes']}" for c in s["damping_crossings"]),
        "refined": s["damping_crossings"][0]["refined"] if r.status == "critical" else None,
        "limit_reason": s["limit_reason"],
        "linearization": s["linearization"]["mode"],
        "amplitude_mm": s["linearization"]["amplitude_mm"],
        "elapsed_s": s["elapsed_s"],
    }
