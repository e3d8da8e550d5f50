"""What the time integration (stability.numerics.nonlinear.Simulation: Exudyn's trapezoidal rule, the compiled
wheel–rail kernel, the Newton tolerance TOLERANCE) against what it must keep:

* the curving equilibrium stays an equilibrium: from rest at it, no coordinate moves by 1e-9 m (or
  rad) in 10 s (measured 2.2e-10, the static solver's residual);
* a free wheelset on a cone (springs of 1 N/m and 1 N·m/rad) rolls at low speed (5 m/s) with the
  kinematic wavelength: its roll φ = λ·y/b on the cone adds r0·λ/b to the ẏ of the lateral creepage,
  so Klingel's 2π·√(r0·b/λ) grows by √(1 + r0·λ/b) — measured within 6e-6 of that at λ = 0.01
  and 0.05, and within 0.5 % of Klingel's own at λ = 0.01 (+0.31 %; at 0.05 it is +1.52 %). (With
  the r0·φ̇ term removed, textbook roll_rate_creepage, the roll has no damping at all and the run
  turns erratic after a few seconds at any Newton tolerance.)
* the Newton tolerance does not move a limit cycle: at 1e-8 (Exudyn's default) and TOLERANCE the
  amplitude and frequency of the curve's cycle agree within 0.01 %.
"""
from __future__ import annotations

import functools
import math

import exudyn as exu
import numpy as np
import pytest
from tqdm import tqdm

from stability.numerics import nonlinear as nl
from stability.numerics.equilibrium import KMH, solve_equilibrium
from stability.studies.cases import resolve_case
from vehicle.builder import build

R0, B = 0.46, 0.75       # the single wheelset's defaults (models/single_wheelset.py)


def built_at(case: dict, speed: float):
    r = resolve_case(case)
    built = build(r.model.spec, r.track)
    solve_equilibrium(built, speed, r.U_y)
    return r, built, np.array(built.mbs.systemData.GetODE2Coordinates(exu.ConfigurationType.Initial))


def record(built, U_y, state, speed, duration, step=nl.STEP, tolerance=nl.TOLERANCE, flange_step=nl.FLANGE_STEP):
    """(t, y (steps, wheelsets), q (steps, ODE2)) of a constant-speed run."""
    sim = nl.Simulation(built, U_y, step, tqdm(disable=True), tolerance=tolerance, flange_step=flange_step)
    t, y, q = [], [], []

    def watch(sample, st):
        t.append(sample["t"])
        y.append(sample["y"])
        q.append(st()[0])
        return True

    assert sim.run(state, lambda _: speed, duration, watch)
    return np.array(t), np.array(y), np.array(q)


def crossings(t, y):
    """Times of the upward crossings of y through 0, linearly interpolated."""
    up = np.flatnonzero((y[:-1] < 0) & (y[1:] >= 0))
    return t[up] - y[up] * (t[up + 1] - t[up]) / (y[up + 1] - y[up])


def test_equilibrium_stays_an_equilibrium():
    r, built, q0 = built_at({"model": "paper_vehicle", "radius": 6000.0, "cant": 0.06, "wind": "outer"}, 300 / KMH)
    _, _, q = record(built, r.U_y, (q0, np.zeros_like(q0), np.zeros_like(q0)), 300 / KMH, 10.0)
    free = built.ode2_indices()
    assert len(q) == round(10.0 / nl.STEP)
    assert np.abs(q[:, free] - q0[free]).max() < 1e-9


def test_a_run_leaves_the_equilibrium_in_the_system():
    """A run from another state (the flange start, moving: the leading wheelset kicked laterally)
    restores the system's initial configuration when it ends, bit for bit: the equilibrium that
    BuiltVehicle.solved_at names, at rest. The next solve at that speed starts from it (from the
    run's start, Newton diverged: "no equilibrium at V = 300.00 km/h, R = 6000 m …"; initial
    velocities left behind bias every later static solve, linearization and report)."""
    speed = 300 / KMH
    r, built, q0 = built_at({"model": "paper_vehicle", "radius": 6000.0, "cant": 0.06}, speed)
    sd, init = built.mbs.systemData, exu.ConfigurationType.Initial

    def initial():
        return [np.array(get(init)) for get in (sd.GetODE2Coordinates, sd.GetODE2Coordinates_t,
                                                sd.GetODE2Coordinates_tt)]

    before = initial()
    sim = nl.Simulation(built, r.U_y, nl.STEP, tqdm(disable=True))
    q, v, a = nl._start_state(sim, q0)
    v[sim.index[0] + 1] += 0.05
    record(built, r.U_y, (q, v, a), speed, 0.2)
    for x, y in zip(before, initial()):
        assert np.array_equal(x, y)
    assert built.solved_at == (speed, r.U_y)
    solve_equilibrium(built, speed, r.U_y)
    free = built.ode2_indices()
    assert np.abs(built.state() - q0[free]).max() < 1e-9


