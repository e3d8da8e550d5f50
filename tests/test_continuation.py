"""The speed continuation's secant predictor (stability.numerics.equilibrium._predict): exact for a
linear branch, used only along the line of the continuation and within one step, and on the default
vehicle the same equilibria in fewer Newton iterations than starting from the last equilibrium."""
import numpy as np
import pytest

from stability.numerics import equilibrium
from stability.numerics.equilibrium import CONTINUATION_STEP, KMH, PREDICT_REACH, _predict, continue_to, start_from
from stability.studies.cases import resolve_case
from vehicle.builder import build

DV = CONTINUATION_STEP[0]


def line(v, u=0.0):
    """A branch linear in the operating point: three coordinates."""
    return [1.0 + 2.0 * v, -3.0 * v + 0.5 * u, 0.25 * u]


@pytest.mark.parametrize("target, other", [(10.0 + 0.5 * DV, 10.0 + 0.8 * DV),   # interpolation
                                           (10.0 + 0.7 * DV, 10.0 - 0.6 * DV)])  # extrapolation
def test_a_linear_branch_is_predicted_exactly(target, other):
    visited = {(10.0, 0.0): line(10.0), (other, 0.0): line(other)}
    assert _predict(visited, (10.0, 0.0), (target, 0.0)) == pytest.approx(line(target), rel=1e-12)


def test_the_visited_point_nearest_the_target_is_used():
    """Of two points on the line the one beyond the target (interpolation) wins; a branch with a kink
    between them tells which."""
    kink = {(10.0, 0.0): line(10.0), (10.0 - 0.5 * DV, 0.0): line(0.0), (10.0 + 0.4 * DV, 0.0): line(10.0 + 0.4 * DV)}
    assert _predict(kink, (10.0, 0.0), (10.0 + 0.3 * DV, 0.0)) == pytest.approx(line(10.0 + 0.3 * DV), rel=1e-12)


@pytest.mark.parametrize("other", [
    (10.0 - 0.5 * DV, 1.0),            # off the line of the continuation (a different wind)
    (10.0 - 1.5 * DV, 0.0),            # more than one continuation step away
    (10.0 - 0.4 / (PREDICT_REACH + 0.5) * DV, 0.0),    # the target lies too far behind it
    (10.0 + 0.4 / (PREDICT_REACH + 1.5) * DV, 0.0)])   # ... or too far beyond it
def test_no_prediction_from_a_point_it_cannot_use(other):
    visited = {(10.0, 0.0): line(10.0), other: line(*other)}
    assert _predict(visited, (10.0, 0.0), (10.0 + 0.4 * DV, 0.0)) == line(10.0)


def test_a_wind_continuation_is_predicted_along_its_own_line():
    visited = {(10.0, 0.0): line(10.0, 0.0), (10.0, 2.0): line(10.0, 2.0)}
    assert _predict(visited, (10.0, 2.0), (10.0, 4.0)) == pytest.approx(line(10.0, 4.0), rel=1e-12)


def scan(monkeypatch, predict: bool):
    """Equilibria of the default vehicle (R 6000 m, cant 0.06 m, outer wind) at 150 … 310 km/h, each
    speed continued from the one below as the critical-speed search does; with or without the
    predictor. Returns (coordinates at each speed, Newton iterations in all)."""
    if not predict:
        monkeypatch.setattr(equilibrium, "_predict", lambda visited, done, target: visited[done])
    r = resolve_case({"model": "paper_vehicle", "radius": 6000.0, "cant": 0.06, "wind": "outer"})
    built = build(r.model.spec, r.track)
    visited, states, iterations = {}, [], 0
    for v in np.arange(150.0, 311.0, 20.0) / KMH:
        below = max((p for p in visited if p[0] <= v), default=None)
        if below is not None:
            start_from(built, below, visited[below])
        iterations += continue_to(built, float(v), r.U_y, visited=visited)
        states.append(built.state())
    return np.array(states), iterations


def test_the_predictor_finds_the_same_equilibria_in_fewer_iterations(monkeypatch):
    plain, plain_iterations = scan(monkeypatch, predict=False)
    monkeypatch.undo()
    predicted, predicted_iterations = scan(monkeypatch, predict=True)
    assert np.abs(predicted - plain).max() < 1e-7 * max(1.0, np.abs(plain).max())
    assert predicted_iterations < 0.75 * plain_iterations
