"""The Cooperrider bogie (models/cooperrider.py) on the periodic-orbit machinery: the Hopf speed of
the linearization against an independent eigenvalue computation, the subcritical branch with its
fold at the flange, and brute-force time integration by an independent integrator (scipy's LSODA)."""
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import scipy.optimize
from scipy.integrate import solve_ivp

import models.cooperrider as cp

ROOT = Path(__file__).resolve().parents[1]
P = cp.DEFAULT
F, JAC = cp.fast_functions(P)
INTEGRATOR = dict(method="LSODA", rtol=1e-9, atol=1e-11, max_step=0.005)    # max_step ≪ a flange contact (≥ 13 ms)


def finite_difference_jacobian(f, x, steps):
    """∂f/∂x by central differences, column j with the step steps[j] (independent of the machinery's)."""
    x = np.asarray(x, dtype=float)
    columns = []
    for j, h in enumerate(steps):
        e = np.zeros_like(x)
        e[j] = h
        columns.append((f(x + e) - f(x - e)) / (2 * h))
    return np.column_stack(columns)


def nonlinear_jacobian_at_rest(V, step=1e-10):
    """∂ẋ/∂x of the written equations (cp.rhs) at x = 0 by central differences. The step is tiny
    because the creep law's |ξ|ξ term makes a central difference err by O(step) there."""
    return finite_difference_jacobian(lambda x: cp.rhs(x, V, P), np.zeros(14), np.full(14, step))


def integrate(V, x0, duration, **kw):
    return solve_ivp(lambda t, x: F(x, V), (0.0, duration), np.asarray(x0, dtype=float), dense_output=True,
                     **{**INTEGRATOR, **kw})


def envelope(sol, t0, t1, samples=20001):
    """max |q1| (m) over [t0, t1] from the dense output."""
    return float(np.max(np.abs(sol.sol(np.linspace(t0, t1, samples))[0])))


def frequency(sol, t0, t1):
    """Mean frequency (Hz) of the upward zero crossings of q1 in [t0, t1]."""
    t = np.linspace(t0, t1, 200001)
    y = sol.sol(t)[0]
    k = np.where((y[:-1] < 0) & (y[1:] >= 0))[0]
    crossings = t[k] - y[k] * (t[k + 1] - t[k]) / (y[k + 1] - y[k])
    return 1.0 / float(np.mean(np.diff(crossings)))


# --- the equations ---------------------------------------------------------------------------------

def test_fast_functions_are_the_written_equations():
    rng = np.random.default_rng(3)
    states = [rng.normal(size=14) * cp.SCALE * s for s in (1e-3, 0.3, 1.0, 2.0)]
    states.append(np.r_[0.012, 0.002, -0.011, -0.001, 0.0, 0.0, 0.0, 0.3, -0.2, 0.2, 0.1, 0, 0, 0])  # both flanges
    states.append(np.r_[0.0, 0.05, 0.0, -0.04, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0])        # saturated creep (u ≥ 3)
    for V in (20.0, 60.0):
        for x in states:
            ref = cp.rhs(x, V, P)
            np.testing.assert_allclose(F(x, V), ref, rtol=1e-12, atol=1e-12 * np.max(np.abs(ref)))
            # the analytic Jacobian against central differences (states off the flange's kink)
            fd = finite_difference_jacobian(lambda y: cp.rhs(y, V, P), x, 1e-7 * np.maximum(np.abs(x), cp.SCALE))
            np.testing.assert_allclose(JAC(x, V), fd, atol=1e-6 * np.max(np.abs(fd)))


def test_the_linearization_is_the_nonlinear_jacobian_at_rest():
    for V in (30.0, 53.7, 80.0):
        A = cp.linear_jacobian(V, P)
        np.testing.assert_allclose(nonlinear_jacobian_at_rest(V), A, atol=1e-6 * np.max(np.abs(A)))
        np.testing.assert_allclose(cp.jacobian(np.zeros(14), V, P), A, atol=1e-9 * np.max(np.abs(A)))


# --- the Hopf point --------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def hopf():
    return cp.hopf_point(P)


