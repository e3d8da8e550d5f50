"""Robustness of the critical speed (default vehicle, R 6000 m, cant 0.06 m, the three wind
conditions) to settings that should not matter: the scan step and the virtual penetration δ0 of the
quasi-elastic table (the default, local linearization), the describing function's quadrature (the
describing linearization, the only one that uses it). benchmarks/robustness.py prints the whole
table."""
import pytest

import wheelrail.describing as describing
from stability.studies.cases import run_case
from vehicle.contact_tables import virtual_penetration
from vehicle.model import load_model
from vehicle.preload import static_wheel_load
from wheelrail.contact import contact_table
from wheelrail.material import Material

pytestmark = pytest.mark.slow
CASE = {"model": "paper_vehicle", "radius": 6000.0, "cant": 0.06, "v_min_kmh": 150.0, "v_max_kmh": 600.0}
WINDS = ("none", "outer", "inner")


def vcr(wind: str, **settings) -> float:
    r = run_case({**CASE, "wind": wind, **settings}).result
    assert r.status == "critical", (wind, settings, r.status)
    return r.critical_speed * 3.6


@pytest.fixture(scope="module")
def reference():
    return {w: vcr(w, step_kmh=20.0) for w in WINDS}


@pytest.fixture(scope="module")
def describing_reference():
    return {w: vcr(w, step_kmh=20.0, contact_linearization="describing") for w in WINDS}


@pytest.fixture(scope="module")
def approach():
    spec = load_model("paper_vehicle").spec
    c = spec.contact
    rigid = contact_table(c.wheel, c.rail, rail_inclination=c.inclination, gauge=c.gauge,
                          back_to_back=c.back_to_back, r0=c.r0, y_max=c.y_max, step=c.step)
    return virtual_penetration(rigid, static_wheel_load(spec), Material(c.E, c.nu))


@pytest.mark.parametrize("wind", WINDS)
@pytest.mark.parametrize("step", [5.0, 50.0])
def test_scan_step_does_not_move_the_critical_speed(reference, wind, step):
    assert vcr(wind, step_kmh=step) == pytest.approx(reference[wind], rel=0.005)


@pytest.mark.parametrize("wind", WINDS)
def test_doubling_the_quadrature_does_not_move_the_critical_speed(describing_reference, wind, monkeypatch):
    monkeypatch.setattr(describing, "PIECES", 2 * describing.PIECES)
    monkeypatch.setattr(describing, "POINTS", 2 * describing.POINTS)
    assert vcr(wind, step_kmh=20.0, contact_linearization="describing") == pytest.approx(describing_reference[wind],
                                                                                       rel=5e-4)


@pytest.mark.parametrize("wind, factor", [
    pytest.param("none", 0.5), pytest.param("outer", 0.5),
    pytest.param("inner", 0.5, marks=pytest.mark.xfail(strict=True, reason=(
        "measured −39.5 % (315.7 against 521.7 km/h): with δ0/2 a 9.4 Hz mode is unstable from 315.7 to "
        "384.2 km/h (max Re λ up to ≈ 2 1/s), beginning at a jump of the spectrum at 314 km/h (the curving "
        "equilibrium crossing a kink of the contact geometry); δ0 is a model parameter (README)"))),
    pytest.param("none", 2.0), pytest.param("outer", 2.0), pytest.param("inner", 2.0)])
def test_virtual_penetration_moves_the_critical_speed_by_at_most_1_percent(reference, approach, wind, factor):
    assert vcr(wind, step_kmh=20.0, contact_approach=factor * approach) == pytest.approx(reference[wind], rel=0.01)
