"""Benchmark of the performance targets, as medians, each with its floor and the ratio to it.

    python benchmarks/bench.py [--repeat 5] [--reproduce quick|full|both|none] [--jobs 2] [--only NAME,...] [--json]

Targets (default vehicle in its default (local) linearization, R 6000 m, cant 0.06 m, wind outer 10.7 m/s, scan
150–600 km/h): one critical speed in-process; the same as a process (`railhunt critical-speed … --json`,
contact-table cache filled by a first run); the amplitude curve at 7 amplitudes in-process; `railhunt
reproduce --quick --jobs 2`; the time integration of the vehicle on profiles on its limit cycle on the
curve at the default step (2 ms; ≥ 10 simulated s per wall s) and at 1 ms (≥ 5); a sweep on 2 workers
(parallel efficiency); one default nonlinear critical speed by time integration (≤ 10 s, straight
track, where the vehicle has a limit cycle); 2 km of ORE B176 low at 300 km/h (≤ 10 s); a 20-orbit branch of periodic solutions from the
Hopf point, straight track (≤ 120 s) and on the curve (≤ 300 s); a GIF of the hunting mode, 60 frames
at 400×300 px (≤ 10 s, the mode computed once beforehand). Prints a Markdown table with the machine.
"""
from __future__ import annotations

import argparse
import cProfile
import json
import os
import platform
import pstats
import statistics
import subprocess
import sys
import tempfile
import time


from stability.numerics import equilibrium, linear
from stability.studies.amplitude import amplitude_curve
from stability.studies.cases import critical_speed_case, run_case
from stability.numerics.equilibrium import KMH
from stability.studies.reproduce import reproduce
from stability.studies.study import run_study

CASE = {"model": "paper_vehicle", "radius": 6000.0, "cant": 0.06, "wind": "outer",
        "v_min_kmh": 150.0, "v_max_kmh": 600.0, "step_kmh": 20.0}
CLI = ["critical-speed", "paper_vehicle", "--radius", "6000", "--cant", "0.06", "--wind", "outer", "--v-min", "150",
       "--json"]
TARGETS = {"critical speed": 0.15, "process": 1.5, "amplitude curve": 1.5, "reproduce quick": 20.0,
           "time integration": 10.0, "time integration 1 ms": 5.0, "parallel efficiency": 0.85, "nonlinear": 10.0,
           "reproduce full": 30.0, "track run": 10.0,
           "limit cycles straight": 120.0, "limit cycles curve": 300.0, "animate gif": 10.0}


def median_time(func, repeat: int) -> tuple[float, object]:
    times, value = [], None
    for _ in range(repeat):
        start = time.perf_counter()
        value = func()
        times.append(time.perf_counter() - start)
    return statistics.median(times), value


def eigen_floor(points: int) -> float:
    """``points`` eigenvalue solves of the vehicle's linear system as the search does them (s)."""
    run = run_case({**CASE, "v_max_kmh": 160.0})
    lin = linear.linearize(run.built)
    t, _ = median_time(lambda: linear.eigen(lin), 20)
    return points * t


def critical_speed_in_process(repeat: int) -> dict:
    run_case(CASE)   # warm-up: contact tables built or read from the cache
    t, run = median_time(lambda: run_case(CASE), repeat)
    n = len(run.result.scan)
    floor = eigen_floor(n)
    return {"name": "critical speed", "what": f"one critical speed, in-process ({n} speeds examined; "
            f"V_cr {run.result.critical_speed * KMH:.2f} km/h)", "median": t, "floor": floor,
            "floor_what": f"{n} eigenvalue solves"}


def critical_speed_process(repeat: int) -> dict:
    command = [sys.executable, "-m", "stability.app.cli", *CLI]
    subprocess.run(command, check=True, capture_output=True)   # fills the disk cache
    t, _ = median_time(lambda: subprocess.run(command, check=True, capture_output=True), repeat)
    floor, _ = median_time(lambda: subprocess.run([sys.executable, "-c", "import exudyn, scipy.interpolate"],
                                                  check=True), repeat)
    return {"name": "process", "what": "one critical speed as a process (`railhunt critical-speed … --json`, cache filled)",
            "median": t, "floor": floor, "floor_what": "python start + import exudyn, scipy.interpolate"}


