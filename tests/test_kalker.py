"""Kalker linear creep coefficients: table rows, interpolation in g and nu, asymptotes, f_ij."""

import csv
import re
from pathlib import Path

import numpy as np
import pytest

import wheelrail
from wheelrail.hertz import hertz_constants, relative_curvatures
from wheelrail.kalker import (
    C33_LEVELS,
    G_MIN_TABLE,
    c33_strip_limit,
    creep_coefficients,
    kalker_coefficients,
    linear_theory,
    linear_theory_extrapolated,
    linear_theory_grid,
    spin_coefficient,
)
from wheelrail.material import STEEL

CSV = Path(wheelrail.__file__).with_name("data") / "kalker_linear_creep.csv"
NUS = {"0": 0.0, "025": 0.25, "05": 0.5}


def _rows():
    with CSV.open(newline="") as fh:
        return list(csv.DictReader(fh))


def _linrol_data():
    """Kalker's Table E.3 as in CONTACT's linrol data statement (data/contact_linrol_table_e3.txt):
    (case, row, coefficient, nu) in Fortran order ((((cij(icase,irow,inu,icoef), inu), icoef), irow), icase)."""
    text = (CSV.parent / "contact_linrol_table_e3.txt").read_text()
    body = text.split("data ((((cij", 1)[1].split("/", 1)[1]
    values = [float(v) for v in re.findall(r"(?<![\w.])(\d*\.\d+)", body)]
    assert len(values) == 2 * 10 * 3 * 3
    return np.array(values).reshape(2, 10, 3, 3)


def test_table_is_contacts_linrol_data():
    """kalker_linear_creep.csv holds exactly the numbers of CONTACT's linrol (its source)."""
    data = _linrol_data()
    rows = _rows()
    assert len(rows) == 20
    for row in rows:
        case = 0 if row["case"] == "a_le_b" else 1
        i = round(10 * float(row["g"])) - 1   # both cases: row irow <-> g = irow/10
        for k, ij in enumerate(("11", "22", "23")):
            got = [float(row[f"C{ij}_nu{n}"]) for n in NUS]
            np.testing.assert_array_equal(got, data[case, i, k], err_msg=f"{row['case']} g={row['g']} C{ij}")


@pytest.mark.parametrize("row", _rows(), ids=lambda r: f"{r['case']}-g{r['g']}")
def test_every_row_reproduced_at_its_g(row):
    g = float(row["g"])
    a_over_b = g if row["case"] == "a_le_b" else 1.0 / g
    for key, nu in NUS.items():
        c = kalker_coefficients(a_over_b, nu)
        expected = [float(row[f"C{ij}_nu{key}"]) for ij in ("11", "22", "23")]
        np.testing.assert_allclose(c, expected, rtol=1e-13, err_msg=f"nu={nu}")


def test_linear_interpolation_between_rows():
    # nu = 0 and 0.5 reduce the 1/C parabola to one column: plain linear interpolation in g
    c = kalker_coefficients(0.15, 0.0)  # halfway between the a<=b rows g = 0.1 and 0.2
    np.testing.assert_allclose(c, [(2.51 + 2.59) / 2, (2.51 + 2.59) / 2, (0.334 + 0.483) / 2], rtol=1e-13)
    c = kalker_coefficients(1.0 / 0.275, 0.5)  # a > b, g = b/a = 0.275: 3/4 of the way from 0.2 to 0.3
    np.testing.assert_allclose(c, [0.25 * 8.82 + 0.75 * 7.34, 0.25 * 9.79 + 0.75 * 7.51,
                                   0.25 * 7.89 + 0.75 * 5.01], rtol=1e-13)


def test_nu_interpolation_hand_computation():
    """g = 1, nu = 0.28. Lagrange weights: 8(0.03)(-0.22) = -0.0528, -16(0.28)(-0.22) = 0.9856,
    8(0.28)(0.03) = 0.0672. 1/C11 = -0.0528/3.40 + 0.9856/4.12 + 0.0672/5.20 = 0.2366170 -> 4.226240;
    1/C22 = -0.0528/3.40 + 0.9856/3.67 + 0.0672/3.98 = 0.2699109 -> 3.704927;
    1/C23 = -0.0528/1.33 + 0.9856/1.47 + 0.0672/1.63 = 0.6720039 -> 1.488087."""
    np.testing.assert_allclose(kalker_coefficients(1.0, 0.28), [4.226240, 3.704927, 1.488087],
                               rtol=4e-7)  # hand values rounded to 7 digits


