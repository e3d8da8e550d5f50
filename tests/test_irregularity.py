"""Track irregularities (vehicle.irregularity) and the time integration on them.

Sources: the ORE B176 spectra against the values GENSYS tabulates; synthetic tracks have the target
PSD within ±1 dB in the band (Welch, averaged over seeds) and its variance, the same seed the same
track; a PSD table and a measured file are read with their units, and bad files are refused naming
the file, line and column; the sine and the kink have their shape. Contact: rails offset by Δy, Δz,
Δφ load a wheelset like the wheelset moved by −Δy, −Δz, −Δφ on perfect track. Time integration: zero
irregularity reproduces the perfect track bit for bit; each wheelset meets the track at its own
distance; a 0.5 mm, 40 m lateral sine at 300 km/h (stable) gives a steady response at V/λ, and the
linear frequency response (stability.numerics.track_response) gives it too; at ω = 0 the vehicle
moves with the track, and the rms to a PSD is its integral over frequency.
"""
from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.signal import welch
from tqdm import tqdm

from stability.numerics.equilibrium import KMH, solve_equilibrium
from stability.numerics.nonlinear import Simulation, run_periods
from stability.numerics.track_response import track_response
from stability.studies.cases import resolve_case
from vehicle.builder import build
from vehicle.irregularity import (BANDS, CHANNELS, DEFAULT_BAND, Irregularity, kink, ore_b176, ore_b176_psd,
                                  parse_track, read_psd_table, read_track, sine, synthesize)

SEEDS = range(6)
LENGTH = 4000.0      # m of each synthetic track in the PSD check
SEGMENT = 1024       # samples per Welch segment (256 m: 1/256 1/m resolution, 3.7 bins below 1/70 1/m)


# --- sources ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("channel, wavelength, gensys", [
    ("alignment", 50.0, 2.3194e-4), ("alignment", 10.0, 6.1608e-6), ("alignment", 5.0, 7.3333e-7),
    ("level", 50.0, 4.0897e-4), ("level", 10.0, 1.0863e-5), ("level", 5.0, 1.2931e-6)])
def test_ore_b176_high_matches_the_gensys_table(channel, wavelength, gensys):
    """ORE B176 high level, m²/(1/m), as GENSYS's TRC_IPSD manual tabulates it (an independent source
    of the constants and of the 2π between rad/m and 1/m)."""
    assert ore_b176_psd("high", channel, 1.0 / wavelength) == pytest.approx(gensys, rel=2e-4)


def test_ore_b176_cross_level_is_the_two_rails_at_short_waves():
    """At short wavelengths the rails' heights are uncorrelated: cross level (their difference) has 4 ×
    the level's (their mean) PSD; at long ones it vanishes (the rails move together)."""
    short, long = 1 / 1.0, 1 / 2000.0
    assert ore_b176_psd("low", "cross_level", short) / ore_b176_psd("low", "level", short) == pytest.approx(4.0, rel=0.01)
    assert ore_b176_psd("low", "cross_level", long) / ore_b176_psd("low", "level", long) < 1e-3
    assert ore_b176_psd("high", "gauge", 0.1) / ore_b176_psd("low", "gauge", 0.1) == pytest.approx(1.032 / 0.532)


@pytest.mark.parametrize("level", ["low", "high"])
@pytest.mark.parametrize("band", ["D1+D2", "D1", "D2"])
def test_synthetic_track_has_the_target_psd_in_the_band(level, band):
    """Welch's PSD of every channel, averaged over SEEDS, is the ORE B176 one within ±1 dB in each bin
    inside the band (a bin of margin at its edges); outside it carries < 1 % of the power."""
    lo, hi = BANDS[band]
    estimates = []
    for seed in SEEDS:
        track = ore_b176(level, LENGTH, seed, BANDS[band])
        spacing = track.distance[1]
        assert spacing <= 0.25
        n, P = welch(track.values[:, :-1], fs=1 / spacing, nperseg=SEGMENT, axis=-1)
        estimates.append(P)
    P = np.mean(estimates, axis=0)
    resolution = n[1]
    inside = (n >= 1 / hi + resolution) & (n <= 1 / lo - resolution)
    outside = (n < 1 / hi - 2 * resolution) | (n > 1 / lo + 2 * resolution)
    for k, channel in enumerate(CHANNELS):
        error_db = 10 * np.log10(P[k, inside] / ore_b176_psd(level, channel, n[inside]))
        assert np.abs(error_db).max() < 1.0, (channel, error_db.round(2))
        assert P[k, outside].sum() < 0.01 * P[k].sum(), channel


