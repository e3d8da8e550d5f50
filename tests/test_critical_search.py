"""The critical-speed search: statuses that tell the truth, the interval up to an equilibrium limit,
windows narrower than the scan step. Synthetic max Re λ(V) for the search logic, the default vehicle
for the two cases the issue measured."""
import numpy as np
import pytest
import scipy.optimize

from stability.numerics import critical
from stability.studies.cases import run_case
from stability.numerics.equilibrium import KMH, EquilibriumError
from stability.numerics.linear import ContactLinearization, Eigen
from wheelrail.element import AmplitudeRangeError


def synthetic(monkeypatch, max_real, limit_kmh=None, amplitude_limit_kmh=None):
    """critical.stability_at replaced by max_real(V in km/h) — a float (one mode at 3.2 Hz) or the
    candidate modes' eigenvalues (Im λ > 0); no equilibrium above limit_kmh, no describing function
    above amplitude_limit_kmh."""
    calls = []

    def fake(built, v, U_y=0.0, **_):
        calls.append(v * KMH)
        if limit_kmh is not None and v * KMH > limit_kmh:
            raise EquilibriumError("no equilibrium", converged=None, failed=(v, U_y), residual=1e3)
        if amplitude_limit_kmh is not None and v * KMH > amplitude_limit_kmh:
            raise AmplitudeRangeError("y0 ± A leaves the contact table")
        modes = max_real(v * KMH)
        modes = np.atleast_1d(modes if np.iscomplexobj(modes) else complex(modes, 20.0))
        e = Eigen(np.concatenate([modes, modes.conj()]), None, [])
        k = e.least_damped()
        return critical.SpeedPoint(v, float(e.values[k].real), complex(e.values[k]), -np.inf, e, None,
                                   ContactLinearization("describing", 3e-3))

    monkeypatch.setattr(critical, "stability_at", fake)
    return calls


def test_a_window_narrower_than_the_step_is_found(monkeypatch):
    """A bump of max Re λ that is positive only between 303 and 313 km/h, below zero at every scan speed."""
    def bump(v):
        return -0.5 + 0.8 * np.exp(-(((v - 308.0) / 6.0) ** 2))
    synthetic(monkeypatch, bump)
    r = critical.critical_speed(None, v_min=100 / KMH, v_max=600 / KMH, step=20 / KMH)
    exact = 308.0 - 6.0 * np.sqrt(np.log(0.8 / 0.5))
    assert r.status == "critical"
    assert r.critical_speed * KMH == pytest.approx(exact, abs=0.01)
    assert [c[1] for c in r.crossings] == ["unstable", "stable"]


def kink(v):
    """A hunting mode (4.5 Hz) crossing at 310.85 km/h through a less damped mode (0.43 Hz) at −0.25 1/s."""
    return np.array([complex(-0.25, 2.7), complex(0.4 * (v - 310.85), 28.0)])


def test_the_onset_is_refined_on_the_mode_that_becomes_unstable(monkeypatch):
    """max Re λ has a kink where the hunting mode overtakes the flat one: Brent's method on the
    hunting mode's own real part needs fewer speeds than on max Re λ, for the same onset."""
    counts, speeds = [], []
    for refine in (critical._refine_onset, lambda at, lo, hi, xtol: scipy.optimize.brentq(
            lambda v: at(v).max_real, lo, hi, xtol=xtol)):
        monkeypatch.setattr(critical, "_refine_onset", refine)
        calls = synthetic(monkeypatch, kink)
        r = critical.critical_speed(None, v_min=100 / KMH, v_max=600 / KMH, step=20 / KMH)
        counts.append(len(calls))
        speeds.append(r.critical_speed * KMH)
    assert speeds == pytest.approx([310.85, 310.85], abs=0.01)
    assert counts[0] < counts[1]


def test_the_kink_does_not_make_the_search_bisect_far_below_it(monkeypatch):
    """The Lipschitz refinement narrows the onset interval (300–320 km/h) before the ones below it:
    then the steep slope is local to the onset, and 280–300 km/h, flat, is not bisected."""
    calls = synthetic(monkeypatch, kink)
    critical.critical_speed(None, v_min=100 / KMH, v_max=600 / KMH, step=20 / KMH)
    assert not [v for v in calls if v < 300.0 and not np.isclose(v % 20.0, 0.0, atol=1e-6) and
                not np.isclose(v % 20.0, 20.0, atol=1e-6)]


def test_a_mode_that_crosses_first_is_not_missed(monkeypatch):
    """In the last bracket the mode least damped at its upper end (A, crossing at 309.6 km/h) is not
    the one that crosses first (B, at 309.0): the onset is B's."""
    synthetic(monkeypatch, lambda v: np.array([complex(5.0 * (v - 309.6), 25.0), complex(0.5 * (v - 309.0), 60.0)]))
    r = critical.critical_speed(None, v_min=100 / KMH, v_max=600 / KMH, step=20 / KMH)
    assert r.status == "critical" and r.critical_speed * KMH == pytest.approx(309.0, abs=0.01)
    assert r.frequency_hz == pytest.approx(60.0 / (2 * np.pi))


