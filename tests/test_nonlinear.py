"""The nonlinear critical speed by time integration (stability.numerics.nonlinear).

Fast: the period cutter on analytic signals; the ramp acts everywhere the speed acts (the mean state
follows the equilibrium at the current speed, which it would not if V(t) reached only the
creepages); a wheelset that leaves the contact table stops the run with where and when; a flange
start that decays is ``no_limit_cycle``. Slow (``-m slow``): the conical wheel on the curve (Kalker +
SHE) has no limit cycle on either side of its linear critical speed; the profiles on straight track
give a nonlinear critical speed that does not move with the ramp rate and the time step, and the
constant-speed confirmations decay below it and keep the limit cycle above it.
"""
from __future__ import annotations

import json
import math

import numpy as np
import pytest
from matplotlib.figure import Figure
from tqdm import tqdm

from stability.studies.cases import resolve_case
from stability.numerics.critical import critical_speed, stability_at
from stability.numerics.equilibrium import KMH, solve_equilibrium
from stability.numerics.nonlinear import (CHECK_RESTART_MARGIN, RAMP_PER_PERIOD, RESTART_MARGIN, Simulation,
                                          _death_speed, _estimate, _extrapolated, _Periods, default_ramp,
                                          nonlinear_critical_speed, run_periods)
from vehicle.builder import build
from vehicle.track import body_acceleration

CURVE = {"model": "paper_vehicle", "radius": 6000.0, "cant": 0.06}


def built_case(**case):
    r = resolve_case({**CURVE, **case})
    return build(r.model.spec, r.track), r.U_y


def _sample(t, y):
    return {"t": t, "V": 100.0, "y": [y, 0.5 * y], "y_over_q": [[0.0, 0.0], [0.0, 0.0]], "sum_y": [0.0, 0.0],
            "frame_acc": []}


@pytest.mark.parametrize("frequency, amplitude", [(3.1, 4e-3), (7.6, 2e-4)])
def test_period_cutter_finds_frequency_and_amplitude_of_a_sine(frequency, amplitude):
    """A sine about an offset sampled at 1 ms: every full period has its frequency to 1/(f·dt)·f² and
    the half peak-to-peak amplitude of each wheelset (the second at half the first)."""
    cutter = _Periods(centre=1e-3, onset=(None, None))
    for t in np.arange(0.0, 3.0, 1e-3):
        cutter.feed(_sample(t, 1e-3 + amplitude * math.sin(2 * math.pi * frequency * t + 0.3)), None)
    full = cutter.periods[1:]
    assert len(full) == pytest.approx(3.0 * frequency, abs=2)
    for p in full:
        assert p.frequency_hz == pytest.approx(frequency, rel=2 * frequency * 1e-3)
        assert p.amplitudes[0] == pytest.approx(amplitude, rel=2e-3)
        assert p.amplitudes[1] == pytest.approx(0.5 * amplitude, rel=2e-3)


def test_period_cutter_ignores_ripples_and_closes_a_dead_signal():
    """A 40 Hz ripple of a tenth of the amplitude on a 5 Hz sine does not cut extra periods; a signal
    that stops oscillating is closed after MAX_PERIOD_S."""
    cutter = _Periods(centre=0.0, onset=(None, None))
    for t in np.arange(0.0, 2.0, 1e-3):
        y = 1e-3 * math.sin(2 * math.pi * 5 * t) + 1e-4 * math.sin(2 * math.pi * 40 * t) if t < 1.0 else 0.0
        cutter.feed(_sample(t, y), None)
    live = [p for p in cutter.periods if p.t1 <= 1.0]
    assert all(p.frequency_hz == pytest.approx(5.0, rel=0.05) for p in live[1:])
    assert cutter.periods[-1].t1 - cutter.periods[-1].t0 == pytest.approx(1.0, abs=2e-3)


def test_death_speed_interpolates_at_the_threshold():
    class P:
        def __init__(self, speed, amplitude):
            self.speed, self.amplitude = speed, amplitude
    periods = [P(110.0, 3e-4), P(105.0, 2e-4), P(100.0, 0.5e-4), P(99.0, 0.4e-4), P(98.0, 0.3e-4)]
    # 2e-4 at 105 → 0.5e-4 at 100: 1e-4 is reached two thirds of the way
    assert _death_speed(periods, 1e-4) == pytest.approx(105.0 - 5.0 * (1.0 / 1.5))


