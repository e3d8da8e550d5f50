"""The linear response to a track irregularity: lateral alignment Δy(s), vertical level Δz(s) or cross
level Δh(s) (issue 21 item 4).

About the equilibrium at speed V, M q̈ + D q̇ + K q = Σ_k b_k·u_k(t) (stability.numerics.linear): the
irregularity enters only the contact, which sees the wheelset relative to the rails (WheelRailElement.rail:
y − Δy, z − Δz, roll − Δφ), so b_k = ∂f/∂Δ of wheelset k's wheel–rail element, taken from its analytic
Jacobian at the equilibrium (as the linearization takes the contact: local, or quasi-linear in
'describing' mode): for the alignment −∂f/∂y_rel = −(cos h·J[:, y] − sin h·J[:, x]), for the level
−J[:, z] (exact: z enters the kernel only through z − Δz), for the cross level ∂f/∂Δφ/(2·b0) (Δφ =
asin(Δh/2b0) ≈ Δh/2b0, b0 the contact half gauge), where the rails' roll enters twice — in the
contact geometry (the wheelset's roll relative to the rails) and by turning the contact forces from
the rail pair's frame into the track's (the lateral component ≈ −Q·Δφ of each wheel's load) — taken
by central differences in Δφ (rail_roll_slope). The rails do not move along the track: the
creepages, hence the ∂f/∂q̇ part, see no input rate.

Wheelset k meets the track ahead_k = x_k − x_rear (m) before the rearmost one, so for a harmonic
irregularity u(s) = Re(û·e^{iωs/V}), s the rearmost wheelset's distance, it sees û·e^{iω·ahead_k/V}.
Per frequency the response solves (−ω²M + iωD + K)·X = Σ_k b_k·e^{iω·ahead_k/V} directly (M is singular
for the massless damper nodes). Phases are against the irregularity under the rearmost wheelset.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import trapezoid

from vehicle.builder import BuiltVehicle

from stability.numerics.equilibrium import KMH, solve_equilibrium
from stability.numerics.linear import contact_linearization, linearize, linearized_contact
from stability.numerics.nonlinear import wheelset_ahead

__all__ = ["CHANNELS", "TrackResponse", "track_response", "rail_roll_slope"]

CHANNELS = ("alignment", "level", "cross_level")   # the inputs (vehicle.irregularity's channels but the gauge)
ROLL_STEP = 1e-6      # rad: the central differences of rail_roll_slope


@dataclass
class TrackResponse:
    """Complex responses per unit of the irregularity ``channel`` (CHANNELS; m, the cross level as the
    height difference of the rails) under the rearmost wheelset (rows: frequencies, columns: wheelsets
    or frames): ``wheelset_y`` and ``frame_y`` the lateral displacement in the track frame (m/m =
    mm/mm), ``frame_z`` the frames' vertical displacement (m/m), ``sum_y`` the track-shifting force ΣY
    on each wheelset (N/m); ``speed`` m/s, ``frequency_hz`` Hz. ``frame_acc`` = −ω²·frame_y, the
    frames' lateral acceleration ((m/s²)/m)."""

    speed: float
    frequency_hz: np.ndarray
    wheelsets: list[str]
    frames: list[str]
    wheelset_y: np.ndarray
    frame_y: np.ndarray
    sum_y: np.ndarray
    frame_z: np.ndarray
    channel: str = "alignment"

    @property
    def frame_acc(self) -> np.ndarray:
        return -(2 * np.pi * self.frequency_hz[:, None]) ** 2 * self.frame_y

    def series(self) -> dict[tuple[str, str], tuple[np.ndarray, str, float]]:
        """(body, quantity: 'y', 'sum_y', 'acc' or 'z') → (complex response, unit per mm of the input:
        'mm_per_mm', 'kN_per_mm' or 'ms2_per_mm', factor from the SI response per m to it): what the
        table, the JSON and the figure show."""
        out = {}
        for k, n in enumerate(self.wheelsets):
            out[n, "y"] = (self.wheelset_y[:, k], "mm_per_mm", 1.0)
            out[n, "sum_y"] = (self.sum_y[:, k], "kN_per_mm", 1e-6)
        for k, n in enumerate(self.frames):
            out[n, "y"] = (self.frame_y[:, k], "mm_per_mm", 1.0)
            out[n, "acc"] = (self.frame_acc[:, k], "ms2_per_mm", 1e-3)
            out[n, "z"] = (self.frame_z[:, k], "mm_per_mm", 1.0)
        return out

    def rows(self) -> list[dict]:
        """One CSV row per frequency: frequency_hz, wavelength_m (empty at 0 Hz), and per series of
        :meth:`series` ``<body>_<quantity>_<unit>`` (the amplitude) and ``<body>_<quantity>_phase_deg``."""
        out = []
        for i, f in enumerate(self.frequency_hz.tolist()):
            row = {"frequency_hz": f, "wavelength_m": self.speed / f if f > 0 else None}
            for (body, quantity), (h, unit, factor) in self.series().items():
                row[f"{body}_{quantity}_{unit}"] = abs(h[i]) * factor
                row[f"{body}_{quantity}_phase_deg"] = math.degrees(float(np.angle(h[i])))
            out.append(row)
        return out

    def to_dict(self) -> dict:
        """JSON-ready: per frequency (Hz) and wavelength (m) the amplitude (mm/mm, kN/mm, (m/s²)/mm) and
        phase (°) of each series (:meth:`series`) under its wheelset or frame, as ``<quantity>_<unit>``."""
        series = self.series()
        rows = []
        for i, f in enumerate(self.frequency_hz.tolist()):
            bodies = {"wheelsets": {n: {} for n in self.wheelsets}, "frames": {n: {} for n in self.frames}}
            for (body, quantity), (h, unit, factor) in series.items():
                kind = "wheelsets" if body in self.wheelsets else "frames"
                bodies[kind][body][f"{quantity}_{unit}"] = {"amplitude": float(abs(h[i])) * factor,
                                                            "phase_deg": math.degrees(float(np.angle(h[i])))}
            rows.append({"frequency_hz": f, "wavelength_m": self.speed / f if f > 0 else math.inf, **bodies})
        return {"speed_kmh": self.speed * KMH, "input": self.channel,
                "phase_reference": f"{self.channel.replace('_', ' ')} under the rearmost wheelset", "frequencies": rows}

    def rms(self, psd) -> dict[str, np.ndarray]:
        """rms of each response to an irregularity of one-sided PSD ``psd(n)`` (m²/(1/m), n in 1/m, e.g.
        ``lambda n: ore_b176_psd('low', 'alignment', n)``) over the band of ``frequency_hz``:
        σ² = ∫|H(f)|²·S(f/V)/V df (trapezoidal; m, N, m/s²)."""
        f = self.frequency_hz
        s = np.asarray(psd(f / self.speed), dtype=float) / self.speed
        return {name: np.sqrt(trapezoid(np.abs(h) ** 2 * s[:, None], f, axis=0))
                for name, h in (("wheelset_y", self.wheelset_y), ("frame_y", self.frame_y), ("sum_y", self.sum_y),
                                ("frame_acc", self.frame_acc), ("frame_z", self.frame_z))}


