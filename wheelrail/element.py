"""The wheel–rail force element of one wheelset, as an Exudyn ``ObjectGenericODE2`` user function.

For the state (q, q̇) of the wheelset node it returns the generalised forces of both wheels: quasi-
elastic Hertz normal forces on the rigid contact geometry, creep forces and spin moments (Kalker +
Shen–Hedrick–Elkins, or constant coefficients), and the gyroscopic moments of the spinning wheelset
including the steady one from the track yaw rate V·κ. Kinematics and signs: DESIGN.md "Wheelset
kinematics" and docs/conventions.md. The gravitational restoring force is not added: it comes out of
the directions of the normal forces.

Normal contact: the contact table gives the rigid-contact height z_r(y) and roll φ_r(y) of the
wheelset. Wheel i penetrates by  p_i = −[(z − z_r) + a_i·(φ − φ_r)]·cos δ_i  (a_i: lateral arm of its
contact point) and carries N_i = C_H,i·p_i^(3/2) (zero when p_i ≤ 0). C_H and the Kalker coefficients
per unit load are tabulated against y once, so that the user function evaluates one spline and never
searches for the contact point.
"""
from __future__ import annotations

from contextlib import contextmanager
from dataclasses import dataclass

import numpy as np
from exudyn.itemInterface import ObjectGenericODE2
from exudyn.rigidBodyUtilities import RotXYZ2G, RotXYZ2RotationMatrix

from .contact import ContactTable
from .creep import creepages, linear_creep_forces, she_saturation
from .describing import describing_gain
from .hertz import hertz_constants, relative_curvatures
from .kalker import creep_coefficients
from .material import Material

SIDE = np.array([1.0, -1.0])  # left wheel at +y, right wheel at −y
#: Columns of the element's contact functions of y (WheelRailElement.columns): per wheel (left, right)
#: rolling radius, contact angle, lateral and vertical arm of the contact point, Hertz constant C_H and
#: the Kalker coefficients per unit load; then the rigid-contact roll and height of the wheelset.
PER_WHEEL = ("r", "delta", "arm_y", "arm_z", "c_h", "k11", "k22", "k23", "k33")
POSE = ("roll_r", "z_r")
LINEARIZATIONS = ("describing", "local")


class AmplitudeRangeError(ValueError):
    """y0 ± A of a describing-function linearization leaves the contact table."""


@dataclass(frozen=True)
class CreepOptions:
    """Creep law of the element.

    kind: 'kalker' (coefficients from the Hertz ellipse at the actual normal load) or 'linear'
    (constant f11, f22 in N and f23 = f33 = 0, for verification); saturation: apply Shen–Hedrick–
    Elkins with friction coefficient mu; c33: Kalker's spin–spin coefficient C33 (0 = f33 off, the
    default, since no citable C33 table ships with railhunt).
    """

    kind: str = "kalker"
    f11: float = 1.0e7
    f22: float = 1.0e7
    saturation: bool = True
    mu: float = 0.3
    material: Material = Material()
    c33: float = 0.0

    def __post_init__(self):
        if self.kind not in ("kalker", "linear"):
            raise ValueError(f"CreepOptions.kind = {self.kind!r}: must be 'kalker' or 'linear'")
        if not (self.f11 > 0 and self.f22 > 0):
            raise ValueError(f"CreepOptions.f11, f22 = {self.f11!r}, {self.f22!r} N: must be > 0")
        if not self.c33 >= 0:
            raise ValueError(f"CreepOptions.c33 = {self.c33!r}: must be >= 0")
        if not self.mu > 0:
            raise ValueError(f"CreepOptions.mu = {self.mu!r}: must be > 0")


@dataclass(frozen=True)
class WheelForces:
    """Per-wheel results (arrays of shape (2,): left, right). Forces on the wheel, track frame of the
    wheelset (N); creepages (-) and spin (1/m); contact angle δ (rad), rolling radius r (m), SHE
    factor eps (-), penetration (m). ``force`` and ``moment`` are the wheelset totals about its
    centre (N, N·m), gyroscopic moments included."""

    y: float
    N: np.ndarray
    Fx: np.ndarray
    Fy_creep: np.ndarray
    Fy: np.ndarray
    Fz: np.ndarray
    Mz_spin: np.ndarray
    creepage_x: np.ndarray
    creepage_y: np.ndarray
    spin: np.ndarray
    delta: np.ndarray
    r: np.ndarray
    eps: np.ndarray
    penetration: np.ndarray
    force: np.ndarray
    moment: np.ndarray