def _ramps(*deaths_kmh, rate=4.9):
    return [{"ramp_kmh_per_s": rate / 2 ** k, "death_kmh": v} for k, v in enumerate(deaths_kmh)]


def _law(v_star, fast):
    """The deaths at r, r/2, r/4 under V = V* − c·√rate with V(r) = fast."""
    return [v_star - (v_star - fast) / math.sqrt(2) ** k for k in range(3)]


@pytest.mark.parametrize("deaths, v_start, found, speed", [
    ((400.0, 401.0), 470.0, True, 401.0),                        # the ramps agree within 0.5 %
    ((397.9, 410.7), 420.0, False, 410.7),                       # the case: the limit (441.6) above v_start
    (_law(502.1, 467.6), 578.0, True, 502.1),                    # off by 2 %, the third ramp on the law
    ((467.6, 477.7, 479.0), 578.0, False, 477.7),                # the third ramp off the law (the law: 484.7)
])
def test_a_death_speed_is_found_only_under_the_ramp_rule(deaths, v_start, found, speed):
    """README (nonlinear, 3): agree within 0.5 %, or extrapolate to zero rate and check with a third
    ramp; otherwise doubts, which make the status inconclusive."""
    ramps = _ramps(*deaths)
    if len(deaths) == 2 and _extrapolated(ramps, v_start / KMH) is not None:
        pytest.fail("a third ramp is needed here: the test gives too few")
    v, _, doubts = _estimate(ramps, v_start / KMH, [])
    assert (not doubts) == found, doubts
    assert v * KMH == pytest.approx(speed, rel=1e-6 if found or len(deaths) == 2 else 1e-9)


def test_only_an_extrapolation_below_v_start_asks_for_a_third_ramp():
    assert _extrapolated(_ramps(467.6, 477.7), 578.0 / KMH) * KMH == pytest.approx(502.08, abs=0.01)
    assert _extrapolated(_ramps(397.9, 410.7), 420.0 / KMH) is None
    assert _extrapolated(_ramps(400.0, 401.0), 470.0 / KMH) is None


def test_default_ramp_keeps_the_drop_per_period_down_to_v_end():
    """With f ∝ V, the drop per period rate/(V·f(V)) is largest at v_end, where it equals RAMP_PER_PERIOD."""
    v0, v1, f0 = 150.0, 75.0, 6.0
    rate = default_ramp(v0, v1, f0)
    assert rate / (v1 * f0 * v1 / v0) == pytest.approx(RAMP_PER_PERIOD)
    assert rate / (v0 * f0) < RAMP_PER_PERIOD


def test_ramp_is_quasi_static_in_the_mean():
    """The cone on the curve below its critical speed, ramped from 330 to 290 km/h in 3 s: at the end
    every wheelset and the car body sit at the equilibrium of 290 km/h, within 3 % of how far that
    equilibrium moved from 330 km/h. V(t) reaching only the creepages would leave them near the
    330 km/h equilibrium (the curving offsets come from the centrifugal loads and the yaw rate V·κ)."""
    built, U_y = built_case(contact="cone")
    v0, v1, duration = 330 / KMH, 290 / KMH, 3.0   # a smooth (cosine) ramp, then 4 s at 290 km/h (the car
    # body's lightly damped lateral mode, ≈ 0.6 Hz, takes that long to settle to 3 %)
    solve_equilibrium(built, v1, U_y)
    target = built.state()
    solve_equilibrium(built, v0, U_y)
    start = built.state()
    sim = Simulation(built, U_y, 1e-3, tqdm(disable=True))
    state = sim.state()

    def speed(t):
        return v0 + (v1 - v0) * (1 - math.cos(math.pi * min(t / duration, 1.0))) / 2

    _, samples, ok = run_periods(sim, state, speed, duration + 4.0, lambda ps: False)
    assert ok and sim.left_table is None
    assert samples[-1]["V"] == pytest.approx(v1)
    end = np.asarray(built.mbs.systemData.GetODE2Coordinates())[built.ode2_indices()]
    labels = built.labels()
    for name in ("wheelset1.y", "wheelset4.y", "carbody.y", "carbody.roll"):
        k = labels.index(name)
        moved = abs(target[k] - start[k])
        assert moved > 1e-5, name
        assert abs(end[k] - target[k]) < 0.03 * moved, (name, end[k], target[k], start[k])
    # and the loads are those of the final speed
    name = next(iter(built.mass_loads))
    load = built.mbs.GetLoadParameter(built.mass_loads[name], "loadVector")
    assert np.allclose(load, body_acceleration(built.track, v1, built.headings[name]))


