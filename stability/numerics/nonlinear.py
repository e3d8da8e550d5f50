"""The nonlinear critical speed by Exudyn time integration: a limit cycle, a slow speed ramp down, and
the speed at which the limit cycle dies (True, VSD 51, 2013).

1. **Limit cycle.** From the curving equilibrium at ``v_start`` the leading wheelset is pushed
   laterally onto its flange (the flange-contact onset of the contact table, 5 % beyond it) and
   the vehicle runs at constant speed until the motion is a steady limit cycle: the largest
   wheelset amplitude changes by less than SETTLE_CHANGE over the last SETTLE_PERIODS hunting
   periods together (and in each of them). If it falls below ``threshold`` instead, there is no
   limit cycle at v_start; if neither happens within SETTLE_MAX_S, the motion has not settled.
2. **Ramp.** The speed falls at a constant rate (default: at most RAMP_PER_PERIOD of the speed per
   hunting period down to ``v_end``, see :func:`default_ramp`). V(t) acts everywhere the speed acts:
   ``BuiltVehicle.set_operating_point`` is called before every time step, so the creepages, the
   gyroscopic moments and the track-yaw-rate terms (``mbs.variables['V']``), the centrifugal loads
   (the mass-proportional loads) and the aerodynamic loads all see V(t). The longitudinal
   deceleration itself is not applied (the longitudinal coordinates are fixed, as in the linear
   analysis). Every hunting period is a row (:class:`Period`).
3. **The nonlinear critical speed** V_nl is where the limit cycle dies: where the largest wheelset
   amplitude (half peak-to-peak of the lateral shift over a period) falls below ``threshold``
   (default THRESHOLD, 0.1 mm), interpolated linearly in speed between the last period above and
   the first below; a ramp stops DEAD_PERIODS periods later. The ramp is run twice, at the rate r and
   at r/2, the slower one on the first one's path: from its state where it passed (1 + RESTART_MARGIN)
   × its own death speed (the cycle there is still drawn strongly to the branch, so the slower ramp
   forgets how it got there; measured on straight track, r = 4.89 km/h/s, restarted at 517 km/h
   instead of v_start 571 km/h: the deaths at r/2 and r/4 move +0.021 % each, V_nl +0.07 %; 6 %:
   +0.03 %; 3 %: −0.3 … −0.6 %; half the simulated time). When the two agree within RAMP_AGREEMENT
   (0.5 %) the slower one's speed is V_nl. When they do not, the cycle dies slowly, as it does where
   the branch of limit cycles ends in a supercritical Hopf point: it decays at a rate ∝ (V_H − V), so
   the ramp passes ΔV ∝ √r below the end before the amplitude has fallen below the threshold,
   V(r) = V* − c·√r, and V_nl is the limit V* = (√2·V(r/2) − V(r))/(√2 − 1), checked by a third ramp at r/4, whose death
   must lie within RAMP_AGREEMENT of the law's V* − c·√(r/4) (measured on straight track: V(r),
   V(r/2), V(r/4) = 467.6, 477.7, 484.7 km/h, the law predicts 484.6 from the first two, and V* =
   502.1 km/h against the linear Hopf point 502.6 km/h). A limit at or above v_start, or a third ramp
   off the law, leaves V_nl unconverged in the ramp rate: the status is ``inconclusive``. The third
   ramp starts on the first one's path at (1 + CHECK_RESTART_MARGIN) × its death speed: its death only
   tests the law, to 0.5 %, where V(r/2) enters V* 3.4-fold (V* = 3.41·V(r/2) − 2.41·V(r)); measured on
   straight track (r = 4.07, 4.76, 4.84 km/h/s from v_start 1.10, 1.15, 1.20 × the local critical
   speed), 8 % against 10 %: the deaths at r/4 +0.023, +0.018, +0.010 %, the law's check −0.06 → −0.03,
   −0.07 → −0.05, −0.06 → −0.05 %, V_nl unchanged, the third ramp's simulated time −27 %; 7 %: +0.015 %,
   6 %: +0.005 % (default start). The ramp at r/2 keeps 10 %: at 8 % its deaths move +0.026, +0.014,
   +0.024 % and V_nl +0.09, +0.05, +0.08 %.
4. **Confirmations.** From the limit-cycle state of the (slower) ramp just above 1.03·V_nl the vehicle
   runs at constant 0.97·V_nl and 1.03·V_nl for CONFIRM_PERIODS periods: the first must decay, the
   second keep its limit cycle (the verdict: the amplitude trend over the last TREND_PERIODS
   periods — falling by more than DECAY_TREND per period decays, rising by more keeps a cycle, and
   in between it is a cycle unless it is below ``threshold``); the status says when they do not.
   20 periods (measured on straight track: the trends over the last 10 of 20 are −4.9 and −0.004 %
   per period, the verdicts those of 40 periods, −7.2 % (dead at 39) and +0.003 %; from v_start 1.10
   and 1.20 × the local critical speed −4.8, −4.7 and −0.011, −0.008 %; at 10 periods the upper run's
   start transient, 1.06 → 1.04 mm, still reads up to −0.19 %, near DECAY_TREND).

Statuses (:data:`STATUSES`): ``found`` (and confirmed, when confirmations were run); ``inconclusive``
(a death speed that the rule of 3 does not accept — the ramp rate not converged — or a start cycle
within NEAR_THRESHOLD × the threshold; the speed is the slower ramp's and the message says why);
``unconfirmed``
(the ramp's cycle died at V_nl, but the confirmations do not bracket it: e.g. a cycle that lives only
in a narrow window of speed about v_start, or one that dies more slowly than the ramps saw);
``no_limit_cycle`` (the motion decays at v_start: raise it);
``not_settled`` (at v_start the motion neither settled nor decayed within SETTLE_MAX_S: raise it);
``survives_to_v_end`` (the limit cycle lives down to v_end: lower it); ``left_table`` (a wheelset's
lateral shift left the contact table — flange climb or a table too narrow; where and when are in
``left_table``); ``integration_failed`` (Exudyn's solver did not converge, also at a quarter of
the time step; the message says where).

Integrator: Exudyn's implicit trapezoidal rule (``TrapezoidalIndex2``, no numerical damping) at a
fixed step (default 2 ms: ≥ 30 steps per period up to 16 Hz; V_nl moved 0.003 % at 1 ms),
``computeInitialAccelerations = False`` (the massless damper nodes make M singular; the
accelerations of the start state are given). Each step's modified Newton iteration stops when the
residual has fallen by TOLERANCE (1e-3; Exudyn's default 1e-8 takes 5.4 iterations a step against 1.6
on a limit cycle: the cycles on the curve at 468 km/h and straight at 505 km/h move by ≤ 0.01 %, the
flange impacts by ≤ 0.07 % of their excursion, V_nl on straight track 0.009 %; benchmarks/time_step.py
measures it). Near the flange the step is FLANGE_STEP (0.25 ms; Simulation): a flange impact's lateral
excursion needs it for 1 % (0.25 ms: within 0.5 % of 0.125 ms, 2 ms: 3.8–5.7 % off), while the
attractor that a flange start settles on is the same at 2 ms within 0.05 %. The pre-step user
function records the state at the start of each step (the wheel–rail records from the compiled
kernel's last right-hand side, wheelrail.kernel). Along the ramp the EN 14363 stability quantities
are evaluated (:mod:`stability.numerics.en14363`): the sliding 100 m rms of ΣY per wheelset and of
the lateral acceleration of each bogie frame's centre, band-pass filtered at f0 ± 2 Hz (f0 the median
hunting frequency of the ramp), and Y/Q of every wheel against Nadal's limit at the table's largest
contact angle.
"""
from __future__ import annotations

