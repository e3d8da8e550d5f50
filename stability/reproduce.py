"""``railhunt reproduce``: the paper's §3 studies on the default model, as figures, tables and a report.

Everything lands in one output directory: ``figures/`` (PNG), ``tables/`` (CSV, as computed),
``cases/`` (the per-case study logs that let an interrupted run resume) and ``report.md``, which
sets each result beside the paper's.
"""
from __future__ import annotations

import csv
import platform
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import plots
from .doe import PAPER_TABLE5_RESULTS
from .equilibrium import KMH
from .modes import relative_change
from .paper import (PAPER_CRITICAL_KMH, STUDY_SCAN_KMH, WINDS, equivalent_conicity_of, grid_study, grid_table, layout_comparison, orthogonal_experiment,
                    percent_change, wind_conditions)
from .report import write_report

MODEL = "paper_vehicle"
LAYOUTS = ("paper", "no_yaw_dampers", "rigid_yaw_dampers")


@dataclass(frozen=True)
class Plan:
    """What to compute: the radius × cant grid, the scan of the wind conditions, the layouts."""

    radii: tuple[float, ...]
    cants: tuple[float, ...]
    condition_scan_kmh: tuple[float, float, float]
    layouts: tuple[str, ...] = LAYOUTS
    compare_winds: tuple[str, ...] = ("none", "outer", "inner")


FULL = Plan(radii=(5000.0, 6000.0, 7000.0, 8000.0, 9000.0, 10000.0),
            cants=(0.06, 0.07, 0.08, 0.09, 0.10, 0.11, 0.12), condition_scan_kmh=(150.0, 500.0, 10.0))
QUICK = Plan(radii=(5000.0, 7500.0, 10000.0), cants=(0.06, 0.12), condition_scan_kmh=(150.0, 500.0, 20.0),
             compare_winds=("none",))


@dataclass
class Outputs:
    directory: Path
    files: list[Path] = field(default_factory=list)

    def figure(self, name: str, fig) -> None:
        path = self.directory / "figures" / f"{name}.png"
        path.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path, dpi=120)
        self.files.append(path)

    def table(self, name: str, header: list[str], rows: list[list]) -> Path:
        """CSV with None written as an empty cell (no NaN ever reaches a file)."""
        path = self.directory / "tables" / f"{name}.csv"
        path.parent.mkdir(parents=True, exist_ok=True)
        with path.open("w", newline="") as f:
            w = csv.writer(f)
            w.writerow(header)
            for row in rows:
                w.writerow(["" if v is None or (isinstance(v, float) and not np.isfinite(v)) else
                            (f"{v:.6g}" if isinstance(v, float) else v) for v in row])
        self.files.append(path)
        return path

    def case_log(self, name: str) -> Path:
        path = self.directory / "cases" / f"{name}.csv"
        path.parent.mkdir(parents=True, exist_ok=True)
        return path


def reproduce(out: Path, *, quick: bool = False, jobs: int = 1, overrides: dict | None = None,
              progress: bool = True, executor=None) -> Outputs:
    """Run the paper's studies on the default model and write figures, tables and report.md to ``out``."""
    plan = QUICK if quick else FULL
    overrides = dict(overrides or {})
    o = Outputs(Path(out))
    timings = {}

    def timed(name, func, *args, **kwargs):
        start = time.perf_counter()
        value = func(*args, **kwargs)
        timings[name] = time.perf_counter() - start
        return value

    conditions = timed("wind conditions (Fig. 4, modes)", wind_conditions, MODEL, overrides, 6000.0, 0.06,
                       scan=plan.condition_scan_kmh)
    _conditions_outputs(o, conditions)
    conicity = equivalent_conicity_of(MODEL, overrides)
    cone = timed("wind conditions on the equivalent cone", wind_conditions, MODEL,
                 {**overrides, "contact": "cone", "conicity": conicity}, 6000.0, 0.06, scan=plan.condition_scan_kmh)
    study = dict(jobs=jobs, executor=executor, progress=progress)
    grid = timed("radius × cant × wind grid (Figs. 5–9)", grid_study, MODEL, overrides, plan.radii, plan.cants,
                 csv_path=o.case_log("grid"), **study)
    _grid_outputs(o, grid, plan)
    doe = timed("L25 orthogonal experiment (Figs. 16–19)", orthogonal_experiment, MODEL, overrides,
                csv_path=o.case_log("doe"), **study)
    _doe_outputs(o, doe)
    layouts = timed("layout comparison", layout_comparison, MODEL, overrides, plan.layouts, 6000.0, 0.06,
                    plan.compare_winds, csv_path=o.case_log("layouts"), **study)
    _layout_outputs(o, layouts, plan)
    machine = f"{platform.machine()}, {platform.python_implementation()} {platform.python_version()}, jobs={jobs}"
    report = write_report(o.directory / "report.md", conditions=conditions, cone=(conicity, cone), grid=grid, doe=doe, layouts=layouts,
                          plan=plan, quick=quick, timings=timings, machine=machine,
                          parameters=conditions["none"].run.model.parameters)
    o.files.append(report)
    return o


