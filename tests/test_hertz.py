"""Hertz contact: closed-form circle, published m/n table, independent quadrature, material."""

import numpy as np
import pytest
from scipy.integrate import quad

from wheelrail.hertz import (
    HertzConstants,
    _curvature_ratio,
    axis_ratio,
    hertz_constants,
    relative_curvatures,
)
from wheelrail.material import STEEL, Material


# --- material ---------------------------------------------------------------------------------


def test_material_defaults_and_moduli():
    assert STEEL.E == 2.1e11 and STEEL.nu == 0.28
    assert STEEL.G == pytest.approx(2.1e11 / 2.56, rel=1e-15)
    # E* = G/(1 - nu) for two bodies of the same material
    assert STEEL.contact_modulus == pytest.approx(STEEL.G / (1 - STEEL.nu), rel=1e-14)


@pytest.mark.parametrize("kwargs, field", [({"E": 0.0}, "E"), ({"E": -1e9}, "E"), ({"E": float("nan")}, "E"),
                                           ({"nu": -0.01}, "nu"), ({"nu": 0.51}, "nu"),
                                           ({"nu": float("nan")}, "nu")])
def test_material_validation(kwargs, field):
    with pytest.raises(ValueError, match=rf"Material\.{field}"):
        Material(**kwargs)


def test_material_bounds_allowed():
    assert Material(nu=0.0).G == pytest.approx(1.05e11)
    assert Material(nu=0.5).contact_modulus == pytest.approx(2.1e11 / 1.5)


# --- curvatures -------------------------------------------------------------------------------


def test_relative_curvatures_values():
    A, B = relative_curvatures([0.46, 0.43], [0.0, -1 / 0.5], [1 / 0.3, 1 / 0.08], [0.0, 0.0])
    np.testing.assert_allclose(A, [0.5 / 0.46, 0.5 / 0.43], rtol=1e-15)
    np.testing.assert_allclose(B, [0.5 / 0.3, 0.5 * (1 / 0.08 - 2.0)], rtol=1e-15)
    # Meusnier: the rolling-direction curvature of the wheel is cos(delta)/r
    A, B = relative_curvatures([0.46, 0.43], [0.0, -1 / 0.5], [1 / 0.3, 1 / 0.08], [0.05, -1.2])
    np.testing.assert_allclose(A, [0.5 * np.cos(0.05) / 0.46, 0.5 * np.cos(1.2) / 0.43], rtol=1e-15)
    np.testing.assert_allclose(B, [0.5 / 0.3, 0.5 * (1 / 0.08 - 2.0)], rtol=1e-15)


def test_relative_curvatures_conformal_raises_with_values():
    # concave wheel throat (R = 0.30 m) on a rail of R = 0.31 m: B < 0, conformal contact
    with pytest.raises(ValueError, match=r"curv_wheel.*conformal.*-3\.33333, 3\.22581"):
        relative_curvatures([0.46, 0.46], [0.0, -1 / 0.30], [1 / 0.3, 1 / 0.31], 0.0)
    with pytest.raises(ValueError, match=r"B = .*> 0"):
        relative_curvatures(0.46, 0.0, 0.0, 0.0)


@pytest.mark.parametrize("r", [0.0, -0.46, np.inf, np.nan])
def test_relative_curvatures_bad_radius(r):
    with pytest.raises(ValueError, match="r_rolling"):
        relative_curvatures(r, 0.0, 1 / 0.3, 0.0)


@pytest.mark.parametrize("delta", [np.pi / 2, -2.0, np.nan, np.inf])
def test_relative_curvatures_bad_contact_angle(delta):
    with pytest.raises(ValueError, match=r"contact_angle.*\|delta\| < pi/2"):
        relative_curvatures([0.46, 0.44], 0.0, 1 / 0.3, [0.0, delta])


# --- Meusnier: the wheel as a torus or a cone, curvatures from the parametrised surface ---------


