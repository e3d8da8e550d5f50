"""A constant-speed run on irregular track (``railhunt track-run``): from the perfect-track equilibrium
at the speed, the vehicle runs ``length`` m over a track irregularity (vehicle.irregularity; the
rails move under each wheelset at its own distance, stability.numerics.nonlinear.Simulation) and the
time histories are recorded at every step: per wheelset the lateral shift relative to the track
and on the design track, the track's alignment under it, ΣY, Y/Q of both wheels and flange contact,
the lateral acceleration of each bogie frame's centre, and per moving body its lateral and yaw
coordinate (what an animation of the run draws, stability.numerics.motion.run_motion). At t = 0
the rearmost wheelset stands at the track's start; the irregularity is faded in
(Irregularity.faded_in) over RUN_IN m ahead of the leading wheelset, so the run starts without a jolt.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
from tqdm import tqdm

from stability.numerics.equilibrium import KMH, in_flange, solve_equilibrium
from stability.numerics.nonlinear import FLANGE_STEP, STEP, Simulation, _failure

__all__ = ["TrackRun", "track_run", "track_step", "RUN_IN", "STEPS_PER_WAVE"]

RUN_IN = 50.0    # m over which the irregularity is faded in ahead of the leading wheelset
STEPS_PER_WAVE = 16   # time steps at least in the period of the track's shortest wavelength (track_step)


@dataclass
class TrackRun:
    """Time histories of a run (SI; rows: steps, columns: wheelsets or frames): t (s), s (m, the
    rearmost wheelset's distance), y (lateral shift relative to the rails under the wheelset),
    y_track (on the design track), alignment (of the rails under it), sum_y (N), y_over_q (left,
    right), flange (bool), frame_acc (m/s²); bodies (the moving bodies with a lateral coordinate), lateral
    and yaw: their node's y coordinate (m) and yaw (rad), the free coordinates '<body>.y' and
    '<body>.yaw' (0 where a body has no yaw). status: 'ok', 'left_table' or 'integration_failed'."""

    status: str
    message: str
    track: str
    speed: float
    length: float
    time_step: float
    wheelsets: list[str]
    frames: list[str]
    t: np.ndarray
    s: np.ndarray
    y: np.ndarray
    y_track: np.ndarray
    alignment: np.ndarray
    sum_y: np.ndarray
    y_over_q: np.ndarray
    flange: np.ndarray
    frame_acc: np.ndarray
    bodies: list[str]
    lateral: np.ndarray
    yaw: np.ndarray
    elapsed_s: float

    def to_dict(self) -> dict:
        """The summary: per wheelset the largest |y|, |ΣY| and Y/Q and the share of steps in flange
        contact, per frame the largest |ÿ| (mm, kN, m/s²)."""
        steps = len(self.t)
        wheelsets = {}
        for k, name in enumerate(self.wheelsets):
            wheelsets[name] = {"max_y_mm": 1e3 * float(np.max(np.abs(self.y[:, k]))) if steps else None,
                               "max_sum_y_kN": float(np.max(np.abs(self.sum_y[:, k]))) / 1e3 if steps else None,
                               "max_y_over_q": float(np.max(self.y_over_q[:, k])) if steps else None,
                               "flange_share": float(np.mean(self.flange[:, k])) if steps else None}
        frames = {name: {"max_acc_ms2": float(np.max(np.abs(self.frame_acc[:, k]))) if steps else None}
                  for k, name in enumerate(self.frames)}
        return {"status": self.status, "message": self.message, "track": self.track, "speed_kmh": self.speed * KMH,
                "length_m": self.length, "time_step_s": self.time_step, "steps": steps, "wheelsets": wheelsets,
                "frames": frames, "simulated_s": float(self.t[-1]) + self.time_step if steps else 0.0,
                "elapsed_s": self.elapsed_s}

    def rows(self) -> list[dict]:
        """One CSV row per step (s, m, mm, kN, m/s², mrad)."""
        out = []
        for i in range(len(self.t)):
            row = {"t_s": self.t[i], "s_m": self.s[i]}
            for k, name in enumerate(self.wheelsets):
                row[f"{name}_y_mm"] = 1e3 * self.y[i, k]
                row[f"{name}_y_track_mm"] = 1e3 * self.y_track[i, k]
                row[f"{name}_alignment_mm"] = 1e3 * self.alignment[i, k]
                row[f"{name}_sum_y_kN"] = self.sum_y[i, k] / 1e3
                row[f"{name}_y_over_q_left"], row[f"{name}_y_over_q_right"] = self.y_over_q[i, k]
                row[f"{name}_flange"] = int(self.flange[i, k])
            for k, name in enumerate(self.frames):
                row[f"{name}_acc_ms2"] = self.frame_acc[i, k]
            for k, name in enumerate(self.bodies):
                row[f"{name}_lateral_mm"] = 1e3 * self.lateral[i, k]
                row[f"{name}_yaw_mrad"] = 1e3 * self.yaw[i, k]
            out.append(row)
        return out


def track_step(track, speed: float) -> float:
    """The time step (s) of a run over ``track`` at ``speed`` (m/s): the largest of STEP, STEP/2, …
    (down to nonlinear.FLANGE_STEP) with at least STEPS_PER_WAVE steps in the period of the track's
    shortest wavelength at that speed (Irregularity.resolved_wavelength): on ORE B176 low (3 m) 2 ms up
    to 337 km/h. There the ΣY rms of a 2 ms run agrees with 1 ms within 0.4 % at 300 km/h (18 steps a
    wave) but is 4 % off at 450 km/h (12 steps) and 16 % at 520 km/h (10), where 1 ms is within 3 % of
    0.5 ms."""
    step = STEP
    while step > FLANGE_STEP and step * STEPS_PER_WAVE * speed > track.resolved_wavelength:
        step /= 2
    return step


def track_run(built, U_y: float, track, speed: float, length: float, *, step: float | None = None,
              progress: bool = False) -> TrackRun:
    """Run ``built`` at ``speed`` (m/s) and lateral air velocity U_y (m/s) over ``length`` m of ``track``
    (a vehicle.irregularity.Irregularity, at least ``length`` + the vehicle's wheelbase span long; faded
    in over RUN_IN m ahead of the leading wheelset) at time step ``step`` (s; default track_step), from
    its perfect-track equilibrium at that speed, which the system keeps."""
    step = track_step(track, speed) if step is None else step
    if not (math.isfinite(length) and length > 0):
        raise ValueError(f"length = {length!r} m: must be a finite number > 0")
    started = time.perf_counter()
    duration = length / speed
    with tqdm(total=duration, desc="track-run", unit="s", disable=not progress,
              bar_format="{l_bar}{bar}| {n:.1f}/{total:.1f} simulated s [{elapsed}<{remaining}]") as bar:
        sim = Simulation(built, U_y, step, bar)
        span = float(sim.ahead.max())
        if track.length < length + span:
            raise ValueError(f"track {track.name}: {track.length:g} m long; {length:g} m of running with "
                             f"{span:g} m between the outer wheelsets needs {length + span:g} m")
        sim.track = track = track.faded_in(span, RUN_IN)
        solve_equilibrium(built, speed, U_y)
        samples, poses = [], []
        labels, ode2 = built.labels(), built.ode2_indices()
        bodies = [b.name for b in built.spec.moving_bodies if f"{b.name}.y" in labels]
        pose = [[ode2[labels.index(f"{name}.{c}")] if f"{name}.{c}" in labels else None for name in bodies]
                for c in ("y", "yaw")]

        def record(sample, state):
            samples.append(sample)
            q = state()[0]
            poses.append([[0.0 if i is None else q[i] for i in row] for row in pose])
            return True

        ok = sim.run(sim.state(), lambda t: speed, duration, record)   # which restores the equilibrium
    failed = _failure(sim, ok)
    status, _, message = failed if failed else ("ok", None, f"{length:g} m at {speed * KMH:.1f} km/h on {track.name}")
    n, n_ws = len(samples), len(sim.wheelsets)
    frames = [name for name in built.nodes if built.spec.body(name).kind == "frame"]

    def column(key, width):
        return np.array([s[key] for s in samples], dtype=float).reshape(n, width)

    y, rail_y = column("y", n_ws), column("rail_y", n_ws)
    flange = np.array([[in_flange(v, sim.onset) for v in row] for row in y], dtype=bool).reshape(n, n_ws)
    lateral, yaw = np.array(poses, dtype=float).reshape(n, 2, len(bodies)).transpose(1, 0, 2)
    return TrackRun(status, message, track.name, speed, length, step, sim.wheelsets, frames, column("t", 1)[:, 0],
                    column("s", 1)[:, 0], y, y + rail_y, rail_y, column("sum_y", n_ws),
                    column("y_over_q", 2 * n_ws).reshape(n, n_ws, 2), flange, column("frame_acc", len(frames)),
                    bodies, lateral, yaw, time.perf_counter() - started)
