"""Rigid one-point wheel–rail contact geometry of a wheelset on a symmetric track, tabulated
against the wheelset's lateral shift y; optionally quasi-elastic (contact_table(approach=δ0,
blend="minima" | "region")).

Frames (docs/conventions.md): track frame x forward, y left, z up; wheel 0 = left (+y), 1 = right.
Placement: the left wheel profile (profiles.py frame) has its origin (taping line) at
``back_to_back/2 + taping_offset`` from the wheelset centre and ``wheel_radius`` below the axle; the
left rail, rotated to its inclination in the track, has its gauge point (``gauge_depth`` below its
top, gauge side) at y = gauge/2. The right wheel and rail are mirror images.

Rigid contact: for each y (the grid, adaptively refined) the wheelset roll φ (+ lifts the left side) and height are found such that
both wheels touch their rails with zero gap and no penetration. The vertical gap between the rolled
wheel and the rail is minimised over a finely sampled wheel profile, the minimum refined by Newton
steps on the profile splines, and the roll root-found (scipy Chandrupatla, vectorised over y) so
that both minimum gaps are equal. Heights are then referred to the contact points of the centred
wheelset (z = 0 there), so that the centred wheelset centre is at z = r0.

Quasi-elastic tables keep the rigid pose and replace each wheel's contact quantities by load-
weighted means, so that the table is continuous across the rigid jumps: blend="minima" (Arnold &
Netter 1998, Math. Comput. Model. Dyn. Syst. 4(2)) averages over the local minima of the gap
(patch_weights), blend="region" over the whole interpenetration region of the wheelset lowered by
δ0 (strip loads after Piotrowski & Kik 2008, Veh. Syst. Dyn. 46(1–2):27–48; hat_weights).
"""
from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np
from scipy.interpolate import CubicSpline, PPoly
from scipy.optimize import elementwise

from .profiles import Profile, load, rail_reference

SIDES = ("left", "right")
# per-wheel quantities, arrays of shape (2, n): (name, CSV unit, CSV scale from SI)
WHEEL_QUANTITIES = (
    ("r", "mm", 1e3), ("delta", "rad", 1.0), ("y_contact", "mm", 1e3), ("z_contact", "mm", 1e3),
    ("s_wheel", "mm", 1e3), ("s_rail", "mm", 1e3), ("curv_wheel", "per_m", 1.0), ("curv_rail", "per_m", 1.0),
)
#: Order of the quantities stacked in :attr:`ContactTable.spline` (SI units).
STACK = ("roll", "z", "dr") + tuple(f"{q}_{side}" for q, _, _ in WHEEL_QUANTITIES for side in SIDES)
STACK_INDEX = {name: i for i, name in enumerate(STACK)}

BLENDS = ("minima", "region")  # quasi-elastic means: over the gap's local minima / the penetration region
FLANGE_ANGLE = np.pi / 4  # rad: a contact angle at least this steep is flange contact
_PHI_START = 0.02      # rad, first roll bracket of the root search (doubled as needed)
_PHI_MAX = 0.05        # rad, widest roll bracket
_WHEEL_STEP = 1e-4     # m, wheel sampling for the discrete minimum-gap search
_RAIL_STEP = 1e-5      # m, rail sampling for the discrete minimum-gap search
_NEWTON_STEPS = 4
_WINDOW_MARGIN = 0.005  # m: wheel samples searched beyond the rail's width (roll, wheel height)
_CANDIDATES = 4        # discrete local minima of the gap refined per case
_BISECTIONS = 12       # refinement of jump positions: step / 2**12
# adaptive refinement: midpoints are added where the splines miss the rigid contact by more than
_TOL_LENGTH = 1e-6     # m (wheelset height, rolling radii)
_TOL_ROLL = 1e-6       # rad
_TOL_ANGLE = 1e-3      # rad (contact angles)
_REFINE_ROUNDS = 6     # intervals down to step / 2**6
_QE_TOLERANCE = 0.3    # quasi-elastic tables: the tolerances above times this; their blends bend Δr
                       # sharply (local conicity 0.6 → 0.09 within 0.1 mm) and the linearisation
                       # uses the splines' slopes: 0.002 from a 4× finer table's instead of 0.027
_CACHE: OrderedDict = OrderedDict()
_CACHE_SIZE = 16


@dataclass(frozen=True)
class Jump:
    """A jump of one wheel's contact point: side (0 left, 1 right); y (m) where it happens, refined
    by bisection to step/2**12 (the sampled gap search leaves ~0.1 µm of uncertainty anyway);
    s_below / s_above: wheel-profile coordinate (m) of the contact just below and above that y.
    In a quasi-elastic table: a rigid jump that the blend spreads over less than one grid step,
    s_below / s_above being the weighted contact at y ∓ step/2."""

    side: int
    y: float
    s_below: float
    s_above: float


@dataclass(frozen=True)
class Placement:
    """Where the profiles sit (m, rad). Left wheel surface point of profile coordinate u, wheelset
    at lateral shift y, height r0 + z(y), roll φ(y):
    (y, r0 + z) + Rot(φ)·(wheel_y + u, −wheel_radius + z_w(u)).
    Left rail surface point of (rotated) rail coordinate v: (rail_y + v, rail_z + z_rr(v)), with
    z_rr the rail profile rotated by ``rail_angle`` (Profile.rotated; + tilts the head towards the
    track centre). The right side is the mirror image (y → −y)."""

    wheel_y: float
    wheel_radius: float
    rail_angle: float
    rail_y: float
    rail_z: float