def test_vectorised_broadcasting():
    r = np.array([[0.05, 0.3], [1.0, 12.0]])
    c11, c22, c23 = kalker_coefficients(r, 0.28)
    assert c11.shape == c22.shape == c23.shape == (2, 2)
    for i in range(2):
        for j in range(2):
            np.testing.assert_allclose([c11[i, j], c22[i, j], c23[i, j]], kalker_coefficients(r[i, j], 0.28),
                                       rtol=1e-15)
    c11, c22, c23 = kalker_coefficients(np.array([0.05, 0.7, 14.0]), 0.25)  # mixed asymptote/table
    assert c11[1] == pytest.approx(3.81, rel=1e-13) and c23[1] == pytest.approx(1.14, rel=1e-13)
    assert c11[0] == pytest.approx(np.pi**2 / 3, rel=1e-14) and c22[0] == pytest.approx(np.pi**2 / 4, rel=1e-14)


# Jump |asymptote(g -> 0.1-) / table(0.1) - 1| measured per case, coefficient (C11, C22, C23), nu.
# The table has three digits and Kalker's asymptotes are only asymptotic, so a few % is expected;
# a wrong formula (a missing factor, a swapped case) would be off by tens of % or more.
JUMPS = {
    ("a_le_b", 0.0): (0.0170, 0.0170, 0.0085), ("a_le_b", 0.25): (0.0061, 0.0209, 0.0490),
    ("a_le_b", 0.5): (0.0175, 0.0247, 0.0599), ("a_gt_b", 0.0): (0.0300, 0.0300, 0.0095),
    ("a_gt_b", 0.25): (0.0360, 0.0232, 0.0007), ("a_gt_b", 0.5): (0.0431, 0.0184, 0.0025),
}


@pytest.mark.parametrize("case, nu", JUMPS)
def test_asymptotes_join_table_at_g_min(case, nu):
    r_table = G_MIN_TABLE if case == "a_le_b" else 1.0 / G_MIN_TABLE
    r_asym = r_table * (1 - 1e-12) if case == "a_le_b" else r_table * (1 + 1e-12)
    table = np.array(kalker_coefficients(r_table, nu))
    asym = np.array(kalker_coefficients(r_asym, nu))
    np.testing.assert_allclose(np.abs(asym / table - 1.0), JUMPS[(case, nu)], atol=1e-4)
    assert np.all(np.abs(asym / table - 1.0) < 0.065)


def test_asymptotes_closed_form_values():
    g, nu = 0.01, 0.28
    c11, c22, c23 = kalker_coefficients(g, nu)  # a < b
    assert c11 == pytest.approx(np.pi**2 / (4 * (1 - nu)), rel=1e-14)
    assert c22 == pytest.approx(np.pi**2 / 4, rel=1e-14)
    assert c23 == pytest.approx(np.pi * 0.1 / (3 * (1 - nu)) * (1 + nu * (np.log(1600) - 5)), rel=1e-14)
    c11, c22, c23 = kalker_coefficients(1 / g, nu)  # a > b
    lam = np.log(16 / g**2)
    k = 3 - np.log(4)
    assert c11 == pytest.approx(2 * np.pi / ((lam - 2 * nu) * g) * (1 + k / (lam - 2 * nu)), rel=1e-14)
    d = (1 - nu) * lam + 2 * nu
    assert c22 == pytest.approx(2 * np.pi / g * (1 + (1 - nu) * k / d) / d, rel=1e-14)
    assert c23 == pytest.approx(2 * np.pi / (3 * g**1.5 * ((1 - nu) * lam - 2 + 4 * nu)), rel=1e-14)


def test_extreme_ratios_finite_and_positive():
    r = np.logspace(-6, 6, 121)
    c = np.array(kalker_coefficients(r, 0.28))
    assert np.all(np.isfinite(c) & (c > 0))


@pytest.mark.parametrize("bad", [0.0, -1.0, np.nan, np.inf])
def test_bad_ratio_raises(bad):
    with pytest.raises(ValueError, match="a_over_b"):
        kalker_coefficients(bad, 0.28)


@pytest.mark.parametrize("bad", [-0.01, 0.51, np.nan])
def test_bad_nu_raises(bad):
    with pytest.raises(ValueError, match=r"nu = .*must be in \[0, 0.5\]"):
        kalker_coefficients(1.0, bad)


