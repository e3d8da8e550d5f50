"""Verification ladder 6: Exudyn's linearization of the bogie rig.

1. The Jacobian that Exudyn uses for one wheel–rail element is the element's analytic Jacobian
   (its jacobianUserFunction), and that is the derivative of the element's generalized forces,
   estimated by central differences within their error bound (cone contact; linear creep and
   Kalker/SHE; straight and curved track).
2. The linear system of the whole rig (cone, linear creep, no saturation, straight track) equals the
   hand-written numpy model of tests/bogie_reference.py: matrices entry by entry and every eigenvalue
   to rounding (1e-10 relative; the Hertz springs' 150–170 Hz modes included).

Before the element had its own Jacobian, Exudyn differentiated it by forward differences, and these
tests carried their truncation (3.5e-6 of the vertical contact stiffness) into the reference.
"""
from __future__ import annotations

import contextlib
import functools

import exudyn as exu
import numpy as np
import pytest
from exudyn.itemInterface import NodeRigidBodyRxyz
from scipy.optimize import linear_sum_assignment

from bogie_reference import TERMS, bogie_rig_reference
from stability.numerics.equilibrium import solve_equilibrium, static_settings
from stability.numerics.linear import eigen, linearize
from vehicle.builder import build
from vehicle.model import load_model
from vehicle.spec import Track
from wheelrail.wheelset_set import add_wheel_rail_set

KMH = 3.6
LINEAR_CONE = {"contact": "cone", "creep": "linear", "saturation": False}
KALKER_CONE = {"contact": "cone"}  # default creep: Kalker coefficients from the Hertz ellipse + SHE saturation
STRAIGHT = Track()
CURVE = load_model("bogie_rig").spec.track(6000.0, "left", 0.06)
ULP = np.finfo(float).eps
EIGEN_TOLERANCE = 1e-10   # relative: the matrices agree to rounding (measured 8e-13)
MATRIX_TOLERANCE = 1e-10  # of each row's largest entry (measured 7e-13)
MAX_HZ = 40.0


@functools.lru_cache(maxsize=None)
def rig(options: tuple, track: Track, speed: float):
    """(model, built) of the bogie rig at its equilibrium at ``speed`` (m/s)."""
    model = load_model("bogie_rig", dict(options))
    built = build(model.spec, track)
    solve_equilibrium(built, speed)
    return model, built


def key(options: dict) -> tuple:
    return tuple(sorted(options.items()))


# --- 1. the element alone -------------------------------------------------------------------------
def exudyn_element_jacobians(element, reference, q, q_t):
    """K, D that Exudyn's ComputeLinearizedSystem gives for a system of one rigid-body node carrying
    only ``element``, in the state (q, q_t) (6 × 6 over x, y, z, rx, ry, rz)."""
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    node = mbs.AddNode(NodeRigidBodyRxyz(referenceCoordinates=list(reference), initialCoordinates=list(q),
                                         initialVelocities=list(q_t)))
    add_wheel_rail_set(mbs, [node], [element])[0]
    mbs.Assemble()
    _, K, D = mbs.ComputeLinearizedSystem(static_settings())
    return np.asarray(K), np.asarray(D)


def derivative_bound(fun, x, scale):
    """The derivative of ``fun`` at ``x`` and how exactly it is known: (expected, tolerance), each
    (m, n) with column j = d/dx_j.

    expected: a central difference of step hc = 1e-9 minus its own truncation hc**2/6 f3, with the third
    derivative f3 from a one-sided difference over [x, x + 3H], H = 1e-7 (first order, error 3/2 H f4).
    tolerance: the whole of that truncation correction (its estimate is good to < 3e-3 for the Hertz
    law, f4/f3 ~ 1/p with the penetration p ~ 70 um) plus rounding: 16 ulps of ``scale`` (N), the
    largest intermediate force of an evaluation, per evaluation, divided by hc (see ``rounding_scales``).
    """
    x = np.asarray(x, dtype=float)
    f0 = np.asarray(fun(x))
    n = x.size
    hc, H = 1e-9, 1e-7
    central, third = np.zeros((f0.size, n)), np.zeros((f0.size, n))
    for j in range(n):
        e = np.zeros(n)
        e[j] = 1.0
        central[:, j] = (np.asarray(fun(x + hc * e)) - np.asarray(fun(x - hc * e))) / (2 * hc)
        f1, f2, f3 = (np.asarray(fun(x + k * H * e)) for k in (1, 2, 3))
        third[:, j] = (f3 - 3 * f2 + 3 * f1 - f0) / H**3
    expected = central - hc**2 / 6 * third
    tolerance = hc**2 / 6 * np.abs(third) + 16 * ULP * scale / hc
    return expected, tolerance