@dataclass(frozen=True, eq=False)
class ContactTable:
    """Contact geometry (rigid, or quasi-elastic: inputs["approach_m"]) against the lateral shift
    y (all SI).

    y (n,): lateral shift of the wheelset (m, + left), increasing: the uniform grid −y_max … y_max,
    plus midpoints added where the splines would miss the contact by more than 1 µm (height,
    radii), 1 µrad (roll) or 1 mrad (contact angles; 0.3 times these in a quasi-elastic table),
    plus the two limits of every (rigid) jump (within
    ~0.03 µm of it), so that no spline crosses a jump; r0: rolling radius of the centred wheelset
    (m); roll (n,): wheelset roll φ (rad, + lifts the left side); z (n,): wheelset centre height
    change relative to y = 0 (m). Per wheel, shape (2, n), index 0 = left, 1 = right:
    r rolling radius (m); delta contact angle in the track frame (rad, includes the roll; + when the
    rail's normal force on the wheel points towards the track centre); y_contact, z_contact contact
    point in the track frame (m; z = 0 at the contact points of the centred wheelset); s_wheel,
    s_rail contact point in wheel / rail profile coordinates (m, profiles.py frames, the rail before
    inclination); curv_wheel, curv_rail transverse profile curvatures at the contact (1/m, +
    convex). jumps: contact-point jumps (flange / two-point contact onset); breaks: [y[0], jump
    positions…, y[-1]] bounding the spline segments (a quasi-elastic table keeps every rigid jump
    here: continuous, with a kink, where its blend bridges the jump). wheel, rail, placement: the
    profiles and where they sit (None for the analytic cone table); inputs: the parameters it was
    built with (approach_m: the quasi-elastic virtual approach, None for rigid contact; blend:
    "minima" or "region", None for rigid contact; see contact_table for what the per-wheel
    quantities then mean).
    """

    y: np.ndarray
    r0: float
    roll: np.ndarray
    z: np.ndarray
    r: np.ndarray
    delta: np.ndarray
    y_contact: np.ndarray
    z_contact: np.ndarray
    s_wheel: np.ndarray
    s_rail: np.ndarray
    curv_wheel: np.ndarray
    curv_rail: np.ndarray
    jumps: tuple = ()
    breaks: np.ndarray = None
    wheel: Profile | None = None
    rail: Profile | None = None
    placement: Placement | None = None
    inputs: dict | None = None

    def __post_init__(self):
        if self.breaks is None:
            object.__setattr__(self, "breaks", np.array([self.y[0], self.y[-1]]))
        for name in ("y", "roll", "z", "breaks") + tuple(q for q, _, _ in WHEEL_QUANTITIES):
            value = np.array(getattr(self, name), dtype=float)
            if not np.all(np.isfinite(value)):
                raise ValueError(f"ContactTable.{name}: contains non-finite values")
            value.setflags(write=False)
            object.__setattr__(self, name, value)

    # --- derived quantities -----------------------------------------------------------------------
    @property
    def dr(self) -> np.ndarray:
        """Rolling-radius difference r_left − r_right (m), shape (n,)."""
        return self.r[0] - self.r[1]

    @property
    def flange_onset(self) -> tuple[float | None, float | None]:
        """Flange contact onset (m): (y > 0 where the left wheel's contact angle first reaches
        FLANGE_ANGLE, y < 0 where the right wheel's does), moving away from the centre; the refined
        jump position when the contact jumps there, else the linear crossing between table points;
        None when the table never reaches it. (Jumps on the tread, e.g. S1002/UIC60 1:40 at
        y ≈ ±0.2 mm, are in ``jumps`` but are not flange contact.)"""
        out = []
        for side, sign in ((0, 1.0), (1, -1.0)):
            away = sign * self.y >= 0
            ys, d = (sign * self.y[away])[::int(sign)], self.delta[side, away][::int(sign)]
            hit = np.flatnonzero(d >= FLANGE_ANGLE)
            if hit.size == 0 or hit[0] == 0:
                out.append(None if hit.size == 0 else 0.0)
                continue
            i = hit[0]
            inside = [abs(j.y) for j in self.jumps if j.side == side and ys[i - 1] < sign * j.y < ys[i]]
            at = inside[0] if inside else ys[i - 1] + (FLANGE_ANGLE - d[i - 1]) / (d[i] - d[i - 1]) * (ys[i] - ys[i - 1])
            out.append(float(sign * at))
        return tuple(out)

    def stacked(self) -> np.ndarray:
        """All quantities on the grid, shape (len(STACK), n), in the order of :data:`STACK`."""
        rows = [self.roll, self.z, self.dr]
        for q, _, _ in WHEEL_QUANTITIES:
            rows += list(getattr(self, q))
        return np.vstack(rows)

    # --- interpolation ----------------------------------------------------------------------------
    def segment(self, y) -> np.ndarray:
        """Index of the continuous segment (between jumps) holding y (m); a jump position belongs
        to the segment above it."""
        return np.searchsorted(self.breaks[1:-1], np.asarray(y, dtype=float), side="right")

    def spline_of(self, values, segment: int | None = None):
        """Cubic-spline interpolant of ``values`` (shape (..., n), last axis over ``y``).

        segment=None: one scipy PPoly over [y[0], y[-1]], piecewise between the jumps (each
        continuous segment a not-a-knot cubic spline through its own points, the two limits of
        every jump being table points), never across one; it returns NaN outside the table (use
        :meth:`evaluate` for checked values). segment=k: the CubicSpline of segment k alone,
        continuing smoothly beyond its ends. Output shape: y.shape + values.shape[:-1].
        """
        values = np.asarray(values, dtype=float)
        if values.shape[-1] != self.y.size:
            raise ValueError(f"spline_of: values must have {self.y.size} entries along the last axis, "
                             f"got shape {values.shape}")
        data = np.moveaxis(values, -1, 0)
        if segment is None:
            return _piecewise_spline(self.y, data, self.breaks)
        if not 0 <= segment < len(self.breaks) - 1:
            raise ValueError(f"segment = {segment!r}: must be in [0, {len(self.breaks) - 2}]")
        idx = _segment_points(self.y, self.breaks, segment)
        return _segment_spline(self.y[idx], data[idx])

    @cached_property
    def spline(self) -> PPoly:
        """All quantities stacked in the order of :data:`STACK` (SI) as one PPoly:
        ``table.spline(y)`` → array of len(STACK) for a scalar y (a few µs);
        ``table.spline(y, 1)`` the derivatives d/dy. Piecewise between jumps (see spline_of)."""
        return self.spline_of(self.stacked())

    def evaluate(self, y) -> dict:
        """All quantities at y (m, scalar or array), interpolated piecewise between jumps: a dict
        name → array, per-wheel quantities of shape (2,) + y.shape. ValueError outside the table."""
        y = np.asarray(y, dtype=float)
        lo, hi = self.y[0], self.y[-1]
        bad = ~((y >= lo) & (y <= hi))
        if np.any(bad):
            raise ValueError(f"y = {float(y[bad].flat[0]):.6g} m outside the contact table [{lo:.6g}, {hi:.6g}] m "
                             f"(flange climb or a table too narrow: raise y_max)")
        v = np.moveaxis(self.spline(y), -1, 0)
        out = {"roll": v[0], "z": v[1], "dr": v[2]}
        for k, (q, _, _) in enumerate(WHEEL_QUANTITIES):
            out[q] = v[3 + 2 * k: 5 + 2 * k]
        return out

    # --- output -----------------------------------------------------------------------------------
    def summary(self) -> dict:
        """Key numbers (JSON-friendly, units in the keys): r0, contact distance, Δr and contact
        angles at ±3 mm, flange onset, jumps."""
        def at(y):
            if not self.y[0] <= y <= self.y[-1]:
                return None
            e = self.evaluate(y)
            return {"dr_mm": float(e["dr"]) * 1e3, "delta_left_rad": float(e["delta"][0]),
                    "delta_right_rad": float(e["delta"][1]), "roll_rad": float(e["roll"])}

        centre = self.evaluate(0.0) if self.y[0] <= 0.0 <= self.y[-1] else None
        onset = self.flange_onset
        return {
            "wheel": self.wheel.name if self.wheel else "cone (analytic)",
            "rail": self.rail.name if self.rail else "knife edge (analytic)",
            "inputs": dict(self.inputs or {}),
            "r0_m": float(self.r0),
            "contact_distance_m": (float(centre["y_contact"][0] - centre["y_contact"][1])
                                   if centre is not None else None),
            "s_wheel_centred_mm": float(centre["s_wheel"][0]) * 1e3 if centre is not None else None,
            "y_range_mm": [float(self.y[0]) * 1e3, float(self.y[-1]) * 1e3],
            "points": int(self.y.size),
            "at_plus_3mm": at(0.003),
            "at_minus_3mm": at(-0.003),
            "flange_onset_mm": {"left": None if onset[0] is None else onset[0] * 1e3,
                                "right": None if onset[1] is None else onset[1] * 1e3},
            "jumps": [{"side": SIDES[j.side], "y_mm": j.y * 1e3, "s_below_mm": j.s_below * 1e3,
                       "s_above_mm": j.s_above * 1e3} for j in self.jumps],
        }

    def to_csv(self, path) -> Path:
        """Write the table as CSV: y in mm and every quantity, units in the column names; leading
        ``#`` lines carry r0 and the inputs. Returns the path."""
        path = Path(path)
        names = ["y_mm", "dr_mm", "roll_rad", "z_mm"]
        cols = [self.y * 1e3, self.dr * 1e3, self.roll, self.z * 1e3]
        for q, unit, scale in WHEEL_QUANTITIES:
            for i, side in enumerate(SIDES):
                names.append(f"{q}_{side}_{unit}")
                cols.append(getattr(self, q)[i] * scale)
        summary = self.summary()
        meta = [f"railhunt contact table: wheel={summary['wheel']}, rail={summary['rail']}",
                f"r0_m={self.r0:.9g}"] + [f"{k}={v}" for k, v in (self.inputs or {}).items()]
        header = "\n".join("# " + line for line in meta) + "\n" + ",".join(names)
        np.savetxt(path, np.column_stack(cols), delimiter=",", header=header, comments="", fmt="%.10g")
        return path

    # --- analytic table ---------------------------------------------------------------------------
    @classmethod
    def cone(cls, conicity: float, r0: float = 0.46, half_gauge: float = 0.75, y_max: float = 0.012,
             step: float = 1e-4, roll_shift: bool = False) -> "ContactTable":
        """Analytic table of pure cones (conicity λ) on knife-edge rails at ±half_gauge (b), linear
        (first-order) kinematics, z = 0:

        roll_shift=False (the textbook model used for the linear stability checks):
        r = r0 ± λy, φ = λy/b, δ = atan(λ) ± φ (left +, right −).
        roll_shift=True adds the lateral shift r0·φ of the contact points that the roll causes
        (exact rigid contact to first order, Wickens): φ = λy/(b − λr0), r = r0 ± λ(y + r0·φ),
        i.e. Δr = 2λy/(1 − λr0/b), about 3 % more than 2λy for λ = 0.05.

        Contact points at y_contact = ±b, z_contact = 0; s_wheel = ∓(y + r0·φ) (where the knife edge
        meets the cone), s_rail = 0. Curvatures are nominal values for the normal stiffness only:
        wheel 0, rail 1/0.3 m.
        """
        _check_range("conicity", conicity, 0.0, 1.0, low_open=True)
        _check_range("r0", r0, 0.2, 0.8)
        _check_range("half_gauge", half_gauge, 0.3, 1.0)
        y = _grid(y_max, step)
        lam = float(conicity)
        phi = lam * y / (half_gauge - lam * r0) if roll_shift else lam * y / half_gauge
        shift = y + r0 * phi if roll_shift else y
        side = np.array([[1.0], [-1.0]])
        gamma = np.arctan(lam)
        ones = np.ones((2, y.size))
        return cls(
            y=y, r0=float(r0), roll=phi, z=np.zeros_like(y),
            r=r0 + side * lam * shift, delta=gamma + side * phi,
            y_contact=side * half_gauge * ones, z_contact=0.0 * ones,
            s_wheel=-side * shift, s_rail=0.0 * ones, curv_wheel=0.0 * ones, curv_rail=ones / 0.3,
            inputs={"model": "cone", "conicity": lam, "half_gauge_m": half_gauge, "roll_shift": roll_shift,
                    "y_max_m": y_max, "step_m": step},
        )