def test_synthetic_variance_is_the_integral_of_the_psd():
    """σ² of each channel = ∫ S dn over the band (the harmonics have fixed amplitudes: to 1 %)."""
    track = ore_b176("high", LENGTH, 3)
    for k, channel in enumerate(CHANNELS):
        target, _ = quad(lambda n: ore_b176_psd("high", channel, n), 1 / DEFAULT_BAND[1], 1 / DEFAULT_BAND[0])
        assert np.var(track.values[k]) == pytest.approx(target, rel=0.01), channel


def test_the_same_seed_gives_the_same_track():
    a, b, c = ore_b176("low", 500.0, 7), ore_b176("low", 500.0, 7), ore_b176("low", 500.0, 8)
    assert np.array_equal(a.values, b.values) and np.array_equal(a.distance, b.distance)
    assert not np.allclose(a.values, c.values)
    assert np.array_equal(parse_track("ore-low", 500.0, seed=7).values, a.values)


def test_psd_table_is_interpolated_log_log(tmp_path):
    """A PSD table in mm²/(1/m): its values at the nodes, power laws between them, 0 for channels not
    given; a band beyond the table is refused; a track from it has its PSD (within 1 dB, one seed)."""
    path = tmp_path / "psd.csv"
    path.write_text("# wavelength and PSD\nwavelength_m,alignment_mm2m\n2,1.0\n20,1000.0\n100,1000.0\n")
    psd = read_psd_table(path)
    assert psd("alignment", 1 / 20.0) == pytest.approx(1e-3)
    assert psd("alignment", 1 / math.sqrt(2 * 20.0)) == pytest.approx(math.sqrt(1e-6 * 1e-3))
    assert np.all(psd("gauge", [0.1, 0.2]) == 0.0)
    with pytest.raises(ValueError, match="covers wavelengths 2–100 m"):
        synthesize(psd, 1000.0, 0, band=(3.0, 150.0))
    track = parse_track(f"psd:{path}", LENGTH, seed=1)
    n, P = welch(track.values[0, :-1], fs=1 / track.distance[1], nperseg=SEGMENT)
    inside = (n > 1 / 70 + n[1]) & (n < 1 / 3 - n[1])
    assert np.abs(10 * np.log10(P[inside] / psd("alignment", n[inside]))).mean() < 1.0


def test_measured_file_is_read_with_its_units(tmp_path):
    path = tmp_path / "track.csv"
    s = np.arange(0.0, 50.01, 0.25)
    rows = "\n".join(f"{x},{1e3 * np.sin(x / 5):.6f},0.5,{x / 100:.6f},-1" for x in s)
    path.write_text("distance_m,alignment_mm,level_mm,cross_level_m,gauge_mm\n" + rows + "\n")
    track = read_track(path)
    assert track.length == 50.0
    np.testing.assert_allclose(track.at([10.0])[:, 0], [np.sin(2.0), 0.5e-3, 0.1, -1e-3], atol=1e-9)
    assert track.at([12.3])[0, 0] == pytest.approx(np.sin(12.3 / 5), abs=1e-6)   # the cubic spline between
    with pytest.raises(ValueError, match="run needs 80 m"):
        parse_track(str(path), 80.0)


