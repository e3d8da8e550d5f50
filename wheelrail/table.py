"""The contact table: the rigid or quasi-elastic contact geometry of a wheelset on a symmetric track
against its lateral shift y (wheelrail.contact.contact_table builds it; docs/contact.md), its
interpolation between the contact-point jumps, its CSV output, and the analytic cone table.

Frames (docs/conventions.md): track frame x forward, y left, z up; wheel 0 = left (+y), 1 = right.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np
from scipy.interpolate import CubicSpline, PPoly

from .profiles import Profile

__all__ = ["SIDES", "WHEEL_QUANTITIES", "STACK", "STACK_INDEX", "FLANGE_ANGLE", "Y_MAX", "STEP", "Jump", "Placement",
           "ContactTable"]

SIDES = ("left", "right")
# per-wheel quantities, arrays of shape (2, n): (name, CSV unit, CSV scale from SI)
WHEEL_QUANTITIES = (
    ("r", "mm", 1e3), ("delta", "rad", 1.0), ("y_contact", "mm", 1e3), ("z_contact", "mm", 1e3),
    ("s_wheel", "mm", 1e3), ("s_rail", "mm", 1e3), ("curv_wheel", "per_m", 1.0), ("curv_rail", "per_m", 1.0),
)
#: Order of the quantities stacked in :attr:`ContactTable.spline` (SI units).
STACK = ("roll", "z", "dr") + tuple(f"{q}_{side}" for q, _, _ in WHEEL_QUANTITIES for side in SIDES)
STACK_INDEX = {name: i for i, name in enumerate(STACK)}

FLANGE_ANGLE = np.pi / 4  # rad: a contact angle at least this steep is flange contact
#: The default grid of a table: y in [−Y_MAX, Y_MAX] (m) at STEP (m); vehicle.model.COMMON's contact_y_max
#: and contact_step default to them.
Y_MAX = 0.012
STEP = 1e-4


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
    "minima" or "region", None for rigid contact; docs/contact.md says what the per-wheel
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

    @cached_property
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
    def spline_of(self, values) -> PPoly:
        """Cubic-spline interpolant of ``values`` (shape (..., n), last axis over ``y``): one scipy
        PPoly over [y[0], y[-1]], piecewise between the jumps (each continuous segment a not-a-knot
        cubic spline through its own points, the two limits of every jump being table points), never
        across one; NaN outside the table (use :meth:`evaluate` for checked values). Output shape:
        y.shape + values.shape[:-1]."""
        values = np.asarray(values, dtype=float)
        if values.shape[-1] != self.y.size:
            raise ValueError(f"spline_of: values must have {self.y.size} entries along the last axis, "
                             f"got shape {values.shape}")
        return _piecewise_spline(self.y, np.moveaxis(values, -1, 0), self.breaks)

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
    def to_dict(self) -> dict:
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
        summary = self.to_dict()
        meta = [f"railhunt contact table: wheel={summary['wheel']}, rail={summary['rail']}",
                f"r0_m={self.r0:.9g}"] + [f"{k}={v}" for k, v in (self.inputs or {}).items()]
        header = "\n".join("# " + line for line in meta) + "\n" + ",".join(names)
        np.savetxt(path, np.column_stack(cols), delimiter=",", header=header, comments="", fmt="%.10g")
        return path

    # --- analytic table ---------------------------------------------------------------------------
    @classmethod
    def cone(cls, conicity: float, r0: float = 0.46, half_gauge: float = 0.75, y_max: float = Y_MAX,
             step: float = STEP, roll_shift: bool = False) -> "ContactTable":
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


def _breaks(y: np.ndarray, positions) -> np.ndarray:
    """Segment boundaries [y0, jumps…, yn]; jumps with no grid point between them are merged."""
    inner = []
    for p in sorted(positions):
        if inner and not np.any((y > inner[-1]) & (y < p)):
            inner[-1] = 0.5 * (inner[-1] + p)
        else:
            inner.append(p)
    return np.array([y[0], *inner, y[-1]])


# --- parameter checks (shared with contact_table) -----------------------------------------------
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