def rounding_scales(element, q, q_t) -> tuple[float, float]:
    """Bounds (N) of the intermediate results whose rounding differs between f(x) and f(x + h·e_j),
    for derivatives in q and in q̇: the resolved normal forces (≈ max|f|) and the creep forces f·ξ.
    A change of q changes creepage operands of order 1 (e.g. r/r0 in (r0 − r)/r0), which round like
    f·ε; a change of q̇ only operands of the order of the creepages and yaw angles (ẏ/V, r0φ̇/V, ψ,
    ψ̇/V, κ), here all below 1e-2 (asserted), which round like 1e-2·f·ε. The creep coefficients f
    (times the SHE factor) are read off the element's damping, ∂F/∂q̇ ~ 2f/V: V·max|∂f/∂q̇| ≥ f."""
    V = element.variables["V"]
    f0 = np.abs(element.generalized_forces(q, q_t)).max()
    step = 1e-6
    damping = [(np.asarray(element.generalized_forces(q, q_t + step * e))
                - np.asarray(element.generalized_forces(q, q_t - step * e))) / (2 * step) for e in np.eye(6)]
    creep = V * np.abs(damping).max()
    operands = [abs(q[5]), abs(element.curvature), *(np.abs(q_t[1:]) / V), abs(q_t[3]) * element.table.r0 / V]
    assert max(operands) < 1e-2
    return float(f0 + creep), float(f0 + 1e-2 * creep)


def assert_jacobian(jacobian, analytic, fun, x, scale, what):
    """Exudyn's ``jacobian`` is the element's ``analytic`` one (to rounding) and the derivative of
    ``fun`` at ``x`` (derivative_bound)."""
    np.testing.assert_allclose(jacobian, analytic, rtol=1e-12, atol=1e-12 * np.abs(analytic).max(),
                               err_msg=f"{what}: Exudyn does not use the element's Jacobian")
    expected, tolerance = derivative_bound(fun, x, scale)
    error = np.abs(jacobian - expected)
    worst = np.unravel_index(np.argmax(error / tolerance), error.shape)
    assert np.all(error <= tolerance), (f"{what}: entry {worst} = {jacobian[worst]:.10g}, expected "
                                        f"{expected[worst]:.10g} ± {tolerance[worst]:.3g}")


def perturbed(model, q, q_t):
    """A state off the equilibrium, wheels still in contact: 1 mm lateral, roll following the cone
    (λy/b) plus 10 µrad, 1 mrad yaw, and velocities in y, z, roll, yaw."""
    p = model.parameters
    dy = 1e-3
    q = np.asarray(q, dtype=float) + [0.0, dy, 0.0, p["conicity"] * dy / p["half_gauge"] + 1e-5, 0.0, 1e-3]
    q_t = np.asarray(q_t, dtype=float) + [0.0, 0.02, 1e-3, 2e-3, 0.0, 5e-3]
    return q, q_t


CASES = [pytest.param(LINEAR_CONE, STRAIGHT, id="linear-straight"),
         pytest.param(KALKER_CONE, STRAIGHT, id="kalker_she-straight"),
         pytest.param(LINEAR_CONE, CURVE, id="linear-curve"),
         pytest.param(KALKER_CONE, CURVE, id="kalker_she-curve")]