@pytest.mark.parametrize("text, message", [
    ("distance_m,alignment_mm,level_mm,cross_level_mm,gauge_mm\n0,1,2,3,4\n0.25,1,x,3,4\n",
     r"line 3, column 3 \(level_mm\): 'x' is not a number"),
    ("distance_m,alignment_mm,level_mm,cross_level_mm,gauge_mm\n0,1,2,3,4\n0.25,1,2,3\n", "line 3: 4 values"),
    ("distance_m,alignment_mm,level_mm,cross_level_mm,gauge_mm\n0,1,2,3,4\n0,1,2,3,4\n",
     "line 3, column 1 .*must increase"),
    ("distance_m,alignment_in,level_mm,cross_level_mm,gauge_mm\n0,1,2,3,4\n0.25,1,2,3,4\n",
     "line 1, column 2: 'alignment_in'"),
    ("s,alignment_mm,level_mm,cross_level_mm,gauge_mm\n0,1,2,3,4\n0.25,1,2,3,4\n", "line 1, column 1: 's'"),
    ("distance_m,alignment_mm,level_mm\n0,1,2\n0.25,1,2\n", "no column for cross_level, gauge"),
    ("distance_m,alignment_mm,level_mm,cross_level_mm,gauge_mm\n0,1,2,3,4\n0.5,1,2,3,4\n", "more than 0.25 m apart"),
    ("distance_m,alignment_mm,level_mm,cross_level_mm,gauge_mm\n1,1,2,3,4\n1.25,1,2,3,4\n", "first distance is 1"),
    ("distance_m,alignment_mm,level_mm,cross_level_mm,gauge_mm\n0,1,2,3,4\n", "at least two rows"),
])
def test_a_bad_file_is_refused_naming_file_line_and_column(tmp_path, text, message):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(ValueError, match=message) as info:
        read_track(path)
    assert str(path) in str(info.value)


def test_sine_and_kink_shapes():
    wave = parse_track("sine:0.5:40", 200.0)
    np.testing.assert_allclose(wave.at([10.0, 30.0, 55.0])[0], [0.5e-3, -0.5e-3, 0.5e-3 * np.sin(2 * np.pi * 55 / 40)],
                               atol=1e-9)
    assert np.all(wave.values[1:] == 0.0)
    bump = parse_track("kink:2:10:60", 200.0)
    np.testing.assert_allclose(bump.at([59.0, 60.0, 62.5, 65.0, 67.5, 70.0, 80.0])[0],
                               [0.0, 0.0, 1e-3, 2e-3, 1e-3, 0.0, 0.0], atol=1e-9)
    for bad in ("sine:0.5", "sine:x:40", "kink:2", "wave:1:2", "no/such/file.csv"):
        with pytest.raises(ValueError, match="--track"):
            parse_track(bad, 200.0)
    with pytest.raises(ValueError, match="end within"):
        parse_track("kink:2:10:195", 200.0)


def test_rail_offsets_roll_by_the_cross_level():
    track = Irregularity(np.array([0.0, 1.0, 2.0]), np.array([[1e-3] * 3, [2e-3] * 3, [3e-3] * 3, [4e-3] * 3]))
    np.testing.assert_allclose(track.rail_offsets([0.5], 0.75)[:, 0], [1e-3, 2e-3, math.asin(3e-3 / 1.5), 4e-3])
    with pytest.raises(ValueError, match="beyond"):
        track.at([2.5])


# --- contact ---------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def curve():
    """The default vehicle on the 6000 m curve (profiles) at its equilibrium at 300 km/h."""
    r = resolve_case({"model": "paper_vehicle", "radius": 6000.0, "cant": 0.06})
    built = build(r.model.spec, r.track)
    solve_equilibrium(built, 300 / KMH, r.U_y)
    return built, r.U_y


