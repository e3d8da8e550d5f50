"""The periodic-orbit machinery on systems with known orbits: the Bautin (generalized Hopf) normal
form, whose subcritical Hopf point at μ = 0 turns at a fold at μ = −1/4, and van der Pol."""
import numpy as np
import pytest

from stability.numerics.orbits import (ContinuationOptions, FunctionSystem, branch_from_hopf, continue_branch,
                                       periodic_orbit, trapezoidal, velocity_section)

OMEGA = 2 * np.pi          # rad/s: period 1 s


def bautin(x, V):
    """ṙ = r(μ + r² − r⁴), θ̇ = ω with μ = V − 1 (Hopf at V = 1, fold at V = 0.75, r = 1/√2)."""
    g = V - 1 + x @ x - (x @ x) ** 2
    return np.array([g * x[0] - OMEGA * x[1], g * x[1] + OMEGA * x[0]])


def bautin_jacobian(x, V):
    r2 = x @ x
    g = V - 1 + r2 - r2**2
    dg = (2 - 4 * r2) * x                   # ∂g/∂x
    return np.array([[g + x[0] * dg[0], x[0] * dg[1] - OMEGA], [x[1] * dg[0] + OMEGA, g + x[1] * dg[1]]])


def bautin_system(jacobian=True):
    return FunctionSystem(bautin, 2, bautin_jacobian if jacobian else None, names=["x", "y"],
                          amplitude_function=lambda tr: np.sqrt(np.max(np.sum(tr**2, axis=1))))


def exact_radius(V, stable=True):
    mu = V - 1
    return np.sqrt((1 + (1 if stable else -1) * np.sqrt(1 + 4 * mu)) / 2)


def richardson(value_n, value_2n):
    """The h² error of the trapezoidal rule removed."""
    return (4 * value_2n - value_n) / 3


def test_trapezoidal_sensitivities_equal_finite_differences():
    system = bautin_system()
    x0, T, V = np.array([0.9, 0.1]), 1.03, 0.9
    flow = trapezoidal(system, x0, T, V, 100, sensitivities=True)
    h = 1e-6
    for j in range(2):
        e = np.zeros(2)
        e[j] = h
        column = (trapezoidal(system, x0 + e, T, V, 100).end - trapezoidal(system, x0 - e, T, V, 100).end) / (2 * h)
        np.testing.assert_allclose(flow.monodromy[:, j], column, rtol=1e-6, atol=1e-8)
    dT = (trapezoidal(system, x0, T + h, V, 100).end - trapezoidal(system, x0, T - h, V, 100).end) / (2 * h)
    dV = (trapezoidal(system, x0, T, V + h, 100).end - trapezoidal(system, x0, T, V - h, 100).end) / (2 * h)
    np.testing.assert_allclose(flow.d_period, dT, rtol=1e-6, atol=1e-8)
    np.testing.assert_allclose(flow.d_speed, dV, rtol=1e-5, atol=1e-7)


def test_a_guided_run_is_the_same_run_with_fewer_right_hand_sides():
    """A guide (a run from a nearby start) only predicts: the states and the sensitivities are those
    of the unguided run within the steps' Newton tolerance (× the 100 steps), with fewer evaluations
    of F."""
    from stability.numerics.orbits.flow import TOLERANCE
    calls = []
    system = FunctionSystem(lambda x, V: calls.append(1) or bautin(x, V), 2, bautin_jacobian)
    x0, T, V = np.array([0.9, 0.1]), 1.03, 0.9
    guide = trapezoidal(system, x0, T * (1 + 1e-6), V, 100)
    for sensitivities in (False, True):
        calls.clear()
        unguided = trapezoidal(system, x0 + 1e-7, T, V, 100, sensitivities=sensitivities)
        evaluations = len(calls)
        calls.clear()
        guided = trapezoidal(system, x0 + 1e-7, T, V, 100, sensitivities=sensitivities, guide=guide)
        assert len(calls) < 0.8 * evaluations, (len(calls), evaluations)
        np.testing.assert_allclose(guided.trajectory, unguided.trajectory, rtol=0, atol=100 * TOLERANCE)
        if sensitivities:
            np.testing.assert_allclose(guided.monodromy, unguided.monodromy, rtol=1e-8)
    with pytest.raises(ValueError, match="guide: a run of 100 steps, this one has 50"):
        trapezoidal(system, x0, T, V, 50, guide=guide)