import itertools
import math
import time
from dataclasses import dataclass, field, replace

import exudyn as exu
import numpy as np
from tqdm import tqdm

from vehicle.builder import BuiltVehicle
from wheelrail.kernel import LOADS

from stability.numerics import en14363, interrupts
from stability.numerics.equilibrium import KMH, continue_to, in_flange, solve_equilibrium
from stability.numerics.vehicle_limits import stability_limits

__all__ = ["NonlinearCriticalSpeed", "Period", "Confirmation", "Simulation", "nonlinear_critical_speed",
           "default_start", "default_ramp", "bifurcation_type", "run_periods", "settled_cycle", "STATUSES",
           "THRESHOLD", "STEP", "START_FACTOR", "wheelset_ahead",
           "RAMP_PER_PERIOD", "RESTART_MARGIN", "CHECK_RESTART_MARGIN", "RETRIES", "FLANGE_STEP", "FLANGE_ZONE",
           "TOLERANCE"]

STATUSES = ("found", "inconclusive", "unconfirmed", "no_limit_cycle", "not_settled", "survives_to_v_end", "left_table",
            "integration_failed")
_Y, _Y_T, _SUM_Y, _Y_OVER_Q = (LOADS.index(n) for n in ("y", "y_t", "sum_y", "y_over_q_left"))
THRESHOLD = 1e-4          # m: a limit cycle whose largest wheelset amplitude falls below this has died
NEAR_THRESHOLD = 3.0      # a starting cycle smaller than this × the threshold gets a warning
STEP = 2e-3               # s: default time step
FLANGE_STEP = 2.5e-4      # s: default time step near the flange (Simulation)
FLANGE_ZONE = 5e-4        # m: "near the flange": within this of the flange-contact onset ...
FLANGE_LOOKAHEAD = 10     # ... now, or where the lateral velocity takes it in this many steps
TOLERANCE = 1e-3          # the Newton iteration's relative tolerance of an implicit step (Exudyn's relativeTolerance)
MIN_STEP = 1e-5           # s: smallest time step
RETRIES = 2               # a run whose implicit step fails is repeated at half the step, at most this often
START_FACTOR = 1.15       # default v_start: this × the larger linear critical speed (local, describing)
END_FACTOR = 0.5          # default v_end: this × v_start
FLANGE_PUSH = 1.05        # the start disturbance: this × the flange-contact onset of the leading wheelset
SETTLE_CHANGE = 0.01      # a limit cycle is steady when its amplitude changes by less than this per period ...
SETTLE_PERIODS = 3        # ... over this many successive periods
SETTLE_MAX_S = 30.0       # s: simulated time allowed to reach a steady limit cycle
RAMP_PER_PERIOD = 0.005   # the default ramp lowers the speed by at most this fraction per hunting period
DEAD_PERIODS = 3          # periods below threshold that end a ramp or a confirmation
RAMP_AGREEMENT = 0.005    # the ramps at rate r and r/2 agree when their death speeds differ by at most this
RESTART_MARGIN = 0.10     # the ramp at r/2 starts on the first one's path this far above its death speed ...
CHECK_RESTART_MARGIN = 0.08  # ... and the check at r/4 (whose death only tests the law) this far
TREND_PERIODS = 10        # a confirmation's verdict is the amplitude trend over its last this many periods ...
DECAY_TREND = 0.002       # ... "decays" when it falls by more than this per period (or below the threshold)
CONFIRM_FACTORS = (0.97, 1.03)
SUBCRITICAL_MARGIN = 0.01  # V_nl this far below the local linear critical speed makes the bifurcation subcritical
CONFIRM_PERIODS = 20
MAX_PERIOD_S = 1.0        # s: a "period" is closed after this long without a crossing (a dying motion)
MIN_FREQUENCY_HZ = 1.0 / MAX_PERIOD_S
MIN_PERIOD_S = 1.0 / 40.0  # s: crossings sooner than this (or half the last period) are ripples, not periods


@dataclass
class Period:
    """One hunting period of a run: start and end time (s), mean speed (m/s), frequency (Hz), the
    amplitude of every wheelset (half peak-to-peak of its lateral shift, m), which wheelsets reached
    flange contact, the largest Y/Q of every wheel (left, right per wheelset; Y the lateral force
    of the rail pushing the wheel outwards, Q its vertical load), and the state at its end
    (ODE2 coordinates, velocities, accelerations) from which a run can be restarted."""

    t0: float
    t1: float
    speed: float
    frequency_hz: float
    amplitudes: np.ndarray
    flange: list[bool]
    y_over_q: np.ndarray
    state: tuple = field(repr=False, default=None)
    speed_drop: float = 0.0                                           # m/s: the speed at its start minus at its end
    sum_y_rms: list[float | None] = field(default_factory=list)      # N, EN 14363 ΣY rms at the period's end
    frame_acc_rms: list[float | None] = field(default_factory=list)  # m/s², EN 14363 ÿ+ rms at the period's end

    @property
    def amplitude(self) -> float:
        return float(np.max(self.amplitudes))


@dataclass
class Confirmation:
    """A constant-speed run from a limit-cycle state: speed (m/s), the speed of the state it started
    from, the largest wheelset amplitude of its first and last period (m) and the verdict."""

    speed: float
    start_speed: float
    first_amplitude: float
    final_amplitude: float
    verdict: str

    def to_dict(self) -> dict:
        return {"speed_kmh": self.speed * KMH, "start": f"limit cycle of the ramp at {self.start_speed * KMH:.1f} km/h",
                "first_amplitude_mm": self.first_amplitude * 1e3, "final_amplitude_mm": self.final_amplitude * 1e3,
                "verdict": self.verdict}