def test_offset_rails_load_the_wheelset_as_if_it_had_moved(curve):
    """Rails at (Δy, Δz, Δφ) under a wheelset give the contact of the wheelset moved by (−Δy, −Δz, −Δφ)
    on perfect track (its velocities, hence creepages, kept): the same normal forces, contact angles
    and radii, and the same lateral and vertical wheel forces in the rail pair's frame, which the
    track frame sees turned by Δφ."""
    built, _ = curve
    name = "wheelset2"
    element = built.wheel_rail[name]
    q, q_t = (np.array(x, dtype=float) for x in built.node_coordinates(name))
    offset = (0.6e-3, 0.02e-3, 0.2e-3)
    moved = q.copy()
    moved[0] += math.sin(element.heading) * offset[0]
    moved[1] -= math.cos(element.heading) * offset[0]
    moved[2] -= offset[1]
    moved[3] -= offset[2]
    reference = element.evaluate(moved, q_t)
    try:
        element.rail = offset
        shifted = element.evaluate(q, q_t)
    finally:
        element.rail = (0.0, 0.0, 0.0)
    assert abs(shifted.y - reference.y) < 1e-12 and abs(shifted.y - element.lateral_shift(q) + offset[0]) < 1e-12
    c, s = math.cos(offset[2]), math.sin(offset[2])
    turned = {"Fy": c * reference.Fy - s * reference.Fz, "Fz": s * reference.Fy + c * reference.Fz}
    for field in ("N", "Fy", "Fz", "delta", "r"):
        # to 1e-5: the roll of the kernel, atan2 of the attitude, is not exactly additive in q[3] off zero yaw
        np.testing.assert_allclose(getattr(shifted, field), turned.get(field, getattr(reference, field)), rtol=1e-5,
                                   err_msg=field)
    assert not np.allclose(shifted.N, element.evaluate(q, q_t).N, rtol=1e-3)


# --- time integration ------------------------------------------------------------------------------
def _run(built, U_y, track, duration, speed=300 / KMH, step=2e-3):
    """Samples of a constant-speed run from the equilibrium stored in ``built`` (with a lateral kick of
    the leading wheelset, so that the motion is not trivial) on ``track`` (None: perfect)."""
    sim = Simulation(built, U_y, step, tqdm(disable=True), track=track)
    q, v, a = sim.state()
    v[sim.index[0] + 1] += 0.05
    _, samples, ok = run_periods(sim, (q, v, a), lambda t: speed, duration, lambda ps: False)
    assert ok and sim.left_table is None
    return sim, samples, np.array(built.mbs.systemData.GetODE2Coordinates())


def test_zero_irregularity_reproduces_the_perfect_track_bit_for_bit(curve):
    """1 s from a kicked equilibrium: every recorded sample and the final state are identical."""
    built, U_y = curve
    zero = Irregularity(np.linspace(0.0, 200.0, 801), np.zeros((len(CHANNELS), 801)), "zero")
    runs = [_run(built, U_y, track, 1.0) for track in (None, zero)]   # the same start (a run restores it)
    (_, perfect, end_perfect), (_, on_zero, end_zero) = runs
    assert len(perfect) == len(on_zero) == 500
    for key in ("y", "sum_y", "y_over_q", "frame_acc"):
        assert np.array_equal([s[key] for s in perfect], [s[key] for s in on_zero]), key
    assert np.array_equal(end_perfect, end_zero)
    assert on_zero[-1]["s"] == pytest.approx(499 * 2e-3 * 300 / KMH)


def test_each_wheelset_meets_the_track_at_its_own_distance(curve):
    """The rails under wheelset k at time t are the track at V·t + (x_k − x_rear); after the run the
    elements are back on perfect track."""
    built, U_y = curve
    track = sine(0.5e-3, 40.0, 200.0)
    sim, samples, _ = _run(built, U_y, track, 0.2)
    ahead = [built.spec.body(n).position[0] - built.spec.body("wheelset4").position[0] for n in sim.wheelsets]
    assert ahead == [20.0, 17.5, 2.5, 0.0]
    V = 300 / KMH
    for s in samples[::10]:
        np.testing.assert_allclose(s["rail_y"], track.at(V * s["t"] + np.array(ahead))[0], atol=1e-12)
    assert all(e.rail == (0.0, 0.0, 0.0) for e in sim.elements)