@pytest.mark.parametrize("state", ["equilibrium", "perturbed"])
@pytest.mark.parametrize("options, track", CASES)
def test_element_jacobian_equals_finite_differences(options, track, state):
    """K = −∂f/∂q and D = −∂f/∂q̇ of the isolated element: Exudyn's are the element's analytic Jacobian,
    and that is the derivative of WheelRailElement.generalized_forces, for both wheelsets."""
    model, built = rig(key(options), track, 300 / KMH)
    for name, element in built.wheel_rail.items():
        q, q_t = built.node_coordinates(name)
        if state == "perturbed":
            q, q_t = perturbed(model, q, q_t)
        reference = built.mbs.GetNodeParameter(built.nodes[name], "referenceCoordinates")
        K, D = exudyn_element_jacobians(element, reference, q, q_t)
        assert element.out_of_range is None
        scale_q, scale_v = rounding_scales(element, q, q_t)
        Jq, Jv = element.jacobian(list(q), list(q_t))
        assert_jacobian(-K, Jq, lambda x: element.generalized_forces(x, q_t), q, scale_q, f"{name} K")
        assert_jacobian(-D, Jv, lambda v: element.generalized_forces(q, v), q_t, scale_v, f"{name} D")
        assert np.abs(K).max() > 1e8 and np.abs(D).max() > 1e4  # the contact really is in the Jacobian


def _zero_rows(values, k: int) -> np.ndarray:
    """A copy of the wheel–rail set's forces or Jacobian with wheelset k's six rows zero."""
    out = np.array(values)
    out[6 * k:6 * k + 6] = 0.0
    return out


@pytest.mark.parametrize("options, track", CASES)
def test_linearized_rig_carries_the_element_jacobian_at_the_equilibrium(options, track, monkeypatch):
    """In the whole rig, linearize(built) with the element minus linearize(built) with the element
    switched off (forces and Jacobian zero) is the element's Jacobian at the stored equilibrium (as
    linearize takes it: local, or quasi-linear for the describing linearization), in the wheelset's
    rows and columns, and zero elsewhere."""
    model, built = rig(key(options), track, 300 / KMH)
    with_element = linearize(built)
    labels = with_element.labels
    wheelsets = built.wheel_rail_set
    forces, jacobians = wheelsets.generalized_forces, wheelsets.exudyn_jacobian
    for k, (name, element) in enumerate(built.wheel_rail.items()):
        q, q_t = built.node_coordinates(name)
        with monkeypatch.context() as m:    # the element's rows of the set's forces and Jacobian zero
            m.setattr(wheelsets, "generalized_forces", lambda q_, q_t_: _zero_rows(forces(q_, q_t_), k))
            m.setattr(wheelsets, "exudyn_jacobian",
                      lambda q_, q_t_, f_q, f_v: _zero_rows(jacobians(q_, q_t_, f_q, f_v), k))
            without = linearize(built)
        rows = [labels.index(f"{name}.{c}") for c in ("y", "z", "roll", "yaw")]
        local = [1, 2, 3, 5]  # the same coordinates in the node (x, y, z, rx, ry, rz)
        with (element.quasi_linear(element.lateral_shift(q), with_element.contact.amplitude)   # as linearize
              if with_element.contact.mode == "describing" else contextlib.nullcontext()):
            jacobian = element.jacobian(list(q), list(q_t))
        for X, Y, J in zip((with_element.K, with_element.D), (without.K, without.D), jacobian):
            difference = X - Y
            block = np.ix_(rows, rows)
            # the springs are differentiated identically in both: the difference is the element's
            # Jacobian up to the rounding of sums with the spring stiffnesses (≤ 64 ulps of the largest entry)
            slack = 64 * ULP * np.abs(X).max()
            assert np.all(np.abs(-difference[block] - np.asarray(J)[np.ix_(local, local)]) <= slack), name
            outside = difference.copy()
            outside[block] = 0.0
            assert np.abs(outside).max() <= slack, name


# --- 2. the whole rig against the hand-written model --------------------------------------------
SPEEDS_KMH = (200.0, 350.0)


@functools.lru_cache(maxsize=None)
def compared(speed_kmh: float):
    """(railhunt LinearSystem, reference model, parameters) at speed_kmh on straight track."""
    V = speed_kmh / KMH
    model, built = rig(key(LINEAR_CONE), STRAIGHT, V)
    return linearize(built), bogie_rig_reference(model.parameters, V), model, built