@dataclass
class NonlinearCriticalSpeed:
    """Result of :func:`nonlinear_critical_speed` (speeds m/s, amplitudes m). ``settle``: the periods
    at v_start; ``ramp``: the periods of the slowest ramp's path from v_start (the first ramp's down to
    where the slowest started on it, then its own; ``ramp_rate`` its own rate); ``limits``: the EN
    14363 limits (ΣY in N, ÿ+ in m/s², Nadal's Y/Q) along that path."""

    status: str
    speed: float | None
    v_start: float
    v_end: float
    ramp_rate: float
    time_step: float
    threshold: float
    settle: list[Period]
    ramp: list[Period]
    confirmations: list[Confirmation]
    limits: dict
    message: str
    elapsed_s: float
    simulated_s: float
    left_table: dict | None = None
    warnings: list[str] = field(default_factory=list)
    ramps: list[dict] = field(default_factory=list)   # {"ramp_kmh_per_s", "death_kmh"} of every ramp run
    estimate: str | None = None                       # how ``speed`` was obtained from the ramps

    def to_dict(self) -> dict:
        return {
            "status": self.status, "message": self.message,
            "nonlinear_critical_speed_kmh": None if self.speed is None else self.speed * KMH,
            "v_start_kmh": self.v_start * KMH, "v_end_kmh": self.v_end * KMH,
            "ramp_kmh_per_s": self.ramp_rate * KMH, "time_step_s": self.time_step,
            "threshold_mm": self.threshold * 1e3,
            "start_amplitude_mm": self.settle[-1].amplitude * 1e3 if self.settle else None,
            "start_frequency_hz": self.settle[-1].frequency_hz if self.settle else None,
            "max_speed_drop_per_period_pct": max_drop_per_period_pct(self.ramp, self.threshold),
            "ramps": self.ramps, "estimate": self.estimate,
            "confirmations": [c.to_dict() for c in self.confirmations],
            "limits": self.limits, "left_table": self.left_table, "warnings": self.warnings,
            "periods": len(self.ramp), "elapsed_s": self.elapsed_s, "simulated_s": self.simulated_s,
        }

    def rows(self) -> list[dict]:
        """The ramp as CSV rows, one per period (km/h, Hz, mm, kN, m/s²)."""
        out = []
        for p in self.ramp:
            row = {"t0_s": p.t0, "t1_s": p.t1, "speed_kmh": p.speed * KMH, "frequency_hz": p.frequency_hz,
                   "amplitude_mm": p.amplitude * 1e3}
            for k, a in enumerate(p.amplitudes):
                row[f"wheelset{k + 1}_amplitude_mm"] = a * 1e3
                row[f"wheelset{k + 1}_flange"] = p.flange[k]
                row[f"wheelset{k + 1}_max_y_over_q"] = float(np.max(p.y_over_q[k]))
                row[f"wheelset{k + 1}_sum_y_rms_kN"] = None if p.sum_y_rms[k] is None else p.sum_y_rms[k] / 1e3
            for k, a in enumerate(p.frame_acc_rms):
                row[f"frame{k + 1}_acc_rms_ms2"] = a
            out.append(row)
        return out

    def ramp_curve(self) -> tuple[list[float], list[float]]:
        """(speeds in km/h, largest wheelset amplitudes in mm) of the ramp's periods, from the limit cycle
        at v_start on."""
        periods = self.settle[-1:] + self.ramp
        return [p.speed * KMH for p in periods], [p.amplitude * 1e3 for p in periods]

    def plot(self, ax=None, *, curves=None, linear=None):
        """Bifurcation diagram of the ramp (largest wheelset amplitude against speed, from the limit
        cycle at v_start on), with V_nl and the threshold; ``curves`` and ``linear`` as
        stability.plots.plot_bifurcation takes them (km/h, mm). Returns the axes."""
        from stability.plots import plot_bifurcation

        ramps = {"ramp": self.ramp_curve()} if self.ramp or self.settle else {}
        nonlinear = {"": self.speed * KMH} if self.speed is not None else None
        return plot_bifurcation(ramps, ax=ax, curves=curves, linear=linear, nonlinear=nonlinear,
                                threshold_mm=self.threshold * 1e3)[1]


def bifurcation_type(v_nl_kmh: float | None, local_kmh: float | None) -> str | None:
    """'subcritical' when the limit cycle lives down to more than SUBCRITICAL_MARGIN below the local
    linear critical speed (the exact linearization of the model integrated), 'supercritical'
    otherwise; None without both speeds (km/h)."""
    if v_nl_kmh is None or local_kmh is None:
        return None
    return "subcritical" if v_nl_kmh < (1 - SUBCRITICAL_MARGIN) * local_kmh else "supercritical"


def max_drop_per_period_pct(periods: list[Period], threshold: float) -> float | None:
    """The largest speed drop over one hunting period (%) of a ramp while its cycle lived."""
    live = [p for p in periods if p.amplitude >= threshold]
    return max(100 * p.speed_drop / p.speed for p in live) if live else None


def default_start(critical_kmh, limits_kmh) -> tuple[float, list[str]]:
    """Default v_start (km/h): START_FACTOR × the largest of the linear critical speeds given (None
    entries skipped), kept 2.5 km/h below the lowest equilibrium limit given; with the notes to
    report. ValueError naming --v-start when no critical speed is given."""
    speeds = [v for v in critical_kmh if v is not None]
    if not speeds:
        raise ValueError("--v-start: needed, since no linear critical speed was found in the scan")
    v, notes = START_FACTOR * max(speeds), []
    limits = [v for v in limits_kmh if v is not None]
    if limits and v > min(limits) - 2.5:
        notes.append(f"v_start {v:.1f} km/h lies above the equilibrium limit {min(limits):.1f} km/h: started at "
                     f"{min(limits) - 2.5:.1f} km/h instead")
        v = min(limits) - 2.5
    return v, notes


def default_ramp(v_start: float, v_end: float, frequency_hz: float) -> float:
    """Ramp rate (m/s²) that lowers the speed by at most RAMP_PER_PERIOD per hunting period all the way
    to v_end, with the hunting frequency taken proportional to the speed (kinematic hunting):
    RAMP_PER_PERIOD · f(v_start) · v_end² / v_start."""
    return RAMP_PER_PERIOD * frequency_hz * v_end**2 / v_start


def wheelset_ahead(built: BuiltVehicle) -> np.ndarray:
    """x_k − x_rear (m) of each wheelset (built.wheel_rail order), from the spec positions: how far
    ahead of the rearmost one it meets the track."""
    x = np.array([built.spec.body(n).position[0] for n in built.wheel_rail], dtype=float)
    return x - x.min()


