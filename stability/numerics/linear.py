"""Linearization at an equilibrium and eigen analysis.

``linearize`` calls Exudyn's ``ComputeLinearizedSystem`` (numerical Jacobians of all elements, user
functions included) about the system's *initial* state — where ``solve_equilibrium`` leaves the
equilibrium — and keeps the free coordinates: M q̈ + D q̇ + K q = 0. The contact is linearized as
the model's ContactSpec says: 'describing' (default) hands Exudyn quasi-linear contact functions
about each wheelset's equilibrium shift y0 (WheelRailElement.quasi_linear: value at y0, first-
harmonic gain at the amplitude A as slope), 'local' the equilibrium's table itself. Massless damper nodes make M
singular: their rows are first order, D_dm q̇_m + D_dd q̇_d + K_dm q_m + K_dd q_d = 0, so ``eigen`` solves
them for q̇_d and takes the eigenvalues of the standard state matrix of x = (q_m, q̇_m, q_d) — the finite
eigenvalues of the generalized problem A x = λ B x, x = (q, q̇), A = [[0, I], [−K, −D]],
B = [[I, 0], [0, M]], in 60 % of its time. That pencil gives the eigenvectors, and the eigenvalues
when a massless row has no damping (D_dd singular).
"""
from __future__ import annotations

from contextlib import ExitStack, contextmanager
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
import scipy.linalg
import scipy.optimize

from vehicle.builder import BuiltVehicle

from stability.numerics.equilibrium import NEWTON_TOLERANCE, static_settings

__all__ = ["MIN_FREQUENCY_HZ", "MAX_FREQUENCY_HZ", "LinearSystem", "ContactLinearization",
           "contact_linearization", "linearized_contact", "Eigen", "candidate_modes", "linearize", "eigen", "state_matrix",
           "ordered_state_matrix"]

# Rules that decide which eigenvalues can be the hunting mode (documented in README "Method").
MIN_FREQUENCY_HZ = 0.05   # below: non-oscillatory (real) modes
MAX_FREQUENCY_HZ = 40.0   # above: wheel–rail contact modes (wheelset bounce/roll on Hertz springs, 100+ Hz)
ZERO_EIGENVALUE = 1e-8    # |λ| below this (1/s) is a rigid-body zero eigenvalue
SINGULAR = 1e12           # condition number above which M_mm or D_dd counts as singular (eigen)


@dataclass
class LinearSystem:
    """M q̈ + D q̇ + K q = 0 over the free coordinates ``labels`` (SI); ``massless``: massless-node rows."""

    M: np.ndarray
    K: np.ndarray
    D: np.ndarray
    labels: list[str]
    massless: np.ndarray
    speed: float
    contact: "ContactLinearization | None" = None


@dataclass
class ContactLinearization:
    """How the contact was linearized: mode ('describing' | 'local'), amplitude A (m; the stated one,
    also in local mode, where it sets ``warnings``), and per wheelset its equilibrium shift y0 (m), the
    local conicity ½·dΔr/dy of the equilibrium's table and the describing conicity ½·N_Δr(y0, A) of
    the rigid geometry (None when y0 ± A leaves the table); warnings: in local mode, the wheelsets that
    sit within A of a rigid contact-point jump."""

    mode: str
    amplitude: float
    wheelsets: list[dict] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)

    def to_dict(self) -> dict:
        """JSON-ready (mm)."""
        return {"linearization": {"mode": self.mode, "amplitude_mm": self.amplitude * 1e3},
                "wheelsets": [{"wheelset": w["wheelset"], "y_mm": w["y"] * 1e3, "local_conicity": w["local_conicity"],
                               "describing_conicity": w["describing_conicity"]} for w in self.wheelsets],
                "linearization_warnings": list(self.warnings)}