def _conditions_outputs(o: Outputs, conditions) -> None:
    curves = {name: (np.array([p.speed for p in c.run.result.scan]) * KMH,
                     np.array([p.max_real for p in c.run.result.scan])) for name, c in conditions.items()}
    o.figure("fig04a_max_real_part", plots.plot_max_real({f"wind {k}": v for k, v in curves.items()})[0])
    loci = {f"wind {k}": (c.locus[0] * KMH, c.locus[1]) for k, c in conditions.items()}
    o.figure("fig04b_root_locus", plots.plot_root_locus(loci)[0])
    rows = []
    calm = conditions["none"].critical_speed_kmh
    for name, c in conditions.items():
        v = c.critical_speed_kmh
        rows.append([name, v, c.run.result.frequency_hz, None if v is None or calm is None else float(percent_change(v, calm)),
                     PAPER_CRITICAL_KMH[name], None if v is None else float(percent_change(v, PAPER_CRITICAL_KMH[name]))])
    o.table("critical_speeds_R6000_h0.06", ["wind", "critical_speed_kmh", "frequency_hz", "change_vs_no_wind_percent",
                                            "paper_kmh", "difference_vs_paper_percent"], rows)
    o.table("max_real_part_scan", ["wind", "speed_kmh", "max_real_1_per_s", "frequency_hz"],
            [[name, p.speed * KMH, p.max_real, p.frequency_hz] for name, c in conditions.items() for p in c.run.result.scan])
    modes = {name: c.mode for name, c in conditions.items() if c.mode is not None}
    if not modes:
        return
    names = next(iter(modes.values())).names
    o.table("instability_modes", ["wind", "dof", "real", "imag", "modulus", "argument_deg"],
            [[w, n, z.real, z.imag, abs(z), float(np.degrees(np.angle(z)))]
             for w, m in modes.items() for n, z in zip(m.names, m.vector)])
    o.figure("fig12_14_mode_moduli_arguments", plots.plot_mode_shape({f"wind {k}": m.vector for k, m in modes.items()}, names)[0])
    for fig_name, wind in (("fig10_phasors_inner", "inner"), ("fig11_phasors_outer", "outer")):
        if wind in modes and "none" in modes:
            o.figure(fig_name, plots.plot_mode_phasors({f"wind {wind}": modes[wind].vector,
                                                        "no wind": modes["none"].vector}, names)[0])
    if "none" in modes:
        changes = {w: relative_change(m, modes["none"]) for w, m in modes.items() if w != "none"}
        o.table("mode_changes_vs_no_wind", ["wind", "dof", "modulus_change_percent", "argument_change_deg"],
                [[w, n, float(c["modulus_percent"][i]), float(c["argument_deg"][i])]
                 for w, c in changes.items() for i, n in enumerate(names)])
        o.figure("fig13_modulus_change", plots.plot_modulus_change(
            {f"wind {w} vs no wind": c["modulus_percent"] for w, c in changes.items()}, names)[0])
    front = [names.index(n) for n in ("y_t1", "psi_t1")]
    period = 1.0 / max(m.frequency_hz for m in modes.values())
    t = np.linspace(0.0, 3 * period, 300)
    o.figure("fig15_time_history_front_bogie", plots.plot_mode_time_history(
        {f"wind {k}": (m.eigenvalue, m.vector) for k, m in modes.items()}, front, names, t)[0])


