"""The compiled wheel–rail kernel (wheelrail.kernel, through wheelrail.wheelset_set.WheelRailSet) against
the Python kernel it compiles (WheelRailElement.generalized_forces, wheel_loads, lateral_shift; its
Jacobian WheelRailElement.exudyn_jacobian for the factors (fq, fv) = (1, 0), (0, 1) and a mix): the
same forces and Jacobians in every branch — profiles with Kalker and SHE, the cone, linear creep with and without
saturation, the textbook term set, the rails offset by an irregularity, one wheel unloaded, y beyond the
table, saturated creep (β > 3) — at random states about the equilibrium.

Tolerance: both evaluate the same operations on the same splines; they differ by rounding only (numpy's
dot of the spline piece vs the kernel's sum; the libm of numba). The moment rows are differences of
terms ~100× larger than themselves (arm × load), and the normal loads come from a penetration that is
the difference of mm-size heights, so the rounding of ~1e-16 grows to ~1e-11 of an entry; 1e-9 of the
element's largest force catches any changed term (each is ≥ 1e-6 of it in these states). The Jacobians
likewise to 1e-9 of the largest entry of a wheelset's block, for each pair of factors (∂f/∂q̇ is ~1e4×
smaller than ∂f/∂q).
"""
from __future__ import annotations

import functools

import numpy as np
import pytest

from stability.numerics.equilibrium import solve_equilibrium
from stability.studies.cases import resolve_case
from vehicle.builder import build
from wheelrail.element import WheelRailElement
from wheelrail.kernel import LOADS

CASE = {"model": "paper_vehicle", "radius": 6000.0, "cant": 0.06, "wind": "outer"}
SPEED = 300 / 3.6
TOLERANCE = 1e-9
SCALE_Q = np.array([1e-3, 4e-3, 2e-5, 3e-5, 1e-3, 3e-3])      # m, rad: random moves of the node (loaded)
SCALE_V = np.array([0.1, 0.2, 0.02, 0.05, 0.5, 0.1])          # m/s, rad/s


@functools.lru_cache(maxsize=None)
def vehicle(options: tuple = ()):
    r = resolve_case({**CASE, **dict(options)})
    built = build(r.model.spec, r.track)
    solve_equilibrium(built, SPEED, r.U_y)
    built.wheel_rail_set.fast = True
    return built


def equilibrium(built):
    """(q, q̇) of all wheelset nodes in the set's order, concatenated."""
    states = [built.node_coordinates(name) for name in built.wheel_rail]
    return np.concatenate([q for q, _ in states]), np.concatenate([v for _, v in states])


def python(built, q, q_t):
    """(generalised forces (6n,), lateral and vertical wheel loads (n, 2), y and ẏ (n,)) of the Python kernel."""
    elements = list(built.wheel_rail.values())
    parts = [(q[6 * k:6 * k + 6].tolist(), q_t[6 * k:6 * k + 6].tolist()) for k in range(len(elements))]
    forces = np.concatenate([e.generalized_forces(*p) for e, p in zip(elements, parts)])
    loads = [e.wheel_loads(*p) for e, p in zip(elements, parts)]
    y = np.array([e.lateral_shift(p[0]) for e, p in zip(elements, parts)])
    y_t = np.array([e.lateral_shift(p[1]) + e.rail[0] for e, p in zip(elements, parts)])   # the rails do not move
    return forces, np.array([Y for Y, _ in loads]), np.array([Q for _, Q in loads]), y, y_t


def assert_same(built, q, q_t):
    wheelsets = built.wheel_rail_set
    assert wheelsets.compiled
    forces, Y, Q, y, y_t = python(built, q, q_t)
    scale = np.abs(forces).reshape(-1, 6).max(axis=1)          # per wheelset, N
    assert np.all(scale > 1e3)
    difference = np.abs(wheelsets.generalized_forces(q, q_t) - forces).reshape(-1, 6)
    assert np.all(difference <= TOLERANCE * scale[:, None]), difference.max(axis=1) / scale
    records = wheelsets.records(q, q_t)
    column = {name: records[:, LOADS.index(name)] for name in LOADS}
    cY = np.column_stack([column["lateral_left"], column["lateral_right"]])
    cQ = np.column_stack([column["vertical_left"], column["vertical_right"]])
    assert np.all(np.abs(cY - Y) <= TOLERANCE * scale[:, None]) and np.all(np.abs(cQ - Q) <= TOLERANCE * scale[:, None])
    np.testing.assert_allclose(column["y"], y, rtol=0, atol=1e-15)
    np.testing.assert_allclose(column["y_t"], y_t, rtol=0, atol=1e-15)
    outwards = np.where(Q > 0, Y * [-1.0, 1.0] / np.where(Q > 0, Q, 1.0), 0.0)     # Y/Q of each wheel
    assert np.all(np.abs(records[:, LOADS.index("sum_y")] - Y.sum(axis=1)) <= TOLERANCE * scale)
    np.testing.assert_allclose(records[:, LOADS.index("y_over_q_left"):][:, :2], outwards, rtol=1e-9, atol=1e-12)
    assert_same_jacobian(built, q, q_t)
    return forces