@pytest.mark.parametrize("cone", [0.01, 0.05])
def test_free_wheelset_rolls_with_the_kinematic_wavelength(cone):
    speed = 5.0
    r, built, q0 = built_at({"model": "single_wheelset", "ky": 1.0, "kpsi": 1.0, "conicity": cone}, speed)
    q = q0.copy()
    q[built.mbs.GetNodeODE2Index(built.nodes["wheelset1"]) + 1] += 1e-3
    klingel = 2 * math.pi * math.sqrt(R0 * B / cone)
    rolling = klingel * math.sqrt(1 + R0 * cone / B)        # with the roll's r0·φ̇ in the lateral creepage
    t, y, _ = record(built, 0.0, (q, np.zeros_like(q), np.zeros_like(q)), speed, 3.2 * rolling / speed)
    wavelengths = speed * np.diff(crossings(t, y[:, 0] - y[0, 0] + 1e-3))     # about the equilibrium's shift
    assert len(wavelengths) >= 2
    np.testing.assert_allclose(wavelengths, rolling, rtol=1e-4)
    if cone == 0.01:        # r0·λ/b = 0.6 %: Klingel's formula within 0.5 %
        np.testing.assert_allclose(wavelengths, klingel, rtol=5e-3)


@functools.lru_cache(maxsize=None)
def curve_cycle():
    r, built, _ = built_at({"model": "paper_vehicle", "radius": 6000.0, "cant": 0.06}, 468 / KMH)
    return r, built, nl.settled_cycle(built, r.U_y, 468 / KMH)


@functools.lru_cache(maxsize=None)
def flange_start():
    """The nonlinear command's flange start on the curve at 468 km/h (q, q̇, q̈), with curve_cycle's vehicle."""
    r, built, _ = curve_cycle()
    solve_equilibrium(built, 468 / KMH, r.U_y)
    q0 = np.array(built.mbs.systemData.GetODE2Coordinates(exu.ConfigurationType.Initial))
    return nl._start_state(nl.Simulation(built, r.U_y, nl.STEP, tqdm(disable=True)), q0)


def test_newton_tolerance_does_not_move_the_limit_cycle():
    r, built, cycle = curve_cycle()
    assert cycle is not None and cycle.amplitude > 1e-4
    measured = []
    for tolerance in (1e-8, nl.TOLERANCE):
        t, y, _ = record(built, r.U_y, cycle.state, 468 / KMH, 2.0, tolerance=tolerance)
        signal = y[:, 0] - y[:, 0].mean()
        times = crossings(t, signal)
        keep = (t >= times[0]) & (t < times[-1])
        period = (times[-1] - times[0]) / (len(times) - 1)
        amplitude = 2 * abs(np.mean(signal[keep] * np.exp(-2j * math.pi * t[keep] / period)))
        measured.append((period, amplitude))
    (T8, A8), (T, A) = measured
    assert abs(T / T8 - 1) < 1e-4 and abs(A / A8 - 1) < 1e-4


def test_near_the_flange_the_run_takes_the_flange_step():
    """A flange start (the nonlinear command's, on the curve at 468 km/h: the leading wheelset released
    from 1.05 × its flange onset flies across to the other flange within 20 ms): with flange_step the
    run is the uniform fine run, sample for sample and bit for bit, while a wheelset is near the flange
    or heading for it, then goes on at ``step`` (the runs part), and hands ``watch`` one sample per
    ``step`` throughout."""
    r, built, _ = curve_cycle()
    start = flange_start()
    t, y, _ = record(built, r.U_y, start, 468 / KMH, 0.3)
    fine_t, fine_y, _ = record(built, r.U_y, start, 468 / KMH, 0.3, step=nl.FLANGE_STEP, flange_step=None)
    every = round(nl.STEP / nl.FLANGE_STEP)
    np.testing.assert_allclose(np.diff(t), nl.STEP, rtol=1e-9)
    assert len(t) == round(0.3 / nl.STEP)
    np.testing.assert_allclose(fine_t[::every], t, rtol=0, atol=1e-12)
    same = np.all(y == fine_y[::every], axis=1)
    parted = int(np.argmin(same))                      # the first sample after a coarse step
    impact = int(np.argmax(np.abs(fine_y[::every, 0] - fine_y[0, 0]) > 10e-3))   # across to the other flange
    assert np.all(same[:parted]) and 0 < impact < parted < len(t)
    assert np.abs(y[parted:] - fine_y[::every][parted:]).max() > 1e-6


def test_records_of_the_last_right_hand_side_are_those_of_the_state_reached():
    """The pre-step takes each sample's records (y, ΣY, Y/Q) from the wheel–rail kernel's last
    evaluation, the right-hand side at the solution of the step before (WheelRailSet.latest): at every
    step of a flange start — fine and coarse segments, switches between them — they equal the records
    evaluated afresh at the state reached, bit for bit."""
    r, built, _ = curve_cycle()
    sim, start = nl.Simulation(built, r.U_y, nl.STEP, tqdm(disable=True)), flange_start()
    wheelsets, compared = built.wheel_rail_set, []

    def watch(sample, state):
        q, q_t, _ = state()
        fresh = wheelsets.records(q[sim._columns], q_t[sim._columns])
        compared.append([sample["y"] == fresh[:, nl._Y].tolist(), sample["sum_y"] == fresh[:, nl._SUM_Y].tolist(),
                         sample["y_over_q"] == fresh[:, nl._Y_OVER_Q:nl._Y_OVER_Q + 2].tolist()])
        return True

    assert sim.run(start, lambda _: 468 / KMH, 0.4, watch)
    assert len(compared) == round(0.4 / nl.STEP) and np.all(compared)