def test_leaving_the_table_stops_the_run_and_says_where():
    """The cone (no flange) at 1.15 × its critical speed: the motion grows until a wheelset leaves the
    ±12 mm contact table; the run stops there with status left_table, naming the wheelset and time."""
    built, U_y = built_case(contact="cone")
    linear = critical_speed(built, U_y, v_min=250 / KMH, v_max=450 / KMH, step=25 / KMH)
    assert linear.status == "critical"
    result = nonlinear_critical_speed(built, U_y, 1.15 * linear.critical_speed)
    assert result.status == "left_table"
    lt = result.left_table
    assert lt["wheelset"].startswith("wheelset") and abs(lt["y_mm"]) > 12.0 and lt["t_s"] > 0
    assert lt["wheelset"] in result.message and "contact table" in result.message
    assert result.speed is None and result.to_dict()["nonlinear_critical_speed_kmh"] is None


def test_a_decaying_start_is_no_limit_cycle():
    """Profiles on the curve at 250 km/h, far below every linear critical speed: the flange start
    decays; no_limit_cycle, with the advice to raise v_start."""
    built, U_y = built_case()
    result = nonlinear_critical_speed(built, U_y, 250 / KMH)
    assert result.status == "no_limit_cycle"
    assert "raise --v-start" in result.message
    assert result.settle[0].flange[0], "the start disturbance reaches flange contact"
    assert result.settle[-1].amplitude < result.threshold
    json.dumps(result.to_dict(), allow_nan=False)        # the result object: JSON and a plot on given axes
    ax = Figure().add_subplot()
    assert result.plot(ax=ax) is ax and ax.lines


@pytest.mark.slow
def test_cone_with_kalker_and_she_has_no_limit_cycle():
    """Bifurcation type on the cone (Kalker + SHE, curve): no stable limit cycle on either side of the
    linear critical speed: below it (0.9 ×) the flange-size start decays, above it (1.05 ×) the motion
    grows until it leaves the table — there is no flange to bound it, the saturation alone does not."""
    built, U_y = built_case(contact="cone")
    linear = critical_speed(built, U_y, v_min=250 / KMH, v_max=450 / KMH, step=25 / KMH)
    assert nonlinear_critical_speed(built, U_y, 0.9 * linear.critical_speed).status == "no_limit_cycle"
    assert nonlinear_critical_speed(built, U_y, 1.05 * linear.critical_speed).status == "left_table"


STRAIGHT = {"model": "paper_vehicle", "radius": "inf", "cant": 0.0}
STRAIGHT_LOCAL_KMH = 496.73    # the local linear critical speed there (railhunt critical-speed, 7.6 Hz)


@pytest.fixture(scope="module")
def straight():
    """Profiles on straight track, default settings, from 1.15 × the local linear critical speed."""
    r = resolve_case(STRAIGHT)
    built = build(r.model.spec, r.track)
    return built, nonlinear_critical_speed(built, 0.0, 1.15 * STRAIGHT_LOCAL_KMH / KMH)


@pytest.mark.slow
def test_straight_track_limit_cycle_dies_at_the_linear_hopf_point(straight):
    """Above the Hopf point a stable limit cycle of about 1.5 mm (no flange contact) shrinks along the
    ramp; its death, extrapolated to zero ramp rate, is the local linear critical speed within 1 %
    (two independent formulations: eigenvalues of the linearization, and time integration of the
    nonlinear model); the speed drop per period stays within 0.5 %."""
    _, result = straight
    assert result.status == "found", result.message
    assert 1e-3 < result.settle[-1].amplitude < 3e-3
    assert result.speed * KMH == pytest.approx(STRAIGHT_LOCAL_KMH, rel=0.01)
    assert result.to_dict()["max_speed_drop_per_period_pct"] <= 100 * RAMP_PER_PERIOD


