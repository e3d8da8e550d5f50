"""Regression pins: performance work must not move a critical speed.

The values are what main computed before the performance changes of the critical-speed search
(commit 380c751), on the default vehicle, scan 150–600 km/h (800 for the cone) in 20 km/h steps. They are
not a validation — the verification tests do that — but a guard: a faster equilibrium, linearization or
eigen solve that changes a critical speed by more than 0.05 % (the performance issue's bound) fails here.
Cases: the profiles on the headline curve (R 6000 m, cant 0.06 m) in the three winds, describing and local
linearization, a sharper curve, straight track (local), and the cone on the curve and on straight track.
"""
import pytest

from stability.studies.cases import run_case

BOUND = 5e-4   # relative: 0.05 %
SCAN = {"model": "paper_vehicle", "v_min_kmh": 150.0, "v_max_kmh": 600.0, "step_kmh": 20.0}
CURVE = {"radius": 6000.0, "cant": 0.06}
PINS = [   # (case, status, critical speed in km/h or None)
    ({**CURVE, "wind": "outer"}, "critical", 310.8492853553817),
    ({**CURVE, "wind": "none"}, "critical", 405.62369594721906),
    ({**CURVE, "wind": "inner"}, "critical", 468.48957636088926),
    ({**CURVE, "wind": "outer", "contact_linearization": "local"}, "critical", 343.95147860137234),
    ({"radius": 3000.0, "cant": 0.1, "wind": "outer"}, "critical", 257.59219039238775),
    ({"contact_linearization": "local"}, "critical", 502.5940168589731),
    ({}, "stable", None),
    ({**CURVE, "wind": "outer", "contact": "cone"}, "critical", 289.4182463792927),
    ({"contact": "cone", "v_max_kmh": 800.0}, "critical", 567.1395249860685),
    ({"contact": "cone", "v_max_kmh": 800.0, "creep": "linear"}, "stable", None),
]


@pytest.mark.parametrize("case, status, v_kmh", PINS, ids=[str(p[0]) for p in PINS])
def test_critical_speed_is_where_it_was(case, status, v_kmh):
    result = run_case({**SCAN, **case}).result
    assert result.status == status
    if v_kmh is not None:
        assert result.critical_speed * 3.6 == pytest.approx(v_kmh, rel=BOUND)
