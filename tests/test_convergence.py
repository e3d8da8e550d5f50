"""Numerical convergence of the linear critical speed (issue requirement): V_cr of the default vehicle
(tests/verification_cases.py) changes by less than 0.1 % when

(a) the step of the contact-geometry table is halved (the ``contact_step`` model parameter),
(b) the static solver's Newton tolerance is halved, or divided by 1000 (``critical_speed(..., tolerance=)``),
(c) the finite-difference step of the linearization is halved (``critical_speed(..., epsilon=)``,
    Exudyn's relativeEpsilon, default 1e-7: it reaches the aerodynamic element; the wheel–rail element
    has an exact Jacobian, tests/test_element_jacobian.py).

For the cone the table is linear in y, so its splines are exact at any step and (a) only guards the
plumbing; it is a real convergence test with the profile contact.

Each variant searches a narrow bracket (±5 km/h) around the reference V_cr and refines it to
1e-5 km/h — far below the 0.1 % tested, so that the measured change is the variant's, not Brent's.
The contact is one parameter (``CONTACTS`` in tests/verification_cases.py): the cone on a curve runs
by default, the S1002/UIC60 profiles (on straight track, see there) with ``-m slow``.
"""
from __future__ import annotations

from dataclasses import dataclass

import pytest

from stability.numerics.critical import critical_speed
from stability.numerics.equilibrium import KMH, NEWTON_TOLERANCE
from vehicle.builder import build
from vehicle.model import load_model
from verification_cases import CASES, CONTACTS, PARAMETERS
from vehicle.spec import Track

MAX_CHANGE = 1e-3          # 0.1 %
HALF_WIDTH = 5.0 / KMH     # m/s, bracket around the reference critical speed
XTOL = 1e-5 / KMH          # m/s, Brent tolerance of the variants
DEFAULT_TABLE_STEP = 1e-4  # m, ContactTable.cone / contact_table default
DEFAULT_EPSILON = 1e-7     # Exudyn's relativeEpsilon


@dataclass(frozen=True)
class Case:
    """A contact model, its track, the centre of the bracket every variant searches and the
    reference critical speed there with the default settings (speeds in m/s)."""

    contact: str
    track: Track
    around: float
    reference: float

    def model(self, **overrides):
        return load_model("paper_vehicle", {**PARAMETERS[self.contact], **overrides})


@pytest.fixture(scope="module", params=CONTACTS)
def case(request) -> Case:
    track, (v_min, v_max, step), _ = CASES[request.param]
    model = load_model("paper_vehicle", PARAMETERS[request.param])
    coarse = critical_speed(build(model.spec, track), v_min=v_min / KMH, v_max=v_max / KMH, step=step / KMH)
    assert coarse.status == "critical", coarse.to_dict()
    return Case(request.param, track, coarse.critical_speed, vcr(model, track, coarse.critical_speed))


def vcr(model, track, around: float, **options) -> float:
    """Critical speed (m/s) searched in ±HALF_WIDTH around ``around`` with a fresh build."""
    result = critical_speed(build(model.spec, track), v_min=around - HALF_WIDTH, v_max=around + HALF_WIDTH,
                            step=2 * HALF_WIDTH, xtol=XTOL, **options)
    assert result.status == "critical", f"no crossing within ±{HALF_WIDTH * KMH:g} km/h: {result.to_dict()}"
    return result.critical_speed


def relative_change(value: float, reference: float) -> float:
    return abs(value - reference) / reference


def test_halving_the_contact_table_step(case):
    halved = case.model(contact_step=DEFAULT_TABLE_STEP / 2)
    built = build(halved.spec, case.track)
    for element in built.wheel_rail.values():  # the parameter reached the elements
        assert element.table.inputs["step_m"] == DEFAULT_TABLE_STEP / 2
    assert relative_change(vcr(halved, case.track, case.around), case.reference) < MAX_CHANGE


def test_default_contact_table_step(case):
    """The reference runs on the table step the halving starts from."""
    built = build(case.model().spec, case.track)
    assert {e.table.inputs["step_m"] for e in built.wheel_rail.values()} == {DEFAULT_TABLE_STEP}


@pytest.mark.parametrize("factor", [0.5, 1e-3])
def test_tightening_the_static_solver_tolerance(case, factor):
    value = vcr(case.model(), case.track, case.around, tolerance=factor * NEWTON_TOLERANCE)
    assert relative_change(value, case.reference) < MAX_CHANGE


def test_halving_the_linearization_step(case):
    model = case.model()
    assert vcr(model, case.track, case.around, epsilon=DEFAULT_EPSILON) == pytest.approx(case.reference, rel=1e-9)
    assert relative_change(vcr(model, case.track, case.around, epsilon=DEFAULT_EPSILON / 2), case.reference) < MAX_CHANGE