class Simulation:
    """Exudyn's dynamic solver on a built vehicle at lateral air velocity U_y (m/s) and time step
    ``step`` (s), one run at a time (:meth:`run`); ``bar`` a tqdm bar advanced by simulated time.
    ``time`` is the simulated time of all runs (s; each run adds its own up to its last sample's step);
    ``left_table`` says where and when a wheelset left
    the contact table, if one did.

    ``track``: a vehicle.irregularity.Irregularity, or None for perfect track. With one, every step
    moves the rails under each wheelset (WheelRailElement.rail) to the irregularity at its distance
    ``distance`` + ``ahead[k]``: ``distance`` (m) is the rearmost wheelset's from the track's start (0
    at the first run, advanced by the trapezoidal rule in V(t)), ``ahead[k]`` = x_k − x_rear (m, the
    spec positions), so the rear wheelsets meet the same track later. The rails are set for the time
    at the end of each step, where the implicit step evaluates the forces; after a run they are back
    on perfect track.

    ``flange_step`` (s, dividing ``step``; None: off): while a wheelset's lateral shift relative to
    the rails lies within FLANGE_ZONE of its flange-contact onset, or its lateral velocity takes it
    there within FLANGE_LOOKAHEAD steps, the solver takes this smaller step (a flange impact needs it:
    benchmarks/time_step.py); the run switches between the two only at multiples of ``step``, and
    ``watch`` still sees one sample per ``step``."""

    def __init__(self, built: BuiltVehicle, U_y: float, step: float, bar, track=None, tolerance: float = TOLERANCE,
                 flange_step: float | None = FLANGE_STEP):
        self.built, self.mbs, self.U_y, self.step, self.bar = built, built.mbs, U_y, step, bar
        built.wheel_rail_set.fast = True      # thousands of right-hand sides: the compiled kernel
        self.tolerance = tolerance
        if flange_step is not None and flange_step < step and abs(step / flange_step - round(step / flange_step)) > 1e-9:
            raise ValueError(f"flange_step = {flange_step:g} s: must divide the time step {step:g} s")
        self.flange_step = flange_step
        self._adaptive = flange_step is not None and flange_step < step    # the run switches steps near the flange
        self.wheelsets = list(built.wheel_rail)
        self.elements = [built.wheel_rail[n] for n in self.wheelsets]
        self.track, self.ahead, self.distance = track, wheelset_ahead(built), 0.0
        self.half_gauge = built.spec.contact.half_gauge
        self.index = [built.mbs.GetNodeODE2Index(built.nodes[n]) for n in self.wheelsets]
        frames = [n for n in built.nodes if built.spec.body(n).kind == "frame"]
        self.frames = [(built.mbs.GetNodeODE2Index(built.nodes[n]), math.cos(built.headings[n]),
                        math.sin(built.headings[n])) for n in frames]
        self.onset = self.elements[0].table.flange_onset
        left, right = self.onset      # _near_flange's bounds (±inf on a side without a flange)
        self._zone = (math.inf if left is None else left - FLANGE_ZONE,
                      -math.inf if right is None else right + FLANGE_ZONE)
        self._lookahead = FLANGE_LOOKAHEAD * step
        # the wheelset nodes' ODE2 coordinates (in wheel_rail_set's order) and their tables' y ranges
        self._columns = np.concatenate([np.arange(i, i + 6) for i in self.index])
        self._y_range = tuple(np.array([e.y_range[k] for e in self.elements]) for k in (0, 1))
        self.time = 0.0          # s, simulated so far (all phases)
        self.left_table = None

    def state(self, configuration=exu.ConfigurationType.Initial):
        sd = self.mbs.systemData
        return (np.array(sd.GetODE2Coordinates(configuration)), np.array(sd.GetODE2Coordinates_t(configuration)),
                np.array(sd.GetODE2Coordinates_tt(configuration)))

    def lateral(self, q) -> list[float]:
        return [e.lateral_shift(q[i:i + 6]) for e, i in zip(self.elements, self.index)]

    def run(self, state, speed_of, duration: float, watch) -> bool:
        """Integrate from ``state`` (q, v, a) for up to ``duration`` s with the speed ``speed_of(t)``
        (m/s, t from the start of this run); ``watch(sample, state)`` gets the sample (dict) and a
        function ``state()`` of the state (q, q_t, q_tt arrays) at every ``step`` and returns False to
        stop. Near the flange the run takes ``flange_step`` (the class doc). Returns False when the
        solver failed (self.error says why).

        The system's initial configuration (q, q̇, q̈) is restored when the run ends, however it ends:
        it holds the equilibrium that ``BuiltVehicle.solved_at`` names (stability.numerics.equilibrium),
        which a run from another state must not overwrite. The operating point stays at the speed of
        the run's last step; the end state is Exudyn's current configuration."""
        self.built.set_operating_point(speed_of(0.0), self.U_y)
        self._place_rails()
        self.stopped = False
        start, state = 0.0, tuple(np.asarray(x, dtype=float) for x in state)
        found, self._last_sample = self.state(), None
        try:
            while True:
                near = self._adaptive and self._near_flange(*self._shift_and_rate(state))
                ok, state, start = self._segment(state, speed_of, start, duration, watch, near)
                if not ok or self.stopped or state is None:
                    return ok or self.stopped
        finally:
            for e in self.elements:   # the built vehicle stays on perfect track for what follows
                e.rail, e.gauge = (0.0, 0.0, 0.0), 0.0
            self._set_initial(found)  # and its initial configuration as the run found it (the equilibrium)
            if self._last_sample is not None:
                self.time += self._last_sample + self.step

    def _set_initial(self, state) -> None:
        sd, init = self.mbs.systemData, exu.ConfigurationType.Initial
        q, v, a = state
        sd.SetODE2Coordinates(q.tolist(), init)
        sd.SetODE2Coordinates_t(v.tolist(), init)
        sd.SetODE2Coordinates_tt(a.tolist(), init)

    def _shift_and_rate(self, state) -> tuple[list[float], list[float]]:
        """Each wheelset's lateral shift relative to the rails (m) and lateral velocity (m/s) in a state."""
        q, q_t = (np.asarray(x)[self._columns] for x in state[:2])
        records = self.built.wheel_rail_set.records(q, q_t)
        return records[:, _Y].tolist(), records[:, _Y_T].tolist()

    def _near_flange(self, y: list[float], y_t: list[float]) -> bool:
        """Whether a wheelset's lateral shift relative to the rails y (m), or where its lateral velocity
        y_t (m/s) takes it in FLANGE_LOOKAHEAD steps, lies within FLANGE_ZONE of its flange."""
        left, right = self._zone      # (called at every step: plain floats, no lists)
        lookahead = self._lookahead
        for a, b in zip(y, y_t):
            ahead = a + lookahead * b
            if a >= left or ahead >= left or a <= right or ahead <= right:
                return True
        return False

    def _segment(self, state, speed_of, start: float, duration: float, watch, near: bool):
        """Exudyn's solver from ``state`` at ``start`` (s of the run) to ``duration``, at flange_step
        when ``near`` the flange (until the run leaves the flange zone at a whole ``step``), else at
        ``step`` (until it enters it): (ok, the state where it switches or None, its time)."""
        mbs, sd = self.mbs, self.mbs.systemData
        self._set_initial(state)
        h = self.flange_step if near else self.step
        every = round(self.step / h)           # fine steps per step: a sample at every step
        wheelsets, columns = self.built.wheel_rail_set, self._columns
        lo, hi = self._y_range
        lowest, highest = float(lo.max()), float(hi.min())   # every wheelset's shift inside these is inside its table
        switch, count, seen = [None, start], [0], [wheelsets.evaluations]
        built, bar = self.built, None if getattr(self.bar, "disable", False) else self.bar

        def current():   # the state at the start of the coming step: (q, q̇, q̈)
            return sd.GetODE2Coordinates(), sd.GetODE2Coordinates_t(), sd.GetODE2Coordinates_tt()

        def pre(mbs_, t):   # t: end of the coming step (from the segment's start); the state: its start
            t0 = start + t - h
            on_step = count[0] % every == 0
            count[0] += 1
            if wheelsets.evaluations == seen[0]:     # no right-hand side yet in this segment
                wheelsets.records(sd.GetODE2Coordinates()[columns], sd.GetODE2Coordinates_t()[columns])
            seen[0] = wheelsets.evaluations          # else the last one was at this state (WheelRailSet.latest)
            rows = wheelsets.latest()
            y = [r[_Y] for r in rows]
            if min(y) < lowest or max(y) > highest:
                k = next(k for k, v in enumerate(y) if not lo[k] <= v <= hi[k])
                self.left_table = {"wheelset": self.wheelsets[k], "y_mm": y[k] * 1e3, "t_s": self.time + t0,
                                   "speed_kmh": self.built.speed * KMH, "table_mm": [lo[k] * 1e3, hi[k] * 1e3]}
                self.stopped = True
                return False
            if on_step and self._adaptive and count[0] > 1 and self._near_flange(y, [r[_Y_T] for r in rows]) != near:
                switch[:] = [tuple(np.array(x) for x in current()), t0]
                return False
            speed = built.speed
            if on_step:
                q_tt = sd.GetODE2Coordinates_tt()
                sample = {"t": t0, "V": speed, "s": self.distance, "y": y,
                          "rail_y": [e.rail[0] for e in self.elements], "sum_y": [r[_SUM_Y] for r in rows],
                          "y_over_q": [r[_Y_OVER_Q:_Y_OVER_Q + 2] for r in rows],
                          "frame_acc": [c * q_tt[i + 1] - s * q_tt[i] for i, c, s in self.frames]}
                self._last_sample = t0
                if not watch(sample, current):
                    self.stopped = True
                    return False
            v = speed_of(start + t)
            if self.track is not None:
                self.distance += 0.5 * (speed + v) * h
                self._place_rails()
            if v != speed:
                built.set_operating_point(v, self.U_y)
            if bar is not None:
                bar.update(h)
            return True

        ss = exu.SimulationSettings()
        ss.solution.file.write = False
        ti = ss.timeIntegration
        ti.endTime = duration - start
        ti.numberOfSteps = max(1, int(round((duration - start) / h)))
        ti.adaptiveStep = False
        ti.verboseMode = 0
        ti.generalizedAlpha.computeInitialAccelerations = False
        ti.newton.relativeTolerance = self.tolerance
        mbs.SetPreStepUserFunction(pre)
        exu.config.printToConsole = False
        try:
            ok = mbs.SolveDynamic(ss, solverType=exu.DynamicSolverType.TrapezoidalIndex2)
            self.error = None if ok else "Exudyn's dynamic solver did not converge"
        except exu.SolverError as exc:   # a Newton failure of the implicit step
            interrupts.check()
            ok, self.error = False, f"Exudyn's dynamic solver failed: {exc}"
        finally:
            exu.config.printToConsole = True
            mbs.SetPreStepUserFunction(0)
        if switch[0] is not None:
            return True, switch[0], switch[1]
        return ok, None, duration

    def _place_rails(self) -> None:
        """Each wheelset's WheelRailElement.rail from ``track`` at its distance (module doc of the class)."""
        if self.track is None:
            return
        offsets = self.track.rail_offsets(self.distance + self.ahead, self.half_gauge)
        for e, (dy, dz, droll, gauge) in zip(self.elements, offsets.T.tolist()):
            e.rail, e.gauge = (dy, dz, droll), gauge


