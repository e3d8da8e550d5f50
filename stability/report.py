"""report.md of ``railhunt reproduce``: each result beside the paper's, with the differences stated."""
from __future__ import annotations

import datetime
from pathlib import Path

import numpy as np

from .doe import PAPER_TABLE5_RESULTS, range_analysis
from .modes import relative_change
from .paper import PAPER_CHANGE_PERCENT, PAPER_CRITICAL_KMH, WINDS, grid_table, percent_change


def _f(value, fmt="{:.1f}", missing="—"):
    return missing if value is None or (isinstance(value, float) and not np.isfinite(value)) else fmt.format(value)


def _table(header, rows) -> list[str]:
    return ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)] + ["| " + " | ".join(map(str, r)) + " |" for r in rows]


def _monotone(a: np.ndarray, axis: int) -> tuple[int, int]:
    """(increasing lines, lines with data) of a 2-D table along ``axis``."""
    lines = np.moveaxis(a, axis, -1)
    ok = [np.all(np.diff(line) > 0) for line in lines if np.all(np.isfinite(line))]
    return sum(ok), len(ok)


def write_report(path: Path, *, conditions, cone, grid, doe, layouts, plan, quick, timings, machine, parameters) -> Path:
    L = [f"# railhunt reproduce — {'quick' if quick else 'full'} run", "",
         f"{datetime.date.today().isoformat()}, {machine}. Figures in `figures/`, tables in `tables/`, "
         "study logs (resumable) in `cases/`.", "",
         "The default model (`models/paper_vehicle.py`) is **not the paper's vehicle**: the paper does not list "
         "its parameters. It combines a published 17-DOF high-speed vehicle (source A, MPE 2019) with the paper's own "
         "nominal primary longitudinal stiffness and damper coefficients (its Table 4, level 3), S1002 wheels on "
         "UIC60 1:40 rails, and a **representative** aerodynamic coefficient table (no open wind-tunnel table of a "
         "high-speed head car exists; the paper's coefficients are unpublished). Nothing was tuned to the paper's "
         "numbers, so agreement is expected in trends and magnitudes, not in digits.", "",
         f"DOF set `{parameters['dof_set']}`, contact `{parameters['contact']}`, creep `{parameters['creep']}`, "
         f"saturation {parameters['saturation']}, μ = {parameters['mu']}.", ""]

    # 1. three wind conditions
    calm = conditions["none"].critical_speed_kmh
    rows = []
    for name, c in conditions.items():
        v = c.critical_speed_kmh
        ours_change = None if v is None or calm is None or name == "none" else float(percent_change(v, calm))
        rows.append([name, _f(v, "{:.2f}"), _f(c.run.result.frequency_hz, "{:.2f}"), f"{PAPER_CRITICAL_KMH[name]:.1f}",
                     _f(ours_change, "{:+.2f} %"), _f(PAPER_CHANGE_PERCENT.get(name), "{:+.2f} %")])
    L += ["## 1. Critical speed in three wind conditions (R = 6000 m, cant 0.06 m, wind 10.7 m/s; paper Fig. 4)", ""]
    L += _table(["wind", "ours (km/h)", "hunting frequency (Hz)", "paper (km/h)", "ours vs no wind", "paper vs no wind"], rows)
    outer, inner = conditions["outer"].critical_speed_kmh, conditions["inner"].critical_speed_kmh
    if None not in (calm, outer, inner):
        def effect(v, name, paper_sign):
            ours = "lowers" if v < calm else "raises"
            return f"wind towards the {name} rail {ours} it ({'as' if (v < calm) == (paper_sign < 0) else 'unlike'} the paper)"
        L += ["", f"Here {effect(outer, 'outer', -1)}, and {effect(inner, 'inner', +1)}."]
    L += ["", "Where the wheelsets sit at the critical speed, and the local conicity ½·dΔr/dy that the "
          "linearization sees there:", ""]
    L += _table(["wind", *[f"wheelset {k}: y (mm), conicity" for k in range(1, 5)]],
                [[k, *[f"{y * 1e3:+.2f}, {c:.3f}" for y, c in c_.wheelset_positions().values()]]
                 for k, c_ in conditions.items()])
    fo, fn, fi = (conditions[k].run.result.frequency_hz for k in ("outer", "none", "inner"))
    if None not in (fo, fn, fi):
        L += [f"Hunting frequency at the critical speed: outer {fo:.3f} Hz, none {fn:.3f} Hz, inner {fi:.3f} Hz "
              f"(paper: lower with outer wind, higher with inner wind — "
              f"{'same' if fo < fn < fi else 'different'} here)."]
    conicity, cone_conditions = cone
    L += ["", f"The same three conditions with the profiles replaced by cones of their EN 15302 equivalent conicity "
          f"at 3 mm (tanγe = {conicity:.3f}, rigid contact) — a textbook contact without two-point contact zones:", ""]
    L += _table(["wind", "critical speed (km/h)", "frequency (Hz)"],
                [[k, _f(c.critical_speed_kmh, "{:.2f}"), _f(c.run.result.frequency_hz, "{:.2f}")]
                 for k, c in cone_conditions.items()])
    L += ["", "With the profiles, the linearization sees the local conicity at each wheelset's equilibrium "
          "position (table above); near the tread and flange-root transitions of S1002/UIC60 1:40 it changes "
          "within fractions of a millimetre, so narrow instability windows appear and a coarse speed scan can "
          "step over them (scan steps: see tables/max_real_part_scan.csv).", "",
          "Figures: `fig04a_max_real_part.png`, `fig04b_root_locus.png`.", ""]

    # 2. grid
    tables = {w: grid_table(grid, plan.radii, plan.cants, w) for w in WINDS}
    L += ["## 2. Critical speed against curve radius and cant (paper Figs. 5–9)", ""]
    for w in WINDS:
        L += [f"Wind {w} (km/h; — = no crossing below the scan limit or failed, see tables/critical_speed_grid.csv):", ""]
        L += _table(["cant (m) \\ R (m)", *[f"{r:.0f}" for r in plan.radii]],
                    [[f"{h:.2f}", *[_f(v) for v in tables[w][i]]] for i, h in enumerate(plan.cants)])
        L.append("")
    inc_r = [_monotone(tables[w], 1) for w in WINDS]
    inc_h = [_monotone(tables[w], 0) for w in WINDS]
    L += [f"Critical speed rising with radius at fixed cant: {sum(a for a, _ in inc_r)} of {sum(b for _, b in inc_r)} "
          f"lines (paper: always). Rising with cant at fixed radius: {sum(a for a, _ in inc_h)} of "
          f"{sum(b for _, b in inc_h)} lines (paper: always)."]
    change_outer = percent_change(tables["outer"], tables["none"])
    change_inner = percent_change(tables["inner"], tables["none"])
    fin_o, fin_i = np.isfinite(change_outer), np.isfinite(change_inner)
    if fin_o.any():
        k = np.unravel_index(np.nanargmin(change_outer), change_outer.shape)
        grows = _monotone(-change_outer, 1)
        L += [f"Outer wind lowers the critical speed at {int(np.sum(change_outer[fin_o] < 0))} of {int(fin_o.sum())} "
              f"grid points; largest reduction {-change_outer[k]:.2f} % at R = {plan.radii[k[1]]:.0f} m, cant "
              f"{plan.cants[k[0]]:.2f} m (paper: 14.45 % at R = 10000 m, cant 0.12 m). The reduction grows with the "
              f"radius on {grows[0]} of {grows[1]} cant lines (paper: larger radius, larger reduction)."]
    if fin_i.any():
        L += [f"Inner wind raises the critical speed at {int(np.sum(change_inner[fin_i] > 0))} of {int(fin_i.sum())} "
              f"grid points, by {np.nanmin(change_inner):.2f} … {np.nanmax(change_inner):.2f} % (paper: no clear law "
              "with radius)."]
    L += ["", "Figures: `fig05`–`fig09`.", ""]

    # 3. modes
    modes = {k: c.mode for k, c in conditions.items() if c.mode is not None}
    L += ["## 3. Instability mode (paper Figs. 10–15, Table 3)", ""]
    if "none" in modes and len(modes) > 1:
        names = modes["none"].names
        for w in ("inner", "outer"):
            if w not in modes:
                continue
            c = relative_change(modes[w], modes["none"])
            mod = c["modulus_percent"]
            i = int(np.argmax(np.abs(mod)))
            paper = {"inner": "all moduli decrease, the largest by 58.5 % (front frame roll)",
                     "outer": "all moduli increase, the largest by 61.9 % (front frame roll)"}[w]
            L += [f"Wind {w}: {int(np.sum(mod < 0))} of {len(mod)} moduli decrease; the largest change is "
                  f"{mod[i]:+.1f} % at {names[i]} (paper: {paper})."]
        ratios = [[k, _f(abs(m.vector[names.index('psi_w1')] / m.vector[0]), "{:.3f}"),
                   _f(float(np.degrees(np.angle(m.vector[names.index('psi_w1')] / m.vector[0]))), "{:+.0f}°"),
                   _f(abs(m.vector[names.index('y_t1')] / m.vector[0]), "{:.3f}")] for k, m in modes.items()]
        L += ["", "Shape of the front bogie (ratios independent of normalisation):", ""]
        L += _table(["wind", "|ψ_w1/y_w1| (rad/m)", "arg(ψ_w1/y_w1)", "|y_t1/y_w1|"], ratios)
        paper_t3 = {"none": ((0.03092, -0.00668), (0.00041, 0.00468)), "outer": ((0.03308, -0.00623), (0.00040, 0.00499)),
                    "inner": ((0.02877, -0.00921), (0.00070, 0.00443))}
        L += ["", "Paper's Table 3 (φ18 = y_w1, φ22 = ψ_w1 as printed): |ψ_w1/y_w1| = " + ", ".join(
            f"{k} {abs(complex(*b) / complex(*a)):.3f}, arg {np.degrees(np.angle(complex(*b) / complex(*a))):+.0f}°"
            for k, (a, b) in paper_t3.items()) + " — the paper notes yaw lags lateral by about π/2."]
    else:
        L += ["No mode comparison: a wind condition has no critical speed in the scan."]
    L += ["", "Tables: `instability_modes.csv`, `mode_changes_vs_no_wind.csv`; figures `fig10`–`fig15`.", ""]

    # 4. DOE
    a = doe.analysis
    paper_a = range_analysis(doe.levels, np.array(PAPER_TABLE5_RESULTS), a.factor_names)
    L += ["## 4. L25(5⁶) orthogonal experiment (paper Tables 4–5, Figs. 16–19)", ""]
    L += _table(["factor", "our range (km/h)", "our rank", "paper's range from its Table 5 (km/h)", "paper rank"],
                [[n, f"{a.ranges[i]:.1f}", a.ranking.index(n) + 1, f"{paper_a.ranges[i]:.1f}", paper_a.ranking.index(n) + 1]
                 for i, n in enumerate(a.factor_names)])
    L += ["", f"Our ranking: {', '.join(a.ranking)}. The paper's own Table 5 numbers rank "
          f"{', '.join(paper_a.ranking)}; its text calls aerodynamic loads and curve radius the dominant factors."]
    i_kx = a.factor_names.index("primary_kx")
    means = a.level_means[i_kx]
    L += [f"Mean critical speed against primary longitudinal stiffness (levels 1→5): "
          f"{', '.join(f'{m:.1f}' for m in means)} km/h — "
          f"{'decreasing' if np.all(np.diff(means) < 0) else 'not monotonically decreasing'} "
          "(paper: decreases with the stiffness)."]
    i_w = a.factor_names.index("wind_speed")
    L += [f"Mean critical speed against wind (−10.7 inner … +10.7 outer m/s): "
          f"{', '.join(f'{m:.1f}' for m in a.level_means[i_w])} km/h (paper: decreasing towards the outer rail)."]
    stable = [i + 1 for i, r in enumerate(doe.rows) if r["status"] != "critical"]
    if stable:
        L += [f"Runs {stable} had no crossing below the scan limit; their response is the limit speed."]
    L += ["", "Per run, ours beside the paper's: `tables/doe_runs.csv`.", ""]

    # 5. layouts
    L += ["## 5. Suspension layouts (R = 6000 m, cant 0.06 m)", ""]
    L += _table(["layout", "wind", "critical speed (km/h)", "frequency (Hz)"],
                [[r["layout"], r["wind"], _f(r.get("critical_speed_kmh"), "{:.1f}") if r.get("status") == "critical"
                  else f"stable up to {_f(r.get('limit_kmh'))}" if r.get("status") == "stable" else (r.get("error") or r.get("status")),
                  _f(r.get("frequency_hz"), "{:.2f}")] for r in layouts])
    L += ["", "## Timings", ""] + [f"* {k}: {v:.1f} s" for k, v in timings.items()] + [""]
    L += ["## Why the numbers differ from the paper", "",
          "* Vehicle: the paper's vehicle parameters and profiles are not published; ours are source A's with the "
          "paper's three nominal levels. Critical speeds of a linear model depend strongly on them.",
          "* Aerodynamics: the paper's coefficients (Institute of Mechanics, CAS) are unpublished; ours are a "
          "representative table. The size of the wind effect scales with C_S, C_L, C_Mx.",
          "* Contact: S1002/UIC60 1:40 at gauge 1435 mm has a contact jump on the tread at ±0.21 mm; railhunt "
          "smooths it by a quasi-elastic table (see README, Method), the paper used one-point rigid contact.",
          "* DOFs: railhunt keeps car-body and frame bounce and pitch free (DESIGN.md), so that lift and pitch "
          "moments reach the wheels; the paper's 17-DOF set fixes them (available as `--set dof_set=paper17`).", ""]
    path.write_text("\n".join(L))
    return path