def track_response(built: BuiltVehicle, U_y: float, speed: float, frequencies_hz, channel: str = "alignment") -> TrackResponse:
    """Frequency response (TrackResponse) to the irregularity ``channel`` (CHANNELS) at speed V (m/s)
    and lateral air velocity U_y (m/s), about the equilibrium (solved here) at ``frequencies_hz`` (Hz, ≥ 0)."""
    if channel not in CHANNELS:
        raise ValueError(f"channel = {channel!r}: must be one of {', '.join(CHANNELS)}")
    solve_equilibrium(built, speed, U_y)
    lin = linearize(built)
    index = {(c.node, c.index): i for i, c in enumerate(built.coordinates)}
    n = len(lin.labels)

    def row_of(name, weights):
        """Row vector mapping the free coordinates to Σ_j weights[j]·(node coordinate j)."""
        node = built.nodes[name]
        row = np.zeros(n)
        for j, factor in weights.items():
            if index.get((node, j)) is not None:
                row[index[(node, j)]] = factor
        return row

    def lateral_row(name):   # the track-frame lateral displacement −sin h·x + cos h·y
        h = built.headings[name]
        return row_of(name, {0: -math.sin(h), 1: math.cos(h)})

    wheelsets = list(built.wheel_rail)
    frames = [name for name in built.nodes if built.spec.body(name).kind == "frame"]
    B = np.zeros((n, len(wheelsets)))           # b_k = ∂f/∂(input), N/m, in the free coordinates
    Y_q = np.zeros((len(wheelsets), n))         # ΣY's derivatives: by q, q̇, the input
    Y_v = np.zeros((len(wheelsets), n))
    Y_rail = np.zeros(len(wheelsets))
    with linearized_contact(built, contact_linearization(built)):
        for k, name in enumerate(wheelsets):
            element = built.wheel_rail[name]
            free = [index.get((built.nodes[name], j)) for j in range(6)]
            Jq, Jv = element.jacobian(*(list(x) for x in built.node_coordinates(name)))
            c, s = math.cos(element.heading), math.sin(element.heading)
            if channel == "cross_level":   # ∂f/∂Δφ / (2·b0): the roll enters the geometry and turns the forces
                d_rail = rail_roll_slope(element, built.node_coordinates(name)) / (2.0 * built.spec.contact.half_gauge)
            else:
                d_rail = {"alignment": -(c * Jq[:, 1] - s * Jq[:, 0]),  # f sees (x, y) only as y_rel = −s·x + c·y − Δy
                          "level": -Jq[:, 2]}[channel]                 # ... and z only as z − Δz
            lateral = np.array([-s, c, 0, 0, 0, 0])  # ΣY = F_track,y = −s·f_x + c·f_y
            Y_rail[k] = lateral @ d_rail
            for j, i in enumerate(free):
                if i is not None:
                    B[i, k] = d_rail[j]
                    Y_q[k, i], Y_v[k, i] = lateral @ Jq[:, j], lateral @ Jv[:, j]
    L_ws = np.array([lateral_row(w) for w in wheelsets])
    L_fr = np.array([lateral_row(f) for f in frames]).reshape(len(frames), n)
    Z_fr = np.array([row_of(f, {2: 1.0}) for f in frames]).reshape(len(frames), n)
    ahead = wheelset_ahead(built)
    f = np.asarray(frequencies_hz, dtype=float)
    out = {key: np.zeros((f.size, m), dtype=complex) for key, m in (("ws", len(wheelsets)), ("fr", len(frames)),
                                                                     ("Y", len(wheelsets)), ("z", len(frames)))}
    for i, omega in enumerate(2 * np.pi * f):
        phase = np.exp(1j * omega * ahead / speed)
        X = np.linalg.solve(-omega**2 * lin.M + 1j * omega * lin.D + lin.K, B @ phase)
        out["ws"][i], out["fr"][i], out["z"][i] = L_ws @ X, L_fr @ X, Z_fr @ X
        out["Y"][i] = Y_q @ X + 1j * omega * (Y_v @ X) + Y_rail * phase
    return TrackResponse(speed, f, wheelsets, frames, out["ws"], out["fr"], out["Y"], out["z"], channel)


def rail_roll_slope(element, state, step: float = ROLL_STEP) -> np.ndarray:
    """∂f/∂Δφ (N/rad, N·m/rad; the element's generalised forces) of the rails' roll Δφ at the node's
    state (q, q̇), by central differences with ±``step`` rad (the forces are smooth in Δφ: truncation
    O(step²), rounding ~1e-10 of the entries)."""
    q, q_t = (list(x) for x in state)
    rail = element.rail
    try:
        forces = []
        for sign in (1.0, -1.0):
            element.rail = (rail[0], rail[1], rail[2] + sign * step)
            forces.append(np.asarray(element.generalized_forces(q, q_t)))
    finally:
        element.rail = rail
    return (forces[0] - forces[1]) / (2.0 * step)
