"""``railhunt track-response``: the linear frequency response to a track irregularity at a speed
(stability.numerics.track_response): per mm of lateral alignment, vertical level or cross level under
the rearmost wheelset, each wheelset's lateral displacement and ΣY and each frame's lateral
displacement, lateral acceleration and vertical displacement, amplitude and phase against frequency.

In --out: ``track_response.csv`` (one row per frequency: frequency_hz, wavelength_m, per quantity
``<name>_<unit>`` and ``<name>_phase_deg``; units mm_per_mm, kN_per_mm, ms2_per_mm),
``fig_track_response.png`` and, with --json, ``track_response.json``. With --psd the rms response to
the ORE B176 spectrum of the input channel over the frequencies given."""
from __future__ import annotations

import csv

from .options import CLI_NAMES, SPEED_KMH, add_model_arguments, integer, number, operating_title, track_case, write_json
from .result import CommandResult

__all__ = ["NAME", "HELP", "add_arguments", "run", "write_outputs"]

NAME = "track-response"
HELP = "linear frequency response to track alignment, level or cross level at a speed: table and plot"
DEFAULT_OUT = "track-response"   # railhunt-out/<this> without --out
MAX_POINTS = 5000
NEGLIGIBLE = 1e-9   # a group of the figure whose amplitudes (per mm) all stay below this is left out


def add_arguments(parser) -> None:
    from stability.numerics.track_response import CHANNELS

    add_model_arguments(parser)
    parser.add_argument("--speed", type=SPEED_KMH, required=True, metavar="KMH", help="running speed, km/h")
    parser.add_argument("--input", choices=CHANNELS, default="alignment",
                        help="the irregularity: lateral alignment, vertical level or cross level (the rails' height "
                             "difference; see the caveat in the README) (default alignment)")
    parser.add_argument("--f-min", type=number("Hz", 0.0, 100.0, lo_open=True), default=0.1, metavar="HZ",
                        help="lowest frequency, Hz, > 0 (default 0.1)")
    parser.add_argument("--f-max", type=number("Hz", 0.0, 100.0, lo_open=True), default=20.0, metavar="HZ",
                        help="highest frequency, Hz, ≤ 100 (default 20)")
    parser.add_argument("--points", type=integer(2, MAX_POINTS), default=400, metavar="N",
                        help=f"frequencies, logarithmically spaced, 2 … {MAX_POINTS} (default 400)")
    parser.add_argument("--psd", choices=("ore-low", "ore-high"), default=None,
                        help="print the rms response to this ORE B176 spectrum of the input over the frequencies")


def run(args) -> CommandResult:
    import numpy as np

    from stability.numerics.equilibrium import KMH
    from stability.numerics.track_response import track_response
    from stability.studies.cases import resolve_case
    from vehicle.builder import build
    from vehicle.irregularity import ore_b176_psd

    if not args.f_min < args.f_max:
        raise ValueError(f"--f-min {args.f_min:g} Hz, --f-max {args.f_max:g} Hz: need --f-min < --f-max")
    case = track_case(args)
    r = resolve_case({**case, "v_min_kmh": min(args.speed, 1199.0), "v_max_kmh": 1200.0}, CLI_NAMES)
    built = build(r.model.spec, r.track)
    frequencies = np.geomspace(args.f_min, args.f_max, args.points)
    response = track_response(built, r.U_y, args.speed / KMH, frequencies, args.input)
    data = {**response.to_dict(), "model": r.model.name, "operating_point": r.point.to_dict()}
    lines = [f"linear response to the {args.input.replace('_', ' ')} at {args.speed:g} km/h, "
             f"{args.f_min:g}–{args.f_max:g} Hz ({args.points} frequencies): largest amplitudes"]
    for (body, quantity), (h, unit, factor) in response.series().items():
        i = int(np.argmax(np.abs(h)))
        lines.append(f"  {body + '_' + quantity:<16} {abs(h[i]) * factor:10.4g} {unit.replace('_per_', '/').replace('ms2', 'm/s²'):<9} "
                     f"at {frequencies[i]:.3g} Hz")
    if args.psd:
        level = args.psd[4:]
        rms = response.rms(lambda n: ore_b176_psd(level, args.input, n))
        data["rms"] = {"psd": args.psd, "wheelset_y_mm": dict(zip(response.wheelsets, (1e3 * rms["wheelset_y"]).tolist())),
                       "sum_y_kN": dict(zip(response.wheelsets, (1e-3 * rms["sum_y"]).tolist())),
                       "frame_y_mm": dict(zip(response.frames, (1e3 * rms["frame_y"]).tolist())),
                       "frame_acc_ms2": dict(zip(response.frames, rms["frame_acc"].tolist())),
                       "frame_z_mm": dict(zip(response.frames, (1e3 * rms["frame_z"]).tolist()))}
        lines.append(f"rms response to ORE B176 {level} ({args.input.replace('_', ' ')}) over {args.f_min:g}–{args.f_max:g} Hz:")
        for key, unit in (("wheelset_y_mm", "mm"), ("sum_y_kN", "kN"), ("frame_y_mm", "mm"), ("frame_acc_ms2", "m/s²"),
                          ("frame_z_mm", "mm")):
            lines.append(f"  {key.rsplit('_', 1)[0]:<11} " + ", ".join(f"{n} {v:.3g} {unit}" for n, v in data["rms"][key].items()))
    files = write_json(args, "track_response.json", data) + write_outputs(args.out, response,
                                                                           operating_title(r.model.name, r.point))
    return CommandResult(data, "\n".join(lines + [f"wrote {f}" for f in files]), files)


def write_outputs(out, response, title: str) -> list:
    """track_response.csv (module doc) and fig_track_response.png in ``out``."""
    import numpy as np

    from stability import plots
    from stability.numerics.equilibrium import KMH

    out.mkdir(parents=True, exist_ok=True)
    rows = response.rows()
    path = out / "track_response.csv"
    with path.open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    groups = {}
    for (body, quantity), (h, unit, factor) in response.series().items():
        label = {"y": "lateral y (mm/mm)", "sum_y": "ΣY (kN/mm)", "acc": "frame ÿ ((m/s²)/mm)",
                 "z": "frame z (mm/mm)"}[quantity]
        groups.setdefault(label, {})[f"{body}_{quantity}"] = h * factor
    # a quantity the input does not move (a vertical one by an alignment on straight track): rounding only
    groups = {k: v for k, v in groups.items() if max(float(np.max(np.abs(h))) for h in v.values()) > NEGLIGIBLE}
    fig, axes = plots.plot_frequency_response(response.frequency_hz, groups)
    axes[0][0].set_title(f"{title}: per mm of {response.channel.replace('_', ' ')}, {response.speed * KMH:.0f} km/h",
                         fontsize=9)
    figure = out / "fig_track_response.png"
    fig.savefig(figure, dpi=110)
    return [path, figure]