def _segment_spline(x: np.ndarray, data: np.ndarray):
    """Not-a-knot cubic spline through one segment's points (a constant for a single point)."""
    if x.size == 1:
        return PPoly(np.concatenate([np.zeros((3, 1) + data.shape[1:]), data[None]]), [x[0], x[0] + 1.0])
    return CubicSpline(x, data, axis=0)


def _segment_points(y: np.ndarray, breaks: np.ndarray, k: int) -> np.ndarray:
    """Indices of the points of segment k: breaks[k] <= y < breaks[k+1] (the last one closed)."""
    upper = (y <= breaks[k + 1]) if k == len(breaks) - 2 else (y < breaks[k + 1])
    return np.flatnonzero((y >= breaks[k]) & upper)


def _piecewise_spline(y: np.ndarray, data: np.ndarray, breaks: np.ndarray) -> PPoly:
    """One PPoly of the segments' splines of data (first axis over y), each continued to its breaks."""
    xs, cs = [], []
    for k in range(len(breaks) - 1):
        idx = _segment_points(y, breaks, k)
        x = np.unique(np.concatenate([[breaks[k]], y[idx], [breaks[k + 1]]]))
        spl = _segment_spline(y[idx], data[idx])
        a = x[:-1]
        cs.append(np.stack([spl(a, 3) / 6.0, spl(a, 2) / 2.0, spl(a, 1), spl(a)]))
        xs.append(x if k == 0 else x[1:])
    return PPoly(np.concatenate(cs, axis=1), np.concatenate(xs), extrapolate=False)


# --- parameter checks --------------------------------------------------------------------------------
def _check_range(name, value, lo, hi, low_open=False):
    ok = isinstance(value, (int, float, np.floating, np.integer)) and np.isfinite(value)
    ok = ok and (lo < value if low_open else lo <= value) and value <= hi
    if not ok:
        raise ValueError(f"{name} = {value!r}: must be in {'(' if low_open else '['}{lo}, {hi}]")


def _grid(y_max: float, step: float) -> np.ndarray:
    """Symmetric grid −y_max … y_max (m) of spacing ``step`` (m), containing 0."""
    _check_range("step", step, 0.0, 1e-3, low_open=True)
    _check_range("y_max", y_max, 0.0, 0.05, low_open=True)
    n = int(round(y_max / step))
    if n < 2 or abs(n * step - y_max) > 1e-9 * max(1.0, y_max / step):
        raise ValueError(f"y_max = {y_max!r} m must be a multiple (>= 2) of step = {step!r} m")
    return np.arange(-n, n + 1) * step