class _Periods:
    """Cuts a run into hunting periods at the upward crossings of a wheelset's lateral shift through
    its mean over the previous period — the wheelset with the largest amplitude in it — with
    hysteresis: the signal must first go below the mean by a tenth of the last amplitude, and a period
    lasts at least MIN_PERIOD_S and half the last one (at most MAX_PERIOD_S)."""

    def __init__(self, centre: float, onset, reference: int = 0):
        self.centre, self.onset, self.reference = centre, onset, reference
        self.samples, self.periods = [], []
        self.below = False
        self.last_amplitude = self.last_frequency = None

    def feed(self, s: dict, state) -> Period | None:
        """Take one sample; ``state()`` gives the state there (None: no end states). The period it closes, if any."""
        self.samples.append(s)
        y = s["y"][self.reference] - self.centre
        band = 0.1 * (self.last_amplitude or 0.0) + 1e-7
        if y < -band:
            self.below = True
        elapsed = s["t"] - self.samples[0]["t"]
        shortest = max(MIN_PERIOD_S, 0.5 / self.last_frequency) if self.last_frequency else MIN_PERIOD_S
        if (self.below and y >= 0.0 and elapsed >= shortest) or elapsed >= MAX_PERIOD_S:
            return self._close(state)
        return None

    def _close(self, state) -> Period:
        ss, n = self.samples, len(self.samples)
        chain = itertools.chain.from_iterable     # flat iterators into arrays: ~3× faster than nested lists
        y = np.fromiter(chain(s["y"] for s in ss), float).reshape(n, -1)
        highest, lowest = y.max(axis=0), y.min(axis=0)
        amplitudes = (highest - lowest) / 2
        yq = np.fromiter(chain(chain(s["y_over_q"] for s in ss)), float).reshape(n, -1, 2).max(axis=0)
        flange = [bool(in_flange(a, self.onset) or in_flange(b, self.onset))
                  for a, b in zip(highest.tolist(), lowest.tolist())]
        t0, t1 = ss[0]["t"], ss[-1]["t"]
        speed = float(np.fromiter((s["V"] for s in ss), float, n).mean())
        p = Period(t0, t1, speed, 1.0 / max(t1 - t0, 1e-9), amplitudes, flange, yq,
                   None if state is None else tuple(np.array(x) for x in state()), ss[0]["V"] - ss[-1]["V"])
        self.periods.append(p)
        self.reference = int(np.argmax(amplitudes))
        self.centre = float(y[:, self.reference].mean())
        self.last_amplitude = float(amplitudes[self.reference])
        self.last_frequency = p.frequency_hz
        self.samples, self.below = [ss[-1]], False
        return p


def _steady(periods: list[Period]) -> bool:
    """The last SETTLE_PERIODS periods changed the amplitude by less than SETTLE_CHANGE in all (so a
    motion decaying or growing by up to SETTLE_CHANGE per period is not taken for a limit cycle)."""
    if len(periods) < SETTLE_PERIODS + 2:      # the first periods hold the start transient
        return False
    a = [p.amplitude for p in periods[-SETTLE_PERIODS - 1:]]
    return abs(a[-1] - a[0]) <= SETTLE_CHANGE * a[0] and \
        all(abs(a[i + 1] - a[i]) <= SETTLE_CHANGE * a[i] for i in range(SETTLE_PERIODS))


def _dead(periods: list[Period], threshold: float) -> bool:
    return len(periods) >= DEAD_PERIODS and all(p.amplitude < threshold for p in periods[-DEAD_PERIODS:])