FACTORS = ((1.0, 0.0), (0.0, 1.0), (-0.3, 2e-3))     # (factor_q, factor_v) of exudyn_jacobian


def assert_same_jacobian(built, q, q_t):
    """The set's compiled Jacobian = each element's Python exudyn_jacobian, block by block."""
    elements = list(built.wheel_rail.values())
    for fq, fv in FACTORS:
        J = built.wheel_rail_set.exudyn_jacobian(q, q_t, fq, fv)
        for k, e in enumerate(elements):
            block = slice(6 * k, 6 * k + 6)
            reference = e.exudyn_jacobian(q[block].tolist(), q_t[block].tolist(), fq, fv)
            scale = np.abs(reference).max()
            assert scale > 0.0
            assert np.abs(J[block, block] - reference).max() <= TOLERANCE * scale, (fq, fv, k)
            J[block, block] = 0.0
        assert not J.any()        # block-diagonal


OPTIONS = [pytest.param((), id="profiles-kalker-she"),
           pytest.param((("contact", "cone"),), id="cone"),
           pytest.param((("creep", "linear"), ("saturation", False)), id="linear-no_saturation"),
           pytest.param((("creep", "linear"),), id="linear-she"),
           pytest.param((("textbook", "true"),), id="textbook")]


@pytest.mark.parametrize("options", OPTIONS)
def test_compiled_equals_python_kernel(options):
    built = vehicle(options)
    q0, v0 = equilibrium(built)
    rng = np.random.default_rng(7)
    for _ in range(50):
        q = q0 + rng.normal(size=q0.size) * np.tile(SCALE_Q, len(built.wheel_rail))
        v = v0 + rng.normal(size=v0.size) * np.tile(SCALE_V, len(built.wheel_rail))
        assert_same(built, q, v)


def test_compiled_kernel_branches():
    """The rails offset and the gauge widened or narrowed, a wheel lifted (roll), y beyond the table
    (clamped, out_of_range set as the Python kernel sets it) and a large yaw (saturated creep) — each
    against the Python kernel."""
    built = vehicle()
    q0, v0 = equilibrium(built)
    elements = list(built.wheel_rail.values())
    first = elements[0]
    try:
        for e, offset, gauge in zip(elements, ((1.5e-3, 2e-5, 2e-5), (-1e-3, 0.0, 0.0), (0.0, -2e-5, -2e-5),
                                               (0.0, 0.0, 0.0)), (0.0, 3e-3, -2e-3, 1e-3)):
            e.rail, e.gauge = offset, gauge
        assert_same(built, q0, v0)
    finally:
        for e in elements:
            e.rail, e.gauge = (0.0, 0.0, 0.0), 0.0
    lifted = q0.copy()
    lifted[3] += 6e-4                      # the left wheel of wheelset 1 leaves the rail
    assert first.evaluate(lifted[:6], v0[:6]).N[0] == 0.0
    assert_same(built, lifted, v0)
    beyond = q0.copy()
    beyond[1] += 0.02 / np.cos(first.heading)
    first.out_of_range = None
    assert_same(built, beyond, v0)
    python_mark = first.out_of_range
    first.out_of_range = None
    built.wheel_rail_set.generalized_forces(beyond, v0)
    assert python_mark is not None and first.out_of_range == python_mark
    yawed = q0.copy()
    yawed[5] += 0.02
    assert np.all(first.evaluate(yawed[:6], v0[:6]).eps < 1.0 / 3.0)     # β > 3
    assert_same(built, yawed, v0)


def test_linearization_contexts_use_the_python_kernel():
    """Inside a quasi-linear contact (a linearization) the set evaluates each element's Python kernel on
    the replaced contact functions, and the compiled one again after it."""
    built = vehicle()
    q0, v0 = equilibrium(built)
    first = built.wheel_rail["wheelset1"]
    moved = q0 + np.tile([0.0, 1e-3, 0.0, 0.0, 0.0, 0.0], len(built.wheel_rail))   # 1 mm lateral
    nonlinear = built.wheel_rail_set.generalized_forces(moved, v0)
    with first.quasi_linear(first.lateral_shift(q0[:6]), 3e-3):
        assert not built.wheel_rail_set.compiled and WheelRailElement.replaced == 1
        inside = built.wheel_rail_set.generalized_forces(moved, v0)
        np.testing.assert_array_equal(inside[:6], first.generalized_forces(moved[:6].tolist(), v0[:6].tolist()))
        assert np.abs(inside[:6] - nonlinear[:6]).max() > 1.0
    assert built.wheel_rail_set.compiled
    np.testing.assert_array_equal(built.wheel_rail_set.generalized_forces(moved, v0), nonlinear)