@pytest.mark.slow
def test_ramp_halved_moves_the_death_by_less_than_2_percent(straight):
    """Measured: 475.9 km/h at the default ramp (4.9 km/h/s), 483.4 at half of it (+1.6 %)."""
    _, result = straight
    fast, slow = (r["death_kmh"] for r in result.ramps[:2])
    assert slow == pytest.approx(fast, rel=0.02)


@pytest.mark.slow
def test_death_follows_the_square_root_law_of_the_ramp_rate(straight):
    """The third ramp, at a quarter of the rate, dies where V = V* − c·√rate, fitted to the first two,
    predicts (within 0.5 %); run by the ramp rule itself, a quarter of the first rate."""
    _, result = straight
    (fast, slow, quarter), rate = (r["death_kmh"] for r in result.ramps), result.ramps[0]["ramp_kmh_per_s"]
    assert result.ramps[2]["ramp_kmh_per_s"] == pytest.approx(rate / 4)
    c = (slow - fast) / (math.sqrt(rate) - math.sqrt(rate / 2))
    v_star = fast + c * math.sqrt(rate)
    assert quarter == pytest.approx(v_star - c * math.sqrt(rate / 4), rel=0.005)


@pytest.mark.slow
def test_the_reported_ramp_is_the_slowest_ramps_path_from_v_start(straight):
    """The slower ramps start on the first one's path where it passed (1 + RESTART_MARGIN) × its death
    speed, the third (the check at r/4) (1 + CHECK_RESTART_MARGIN) ×: the reported ramp runs from
    v_start without a gap in time, at the first rate down to there and at the slowest rate after it."""
    _, result = straight
    ramp, first = result.ramp, result.ramps[0]
    assert abs(ramp[0].t0) < 1e-12 and all(abs(b.t0 - a.t1) < 1e-12 for a, b in zip(ramp, ramp[1:]))
    rates = [p.speed_drop / (p.t1 - p.t0) * KMH for p in ramp]
    switch = next(k for k, r in enumerate(rates) if r < 0.75 * first["ramp_kmh_per_s"])
    assert all(r == pytest.approx(first["ramp_kmh_per_s"], rel=1e-6) for r in rates[:switch])
    assert all(r == pytest.approx(result.ramp_rate * KMH, rel=1e-6) for r in rates[switch:])
    restart = result.v_start * KMH - first["ramp_kmh_per_s"] * ramp[switch].t0
    margin = CHECK_RESTART_MARGIN if len(result.ramps) == 3 else RESTART_MARGIN
    assert (1 + margin) * first["death_kmh"] <= restart < (1 + margin) * first["death_kmh"] + 1.0


@pytest.mark.slow
def test_time_step_halved_moves_the_death_by_less_than_1_percent(straight):
    """Measured: 475.87 km/h at 2 ms and 475.89 at 1 ms (0.003 %), one ramp at the default rate."""
    built, result = straight
    half = nonlinear_critical_speed(built, 0.0, result.v_start, v_end=result.v_end,
                                    ramp=result.ramps[0]["ramp_kmh_per_s"] / KMH, step=result.time_step / 2,
                                    confirm=False, check_ramp=False)
    assert half.speed * KMH == pytest.approx(result.ramps[0]["death_kmh"], rel=0.01)


@pytest.mark.slow
def test_confirmations_decay_below_and_keep_the_cycle_above(straight):
    _, result = straight
    below, above = result.confirmations
    assert below.speed < result.speed < above.speed
    assert below.verdict == "decays" and below.final_amplitude < below.first_amplitude
    assert above.verdict == "limit_cycle"


def test_nonlinear_command_json(tmp_path, capsys):
    """railhunt nonlinear: a decaying start gives status no_limit_cycle (exit 0), the linear speeds of
    both linearizations and the documented JSON keys."""

    from stability.app.cli import main

    code = main(["nonlinear", "paper_vehicle", "--radius", "6000", "--cant", "0.06", "--v-start", "250",
                 "--amplitudes", "none", "--no-confirm", "--no-progress", "--json", "--v-min", "150", "--v-max", "450",
                 "--step", "50"])
    data = json.loads(capsys.readouterr().out)
    assert code == 0
    assert data["status"] == "no_limit_cycle" and data["nonlinear_critical_speed_kmh"] is None
    assert set(data["linear"]) == {"local", "describing"}
    for key in ("confirmations", "elapsed_s", "simulated_s", "v_start_kmh", "threshold_mm"):
        assert key in data