def run_periods(sim: Simulation, state, speed_of, duration: float, stop):
    """One run of ``sim`` from ``state`` (q, v, a) with the speed ``speed_of(t)`` (m/s) for up to
    ``duration`` s, cut into hunting periods: (periods, samples, ok); ``stop(periods)`` ends it early."""
    y0 = sim.lateral(state[0])
    cutter = _Periods(y0[0], sim.onset)
    samples = []

    def watch(s, st):
        samples.append(s)
        p = cutter.feed(s, st)
        return not (p is not None and stop(cutter.periods))

    ok = sim.run(state, speed_of, duration, watch)
    return cutter.periods, samples, ok


def _start_state(sim: Simulation, equilibrium: np.ndarray) -> tuple:
    """The equilibrium (ODE2 coordinates) with the leading wheelset pushed onto the flange on the side
    it is nearer to (FLANGE_PUSH × the flange-contact onset, or 6 mm without a flange), at rest."""
    q = equilibrium.copy()
    y = sim.lateral(q)[0]
    left, right = sim.onset
    target = (FLANGE_PUSH * (left if y >= 0 else right)) if left is not None and right is not None else \
        math.copysign(6e-3, y or 1.0)
    e, i = sim.elements[0], sim.index[0]
    # a lateral shift in the wheelset's own track frame: along (−sin h, cos h) of its heading
    q[i] += -math.sin(e.heading) * (target - y)
    q[i + 1] += math.cos(e.heading) * (target - y)
    return q, np.zeros_like(q), np.zeros_like(q)


def settled_cycle(built: BuiltVehicle, U_y: float, speed: float, start: tuple | None = None, *, step: float = STEP,
                  threshold: float = THRESHOLD) -> Period | None:
    """The steady cycle that a constant-speed run at ``speed`` (m/s) settles on within SETTLE_MAX_S
    from ``start`` ((q, q̇, q̈) of all ODE2 coordinates; None: the flange start, _start_state, about
    the equilibrium at that speed): its last period (with its end state), or None when the motion
    decays below ``threshold``, does not settle, or the run fails. The system keeps the
    equilibrium at ``speed`` as its initial state (Simulation.run restores it)."""
    continue_to(built, speed, U_y)
    sim = Simulation(built, U_y, step, tqdm(disable=True))
    if start is None:
        start = _start_state(sim, np.array(built.mbs.systemData.GetODE2Coordinates(exu.ConfigurationType.Initial)))
    periods, _, ok = run_periods(sim, start, lambda t: speed, SETTLE_MAX_S,
                                 lambda ps: _steady(ps) or _dead(ps, threshold))
    if not ok or _failure(sim, ok) or not periods or not _steady(periods) or periods[-1].amplitude < threshold:
        return None
    return periods[-1]


def _en14363(built: BuiltVehicle, samples: list[dict], periods: list[Period], step: float, threshold: float) -> dict:
    """Limits, and the sliding rms of ΣY and ÿ+ at the end of every period (None where no full 100 m
    window is available or the record is too short for the filter)."""
    limits = stability_limits(built)
    live = [p.frequency_hz for p in periods if p.amplitude >= threshold]
    n_ws = len(samples[0]["sum_y"]) if samples else 0
    n_fr = len(samples[0]["frame_acc"]) if samples else 0
    for p in periods:
        p.sum_y_rms, p.frame_acc_rms = [None] * n_ws, [None] * n_fr
    if not live or len(samples) < 2:
        return limits
    f0 = float(np.median(live))
    speed = np.array([s["V"] for s in samples])
    distance = en14363.travelled_distance(speed, step)
    t = np.array([s["t"] for s in samples])

    def at_period_ends(signal):
        try:
            r = en14363.stability_rms(signal, step, f0, distance)
        except ValueError:   # too short a record for the filter or for one 100 m window
            return [None] * len(periods)
        out = []
        for p in periods:
            d_end = np.interp(p.t1, t, distance)
            ok = r.centres <= d_end - 50.0          # windows that end by the period's end
            out.append(float(r.rms[ok][-1]) if np.any(ok) else None)
        return out

    for k in range(n_ws):
        for p, v in zip(periods, at_period_ends(np.array([s["sum_y"][k] for s in samples]))):
            p.sum_y_rms[k] = v
    for k in range(n_fr):
        for p, v in zip(periods, at_period_ends(np.array([s["frame_acc"][k] for s in samples]))):
            p.frame_acc_rms[k] = v
    limits["f0_hz"] = f0
    return limits


def nonlinear_critical_speed(built: BuiltVehicle, U_y: float, v_start: float, *, v_end: float | None = None,
                             ramp: float | None = None, step: float = STEP, threshold: float = THRESHOLD,
                             confirm: bool = True, check_ramp: bool = True,
                             progress: bool = False) -> NonlinearCriticalSpeed:
    """The nonlinear critical speed (module doc) of ``built`` at lateral air velocity U_y (m/s),
    starting on a limit cycle at v_start (m/s) and ramping down at ``ramp`` (m/s², default
    :func:`default_ramp`) to at most v_end (default END_FACTOR·v_start), time step ``step`` (s);
    check_ramp: ramp again at half the rate (module doc, 3)."""
    for name, value, unit in (("v_start", v_start, "m/s"), ("step", step, "s"), ("threshold", threshold, "m")):
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
            raise ValueError(f"{name} = {value!r} {unit}: must be a finite number > 0")
    if not MIN_STEP <= step <= 5e-3:
        raise ValueError(f"step = {step:g} s: must be in [{MIN_STEP:g}, 5e-3] s (≥ 40 steps per period of a "
                         "5 Hz motion)")
    algebraic = {"roll_inertia", "roll_rate_creepage", "primary_roll"}
    if algebraic <= set(built.spec.contact.textbook):
        raise ValueError(f"textbook = {','.join(built.spec.contact.textbook)}: without {sorted(algebraic)} the "
                         "wheelset roll has neither inertia nor damping (an algebraic coordinate), which the "
                         "trapezoidal integrator cannot integrate; keep at least one of them for a time integration")
    v_end = END_FACTOR * v_start if v_end is None else v_end
    if not 0 < v_end < v_start:
        raise ValueError(f"v_end = {v_end * KMH:g} km/h: must be in (0, v_start = {v_start * KMH:g}) km/h")
    if ramp is not None and not (math.isfinite(ramp) and ramp > 0):
        raise ValueError(f"ramp = {ramp!r} m/s²: must be a finite number > 0")
    started = time.perf_counter()
    solve_equilibrium(built, v_start, U_y)
    equilibrium = np.array(built.mbs.systemData.GetODE2Coordinates(exu.ConfigurationType.Initial))
    try:
        result = _run(built, U_y, equilibrium, v_start, v_end, ramp, step, threshold, confirm, check_ramp,
                      progress, started)
        for _ in range(RETRIES):   # a Newton failure of the implicit step: the whole run again at half the step
            if result.status != "integration_failed" or result.time_step / 2 < MIN_STEP:
                break
            note, simulated = f"{result.message}; run again at time step {result.time_step / 2:g} s", result.simulated_s
            result = _run(built, U_y, equilibrium, v_start, v_end, ramp, result.time_step / 2, threshold,
                          confirm, check_ramp, progress, started)
            result.warnings.insert(0, note)
            result.simulated_s += simulated
        return result
    finally:
        # the built system keeps its equilibrium at v_start (Simulation.run restores it) and, for a
        # continuation or a linear analysis, its operating point there (a ramp ends lower)
        built.set_operating_point(v_start, U_y)