# --- quasi-elastic weights ---------------------------------------------------------------------------
def patch_weights(depth, hump, approach: float) -> np.ndarray:
    """Quasi-elastic weights of the local minima of one wheel's gap at the rigid pose.

    depth (n, K): gap g_k (m, ≥ 0; inf for none) of minima k in order along the wheel; hump
    (n, K−1): the highest gap between neighbours k and k+1 (m, ≥ both; inf where one is missing);
    approach: virtual approach δ0 (m, > 0). Returns the weights (n, K).

    With F(ℓ) = max(δ0 − ℓ, 0)^(3/2) (Hertz: load ∝ approach^(3/2)), a minimum separated from the
    others by humps ≥ δ0 gets F(g_k), the load of its own patch at the virtual approach δ0 − g_k.
    Minima joined by humps below δ0 form one penetration region, counted level by level from the
    bottom: each minimum gets F(g_k) − F(h) up to the lowest hump h next to it, where it merges
    with its neighbour; the merged region collects F(h) − F(h') up to its next hump h' (or δ0),
    shared by its minima in proportion to what they hold; and so on. Two minima under one hump h
    thus weigh F(g_1) + F(g_2) − F(h) together: one patch's load when h sinks to the higher
    minimum, two patches' when h reaches δ0. A minimum born at an inflection point (its hump at
    its own gap) starts from zero weight instead of taking F(g_k) at once, which keeps the weights
    continuous in y; the plain F(g_k) jumps where a minimum with g_k < δ0 appears or vanishes
    (S1002's tread minima do, 5–25 µm below their humps)."""
    F = lambda level: np.maximum(approach - level, 0.0) ** 1.5   # noqa: E731
    n, K = depth.shape
    weight = np.zeros((n, K))
    level = np.minimum(depth, approach)          # gap level up to which each region is counted
    region = np.tile(np.arange(K), (n, 1))       # region label of each minimum: its leftmost one

    def lift(label, to):
        """Raise region ``label`` (n,) of every row to gap level ``to`` (n,), sharing the increment."""
        member = region == label[:, None]
        start = np.where(member.any(axis=1), np.max(np.where(member, level, -np.inf), axis=1), to)
        total = np.sum(weight, axis=1, where=member)
        share = np.where(total[:, None] > 0, weight / np.where(total > 0, total, 1.0)[:, None],
                         1.0 / np.maximum(np.sum(member, axis=1), 1)[:, None])
        weight[...] += np.where(member, (F(start) - F(to))[:, None] * share, 0.0)
        level[...] = np.where(member, to[:, None], level)

    rows = np.arange(n)
    for j in np.argsort(hump, axis=1).T:         # humps from the lowest up: merge neighbours
        to = np.minimum(hump[rows, j], approach)
        left, right = region[rows, j], region[rows, j + 1]
        lift(left, to)
        lift(right, to)
        region[...] = np.where(region == right[:, None], left[:, None], region)
    for label in range(K):                       # every remaining region up to δ0
        lift(np.full(n, label), np.full(n, float(approach)))
    return weight


def hat_weights(f, length) -> np.ndarray:
    """∫ max(f, 0)·φ_j ds for every node j of piecewise-linear functions f (cases × nodes, nodal
    values, any unit) on segments of the given lengths (cases × nodes − 1, m): exact for the
    interpolant, φ_j being node j's hat function; continuous in f. Shape of f."""
    f0, f1 = f[:, :-1], f[:, 1:]
    cross = (f0 > 0) != (f1 > 0)
    t = np.divide(f0, f0 - f1, out=np.zeros_like(f0), where=cross)   # f = 0 there (segment fraction)
    ta = np.where(f0 > 0, 0.0, np.where(cross, t, 1.0))               # f > 0 on [ta, tb]
    tb = np.where(f1 > 0, 1.0, np.where(cross, t, 0.0))
    ell = np.maximum(tb - ta, 0.0) * length
    fa, fb = np.maximum(f0 + (f1 - f0) * ta, 0.0), np.maximum(f0 + (f1 - f0) * tb, 0.0)
    # ∫ f·g of two linear functions on a segment: ℓ·(2 fa ga + fa gb + fb ga + 2 fb gb)/6
    w = np.zeros_like(f)
    w[:, :-1] += ell * (fa * (3 - 2 * ta - tb) + fb * (3 - ta - 2 * tb)) / 6   # g = 1 − t
    w[:, 1:] += ell * (fa * (2 * ta + tb) + fb * (ta + 2 * tb)) / 6            # g = t
    return w


def _lowest(case: np.ndarray, g: np.ndarray, n: int) -> np.ndarray:
    """Index of the lowest g of each of the n cases (case sorted, every case present)."""
    best = np.lexsort((g, case))
    return best[np.searchsorted(case[best], np.arange(n))]