# --- dimensional creep coefficients -----------------------------------------------------------


def test_creep_coefficients_scaling():
    a, b = np.array([6.4e-3, 3e-3]), np.array([4.8e-3, 5e-3])
    G, nu = STEEL.G, STEEL.nu
    f11, f22, f23, f33 = creep_coefficients(a, b, G, nu)
    c11, c22, c23 = kalker_coefficients(a / b, nu)
    c = np.sqrt(a * b)
    np.testing.assert_allclose(f11, G * c**2 * c11, rtol=1e-14)
    np.testing.assert_allclose(f22, G * c**2 * c22, rtol=1e-14)
    np.testing.assert_allclose(f23, G * c**3 * c23, rtol=1e-14)
    np.testing.assert_allclose(f33, G * c**4 * spin_coefficient(a / b, nu), rtol=1e-14)  # "kalker": default
    assert np.all(creep_coefficients(a, b, G, nu, spin_spin="zero")[3] == 0.0)
    f33 = creep_coefficients(a, b, G, nu, spin_spin=1.2)[3]
    np.testing.assert_allclose(f33, G * c**4 * 1.2, rtol=1e-14)


def test_creep_coefficients_typical_tread_contact():
    """70 kN on a 0.46 m wheel / 0.3 m rail head: f11 ~ 1e7 N, the usual order of magnitude."""
    A, B = relative_curvatures(0.46, 0.0, 1 / 0.3, 0.025)
    a, b = hertz_constants(A, B).semi_axes(7e4)
    f11, f22, f23, f33 = creep_coefficients(a, b, STEEL.G, STEEL.nu)
    assert 5e6 < f11 < 2e7 and 5e6 < f22 < 2e7 and f11 > f22 and 1e3 < f23 < 1e5


def test_creep_coefficients_no_contact_is_zero():
    f = creep_coefficients([0.0, 5e-3, 0.0], [0.0, 0.0, 4e-3], STEEL.G, STEEL.nu, spin_spin=1.0)
    assert all(np.all(x == 0.0) for x in f)


@pytest.mark.parametrize("kwargs, match", [
    ({"a": -1e-3}, "semi-axes"), ({"b": np.nan}, "semi-axes"), ({"G": 0.0}, "G ="),
    ({"spin_spin": "table"}, "spin_spin"), ({"spin_spin": -0.5}, "C33"),
])
def test_creep_coefficients_bad_input(kwargs, match):
    args = {"a": 5e-3, "b": 4e-3, "G": STEEL.G, "nu": STEEL.nu} | kwargs
    with pytest.raises(ValueError, match=match):
        creep_coefficients(**args)


def test_coefficients_per_unit_load_scale_with_load():
    """creep_coefficients(a1, b1) are per unit load: f11, f22 ~ N^(2/3), f23 ~ N, f33 ~ N^(4/3)."""
    h = hertz_constants(*relative_curvatures([0.46, 0.44], [0.0, 2.0], [1 / 0.3, 1 / 0.08], [0.03, 0.9]))
    unit = creep_coefficients(h.a1, h.b1, STEEL.G, STEEL.nu, spin_spin=1.1)
    N = np.array([6.3e4, 8.1e4])
    a, b = h.semi_axes(N)
    loaded = creep_coefficients(a, b, STEEL.G, STEEL.nu, spin_spin=1.1)
    for f_unit, f_loaded, k in zip(unit, loaded, (2, 2, 3, 4)):
        np.testing.assert_allclose(f_loaded, f_unit * N ** (k / 3), rtol=1e-13)


# --- C33: Kalker's linear theory solved by railhunt (data/kalker_c33.csv) -------------------------

C33_CSV = CSV.with_name("kalker_c33.csv")


def _c33_rows():
    with C33_CSV.open(newline="") as fh:
        return list(csv.DictReader(line for line in fh if not line.startswith("#")))


def _c33(case, g, nu, column="C33"):
    (row,) = [r for r in _c33_rows() if r["case"] == case and float(r["g"]) == g and float(r["nu"]) == nu]
    return float(row[column])