def test_hopf_speed_against_the_eigenvalues_of_the_nonlinear_jacobian(hopf):
    def max_real(V):
        return np.linalg.eigvals(nonlinear_jacobian_at_rest(V)).real.max()
    # the sign changes there (a one-part-in-10⁴ bracket: the real part's slope is ≈ 0.1 s⁻¹ per m/s)
    assert max_real(hopf.speed * (1 - 1e-4)) < 0 < max_real(hopf.speed * (1 + 1e-4))
    # and a root found from these eigenvalues agrees (the FD step's O(1e-10) error moves it < 1e-5 m/s)
    independent = scipy.optimize.brentq(max_real, 40.0, 60.0, xtol=1e-9)
    assert independent == pytest.approx(hopf.speed, abs=1e-5)
    # stable below (the grid's first crossing is the lowest)
    assert all(cp.max_real_part(V, P) < 0 for V in np.linspace(5.0, hopf.speed * 0.999, 30))
    lam = np.linalg.eigvals(cp.linear_jacobian(hopf.speed, P))
    critical = lam[np.argmin(np.abs(lam - 1j * hopf.omega))]
    assert abs(critical.real) < 1e-8 and critical.imag == pytest.approx(hopf.omega, rel=1e-12)


def test_hopf_speed_value_and_the_docstring(hopf):
    # this reconstruction's number, and what the module doc says about it and the published 68.66 m/s
    assert hopf.speed == pytest.approx(53.70975, abs=1e-4)
    assert hopf.frequency_hz == pytest.approx(3.1452, abs=1e-4)
    doc = cp.__doc__
    assert f"{hopf.speed:.3f} m/s" in doc
    assert f"{68.66 - hopf.speed:.2f} m/s" in doc and f"{100 * (68.66 - hopf.speed) / 68.66:.1f} %" in doc


# --- the branch ------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def branch(hopf):
    return cp.hopf_branch(P, hopf=hopf)


@pytest.fixture(scope="module")
def fold(branch):
    assert len(branch.special("fold")) == 1, [p.kind for p in branch.points]
    return cp.refine_fold(branch, P)


def test_branch_starts_at_the_hopf_point_and_is_subcritical(branch, fold, hopf):
    first = branch.orbits[0]
    assert branch.amplitudes[0] < 1e-4                      # < 0.1 mm: on the linear mode
    assert first.speed == pytest.approx(hopf.speed, abs=0.01)
    assert first.frequency_hz == pytest.approx(hopf.frequency_hz, rel=1e-3)
    assert branch.speeds[1] < hopf.speed                   # subcritical: to lower speeds
    assert fold.speed < hopf.speed - 1.0
    # the fold is where the cycles reach the flange (less than 0.5 mm into it)
    assert P.delta < fold.amplitude < P.delta + 5e-4
    # this model's values (the module doc): 52.0108 m/s at 200, 400 and 800 steps to ±1.5e-4 m/s
    assert fold.speed == pytest.approx(52.0108, abs=1e-3)
    assert fold.frequency_hz == pytest.approx(3.0078, abs=1e-3)
    # the coarse branch's own fold agrees to its bracket
    coarse = branch.special("fold")[0]
    assert fold.speed <= min(coarse.bracket) + 1e-6
    assert coarse.speed == pytest.approx(fold.speed, abs=0.05)
    # the stable branch comes back past the Hopf speed to the top of the range
    assert branch.speeds[-1] > cp.STABLE_SPEED
    assert branch.lowest_stable_speed() == pytest.approx(fold.speed, abs=0.05)


# within ≈ 0.06 mm of the fold's amplitude the fold's multiplier (≈ 1) carries the kink's noise
# (±0.05 at 200 steps: the fine branch's multipliers there read 0.97, 1.03, 0.99, 1.03 in turn):
# orbits closer than this to the fold are not judged stable or unstable
NEAR_FOLD = 1e-4     # m of max |q1|