# --- the rigid contact solver ------------------------------------------------------------------------
class _LeftContact:
    """Minimum vertical gap between the left wheel and rail for wheelset shift y and roll φ at
    centre height 0 (arrays over cases), in the raw frame: rail top at z = 0. The right side of the
    symmetric track is the same problem at (−y, −φ). rail: the rail as placed (rotated by
    ``rail_angle``, rad, from its own profile frame)."""

    def __init__(self, wheel: Profile, rail: Profile, wheel_y: float, wheel_radius: float,
                 rail_y: float, rail_top: float, rail_angle: float = 0.0):
        self.wheel, self.rail = wheel, rail
        self.wheel_y, self.rail_y, self.rail_top, self.rail_angle = wheel_y, rail_y, rail_top, rail_angle
        lo, hi = wheel.y_range
        self.u = np.linspace(lo, hi, int(np.ceil((hi - lo) / _WHEEL_STEP)) + 1)
        self.h = self.u[1] - self.u[0]
        self.wz = wheel.spline(self.u)
        self.ds = np.hypot(np.diff(self.u), np.diff(self.wz))   # arc length between wheel samples
        lo, hi = rail.y_range
        v = np.linspace(lo, hi, int(np.ceil((hi - lo) / _RAIL_STEP)) + 1)
        self.rail_track_y = rail_y + v
        self.rail_track_z = rail.spline(v) - rail_top
        width = v[-1] - v[0] + 2 * _WINDOW_MARGIN
        self.window = min(self.u.size, int(np.ceil(width / self.h)) + 1)
        self.set_radius(wheel_radius)

    def set_radius(self, wheel_radius: float):
        self.wheel_radius = wheel_radius
        self.py = self.wheel_y + self.u
        self.pz = -wheel_radius + self.wz

    def _sampled(self, y, phi):
        """The wheel samples that can lie over the rail (cases × window) for shifts y and rolls φ
        (arrays over cases): their indices into self.u, track-frame positions qy, qz (m, centre
        height 0) and vertical gaps to the rail (m; inf where not over the rail)."""
        c, s = np.cos(phi), np.sin(phi)
        # only the wheel samples that can lie over the rail: qy ≈ y + wheel_y + u + φ·radius
        first = np.searchsorted(self.u, self.rail_track_y[0] - y - self.wheel_y - phi * self.wheel_radius
                                - _WINDOW_MARGIN)
        idx = np.clip(first, 0, self.u.size - self.window)[:, None] + np.arange(self.window)
        py, pz = self.py[idx], self.pz[idx]
        qy = y[:, None] + c[:, None] * py - s[:, None] * pz
        qz = s[:, None] * py + c[:, None] * pz
        gap = qz - np.interp(qy, self.rail_track_y, self.rail_track_z, left=-np.inf, right=-np.inf)
        return idx, qy, qz, gap

    def _candidates(self, y, phi, within=None):
        """Local minima of the gap along the wheel, refined: the _CANDIDATES lowest discrete minima
        of each case (and its global minimum, so that every case has one), plus, if ``within`` (m)
        is given, all whose sampled gap is within that of the case's lowest sample. Returns the
        sampled gaps (cases × window), and per minimum: case, window column and a dict of g, u, v,
        qy, qz, rail_slope (see solve) and edge (on the wheel's edge or not over the rail)."""
        y, phi = np.asarray(y, float), np.asarray(phi, float)
        c, s = np.cos(phi), np.sin(phi)
        idx, _, _, gap = self._sampled(y, phi)
        local = np.isfinite(gap)
        local[:, 1:] &= gap[:, 1:] <= gap[:, :-1]
        local[:, :-1] &= gap[:, :-1] <= gap[:, 1:]
        local[np.arange(y.size), np.argmin(gap, axis=1)] = True
        case, i = np.nonzero(local)
        order = np.lexsort((gap[case, i], case))
        case, i = case[order], i[order]
        lowest = np.searchsorted(case, case)            # position of each case's lowest sample
        keep = np.arange(case.size) - lowest < _CANDIDATES
        if within is not None:
            keep |= gap[case, i] <= gap[case, i][lowest] + within
        case, col = case[keep], i[keep]
        over_rail = np.isfinite(gap[case, col])
        i = idx[case, col]
        refined = self._refine(y[case], c[case], s[case], self.u[i])
        refined["g"] = np.where(over_rail, refined["g"], np.inf)   # no wheel point over the rail
        refined["edge"] = (i == 0) | (i == self.u.size - 1) | ~over_rail
        return gap, case, col, refined

    def solve(self, y, phi) -> dict:
        """Refined minimum gap g (m) and the contact point: u (wheel profile), v (rail profile,
        rotated frame), track-frame point (qy, qz) at centre height 0, rail slope in the track
        frame, and whether the discrete minimum sat on the wheel's edge. Near a two-point contact
        the choice between the candidates rests on refined gaps, not on the sampling."""
        _, case, _, cand = self._candidates(y, phi)
        best = _lowest(case, cand["g"], np.size(y))
        return {q: v[best] for q, v in cand.items()}

    def quantities(self, d, slope=None) -> dict:
        """Per-wheel quantities of contact points d (solve's fields): r, delta, s_wheel, s_rail,
        curv_wheel, curv_rail (ContactTable units) and the track-frame point qy, qz (m, centre
        height 0). slope: the contact surface's slope dz/dy in the track frame giving delta
        (default: the rail's, d["rail_slope"])."""
        u, v = d["u"], d["v"]
        c, s = np.cos(self.rail_angle), np.sin(self.rail_angle)
        return {
            "r": self.wheel_radius - self.wheel.spline(u),
            "delta": np.arctan(d["rail_slope"] if slope is None else slope),
            "s_wheel": u,
            "s_rail": c * v + s * self.rail.spline(v),   # back to the rail profile's own frame
            "curv_wheel": self.wheel.curvature(np.clip(u, *self.wheel.y_range)),
            "curv_rail": self.rail.curvature(np.clip(v, *self.rail.y_range)),
            "qy": d["qy"], "qz": d["qz"],
        }

    def contact(self, y, phi, approach: float | None = None, blend: str = "minima") -> dict:
        """The rigid contact (solve: g, u, v, edge) and the per-wheel quantities (see quantities)
        at shifts y and rolls φ: of the rigid contact point for approach=None, else the
        quasi-elastic means with the virtual approach δ0 = approach (m): over the interpenetration
        region for blend="region" (see region), over all local minima of the gap for "minima",
        weighted by patch_weights. Minima means are taken as offsets from the rigid contact's
        values, so that a lone minimum reproduces them exactly; δ is the direction of the summed
        normal forces, atan2(Σ w sin δ, Σ w cos δ). edge is set if any weighted minimum sits on an
        edge (region: see there; also off_rail)."""
        if approach is None:
            d = self.solve(y, phi)
            return d | self.quantities(d)
        if blend == "region":
            d, mean = self.solve(y, phi), self.region(y, phi, approach)
            return d | mean | {"edge": d["edge"] | mean["edge"]}
        gap, case, col, cand = self._candidates(y, phi, approach)
        n = np.size(y)
        order = np.lexsort((col, case))                 # along the wheel within each case
        case, col = case[order], col[order]
        cand = {q: v[order] for q, v in cand.items()}
        best = _lowest(case, cand["g"], n)
        g0 = cand["g"][best]
        # highest sampled gap from each minimum to the next one (same case: consecutive entries)
        hump = np.maximum.reduceat(gap.ravel(), case * gap.shape[1] + col)
        pair = np.flatnonzero(case[1:] == case[:-1])
        slot = np.arange(case.size) - np.searchsorted(case, case)
        depth = np.full((n, slot.max(initial=0) + 1), np.inf)
        depth[case, slot] = cand["g"] - g0[case]
        humps = np.full((n, depth.shape[1] - 1), np.inf)     # at least as high as either neighbour
        humps[case[pair], slot[pair]] = (np.maximum(hump[pair], np.maximum(cand["g"][pair], cand["g"][pair + 1]))
                                         - g0[case[pair]])
        w = patch_weights(depth, humps, approach)[case, slot]
        out = {q: cand[q][best] for q in ("g", "u", "v", "edge")}
        out["edge"] = out["edge"] | (np.bincount(case, w * cand["edge"], n) > 0)
        total = np.bincount(case, w, n)
        q = self.quantities(cand)
        for name, values in q.items():
            rigid = values[best]
            if name == "delta":
                turn = values - rigid[case]
                out[name] = rigid + np.arctan2(np.bincount(case, w * np.sin(turn), n),
                                               np.bincount(case, w * np.cos(turn), n))
            else:
                out[name] = rigid + np.bincount(case, w * (values - rigid[case]), n) / total
        return out

    def region(self, y, phi, approach: float) -> dict:
        """Means of the per-wheel quantities (see quantities) over the interpenetration region at
        shifts y and rolls φ (arrays over cases) with the wheelset lowered by δ0 = approach (m):
        the wheel points whose gap g lies less than δ0 above the lowest sampled one, weighted with
        the strip load (δ0 − g)·ds (ds: wheel-profile arc length). The positive part of the
        piecewise-linear interpolant of δ0 − g between the wheel samples is integrated exactly
        against each sample's hat function (hat_weights), so the weights are continuous in y and
        vanish at the region's edge. Each point's δ is that of the mean of the wheel's and the
        rail's slope there (the deformed contact surface of equal materials lies midway); the mean
        δ is the direction of the summed normal forces. edge / off_rail: the region reaches the end
        of the wheel profile / of the rail."""
        y, phi = np.asarray(y, float), np.asarray(phi, float)
        idx, qy, qz, gap = self._sampled(y, phi)
        over = np.isfinite(gap)
        penetration = approach - (gap - np.min(gap, axis=1, keepdims=True))   # δ0 − g (m)
        inside = over & (penetration > 0)
        w = hat_weights(np.where(over, penetration, -approach), self.ds[idx[:, :-1]])
        case, col = np.nonzero(w > 0)
        w, u, c, s = w[case, col], self.u[idx[case, col]], np.cos(phi[case]), np.sin(phi[case])
        qy, qz = qy[case, col], qz[case, col]
        v = qy - self.rail_y
        rail_slope, z1 = self.rail.spline(v, 1), self.wheel.spline(u, 1)
        wheel_slope = (s + c * z1) / (c - s * z1)     # of the rolled wheel in the track frame
        q = self.quantities({"u": u, "v": v, "qy": qy, "qz": qz, "rail_slope": rail_slope},
                            slope=0.5 * (wheel_slope + rail_slope))
        n = y.size
        total = np.bincount(case, w, n)
        out = {name: np.bincount(case, w * values, n) / total for name, values in q.items() if name != "delta"}
        out["delta"] = np.arctan2(np.bincount(case, w * np.sin(q["delta"]), n),
                                  np.bincount(case, w * np.cos(q["delta"]), n))
        out["edge"] = inside[:, 0] | inside[:, -1]    # the window ends there only at the wheel's ends
        out["off_rail"] = np.any((inside[:, 1:] & ~over[:, :-1]) | (inside[:, :-1] & ~over[:, 1:]), axis=1)
        return out

    def _refine(self, y, c, s, u0) -> dict:
        """Newton steps on the stationarity of the gap along the wheel, within ±h of u0."""
        w, r = self.wheel.spline, self.rail.spline
        u = u0.copy()
        for _ in range(_NEWTON_STEPS):
            z0, z1, z2 = w(u), w(u, 1), w(u, 2)
            v = y + c * (self.wheel_y + u) - s * (-self.wheel_radius + z0) - self.rail_y
            qy1, qy2, qz1, qz2 = c - s * z1, -s * z2, s + c * z1, c * z2
            r1, r2 = r(v, 1), r(v, 2)
            g1 = qz1 - r1 * qy1
            g2 = qz2 - r2 * qy1**2 - r1 * qy2
            newton = np.where(g2 > 0, -g1 / np.where(g2 > 0, g2, 1.0), 0.0)
            u = np.clip(u + newton, u0 - self.h, u0 + self.h)
        z0 = w(u)
        qy = y + c * (self.wheel_y + u) - s * (-self.wheel_radius + z0)
        qz = s * (self.wheel_y + u) + c * (-self.wheel_radius + z0)
        v = qy - self.rail_y
        return {"g": qz - (r(v) - self.rail_top), "u": u, "v": v, "qy": qy, "qz": qz, "rail_slope": r(v, 1)}

    def mismatch(self, phi, y):
        """Left minus right minimum gap (m) at roll φ: zero at the rigid contact; increasing in φ
        (NaN where neither wheel is over its rail)."""
        with np.errstate(invalid="ignore"):
            return self.solve(y, phi)["g"] - self.solve(-y, -phi)["g"]

    def roll(self, y, lo=None, hi=None) -> np.ndarray:
        """Rigid-contact roll φ (rad) for shifts y (m); lo, hi: a bracket to try first. Where a
        bracket does not hold, ±_PHI_START is tried and doubled up to ±_PHI_MAX."""
        y = np.asarray(y, float)
        half = np.full(y.shape, _PHI_START)
        lo = -half if lo is None else np.asarray(lo, float)
        hi = half.copy() if hi is None else np.asarray(hi, float)
        while True:
            bad = ~((self.mismatch(lo, y) < 0) & (self.mismatch(hi, y) > 0))
            if not np.any(bad):
                break
            if np.any(bad & (half > _PHI_MAX)):
                k = np.flatnonzero(bad & (half > _PHI_MAX))[0]
                raise ValueError(f"no wheelset roll within ±{_PHI_MAX} rad puts both wheels on their rails "
                                 f"at y = {y[k] * 1e3:.3f} mm: check the profiles, gauge and back-to-back")
            lo, hi = np.where(bad, -np.minimum(half, _PHI_MAX), lo), np.where(bad, np.minimum(half, _PHI_MAX), hi)
            half = np.where(bad, 2 * half, half)
        res = elementwise.find_root(self.mismatch, (lo, hi), args=(y,),
                                    tolerances={"xatol": 1e-12, "xrtol": 0.0, "fatol": 1e-15, "frtol": 0.0})
        if not np.all(res.success):
            k = np.flatnonzero(~res.success)[0]
            raise RuntimeError(f"rigid contact: roll search did not converge at y = {y[k] * 1e3:.3f} mm "
                               f"(residual {res.f_x[k]:.3g} m)")
        return res.x