def test_c33_table_layout():
    from wheelrail.kalker import C33_ROWS, NUS as TABLE_NUS
    rows = _c33_rows()
    assert [(r["case"], float(r["g"]), float(r["nu"])) for r in rows] == [
        (case, g, nu) for case, gs in C33_ROWS.items() for g in gs for nu in TABLE_NUS]
    header = C33_CSV.read_text().splitlines()[:2]
    assert "linear_theory" in header[0] and ", ".join(map(str, C33_LEVELS)) in header[1]
    values = np.array([[float(r[k]) for k in ("C11", "C22", "C23", "C32", "C33", "C33_err")] for r in rows])
    assert np.all(np.isfinite(values) & (values > 0))
    assert np.all(values[:, 5] < 0.025 * values[:, 4])   # Richardson corrections below 2.5 %


def test_solver_reproduces_kalker_table_e3():
    """The C11, C22, C23 that the solver computes beside C33 agree with Kalker's Table E.3 (CONTACT's
    copy) within 1.5 %: Kalker's values carry three digits (rounding up to 0.5 %, e.g. 10.7) and both
    his and this discretisation have their own error (the largest difference is 1.1 %, C22 at
    a/b = 10, nu = 0.25: 12.94 against 12.8)."""
    n = 0
    for row in _rows():
        for key, nu in NUS.items():
            for ij in ("11", "22", "23"):
                case = "a_le_b" if float(row["g"]) == 1.0 else row["case"]   # the row g = 1 appears once
                computed = _c33(case, float(row["g"]), nu, f"C{ij}")
                assert computed == pytest.approx(float(row[f"C{ij}_nu{key}"]), rel=0.015), (row["case"], row["g"], nu, ij)
                n += 1
    assert n == 20 * 3 * 3


def test_solver_reciprocity_and_nu0_symmetry():
    """C23 (F_y under spin) = C32 (M_z under lateral creepage) holds exactly for the continuum; the
    solution keeps it within 1 %. For nu = 0 the x and y problems decouple into the same equation, so
    C11 = C22 to every printed digit."""
    for row in _c33_rows():
        assert float(row["C23"]) == pytest.approx(float(row["C32"]), rel=0.01)
        if float(row["nu"]) == 0.0:
            assert row["C11"] == row["C22"]


@pytest.mark.parametrize("nu", [0.0, 0.25, 0.5])
def test_c33_tends_to_the_strip_limit(nu):
    """a < b, g -> 0: C33 -> pi^2/(16 (1 - nu) g) (c33_strip_limit); the deviation shrinks with g and is
    below 1 % at g = 0.02."""
    dev = [abs(_c33("a_le_b", g, nu) / float(c33_strip_limit(g, nu)) - 1.0) for g in (0.1, 0.05, 0.02)]
    assert dev[0] > dev[1] > dev[2] and dev[2] < 0.01


def test_c33_monotone_in_g():
    """C33 falls as the contact widens (a < b: g = a/b up) and as it lengthens (a > b: g = b/a down),
    in the range where the table's error estimate is small (g >= 0.1)."""
    for nu in (0.0, 0.25, 0.5):
        wide = [_c33("a_le_b", g, nu) for g in (0.1, 0.15, 0.2, 0.3, 0.5, 0.7, 1.0)]
        long = [_c33("a_le_b", 1.0, nu)] + [_c33("a_gt_b", g, nu) for g in (0.9, 0.7, 0.5, 0.3, 0.2, 0.1)]
        assert np.all(np.diff(wide) < 0) and np.all(np.diff(long) < 0)


@pytest.mark.parametrize("case, g, nu", [("a_le_b", 1.0, 0.25), ("a_le_b", 0.3, 0.5), ("a_le_b", 0.05, 0.0),
                                         ("a_gt_b", 0.5, 0.25)])
def test_c33_table_reproduced_on_coarser_grids(case, g, nu):
    """The shipped values are the solver's: recomputed on levels 12, 16, 24 (a quarter of the elements
    of the shipped levels; 0.5 s each) they agree within 0.5 % (a > b at small g needs the finer levels,
    see the slow test)."""
    c, _ = linear_theory_extrapolated(g if case == "a_le_b" else 1.0 / g, nu, (12, 16, 24))
    assert c[4] == pytest.approx(_c33(case, g, nu), rel=0.005)


@pytest.mark.slow
@pytest.mark.parametrize("case, g, nu", [("a_gt_b", 0.05, 0.25), ("a_gt_b", 0.1, 0.0), ("a_le_b", 0.15, 0.5)])
def test_c33_table_reproduced_at_the_shipped_levels(case, g, nu):
    c, err = linear_theory_extrapolated(g if case == "a_le_b" else 1.0 / g, nu, C33_LEVELS)
    assert c[4] == pytest.approx(_c33(case, g, nu), rel=1e-4)
    assert err[4] == pytest.approx(_c33(case, g, nu, "C33_err"), rel=0.05, abs=1e-5)