def test_a_fold_bounds_the_stable_orbits_whose_crossing_is_its_own():
    """The orbits next to a fold may read unstable (their multipliers at 1 split by the monodromy's
    error): a stable orbit within FOLD_ORBITS of the fold's bracket makes the fold the lowest stable
    speed; one further away does not."""
    from stability.numerics.orbits import Branch
    from stability.numerics.orbits.continuation import FOLD_ORBITS, SpecialPoint

    def branch(stable):
        speeds = [5.0, 4.0, 3.0, 2.1, 2.05, 2.2, 2.4, 2.6, 2.8, 3.0]      # a fold between orbits 3 and 4
        data = {"orbits": [{"x0": [0.0], "period": 1.0, "speed": v, "steps": 10, "multipliers":
                            [[0.5 if i in stable else 1.01, 0.0]], "trivial_error": 0.0, "iterations": 1,
                            "residual": 0.0, "amplitude": 1.0} for i, v in enumerate(speeds)],
                "points": [], "end_reason": "", "end_kind": ""}
        b = Branch.from_dict(data)
        b.points.append(SpecialPoint("fold", 2.0, 1.0, 1.0, (2.1, 2.05), True, 3))
        return b

    assert branch(range(4 + FOLD_ORBITS, 10)).lowest_stable_speed() == 2.0
    assert branch(range(5 + FOLD_ORBITS, 10)).lowest_stable_speed() == 2.6
    assert branch(range(0, 4 - FOLD_ORBITS)).lowest_stable_speed() == 2.0
    assert branch(range(0, 3 - FOLD_ORBITS)).lowest_stable_speed() == 5.0
    assert branch([]).lowest_stable_speed() is None


def test_stable_orbit_of_the_normal_form_period_radius_and_multipliers():
    V = 0.9
    orbits = [periodic_orbit(bautin_system(), [0.95, 0.0], 1.0, V, steps=n, section=velocity_section(1, 2))
              for n in (400, 800)]
    r_exact = exact_radius(V)
    radius = [np.sqrt(o.x0 @ o.x0) for o in orbits]
    # the radial equation is integrated exactly enough that only the shooting tolerance shows
    assert all(abs(r - r_exact) < 1e-7 for r in radius)
    # the period is second order: the error falls 4× when the step halves; extrapolated it is < 1e-6
    errors = [o.period - 1.0 for o in orbits]
    assert errors[0] / errors[1] == pytest.approx(4, rel=0.01)
    assert abs(richardson(orbits[0].period, orbits[1].period) - 1.0) < 1e-6
    for o in orbits:
        assert o.trivial_error < 1e-8        # rotation-equivariant map: the trivial multiplier is exactly 1
        mu = np.exp(2 * r_exact**2 - 4 * r_exact**4)       # exp(T·d(r g)/dr), T = 1
        assert o.multipliers[0].real == pytest.approx(mu, rel=2e-4)
        assert o.stable


def test_finite_difference_jacobian_gives_the_same_orbit():
    a = periodic_orbit(bautin_system(True), [0.95, 0.0], 1.0, 0.9, steps=200)
    b = periodic_orbit(bautin_system(False), [0.95, 0.0], 1.0, 0.9, steps=200)
    np.testing.assert_allclose(b.x0, a.x0, atol=1e-9)
    assert b.period == pytest.approx(a.period, rel=1e-9)


@pytest.fixture(scope="module")
def hopf_branch():
    options = ContinuationOptions(ds=0.1, ds_max=0.3, speed_range=(0.5, 1.5), max_points=60, steps=100)
    return branch_from_hopf(bautin_system(), [0.0, 0.0], 1.0, np.array([1.0, -1j]), OMEGA, 0.05, options=options)


def test_branch_from_the_hopf_point_is_on_the_exact_curve(hopf_branch):
    b = hopf_branch
    assert b.points[0].kind == "hopf"
    assert len(b.orbits) > 10
    for o, a in zip(b.orbits, b.amplitudes):
        mu = o.speed - 1
        assert mu == pytest.approx(a**4 - a**2, abs=1e-6)          # μ = r⁴ − r²
    unstable_small = [o for o, a in zip(b.orbits, b.amplitudes) if a**2 < 0.45]
    stable_large = [o for o, a in zip(b.orbits, b.amplitudes) if a**2 > 0.55]
    assert unstable_small and not any(o.stable for o in unstable_small)
    assert stable_large and all(o.stable for o in stable_large)