def _grid_outputs(o: Outputs, rows: list[dict], plan: Plan) -> None:
    tables = {w: grid_table(rows, plan.radii, plan.cants, w) for w in WINDS}
    v_max = STUDY_SCAN_KMH["v_max_kmh"]  # a case without a crossing is drawn at the top of its scan
    for fig_name, wind in (("fig05_critical_speed_no_wind", "none"), ("fig06_critical_speed_outer_wind", "outer"),
                           ("fig07_critical_speed_inner_wind", "inner")):
        fig, ax = plots.plot_critical_speed_map(plan.radii, plan.cants, tables[wind], v_max=v_max)
        ax.set_title(f"wind {wind}")
        o.figure(fig_name, fig)
    for fig_name, wind in (("fig08_change_outer_wind", "outer"), ("fig09_change_inner_wind", "inner")):
        change = percent_change(tables[wind], tables["none"])
        if np.all(np.isfinite(change)):
            fig, ax = plots.plot_percent_change(plan.radii, plan.cants, change)
            ax.set_title(f"wind {wind} against no wind")
            o.figure(fig_name, fig)
    o.table("critical_speed_grid", ["wind", "radius_m", "cant_m", "status", "critical_speed_kmh", "frequency_hz",
                                    "limit_kmh", "crossings", "error"],
            [[r["wind"], r["radius"], r["cant"], r.get("status"), r.get("critical_speed_kmh"), r.get("frequency_hz"),
              r.get("limit_kmh"), r.get("crossings"), r.get("error")] for r in rows])


def _doe_outputs(o: Outputs, doe) -> None:
    labels = [f.label for f in doe.factors]
    a = doe.analysis
    o.figure("fig16_doe_ranges", plots.plot_doe_ranges(labels, a.ranges)[0])
    for fig_name, name in (("fig17_level_means_wind", "wind_speed"), ("fig18_level_means_radius", "radius"),
                           ("fig19_level_means_primary_kx", "primary_kx")):
        i = [f.name for f in doe.factors].index(name)
        f = doe.factors[i]
        o.figure(fig_name, plots.plot_level_means(f.levels, a.level_means[i], f"{f.label} ({f.unit})")[0])
    o.table("doe_runs", ["run", *[f.name for f in doe.factors], "critical_speed_kmh", "status", "paper_kmh"],
            [[k + 1, *[f.levels[lev] for f, lev in zip(doe.factors, doe.levels[k])], float(doe.response[k]),
              doe.rows[k]["status"], PAPER_TABLE5_RESULTS[k]] for k in range(len(doe.rows))])
    o.table("doe_range_analysis", ["factor", *[f"level{j + 1}_mean_kmh" for j in range(a.level_means.shape[1])], "range_kmh"],
            [[n, *map(float, a.level_means[i]), float(a.ranges[i])] for i, n in enumerate(a.factor_names)])


def _layout_outputs(o: Outputs, rows: list[dict], plan: Plan) -> None:
    o.table("layout_comparison", ["layout", "wind", "status", "critical_speed_kmh", "frequency_hz", "limit_kmh", "error"],
            [[r["layout"], r["wind"], r.get("status"), r.get("critical_speed_kmh"), r.get("frequency_hz"),
              r.get("limit_kmh"), r.get("error")] for r in rows])
    done = [r for r in rows if r.get("status") == "critical"]
    winds = list(dict.fromkeys(r["wind"] for r in done))
    series = {f"wind {w}": [next((r["critical_speed_kmh"] for r in done if r["layout"] == layout and r["wind"] == w), np.nan)
                            for layout in plan.layouts] for w in winds}
    if series and all(np.all(np.isfinite(v)) for v in series.values()):
        fig, ax = plots.plot_grouped_bars(plan.layouts, series)
        ax.set_title("suspension layouts (R 6000 m, cant 0.06 m)")
        o.figure("layout_comparison", fig)
