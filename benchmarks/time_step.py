"""Convergence of the time integration in its time step and Newton tolerance, and its speed.

    python benchmarks/time_step.py [--json]

Default vehicle (paper_vehicle, profiles), stability.numerics.nonlinear.Simulation at constant speed:

1. **Steady limit cycles** — on the curve (R 6000 m, cant 0.06 m, calm) at 468 km/h and on straight
   track at 505 km/h, each the cycle a flange start settles on (nonlinear.settled_cycle at 0.5 ms).
   From its state, 3 s at each (step, tolerance); over the last 2 s the frequency (interpolated upward
   crossings of wheelset 1's lateral shift through its mean) and the first-harmonic amplitude, against
   the 0.5 ms run at tolerance 1e-10.
2. **Flange transients** — from the nonlinear command's flange start (the leading wheelset pushed to
   1.05 × its flange onset at rest) on the curve at 468 km/h and straight at 505 km/h, 2 s at each
   uniform step, and at 2 ms with FLANGE_STEP near the flange (the default), against 0.125 ms, each
   run on its own samples: over the impact (the first IMPACT_S after the start) the largest |ΣY| of
   any wheelset, the largest excursion of any wheelset's lateral shift from the equilibrium, and the
   largest deviation of any wheelset's lateral shift from the reference's (interpolated to its
   samples), relative to that excursion; at the end (the last 0.5 s) the largest wheelset amplitude
   (half peak-to-peak). Over the whole 2 s the lateral shifts drift apart between any two steps (the
   impacts and the contact jumps make the transient sensitive), so pointwise agreement is asked only
   over the impact. The run with the flange step hands its watcher one sample per 2 ms (as the
   studies see it): its impact figures are those samples' (its trajectory is the uniform 0.25 ms
   run's while near the flange, tests/test_integration_invariants.py).
3. **The cycle a flange start settles on** (nonlinear.settled_cycle, what the nonlinear studies start
   their ramps and branches from) at 0.25 ms and at the default 2 ms (FLANGE_STEP near the flange):
   from each settled state SETTLED_FOLLOW_S at 0.5 ms, frequency and first-harmonic amplitude over
   its last 2 s as in 1 — whether the attractor depends on the step of the transient that led to it —
   and the amplitude settled_cycle returned against the attractor's (half peak-to-peak over the last
   1 s): how far from the attractor its criterion of a steady cycle stops.

Prints a table per case (deviation %, wall time per simulated second) and, with --json, the rows.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import platform
import time

import exudyn as exu
import numpy as np
from tqdm import tqdm

from stability.numerics import nonlinear as nl
from stability.numerics.equilibrium import KMH, solve_equilibrium
from stability.studies.cases import resolve_case
from vehicle.builder import build

CASES = {"curve": ({"model": "paper_vehicle", "radius": 6000.0, "cant": 0.06}, 468.0),
         "straight": ({"model": "paper_vehicle", "radius": math.inf}, 505.0)}
CYCLE_RUNS = [(5e-4, 1e-10), (1e-3, nl.TOLERANCE), (2e-3, 1e-8), (2e-3, nl.TOLERANCE), (2e-3, 1e-3),
              (2.5e-3, nl.TOLERANCE), (3e-3, nl.TOLERANCE)]
TRANSIENT_RUNS = [(1.25e-4, None), (2.5e-4, None), (5e-4, None), (1e-3, None), (2e-3, None), (2e-3, nl.FLANGE_STEP)]
IMPACT_S = 0.3           # s: the flange impact of a flange start
SETTLED_FOLLOW_S = 6.0   # s: the run at 0.5 ms from a settled state, whose last 2 s give its attractor


def run(built, U_y, state, speed, step, tolerance, duration, flange_step=None):
    """(t, y (steps, wheelsets), ΣY (steps, wheelsets), wall seconds, ok) of a constant-speed run at a
    uniform ``step`` (or at flange_step near the flange)."""
    sim = nl.Simulation(built, U_y, step, tqdm(disable=True), tolerance=tolerance, flange_step=flange_step)
    t, y, sum_y = [], [], []

    def watch(sample, _):
        t.append(sample["t"])
        y.append(sample["y"])
        sum_y.append(sample["sum_y"])
        return True

    start = time.perf_counter()
    ok = sim.run(state, lambda _: speed, duration, watch)
    return np.array(t), np.array(y), np.array(sum_y), time.perf_counter() - start, ok


def harmonic(t, y, span: float) -> tuple[float, float]:
    """(frequency Hz, first-harmonic amplitude m) of y over the last ``span`` s, on whole periods."""
    keep = t >= t[-1] - span
    t, y = t[keep], y[keep] - y[keep].mean()
    up = np.flatnonzero((y[:-1] < 0) & (y[1:] >= 0))
    crossing = t[up] - y[up] * (t[up + 1] - t[up]) / (y[up + 1] - y[up])
    period = (crossing[-1] - crossing[0]) / (len(crossing) - 1)
    inside = (t >= crossing[0]) & (t < crossing[-1])
    return 1.0 / period, 2 * abs(np.mean(y[inside] * np.exp(-2j * math.pi * t[inside] / period)))


def study(name: str) -> list[dict]:
    case, speed_kmh = CASES[name]
    r = resolve_case(case)
    built = build(r.model.spec, r.track)
    speed = speed_kmh / KMH
    solve_equilibrium(built, speed, r.U_y)
    q0 = np.array(built.mbs.systemData.GetODE2Coordinates(exu.ConfigurationType.Initial))
    y0 = np.array(nl.Simulation(built, r.U_y, nl.STEP, tqdm(disable=True)).lateral(q0))
    rows = []
    cycle = nl.settled_cycle(built, r.U_y, speed, step=5e-4)
    reference = None
    for step, tolerance in CYCLE_RUNS:
        t, y, _, wall, ok = run(built, r.U_y, cycle.state, speed, step, tolerance, 3.0)
        f, a = harmonic(t, y[:, 0], 2.0) if ok else (math.nan, math.nan)
        reference = reference or (f, a)
        rows.append({"case": name, "what": "steady cycle", "step_ms": step * 1e3, "tolerance": tolerance, "ok": ok,
                     "frequency_hz": f, "amplitude_mm": a * 1e3, "frequency_change_pct": 100 * (f / reference[0] - 1),
                     "amplitude_change_pct": 100 * (a / reference[1] - 1), "wall_per_simulated_s": wall / 3.0})
    start = nl._start_state(nl.Simulation(built, r.U_y, nl.STEP, tqdm(disable=True)), q0)
    base = None
    for step, flange_step in TRANSIENT_RUNS:
        t, y, sum_y, wall, ok = run(built, r.U_y, start, speed, step, nl.TOLERANCE, 2.0, flange_step)
        impact = (t > 0.0) & (t < IMPACT_S)            # after the start (the push's own contact force)
        figures = {"sum_y_kN": np.abs(sum_y[impact]).max() / 1e3, "excursion_mm": np.abs(y[impact] - y0).max() * 1e3,
                   "end_amplitude_mm": np.ptp(y[t >= t[-1] - 0.5], axis=0).max() / 2e-3} if ok else {}
        if base is None:
            base = (t[impact], y[impact], figures)
        deviation = max(np.abs(np.interp(base[0], t, y[:, k]) - base[1][:, k]).max() for k in range(y.shape[1]))
        rows.append({"case": name, "what": "flange transient" + (f" (near the flange {flange_step * 1e3:g} ms)"
                                                                 if flange_step else ""),
                     "step_ms": step * 1e3, "tolerance": nl.TOLERANCE,
                     "ok": ok, **figures, **{f"{k}_change_pct": 100 * (v / base[2][k] - 1) for k, v in figures.items()},
                     "impact_deviation_pct": 100 * deviation / (base[2]["excursion_mm"] / 1e3) if ok else math.nan,
                     "wall_per_simulated_s": wall / 2.0})
    settled = {}
    for step in (2.5e-4, nl.STEP):
        found = nl.settled_cycle(built, r.U_y, speed, step=step)
        t, y, _, _, ok = run(built, r.U_y, found.state, speed, 5e-4, 1e-10, SETTLED_FOLLOW_S)
        settled[step] = harmonic(t, y[:, 0], 2.0)
        f, a = settled[step]
        f0, a0 = settled[2.5e-4]
        rows.append({"case": name, "what": "settled cycle" + ("" if step == 2.5e-4 else
                                                              f" (near the flange {nl.FLANGE_STEP * 1e3:g} ms)"),
                     "step_ms": step * 1e3, "tolerance": nl.TOLERANCE, "ok": ok,
                     "frequency_hz": f, "amplitude_mm": a * 1e3, "frequency_change_pct": 100 * (f / f0 - 1),
                     "amplitude_change_pct": 100 * (a / a0 - 1), "settled_amplitude_mm": found.amplitude * 1e3,
                     "attractor_amplitude_mm": np.ptp(y[t >= t[-1] - 1.0], axis=0).max() / 2e-3,
                     "wall_per_simulated_s": math.nan})
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    rows = [row for name in CASES for row in study(name)]
    if args.json:
        print(json.dumps(rows, indent=1))
        return
    print(f"Machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}\n")
    print("| case | what | step (ms) | tolerance | change (%) | wall s per simulated s |\n|---|---|---|---|---|---|")
    for r in rows:
        if r["what"].startswith(("steady cycle", "settled cycle")):
            change = f"frequency {r['frequency_change_pct']:+.4f}, amplitude {r['amplitude_change_pct']:+.4f}"
            if "settled_amplitude_mm" in r:
                change += (f"; settled at {r['settled_amplitude_mm']:.4f} mm, attractor "
                           f"{r['attractor_amplitude_mm']:.4f} mm")
        else:
            change = (f"impact: ΣY {r['sum_y_kN']:.1f} kN ({r['sum_y_kN_change_pct']:+.2f}), excursion "
                      f"{r['excursion_mm']:.3f} mm ({r['excursion_mm_change_pct']:+.2f}), deviation "
                      f"{r['impact_deviation_pct']:.2f}; end amplitude {r['end_amplitude_mm']:.3f} mm "
                      f"({r['end_amplitude_mm_change_pct']:+.2f})")
        print(f"| {r['case']} | {r['what']} | {r['step_ms']:g} | {r['tolerance']:g} | {change} | "
              f"{r['wall_per_simulated_s']:.3f} |")

if __name__ == "__main__":
    main()