def _normal_curvature_along_parallel(surface, t0, h=1e-4):
    """Normal curvature of a surface of revolution X(t, psi) (t: meridian parameter, psi: angle
    about the axle) in the direction of the parallel circle through X(t0, 0): II(X_psi, X_psi) /
    I(X_psi, X_psi), with the derivatives by central differences and the unit normal from the cross
    product of the tangents, oriented into the wheel (curvature > 0 where the wheel is convex).
    Uses no contact angle and no formula for the curvature."""
    X = lambda t, psi: np.asarray(surface(t, psi), dtype=float)  # noqa: E731
    x_psi = (X(t0, h) - X(t0, -h)) / (2 * h)
    x_psipsi = (X(t0, h) - 2 * X(t0, 0.0) + X(t0, -h)) / h**2
    x_t = (X(t0 + h, 0.0) - X(t0 - h, 0.0)) / (2 * h)
    n = np.cross(x_t, x_psi)
    n /= np.linalg.norm(n)
    if n @ (np.array([0.0, X(t0, 0.0)[1], 0.0]) - X(t0, 0.0)) < 0:  # orient towards the axle side
        n = -n
    return float(x_psipsi @ n / (x_psi @ x_psi))


def _torus(R_c, rho):
    """Wheel whose profile is a circle of radius rho (centre R_c from the axle, the y axis); t is the
    angle of the profile normal from the radial direction, i.e. the contact angle there."""
    def X(t, psi):
        r = R_c + rho * np.cos(t)
        return (r * np.sin(psi), rho * np.sin(t), -r * np.cos(psi))
    return X


def _cone(r0, delta):
    """Conical wheel: radius r0 - tan(delta)·s at axial position s; t = s (m)."""
    def X(t, psi):
        r = r0 - np.tan(delta) * t
        return (r * np.sin(psi), t, -r * np.cos(psi))
    return X


@pytest.mark.parametrize("delta", [0.0, 0.05, 0.3, 0.7, 1.0, 1.2, -0.9])
def test_rolling_curvature_of_a_torus(delta):
    """Wheel flange as a torus (profile radius 15 mm, centre 0.47 m from the axle): the rolling-
    direction curvature of the wheel from its parametrisation equals 2 A of relative_curvatures
    (with a straight rail, the rail contributes nothing to A)."""
    R_c, rho = 0.47, 0.015
    kappa = _normal_curvature_along_parallel(_torus(R_c, rho), delta)
    r = R_c + rho * np.cos(delta)
    A, _ = relative_curvatures(r, 1 / rho, 1 / 0.3, delta)
    assert 2 * float(A) == pytest.approx(kappa, rel=1e-6)
    if abs(delta) > 0.6:  # the old 1/r would be off by > 20 %
        assert abs(0.5 / r / float(A) - 1) > 0.2


@pytest.mark.parametrize("delta", [0.025, 0.05, 0.4, 1.1, 1.3])
def test_rolling_curvature_of_a_cone(delta):
    r0 = 0.45
    kappa = _normal_curvature_along_parallel(_cone(r0, delta), 0.0)
    A, _ = relative_curvatures(r0, 0.0, 1 / 0.3, delta)
    assert 2 * float(A) == pytest.approx(kappa, rel=1e-6)


def test_flange_hertz_ellipse_from_the_torus_gap():
    """The gap between a torus wheel at contact angle 1.2 rad and its tangent plane, sampled along
    the rolling direction and fitted by A x^2, gives the A that the Hertz constants use."""
    R_c, rho, delta = 0.47, 0.015, 1.2
    X = _torus(R_c, rho)
    p0 = np.array(X(delta, 0.0))
    n = np.array([0.0, -np.sin(delta), np.cos(delta)])  # outward profile normal is (0, sin, -cos)
    psi = np.linspace(-2e-3, 2e-3, 9)
    pts = np.array([X(delta, p) for p in psi])
    x = pts[:, 0] * 1.0
    gap = (pts - p0) @ n
    A_fit = np.polyfit(x, gap, 2)[0]
    r = R_c + rho * np.cos(delta)
    A, B = relative_curvatures(r, 1 / rho, 0.0, delta)  # flat rail: B = 1/(2 rho)
    assert float(A) == pytest.approx(A_fit, rel=1e-5)
    # the ellipse then is a fraction of the one with 1/r (flange: A/A_old = cos 1.2 = 0.36)
    h_new, h_old = hertz_constants(A, B), hertz_constants(0.5 / r, B)
    assert float(h_new.a1 / h_old.a1) > 1.2


@pytest.mark.parametrize("A, B", [(0.0, 1.0), (1.0, -1.0), (np.nan, 1.0)])
def test_hertz_rejects_nonpositive_curvature(A, B):
    with pytest.raises(ValueError, match=r"A, B must be finite and > 0"):
        hertz_constants(A, B)