def test_nonlinear_command_draws_the_describing_curve_unless_asked_for_the_harmonic_one(capsys):
    """The ramp's quasi-linear curve is the describing function's by default (about 1 s; the harmonic
    balance takes about 40 s an amplitude on straight track): --amplitude-method harmonic|both asks for it."""
    from stability.app.cli import main

    code = main(["nonlinear", "paper_vehicle", "--radius", "6000", "--cant", "0.06", "--v-start", "250",
                 "--amplitudes", "3", "--no-confirm", "--no-progress", "--json", "--v-min", "150", "--v-max", "450",
                 "--step", "50"])
    data = json.loads(capsys.readouterr().out)
    assert code == 0
    assert set(data["amplitude_curves"]) == {"describing"}
    assert main(["nonlinear", "paper_vehicle", "--amplitude-method", "cubic"]) == 2
    assert "--amplitude-method: invalid choice: 'cubic'" in capsys.readouterr().err


def test_nonlinear_command_writes_its_files_into_out(tmp_path, capsys):
    from stability.app.cli import main

    code = main(["nonlinear", "paper_vehicle", "--radius", "6000", "--cant", "0.06", "--v-start", "250",
                 "--amplitudes", "none", "--no-confirm", "--no-progress", "--v-min", "150", "--v-max", "450",
                 "--step", "50", "--out", str(tmp_path)])
    assert code == 0, capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fig_bifurcation.png", "nonlinear.json"]


def test_textbook_roll_without_inertia_or_damping_is_refused():
    """textbook=true makes the wheelset roll algebraic: refused before any time integration, naming it."""
    built, U_y = built_case(contact="cone", textbook="true")
    with pytest.raises(ValueError, match="textbook = .*algebraic"):
        nonlinear_critical_speed(built, U_y, 300 / KMH)


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason="measured: the describing function's hunting mode at 3 mm, 440 km/h, calm curve "
                   "has Re λ = +6.7 1/s, yet the nonlinear motion started on it decays from 2.1 mm to 0.001 mm within "
                   "2 s: the gains are taken column by column of contact functions that jump together (see README)")
def test_describing_functions_unstable_mode_grows_in_the_time_integration():
    """Started on the quasi-linear (3 mm) eigenvector of an unstable hunting mode, scaled to 3 mm with
    its velocity λ·f, the nonlinear vehicle's motion should not decay if the describing function
    represents it."""
    built, U_y = built_case(contact_amplitude=3e-3)
    point = stability_at(built, 440 / KMH, U_y)
    assert point.eigenvalue.real > 1.0                    # strongly unstable in the quasi-linear model
    k = int(np.argmin(np.abs(point.eigen.values - point.eigenvalue)))
    labels = built.labels()
    lateral = [labels.index(f"wheelset{i}.y") for i in range(1, 5)]
    f = point.eigen.vectors[:, k]
    f = f / np.max(np.abs(f[lateral])) * 3e-3
    sim = Simulation(built, U_y, 2e-3, tqdm(disable=True))
    q, v, a = sim.state()
    free = built.ode2_indices()
    q[free] += f.real
    v[free] += (point.eigenvalue * f).real
    periods, _, ok = run_periods(sim, (q, v, 0 * a), lambda t: 440 / KMH, 3.0, lambda ps: False)
    assert ok
    assert periods[-1].amplitude > 0.5 * periods[0].amplitude


def test_wheel_loads_are_the_lateral_and_vertical_wheel_forces():
    """What the recorder takes every step (WheelRailElement.wheel_loads) equals evaluate()'s Fy, Fz."""
    built, U_y = built_case()
    solve_equilibrium(built, 300 / KMH, U_y)
    for name, element in built.wheel_rail.items():
        q, q_t = built.node_coordinates(name)
        q_t = q_t + np.array([0.0, 0.05, 0.0, 0.01, 0.0, 0.02])   # moving: creep forces too
        (y_left, y_right), (q_left, q_right) = element.wheel_loads(q, q_t)
        w = element.evaluate(q, q_t)
        assert [y_left, y_right] == w.Fy.tolist() and [q_left, q_right] == w.Fz.tolist()