def contact_linearization(built: BuiltVehicle) -> ContactLinearization:
    """What the linearization at the stored equilibrium sees of the contact (ContactLinearization)."""
    spec = built.spec.contact
    out = ContactLinearization(spec.linearization, spec.amplitude)
    near = []
    for name, element in built.wheel_rail.items():
        y0 = element.lateral_shift(built.node_coordinates(name)[0])
        local, describing = element.conicities(y0, spec.amplitude)
        out.wheelsets.append({"wheelset": name, "y": y0, "local_conicity": local, "describing_conicity": describing})
        jumps = [j.y for j in element.rigid.jumps if abs(j.y - y0) < spec.amplitude]
        if jumps:
            near.append(f"{name} at {y0 * 1e3:.2f} mm (jump at {jumps[0] * 1e3:.2f} mm)")
    if spec.linearization == "local" and near:
        out.warnings.append(f"within {spec.amplitude * 1e3:g} mm of a contact-point jump: {', '.join(near)}; a local "
                            "slope holds only for motions smaller than the distance to the jump (the periodic orbits "
                            "of `railhunt limit-cycles` tell whether the onset holds)")
    return out


def candidate_modes(values: np.ndarray) -> np.ndarray:
    """Indices of the eigenvalues that can be the hunting mode (one per conjugate pair, Im λ > 0):
    MIN_FREQUENCY_HZ < f < MAX_FREQUENCY_HZ."""
    f = values.imag / (2 * np.pi)
    return np.flatnonzero((f > MIN_FREQUENCY_HZ) & (f < MAX_FREQUENCY_HZ))


@dataclass
class Eigen:
    """Finite eigenvalues λ (1/s) of a system and, on first use of ``vectors``, its right eigenvectors
    (columns in the order of ``values``, displacement part q): the scan needs only the values."""

    values: np.ndarray
    system: "LinearSystem" = field(repr=False)
    labels: list[str]

    @cached_property
    def vectors(self) -> np.ndarray:
        values, vectors = scipy.linalg.eig(*_pencil(self.system))
        # the same pencil gives the same spectrum (to rounding): match it one-to-one to ``values``
        _, order = scipy.optimize.linear_sum_assignment(np.abs(self.values[:, None] - values[None, :]))
        return vectors[:len(self.labels), order]

    @property
    def frequency_hz(self) -> np.ndarray:
        return np.abs(self.values.imag) / (2 * np.pi)

    @property
    def damping_ratio(self) -> np.ndarray:
        return -self.values.real / np.abs(self.values)

    def candidates(self) -> np.ndarray:
        """Indices of the oscillatory modes that can be the hunting mode (candidate_modes)."""
        return candidate_modes(self.values)

    def least_damped(self) -> int:
        """Index of the candidate mode with the largest real part; when no mode oscillates (low speed,
        overdamped), of the least-damped non-zero mode below MAX_FREQUENCY_HZ."""
        c = self.candidates()
        if c.size == 0:
            c = np.flatnonzero((self.frequency_hz < MAX_FREQUENCY_HZ) & (np.abs(self.values) > ZERO_EIGENVALUE))
        if c.size == 0:
            raise ValueError(f"no mode below {MAX_FREQUENCY_HZ} Hz")
        return int(c[np.argmax(self.values.real[c])])

    def max_real_nonoscillatory(self) -> float:
        """Largest real part of the real (non-oscillatory, non-zero) eigenvalues (1/s): > 0 means divergence."""
        real = self.values[(self.frequency_hz <= MIN_FREQUENCY_HZ) & (np.abs(self.values) > ZERO_EIGENVALUE)]
        return float(real.real.max()) if real.size else -np.inf


@contextmanager
def linearized_contact(built: BuiltVehicle, contact: ContactLinearization):
    """The wheel–rail elements as the linearization sees them: inside it, quasi-linear about each
    wheelset's y0 in 'describing' mode, unchanged in 'local' mode."""
    with ExitStack() as stack:
        if contact.mode == "describing":
            for w in contact.wheelsets:
                stack.enter_context(built.wheel_rail[w["wheelset"]].quasi_linear(w["y"], contact.amplitude))
        yield