# --- circular contact: closed form ------------------------------------------------------------


@pytest.mark.parametrize("R_star, N, material", [(0.2, 1e5, STEEL), (0.05, 3e3, STEEL),
                                                 (1.0, 7e4, Material(E=7e10, nu=0.33))])
def test_circular_closed_form(R_star, N, material):
    """A = B = 1/(2R*): a = b = (3 N R*/(4 E*))^(1/3), delta = a^2/R* (Johnson, Contact Mechanics, ch. 4)."""
    h = hertz_constants(0.5 / R_star, 0.5 / R_star, material)
    e_star = material.contact_modulus
    a_ref = (3 * N * R_star / (4 * e_star)) ** (1 / 3)
    a, b = h.semi_axes(N)
    assert a == pytest.approx(a_ref, rel=1e-13)
    assert b == pytest.approx(a_ref, rel=1e-13)
    assert h.approach(N) == pytest.approx(a_ref**2 / R_star, rel=1e-12)
    assert h.normal_force(a_ref**2 / R_star) == pytest.approx(N, rel=1e-12)


# --- published m, n coefficients --------------------------------------------------------------

# Timoshenko, S. P. & Goodier, J. N., Theory of Elasticity, 2nd ed., McGraw-Hill 1951, §140
# (table of m and n against theta, cos(theta) = (B - A)/(A + B)), with
# a = m (3 pi N (k1 + k2) / (4 (A + B)))^(1/3), b = n (...)^(1/3), k_i = (1 - nu_i^2)/(pi E_i).
# The table carries three digits; Cooper (J. Appl. Mech. 36, 1969, 296-303) notes small errors in
# such hand-computed tables, hence the 0.4 % tolerance (the largest deviation seen is 0.26 % at 70°).
TIMOSHENKO_MN = [  # theta [deg], m, n
    (30, 2.731, 0.493), (35, 2.397, 0.530), (40, 2.136, 0.567), (45, 1.926, 0.604),
    (50, 1.754, 0.641), (55, 1.611, 0.678), (60, 1.486, 0.717), (65, 1.378, 0.759),
    (70, 1.284, 0.802), (75, 1.202, 0.846), (80, 1.128, 0.893), (85, 1.061, 0.944),
    (90, 1.000, 1.000),
]


def test_m_n_coefficients_against_published_table():
    theta, m_ref, n_ref = np.array(TIMOSHENKO_MN, dtype=float).T
    c = np.cos(np.deg2rad(theta))
    A, B = 0.5 * (1 - c), 0.5 * (1 + c)  # A + B = 1 1/m, B >= A: major axis along x
    h = hertz_constants(A, B)
    scale = np.cbrt(3.0 / (4.0 * STEEL.contact_modulus * (A + B)))  # 3 pi (k1+k2)/4 = 3/(4 E*)
    np.testing.assert_allclose(h.a1 / scale, m_ref, rtol=4e-3)
    np.testing.assert_allclose(h.b1 / scale, n_ref, rtol=4e-3)


# --- independent check by quadrature ----------------------------------------------------------


def _gap_from_pressure(a, b, N, e_star):
    """(delta, A, B) produced by the Hertz pressure on an ellipse (a, b), by numerical quadrature.

    The surface displacement under p = p0 sqrt(1 - x^2/a^2 - y^2/b^2) is (Dyson/Kellogg potential
    of an ellipsoid) u(x, y) = p0 a b / (2 E*) * int_0^inf [1 - x^2/(a^2+w) - y^2/(b^2+w)]
    dw / sqrt((a^2+w)(b^2+w) w), and u = delta - A x^2 - B y^2 inside the contact. This uses no
    elliptic integrals; with w = (a s)^2 the integrals are smooth.
    """
    p0 = 3 * N / (2 * np.pi * a * b)
    q = b / a

    def integral(extra):
        def f(s):
            return 2.0 / (np.sqrt((1 + s * s) * (q * q + s * s)) * extra(s))
        return quad(f, 0.0, np.inf, epsabs=0.0, epsrel=1e-12, limit=400)[0]

    k = p0 * a * b / (2 * e_star)
    delta = k * integral(lambda s: 1.0) / a
    A = k * integral(lambda s: 1 + s * s) / a**3
    B = k * integral(lambda s: q * q + s * s) / a**3
    return delta, A, B