def _run(built, U_y, equilibrium, v_start, v_end, ramp, step, threshold, confirm, check_ramp, progress,
         started) -> NonlinearCriticalSpeed:
    with tqdm(total=SETTLE_MAX_S, desc="nonlinear: limit cycle", unit="s", disable=not progress,
              bar_format="{l_bar}{bar}| {n:.1f}/{total:.0f} simulated s [{elapsed}<{remaining}]") as bar:
        sim = Simulation(built, U_y, step, bar)
        settle, _, ok = run_periods(sim, _start_state(sim, equilibrium), lambda t: v_start, SETTLE_MAX_S,
                                    lambda ps: _steady(ps) or _dead(ps, threshold))
        warnings, ramps = [], []

        def result(status, speed, message, periods=(), rate=0.0, confirmations=(), limits=None, estimate=None):
            return NonlinearCriticalSpeed(status, speed, v_start, v_end, rate, step, threshold, settle, list(periods),
                                          list(confirmations), limits or {}, message, time.perf_counter() - started,
                                          sim.time, sim.left_table, warnings, ramps, estimate)

        failed = _failure(sim, ok)
        if failed:
            return result(*failed)
        if not settle or _dead(settle, threshold) or settle[-1].amplitude < threshold:
            last = settle[-1].amplitude * 1e3 if settle else 0.0
            return result("no_limit_cycle", None, f"the motion decays at v_start = {v_start * KMH:.1f} km/h (to "
                          f"{last:.4f} mm): no limit cycle above {threshold * 1e3:g} mm from a flange-contact start; "
                          "raise --v-start")
        if not _steady(settle):
            a = [p.amplitude for p in settle[-SETTLE_PERIODS - 1:]]
            change = 100 * ((a[-1] / a[0]) ** (1 / max(len(a) - 1, 1)) - 1)
            return result("not_settled", None, f"the motion at v_start = {v_start * KMH:.1f} km/h neither became a steady "
                          f"limit cycle nor decayed below {threshold * 1e3:g} mm within {SETTLE_MAX_S:g} s (amplitude "
                          f"{a[-1] * 1e3:.3f} mm, changing by {change:+.2f} % per period at the end): raise --v-start")
        if settle[-1].amplitude < NEAR_THRESHOLD * threshold:
            warnings.append(f"the limit cycle at v_start is only {settle[-1].amplitude * 1e3:.3f} mm, within "
                            f"{NEAR_THRESHOLD:g} × the threshold {threshold * 1e3:g} mm: its death speed depends on "
                            "the threshold; lower --threshold or raise --v-start")
        f_start = float(np.median([p.frequency_hz for p in settle[-SETTLE_PERIODS:]]))
        rate = default_ramp(v_start, v_end, f_start) if ramp is None else ramp
        rates = [rate, rate / 2] if check_ramp else [rate]
        first = None      # the first ramp's (periods, samples): the later ones start on its path
        while rates:
            r = rates.pop(0)
            margin = CHECK_RESTART_MARGIN if len(ramps) == 2 else RESTART_MARGIN
            origin, head, head_samples, v0 = _restart(first, v_start, rate, threshold, settle[-1], margin)
            bar.reset(total=(v0 - v_end) / r)
            bar.set_description(f"nonlinear: ramp {r * KMH:.2f} km/h/s")
            periods, samples, ok = run_periods(sim, origin.state, lambda t, r=r, v0=v0: v0 - r * t,
                                               (v0 - v_end) / r, lambda ps: _dead(ps, threshold))
            dt = origin.t1          # the run's times from the start of the path
            periods = head + [replace(p, t0=p.t0 + dt, t1=p.t1 + dt) for p in periods]
            samples = head_samples + [{**s, "t": s["t"] + dt} for s in samples]
            first = first or (periods, samples)
            failed = _failure(sim, ok)
            if failed:
                return result(*failed, periods, r, limits=_en14363(built, samples, periods, step, threshold))
            if not _dead(periods, threshold):
                return result("survives_to_v_end", None, f"the limit cycle lives down to v_end = {v_end * KMH:.1f} km/h "
                              "; lower --v-end", periods, r, limits=_en14363(built, samples, periods, step, threshold))
            ramps.append({"ramp_kmh_per_s": r * KMH, "death_kmh": _death_speed(periods, threshold) * KMH})
            if len(ramps) == 2 and _extrapolated(ramps, v_start) is not None:
                rates.append(r / 2)       # the zero-rate limit is checked by a ramp at a quarter of the rate
        limits = _en14363(built, samples, periods, step, threshold)   # of the last (slowest) ramp, the one reported
        speed, estimate, doubts = _estimate(ramps, v_start, warnings)
        if settle[-1].amplitude < NEAR_THRESHOLD * threshold:
            doubts.append(f"the start cycle ({settle[-1].amplitude * 1e3:.3f} mm) is within {NEAR_THRESHOLD:g} × the "
                          f"threshold {threshold * 1e3:g} mm")
        drop = max_drop_per_period_pct(periods, threshold)
        if drop is not None and drop > 100 * RAMP_PER_PERIOD * 1.0001:
            warnings.append(f"the ramp lowered the speed by up to {drop:.2f} % per hunting period (more than "
                            f"{100 * RAMP_PER_PERIOD:g} %): lower --ramp")
        confirmations = []
        if confirm:
            above = [p for p in periods if p.speed >= CONFIRM_FACTORS[1] * speed and p.amplitude >= threshold]
            origin = min(above, key=lambda p: p.speed) if above else settle[-1]
            bar.reset(total=2 * CONFIRM_PERIODS / max(origin.frequency_hz, MIN_FREQUENCY_HZ))
            bar.set_description("nonlinear: confirmations")
            for factor in CONFIRM_FACTORS:
                confirmations.append(_confirm(sim, origin, factor * speed, threshold))
                failed = _failure(sim, True)
                if failed:
                    return result(*failed, periods, r, confirmations, limits)
        if doubts:
            return result("inconclusive", speed, f"on the ramp the limit cycle dies at {speed * KMH:.1f} km/h "
                          f"({estimate}), but " + "; ".join(doubts) + ": not a nonlinear critical speed (raise "
                          "--v-start, lower --ramp or --threshold)", periods, r, confirmations, limits, estimate)
        if confirm:
            if [c.verdict for c in confirmations] != ["decays", "limit_cycle"]:
                return result("unconfirmed", speed, f"on the ramp the limit cycle dies at {speed * KMH:.1f} km/h "
                              f"({estimate}), but the constant-speed runs do not bracket it: " + ", ".join(
                                  f"{c.verdict} at {c.speed * KMH:.1f} km/h" for c in confirmations), periods, r,
                              confirmations, limits, estimate)
        return result("found", speed, f"the limit cycle dies at {speed * KMH:.1f} km/h ({estimate})", periods, r,
                      confirmations, limits, estimate)