def test_stability_along_the_branch(branch, fold):
    k = cp.fold_index(branch)
    small, large = branch.orbits[:k], branch.orbits[k:]
    assert len(small) > 10 and len(large) > 8
    # the small-amplitude cycles between the Hopf point and the fold: saddles, one real μ > 1
    for o, a in zip(small, branch.amplitudes[:k]):
        if a < fold.amplitude - NEAR_FOLD:
            assert not o.stable
            mu = o.multipliers[0]
            assert abs(mu.imag) < 1e-9 and mu.real > 1
    # the flange-contact cycles are stable: every nontrivial multiplier inside the unit circle
    judged = [o for o, a in zip(large, branch.amplitudes[k:]) if a > fold.amplitude + NEAR_FOLD]
    assert len(judged) >= 8
    assert all(o.stable and np.all(np.abs(o.multipliers) < 1) for o in judged)
    # the trivial multiplier: the flange's kink makes the fixed-step map's error O(h) (0.015 at 60
    # m/s, 200 steps; up to 0.06 next to the fold, where it meets the fold's multiplier)
    assert max(o.trivial_error for o in branch.orbits) < 0.1


def test_a_multiplier_passes_one_at_the_fold(branch, fold):
    """The saddles' real μ, > 1.05 on the coarse branch before the flange, is back at ≈ 1 on the
    fine branch's two orbits next to the fold."""
    k = cp.fold_index(branch)
    assert max(o.multipliers[0].real for o in branch.orbits[:k]) > 1.05
    fine = fold.branch
    nearest = sorted(range(len(fine.orbits)), key=lambda i: abs(fine.amplitudes[i] - fold.amplitude))[:2]
    for i in nearest:
        assert np.min(np.abs(fine.orbits[i].multipliers - 1)) < 0.1


# --- brute force -----------------------------------------------------------------------------------

def test_brute_force_around_the_fold(branch, fold):
    """From the fold's orbit (the fine branch's orbit next to the fold on the flange side): the
    cycle survives 0.3 % above the fold speed and dies 0.3 % below it."""
    start = fold.orbit
    assert abs(cp.amplitude(start.trajectory) - fold.amplitude) < 1e-4
    above = 1.003 * fold.speed
    target = cp.amplitude(cp.orbit_at(branch, above, p=P).trajectory)
    sol = integrate(above, start.x0, 10.0)
    # the envelope climbs from 9.19 mm and settles by ≈ 6 s (the cycle's |μ| ≤ 0.4 per period); at
    # 10 s it is the orbit's to 1 % (measured 6e-5; the orbit's trapezoidal error is ≈ 1e-4)
    assert envelope(sol, 9.0, 10.0) == pytest.approx(target, rel=0.01)
    below = 0.997 * fold.speed
    sol = integrate(below, start.x0, 40.0)
    amplitudes = [envelope(sol, t, t + 1.0) for t in range(0, 40)]
    assert amplitudes[-1] < 0.05 * cp.amplitude(start.trajectory)
    assert all(b < a for a, b in zip(amplitudes[5:], amplitudes[6:]))       # decaying, not a smaller cycle
    # the last 10 s decay at the linearization's rate there (measured 0.155 against 0.157 s⁻¹): at
    # 0.1–0.4 mm the creep's saturation u is ≈ 0.03, its first correction u/3 ≈ 1 %; 10 % leaves
    # room for the other modes' remainder
    rate = np.log(amplitudes[-11] / amplitudes[-1]) / 10.0
    assert rate == pytest.approx(-cp.max_real_part(below, P), rel=0.1)


def test_brute_force_stable_cycle_at_the_stable_speed(branch):
    V = cp.STABLE_SPEED
    orbit = cp.orbit_at(branch, V, p=P)
    # from 1 mm of the front wheelset (above the Hopf speed the equilibrium is unstable) to the cycle
    x0 = np.zeros(14)
    x0[0] = 1e-3
    sol = integrate(V, x0, 15.0)
    # tolerances: the orbit's trapezoidal error at 200 steps (the frequency +8.7e-5 relative by
    # Richardson from 400/800 steps; max |q1| over 200 samples ≈ 1e-4) with a factor ≈ 5
    assert envelope(sol, 10.0, 15.0) == pytest.approx(cp.amplitude(orbit.trajectory), rel=1e-3)
    assert frequency(sol, 10.0, 15.0) == pytest.approx(orbit.frequency_hz, rel=5e-4)
    assert orbit.stable