def test_spin_coefficient_at_the_rows():
    for row in _c33_rows():
        g, nu = float(row["g"]), float(row["nu"])
        a_over_b = g if row["case"] == "a_le_b" else 1.0 / g
        assert float(spin_coefficient(a_over_b, nu)) == pytest.approx(float(row["C33"]), rel=1e-12)


@pytest.mark.parametrize("a_over_b, nu", [(0.125, 0.28), (0.45, 0.28), (0.04, 0.28), (1.0, 0.28), (0.25, 0.1),
                                          (0.6, 0.4)])
def test_spin_coefficient_between_rows_against_the_solver(a_over_b, nu):
    """Off the rows and off nu = 0, 0.25, 0.5 (a <= b, where the coarse levels are accurate to 0.1 %)."""
    c, _ = linear_theory_extrapolated(a_over_b, nu, (12, 16, 24))
    assert float(spin_coefficient(a_over_b, nu)) == pytest.approx(c[4], rel=0.005)


@pytest.mark.slow
@pytest.mark.parametrize("a_over_b, nu", [(8.0, 0.28), (10.0, 0.28), (1 / 0.045, 0.28), (1 / 0.65, 0.28),
                                          (1 / 0.35, 0.4)])
def test_spin_coefficient_long_contacts_against_the_solver(a_over_b, nu):
    """a > b (flange contacts have a/b ~ 15-25): within 1 % of the solver at the shipped levels (measured
    0.06-0.25 % at nu = 0.28, 0.50 % at nu = 0.4), where the 1/C parabola in nu of C11..C23 would be
    3-6 % low at nu = 0.28."""
    c, _ = linear_theory_extrapolated(a_over_b, nu, C33_LEVELS)
    assert float(spin_coefficient(a_over_b, nu)) == pytest.approx(c[4], rel=0.01)


def test_spin_coefficient_limits_and_continuity():
    nu = 0.28
    g = np.array([1e-4, 1e-3, 0.01, 0.0199])
    np.testing.assert_allclose(spin_coefficient(g, nu), c33_strip_limit(g, nu), rtol=1e-14)
    np.testing.assert_allclose(spin_coefficient(1.0 / g, nu), spin_coefficient(50.0, nu), rtol=1e-14)
    # the strip limit joins the g = 0.02 row within 1 %, and both sides of a = b meet
    assert float(spin_coefficient(0.02 * (1 - 1e-9), nu) / spin_coefficient(0.02, nu)) == pytest.approx(1.0, abs=0.01)
    assert float(spin_coefficient(1 - 1e-9, nu)) == pytest.approx(float(spin_coefficient(1 + 1e-9, nu)), rel=1e-7)
    r = np.logspace(-6, 6, 241)
    c = spin_coefficient(r, nu)
    assert np.all(np.isfinite(c) & (c > 0)) and c.shape == r.shape
    with pytest.raises(ValueError, match="a_over_b"):
        spin_coefficient(0.0, nu)
    with pytest.raises(ValueError, match="nu"):
        spin_coefficient(1.0, 0.6)


def test_linear_theory_circle_and_input_checks():
    """Circle, nu = 0.25, 16 x 16 elements per half: Kalker's C11 = 4.12, C22 = 3.67 within 1 %; C23
    and C32, which converge from either side, bracket his 1.47 within 2 %; the grid shape follows a/b;
    bad input raises."""
    c11, c22, c23, c32, c33 = linear_theory(1.0, 0.25, 16, 16)
    np.testing.assert_allclose([c11, c22], [4.12, 3.67], rtol=0.01)
    assert c32 < 1.47 < c23 and c23 / c32 < 1.02
    assert c33 == pytest.approx(_c33("a_le_b", 1.0, 0.25), rel=0.005)
    assert linear_theory_grid(1.0, 32) == (32, 32) and linear_theory_grid(0.1, 32) == (32, 32)
    assert linear_theory_grid(16.0, 32) == (64, 16)
    for args in ((0.0, 0.25, 8, 8), (1.0, 0.6, 8, 8), (1.0, 0.25, 1, 8)):
        with pytest.raises(ValueError):
            linear_theory(*args)