SINE = (0.5e-3, 40.0, 300 / KMH)   # alignment amplitude (m), wavelength (m), speed (m/s)


@pytest.fixture(scope="module")
def sine_run():
    """Straight track, 300 km/h (below the 502 km/h critical speed), alignment 0.5 mm at λ = 40 m, 8 s
    from the equilibrium: the mean + sine fits at V/λ of every wheelset's lateral displacement (on the
    design track) and of the alignment under each wheelset over 4–6 s and 6–8 s, as (amplitude m,
    phase ° of A·cos(ωt + phase), rms residual m); and (built, U_y)."""
    amplitude, wavelength, V = SINE
    r = resolve_case({"model": "paper_vehicle", "radius": "inf", "cant": 0.0})
    built = build(r.model.spec, r.track)
    solve_equilibrium(built, V, r.U_y)
    sim = Simulation(built, r.U_y, 2e-3, tqdm(disable=True), track=sine(amplitude, wavelength, V * 8.0 + 30.0))
    _, samples, ok = run_periods(sim, sim.state(), lambda t: V, 8.0, lambda ps: False)
    assert ok
    t = np.array([s["t"] for s in samples])
    rail = np.array([s["rail_y"] for s in samples])
    y = np.array([s["y"] for s in samples]) + rail   # on the design track
    omega = 2 * np.pi * V / wavelength
    fits = []
    for lo, hi in ((4.0, 6.0), (6.0, 8.0)):
        m = (t >= lo) & (t < hi)
        basis = np.column_stack([np.ones(m.sum()), np.cos(omega * t[m]), np.sin(omega * t[m])])
        window = []
        for signal in (y[m], rail[m]):
            c, *_ = np.linalg.lstsq(basis, signal, rcond=None)
            window.append((np.hypot(c[1], c[2]), np.degrees(np.arctan2(-c[2], c[1])),
                           np.std(signal - basis @ c, axis=0)))
        fits.append(window)
    return fits, (built, r.U_y)


def test_lateral_sine_gives_a_steady_response_at_the_excitation_frequency(sine_run):
    """Over 4–6 s and 6–8 s every wheelset's lateral displacement is a sine at V/λ = 2.08 Hz (the fit
    leaves < 1 % of its amplitude) with the same amplitude (0.3 %) and phase (0.3°) in both windows, of
    the order of the alignment; the phases of the wheelsets differ by (about) the track's lag between them."""
    fits, _ = sine_run
    ((a1, p1, e1), _), ((a2, p2, e2), _) = fits
    assert np.all(e1 < 0.01 * a1) and np.all(e2 < 0.01 * a2)
    np.testing.assert_allclose(a2, a1, rtol=3e-3)
    assert np.abs((p2 - p1 + 180) % 360 - 180).max() < 0.3
    assert np.all((0.2e-3 < a2) & (a2 < 2e-3)), a2
    _, wavelength, _ = SINE
    lag = 360.0 * (20.0 - 17.5) / wavelength          # wheelsets 1 and 2: 2.5 m apart, 22.5°
    assert abs(p2[0] - p2[1] - lag) < 3.0


def test_linear_alignment_response_equals_the_time_integration(sine_run):
    """The frequency response of the linearization (stability.numerics.track_response) at V/λ gives
    the time integration's steady wheelset amplitudes (6–8 s) within 2 % and its phases, against the
    alignment under the rearmost wheelset, within 2° (measured: 0.2 % and 0.02°)."""
    fits, (built, U_y) = sine_run
    _, ((a, p, _), (_, p_rail, _)) = fits
    amplitude, wavelength, V = SINE
    response = track_response(built, U_y, V, [V / wavelength])
    h = response.wheelset_y[0]
    np.testing.assert_allclose(np.abs(h) * amplitude, a, rtol=0.02)
    phase = p - p_rail[-1]   # the rearmost wheelset is the last
    assert np.abs((np.degrees(np.angle(h)) - phase + 180) % 360 - 180).max() < 2.0, (np.degrees(np.angle(h)), phase)


