"""``railhunt nonlinear``: the nonlinear critical speed by time integration — a limit cycle, a slow
speed ramp down, the bifurcation diagram and the EN 14363 quantities (stability.numerics.nonlinear)."""
from __future__ import annotations

import csv

from stability.numerics.equilibrium import KMH

from .options import (CLI_NAMES, SPEED_KMH, add_model_arguments, add_scan_arguments, case_of, number,
                      operating_title, write_json)
from .result import CommandResult

__all__ = ["NAME", "HELP", "add_arguments", "run", "text_lines", "linear_speeds", "ramp_start",
           "quasi_linear_curves", "bifurcation_figure"]

MIN_TIME_STEP = 2.5e-4   # s: a default straight run (66 simulated s) took 50 s at this step (2 cores, under load)
NAME = "nonlinear"
HELP = "nonlinear critical speed: start on a limit cycle, ramp the speed down until it dies (time integration)"


def add_arguments(parser) -> None:
    from stability.studies.amplitude import DEFAULT_AMPLITUDES_MM, METHODS
    from stability.numerics.nonlinear import START_FACTOR, STEP, THRESHOLD

    add_model_arguments(parser)
    add_scan_arguments(parser)
    parser.add_argument("--v-start", type=SPEED_KMH, default=None, metavar="KMH",
                        help=f"speed of the starting limit cycle, km/h (default {START_FACTOR:g} × the larger of the "
                             "local and describing linear critical speeds of the --v-min … --v-max scan, below the "
                             "equilibrium limit)")
    parser.add_argument("--v-end", type=SPEED_KMH, default=None, metavar="KMH",
                        help="lowest speed of the ramp, km/h (default half of --v-start)")
    parser.add_argument("--ramp", type=number("km/h per s", 0.0, 1000.0, lo_open=True), default=None,
                        metavar="KMH_PER_S",
                        help="speed ramp rate, km/h per s (default: at most 0.5 %% of the speed per hunting period)")
    parser.add_argument("--time-step", type=number("s", MIN_TIME_STEP, 5e-3), default=STEP, metavar="S",
                        help=f"time step, s, {MIN_TIME_STEP:g} … 5e-3 (default {STEP:g}; the run time grows nearly as "
                             f"1/step: about 10 s at 2 ms on straight track, about a minute at {MIN_TIME_STEP:g} s)")
    parser.add_argument("--threshold", type=number("mm", 0.0, 10.0, lo_open=True), default=THRESHOLD * 1e3,
                        metavar="MM", help="amplitude below which the limit cycle has died, mm "
                                           f"(default {THRESHOLD * 1e3:g})")
    parser.add_argument("--amplitudes", default=",".join(f"{a:g}" for a in DEFAULT_AMPLITUDES_MM), metavar="MM,...",
                        help="amplitudes of the quasi-linear curve drawn with the ramp, mm "
                             "(default %(default)s; 'none' to skip it)")
    parser.add_argument("--amplitude-method", choices=(*METHODS, "both"), default="describing",
                        help="its method: describing (the describing function, about 1 s; default), harmonic "
                             "(harmonic balance per wheelset, about 40 s an amplitude on straight track) or both")
    parser.add_argument("--no-confirm", action="store_true", help="skip the constant-speed confirmation runs")
    parser.add_argument("--no-ramp-check", action="store_true",
                        help="one ramp only (default: a second one at half the rate checks the first)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def linear_speeds(case: dict) -> dict:
    """The local and describing critical-speed results (stability.studies.cases.critical_speed_case) of a case."""
    from stability.studies.cases import critical_speed_case

    return {mode: critical_speed_case({**case, "contact_linearization": mode}) for mode in ("local", "describing")}


def ramp_start(linear: dict) -> tuple[float, list[str]]:
    """The default v_start (km/h) of a ramp and its notes (stability.numerics.nonlinear.default_start) from
    the linear results (linear_speeds): their critical speeds and equilibrium limits ('stable' results'
    limit_kmh is only the scan's top)."""
    from stability.numerics.nonlinear import default_start

    return default_start([x["critical_speed_kmh"] for x in linear.values()],
                         [x["limit_kmh"] for x in linear.values() if x["status"] != "stable"])


def run(args) -> CommandResult:
    from stability.studies.amplitude import check_amplitudes
    from stability.studies.cases import resolve_case
    from stability.numerics.nonlinear import nonlinear_critical_speed
    from vehicle.builder import build

    from .amplitude import parse_amplitudes

    case = case_of(args)
    amplitudes = [] if args.amplitudes.strip() == "none" else parse_amplitudes(args.amplitudes)
    r = resolve_case(case, CLI_NAMES)
    model, track = r.model, r.track
    if amplitudes:
        try:
            check_amplitudes(amplitudes, float(model.parameters["contact_y_max"]) * 1e3)
        except ValueError as exc:
            raise ValueError(f"--{exc}") from None       # "--amplitudes: ... mm is outside ..."
    if args.v_start is not None and args.v_end is not None and not args.v_end < args.v_start:
        raise ValueError(f"--v-end {args.v_end:g} km/h: must be below --v-start {args.v_start:g} km/h")
    linear = linear_speeds(case)
    notes = []
    if args.v_start is None:
        v_start, notes = ramp_start(linear)
    else:
        v_start = args.v_start
        limits = [x["limit_kmh"] for x in linear.values() if x["limit_kmh"] is not None and x["status"] != "stable"]
        if limits and v_start > min(limits):
            raise ValueError(f"--v-start {v_start:g} km/h: above {min(limits):.1f} km/h, where the equilibrium on this "
                             "track ends (the limit cycle starts from the equilibrium); give --v-start ≤ "
                             f"{min(limits):.1f} km/h")
    if args.v_end is not None and not args.v_end < v_start:
        raise ValueError(f"--v-end {args.v_end:g} km/h: must be below the start speed {v_start:.1f} km/h")
    built = build(r.model.spec, r.track)
    result = nonlinear_critical_speed(
        built, r.U_y, v_start / KMH, v_end=None if args.v_end is None else args.v_end / KMH,
        ramp=None if args.ramp is None else args.ramp / KMH, step=args.time_step, threshold=args.threshold * 1e-3,
        confirm=not args.no_confirm, check_ramp=not args.no_ramp_check, progress=not args.no_progress)
    methods = None if args.amplitude_method == "both" else (args.amplitude_method,)
    curves = quasi_linear_curves(case, track.radius, amplitudes, methods)
    data = {**result.to_dict(), "warnings": notes + result.warnings,
            "linear": {m: {"status": x["status"], "critical_speed_kmh": x["critical_speed_kmh"],
                           "frequency_hz": x["frequency_hz"], "limit_kmh": x["limit_kmh"]} for m, x in linear.items()},
            "amplitude_curves": {m: c.to_dict() for m, c in curves.items()},
            "bifurcation": bifurcation(result, linear),
            "model": model.name, "operating_point": r.point.to_dict(), "parameters": model.parameters}
    files = write_json(args, "nonlinear.json", data)
    if args.out is not None:
        files += write_outputs(args.out, result, linear, curves, operating_title(model.name, r.point))
    return CommandResult(data, "\n".join(text_lines(data) + [f"wrote {f}" for f in files]), files,
                         exit_code=0 if result.status in ("found", "inconclusive", "unconfirmed", "no_limit_cycle",
                                                           "not_settled", "survives_to_v_end") else 1)


def bifurcation(result, linear: dict) -> dict | None:
    """The type of bifurcation (stability.numerics.nonlinear.bifurcation_type) and by how much the
    nonlinear speed differs from each linear one (%)."""
    from stability.numerics.nonlinear import bifurcation_type

    if result.speed is None:
        return None
    v = result.speed * KMH
    return {"type": bifurcation_type(v, linear["local"]["critical_speed_kmh"]),
            "reference": "local linear critical speed (the exact linearization of the model integrated)",
            "difference_pct": {m: None if x["critical_speed_kmh"] is None else 100 * (v / x["critical_speed_kmh"] - 1)
                               for m, x in linear.items()}}


def write_outputs(out, result, linear: dict, curves: dict, title: str) -> list:
    """nonlinear_ramp.csv, fig_bifurcation.png and fig_en14363.png in ``out``."""
    from matplotlib.figure import Figure

    from stability.plots import plot_en14363

    out.mkdir(parents=True, exist_ok=True)
    files = []
    rows = result.rows()
    if rows:
        path = out / "nonlinear_ramp.csv"
        with path.open("w", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=list(rows[0]))
            writer.writeheader()
            writer.writerows({k: "" if v is None else v for k, v in row.items()} for row in rows)
        files.append(path)
    files.append(bifurcation_figure(out, result, linear, curves, title))
    if result.ramp and result.limits.get("f0_hz"):
        fig = Figure(figsize=(7, 6.4), layout="constrained")
        top, bottom = fig.subplots(2, 1)
        speeds = [p.speed * KMH for p in result.ramp]
        n_ws, n_fr = len(result.ramp[0].sum_y_rms), len(result.ramp[0].frame_acc_rms)
        plot_en14363(speeds, {f"wheelset{k + 1}": [None if p.sum_y_rms[k] is None else p.sum_y_rms[k] / 1e3
                                                    for p in result.ramp] for k in range(n_ws)},
                     result.limits["sum_y_rms_N"] / 1e3, ax=top, ylabel="rms ΣY over 100 m (kN)")
        if n_fr and result.limits.get("frame_acc_rms_ms2"):
            plot_en14363(speeds, {f"frame{k + 1}": [p.frame_acc_rms[k] for p in result.ramp] for k in range(n_fr)},
                         result.limits["frame_acc_rms_ms2"], ax=bottom, ylabel="rms ÿ+ over 100 m (m/s²)")
        top.set_title(f"EN 14363 stability quantities along the ramp (f0 = {result.limits['f0_hz']:.2f} Hz ± 2 Hz)",
                      fontsize=9)
        fig.savefig(out / "fig_en14363.png", dpi=120)
        files.append(out / "fig_en14363.png")
    return files


def quasi_linear_curves(case: dict, radius: float, amplitudes: list[float], methods=None) -> dict:
    """method → AmplitudeCurve of ``case`` at ``amplitudes`` (mm) by each of ``methods`` (default every
    quasi-linear method, stability.studies.amplitude.METHODS); {} without amplitudes."""
    from stability.studies.amplitude import METHODS, amplitude_curve
    from stability.studies.cases import study_radius

    base = {k: v for k, v in case.items() if k != "contact_linearization"}
    return {m: amplitude_curve({**base, "radius": study_radius(radius)}, amplitudes, method=m, progress=False,
                               names=CLI_NAMES) for m in (METHODS if methods is None else methods)} if amplitudes else {}


def bifurcation_figure(out, result, linear: dict, curves: dict, title: str, figsize=(7, 4.6), ramp=None):
    """fig_bifurcation.png in ``out``: ``result.plot`` (a ramp or computed branches) with the linear
    speeds, the quasi-linear curves V_cr(A) (``curves``: method → AmplitudeCurve) and, beside computed
    branches, a ramp's amplitude (``ramp``: a NonlinearCriticalSpeed, or None); its path."""
    from matplotlib.figure import Figure

    labels = {"describing": "describing function, one amplitude", "harmonic": "harmonic balance, per wheelset"}
    points = {labels.get(m, m): c.critical_points() for m, c in curves.items()}
    lin = {m: x["critical_speed_kmh"] for m, x in linear.items() if x["critical_speed_kmh"] is not None}
    fig = Figure(figsize=figsize, layout="constrained")
    extra = {} if ramp is None else {"ramps": {f"ramp of railhunt nonlinear ({ramp.status})": ramp.ramp_curve()}}
    ax = result.plot(fig.add_subplot(), curves={k: p for k, p in points.items() if p[0]} or None, linear=lin, **extra)
    ax.set_title(title, fontsize=9)
    path = out / "fig_bifurcation.png"
    fig.savefig(path, dpi=120)
    return path


def text_lines(data: dict) -> list[str]:
    lines = []
    if data["status"] in ("found", "inconclusive", "unconfirmed"):
        lines.append(f"nonlinear critical speed {data['nonlinear_critical_speed_kmh']:.1f} km/h "
                     f"(the limit cycle dies below {data['threshold_mm']:g} mm)"
                     + ("" if data["status"] == "found" else f" — {data['status']}: {data['message']}"))
    else:
        lines.append(f"{data['status']}: {data['message']}")
    lin = ", ".join(f"{m} " + (f"{x['critical_speed_kmh']:.1f} km/h" if x["critical_speed_kmh"] is not None
                               else f"{x['status']}" + (f" (> {x['limit_kmh']:.1f})" if x["limit_kmh"] else ""))
                    for m, x in data["linear"].items())
    lines.append(f"  linear critical speeds: {lin}")
    if data["bifurcation"] and data["bifurcation"]["type"]:
        d = data["bifurcation"]["difference_pct"]["local"]
        lines.append(f"  bifurcation: {data['bifurcation']['type']} (V_nl is {d:+.1f} % from the local linear speed)")
    if data["start_amplitude_mm"] is not None:
        lines.append(f"  start: {data['v_start_kmh']:.1f} km/h, amplitude {data['start_amplitude_mm']:.3f} mm at "
                     f"{data['start_frequency_hz']:.2f} Hz; ramp {data['ramp_kmh_per_s']:.2f} km/h per s, "
                     f"time step {data['time_step_s']:g} s, {data['periods']} periods")
    for r in data["ramps"]:
        lines.append(f"  ramp {r['ramp_kmh_per_s']:.2f} km/h per s: the limit cycle dies at {r['death_kmh']:.1f} km/h")
    if data["estimate"]:
        lines.append(f"  V_nl: {data['estimate']}")
    for c in data["confirmations"]:
        lines.append(f"  confirmation at {c['speed_kmh']:.1f} km/h: {c['verdict']} "
                     f"({c['first_amplitude_mm']:.3f} → {c['final_amplitude_mm']:.3f} mm)")
    lines += [f"  warning: {w}" for w in data["warnings"]]
    lines.append(f"  ({data['simulated_s']:.1f} simulated s in {data['elapsed_s']:.1f} s)")
    return lines
