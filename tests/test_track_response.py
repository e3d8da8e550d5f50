"""The linear response to vertical level and cross level (stability.numerics.track_response): the forcing
columns against finite differences of the element in its rail offsets, and the response against a time
integration over a small sine of each (two formulations of one physics); the track-response command."""
import json
import math

import numpy as np
import pytest
from tqdm import tqdm

from stability.app.cli import main
from stability.numerics.equilibrium import KMH, solve_equilibrium
from stability.numerics.linear import contact_linearization, linearized_contact
from stability.numerics.nonlinear import Simulation
from stability.numerics.track_response import rail_roll_slope, track_response
from stability.studies.cases import resolve_case
from vehicle.builder import build
from vehicle.irregularity import parse_track, sine

AMPLITUDE, WAVELENGTH, V, DURATION = 0.5e-3, 40.0, 300 / KMH, 6.0


def test_rail_offset_columns():
    """∂f/∂Δz = −∂f/∂z exactly (z enters the kernel only as z − Δz), by central differences of the
    element's generalised forces in its rail offsets at the curve's equilibrium with wind; and the
    cross level's column is rail_roll_slope, which holds both ways the rails' roll enters: −∂f/∂roll
    (the geometry, to 3e-5) plus the contact forces turned into the track frame, ≈ −Q·Δφ laterally per
    wheel (a few % of the column)."""
    r = resolve_case({"model": "paper_vehicle", "radius": 6000.0, "cant": 0.06, "wind": "outer"})
    built = build(r.model.spec, r.track)
    solve_equilibrium(built, V, r.U_y)
    with linearized_contact(built, contact_linearization(built)):
        for name, e in built.wheel_rail.items():
            q, q_t = (list(x) for x in built.node_coordinates(name))
            Jq, _ = e.jacobian(q, q_t)
            forces = []
            for sign in (1.0, -1.0):
                e.rail = (0.0, sign * 1e-7, 0.0)
                forces.append(np.array(e.generalized_forces(q, q_t)))
            e.rail = (0.0, 0.0, 0.0)
            d = (forces[0] - forces[1]) / 2e-7
            assert np.abs(d + Jq[:, 2]).max() < 1e-6 * np.abs(d).max(), name
            roll = rail_roll_slope(e, (q, q_t))
            turn = roll + Jq[:, 3]                      # what the turn of the forces adds
            load = e.evaluate(q, q_t).Fz.sum()           # the wheelset's vertical contact load, N
            lateral = -math.sin(e.heading) * turn[0] + math.cos(e.heading) * turn[1]
            assert lateral == pytest.approx(-load, rel=0.02), name


def test_the_rails_roll_turns_the_contact_forces():
    """Rails and wheelset rolled together by Δφ (straight track, the equilibrium at rest): the contact
    sees the same relative pose, so the wheelset's force and moment in the track frame are those of the
    unrolled pair turned by Δφ about x — the lateral force picks up −sin Δφ × the vertical load."""
    r = resolve_case({"model": "paper_vehicle", "radius": math.inf})
    built = build(r.model.spec, r.track)
    solve_equilibrium(built, V, 0.0)
    e = built.wheel_rail["wheelset1"]
    q, q_t = (np.asarray(x, dtype=float) for x in built.node_coordinates("wheelset1"))
    level = e.evaluate(q, q_t)
    roll = 2e-3
    c, s = math.cos(roll), math.sin(roll)
    turn = np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
    try:
        e.rail = (0.0, 0.0, roll)
        rolled = e.evaluate(q + [0, 0, 0, roll, 0, 0], q_t)
        Y, Q = e.wheel_loads(list(q + [0, 0, 0, roll, 0, 0]), list(q_t))
    finally:
        e.rail = (0.0, 0.0, 0.0)
    np.testing.assert_allclose(rolled.force, turn @ level.force, rtol=0, atol=1e-6 * np.abs(level.force).max())
    np.testing.assert_allclose(rolled.moment, turn @ level.moment, rtol=0, atol=1e-6 * np.abs(level.moment).max())
    assert rolled.force[1] == pytest.approx(level.force[1] - s * level.force[2], rel=1e-6)
    np.testing.assert_allclose(np.array(Y), rolled.Fy, rtol=1e-12)
    np.testing.assert_allclose(np.array(Q), rolled.Fz, rtol=1e-12)