def _restart(first, v_start: float, rate: float, threshold: float, settled: Period, margin: float):
    """Where a ramp starts: the first from the settled cycle at v_start; a later one (a slower rate) on
    the first ramp's path, from the end of its period at the lowest speed ≥ (1 + ``margin``) × the
    first ramp's death speed (module doc, 3), or at v_start when none lies below it. Returns (the
    period whose end state it starts from, the first ramp's periods and samples up to there, its speed
    there m/s)."""
    if first is not None:
        periods, samples = first
        target = (1 + margin) * _death_speed(periods, threshold)
        above = [p for p in periods if v_start - rate * p.t1 >= target]
        if above:
            origin = above[-1]
            return (origin, periods[:periods.index(origin) + 1], [s for s in samples if s["t"] < origin.t1],
                    v_start - rate * origin.t1)
    return replace(settled, t0=0.0, t1=0.0), [], [], v_start


def _extrapolated(ramps: list[dict], v_start: float) -> float | None:
    """The limit at zero ramp rate (m/s) of the first two ramps (rates r and r/2) under V(r) = V* − c·√r,
    when they differ by more than RAMP_AGREEMENT and the limit lies below v_start (where the cycle was
    alive; at or above it the law does not hold); None otherwise."""
    fast, slow = (r["death_kmh"] / KMH for r in ramps[:2])
    if abs(slow / fast - 1) <= RAMP_AGREEMENT:
        return None
    extrapolated = (math.sqrt(2) * slow - fast) / (math.sqrt(2) - 1)
    return extrapolated if extrapolated < v_start else None


def _estimate(ramps: list[dict], v_start: float, warnings: list[str]) -> tuple[float, str, list[str]]:
    """V_nl (m/s), how it was obtained, and the doubts that keep it from being ``found`` (the rule of
    the module doc, 3). One ramp: its death speed, unchecked. Two (rates r and r/2): the slower one's
    when they agree within RAMP_AGREEMENT; otherwise the limit r → 0 under the law V(r) = V* − c·√r of
    a slow passage through a supercritical Hopf point (a cycle decaying at a rate ∝ (V_H − V), so its
    amplitude falls by a fixed factor after ΔV ∝ √r), which a third ramp at r/4 must confirm: its
    death within RAMP_AGREEMENT of the law's prediction. A limit at or above v_start (where the cycle
    was alive), or a third ramp off the law, is a doubt: the slower ramp's death is kept."""
    slow = ramps[min(len(ramps), 2) - 1]["death_kmh"] / KMH
    if len(ramps) == 1:
        return slow, "one ramp, not checked", []
    fast = ramps[0]["death_kmh"] / KMH
    change = slow / fast - 1
    if abs(change) <= RAMP_AGREEMENT:
        return slow, f"the ramp at half the rate moved it by {100 * change:+.2f} %", []
    moved = (f"halving the ramp rate moved the death of the limit cycle by {100 * change:+.2f} % "
             f"({fast * KMH:.1f} → {slow * KMH:.1f} km/h)")
    extrapolated = _extrapolated(ramps, v_start)
    if extrapolated is None:
        limit = (math.sqrt(2) * slow - fast) / (math.sqrt(2) - 1)
        warnings.append(f"{moved}, and its limit at zero ramp rate ({limit * KMH:.1f} km/h) lies above v_start: not "
                        "converged in the ramp rate")
        return slow, "the slower ramp; not converged in the ramp rate", [
            f"the ramp rate is not converged ({moved}; the zero-rate limit {limit * KMH:.1f} km/h lies above v_start "
            f"{v_start * KMH:.1f} km/h)"]
    predicted = extrapolated - (extrapolated - fast) / 2       # V* − c·√(r/4), c·√r = V* − V(r)
    quarter = ramps[2]["death_kmh"] / KMH
    off = quarter / predicted - 1
    warnings.append(f"{moved}: the cycle dies slowly, as near a supercritical Hopf point; V_nl is the limit of zero "
                    f"ramp rate under V = V* − c·√rate, {extrapolated * KMH:.1f} km/h; the ramp at a quarter of the "
                    f"rate dies at {quarter * KMH:.1f} km/h, the law predicts {predicted * KMH:.1f} ({100 * off:+.2f} %)")
    if abs(off) > RAMP_AGREEMENT:
        return slow, "the slower ramp; the zero-rate law does not hold", [
            f"the ramp at a quarter of the rate dies at {quarter * KMH:.1f} km/h, {100 * off:+.2f} % from the "
            f"{predicted * KMH:.1f} km/h that V = V* − c·√rate predicts (more than {100 * RAMP_AGREEMENT:g} %)"]
    return extrapolated, "extrapolated to zero ramp rate, checked by a ramp at a quarter of the rate", []


def _failure(sim: Simulation, ok: bool):
    if sim.left_table is not None:
        lt = sim.left_table
        return ("left_table", None, f"{lt['wheelset']} left the contact table at y = {lt['y_mm']:.2f} mm "
                f"(table {lt['table_mm'][0]:.1f} … {lt['table_mm'][1]:.1f} mm) at t = {lt['t_s']:.2f} s, "
                f"{lt['speed_kmh']:.1f} km/h: flange climb, or a table too narrow (widen contact_y_max)")
    if not ok:
        return ("integration_failed", None, f"{sim.error} at t = {sim.time:.2f} s, {sim.built.speed * KMH:.1f} km/h; "
                "try a smaller --time-step")
    return None


def _death_speed(periods: list[Period], threshold: float) -> float:
    """The speed at which the largest amplitude first falls below ``threshold`` for good, interpolated
    linearly between the last period above it and the first below it."""
    k = next(i for i in range(len(periods)) if all(p.amplitude < threshold for p in periods[i:]))
    if k == 0:
        return periods[0].speed
    hi, lo = periods[k - 1], periods[k]
    w = (hi.amplitude - threshold) / (hi.amplitude - lo.amplitude)
    return hi.speed + w * (lo.speed - hi.speed)


def _confirm(sim: Simulation, origin: Period, speed: float, threshold: float) -> Confirmation:
    periods, _, _ = run_periods(sim, origin.state, lambda t: speed, CONFIRM_PERIODS / max(origin.frequency_hz,
                                                                                      MIN_FREQUENCY_HZ) * 1.5,
                           lambda ps: len(ps) >= CONFIRM_PERIODS or _dead(ps, threshold))
    first = periods[0].amplitude if periods else 0.0
    final = periods[-1].amplitude if periods else 0.0
    n = min(TREND_PERIODS, len(periods) - 1)
    trend = (final / periods[-1 - n].amplitude) ** (1 / n) - 1 if n > 0 and periods[-1 - n].amplitude > 0 else -1.0
    if abs(trend) > DECAY_TREND:      # still growing or falling at the end
        verdict = "decays" if trend < 0 else "limit_cycle"
    else:                             # steady at the end: a cycle, unless it is below the threshold
        verdict = "limit_cycle" if final >= threshold else "decays"
    return Confirmation(speed, origin.speed, first, final, verdict)
