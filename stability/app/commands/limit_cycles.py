"""``railhunt limit-cycles``: the periodic solutions of the nonlinear model followed in speed — the
bifurcation diagram and the nonlinear critical speed (stability.numerics.limit_cycles)."""
from __future__ import annotations

import csv
import json

from stability.numerics.equilibrium import KMH

from .options import (CLI_NAMES, SPEED_KMH, add_model_arguments, add_scan_arguments, case_of, integer,
                      operating_title, write_json)
from .result import CommandResult

__all__ = ["NAME", "HELP", "add_arguments", "run", "text_lines", "comparison", "amplitude_comparison",
           "DISAGREEMENT_PCT"]

NAME = "limit-cycles"
HELP = ("periodic solutions (limit cycles) by shooting and continuation in speed: the bifurcation diagram and "
        "the nonlinear critical speed")
DISAGREEMENT_PCT = 5.0     # an estimate further than this from the nonlinear critical speed is flagged
STATE_FILE = "limit_cycles_state.json"


def add_arguments(parser) -> None:
    from stability.numerics.limit_cycles import STEPS_PER_PERIOD

    from stability.studies.cases import LIMIT_CYCLE_SCAN_KMH

    add_model_arguments(parser)
    add_scan_arguments(parser, LIMIT_CYCLE_SCAN_KMH)
    parser.add_argument("--max-points", type=integer(2, 500), default=60, metavar="N",
                        help="orbits per branch at most, 2 … 500 (default 60)")
    parser.add_argument("--steps-per-period", type=integer(20, 2000), default=STEPS_PER_PERIOD, metavar="N",
                        help=f"trapezoidal steps per period of an orbit, 20 … 2000 (default {STEPS_PER_PERIOD})")
    parser.add_argument("--flange-start", default="auto", metavar="KMH,...",
                        help="speeds (km/h) at which a constant-speed time integration starts from the leading "
                             "wheelset on its flange; the cycle it settles on is followed as a branch unless it "
                             "lies on one already ('auto', the default: at 1.01 × each sign change of the local "
                             "linearization that makes a mode unstable, a flange start and a start on the unstable "
                             "mode at 0.1 mm; 'none': no time integration)")
    parser.add_argument("--amplitudes", default="none", metavar="MM,...",
                        help="amplitudes (mm) of the quasi-linear curves V_cr(A) — the describing function with one "
                             "amplitude and the harmonic balance per wheelset — overlaid on the figure and compared "
                             "with the branches at the same amplitude (default none; the harmonic balance takes about 40 s an "
                             "amplitude on straight track)")
    parser.add_argument("--ramp", action="store_true",
                        help="also run the speed ramp of 'railhunt nonlinear' (default settings, minutes) and overlay "
                             "its amplitude on the figure; its V_nl is compared with the periodic solutions")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def parse_speeds(text: str) -> list[float] | None:
    """'none' ([]), 'auto' (None) or comma-separated speeds in km/h within the CLI's speed range."""
    if text.strip() == "none":
        return []
    if text.strip() == "auto":
        return None
    try:
        speeds = [SPEED_KMH(t) for t in text.split(",")]
    except Exception as exc:       # argparse.ArgumentTypeError
        raise ValueError(f"--flange-start {text!r}: {exc}") from None
    return speeds


def comparison(nonlinear_kmh: float | None, linear: dict) -> dict:
    """Each linear estimate's distance from the nonlinear critical speed (%), flagged beyond DISAGREEMENT_PCT."""
    out = {}
    for mode, x in linear.items():
        v = x["critical_speed_kmh"]
        if v is None or nonlinear_kmh is None:
            out[mode] = {"critical_speed_kmh": v, "difference_pct": None, "disagrees": None}
            continue
        d = 100 * (v / nonlinear_kmh - 1)
        out[mode] = {"critical_speed_kmh": v, "difference_pct": d, "disagrees": abs(d) > DISAGREEMENT_PCT}
    return out


def amplitude_comparison(result, curves: dict) -> list[dict]:
    """For each quasi-linear curve (method → AmplitudeCurve) and critical amplitude A: V_cr(A), the
    branches' speeds at A and V_cr's distance (%) from the nearest of them (None where no branch has A)."""
    out = []
    for method, curve in curves.items():
        for row in (r for r in curve.rows if r["status"] == "critical"):
            speeds = [v * KMH for v, _, _ in result.speeds_at(row["amplitude_mm"] / 1e3)]
            v = row["critical_speed_kmh"]
            nearest = min(speeds, key=lambda x: abs(x - v), default=None)
            out.append({"method": method, "amplitude_mm": row["amplitude_mm"], "critical_speed_kmh": v,
                        "branch_speeds_kmh": speeds,
                        "difference_pct": None if nearest is None else 100 * (v / nearest - 1)})
    return out