def linearize(built: BuiltVehicle, tolerance: float = NEWTON_TOLERANCE, epsilon: float | None = None) -> LinearSystem:
    """Linear system about the equilibrium stored in the initial state of ``built``.

    epsilon: relative finite-difference step of the numerical Jacobians (Exudyn default 1e-7; the
    wheel–rail element's Jacobian is analytic).
    """
    ss = static_settings(tolerance)
    if epsilon is not None:
        ss.staticSolver.newton.numericalDifferentiation.relativeEpsilon = epsilon
        ss.timeIntegration.newton.numericalDifferentiation.relativeEpsilon = epsilon
    contact = contact_linearization(built)
    with linearized_contact(built, contact):
        M, K, D = built.mbs.ComputeLinearizedSystem(ss)
    free = built.ode2_indices()
    M, K, D = (np.asarray(X)[np.ix_(free, free)] for X in (M, K, D))
    massless = np.array([c.massless for c in built.coordinates])
    return LinearSystem(M, K, D, built.labels(), massless, built.speed, contact)


def eigen(lin: LinearSystem) -> Eigen:
    """Finite eigenvalues (and, lazily, eigenvectors) of the linear system (see module doc)."""
    S = _state_matrix(lin)
    if S is None:   # a massless row without damping (e.g. textbook terms): the generalized pencil
        values = scipy.linalg.eig(*_pencil(lin), right=False)
        return Eigen(values[np.isfinite(values) & (np.abs(values) < 1e12)], lin, lin.labels)
    return Eigen(np.linalg.eigvals(S), lin, lin.labels)


def _state_matrix(lin: LinearSystem) -> np.ndarray | None:
    """state_matrix of the system with d the coordinates whose mass-matrix row and column are zero;
    None when M_mm or D_dd is singular."""
    zero = ~lin.M.any(axis=0) & ~lin.M.any(axis=1)
    d, m = np.flatnonzero(zero), np.flatnonzero(~zero)
    if np.linalg.cond(lin.M[np.ix_(m, m)]) > SINGULAR or (d.size and np.linalg.cond(lin.D[np.ix_(d, d)]) > SINGULAR):
        return None
    return state_matrix(lin.M, lin.D, lin.K, d)


def state_matrix(M: np.ndarray, D: np.ndarray, K: np.ndarray, d) -> np.ndarray:
    """ẋ = S x of M q̈ + D q̇ + K q = 0 for x = (q_m, q̇_m, q_d): d the indices of the massless
    coordinates, whose rows D_dm q̇_m + D_dd q̇_d + K_dm q_m + K_dd q_d = 0 are solved for q̇_d (their
    mass rows are not read), m the others in order."""
    d = np.asarray(d, dtype=int)
    massless = np.zeros(len(M), dtype=bool)
    massless[d] = True
    m = np.flatnonzero(~massless)
    order = np.concatenate([m, d])
    return ordered_state_matrix(M[np.ix_(m, m)], D[np.ix_(order, order)], K[np.ix_(order, order)])


def ordered_state_matrix(M_mm: np.ndarray, D: np.ndarray, K: np.ndarray) -> np.ndarray:
    """state_matrix of D and K in the order (m, d) — the coordinates with mass first — and the mass
    matrix M_mm of those with mass."""
    nm = len(M_mm)
    nd = len(D) - nm
    # q̇_d = Q·(q_m, q̇_m, q_d) from the massless rows
    Q = -np.linalg.solve(D[nm:, nm:], np.hstack([K[nm:, :nm], D[nm:, :nm], K[nm:, nm:]]))
    # q̈_m = −M_mm⁻¹ (K_mm q_m + D_mm q̇_m + K_md q_d + D_md q̇_d)
    forces = np.hstack([K[:nm, :nm], D[:nm, :nm], K[:nm, nm:]]) + D[:nm, nm:] @ Q
    S = np.zeros((2 * nm + nd, 2 * nm + nd))
    S[:nm, nm:2 * nm] = np.eye(nm)
    S[nm:2 * nm] = -np.linalg.solve(M_mm, forces)
    S[2 * nm:] = Q
    return S


def _pencil(lin: LinearSystem) -> tuple[np.ndarray, np.ndarray]:
    """(A, B) of A x = λ B x, x = (q, q̇)."""
    n = len(lin.labels)
    I, Z = np.eye(n), np.zeros((n, n))
    return np.block([[Z, I], [-lin.K, -lin.D]]), np.block([[I, Z], [Z, lin.M]])