def test_fold_located(hopf_branch):
    folds = hopf_branch.special("fold")
    assert len(folds) == 1
    fold = folds[0]
    assert fold.converged
    assert fold.bracket[0] != fold.bracket[1]
    # the radial motion is integrated exactly (see above): the fold is exact up to the tolerances
    assert fold.speed == pytest.approx(0.75, abs=1e-7)
    assert fold.amplitude == pytest.approx(np.sqrt(0.5), abs=1e-4)
    assert hopf_branch.lowest_stable_speed() == pytest.approx(fold.speed)


def test_continuation_from_an_orbit_in_both_directions():
    system = bautin_system()
    options = ContinuationOptions(ds=0.1, ds_max=0.3, speed_range=(0.5, 1.2), max_points=40, steps=100,
                                  amplitude_min=0.05)
    start = periodic_orbit(system, [0.95, 0.0], 1.0, 0.9, steps=100)
    up = continue_branch(system, start, direction=+1, options=options)
    down = continue_branch(system, start, direction=-1, options=options)
    assert up.speeds[1] > 0.9 > down.speeds[1]
    assert "left the range" in up.end_reason
    # down the stable branch, through the fold, up the unstable one back to the Hopf point
    assert len(down.special("fold")) == 1
    hopf = down.special("hopf")
    assert len(hopf) == 1 and hopf[0].speed == pytest.approx(1.0, abs=0.01)


def test_van_der_pol_period_and_amplitude():
    """x'' − ε(1 − x²)x' + x = 0 at ε = 1: T = 6.6632868593231, max x = 2.0086198608748."""
    def vdp(x, eps):
        return np.array([x[1], eps * (1 - x[0] ** 2) * x[1] - x[0]])
    system = FunctionSystem(vdp, 2, names=["x", "v"])
    orbits = [periodic_orbit(system, [2.0, 0.0], 6.6, 1.0, steps=n, section=velocity_section(1, 2)) for n in (800, 1600)]
    assert abs(richardson(*(o.period for o in orbits)) - 6.6632868593231) < 1e-6 * 6.66
    assert abs(richardson(*(o.x0[0] for o in orbits)) - 2.0086198608748) < 1e-6 * 2
    # the trapezoidal map is the exact flow of a modified field (backward error analysis): its
    # orbit keeps the trivial multiplier at 1 up to the shooting tolerance, at any step
    assert all(o.trivial_error < 1e-8 for o in orbits)
    assert all(o.stable for o in orbits)


def test_an_unrefined_fold_lies_beyond_its_bracket(monkeypatch):
    """Without the secant, a fold's speed comes from the tangents at the orbits on either side: below
    both of them (a minimum of V), near the exact 0.75."""
    from stability.numerics.orbits import continuation

    monkeypatch.setattr(continuation, "REFINE_ITERATIONS", 0)
    options = ContinuationOptions(ds=0.1, ds_max=0.3, speed_range=(0.5, 1.5), max_points=30, steps=100)
    fold = branch_from_hopf(bautin_system(), [0.0, 0.0], 1.0, np.array([1.0, -1j]), OMEGA, 0.05,
                            options=options).special("fold")[0]
    assert not fold.converged
    assert fold.speed <= min(fold.bracket)
    assert fold.speed == pytest.approx(0.75, abs=2e-3)
    assert abs(fold.speed - 0.75) < abs(min(fold.bracket) - 0.75)


def test_branch_survives_a_round_trip_through_json():
    import json

    options = ContinuationOptions(ds=0.1, ds_max=0.3, speed_range=(0.5, 1.5), max_points=12, steps=100)
    branch = branch_from_hopf(bautin_system(), [0.0, 0.0], 1.0, np.array([1.0, -1j]), OMEGA, 0.05, options=options)
    from stability.numerics.orbits import Branch
    again = Branch.from_dict(json.loads(json.dumps(branch.to_dict(states=True))))
    np.testing.assert_array_equal(again.speeds, branch.speeds)
    assert again.amplitudes == branch.amplitudes
    assert list(again.stable) == list(branch.stable)
    assert [p.to_dict() for p in again.points] == [p.to_dict() for p in branch.points]
    assert again.lowest_stable_speed() == branch.lowest_stable_speed()