def test_uniform_alignment_moves_the_vehicle_with_the_track(sine_run):
    """At ω = 0 (wavelength → ∞: every wheelset in phase) the vehicle translates with the track: 1 mm/mm
    for every wheelset and frame, ΣY zero (the forcing columns' sign and size)."""
    _, (built, U_y) = sine_run
    response = track_response(built, U_y, SINE[2], [0.0])
    np.testing.assert_allclose(response.wheelset_y, 1.0, atol=1e-6)
    np.testing.assert_allclose(response.frame_y, 1.0, atol=1e-6)
    assert np.abs(response.sum_y).max() < 1e-6 * np.abs(track_response(built, U_y, SINE[2], [1.0]).sum_y).max()
    assert set(response.to_dict()["frequencies"][0]["wheelsets"]) == set(response.wheelsets)


def test_rms_response_is_the_integral_of_the_psd(sine_run):
    """A flat alignment PSD S0 over 0–0.01 Hz, where the vehicle follows the track (|H| = 1 to 1e-3):
    the wheelsets' rms is that of the alignment, √(S0·Δn) with Δn = 0.01 Hz / V."""
    _, (built, U_y) = sine_run
    V, S0 = SINE[2], 1e-6
    response = track_response(built, U_y, V, np.linspace(0.0, 0.01, 11))
    rms = response.rms(lambda n: np.full_like(n, S0))
    np.testing.assert_allclose(rms["wheelset_y"], math.sqrt(S0 * 0.01 / V), rtol=1e-3)


