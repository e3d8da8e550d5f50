"""``railhunt amplitude``: the critical speed against the contact amplitude A of the describing-function
linearization — a quasi-linear bifurcation diagram (stability.studies.amplitude)."""
from __future__ import annotations

from stability.studies.amplitude import DEFAULT_AMPLITUDES_MM, METHODS, amplitude_curve, check_amplitudes
from stability.studies.cases import resolve_case, study_radius

from .options import (CLI_NAMES, add_model_arguments, add_scan_arguments, add_study_arguments, case_of, failure_lines,
                      write_json)
from .result import CommandResult

__all__ = ["NAME", "HELP", "add_arguments", "run", "parse_amplitudes", "text_lines"]

NAME = "amplitude"
HELP = ("critical speed against contact amplitude A (describing function or harmonic balance): quasi-linear "
        "bifurcation diagram")


def add_arguments(parser) -> None:
    add_model_arguments(parser)
    add_scan_arguments(parser)
    parser.add_argument("--amplitudes", default=",".join(f"{a:g}" for a in DEFAULT_AMPLITUDES_MM), metavar="MM,MM,...",
                        help="lateral amplitudes A in mm, comma-separated, each 0 < A < contact_y_max "
                             "(default %(default)s)")
    parser.add_argument("--method", choices=tuple(METHODS), default="describing",
                        help="describing: one amplitude A for every wheelset about its equilibrium (EN 15302 "
                             "practice); harmonic: A the largest wheelset's, the others' amplitudes from the hunting "
                             "mode and every mean from the cycle-averaged contact forces, about 40 s an amplitude on "
                             "straight track against 0.2 s (default %(default)s)")
    add_study_arguments(parser)


def parse_amplitudes(text: str) -> list[float]:
    """'0.5,1,2' → [0.5, 1.0, 2.0]; ValueError naming --amplitudes for anything but numbers."""
    items = [t.strip() for t in text.split(",")]
    try:
        return [float(t) for t in items]
    except ValueError:
        raise ValueError(f"--amplitudes {text!r}: expected comma-separated numbers in mm, e.g. 0.5,1,2,3") from None


def run(args) -> CommandResult:
    amplitudes = parse_amplitudes(args.amplitudes)
    case = case_of(args)
    if "contact_amplitude" in case:
        raise ValueError("--set contact_amplitude: the amplitudes of this command are given by --amplitudes")
    r = resolve_case(case, CLI_NAMES)
    model, track, wind = r.model, r.track, r.wind
    try:
        check_amplitudes(amplitudes, float(model.parameters["contact_y_max"]) * 1e3)
    except ValueError as exc:
        raise ValueError(f"--{exc}") from None           # "--amplitudes: ... mm is outside ..."
    csv_path = None
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        csv_path = args.out / "amplitude_curve.csv"
    curve = amplitude_curve({**case, "radius": study_radius(track.radius)}, amplitudes, method=args.method,
                            csv_path=csv_path, jobs=args.jobs, progress=not args.no_progress, names=CLI_NAMES)
    # the model's parameters as the curve used them: its linearization, amplitude = the rows'
    parameters = {**{k: v for k, v in model.parameters.items() if k != "contact_amplitude"},
                  "contact_linearization": "describing" if args.method == "describing" else "local"}
    data = {**curve.to_dict(), "method": args.method, "branches": curve.branches(),
            "model": model.name, "operating_point": r.point.to_dict(),
            "scan": {"v_min_kmh": args.v_min, "v_max_kmh": args.v_max, "step_kmh": args.step},
            "parameters": parameters}
    files = write_json(args, "amplitude_curve.json", data)
    if csv_path is not None:
        files.append(csv_path)
        ax = curve.plot(title=f"{model.name}, R = {track.radius:g} m, cant {track.cant:g} m, "
                              f"wind {data['operating_point']['wind']} {wind.speed:g} m/s")
        png = args.out / "amplitude_curve.png"
        ax.figure.savefig(png, dpi=120)
        files.append(png)
    return CommandResult(data, "\n".join(text_lines(curve, data, args) + [f"wrote {f}" for f in files]
                                         + failure_lines(curve.rows)), files,
                         exit_code=1 if all(r["error"] for r in curve.rows) else 0)


def text_lines(curve, data: dict, args) -> list[str]:
    op = data["operating_point"]
    radius = "straight" if op["radius_m"] is None else f"R = {op['radius_m']:g} m"
    lines = [f"amplitude curve ({METHODS[data['method']]}) of {data['model']} ({radius}, cant {op['cant_m']:g} m, wind {op['wind']} "
             f"{op['wind_speed_ms']:g} m/s; scan {args.v_min:g}–{args.v_max:g} km/h step {args.step:g})",
             f"  {'A (mm)':>7}  {'status':<18} {'V_cr (km/h)':>12} {'f (Hz)':>7}"]
    for r in curve.rows:
        if r["error"]:
            lines.append(f"  {r['amplitude_mm']:7.2f}  error: {r['error']}")
            continue
        if r["status"] == "critical":
            v = f"{r['critical_speed_kmh']:12.2f}"
        elif r["limit_kmh"] is not None:
            v = f"{'>' + format(r['limit_kmh'], '.1f'):>12}"
        else:
            v = f"{'—':>12}"
        f = "" if r["frequency_hz"] is None else f"{r['frequency_hz']:7.3f}"
        lines.append(f"  {r['amplitude_mm']:7.2f}  {r['status']:<18} {v} {f:>7}")
    m = curve.minimum
    if m is None:
        lines.append("minimum: none (no amplitude has a critical speed in the scan)")
    else:
        amps = [r["amplitude_mm"] for r in curve.rows]
        edge = (" — at the edge of the amplitudes given: the minimum over A may lie beyond it"
                if m["amplitude_mm"] in (amps[0], amps[-1]) else "")
        lines.append(f"minimum: V_cr = {m['critical_speed_kmh']:.2f} km/h at A = {m['amplitude_mm']:g} mm "
                     f"(quasi-linear estimate of the nonlinear critical speed){edge}")
    branches = data["branches"]
    if branches:
        lines.append("branches: " + ", ".join(f"{b['from_mm']:g}–{b['to_mm']:g} mm {b['branch']} "
                                              f"({b['slope_kmh_per_mm']:+.1f} km/h/mm)" for b in branches))
    lines.append(f"({len(curve.rows)} amplitudes, {curve.elapsed_s:.1f} s wall time, --jobs {args.jobs})")
    return lines