@pytest.mark.parametrize("ratio", [1e-3, 0.05, 0.6, 1.0, 1.7, 30.0, 1e3])
def test_ellipse_against_quadrature(ratio):
    A, B, N = 1.1, 1.1 * ratio, 8e4
    h = hertz_constants(A, B)
    a, b = h.semi_axes(N)
    delta_q, A_q, B_q = _gap_from_pressure(float(a), float(b), N, STEEL.contact_modulus)
    assert A_q == pytest.approx(A, rel=1e-9)
    assert B_q == pytest.approx(B, rel=1e-9)
    assert h.approach(N) == pytest.approx(delta_q, rel=1e-9)
    # N = c_h delta^1.5 with the independently computed approach
    assert h.normal_force(delta_q) == pytest.approx(N, rel=1e-8)


def test_quadrature_reference_reduces_to_sphere():
    R, N, e_star = 0.3, 5e4, STEEL.contact_modulus
    a = (3 * N * R / (4 * e_star)) ** (1 / 3)
    delta, A, B = _gap_from_pressure(a, a, N, e_star)
    assert delta == pytest.approx(a * a / R, rel=1e-10)
    assert A == pytest.approx(0.5 / R, rel=1e-10) and B == pytest.approx(0.5 / R, rel=1e-10)


# --- range, symmetry, scaling -----------------------------------------------------------------


def test_full_range_vectorised_and_monotone():
    ratio = np.logspace(-3, 3, 601)  # B/A
    h = hertz_constants(np.full_like(ratio, 2.0), 2.0 * ratio)
    assert h.a1.shape == ratio.shape
    assert np.all(np.isfinite(h.a1) & np.isfinite(h.b1) & np.isfinite(h.c_h))
    assert np.all(np.diff(h.a_over_b) > 0)  # larger lateral curvature -> longer in x
    g = axis_ratio(2.0, 2.0 * ratio)
    np.testing.assert_allclose(_curvature_ratio(g), np.minimum(ratio, 1 / ratio), rtol=1e-12)
    assert np.all((g > 0) & (g <= 1))


def test_root_bracket_property():
    g = np.concatenate([np.logspace(-8, -1e-9, 400), [1.0 - 1e-9]])
    assert np.all(_curvature_ratio(g) < g)
    assert _curvature_ratio(1.0) == pytest.approx(1.0, abs=1e-15)


def test_swapping_curvatures_swaps_axes():
    h1 = hertz_constants(1.0, 3.7)
    h2 = hertz_constants(3.7, 1.0)
    assert h1.a1 == pytest.approx(h2.b1, rel=1e-14)
    assert h1.b1 == pytest.approx(h2.a1, rel=1e-14)
    assert h1.c_h == pytest.approx(h2.c_h, rel=1e-14)


def test_load_scaling_and_lift():
    h = hertz_constants([1.08, 1.2], [1.67, 0.4])
    assert isinstance(h, HertzConstants)
    a1, b1 = h.semi_axes(1.0)
    a8, b8 = h.semi_axes(8.0)
    np.testing.assert_allclose(a8, 2 * a1, rtol=1e-15)
    np.testing.assert_allclose(b8, 2 * b1, rtol=1e-15)
    delta = h.approach(np.array([6e4, 9e4]))
    np.testing.assert_allclose(h.normal_force(delta), [6e4, 9e4], rtol=1e-13)
    # wheel lift: no load, no ellipse, no force from a gap
    a0, b0 = h.semi_axes(np.array([0.0, -5.0]))
    assert np.all(a0 == 0) and np.all(b0 == 0)
    assert np.all(h.normal_force(np.array([-1e-5, 0.0])) == 0)
    assert np.all(h.approach(np.array([-3.0, 0.0])) == 0)


def test_typical_wheel_rail_contact_size():
    """S1002/UIC60-like tread contact, 70 kN: a ellipse of roughly 6 x 5 mm semi-axes."""
    A, B = relative_curvatures(0.46, 0.0, 1 / 0.3, 0.025)
    a, b = hertz_constants(A, B).semi_axes(7e4)
    assert 4e-3 < a < 9e-3 and 3e-3 < b < 7e-3 and a > b