# --- railhunt track-run ----------------------------------------------------------------------------
def test_track_run_command_writes_histories_and_a_figure(tmp_path, capsys):
    """120 m at 300 km/h over a 1 mm, 30 m lateral sine on the curve: status ok, the documented JSON
    keys, one CSV row per step with the columns per wheelset and frame; the irregularity faded in
    (zero under every wheelset at the start)."""
    import csv

    from stability.app.cli import main

    code = main(["track-run", "paper_vehicle", "--radius", "6000", "--cant", "0.06", "--track", "sine:1:30",
                 "--speed", "300", "--length", "120", "--no-progress", "--json", "--out", str(tmp_path)])
    data = json.loads(capsys.readouterr().out)
    assert code == 0, data
    assert data["status"] == "ok" and data["speed_kmh"] == pytest.approx(300.0) and data["length_m"] == 120.0
    assert set(data["wheelsets"]) == {f"wheelset{k}" for k in range(1, 5)} and set(data["frames"]) == {"frame1", "frame2"}
    for w in data["wheelsets"].values():
        assert set(w) == {"max_y_mm", "max_sum_y_kN", "max_y_over_q", "flange_share"} and w["max_y_mm"] > 0.1
    with (tmp_path / "track_run.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == data["steps"] == round(120 / (300 / KMH) / 2e-3)
    assert {"wheelset4_y_mm", "wheelset1_alignment_mm", "wheelset2_sum_y_kN", "wheelset3_y_over_q_left",
            "wheelset1_flange", "frame2_acc_ms2"} <= set(rows[0])
    assert all(float(rows[0][f"wheelset{k}_alignment_mm"]) == 0.0 for k in range(1, 5))
    assert max(abs(float(r["wheelset1_alignment_mm"])) for r in rows) == pytest.approx(1.0, rel=1e-3)
    # what an animation draws: each moving body's lateral coordinate and yaw; a wheelset's is its shift on the
    # design track (to 1e-4 mm on this curve); the case the run was made for, which animate --track-run checks
    assert {f"{b}_{q}" for b in ("carbody", "frame1", "frame2", "wheelset1", "wheelset4")
            for q in ("lateral_mm", "yaw_mrad")} <= set(rows[0])
    assert max(abs(float(r["wheelset3_lateral_mm"]) - float(r["wheelset3_y_track_mm"])) for r in rows) < 1e-4
    assert data["inputs"]["track"]["radius"] == 6000.0 and data["inputs"]["model"] == "paper_vehicle"
    assert (tmp_path / "fig_track_run.png").stat().st_size > 0 and (tmp_path / "track_run.json").exists()


@pytest.mark.parametrize("argv, message", [
    (["--track", "sine:1"], "--track 'sine:1'"),
    (["--track", "nofile.csv"], "--track 'nofile.csv'"),
    (["--track", "ore-low", "--length", "0"], "--length: 0 m: must be in"),
    (["--track", "ore-low", "--speed", "0"], "--speed: 0 km/h: must be in"),
])
def test_track_run_refuses_bad_options(argv, message, capsys):
    from stability.app.cli import main

    argv = ["track-run", "paper_vehicle", "--speed", "300", "--no-progress", *argv]
    assert main(argv) == 2
    assert message in capsys.readouterr().err


def test_track_step_resolves_the_shortest_wavelength():
    """track_step: 16 steps at least in the period of the track's shortest wavelength at the speed, from the
    2 ms default down by halves (to the flange step): a synthetic band's shortest wavelength, a sine's,
    half a kink's length, else (a measured file) the samples' Nyquist wavelength."""
    from stability.numerics.nonlinear import FLANGE_STEP, STEP
    from stability.numerics.track_run import track_step

    ore = parse_track("ore-low", 400.0, seed=0)
    assert ore.resolved_wavelength == 3.0 and ore.faded_in(20.0, 50.0).resolved_wavelength == 3.0
    assert track_step(ore, 300 / 3.6) == STEP                  # 3 m / (83.3 m/s · 16) = 2.25 ms
    assert track_step(ore, 340 / 3.6) == STEP / 2              # 1.99 ms
    assert track_step(ore, 600 / 3.6) == STEP / 2              # 1.13 ms
    assert track_step(ore, 700 / 3.6) == STEP / 4              # 0.96 ms
    assert track_step(sine(0.5e-3, 40.0, 400.0), 500 / 3.6) == STEP
    assert track_step(kink(1e-3, 10.0, 400.0), 470 / 3.6) == STEP     # its main lobe down to 5 m: 2.4 ms
    measured = Irregularity(ore.distance, ore.values, "a file")
    assert measured.shortest_wavelength is None and measured.resolved_wavelength == pytest.approx(0.5, abs=0.01)
    assert track_step(measured, 300 / 3.6) == FLANGE_STEP


def test_a_wider_gauge_lowers_a_wheelset_on_cones():
    """Conical wheels (conicity λ) on knife-edge rails, the gauge Δg wider: each wheel meets its rail
    Δg/2 further out, so both roll on r0 − λ·Δg/2 and the centred wheelset sinks by λ·Δg/2 (to first
    order) with no roll; Δg = 0 is the perfect track bit for bit."""
    r = resolve_case({"model": "paper_vehicle", "contact": "cone", "radius": math.inf})
    built = build(r.model.spec, r.track)
    element = built.wheel_rail["wheelset1"]
    cone = built.spec.contact.conicity
    q, q_t = (np.array(x, dtype=float) for x in built.node_coordinates("wheelset1"))
    q[1] -= element.lateral_shift(q)          # centred
    base = element.geometry(0.0)
    reference = element.evaluate(q, q_t)
    try:
        element.gauge = 0.0
        assert element.evaluate(q, q_t).N.tolist() == reference.N.tolist()
        element.gauge = 4e-3
        g = element._gauged(0.0, 2e-3)
        wide = element.evaluate(q, q_t)
    finally:
        element.gauge = 0.0
    np.testing.assert_allclose(wide.r, reference.r - cone * 2e-3, rtol=0, atol=1e-9)
    # to first order in (Δg/2)/b (0.27 % of the sink here: the pose from the table's ζ_i = z_r + a_i·φ_r)
    assert g[element.column("z_r")] == pytest.approx(base[element.column("z_r")] - cone * 2e-3, abs=1e-6)
    assert abs(g[element.column("roll_r")]) < 1e-9
