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
from stability.numerics.orbits import periodic_orbit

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
    # this model's values (the module doc): 52.0105 m/s, 3.0082 Hz at 200 steps (52.0107 m/s at
    # 400–1600 steps; the fold frequency 3.0076–3.0082 Hz at 100–1600)
    assert fold.speed == pytest.approx(52.0105, abs=1e-3)
    assert fold.frequency_hz == pytest.approx(3.0080, abs=1e-3)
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
    # the trivial multiplier: the flange's kink makes the fixed-step map's error O(h), its
    # coefficient set by where the kinks fall between the steps (measured at 200 steps: 0.0001–0.034
    # along the flange part, 0.0044 at 60 m/s; < 1e-8 on the cycles off the flange)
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
    # tolerances: the orbit's trapezoidal error at 200 steps (its frequency 7.2e-5 relative below
    # the flow's, test_steps_per_period_convergence; max |q1| over 200 samples 9e-5 below) × 7–11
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
    # the largest nontrivial: 0.43150 from the flow; the 100/200/400/800/1600-step maps give
    # 0.43280, 0.43189, 0.43177, 0.43135, 0.43142 (the kink's O(h) scatter): 2e-3 is ≈ 5× that at 200
    assert abs(mu[1]) == pytest.approx(orbit.max_multiplier, abs=2e-3)
    assert abs(mu[1].imag) > 0.1 and abs(orbit.multipliers[0].imag) > 0.1      # a complex pair in both
    assert abs(mu[3]) == pytest.approx(abs(orbit.multipliers[2]), abs=2e-3)


# --- steps per period -----------------------------------------------------------------------------

def test_trapezoidal_order_on_a_smooth_orbit(branch):
    """The unstable small cycle at 53 m/s stays off the flange (max |y| 4.6 mm < δ) and off the creep
    law's saturation (u ≤ 0.36 < 3), so its right-hand side is smooth along it: the frequency is
    second order with a fixed coefficient (differences fall 4.0002×, 4.0001× per halving, 100–800
    steps), the trivial multiplier is 1 to ≈ 1e-9 and the period does not depend on where the grid
    starts (1e-12 Hz). The flange-contact cycles have none of the three: test_steps_per_period_convergence."""
    V = 53.0
    o200 = cp.orbit_at(branch, V, stable=False, p=P)
    orbits = {n: periodic_orbit(cp.system(P), o200.x0, o200.period, V, steps=n) for n in (100, 400)}
    orbits[200] = o200
    assert np.max(np.abs(orbits[400].trajectory[:, [0, 2]])) < P.delta
    f = {n: o.frequency_hz for n, o in orbits.items()}
    assert (f[200] - f[100]) / (f[400] - f[200]) == pytest.approx(4.0, abs=0.01)
    assert max(o.trivial_error for o in orbits.values()) < 1e-8
    shifted = periodic_orbit(cp.system(P), orbits[400].trajectory[1], o200.period, V, steps=200)
    assert shifted.frequency_hz == pytest.approx(f[200], abs=1e-9)


# --- slow ------------------------------------------------------------------------------------------