def _ramp(built, U_y: float, linear: dict, progress: bool):
    """The nonlinear critical speed by a speed ramp (stability.numerics.nonlinear), from the default start
    of `railhunt nonlinear`."""
    from stability.numerics.nonlinear import nonlinear_critical_speed

    from .nonlinear import ramp_start

    return nonlinear_critical_speed(built, U_y, ramp_start(linear)[0] / KMH, progress=progress)


def _resume(path, key) -> dict:
    from stability.numerics.orbits import Branch

    if not path.exists():
        return {}
    try:
        saved = json.loads(path.read_text())
    except (OSError, ValueError):
        return {}
    if saved.get("key") != key:
        return {}
    return {origin: (Branch.from_dict(b["branch"]), b["rows"]) for origin, b in saved.get("branches", {}).items()}


def run(args) -> CommandResult:
    from tqdm import tqdm

    from stability.numerics.limit_cycles import operating_point_cycles
    from stability.studies.amplitude import check_amplitudes
    from stability.studies.cases import case_inputs, resolve_case
    from vehicle.builder import build

    from .amplitude import parse_amplitudes
    from .nonlinear import bifurcation_figure, linear_speeds, quasi_linear_curves

    case = case_of(args)
    flange_speeds = parse_speeds(args.flange_start)
    amplitudes = [] if args.amplitudes.strip() == "none" else parse_amplitudes(args.amplitudes)
    local_case = {**case, "contact_linearization": "local"}
    r = resolve_case(local_case, CLI_NAMES)
    if amplitudes:
        try:
            check_amplitudes(amplitudes, float(r.model.parameters["contact_y_max"]) * 1e3)
        except ValueError as exc:
            raise ValueError(f"--{exc}") from None
    v_min, v_max, step = r.scan_kmh
    for v in flange_speeds or []:
        if not v_min <= v <= v_max:
            raise ValueError(f"--flange-start {v:g} km/h: must lie in the scan --v-min … --v-max "
                             f"[{v_min:g}, {v_max:g}] km/h")
    key = {"inputs": case_inputs(local_case, CLI_NAMES), "max_points": args.max_points,
           "steps": args.steps_per_period, "flange_start": args.flange_start}
    state_path = None if args.out is None else args.out / STATE_FILE
    done = {} if state_path is None else _resume(state_path, key)
    linear = linear_speeds(case)
    built = build(r.model.spec, r.track)
    csv_path = None if args.out is None else args.out / "limit_cycles.csv"
    rows_file = {"writer": None, "handle": None}
    resumed_rows = [row for _, rows in done.values() for row in rows]

    def writer(fields):
        """The CSV, opened at the first row (new or resumed) with the resumed rows written first."""
        if rows_file["writer"] is None:
            rows_file["handle"] = csv_path.open("w", newline="")
            rows_file["writer"] = csv.DictWriter(rows_file["handle"], fieldnames=fields)
            rows_file["writer"].writeheader()
            rows_file["writer"].writerows(resumed_rows)
        return rows_file["writer"]

    def on_row(row):
        if csv_path is not None:
            writer(list(row)).writerow(row)
            rows_file["handle"].flush()

    saved = {origin: {"branch": b.to_dict(states=True), "rows": rows} for origin, (b, rows) in done.items()}
    with tqdm(desc="limit cycles", unit="orbit", disable=args.no_progress) as bar:
        def progress(text):
            bar.set_postfix_str(text, refresh=False)
            bar.update(1)

        def on_branch(origin, branch, rows):
            if state_path is None:
                return
            saved[origin] = {"branch": branch.to_dict(states=True), "rows": rows}
            state_path.write_text(json.dumps({"key": key, "branches": saved}, default=float))

        try:
            result = operating_point_cycles(built, r.U_y, r.scan_kmh, flange_start_kmh=flange_speeds,
                                            max_points=args.max_points, steps=args.steps_per_period, on_row=on_row,
                                            progress=progress, done=done, on_branch=on_branch)
            if csv_path is not None and resumed_rows:
                writer(list(resumed_rows[0]))          # everything resumed: the rows are written all the same
        finally:
            if rows_file["handle"] is not None:
                rows_file["handle"].close()
    v_nl = None if result.speed is None else result.speed * KMH
    data = {**result.to_dict(), "linear": {m: {"status": x["status"], "critical_speed_kmh": x["critical_speed_kmh"],
                                               "frequency_hz": x["frequency_hz"]} for m, x in linear.items()},
            "comparison": comparison(v_nl, linear), "model": r.model.name, "operating_point": r.point.to_dict(),
            "flange_starts_kmh": flange_speeds, "steps_per_period": args.steps_per_period}
    ramp = _ramp(built, r.U_y, linear, not args.no_progress) if args.ramp else None
    if ramp is not None:
        v = ramp.speed and ramp.speed * KMH
        data["ramp"] = {"status": ramp.status, "nonlinear_critical_speed_kmh": v, "estimate": ramp.estimate,
                        "difference_pct": None if v is None or v_nl is None else 100 * (v / v_nl - 1)}
    curves = quasi_linear_curves(case, r.track.radius, amplitudes)
    data["amplitude_curves"] = {m: c.to_dict() for m, c in curves.items()}
    data["amplitude_comparison"] = amplitude_comparison(result, curves)
    files = write_json(args, "limit_cycles.json", data)
    if args.out is not None:
        if csv_path.exists():
            files.append(csv_path)
        files.append(bifurcation_figure(args.out, result, linear, curves, operating_title(r.model.name, r.point),
                                        figsize=(7.5, 5), ramp=ramp))
    return CommandResult(data, "\n".join(text_lines(data) + [f"wrote {f}" for f in files]), files,
                         exit_code=0 if result.branches else 1)