def _steady(t, x, omega, window):
    """(amplitude, phase °) of x ≈ c + A·sin(ωt + phase) over the time window (lo, hi) s, per column."""
    m = (t >= window[0]) & (t < window[1])
    basis = np.column_stack([np.ones(m.sum()), np.sin(omega * t[m]), np.cos(omega * t[m])])
    c, *_ = np.linalg.lstsq(basis, x[m], rcond=None)
    return np.hypot(c[1], c[2]), np.degrees(np.arctan2(c[2], c[1]))


@pytest.fixture(scope="module")
def sine_runs():
    """Straight track, 300 km/h: the vehicle over a 0.5 mm, 40 m sine of the level and of the cross level
    for 6 s from the equilibrium; per channel the steady (4–6 s) amplitude and phase of the frames'
    vertical and of the wheelsets' lateral coordinate, against the input under the rearmost wheelset
    (A·sin ωt), and the linear response at V/λ."""
    r = resolve_case({"model": "paper_vehicle", "radius": "inf", "cant": 0.0})
    built = build(r.model.spec, r.track)
    labels, ode2 = built.labels(), built.ode2_indices()
    frames = [n for n in built.nodes if built.spec.body(n).kind == "frame"]
    rows = {"frame_z": [ode2[labels.index(f"{n}.z")] for n in frames],
            "wheelset_y": [ode2[labels.index(f"{n}.y")] for n in built.wheel_rail]}
    omega = 2 * np.pi * V / WAVELENGTH
    out = {}
    for channel in ("level", "cross_level"):
        solve_equilibrium(built, V, r.U_y)
        q0 = np.array(built.mbs.systemData.GetODE2Coordinates())
        sim = Simulation(built, r.U_y, 2e-3, tqdm(disable=True),
                         track=sine(AMPLITUDE, WAVELENGTH, V * DURATION + 30.0, channel=channel))
        t, states = [], []

        def watch(sample, state):
            t.append(sample["t"])
            states.append(state()[0] - q0)
            return True

        assert sim.run(sim.state(), lambda _: V, DURATION, watch)
        t, states = np.array(t), np.array(states)
        measured = {key: _steady(t, states[:, idx], omega, (4.0, 6.0)) for key, idx in rows.items()}
        linear = track_response(built, r.U_y, V, [V / WAVELENGTH], channel)
        out[channel] = measured, linear
    return out


@pytest.mark.slow     # 12 s: two 6 s time integrations
@pytest.mark.parametrize("channel, quantity", [("level", "frame_z"), ("cross_level", "wheelset_y")])
def test_linear_response_equals_the_time_integration(sine_runs, channel, quantity):
    """The linear response at V/λ gives the time integration's steady amplitudes within 2 % and phases
    within 2° (the level: the frames' bounce; the cross level: the wheelsets' lateral motion)."""
    measured, linear = sine_runs[channel]
    amplitude, phase = measured[quantity]
    h = getattr(linear, quantity)[0]
    np.testing.assert_allclose(np.abs(h) * AMPLITUDE, amplitude, rtol=0.02)
    assert np.abs((np.degrees(np.angle(h)) - phase + 180) % 360 - 180).max() < 2.0, (np.degrees(np.angle(h)), phase)
    assert np.all(amplitude > 1e-2 * AMPLITUDE)              # a response worth comparing


@pytest.mark.slow
def test_level_on_straight_track_moves_nothing_laterally(sine_runs):
    _, linear = sine_runs["level"]
    assert np.abs(linear.wheelset_y).max() < 1e-9 and np.abs(linear.frame_z).max() > 0.1


def test_track_response_command_writes_the_table_and_figure(tmp_path, capsys):
    out = tmp_path / "tr"
    argv = ["track-response", "paper_vehicle", "--radius", "inf", "--speed", "300", "--points", "40", "--psd",
            "ore-low", "--out", str(out), "--json"]
    assert main(argv) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["input"] == "alignment" and len(data["frequencies"]) == 40
    assert set(data["rms"]["frame_acc_ms2"]) == {"frame1", "frame2"}
    header = (out / "track_response.csv").read_text().splitlines()[0].split(",")
    assert header[:2] == ["frequency_hz", "wavelength_m"] and "frame1_acc_ms2_per_mm" in header
    assert (out / "fig_track_response.png").stat().st_size > 10_000
    first = data["frequencies"][0]["frames"]["frame1"]
    f = data["frequencies"][0]["frequency_hz"]
    assert first["acc_ms2_per_mm"]["amplitude"] == pytest.approx((2 * math.pi * f) ** 2 * 1e-3 * first["y_mm_per_mm"]["amplitude"])