@pytest.mark.slow
def test_steps_per_period_convergence(branch, fold):
    """The fold at half and double the steps, and the stable flange-contact cycle's frequency at
    100–800 steps against the flow's.

    That cycle crosses the flange's kink |y| = δ eight times a period. At a step with a kink inside
    the trapezoidal rule errs by O(h²) (not O(h³)): F is continuous there but dF/dt jumps, and the
    error depends on where in the step the kink falls. With eight such steps a period the period's
    error stays O(h²), but its coefficient moves as the kinks' positions between grid points change
    with the step, so successive differences do not fall 4× per halving. Measured at 60 m/s (shot
    from the 200-step orbit's start; the flow 3.4541910264 Hz):

        steps            100        200        400        800        1600
        frequency Hz     3.4530465  3.4539424  3.4541088  3.4541749  3.4541873
        error × N² Hz    11.4       9.9        13.1       10.3       9.6
        differences      8.96e-4    1.66e-4    6.61e-5    1.24e-5    (ratios 5.4, 2.5, 5.3)

    Over eight starts spread across one grid step (four at 800) the frequency spreads by 4.5e-4,
    9.3e-5, 3.0e-5 Hz at 100, 200, 400 steps, and error × N² covers 8.8–13.7 Hz at each level; the
    branches' own orbits at 100 / 400 steps (other starts) give the ratio 6.2. Richardson from 400 /
    800 steps is 5.9e-6 Hz off the flow, only 3× better than 800 steps.
    test_trapezoidal_order_on_a_smooth_orbit has the clean order below the flange."""
    results = {}
    for n in (100, 400):
        b = cp.hopf_branch(P, steps=n)
        f = cp.refine_fold(b, P)
        results[n] = (f.speed, f.amplitude)
        print(n, f.speed, f.amplitude, f.frequency_hz)
    print(200, fold.speed, fold.amplitude, fold.frequency_hz)
    # the fold speed: measured 52.00982 / 52.01055 / 52.01072 m/s at 100 / 200 / 400 steps
    # (52.01072, 52.01071 at 800, 1600): the 100- and 200-step folds 8.9e-4 and 1.6e-4 m/s below the
    # limit, then a floor of ≈ 1e-5; the fold amplitude 9.1950 / 9.1934 / 9.1866 mm (9.1817, 9.1839
    # at 800, 1600): a scatter of ±7 µm without a trend
    assert 0 < fold.speed - results[100][0] < 1e-3
    assert 0 < results[400][0] - fold.speed < 3e-4
    for n in (100, 400):
        assert abs(results[n][1] - fold.amplitude) < 2e-5

    V = cp.STABLE_SPEED
    o200 = cp.orbit_at(branch, V, p=P)
    orbits = {n: periodic_orbit(cp.system(P), o200.x0, o200.period, V, steps=n) for n in (100, 400, 800)}
    orbits[200] = o200
    # the kinks: into and out of the flange on each side, on each wheelset
    crossings = sum(np.count_nonzero(np.diff(np.abs(orbits[400].trajectory[:, i]) > P.delta)) for i in (0, 2))
    assert crossings == 8
    # the flow's frequency: LSODA's upward zero crossings of q1 over the last 8 of 20 periods from the
    # 800-step orbit (whose deviation decays by |μ| ≈ 0.43 a period); measured 3.4541910264 Hz, and
    # DOP853 at rtol 1e-12, restarted at each kink, agrees to 1e-10 Hz
    def up(t, x):
        return x[0]
    up.direction = 1
    sol = solve_ivp(lambda t, x: F(x, V), (0.0, 20 * o200.period), orbits[800].x0, method="LSODA", rtol=1e-11,
                    atol=1e-13 * cp.SCALE, events=up)
    reference = 1.0 / float(np.mean(np.diff(sol.t_events[0][-9:])))
    assert reference == pytest.approx(3.4541910264, abs=1e-8)
    # second order: error × N² within the coefficient's measured range 8.8–13.7 Hz (above) at every
    # level; a first-order error would grow it 8× from 100 to 800 steps, a third-order one shrink it 8×
    for n, o in sorted(orbits.items()):
        print(n, o.frequency_hz, (reference - o.frequency_hz) * n**2)
        assert 8.0 < (reference - o.frequency_hz) * n**2 < 15.0
    # where the kinks fall matters: the 200-step orbit started half a step along its path has another
    # period (measured −8.8e-5 Hz, a third of its error; on the smooth small cycle 1e-12)
    shifted = periodic_orbit(cp.system(P), orbits[400].trajectory[1], o200.period, V, steps=200)
    assert abs(shifted.frequency_hz - o200.frequency_hz) > 2e-5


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