def amplitude(repeat: int) -> dict:
    case = {k: v for k, v in CASE.items()}
    t, curve = median_time(lambda: amplitude_curve(case, progress=False), max(1, repeat // 2))
    single, _ = median_time(lambda: run_case(CASE), 3)
    return {"name": "amplitude curve", "what": f"amplitude curve at {len(curve.rows)} amplitudes, in-process",
            "median": t, "floor": len(curve.rows) * single, "floor_what": f"{len(curve.rows)} × one critical speed"}


def reproduce_quick(jobs: int, repeat: int, quick: bool = True) -> dict:
    def once():
        with tempfile.TemporaryDirectory() as out:
            reproduce(out, quick=quick, jobs=jobs, progress=False)
    t, _ = median_time(once, repeat)
    name = "reproduce quick" if quick else "reproduce full"
    return {"name": name, "what": f"`railhunt reproduce{' --quick' if quick else ''} --jobs {jobs}`", "median": t,
            "floor": None, "floor_what": ""}


def time_integration(repeat: int, step: float, seconds: float = 4.0) -> dict:
    """The project's time integration (stability.numerics.nonlinear.Simulation, its pre-step records
    included) on the curve (R 6000 m, cant 0.06 m, calm) with the profiles, at 468 km/h on the steady
    limit cycle (0.19 mm) that a flange start settles on, ``seconds`` simulated per run at ``step``;
    the rate in simulated s per wall s, with where the time goes per step."""
    from tqdm import tqdm

    from stability.numerics import nonlinear as nl
    from stability.studies.cases import resolve_case
    from vehicle.builder import build

    r = resolve_case({"model": "paper_vehicle", "radius": 6000.0, "cant": 0.06})
    built = build(r.model.spec, r.track)
    speed = 468 / KMH
    cycle = nl.settled_cycle(built, r.U_y, speed, step=step)
    equilibrium.solve_equilibrium(built, speed, r.U_y)
    calls = {"rhs": 0}
    wheelsets = built.wheel_rail_set
    counted = wheelsets.exudyn_forces

    def once():
        sim = nl.Simulation(built, r.U_y, step, tqdm(disable=True))
        assert sim.run(cycle.state, lambda t: speed, seconds, lambda sample, state: True)

    t, _ = median_time(once, repeat)
    wheelsets.exudyn_forces = lambda q, q_t: (calls.__setitem__("rhs", calls["rhs"] + 1), counted(q, q_t))[1]
    try:
        once()
    finally:
        del wheelsets.exudyn_forces
    steps = round(seconds / step)
    name = "time integration" if step == nl.STEP else f"time integration {step * 1e3:g} ms"
    return {"name": name, "what": f"time integration, profiles, curve, limit cycle at 468 km/h, {step * 1e3:g} ms "
            f"steps, Newton tolerance {nl.TOLERANCE:g} ({1e6 * t / steps:.0f} µs per step, "
            f"{calls['rhs'] / steps:.2f} right-hand sides per step; {t:.3f} s for {seconds:g} simulated s)",
            "median": seconds / t, "unit": "simulated s per wall s", "floor": None, "floor_what": ""}


def track_run_2km() -> dict:
    """2 km of ORE B176 low track (seed 0) at 300 km/h on straight track (24 simulated s; the default
    step, 20 steps a 3 m wave: 1 ms), from the build to the last step."""
    from stability.numerics.track_run import track_run
    from stability.studies.cases import resolve_case
    from vehicle.builder import build
    from vehicle.irregularity import parse_track

    def once():
        r = resolve_case({"model": "paper_vehicle", "radius": float("inf")})
        built = build(r.model.spec, r.track)
        return track_run(built, r.U_y, parse_track("ore-low", 2100.0, seed=0), 300 / KMH, 2000.0)

    t, run = median_time(once, 1)
    return {"name": "track run", "what": f"2 km of ORE B176 low at 300 km/h, straight ({run.t[-1] + run.time_step:.1f} "
            f"simulated s at {run.time_step * 1e3:g} ms, {run.status}; simulated s per wall s: "
            f"{(run.t[-1] + run.time_step) / t:.2f})", "median": t, "floor": None, "floor_what": ""}


def nonlinear() -> dict:
    """One default nonlinear critical speed (limit cycle, two ramps, confirmations) of the vehicle on
    straight track, where it has a limit cycle, from 1.15 × its local linear critical speed."""
    from stability.numerics.nonlinear import nonlinear_critical_speed
    from vehicle.builder import build
    from stability.studies.cases import resolve_case, run_case

    r = resolve_case({"model": "paper_vehicle"})
    built = build(r.model.spec, r.track)
    local = run_case({"model": "paper_vehicle", "contact_linearization": "local"}).result.critical_speed
    t, result = median_time(lambda: nonlinear_critical_speed(built, 0.0, 1.15 * local), 1)
    return {"name": "nonlinear", "what": f"nonlinear critical speed, straight track, default settings "
            f"({result.simulated_s:.0f} simulated s; simulated s per wall s: {result.simulated_s / t:.2f}; "
            f"V_nl {result.speed * KMH:.1f} km/h, {result.status})", "median": t, "floor": None, "floor_what": ""}


def limit_cycle_branch(curve: bool, orbits: int = 20) -> dict:
    """Branches of at most ``orbits`` periodic orbits, 100 steps per period, with where the time goes
    (the vehicle's right-hand sides and Jacobians, timed by wrapping them). Straight track: the branch
    from the Hopf point. The curve (R 6000 m, cant 0.06 m, calm) has no smooth Hopf point: the whole
    pipeline of `railhunt limit-cycles` (scans, time-integration starts, every branch), per orbit."""
    from stability.numerics.vehicle_system import VehicleSystem
    from stability.studies.cases import resolve_case
    from vehicle.builder import build

    case = {"model": "paper_vehicle", "contact_linearization": "local"}
    if curve:
        case.update(radius=6000.0, cant=0.06)
    r = resolve_case(case)
    built = build(r.model.spec, r.track)
    spent = {"rhs": [0, 0.0], "jacobian": [0, 0.0]}
    originals = {name: getattr(VehicleSystem, name) for name in spent}
    for name, inner in originals.items():

        def timed(self, x, V, inner=inner, name=name):
            t0 = time.perf_counter()
            out = inner(self, x, V)
            spent[name][0] += 1
            spent[name][1] += time.perf_counter() - t0
            return out
        setattr(VehicleSystem, name, timed)
    try:
        t, count, what = _timed_branches(built, r.U_y, curve, orbits)
    finally:
        for name, inner in originals.items():       # the next benchmark times the plain methods
            setattr(VehicleSystem, name, inner)
    where = ", ".join(f"{n} {c} calls {s:.1f} s ({1e6 * s / max(c, 1):.0f} µs each)" for n, (c, s) in spent.items())
    return {"name": f"limit cycles {'curve' if curve else 'straight'}",
            "what": f"{what}: {t / max(count, 1):.2f} s per orbit ({where}; the rest: time integration, LU "
                    "solves, eigenvalues, Python)", "median": t, "floor": None, "floor_what": ""}


def _timed_branches(built, U_y: float, curve: bool, orbits: int) -> tuple[float, int, str]:
    """(seconds, orbits computed, what) of limit_cycle_branch's computation."""
    from stability.numerics import limit_cycles as lc
    from stability.numerics.vehicle_system import VehicleSystem

    t0 = time.perf_counter()
    if curve:
        result = lc.operating_point_cycles(built, U_y, (300.0, 600.0, 5.0), max_points=orbits)
        count, what = len(result.rows), (f"the curve's whole pipeline (R 6000 m, cant 0.06 m, calm: {len(result.branches)} "
                                         f"branches of ≤ {orbits} orbits, {len(result.rows)} orbits, time-integration "
                                         "starts included)")
    else:
        crossings, _ = lc.hopf_estimates(built, U_y, 300.0, 600.0, 10.0)
        system = VehicleSystem(built, U_y)
        hopf = lc.hopf_points(system, crossings)[0]
        branch = lc.hopf_branch(system, hopf, lc.default_options((300, 600), max_points=orbits))
        count, what = len(branch.orbits), f"{len(branch.orbits)}-orbit branch from the Hopf point {hopf.speed * KMH:.1f} km/h"
    return time.perf_counter() - t0, count, what


def parallel(jobs: int, repeat: int) -> dict:
    """Serial and parallel wall times of a 6-case sweep, medians of ``repeat`` runs each (on a shared
    2-core machine one run of either moves by ±15 %)."""
    cases = [{**CASE, "radius": r, "wind": w} for r in (5000.0, 7000.0, 9000.0) for w in ("none", "outer")]
    serial, _ = median_time(lambda: run_study(critical_speed_case, cases, jobs=1, progress=False), repeat)
    par, _ = median_time(lambda: run_study(critical_speed_case, cases, jobs=jobs, progress=False), repeat)
    return {"name": "parallel efficiency", "what": f"sweep of {len(cases)} cases on {jobs} workers "
            f"(serial {serial:.2f} s, parallel {par:.2f} s)", "median": serial / (jobs * par), "unit": "efficiency",
            "floor": None, "floor_what": ""}


def animate_gif(repeat: int) -> dict:
    """Drawing and writing the GIF of the hunting mode at the critical speed (60 frames, 400×300 px);
    the floor: drawing the frames without writing them."""
    from stability.animation import Animator, write_animation
    from stability.numerics.modes import paper_mode
    from stability.numerics.motion import mode_motion

    run = run_case(CASE)
    motion = mode_motion(run.built, run.result.point, paper_mode(run.result.point, run.built.paper_dofs), 60)

    def draw_only():
        from matplotlib.backends.backend_agg import FigureCanvasAgg

        anim = Animator(motion, 50.0, (400, 300))
        canvas = FigureCanvasAgg(anim.fig)
        for k in range(len(motion.time)):
            anim.draw(k)
            canvas.draw()

    with tempfile.TemporaryDirectory() as d:
        t, _ = median_time(lambda: write_animation(motion, os.path.join(d, "a.gif"), factor=50.0, size=(400, 300)),
                           repeat)
    floor, _ = median_time(draw_only, repeat)
    return {"name": "animate gif", "what": "GIF of the hunting mode, 60 frames at 400×300 px (matplotlib, Pillow)",
            "median": t, "floor": floor, "floor_what": "drawing the 60 frames"}


def shares() -> dict[str, float]:
    """Fraction of a critical-speed case's time in equilibrium, linearization and eigen solve (cProfile)."""
    profile = cProfile.Profile()
    profile.enable()
    run_case(CASE)
    profile.disable()
    stats = pstats.Stats(profile)
    total = stats.total_tt
    cumulative = {f"{func[0]}:{func[2]}": row[3] for func, row in stats.stats.items()}

    def of(module, name):
        return sum(t for key, t in cumulative.items() if key.endswith(f"{module.__name__.replace('.', '/')}.py:{name}"))

    return {"equilibrium (static solver)": of(equilibrium, "continue_to") / total,
            "linearization (ComputeLinearizedSystem, contact gains)": of(linear, "linearize") / total,
            "eigen solve": of(linear, "eigen") / total}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--reproduce", choices=("quick", "full", "both", "none"), default="quick")
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--only", default="", help="comma-separated target names (default: all)")
    parser.add_argument("--json", action="store_true", help="print the targets as JSON (median, floor, unit)")
    args = parser.parse_args()
    machine = f"{platform.machine()}, {os.cpu_count()} cores, {platform.python_implementation()} {platform.python_version()}"
    only = set(filter(None, args.only.split(",")))
    plan = [("critical speed", lambda: critical_speed_in_process(args.repeat)),
            ("process", lambda: critical_speed_process(args.repeat)),
            ("amplitude curve", lambda: amplitude(args.repeat)),
            ("time integration", lambda: time_integration(args.repeat, 2e-3)),
            ("time integration 1 ms", lambda: time_integration(args.repeat, 1e-3)),
            ("parallel efficiency", lambda: parallel(args.jobs, args.repeat)),
            ("nonlinear", nonlinear),
            ("track run", track_run_2km),
            ("limit cycles straight", lambda: limit_cycle_branch(False)),
            ("limit cycles curve", lambda: limit_cycle_branch(True)),
            ("animate gif", lambda: animate_gif(args.repeat))]
    if args.reproduce in ("quick", "both"):
        plan.append(("reproduce quick", lambda: reproduce_quick(args.jobs, 1)))
    if args.reproduce in ("full", "both"):
        plan.append(("reproduce full", lambda: reproduce_quick(args.jobs, 1, quick=False)))
    rows = [f() for name, f in plan if not only or name in only]
    for r in rows:
        r.setdefault("unit", "s")
    if args.json:
        print(json.dumps({"machine": machine, "targets": [
            {"name": r["name"], "median": r["median"], "floor": r["floor"], "unit": r["unit"],
             "target": TARGETS.get(r["name"]), "what": r["what"]} for r in rows]}, indent=1))
        return
    print(f"Machine: {machine}\n")
    print("| task | median | floor | ratio | target |\n|---|---|---|---|---|")
    for r in rows:
        target, rate = TARGETS.get(r["name"]), r["unit"] != "s"
        if target is None:
            verdict = "—"
        elif rate:
            verdict = f"≥ {target} ({'met' if r['median'] >= target else 'not met'})"
        else:
            verdict = f"≤ {target} s ({'met' if r['median'] <= target else 'not met'})"
        floor = "—" if r["floor"] is None else f"{r['floor']:.3f} s ({r['floor_what']})"
        ratio = "—" if r["floor"] is None else f"{r['median'] / r['floor']:.1f}×"
        print(f"| {r['what']} | {r['median']:.3f} {'s' if not rate else r['unit']} | {floor} | {ratio} | {verdict} |")
    if not only or "critical speed" in only:
        print("\n| share of one critical speed (cProfile) | |\n|---|---|")
        for name, value in shares().items():
            print(f"| {name} | {100 * value:.0f} % |")


if __name__ == "__main__":
    main()
