"""The studies of the paper's §3 as functions: the three wind conditions, the radius × cant grid, the
instability modes, the L25 orthogonal experiment, and a suspension-layout comparison.

Each returns plain data (and writes its case CSV when given one) so that ``railhunt reproduce``,
the single commands and a user's script share one implementation.
"""
from __future__ import annotations

from dataclasses import dataclass
import numpy as np

from .cases import WIND_SPEED, CaseRun, critical_speed_case, run_case
from .critical import root_locus
from .doe import PAPER_TABLE4, Factor, doe_cases, orthogonal_array_l25, range_analysis
from .equilibrium import KMH
from .modes import Mode, paper_mode
from .study import grid_cases, run_study
from wheelrail.contact import STACK_INDEX

WINDS = {"none": 0.0, "outer": WIND_SPEED, "inner": -WIND_SPEED}  # signed: + towards the outer rail
PAPER_CRITICAL_KMH = {"none": 329.5, "inner": 367.0, "outer": 300.0}  # paper §3.3 (R 6000 m, cant 0.06 m)
PAPER_CHANGE_PERCENT = {"outer": -8.95, "inner": 11.38}
STUDY_SCAN_KMH = {"v_min_kmh": 150.0, "v_max_kmh": 600.0, "step_kmh": 20.0}


@dataclass
class WindCondition:
    """The stability of one wind condition: the case run, the speed scan, the hunting-mode locus and mode."""

    name: str
    run: CaseRun
    locus: tuple[np.ndarray, np.ndarray]   # speeds (m/s), eigenvalues (1/s)
    mode: Mode | None

    @property
    def critical_speed_kmh(self) -> float | None:
        v = self.run.result.critical_speed
        return None if v is None else v * KMH

    def wheelset_positions(self) -> dict[str, tuple[float, float]]:
        """Per wheelset at the reported point (the critical speed): lateral shift y (m) and the local
        conicity ½·dΔr/dy there (-), which the linearization sees."""
        dofs = self.run.result.point.equilibrium.dofs
        out = {}
        for name, element in self.run.built.wheel_rail.items():
            y = dofs[f"y_w{name.removeprefix('wheelset')}"]
            out[name] = (y, 0.5 * float(element.table.spline(y, 1)[STACK_INDEX["dr"]]))
        return out


def wind_conditions(model: str, overrides: dict, radius: float, cant: float, *, winds=tuple(WINDS),
                    wind_speed: float = WIND_SPEED, scan=(150.0, 500.0, 10.0)) -> dict[str, WindCondition]:
    """Critical speed, max-real-part scan, root locus and instability mode for each wind (paper Fig. 4)."""
    out = {}
    for name in winds:
        run = run_case({"model": model, "radius": radius, "cant": cant, "wind": name, "wind_speed": wind_speed,
                        "v_min_kmh": scan[0], "v_max_kmh": scan[1], "step_kmh": scan[2], **overrides})
        p = run.result.point
        locus = root_locus(run.result.scan, p.eigenvalue, p.speed)
        mode = paper_mode(p, run.built.paper_dofs) if run.result.status == "critical" else None
        out[name] = WindCondition(name, run, locus, mode)
    return out


def equivalent_conicity_of(model: str, overrides: dict, amplitude: float = 3e-3) -> float:
    """EN 15302 equivalent conicity (-) of the model's profile pair at ``amplitude`` (m), rigid contact."""
    from vehicle.contact import contact_tables_for
    from vehicle.model import load_model
    from wheelrail.conicity import conicity_from_table

    contact = load_model(model, {**overrides, "contact": "profiles", "contact_blend": "rigid"}).spec.contact
    return float(conicity_from_table(contact_tables_for(contact, 1.0)[1], [amplitude])[0])


def sweep(model: str, overrides: dict, axes: dict, *, csv_path=None, jobs=1, executor=None, progress=True,
          desc="sweep") -> list[dict]:
    """Critical speed over the Cartesian product of ``axes`` (name → values; names as in a case of
    stability.cases: 'radius', 'cant', 'wind' (names), 'wind_speed', 'layout' or any model parameter);
    the last axis varies fastest; one CSV row per case."""
    cases = [{"model": model, **STUDY_SCAN_KMH, **overrides, **combo} for combo in grid_cases(**axes)]
    return run_study(critical_speed_case, cases, csv_path=csv_path, jobs=jobs, executor=executor,
                     progress=progress, desc=desc)


def grid_study(model: str, overrides: dict, radii, cants, winds=tuple(WINDS), **study) -> list[dict]:
    """Critical speed over wind × cant × radius (paper Figs. 5–9)."""
    axes = {"wind": list(winds), "cant": [float(h) for h in cants], "radius": [float(r) for r in radii]}
    return sweep(model, overrides, axes, desc="radius × cant × wind", **study)


def grid_table(rows: list[dict], radii, cants, wind: str) -> np.ndarray:
    """(n_cant, n_radius) critical speeds (km/h; NaN = stable up to v_max or failed) of one wind."""
    table = np.full((len(cants), len(radii)), np.nan)
    for row in rows:
        if row.get("wind") == wind and row.get("critical_speed_kmh") is not None:
            table[list(cants).index(row["cant"]), list(radii).index(row["radius"])] = row["critical_speed_kmh"]
    return table


@dataclass
class DoeResult:
    factors: tuple[Factor, ...]
    levels: np.ndarray
    rows: list[dict]
    response: np.ndarray           # km/h, per run
    analysis: object               # doe.RangeAnalysis


def orthogonal_experiment(model: str, overrides: dict, *, factors=PAPER_TABLE4, csv_path=None, jobs=1,
                          executor=None, progress=True) -> DoeResult:
    """The paper's L25(5⁶) experiment (Table 5) and its range analysis (Figs. 16–19).

    A run without a critical speed below v_max gets v_max as its response (stated in the report)."""
    levels = orthogonal_array_l25()
    cases = [{"model": model, **STUDY_SCAN_KMH, **overrides, **case} for case in doe_cases(factors, levels)]
    rows = run_study(critical_speed_case, cases, csv_path=csv_path, jobs=jobs, executor=executor,
                     progress=progress, desc="L25 orthogonal experiment")
    failed = [i + 1 for i, r in enumerate(rows) if r.get("error")]
    if failed:
        raise RuntimeError(f"orthogonal experiment: runs {failed} failed: {rows[failed[0] - 1]['error']}")
    response = np.array([r["critical_speed_kmh"] if r["critical_speed_kmh"] is not None else r["limit_kmh"]
                         for r in rows], dtype=float)
    analysis = range_analysis(levels, response, [f.name for f in factors])
    return DoeResult(tuple(factors), levels, rows, response, analysis)


def layout_comparison(model: str, overrides: dict, layouts, radius: float, cant: float, winds=tuple(WINDS),
                      **study) -> list[dict]:
    """The same critical-speed study over several suspension layouts of one vehicle."""
    axes = {"layout": list(layouts), "wind": list(winds)}
    return sweep(model, {**overrides, "radius": radius, "cant": float(cant)}, axes, desc="layouts", **study)


def percent_change(value, reference):
    """100·(value/reference − 1), NaN where either is missing."""
    return 100.0 * (np.asarray(value, dtype=float) / np.asarray(reference, dtype=float) - 1.0)