class WheelRailElement:
    """Wheel–rail forces of one wheelset on its contact table.

    table: contact geometry of the equilibrium (quasi-elastic or rigid); rigid: the rigid contact
    geometry from which the describing-function gains are taken (default: ``table``); creep:
    CreepOptions; curvature: signed track curvature κ (1/m); heading: track heading of the wheelset's
    reference position (rad; its node's reference yaw); spin_inertia: I_wy (kg·m²); variables: the
    ``mbs.variables`` dict holding the speed 'V' (m/s).

    ``geometry`` is the function y → contact columns (PER_WHEEL, POSE) that ``evaluate`` uses: the
    splines of ``table`` (``nonlinear``), or inside ``quasi_linear(y0, A)`` its quasi-linear
    replacement for a linearization.
    """

    def __init__(self, table: ContactTable, creep: CreepOptions, curvature: float, heading: float,
                 spin_inertia: float, variables: dict, rigid: ContactTable | None = None):
        self.table, self.creep = table, creep
        self.rigid = table if rigid is None else rigid
        self.curvature, self.heading, self.spin_inertia = curvature, heading, spin_inertia
        self.variables = variables
        self.out_of_range = None  # the last lateral shift (m) found outside the table, if any
        c, s = np.cos(heading), np.sin(heading)
        self.to_global = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        self.nonlinear = table.spline_of(self.columns(table))
        self.geometry = self.nonlinear
        self._rigid_geometry = None
        self.y_range = (table.y[0], table.y[-1])

    def columns(self, t: ContactTable) -> np.ndarray:
        """Contact functions (rows, see PER_WHEEL and POSE) of table ``t`` on its grid: per wheel r,
        δ, lateral/vertical arm, C_H and the creep coefficients per unit load (f11, f22 per
        N^(2/3), f23 per N, f33 per N^(4/3)); then the rigid-contact roll φ_r and height z_r."""
        m = self.creep.material
        arm_y = t.y_contact - t.y
        arm_z = t.z_contact - (t.r0 + t.z)
        A, B = relative_curvatures(t.r, t.curv_wheel, t.curv_rail)
        hertz = hertz_constants(A, B, m)
        f11, f22, f23, f33 = creep_coefficients(hertz.a1, hertz.b1, m.G, m.nu,
                                                spin_spin=self.creep.c33 if self.creep.c33 > 0 else "zero")
        return np.vstack([t.r, t.delta, arm_y, arm_z, hertz.c_h, f11, f22, f23, f33, t.roll[None], t.z[None]])

    def column(self, name: str, side: int | None = None) -> int:
        """Index of a contact column: a PER_WHEEL name with side (0 left, 1 right), or a POSE name."""
        return 2 * PER_WHEEL.index(name) + side if side is not None else 2 * len(PER_WHEEL) + POSE.index(name)

    def lateral_shift(self, q) -> float:
        """Lateral shift y (m) of the wheelset in its own track frame for node coordinates q."""
        return float(-self.to_global[1, 0] * q[0] + self.to_global[0, 0] * q[1])

    def describing_gains(self, y0: float, amplitude: float) -> np.ndarray:
        """First-harmonic gains N_f(y0, A) (wheelrail.describing) of every contact column on the
        rigid geometry; AmplitudeRangeError when y0 ± A leaves it."""
        lo, hi = self.rigid.y[0], self.rigid.y[-1]
        if not (lo <= y0 - amplitude and y0 + amplitude <= hi):
            raise AmplitudeRangeError(
                f"contact amplitude {amplitude * 1e3:g} mm about y0 = {y0 * 1e3:.2f} mm leaves the contact table "
                f"({lo * 1e3:.1f} … {hi * 1e3:.1f} mm): lower contact_amplitude or raise contact_y_max")
        if self._rigid_geometry is None:
            self._rigid_geometry = self.rigid.spline_of(self.columns(self.rigid))
        return describing_gain(self._rigid_geometry, y0, amplitude, self.rigid.breaks)

    @contextmanager
    def quasi_linear(self, y0: float, amplitude: float):
        """Within the block the element's contact functions are quasi-linear about y0 (m): the value
        of the equilibrium's table at y0 and the describing-function slope at amplitude A (m)."""
        value, gain = self.nonlinear(y0), self.describing_gains(y0, amplitude)
        self.geometry = lambda y: value + gain * (y - y0)
        try:
            yield
        finally:
            self.geometry = self.nonlinear

    def conicities(self, y0: float, amplitude: float) -> tuple[float, float | None]:
        """(local, describing) conicity at y0 (m): ½·dΔr/dy of the equilibrium's table and ½·N_Δr(y0, A)
        of the rigid geometry (None when y0 ± A leaves it)."""
        sides = [self.column("r", 0), self.column("r", 1)]
        local = 0.5 * float(np.diff(self.nonlinear(y0, 1)[sides])[0]) * -1.0
        try:
            gain = self.describing_gains(y0, amplitude)[sides]
        except AmplitudeRangeError:
            return local, None
        return local, 0.5 * float(gain[0] - gain[1])

    def rotation_G(self, q) -> np.ndarray:
        """G(θ) of the node's Tait–Bryan angles θ (reference yaw = heading): ω_global = G·θ̇."""
        return RotXYZ2G([q[3], q[4], self.heading + q[5]])

    def evaluate(self, q, q_t, G=None) -> WheelForces:
        """All per-wheel results for node coordinates q (displacements) and velocities q_t
        (G: rotation_G(q) when the caller has it already)."""
        V = self.variables["V"]
        c, s = self.to_global[0, 0], self.to_global[1, 0]
        y = -s * q[0] + c * q[1]
        y_t = -s * q_t[0] + c * q_t[1]
        lo, hi = self.y_range
        if not lo <= y <= hi:
            self.out_of_range = y
            y = min(max(y, lo), hi)
        rot = np.array([q[3], q[4], self.heading + q[5]])
        A = self.to_global.T @ RotXYZ2RotationMatrix(rot)
        roll, yaw = np.arctan2(A[2, 1], A[2, 2]), np.arctan2(A[1, 0], A[0, 0])
        G = self.rotation_G(q) if G is None else G
        omega = self.to_global.T @ (G @ np.asarray(q_t[3:6]))
        g = self.geometry(y)
        r, delta, arm_y, arm_z, c_h, k11, k22, k23, k33 = g[:2 * len(PER_WHEEL)].reshape(len(PER_WHEEL), 2)
        roll_r, z_r = g[2 * len(PER_WHEEL):]
        cos_d, sin_d = np.cos(delta), np.sin(delta)
        penetration = -((q[2] - z_r) + arm_y * (roll - roll_r)) * cos_d
        N = c_h * np.maximum(penetration, 0.0) ** 1.5
        if self.creep.kind == "kalker":
            load = np.cbrt(N)
            f11, f22, f23, f33 = k11 * load**2, k22 * load**2, k23 * N, k33 * N * load
        else:
            f11, f22 = np.full(2, self.creep.f11), np.full(2, self.creep.f22)
            f23 = f33 = np.zeros(2)
        xi_x, xi_y, xi_sp = creepages(V, self.curvature, r, self.table.r0, np.abs(arm_y), delta,
                                      y_t, omega[0], yaw, omega[2])
        Fx, Fy, Mz = linear_creep_forces(xi_x, xi_y, xi_sp, f11, f22, f23, f33)
        eps = np.ones(2)
        if self.creep.saturation:
            Fx, Fy, Mz, eps = she_saturation(Fx, Fy, Mz, N, self.creep.mu)
        # contact normal n = (0, −σ sin δ, cos δ) and lateral tangent t = (0, cos δ, σ sin δ)
        lateral = Fy * cos_d - SIDE * N * sin_d
        vertical = SIDE * Fy * sin_d + N * cos_d
        force = np.array([Fx.sum(), lateral.sum(), vertical.sum()])
        spin_rate = V / self.table.r0
        moment = np.array([
            np.sum(arm_y * vertical - arm_z * lateral) + self.spin_inertia * spin_rate * (omega[2] + V * self.curvature),
            np.sum(arm_z * Fx - SIDE * Mz * sin_d),
            np.sum(-arm_y * Fx + Mz * cos_d) - self.spin_inertia * spin_rate * omega[0],
        ])
        return WheelForces(y, N, Fx, Fy, lateral, vertical, Mz, xi_x, xi_y, xi_sp, delta, r, eps,
                           penetration, force, moment)

    def generalized_forces(self, q, q_t) -> np.ndarray:
        """Generalised forces on the node's coordinates (x, y, z, rx, ry, rz): the force in the
        global frame and G(θ)ᵀ·M for the Tait–Bryan angles."""
        G = self.rotation_G(q)
        w = self.evaluate(q, q_t, G)
        return np.concatenate([self.to_global @ w.force, G.T @ (self.to_global @ w.moment)])


def add_wheel_rail_element(mbs, node: int, element: WheelRailElement) -> int:
    """Add ``element`` as an ObjectGenericODE2 on the wheelset node; returns the object number."""

    def force(mbs_, t, item, q, q_t):
        return element.generalized_forces(q, q_t).tolist()

    return mbs.AddObject(ObjectGenericODE2(nodeNumbers=[node], massMatrix=np.zeros((6, 6)),
                                           forceUserFunction=force))