def pair(reference, values):
    """Pair two eigenvalue sets by an assignment on |Δλ|; (λ_ref, λ, |Δλ|/|λ_ref|)."""
    cost = np.abs(reference[:, None] - values[None, :])
    i, j = linear_sum_assignment(cost)
    return reference[i], values[j], cost[i, j] / np.abs(reference[i])


def low_mismatch(reference, values) -> float:
    """Largest relative mismatch of the pairs with either eigenvalue below MAX_HZ (|λ|/2π)."""
    a, b, rel = pair(reference, values)
    low = np.minimum(np.abs(a), np.abs(b)) / (2 * np.pi) < MAX_HZ
    return float(rel[low].max())


@pytest.mark.parametrize("speed_kmh", SPEEDS_KMH)
def test_static_state_equals_reference(speed_kmh):
    lin, ref, model, built = compared(speed_kmh)
    state = dict(zip(built.labels(), built.state()))
    assert state["wheelset1.z"] == pytest.approx(ref.static["z_wheelset"], rel=1e-9)
    assert state["wheelset2.z"] == pytest.approx(ref.static["z_wheelset"], rel=1e-9)
    assert state["frame1.z"] == pytest.approx(ref.static["z_frame"], rel=1e-9)
    for label in ("frame1.y", "frame1.roll", "frame1.pitch", "frame1.yaw", "wheelset1.y", "wheelset1.roll",
                  "wheelset1.yaw", "wheelset2.y", "wheelset2.roll", "wheelset2.yaw"):
        assert abs(state[label]) < 1e-12, label  # the centred equilibrium
    for name in ("wheelset1", "wheelset2"):
        w = built.wheel_rail[name].evaluate(*built.node_coordinates(name))
        assert w.N == pytest.approx([ref.static["N"]] * 2, rel=1e-9)


@pytest.mark.parametrize("speed_kmh", SPEEDS_KMH)
def test_linear_matrices_equal_reference(speed_kmh):
    """M, K, D entry by entry, to MATRIX_TOLERANCE of each row's largest entry: the rounding of two
    exact computations."""
    lin, ref, model, built = compared(speed_kmh)
    assert lin.labels == ref.labels
    assert np.array_equal(lin.massless, ref.massless)
    for name, X, Y in (("M", lin.M, ref.M), ("K", lin.K, ref.K), ("D", lin.D, ref.D)):
        tolerance = MATRIX_TOLERANCE * np.maximum(np.abs(X), np.abs(Y)).max(axis=1, keepdims=True)
        excess = np.abs(X - Y) - tolerance
        i, j = np.unravel_index(np.argmax(excess), excess.shape)
        assert excess.max() <= 0.0, (f"{name}[{lin.labels[i]}, {lin.labels[j]}]: railhunt {X[i, j]:.10g}, "
                                    f"reference {Y[i, j]:.10g} ± {tolerance[i, 0]:.3g}")


@pytest.mark.parametrize("speed_kmh", SPEEDS_KMH)
def test_eigenvalues_equal_reference(speed_kmh):
    """Every finite eigenvalue, the 150–170 Hz wheelset bounce/roll modes on the Hertz springs
    included, to EIGEN_TOLERANCE relative, paired by an assignment on |Δλ| (the same number of finite
    ones)."""
    lin, ref, model, _ = compared(speed_kmh)
    values, expected = eigen(lin).values, ref.eigenvalues()
    assert values.size == expected.size == 2 * 13 + 3
    _, _, rel = pair(expected, values)
    assert rel.max() < EIGEN_TOLERANCE
    assert np.abs(values).max() / (2 * np.pi) > 150  # the contact modes are in the set


def test_every_reference_term_is_seen_by_the_eigenvalue_comparison():
    """Dropping any one term of the reference model (TERMS) moves some eigenvalue below 40 Hz by more
    than twice the tolerance at 200 km/h, so the comparison above would catch a missing or
    sign-flipped term (the least visible, the cos δ of the normal penetration, by 3.6e-6)."""
    lin, _, model, _ = compared(SPEEDS_KMH[0])
    values = eigen(lin).values
    for term in TERMS:
        mismatch = low_mismatch(bogie_rig_reference(model.parameters, lin.speed, {term: 0.0}).eigenvalues(), values)
        assert mismatch > 2 * EIGEN_TOLERANCE, term