def text_lines(data: dict) -> list[str]:
    v = data["nonlinear_critical_speed_kmh"]
    if v is None:
        lines = [f"{data['status']}: {data['basis']}"]
    else:
        lines = [f"nonlinear critical speed {v:.2f} km/h ({data['status']}: {data['basis']})"]
    if data["service_speed_kmh"] is not None:
        lines.append(f"  lowest stable cycle in flange contact: {data['service_speed_kmh']:.1f} km/h")
    for h in data["hopf_points"]:
        lines.append(f"  Hopf point {h['speed_kmh']:.2f} km/h, {h['frequency_hz']:.3f} Hz (the mode becomes "
                     f"{h['becomes']})")
    for p in data["folds"]:
        lines.append(f"  fold {p['speed_kmh']:.2f} km/h, amplitude {p['amplitude_mm']:.3f} mm, "
                     f"{p['frequency_hz']:.3f} Hz ({p['branch']}{'' if p['converged'] else ', bracketed only'})")
    for p in data["special_points"]:
        if p["kind"] not in ("fold", "hopf", "end"):
            lines.append(f"  {p['kind']} {p['speed_kmh']:.2f} km/h, {p['amplitude_mm']:.3f} mm ({p['branch']})")
    for b in data["branches"]:
        lines.append(f"  branch from {b['origin']}: {b['orbits']} orbits, ended: {b['end_reason']}")
    if "ramp" in data:
        x = data["ramp"]
        lines.append(f"  ramp of railhunt nonlinear: {x['status']}" + (
            "" if x["nonlinear_critical_speed_kmh"] is None else f", {x['nonlinear_critical_speed_kmh']:.1f} km/h"
            + ("" if x["difference_pct"] is None else f" ({x['difference_pct']:+.1f} % from the periodic solutions)")))
    for c in data.get("amplitude_comparison", []):
        where = ("no branch at this amplitude" if c["difference_pct"] is None else
                 f"{c['difference_pct']:+.1f} % from the branch at " + ", ".join(f"{v:.1f}" for v in c["branch_speeds_kmh"]))
        lines.append(f"  quasi-linear ({c['method']}) at {c['amplitude_mm']:g} mm: {c['critical_speed_kmh']:.1f} km/h, "
                     f"{where}")
    for mode, c in data["comparison"].items():
        if c["critical_speed_kmh"] is None:
            lines.append(f"  linear ({mode}): no critical speed in the scan")
        elif c["difference_pct"] is None:
            lines.append(f"  linear ({mode}): {c['critical_speed_kmh']:.1f} km/h")
        else:
            flag = f" — disagrees with the periodic solutions by more than {DISAGREEMENT_PCT:g} %" if c["disagrees"] else ""
            lines.append(f"  linear ({mode}): {c['critical_speed_kmh']:.1f} km/h, {c['difference_pct']:+.1f} % from "
                         f"the nonlinear critical speed{flag}")
    lines += [f"  warning: {w}" for w in data["warnings"]]
    lines.append(f"  ({sum(b['orbits'] for b in data['branches'])} orbits, {data['elapsed_s']:.1f} s)")
    return lines