def contact_table(wheel=None, rail=None, *, rail_inclination: float | None = 1 / 40,
                  gauge: float = 1.435, gauge_depth: float = 0.014, back_to_back: float = 1.360,
                  r0: float | None = None, taping_offset: float = 0.070, taping_radius: float = 0.46,
                  y_max: float = 0.012, step: float = 1e-4, jump_threshold: float = 1e-3,
                  approach: float | None = None, blend: str = "minima") -> ContactTable:
    """Contact table of a wheelset with ``wheel`` profiles on ``rail`` profiles: rigid one-point
    contact, or quasi-elastic with ``approach``.

    wheel, rail: Profiles, profile files or None for the shipped S1002 / UIC60 (profiles.load).

    rail_inclination: inclination of the rail in the track as a slope (1/40, 1/20, 0 = upright);
    the rail profile is rotated by atan(rail_inclination) − atan(rail.inclination), so an already
    inclined profile (the shipped UIC60, inclination 1/40) is not rotated again; None = use the
    profile as it is. gauge: track gauge (m) between the gauge points ``gauge_depth`` (m) below the
    rail tops; back_to_back: distance between the wheels' inner faces (m); taping_offset: inner face
    to taping line (wheel profile origin), m; r0: rolling radius of the centred wheelset's rigid
    contact (m) — the wheel is placed so that it comes out exactly; if None the wheel radius at the
    taping line is ``taping_radius`` (m). y_max, step: the y grid −y_max … y_max (m; step ≤ 1 mm,
    y_max a multiple of it). jump_threshold: a contact point moving more than this (m, along the
    wheel profile) between neighbouring grid points is examined for a jump.

    approach: None for the rigid table, or the virtual approach δ0 (m) of a quasi-elastic table:
    same fields, pose (roll, z: the rigid ones) and conventions, but each wheel's r, delta,
    y_contact, z_contact, s_wheel, s_rail, curv_wheel and curv_rail are load-weighted means chosen
    by ``blend``. s_wheel, s_rail are then mean positions, not one profile point (r ≠ radius −
    z_w(s_wheel) inside a blend); table.r0 is the mean rolling radius of the centred wheelset,
    z_contact refers to its rigid contact point.

    blend="minima" (default; δ0 in (0, 1e-3], 5e-5 … 2e-4 for wheel loads of 50–70 kN; Arnold &
    Netter 1998, SIMPACK's equivalent elastic contact): means over all local minima of the gap at
    the rigid pose, weighted by patch_weights (≈ the Hertz load of each patch at the approach
    δ0 − g_k; δ: direction of the summed normal forces). Where the
    other minima lie more than δ0 above the contact the table equals the rigid one exactly; around
    a rigid jump both contacts share the load and the table is continuous (kinks at the rigid jump,
    a segment break of the splines). A rigid jump whose blend is narrower than one grid step (the
    contact point s_wheel moves by more than half the rigid jump between y ∓ step/2) is still
    listed in ``jumps``. The curvatures are weighted like the rest, so the element's Hertz constant
    is about the mean of the patches' rather than their sum: that sum could only be encoded by
    relative curvatures B → 0 (doubling C_H on the S1002 tread needs B ≈ 0.04 instead of 0.3/m, a
    50 mm instead of 20 mm wide ellipse at 60 kN) that would wreck the Kalker coefficients, and for
    S1002's shallow tread humps (5–25 µm ≪ δ0) the two "patches" are one long penetration region
    anyway. Around S1002/UIC60 1:40's tread jump the second minimum exists for |y| ≲ 0.4 mm only,
    so the blend is that narrow (local conicity up to 0.68 around y = 0).

    blend="region" (δ0 in [1e-7, 1e-3]: the 0.1 mm wheel sampling must resolve the region): the
    wheelset at the rigid pose, lowered by δ0 along the track's z, touches the rail wherever its
    gap g < δ0; the means run over this whole interpenetration region, each wheel point weighted
    with its strip's load (δ0 − g)·ds (ds: wheel-profile arc length; _LeftContact.region). That
    is the load of Piotrowski & Kik's semi-elliptic strips (half-length a = √(2r(δ0 − g)), peak
    pressure ∝ a) and of a Hertz patch's ((π/2)·p0·a·(1 − y²/b²) per unit width); a weight
    ∝ √(δ0 − g) would count the peak pressure instead, and leave the means C⁰ rather than C¹
    where a new patch appears. δ: direction of the summed strip normals, each normal to the mean
    of the wheel's and the rail's slope (where the deformed surface of equal materials lies).
    Curvatures: weighted means too — the rigid ones for a single convex contact, their relative
    curvature stays positive (≈ ∫g''·(δ0 − g) ds = ∫g'² ds), and the element's Hertz constant and
    Kalker ellipse keep the local contact's size, where a curvature fitted to the region's width
    would fold the blend into the normal stiffness. Continuous in y everywhere (the weights vanish
    at the region's moving edge), with kinks where the rigid pose has them (the rigid jumps stay
    segment breaks); off the rigid table everywhere by O(δ0) (a single convex contact: the region
    is symmetric to first order, its mean (3/5)·δ0·tanδ/(1 + tan²δ) beside the rigid point).
    ``jumps`` keeps a rigid jump only where even the region's mean moves by more than half of it
    within a grid step (S1002's flange onset). δ0 is Piotrowski & Kik's virtual penetration ε·δ,
    about half the elastic approach δ (ε = 1/2 for Hertz, 0.55 in their paper): 60 kN on the
    centred S1002/UIC60 1:40 tread (δ = 58 µm, Hertz patch 19 mm wide) match δ0 ≈ 30 µm (a region
    20 mm wide), while δ0 = 1e-4 spans 27 mm of that tread.

    Results are cached in memory and on disk (wheelrail.table_cache) keyed by the profiles'
    contents, the parameters and the code.
    Raises ValueError for bad parameters or a contact outside the profiles.
    """
    wheel, rail = load(wheel, "wheel"), load(rail, "rail")
    if rail_inclination is not None:
        _check_range("rail_inclination", rail_inclination, 0.0, 0.1)
    _check_range("gauge", gauge, 0.5, 2.0)
    _check_range("gauge_depth", gauge_depth, 0.0, 0.03, low_open=True)
    _check_range("back_to_back", back_to_back, 0.4, gauge)
    _check_range("taping_offset", taping_offset, 0.0, 0.2)
    _check_range("taping_radius", taping_radius, 0.2, 0.8)
    if r0 is not None:
        _check_range("r0", r0, 0.2, 0.8)
    _check_range("jump_threshold", jump_threshold, 0.0, 0.01, low_open=True)
    if blend not in BLENDS:
        raise ValueError(f"blend = {blend!r}: must be one of {', '.join(map(repr, BLENDS))}")
    if approach is not None:
        _check_range("approach", approach, *((1e-7, 1e-3) if blend == "region" else (0.0, 1e-3)),
                     low_open=blend != "region")
    blend = None if approach is None else blend
    y = _grid(y_max, step)
    key = (wheel.key, rail.key, rail_inclination, gauge, gauge_depth, back_to_back, r0, taping_offset,
           taping_radius, y_max, step, jump_threshold, approach, blend)
    if key in _CACHE:
        _CACHE.move_to_end(key)
        return _CACHE[key]
    from . import table_cache   # (it imports this module)

    table = table_cache.load(key, wheel, rail)
    if table is not None:
        return _remember(key, table)

    angle = 0.0 if rail_inclination is None else np.arctan(rail_inclination) - np.arctan(rail.inclination)
    placed = rail.rotated(angle)
    z_top, y_gauge = rail_reference(rail, angle, gauge_depth)
    rail_y = 0.5 * gauge - y_gauge
    wheel_y = 0.5 * back_to_back + taping_offset
    solver = _LeftContact(wheel, placed, wheel_y, taping_radius, rail_y, z_top, angle)
    centred = solver.solve(np.zeros(1), np.zeros(1))
    if r0 is not None:
        solver.set_radius(r0 + float(wheel.spline(centred["u"][0])))

    # solve y >= 0 (the symmetric track gives y < 0 by mirroring); add each jump's two limits
    n = y.size // 2
    yp = y[n:]
    phi = np.concatenate([[0.0], solver.roll(yp[1:])])
    left, right = _solve_rows(solver, yp, phi, approach, blend)
    jumps, y_x, phi_x = _find_jumps(solver, yp, phi, left, right, jump_threshold)   # rigid jumps
    keep = np.min(np.abs(yp[:, None] - y_x[None, :]), axis=0) > 1e-3 * step   # else: that grid point
    yp, phi, left, right = _merge(yp, phi, left, right, y_x[keep], phi_x[keep],
                                  *_solve_rows(solver, y_x[keep], phi_x[keep], approach, blend))
    breaks = np.array([0.0, *sorted(j.y for j in jumps if j.y > 0), yp[-1]])
    for _ in range(_REFINE_ROUNDS):   # add the midpoints where the splines are not accurate enough
        extra = _inaccurate_midpoints(solver, yp, phi, left, right, breaks, step / 2**_REFINE_ROUNDS, approach,
                                      blend, 1.0 if approach is None else _QE_TOLERANCE)
        if extra is None:
            break
        yp, phi, left, right = _merge(yp, phi, left, right, *extra)
    if approach is not None:
        jumps = _unbridged(solver, jumps, step, approach, blend)
    height = -left["g"]                     # raw wheelset centre height, rail tops at 0
    z_ref = centred["qz"][0] - centred["g"][0]  # contact point of the centred wheelset

    def per_side(d, lateral_sign):
        return {q: d[q] for q in ("r", "delta", "s_wheel", "s_rail", "curv_wheel", "curv_rail")} | {
            "y_contact": lateral_sign * d["qy"], "z_contact": d["qz"] + height - z_ref}

    pl, pr = per_side(left, 1.0), per_side(right, -1.0)

    def full(pos, neg):   # y >= 0 values and their mirror for y < 0
        return np.concatenate([neg[:0:-1], pos])

    arrays = {q: np.stack([full(pl[q], pr[q]), full(pr[q], pl[q])]) for q, _, _ in WHEEL_QUANTITIES}
    arrays["y_contact"] = np.stack([full(pl["y_contact"], -pr["y_contact"]), full(pr["y_contact"], -pl["y_contact"])])
    y = full(yp, -yp)
    roll = full(phi, -phi)
    zc = height - height[0]
    table = ContactTable(
        y=y, r0=float(arrays["r"][0, y.size // 2]), roll=roll, z=full(zc, zc), jumps=tuple(jumps),
        breaks=_breaks(y, [float(b) * sign for b in breaks[1:-1] for sign in (1.0, -1.0)]),
        wheel=wheel, rail=rail,
        placement=Placement(wheel_y, solver.wheel_radius, float(angle), rail_y, float(-z_top - z_ref)),
        inputs={"rail_inclination": rail_inclination, "gauge_m": gauge, "gauge_depth_m": gauge_depth,
                "back_to_back_m": back_to_back, "r0_m": r0, "taping_offset_m": taping_offset,
                "taping_radius_m": taping_radius, "y_max_m": y_max, "step_m": step,
                "rail_rotation_rad": float(angle), "approach_m": approach, "blend": blend},
        **arrays,
    )
    table_cache.store(key, table)
    return _remember(key, table)


def _remember(key: tuple, table: ContactTable) -> ContactTable:
    _CACHE[key] = table
    if len(_CACHE) > _CACHE_SIZE:
        _CACHE.popitem(last=False)
    return table


def clear_cache() -> None:
    """Forget all cached contact tables."""
    _CACHE.clear()


def _solve_rows(solver: _LeftContact, yp, phi, approach=None, blend="minima") -> tuple[dict, dict]:
    """Left and right contact data (_LeftContact.contact) at shifts yp >= 0 and rolls phi;
    ValueError when a contact sits on the edge of a profile."""
    left, right = solver.contact(yp, phi, approach, blend), solver.contact(-yp, -phi, approach, blend)
    lo, hi = solver.rail.y_range
    for side, d in ((0, left), (1, right)):
        off_rail = (d["v"] <= lo) | (d["v"] >= hi) | d.get("off_rail", False)
        for bad, what in ((d["edge"], "wheel"), (off_rail, "rail")):
            if np.any(bad):
                k = np.flatnonzero(bad)[0]
                name = (solver.wheel if what == "wheel" else solver.rail).name
                raise ValueError(f"contact at the edge of the {what} profile {name!r} for the "
                                 f"{SIDES[side]} wheel at y = {yp[k] * 1e3:.2f} mm: reduce y_max or "
                                 f"extend the profile")
    return left, right


def _find_jumps(solver: _LeftContact, yp, phi, left, right, threshold):
    """Jumps of either wheel's rigid contact point u on y >= 0 (left, right: row data), refined
    by bisection in y, with their mirror images for y < 0 (left ↔ right); and the shifts and rolls
    (y, φ) at the two ends of each jump's final bracket, on y >= 0, to be added to the table."""
    wz = solver.wheel.spline
    found, ys, phis = [], [np.empty(0)], [np.empty(0)]
    for side, d in ((0, left), (1, right)):
        u = d["u"]
        k = np.flatnonzero(np.hypot(np.diff(u), np.diff(wz(u))) > threshold)
        if k.size == 0:
            continue
        sign = 1.0 - 2.0 * side
        ends = [[yp[j], phi[j], u[j]] for j in (k, k + 1)]   # (y, roll, u) at the bracket ends
        lo, hi = np.minimum(phi[k], phi[k + 1]), np.maximum(phi[k], phi[k + 1])
        margin = 1e-3 * (hi - lo) + 1e-12
        for _ in range(_BISECTIONS):
            m = 0.5 * (ends[0][0] + ends[1][0])
            ph = solver.roll(m, lo - margin, hi + margin)
            um = solver.solve(sign * m, sign * ph)["u"]
            below = np.abs(um - ends[0][2]) < np.abs(um - ends[1][2])
            for e, take in ((ends[0], below), (ends[1], ~below)):
                e[:] = [np.where(take, new, old) for new, old in zip((m, ph, um), e)]
        ua, ub = ends[0][2], ends[1][2]
        real = np.hypot(ub - ua, wz(ub) - wz(ua)) > 0.5 * threshold   # still apart: a discontinuity
        for i in np.flatnonzero(real):
            yj = float(0.5 * (ends[0][0][i] + ends[1][0][i]))
            found += [Jump(side, yj, float(ua[i]), float(ub[i])), Jump(1 - side, -yj, float(ub[i]), float(ua[i]))]
        ys += [e[0][real] for e in ends]
        phis += [e[1][real] for e in ends]
    return sorted(found, key=lambda j: j.y), np.concatenate(ys), np.concatenate(phis)


def _unbridged(solver: _LeftContact, jumps, step, approach, blend):
    """The rigid jumps that the quasi-elastic blend does not spread over one grid step: its contact
    point s_wheel moves by more than half the rigid jump between y ∓ step/2. Their s_below,
    s_above are the quasi-elastic s_wheel there; mirror images for y < 0."""
    pos = [j for j in jumps if j.y > 0]
    if not pos:
        return []
    yj = np.array([j.y for j in pos])
    ends = np.concatenate([yj - 0.5 * step, yj + 0.5 * step])
    left, right = _solve_rows(solver, ends, solver.roll(ends), approach, blend)
    s = np.where([j.side == 0 for j in pos] * 2, left["s_wheel"], right["s_wheel"]).reshape(2, -1)
    out = []
    for j, below, above in zip(pos, *s):
        if abs(above - below) > 0.5 * abs(j.s_above - j.s_below):
            out += [Jump(j.side, j.y, float(below), float(above)), Jump(1 - j.side, -j.y, float(above), float(below))]
    return sorted(out, key=lambda j: j.y)


def _merge(yp, phi, left, right, y_x, phi_x, lx, rx):
    """Rows (y >= 0, roll, left and right contact data) with the extra rows added, sorted by y."""
    order = np.argsort(np.concatenate([yp, y_x]), kind="stable")
    join = lambda a, b: np.concatenate([a, b])[order]   # noqa: E731
    return (join(yp, y_x), join(phi, phi_x), {q: join(left[q], lx[q]) for q in left},
            {q: join(right[q], rx[q]) for q in right})


def _checked(phi, left, right) -> np.ndarray:
    """The quantities whose interpolation is checked, scaled by their tolerances (rows)."""
    return np.vstack([phi / _TOL_ROLL, -left["g"] / _TOL_LENGTH, left["r"] / _TOL_LENGTH,
                      right["r"] / _TOL_LENGTH, left["delta"] / _TOL_ANGLE, right["delta"] / _TOL_ANGLE])


def _inaccurate_midpoints(solver, yp, phi, left, right, breaks, min_width, approach=None, blend="minima",
                          tolerance=1.0):
    """Rows (y, roll, left, right) at the midpoints of the intervals (inside one segment, wider
    than min_width) where the segment splines miss the contact (rigid, or quasi-elastic with
    ``approach`` and ``blend``) by more than ``tolerance`` times the tolerances."""
    seg = np.searchsorted(breaks[1:-1], yp, side="right")
    ok = (seg[1:] == seg[:-1]) & (np.diff(yp) > min_width)
    mid = 0.5 * (yp[1:] + yp[:-1])[ok]
    if mid.size == 0:
        return None
    spline = _piecewise_spline(yp, _checked(phi, left, right).T, breaks)
    lo, hi = np.minimum(phi[1:], phi[:-1])[ok], np.maximum(phi[1:], phi[:-1])[ok]
    margin = 0.1 * (hi - lo) + 1e-12
    phi_m = solver.roll(mid, lo - margin, hi + margin)
    lm, rm = _solve_rows(solver, mid, phi_m, approach, blend)
    bad = np.max(np.abs(spline(mid).T - _checked(phi_m, lm, rm)), axis=0) > tolerance
    if not np.any(bad):
        return None
    return mid[bad], phi_m[bad], {q: v[bad] for q, v in lm.items()}, {q: v[bad] for q, v in rm.items()}


def _breaks(y: np.ndarray, positions) -> np.ndarray:
    """Segment boundaries [y0, jumps…, yn]; jumps with no grid point between them are merged."""
    inner = []
    for p in sorted(positions):
        if inner and not np.any((y > inner[-1]) & (y < p)):
            inner[-1] = 0.5 * (inner[-1] + p)
        else:
            inner.append(p)
    return np.array([y[0], *inner, y[-1]])
