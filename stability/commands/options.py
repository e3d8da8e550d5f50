"""Options shared by the commands that run a model on a curve: MODEL, --set, track and wind."""
from __future__ import annotations

import argparse
import math
from pathlib import Path

from aero.wind import Wind, lateral_air_velocity
from stability.cases import track_of, wind_of
from vehicle.model import Model, load_model, parse_overrides
from vehicle.spec import Track
from wheelrail.contact import ContactTable, contact_table
from wheelrail.profiles import load

KMH = 3.6
# case keys (stability.cases) → the options that set them, for the messages
CLI_NAMES = {"model": "MODEL", "radius": "--radius", "cant": "--cant", "direction": "--direction", "wind": "--wind",
             "wind_speed": "--wind-speed", "v_min_kmh": "--v-min", "v_max_kmh": "--v-max", "step_kmh": "--step"}
INCLINATIONS = {"1:40": 1.0 / 40.0, "1:20": 1.0 / 20.0, "none": 0.0}


def add_model_arguments(parser: argparse.ArgumentParser, *, track: bool = True) -> None:
    parser.add_argument("model", metavar="MODEL",
                        help="model script: a name in models/ (paper_vehicle, single_wheelset, bogie_rig) or a .py file")
    parser.add_argument("--set", dest="overrides", action="append", default=[], metavar="NAME=VALUE",
                        help="override a model parameter (SI units; repeatable)")
    if not track:
        return
    parser.add_argument("--radius", type=float, default=math.inf, metavar="M",
                        help="curve radius in m ('inf' for straight track; default inf)")
    parser.add_argument("--cant", type=float, default=0.0, metavar="M", help="cant (superelevation) in m (default 0)")
    parser.add_argument("--direction", choices=("left", "right"), default="left", help="curve direction (default left)")
    parser.add_argument("--wind", choices=("none", "outer", "inner", "left", "right"), default="none",
                        help="crosswind direction (default none)")
    parser.add_argument("--wind-speed", type=float, default=10.7, metavar="MS",
                        help="crosswind speed in m/s when --wind is not none (default 10.7)")


def model_from(args) -> Model:
    return load_model(args.model, parse_overrides(args.overrides))


def _operating_case(args) -> dict:
    """The track and wind options as case keys of stability.cases (one reading of them for all)."""
    if args.wind != "none" and not args.wind_speed >= 0:
        raise ValueError(f"--wind-speed = {args.wind_speed!r} m/s: must be >= 0")
    return {"radius": "inf" if math.isinf(args.radius) else args.radius, "cant": args.cant,
            "direction": args.direction, "wind": args.wind, "wind_speed": args.wind_speed}


def track_from(args, model: Model) -> Track:
    return track_of(_operating_case(args), model)


def wind_from(args, track: Track) -> Wind:
    return wind_of(_operating_case(args), track)


def operating_description(track: Track, wind: Wind) -> dict:
    """JSON fields that say where a result was computed."""
    return {
        "radius_m": None if math.isinf(track.radius) else track.radius,
        "direction": track.direction, "cant_m": track.cant, "outer_side": track.outer_side,
        "wind": "none" if wind.speed == 0 else wind.towards, "wind_speed_ms": wind.speed,
        "U_y_ms": lateral_air_velocity(wind, track.curvature),
    }


def add_scan_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--v-min", type=float, default=100.0, metavar="KMH", help="lowest speed of the scan, km/h (default 100)")
    parser.add_argument("--v-max", type=float, default=600.0, metavar="KMH", help="highest speed of the scan, km/h (default 600)")
    parser.add_argument("--step", type=float, default=20.0, metavar="KMH",
                        help="scan step, km/h (default 20; each sign change is refined to 0.01 km/h)")


def scan_from(args) -> tuple[float, float, float]:
    """(v_min, v_max, step) in m/s from the km/h flags, validated."""
    if not 0 < args.v_min < args.v_max:
        raise ValueError(f"--v-min {args.v_min:g} / --v-max {args.v_max:g} km/h: need 0 < v-min < v-max")
    if not args.step > 0:
        raise ValueError(f"--step {args.step:g} km/h: must be > 0")
    return args.v_min / KMH, args.v_max / KMH, args.step / KMH


def add_study_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--jobs", type=int, default=1, metavar="N", help="parallel worker processes (default 1)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def output_dir(args, name: str) -> Path:
    """--out, or railhunt-out/<command>; created."""
    out = args.out or Path("railhunt-out") / name
    out.mkdir(parents=True, exist_ok=True)
    return out


def case_base(args) -> dict:
    """The case (stability.cases) of the model, track, wind and scan options, validated."""
    scan_from(args)
    return {"model": args.model, **parse_overrides(args.overrides), **_operating_case(args),
            "v_min_kmh": args.v_min, "v_max_kmh": args.v_max, "step_kmh": args.step}


def add_profile_arguments(parser) -> None:
    """A wheel/rail profile pair in its track (parser or argument group)."""
    parser.add_argument("--wheel", type=Path, metavar="FILE",
                        help="wheel profile: SIMPACK .prw or 'y z' text in mm (default: shipped S1002)")
    parser.add_argument("--rail", type=Path, metavar="FILE",
                        help="rail profile: SIMPACK .prr or 'y z' text in mm (default: shipped UIC60, inclined 1:40)")
    parser.add_argument("--inclination", choices=list(INCLINATIONS), default="1:40",
                        help="inclination of the rail in the track (default 1:40; none = upright)")
    parser.add_argument("--rail-inclined", choices=list(INCLINATIONS), default="none",
                        help="inclination already contained in the --rail file's data (default none)")
    parser.add_argument("--gauge", type=float, default=1435.0, metavar="MM", help="track gauge, mm (default 1435)")
    parser.add_argument("--back-to-back", type=float, default=1360.0, metavar="MM",
                        help="wheel back-to-back distance, mm (default 1360)")


def profile_pair_table(args, **options) -> ContactTable:
    """The rigid contact table of the profile pair given by add_profile_arguments' options."""
    rail = None if args.rail is None else load(args.rail, "rail", INCLINATIONS[args.rail_inclined])
    return contact_table(args.wheel, rail, rail_inclination=INCLINATIONS[args.inclination],
                         gauge=args.gauge * 1e-3, back_to_back=args.back_to_back * 1e-3, **options)


def profile_pair_name(args) -> str:
    wheel = args.wheel.name if args.wheel else "S1002"
    rail = args.rail.name if args.rail else "UIC60"
    return f"{wheel} on {rail} {args.inclination}, gauge {args.gauge:g} mm, back-to-back {args.back_to_back:g} mm"


def write_json(args, name: str, data: dict) -> list[Path]:
    """Write ``data`` as ``<--out>/<name>`` when --out is given; the files written."""
    from stability.cli import to_json

    if args.out is None:
        return []
    args.out.mkdir(parents=True, exist_ok=True)
    path = args.out / name
    path.write_text(to_json(data))
    return [path]


def failure_lines(rows: list[dict]) -> list[str]:
    """What to say when cases failed (their rows carry 'error' and no status: never 'stable')."""
    failed = sum(bool(r.get("error")) for r in rows)
    if not failed:
        return []
    if failed == len(rows):
        return [f"every case failed ({failed}): nothing to show; see the errors above"]
    return [f"{failed} of {len(rows)} cases failed (status empty, error in the CSV); a rerun retries them"]