def test_brute_force_floquet_multipliers_at_the_stable_speed(branch):
    """The monodromy of the continuous flow by central differences of LSODA runs over one period."""
    V = cp.STABLE_SPEED
    orbit = cp.orbit_at(branch, V, p=P)

    def end(x):
        return solve_ivp(lambda t, y: F(y, V), (0.0, orbit.period), x, method="LSODA", rtol=1e-11, atol=1e-14,
                         max_step=0.002).y[:, -1]
    columns = []
    for j in range(14):
        e = np.zeros(14)
        e[j] = 1e-5 * cp.SCALE[j]
        columns.append((end(orbit.x0 + e) - end(orbit.x0 - e)) / (2 * e[j]))
    mu = np.linalg.eigvals(np.column_stack(columns))
    mu = mu[np.argsort(-np.abs(mu))]
    # the flow's trivial multiplier (the start is on the trapezoidal orbit, ≈ 1e-4 off the flow's)
    assert abs(mu[0] - 1) < 1e-3
    # the largest nontrivial: 0.43150 from the flow; the 200/400/800-step maps give 0.43189,
    # 0.43181, 0.43150 (the kink's O(h) noise): 2e-3 is ≈ 5× that
    assert abs(mu[1]) == pytest.approx(orbit.max_multiplier, abs=2e-3)
    assert abs(mu[1].imag) > 0.1 and abs(orbit.multipliers[0].imag) > 0.1      # a complex pair in both
    assert abs(mu[3]) == pytest.approx(abs(orbit.multipliers[2]), abs=2e-3)


# --- slow ------------------------------------------------------------------------------------------

@pytest.mark.slow
def test_steps_per_period_convergence(branch, fold):
    """The fold and the stable cycle at half and double the steps."""
    results = {}
    for n in (100, 400):
        b = cp.hopf_branch(P, steps=n)
        f = cp.refine_fold(b, P)
        o = cp.orbit_at(b, cp.STABLE_SPEED, p=P)
        results[n] = (f.speed, f.amplitude, o.frequency_hz)
        print(n, f.speed, f.amplitude, o.frequency_hz, cp.amplitude(o.trajectory))
    o200 = cp.orbit_at(branch, cp.STABLE_SPEED, p=P)
    print(200, fold.speed, fold.amplitude, o200.frequency_hz, cp.amplitude(o200.trajectory))
    # the fold speed: measured 52.01046 / 52.01082 / 52.01068 m/s at 100 / 200 / 400 steps (the
    # kink's scatter, of either sign); 1e-3 m/s is ≈ 3× the largest step
    for n in (100, 400):
        assert abs(results[n][0] - fold.speed) < 1e-3
        assert abs(results[n][1] - fold.amplitude) < 5e-5
    # the frequency is second order: halving h cuts the difference ≈ 4×
    d1 = o200.frequency_hz - results[100][2]
    d2 = results[400][2] - o200.frequency_hz
    assert 2.5 < d1 / d2 < 6


@pytest.mark.slow
def test_brute_force_the_small_cycle_is_a_saddle(branch):
    """On the unstable part at 53 m/s: 2 % larger grows to the flange cycle, 2 % smaller decays."""
    V = 53.0
    orbit = cp.orbit_at(branch, V, stable=False, p=P)
    stable = cp.amplitude(cp.orbit_at(branch, V, p=P).trajectory)
    a = cp.amplitude(orbit.trajectory)
    assert 2e-3 < a < P.delta
    grown = integrate(V, 1.02 * orbit.x0, 60.0)
    assert envelope(grown, 58.0, 60.0) == pytest.approx(stable, rel=0.01)
    decayed = integrate(V, 0.98 * orbit.x0, 60.0)
    assert envelope(decayed, 58.0, 60.0) < 0.5 * a


@pytest.mark.slow
def test_script_json():
    out = subprocess.run([sys.executable, str(ROOT / "models" / "cooperrider.py"), "--json"], capture_output=True,
                         text=True, check=True, cwd=ROOT)
    s = json.loads(out.stdout)
    for key in ("hopf_speed_ms", "fold_speed_ms", "fold_amplitude_mm", "fold_frequency_hz", "stable_speed_ms",
                "stable_amplitude_mm", "stable_frequency_hz", "stable_max_multiplier", "seconds"):
        assert key in s
    assert s["fold_speed_ms"] < s["hopf_speed_ms"] < s["stable_speed_ms"]
    assert s["stable_max_multiplier"] < 1
