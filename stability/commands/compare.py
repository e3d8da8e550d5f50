"""``railhunt compare``: the same critical-speed study over several suspension layouts."""
from __future__ import annotations

import math

from stability import plots
from stability.cases import MAX_CANT, MAX_WIND_SPEED, MIN_RADIUS
from stability.cli import CommandResult
from stability.paper import is_censored, layout_comparison

from .options import (CANT, CLI_NAMES, WIND_SPEED_MS, add_model_arguments, add_scan_arguments, add_study_arguments,
                      failure_lines, output_dir, overrides_from, radius)
from .sweep import describe

NAME = "compare"
HELP = "compare suspension layouts of one vehicle (critical speed per layout and wind)"


def add_arguments(parser) -> None:
    add_model_arguments(parser, track=False)
    parser.add_argument("--layouts", default="paper,no_yaw_dampers,rigid_yaw_dampers",
                        help="comma-separated bogie templates (default: paper,no_yaw_dampers,rigid_yaw_dampers)")
    parser.add_argument("--radius", type=radius, default=6000.0, metavar="M",
                        help=f"curve radius, m, ≥ {MIN_RADIUS:g} or inf (default 6000)")
    parser.add_argument("--cant", type=CANT, default=0.06, metavar="M", help=f"cant, m, 0 … {MAX_CANT:g} (default 0.06)")
    parser.add_argument("--wind", nargs="+", default=["none", "outer", "inner"],
                        choices=("none", "outer", "inner", "left", "right"))
    parser.add_argument("--wind-speed", type=WIND_SPEED_MS, default=10.7, metavar="MS",
                        help=f"wind speed, m/s, 0 … {MAX_WIND_SPEED:g} (default 10.7; the directions are --wind)")
    add_scan_arguments(parser)
    add_study_arguments(parser)


def run(args) -> CommandResult:
    layouts = [name.strip() for name in args.layouts.split(",")]
    if not all(layouts):
        raise ValueError(f"--layouts {args.layouts!r}: expected comma-separated template names, e.g. paper,no_yaw_dampers")
    if len(set(layouts)) != len(layouts) or len(set(args.wind)) != len(args.wind):
        raise ValueError(f"--layouts {args.layouts!r} / --wind {' '.join(args.wind)}: a value is given twice")
    base = {**overrides_from(args), "wind_speed": args.wind_speed,
            "v_min_kmh": args.v_min, "v_max_kmh": args.v_max, "step_kmh": args.step}
    out = output_dir(args, "compare")
    csv_path = out / "layouts.csv"
    radius = "inf" if math.isinf(args.radius) else args.radius
    rows = layout_comparison(args.model, base, layouts, radius, args.cant, args.wind, csv_path=csv_path,
                             jobs=args.jobs, progress=not args.no_progress, names=CLI_NAMES)
    files = [csv_path]
    usable = not any(r.get("error") or not (r["status"] == "critical" or is_censored(r)) for r in rows)
    if usable:
        def cell(layout, w):
            r = next(r for r in rows if r["layout"] == layout and r["wind"] == w)
            return (r["critical_speed_kmh"], False) if r["status"] == "critical" else (r["limit_kmh"], True)
        series = {f"wind {w}": [cell(layout, w)[0] for layout in layouts] for w in args.wind}
        flags = {f"wind {w}": [cell(layout, w)[1] for layout in layouts] for w in args.wind}
        fig, ax = plots.plot_grouped_bars(layouts, series, censored=flags)
        ax.set_title(f"R {args.radius:g} m, cant {args.cant:g} m")
        fig.savefig(out / "layouts.png", dpi=120)
        files.append(out / "layouts.png")
    lines = [f"{r['layout']:20s} wind {r['wind']:6s} {describe(r)}" for r in rows] + [f"wrote {f}" for f in files]
    lines += failure_lines(rows)
    return CommandResult({"rows": rows, "files": [str(f) for f in files]}, "\n".join(lines), files,
                         exit_code=1 if all(r.get("error") for r in rows) else 0)