def test_a_cut_scan_is_never_stable(monkeypatch):
    synthetic(monkeypatch, lambda v: -0.3, limit_kmh=433.0)
    r = critical.critical_speed(None, v_min=100 / KMH, v_max=600 / KMH, step=50 / KMH)
    assert r.status == "equilibrium_limit"
    assert r.limit[0] * KMH == pytest.approx(433.0, abs=2.5)
    assert "Newton did not converge" in r.limit[1]
    assert r.to_dict()["no_equilibrium_above_kmh"] < 600


def test_the_interval_up_to_the_limit_is_examined(monkeypatch):
    """Onset at 420 km/h, between the last scan speed (400) and the equilibrium limit (433)."""
    calls = synthetic(monkeypatch, lambda v: 0.01 * (v - 420.0), limit_kmh=433.0)
    r = critical.critical_speed(None, v_min=100 / KMH, v_max=600 / KMH, step=100 / KMH)
    assert r.status == "critical" and r.critical_speed * KMH == pytest.approx(420.0, abs=0.01)
    assert r.limit is not None and max(calls) > 433.0


def test_stable_means_examined_up_to_v_max(monkeypatch):
    synthetic(monkeypatch, lambda v: -0.3 - 1e-4 * v)
    r = critical.critical_speed(None, v_min=100 / KMH, v_max=600 / KMH, step=50 / KMH)
    assert r.status == "stable" and r.limit is None and r.scan[-1].speed * KMH == pytest.approx(600.0)


DEFAULT = {"model": "paper_vehicle", "radius": 6000.0, "cant": 0.06}


def test_vehicle_equilibrium_limit_is_reported():
    """The default vehicle, local linearization, no wind, scan 400–600 km/h in 50 km/h steps: its
    equilibrium ends (wheelsets 2 and 4 at the flange) and the reason is reported; the unstable window
    465.5–479.8 km/h, narrower than the step and opened where the trailing wheelsets' local conicity
    jumps (the equilibrium crosses a kink of the contact table), is found as a 5 km/h scan finds it
    (the periodic solutions start there: tests/test_limit_cycles.py)."""
    r = run_case({**DEFAULT, "wind": "none", "contact_linearization": "local",
                  "v_min_kmh": 400, "v_max_kmh": 600, "step_kmh": 50}).result
    fine = run_case({**DEFAULT, "wind": "none", "contact_linearization": "local",
                     "v_min_kmh": 400, "v_max_kmh": 600, "step_kmh": 5}).result
    assert 450 < r.limit[0] * KMH < 600
    assert "flange contact" in r.limit[1] and "Newton" in r.limit[1]
    assert r.status == fine.status == "critical"
    assert r.critical_speed * KMH == pytest.approx(fine.critical_speed * KMH, abs=0.02)
    assert [kind for _, kind, _ in r.crossings[:2]] == ["unstable", "stable"]


def test_vehicle_coarse_scan_finds_the_onset_below_the_limit():
    """Describing mode, no wind: a scan 330, 490 km/h whose second speed has no equilibrium finds
    the onset between 330 km/h and the limit, equal to a 20 km/h scan's."""
    coarse = run_case({**DEFAULT, "wind": "none", "v_min_kmh": 330, "v_max_kmh": 600, "step_kmh": 160}).result
    fine = run_case({**DEFAULT, "wind": "none", "v_min_kmh": 150, "v_max_kmh": 600, "step_kmh": 20}).result
    assert coarse.status == fine.status == "critical"
    assert coarse.critical_speed * KMH == pytest.approx(fine.critical_speed * KMH, abs=0.02)
    assert coarse.critical_speed * KMH < coarse.limit[0] * KMH


def test_a_scan_with_too_many_speeds_is_refused_before_computing(monkeypatch):
    calls = synthetic(monkeypatch, lambda v: -0.3)
    with pytest.raises(ValueError, match="more than 1000"):
        critical.critical_speed(None, v_min=100 / KMH, v_max=600 / KMH, step=0.1 / KMH)
    assert calls == []


def test_a_scan_cut_by_the_describing_function_is_an_amplitude_limit(monkeypatch):
    synthetic(monkeypatch, lambda v: -0.3, amplitude_limit_kmh=380.0)
    r = critical.critical_speed(None, v_min=100 / KMH, v_max=600 / KMH, step=50 / KMH)
    assert r.status == "amplitude_limit"
    assert r.limit[0] * KMH == pytest.approx(350.0) and "describing function cannot be formed" in r.limit[1]


def test_local_window_on_a_steep_part_of_the_table_does_not_depend_on_the_step():
    """Inner wind, the quasi-elastic table's virtual penetration doubled: the trailing wheelsets'
    local conicity sweeps from 0.25 to 1.3 between 524 and 528 km/h, away from any break of the
    table, and opens the window 525.1–532 km/h; a 20 km/h scan finds it as a 5 km/h one does (it
    reported 'stable' before the conicity search)."""
    case = {**DEFAULT, "wind": "inner", "contact_linearization": "local", "contact_approach": 5.38e-5,
            "v_min_kmh": 150, "v_max_kmh": 600}
    coarse = run_case({**case, "step_kmh": 20}).result
    fine = run_case({**case, "step_kmh": 5}).result
    assert coarse.status == fine.status == "critical"
    assert coarse.critical_speed * KMH == pytest.approx(fine.critical_speed * KMH, abs=0.05)
    assert 520 < fine.critical_speed * KMH < 530
