"""Pseudo-arclength continuation of periodic orbits in the parameter V, with the branch's special
points located.

The unknowns y = (x0, T, V) are scaled to z = (x0/scale, T/T_ref, V/V_ref) (T_ref, V_ref those of
the start). G(y) = (x_N − x0, c·(x0 − a)) has n + 1 rows and the n + 2 unknowns; its Jacobian
[[Φ − I, ∂x_N/∂T, ∂x_N/∂V], [c, 0, 0]] comes from one sensitivity run (flow.trapezoidal). A step:

* tangent t: the unit null vector of the scaled Jacobian, oriented along the previous one;
* predictor z_p = z + ds·t; phase condition the section through x0 orthogonal to the flow there;
* corrector: Newton on (G(z), t·(z − z_p)) = 0, the matrix reused from the previous orbit while the
  residual falls fast (chord), renewed otherwise; each run predicts its steps from the previous
  iterate's (flow's ``guide``); converged at every |r_i| ≤ tolerance·scale_i (Broyden's rank-one
  update of the chord matrix was tried: it reached the straight-track branch's folds with 20 % fewer
  right-hand sides, but on the curve's kinked branches it failed more often and took 18–28 % more);
* step control: ds × 1.5 after ≤ GROW_ITERATIONS iterations (up to ds_max), halved after more than
  SHRINK_ITERATIONS, after a failure, a turn of the tangent by more than MAX_TURN or a correction
  longer than MAX_CORRECTION·ds (a jump to another part of the branch); below CORNER_STEP·ds_min
  neither guard holds (a corner of the branch, where an orbit reaches a kink of F, turns the tangent
  at any step; it is marked ``corner``); the branch ends below ds_min.

Special points, each located by a secant on its test function along the branch (re-stepping from
the orbit before it):

* ``fold``: t_V (the speed component of the tangent) changes sign;
* ``period-doubling`` / ``neimark-sacker`` / ``branch-point``: the number of multipliers outside the
  unit circle changes (test |μ| − 1 of the multiplier that crossed) through −1 / as a complex pair /
  through +1 without a fold; a crossing undone within two orbits is dropped with its partner (the
  multipliers of an orbit at a kink of F jitter by O(h));
* the system's own flags (``system.flags(trajectory)`` → {name: bool}, optional): ``<name> starts``
  and ``<name> ends`` where one changes (bracketed only);
* ``hopf``: the amplitude fell below ``amplitude_min`` (the branch returned to an equilibrium), or
  the branch turned there (through the equilibrium, onto the same orbits half a period shifted);
* ``end``: the speed range, max_points, the system refused a state, or the step fell below ds_min.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from stability.numerics.orbits.flow import Flow, FlowError, TOLERANCE as STEP_TOLERANCE, single_threaded, trapezoidal
from stability.numerics.orbits.shooting import (TOLERANCE, Orbit, Section, ShootingError, flow_section,
                                                orbit_from_flow)
from stability.numerics.orbits.system import System

__all__ = ["Branch", "SpecialPoint", "ContinuationOptions", "continue_branch", "branch_from_hopf", "MAX_TURN", "FOLD_ORBITS",
           "END_KINDS"]

END_KINDS = ("hopf", "speed_range", "refused", "max_points", "step")   # how a branch ends (Branch.end_kind)
MAX_TURN = 0.8          # smallest t·t_prev accepted between consecutive tangents (cos ≈ 37°)
MAX_CORRECTION = 0.5    # largest |z − z_p| accepted, × ds: a corrector that went further may have jumped branches
CORNER_STEP = 8         # at steps below this × ds_min both guards are off: the branch has a corner there
MAX_CORRECTOR = 10      # corrector iterations before a step is retried with ds/2
CHORD_CONTRACTION = 0.2 # a chord iteration that reduces the residual less than this renews the matrix
DIVERGED = 100          # a corrector whose residual grows to this × its smallest so far has diverged
CORRECTOR_REACH = 10    # a corrector step longer than this × ds has left the step's neighbourhood
REFINE_ITERATIONS = 4   # secant steps locating a special point
GROW_ITERATIONS = 4     # a step whose corrector took at most this many iterations: the next ds × 1.5
SHRINK_ITERATIONS = 6   # more than this: the next ds / 2
UNIT_CIRCLE = 1e-6      # |μ| − 1 beyond which a multiplier counts as outside the unit circle
NEAR_ONE = 0.02         # a multiplier crossing within this of +1 belongs to a fold when there is one
HOPF_NOTE = "the branch returned to the equilibrium"
FOLD_NOISE = 1e-5       # two opposite folds closer than this × V are the noise of a flat branch: dropped
FOLD_ORBITS = 2         # a multiplier through +1 within this many orbits of a fold is the fold's own


@dataclass(frozen=True)
class ContinuationOptions:
    """ds, ds_min, ds_max: arclength steps (scaled units, see the module doc); speed_range (V_min,
    V_max); speed_scale: V_ref (default |V| of the start); max_points orbits; steps per period; tolerance of the shooting residual; amplitude_min:
    the branch ends at a Hopf point below it (in the system's amplitude unit)."""

    ds: float = 0.02
    ds_min: float = 1e-4
    ds_max: float = 0.2
    speed_range: tuple[float, float] = (0.0, np.inf)
    speed_scale: float | None = None
    max_points: int = 60
    steps: int = 200
    tolerance: float = TOLERANCE
    amplitude_min: float = 0.0

    def __post_init__(self):
        if not (0 < self.ds_min <= self.ds <= self.ds_max):
            raise ValueError(f"arclength steps: need 0 < ds_min ≤ ds ≤ ds_max, got {self.ds_min}, {self.ds}, "
                             f"{self.ds_max}")
        lo, hi = self.speed_range
        if not lo < hi:
            raise ValueError(f"speed_range = {self.speed_range}: need V_min < V_max")
        if self.speed_scale is not None and not (np.isfinite(self.speed_scale) and self.speed_scale > 0):
            raise ValueError(f"speed_scale = {self.speed_scale!r}: must be a finite number > 0")
        if not (isinstance(self.max_points, int) and self.max_points >= 1):
            raise ValueError(f"max_points = {self.max_points!r}: must be an integer ≥ 1")
        if not (isinstance(self.steps, int) and self.steps >= 4):
            raise ValueError(f"steps = {self.steps!r}: must be an integer ≥ 4")


@dataclass
class SpecialPoint:
    """A special point of a branch: kind, speed V, amplitude and frequency (Hz) there; bracket: the
    speeds of the orbits on either side; converged: located by the secant within 1e-6·V (else the
    values are interpolated within the bracket; a fold's speed is the extreme of the cubic through
    both orbits' speeds and tangents); index: the orbit before it."""

    kind: str
    speed: float
    amplitude: float
    frequency_hz: float
    bracket: tuple[float, float]
    converged: bool
    index: int
    note: str = ""

    def to_dict(self) -> dict:
        return {"kind": self.kind, "speed": self.speed, "amplitude": self.amplitude,
                "frequency_hz": self.frequency_hz, "bracket": list(self.bracket), "converged": self.converged,
                "index": self.index, "note": self.note}


@dataclass
class Branch:
    """Orbits along a branch in the order computed, their amplitudes (system.amplitude), the special
    points, and why the branch ended: ``end_kind`` one of END_KINDS, ``end_reason`` in words."""

    orbits: list[Orbit] = field(default_factory=list)
    amplitudes: list[float] = field(default_factory=list)
    points: list[SpecialPoint] = field(default_factory=list)
    end_reason: str = ""
    end_kind: str = ""       # END_KINDS

    @property
    def speeds(self) -> np.ndarray:
        return np.array([o.speed for o in self.orbits])

    @property
    def stable(self) -> np.ndarray:
        return np.array([o.stable for o in self.orbits], dtype=bool)

    def special(self, kind: str) -> list[SpecialPoint]:
        return [p for p in self.points if p.kind == kind]

    def lowest_stable_speed(self) -> float | None:
        """The lowest speed of a stable orbit on the branch, or at a fold bounding a stable part
        (the nonlinear critical speed where the branch is the hunting branch): a stable orbit within
        FOLD_ORBITS of the fold's bracket, where a multiplier's crossing of +1 is the fold's own (the
        continuation's rule; near a fold the multipliers at 1 split by √ε of the monodromy's error ε, so
        the orbits next to it may be on either side); None if no orbit is stable."""
        candidates = [o.speed for o in self.orbits if o.stable]
        for p in self.special("fold"):
            i = p.index
            if any(o.stable for o in self.orbits[max(i - FOLD_ORBITS, 0):i + FOLD_ORBITS + 2]):
                candidates.append(p.speed)
        return min(candidates) if candidates else None

    def to_dict(self, states: bool = False) -> dict:
        """JSON-ready numbers; with ``states`` also each orbit's x0 and its four largest multipliers
        (enough for from_dict)."""
        orbits = []
        for o, a in zip(self.orbits, self.amplitudes):
            row = {"speed": o.speed, "period": o.period, "frequency_hz": o.frequency_hz, "amplitude": a,
                   "max_multiplier": o.max_multiplier, "stable": o.stable, "trivial_error": o.trivial_error,
                   "residual": o.residual, "steps": o.steps, "iterations": o.iterations}
            if states:
                row["x0"] = o.x0.tolist()
                row["multipliers"] = [[m.real, m.imag] for m in o.multipliers[:4]]
            orbits.append(row)
        return {"orbits": orbits, "points": [p.to_dict() for p in self.points], "end_reason": self.end_reason,
                "end_kind": self.end_kind}

    @classmethod
    def from_dict(cls, data: dict) -> "Branch":
        """A branch from to_dict(states=True): the orbits without trajectories and monodromies."""
        orbits = [Orbit(np.array(o["x0"]), o["period"], o["speed"], o["steps"], np.empty((0, len(o["x0"]))),
                        np.array([complex(*m) for m in o["multipliers"]]), o["trivial_error"], o["iterations"],
                        o["residual"], np.empty((0, 0))) for o in data["orbits"]]
        points = [SpecialPoint(p["kind"], p["speed"], p["amplitude"], p["frequency_hz"], tuple(p["bracket"]),
                               p["converged"], p["index"], p["note"]) for p in data["points"]]
        return cls(orbits, [o["amplitude"] for o in data["orbits"]], points, data["end_reason"], data["end_kind"])

    def plot(self, ax=None, *, speed_factor: float = 1.0, amplitude_factor: float = 1.0, label: str = "",
             color=None):
        """Amplitude against speed (× the factors): stable solid, unstable dashed, special points
        marked. Returns the axes."""
        import matplotlib.pyplot as plt
        ax = ax if ax is not None else plt.gca()
        V = self.speeds * speed_factor
        A = np.asarray(self.amplitudes) * amplitude_factor
        stable = self.stable
        line = None
        for i in range(len(V) - 1):
            style = "-" if stable[i] and stable[i + 1] else "--"
            (line,) = ax.plot(V[i:i + 2], A[i:i + 2], style, color=color if line is None else line.get_color(),
                              label=label if i == 0 and label else None)
        if len(V) == 1:
            ax.plot(V, A, "o", color=color, label=label or None)
        markers = {"fold": "v", "hopf": "o", "period-doubling": "s", "neimark-sacker": "D", "branch-point": "^"}
        for p in self.points:
            if p.kind in markers:
                ax.plot(p.speed * speed_factor, p.amplitude * amplitude_factor, markers[p.kind], mfc="none",
                        color="k", ms=8)
        return ax


class _Problem:
    """The scaled extended system of one branch (module doc)."""

    def __init__(self, system: System, options: ContinuationOptions, T_ref: float, V: float):
        self.system, self.options = system, options
        V_ref = options.speed_scale or abs(V)
        if not V_ref > 0:
            raise ValueError("the start's speed is 0: give ContinuationOptions.speed_scale")
        self.n = system.dimension
        self.sigma = np.concatenate([system.scale, [T_ref, V_ref]])

    def unpack(self, z):
        y = z * self.sigma
        return y[:self.n], y[self.n], y[self.n + 1]

    def pack(self, x, T, V):
        return np.concatenate([x, [T, V]]) / self.sigma

    def run(self, z, sensitivities: bool, guide: Flow | None = None):
        x, T, V = self.unpack(z)
        if not T > 0:
            raise ShootingError(f"the corrector drove the period to {T:.4g} s")
        return trapezoidal(self.system, x, T, V, self.options.steps, sensitivities=sensitivities,
                           tolerance=STEP_TOLERANCE, guide=guide)

    def residual(self, z, flow, section: Section):
        x, _, _ = self.unpack(z)
        r = (flow.end - x) / self.system.scale
        c = section(x) / float(np.abs(section.normal) @ self.system.scale)
        return np.append(r, c)

    def jacobian(self, flow, section: Section):
        """The scaled Jacobian of (G, phase) in z from a run with sensitivities."""
        n = self.n
        J = np.zeros((n + 1, n + 2))
        J[:n, :n] = flow.monodromy - np.eye(n)
        J[:n, n] = flow.d_period
        J[:n, n + 1] = flow.d_speed
        J[:n] *= self.sigma[None, :] / self.system.scale[:, None]
        return self.with_section(J, section)

    def with_section(self, J, section: Section):
        """J with its phase row for ``section`` (scaled as residual() scales the phase)."""
        J = J.copy()
        J[self.n, :] = 0.0
        J[self.n, :self.n] = section.normal * self.system.scale / float(np.abs(section.normal) @ self.system.scale)
        return J

    @staticmethod
    def tangent(J, previous):
        A = np.vstack([J, previous])
        b = np.zeros(J.shape[0] + 1)
        b[-1] = 1.0
        t = np.linalg.solve(A, b)
        return t / np.linalg.norm(t)


@dataclass
class _Point:
    z: np.ndarray
    orbit: Orbit
    amplitude: float
    tangent: np.ndarray
    J: np.ndarray
    flags: dict


def _correct(problem: _Problem, z_pred, t, J, section: Section, options: ContinuationOptions,
             reach: float = np.inf):
    """Newton from z_pred on (G, t·(z − z_pred)) = 0; returns (z, flow with sensitivities at z,
    iterations). Chord iterations with J while the residual falls by CHORD_CONTRACTION, else J renewed;
    a Newton step longer than ``reach`` (scaled) fails the correction (it left the step's neighbourhood)."""
    z = z_pred.copy()
    previous, smallest, renew, flow = np.inf, np.inf, False, None
    for iteration in range(MAX_CORRECTOR + 1):
        flow = problem.run(z, sensitivities=renew, guide=flow)
        R = np.append(problem.residual(z, flow, section), t @ (z - z_pred))
        size = float(np.max(np.abs(R)))
        if size <= options.tolerance:
            return z, flow if flow.monodromy is not None else problem.run(z, sensitivities=True, guide=flow), iteration
        if iteration == MAX_CORRECTOR:
            break
        smallest = min(smallest, size)
        if size > DIVERGED * smallest:
            raise ShootingError(f"the corrector diverged (residual {smallest:.3g} → {size:.3g})")
        if renew:
            J = problem.jacobian(flow, section)
        renew = size > CHORD_CONTRACTION * previous      # this iteration contracted slowly: renew next
        previous = size
        delta = np.linalg.solve(np.vstack([J, t]), R)
        if not np.linalg.norm(delta) <= reach:
            raise ShootingError(f"a corrector step of {np.linalg.norm(delta):.3g} left the neighbourhood of the "
                                f"prediction ({reach:.3g})")
        z = z - delta
    raise ShootingError(f"the corrector did not converge in {MAX_CORRECTOR} iterations (residual {size:.3g})")


def _flags(system, trajectory) -> dict:
    f = getattr(system, "flags", None)
    return dict(f(trajectory)) if f is not None else {}


def _make_point(problem, z, flow, iterations, section, previous_tangent) -> _Point:
    x, T, V = problem.unpack(z)
    residual = float(np.max(np.abs(problem.residual(z, flow, section))))
    orbit = orbit_from_flow(x, T, V, problem.options.steps, flow, iterations, residual, problem.system.scale)
    J = problem.jacobian(flow, section)
    t = _Problem.tangent(J, previous_tangent)
    return _Point(z, orbit, problem.system.amplitude(flow.trajectory), t, J, _flags(problem.system, flow.trajectory))


def _step(problem, point: _Point, ds: float, guard: bool = True):
    """One predictor–corrector step of length ds from point; returns (_Point, iterations). guard:
    refuse a long correction and a sharp turn (module doc)."""
    x, T, V = problem.unpack(point.z)
    section = flow_section(problem.system, x, V)
    z_pred = point.z + ds * point.tangent
    z, flow, iterations = _correct(problem, z_pred, point.tangent, problem.with_section(point.J, section), section,
                                   problem.options, CORRECTOR_REACH * max(abs(ds), problem.options.ds_min))
    if guard and np.linalg.norm(z - z_pred) > MAX_CORRECTION * abs(ds):
        raise ShootingError(f"the corrector moved {np.linalg.norm(z - z_pred) / abs(ds):.2f} × ds from the prediction")
    new = _make_point(problem, z, flow, iterations, section, point.tangent)
    if guard and new.tangent @ point.tangent < MAX_TURN:
        raise ShootingError(f"the tangent turned by {_turn_degrees(point, new):.0f}°")
    return new, iterations


def _turn_degrees(a: _Point, b: _Point) -> float:
    return float(np.degrees(np.arccos(np.clip(a.tangent @ b.tangent, -1.0, 1.0))))


def _outside(orbit: Orbit) -> np.ndarray:
    return orbit.multipliers[np.abs(orbit.multipliers) > 1 + UNIT_CIRCLE]


def _crossing(a: Orbit, b: Orbit) -> tuple[str, Callable[["_Point"], float]] | None:
    """The kind of a change in the unstable multipliers between orbits a and b and its test function
    (of a branch point)."""
    ua, ub = _outside(a), _outside(b)
    if ua.size == ub.size:
        return None
    more = ub if ub.size > ua.size else ua          # the multipliers outside on the more unstable side
    fewer = ua if more is ub else ub
    crossed = [m for m in more if not np.any(np.abs(fewer - m) < 1e-9 + 0.3 * abs(m))] or list(more)
    mu = min(crossed, key=lambda m: abs(abs(m) - 1.0))
    if abs(mu - 1.0) < NEAR_ONE:       # also a pair split off +1 by the error at a fold (Jordan block)
        kind = "branch-point"
    elif abs(mu.imag) > 1e-6 * abs(mu):
        kind = "neimark-sacker"
    elif mu.real < 0:
        kind = "period-doubling"
    else:
        kind = "branch-point"
    sign = np.sign(mu.real) if kind != "neimark-sacker" else None

    def test(point: "_Point") -> float:
        m = point.orbit.multipliers
        if kind == "neimark-sacker":
            m = m[np.abs(m.imag) > 1e-6 * np.abs(m)]
        else:
            m = m[(np.abs(m.imag) <= 1e-6 * np.abs(m)) & (np.sign(m.real) == sign)]
        return float(np.abs(m[np.argmin(np.abs(np.abs(m) - 1.0))]) - 1.0) if m.size else np.nan
    return kind, test


def _locate(problem, before: _Point, after: _Point, ds: float, kind: str, test, index: int) -> SpecialPoint:
    """Secant on test(point) = 0 between before (at 0) and after (at ds), re-stepping from before."""
    s0, g0 = 0.0, test(before)
    s1, g1 = ds, test(after)
    best = after
    converged = False
    for _ in range(REFINE_ITERATIONS):
        if not (np.isfinite(g0) and np.isfinite(g1)) or g1 == g0:
            break
        s = s1 - g1 * (s1 - s0) / (g1 - g0)
        if not (min(0.0, ds) < s < max(0.0, ds)) and not np.isclose(s, 0.0):
            s = 0.5 * ds if s0 == 0.0 else 0.5 * (s0 + s1)
        try:
            trial, _ = _step(problem, before, s, guard=False)
        except (ShootingError, FlowError, np.linalg.LinAlgError):
            break
        moved = abs(trial.orbit.speed - best.orbit.speed)
        best = trial
        s0, g0, s1, g1 = s1, g1, s, test(trial)
        if moved <= 1e-6 * abs(trial.orbit.speed):
            converged = True
            break
    if converged:
        return SpecialPoint(kind, best.orbit.speed, best.amplitude, best.orbit.frequency_hz,
                            (before.orbit.speed, after.orbit.speed), True, index)
    if kind == "fold":       # the extreme of V's cubic Hermite interpolant in s (values and slopes dV/ds)
        d0, d1 = (problem.sigma[-1] * ds * test(p) for p in (before, after))
        V0, V1 = before.orbit.speed, after.orbit.speed
        w = np.linspace(0.0, 1.0, 1001)
        cubic = ((2 * w**3 - 3 * w**2 + 1) * V0 + (w**3 - 2 * w**2 + w) * d0 + (-2 * w**3 + 3 * w**2) * V1
                 + (w**3 - w**2) * d1)
        k = int(np.argmin(cubic) if d0 * np.sign(ds) < 0 or (d0 == 0 and d1 > 0) else np.argmax(cubic))
        V, w = float(cubic[k]), w[k]
    else:                    # interpolate the test function linearly between the bracket
        ga, gb = test(before), test(after)
        w = ga / (ga - gb) if np.isfinite(ga) and np.isfinite(gb) and ga != gb else 0.5
        w = min(max(w, 0.0), 1.0)
        V = (1 - w) * before.orbit.speed + w * after.orbit.speed
    A = (1 - w) * before.amplitude + w * after.amplitude
    f = (1 - w) * before.orbit.frequency_hz + w * after.orbit.frequency_hz
    return SpecialPoint(kind, V, A, f, (before.orbit.speed, after.orbit.speed), False, index)


def _run(problem: _Problem, first: _Point, options: ContinuationOptions, branch: Branch,
         on_orbit: Callable[[Orbit, float, int], None] | None, progress) -> Branch:
    def record(point: _Point):
        branch.orbits.append(point.orbit)
        branch.amplitudes.append(point.amplitude)
        if on_orbit is not None:
            on_orbit(point.orbit, point.amplitude, len(branch.orbits) - 1)
        if progress is not None:
            progress(point.orbit, point.amplitude)

    def tv(p: _Point) -> float:          # the tangent's speed component: its sign change is a fold
        return float(p.tangent[problem.n + 1])

    def end(kind: str, reason: str) -> None:
        branch.end_kind, branch.end_reason = kind, reason

    hopf_reason = f"amplitude below amplitude_min = {options.amplitude_min:g} (a Hopf point)"

    record(first)
    point, ds = first, options.ds
    lo, hi = options.speed_range
    while True:
        if len(branch.orbits) >= options.max_points:
            end("max_points", f"max_points = {options.max_points} reached")
            break
        try:
            new, iterations = _step(problem, point, ds, guard=ds > CORNER_STEP * options.ds_min)
        except FlowError as error:
            if ds / 2 < options.ds_min:
                end("refused", f"the system refused the orbit: {error}")
                break
            ds /= 2
            continue
        except (ShootingError, np.linalg.LinAlgError) as error:
            if ds / 2 < options.ds_min:
                end("step", f"the step fell below ds_min = {options.ds_min:g}: {error}")
                break
            ds /= 2
            continue
        index = len(branch.orbits) - 1
        if new.tangent @ point.tangent < MAX_TURN:
            branch.points.append(SpecialPoint("corner", new.orbit.speed, new.amplitude, new.orbit.frequency_hz,
                                              (point.orbit.speed, new.orbit.speed), False, index,
                                              f"the tangent turned by {_turn_degrees(point, new):.0f}° (a kink of "
                                              "the right-hand side on the orbit)"))
        if np.sign(tv(new)) != np.sign(tv(point)) and tv(point) != 0:
            fold = _locate(problem, point, new, ds, "fold", tv, index)
            last = next((p for p in reversed(branch.points) if p.kind == "fold"), None)
            if fold.amplitude < options.amplitude_min:     # through the equilibrium: a Hopf point
                fold.kind, fold.note = "hopf", HOPF_NOTE
                branch.points.append(fold)
                end("hopf", hopf_reason)
                break
            if last is not None and last.index >= index - 2 and abs(last.speed - fold.speed) <= FOLD_NOISE * abs(fold.speed):
                branch.points.remove(last)     # a fold pair within the noise: no turn at all
            else:
                branch.points.append(fold)
        crossing = _crossing(point.orbit, new.orbit)
        if crossing is not None:
            kind, test = crossing
            near_fold = any(p.kind == "fold" and abs(p.index - index) <= FOLD_ORBITS for p in branch.points)
            last = branch.points[-1] if branch.points else None
            if kind == "branch-point" and near_fold:          # the multiplier through +1 is the fold's own
                pass
            elif last is not None and last.kind == kind and last.index >= index - 2:
                branch.points.remove(last)     # out and back within two orbits: the jitter of a non-smooth branch
            else:
                branch.points.append(_locate(problem, point, new, ds, kind, test, index))
        for name in sorted(set(point.flags) | set(new.flags)):
            was, now = bool(point.flags.get(name)), bool(new.flags.get(name))
            if was != now:
                V = 0.5 * (point.orbit.speed + new.orbit.speed)
                branch.points.append(SpecialPoint(f"{name} {'starts' if now else 'ends'}", V,
                                                  0.5 * (point.amplitude + new.amplitude),
                                                  0.5 * (point.orbit.frequency_hz + new.orbit.frequency_hz),
                                                  (point.orbit.speed, new.orbit.speed), False, index))
        record(new)
        point = new
        if new.amplitude < options.amplitude_min:
            branch.points.append(SpecialPoint("hopf", new.orbit.speed, new.amplitude, new.orbit.frequency_hz,
                                              (new.orbit.speed, new.orbit.speed), False, index + 1, HOPF_NOTE))
            end("hopf", hopf_reason)
            break
        if not lo <= new.orbit.speed <= hi:
            end("speed_range", f"speed {new.orbit.speed:.6g} left the range [{lo:g}, {hi:g}]")
            break
        if iterations <= GROW_ITERATIONS:
            ds = min(ds * 1.5, options.ds_max)
        elif iterations > SHRINK_ITERATIONS:
            ds = max(ds / 2, options.ds_min)
    if branch.points or branch.end_reason:
        last = branch.orbits[-1]
        branch.points.append(SpecialPoint("end", last.speed, branch.amplitudes[-1], last.frequency_hz,
                                          (last.speed, last.speed), True, len(branch.orbits) - 1,
                                          branch.end_reason))
    return branch


@single_threaded
def continue_branch(system: System, orbit: Orbit, *, direction: float = 1.0,
                    options: ContinuationOptions = ContinuationOptions(),
                    on_orbit: Callable[[Orbit, float, int], None] | None = None, progress=None) -> Branch:
    """The branch through a converged ``orbit`` (shooting.periodic_orbit), followed first in the
    direction of increasing speed (direction > 0) or decreasing (< 0). on_orbit(orbit, amplitude,
    index) is called on each orbit as it is computed; progress(orbit, amplitude) likewise."""
    problem = _Problem(system, options, orbit.period, orbit.speed)
    z = problem.pack(orbit.x0, orbit.period, orbit.speed)
    section = flow_section(system, orbit.x0, orbit.speed)
    flow = problem.run(z, sensitivities=True)
    guess = np.zeros(problem.n + 2)
    guess[-1] = np.sign(direction) or 1.0
    point = _make_point(problem, z, flow, orbit.iterations, section, guess)
    return _run(problem, point, options, Branch(), on_orbit, progress)


@single_threaded
def branch_from_hopf(system: System, x_eq, speed: float, vector, omega: float, epsilon: float, *,
                     options: ContinuationOptions = ContinuationOptions(),
                     on_orbit: Callable[[Orbit, float, int], None] | None = None, progress=None) -> Branch:
    """The branch born at the Hopf point (x_eq, speed) whose critical eigenvector is ``vector``
    (eigenvalue ±iω, ω in rad/s): the first orbit solves the arclength condition from the prediction
    shooting.hopf_start (ε in units of the system's scale), T = 2π/ω with V free, and the branch is followed away from the
    equilibrium (amplitude growing). The branch starts with a ``hopf`` point at the given speed."""
    from stability.numerics.orbits.shooting import hopf_start
    x0, T0 = hopf_start(x_eq, vector, omega, epsilon, system.scale)
    problem = _Problem(system, options, T0, speed)
    z_pred = problem.pack(x0, T0, speed)
    t0 = problem.pack(x0 - np.asarray(x_eq, dtype=float), 0.0, 0.0)
    t0 /= np.linalg.norm(t0)
    section = flow_section(system, x0, speed)
    flow = problem.run(z_pred, sensitivities=True)
    J = problem.jacobian(flow, section)
    z, flow, iterations = _correct(problem, z_pred, t0, J, section, options)
    first = _make_point(problem, z, flow, iterations, section, t0)
    f0 = omega / (2 * np.pi)
    branch = Branch(points=[SpecialPoint("hopf", float(speed), 0.0, f0, (float(speed), float(speed)), True, -1,
                                         "the linearization's Hopf point (start)")])
    return _run(problem, first, options, branch, on_orbit, progress)
