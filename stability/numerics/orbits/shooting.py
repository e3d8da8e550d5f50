"""Periodic orbits by single shooting on the trapezoidal map, their Floquet multipliers, and a start
from a Hopf point.

Unknowns (x0, T) at a fixed V; N fixed steps per period (h = T/N, so the discrete map is smooth in T);
residual r = x_N(x0, T) − x0 and one phase condition, a section c·(x0 − a) = 0 (:class:`Section`).
Newton on [[Φ − I, ∂x_N/∂T], [c, 0]]·(δx, δT) = −(r, c·(x0 − a)), Φ the monodromy of the discrete
map (flow.trapezoidal). Converged when every |r_i| ≤ tolerance·scale_i.

Floquet multipliers: the eigenvalues of Φ at the converged orbit. One of them is the trivial
multiplier 1 of an autonomous orbit, the one whose eigenvector is the flow direction F(x0); its
distance from 1 (``trivial_error``) measures the orbit's accuracy: for a smooth right-hand side
the trapezoidal map is the exact flow of a nearby smooth field, so its orbits keep the multiplier 1
at any step; a kink in F, such as a flange contact or a contact-point jump, makes it an O(h) error.
Near a fold the trivial and the fold's multiplier meet (a 2×2 Jordan block), and an error ε of Φ
moves both by about √ε there. The orbit is stable when every other multiplier lies inside the unit
circle.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from stability.numerics.orbits.flow import Flow, TOLERANCE as STEP_TOLERANCE, single_threaded, trapezoidal
from stability.numerics.orbits.system import System

__all__ = ["Section", "Orbit", "ShootingError", "velocity_section", "flow_section", "periodic_orbit",
           "hopf_start", "floquet", "orbit_from_flow", "TOLERANCE", "MAX_NEWTON", "STEPS"]

TOLERANCE = 1e-8      # shooting residual |x_N − x0| relative to the system's scale
MAX_NEWTON = 15
STEPS = 200           # default steps per period


class ShootingError(RuntimeError):
    """Newton did not converge to a periodic orbit (the message says how far it got)."""


@dataclass(frozen=True)
class Section:
    """The phase condition normal·(x − point) = 0."""

    normal: np.ndarray
    point: np.ndarray

    def __call__(self, x: np.ndarray) -> float:
        return float(self.normal @ (x - self.point))


def velocity_section(index: int, dimension: int, value: float = 0.0) -> Section:
    """x[index] = value: with ``index`` a velocity, the orbit starts at an extreme of its coordinate."""
    normal = np.zeros(dimension)
    normal[index] = 1.0
    point = np.zeros(dimension)
    point[index] = value
    return Section(normal, point)


def flow_section(system: System, x_ref: np.ndarray, speed: float) -> Section:
    """The plane through x_ref orthogonal to the flow there (scaled by the system's scale)."""
    f = np.asarray(system.rhs(x_ref, speed)) / system.scale**2
    return Section(f / np.linalg.norm(f * system.scale), np.array(x_ref, dtype=float))


@dataclass
class Orbit:
    """A periodic orbit: start x0 on the section, period T (s), speed V, N steps, samples (N + 1, n),
    Floquet multipliers (sorted by decreasing modulus, the trivial one removed), the trivial
    multiplier's distance from 1, Newton iterations, the final residual (relative to scale) and the
    monodromy."""

    x0: np.ndarray
    period: float
    speed: float
    steps: int
    trajectory: np.ndarray = field(repr=False)
    multipliers: np.ndarray
    trivial_error: float
    iterations: int
    residual: float
    monodromy: np.ndarray = field(repr=False)
    d_speed: np.ndarray | None = field(default=None, repr=False)

    @property
    def frequency_hz(self) -> float:
        return 1.0 / self.period

    @property
    def max_multiplier(self) -> float:
        """The largest modulus of a nontrivial multiplier."""
        return float(np.abs(self.multipliers[0])) if self.multipliers.size else 0.0

    @property
    def stable(self) -> bool:
        return self.max_multiplier < 1.0


def floquet(monodromy: np.ndarray, direction: np.ndarray, scale: np.ndarray) -> tuple[np.ndarray, float]:
    """(nontrivial multipliers by decreasing modulus, |μ_trivial − 1|) of a monodromy matrix. The
    trivial multiplier is the one whose eigenvector is most nearly parallel to ``direction`` (the
    flow F(x0), in coordinates divided by ``scale``): with slow modes several multipliers lie near
    1, and the nearest to 1 need not be the trivial one."""
    s = np.asarray(scale, dtype=float)
    mu, vectors = np.linalg.eig(monodromy / s[:, None] * s[None, :])     # similar: same multipliers
    f = np.asarray(direction) / s
    alignment = np.abs(vectors.conj().T @ f) / (np.linalg.norm(vectors, axis=0) * np.linalg.norm(f))
    k = int(np.argmax(alignment))
    rest = np.delete(mu, k)
    return rest[np.argsort(-np.abs(rest), kind="stable")], float(abs(mu[k] - 1.0))


def orbit_from_flow(x0, period, speed, steps, flow: Flow, iterations: int, residual: float,
                    scale: np.ndarray) -> Orbit:
    """The Orbit of a converged shooting: the run with sensitivities ``flow`` from x0 over the period."""
    multipliers, trivial = floquet(flow.monodromy, flow.rhs_start, scale)
    return Orbit(np.array(x0, dtype=float), float(period), float(speed), steps, flow.trajectory, multipliers, trivial,
                 iterations, residual, flow.monodromy, flow.d_speed)


@single_threaded
def periodic_orbit(system: System, x0, period: float, speed: float, *, steps: int = STEPS,
                   section: Section | None = None, tolerance: float = TOLERANCE,
                   max_newton: int = MAX_NEWTON) -> Orbit:
    """The periodic orbit near the start (x0, period) at ``speed`` (module doc). section: the phase
    condition (default: flow_section through x0). ShootingError when Newton does not converge;
    FlowError when a period cannot be integrated."""
    x = np.array(x0, dtype=float)
    T = float(period)
    if not (np.isfinite(T) and T > 0):
        raise ValueError(f"period = {period!r}: must be a finite number > 0")
    section = flow_section(system, x, speed) if section is None else section
    n = system.dimension
    history, flow = [], None
    for iteration in range(max_newton + 1):
        flow = trapezoidal(system, x, T, speed, steps, sensitivities=True, tolerance=STEP_TOLERANCE, guide=flow)
        r = flow.end - x
        size = float(np.max(np.abs(r) / system.scale))
        history.append(size)
        if size <= tolerance and abs(section(x)) <= tolerance * float(np.abs(section.normal) @ system.scale):
            return orbit_from_flow(x, T, speed, steps, flow, iteration, size, system.scale)
        if iteration == max_newton:
            break
        A = np.zeros((n + 1, n + 1))
        A[:n, :n] = flow.monodromy - np.eye(n)
        A[:n, n] = flow.d_period
        A[n, :n] = section.normal
        delta = np.linalg.solve(A, -np.append(r, section(x)))
        x, T = x + delta[:n], T + delta[n]
        if not T > 0:
            raise ShootingError(f"Newton drove the period to {T:.4g} s (no orbit near the start)")
    raise ShootingError(f"no periodic orbit within {max_newton} Newton iterations at V = {speed:.6g}: residual "
                        f"{history[0]:.3g} → {history[-1]:.3g} (relative to scale)")


def hopf_start(x_eq, vector, omega: float, epsilon: float, scale=None) -> tuple[np.ndarray, float]:
    """A start on the small orbit near a Hopf point: x0 = x_eq + ε·u, u = Re(v) normalised so that
    max_i |u_i|/scale_i = 1 (scale default ones: the largest component of the deviation is ε×its
    scale), T = 2π/ω; ``vector`` the critical eigenvector, ω its angular frequency (rad/s)."""
    v = np.asarray(vector)
    s = np.ones(v.size) if scale is None else np.asarray(scale, dtype=float)
    v = v * np.exp(-1j * np.angle(v[np.argmax(np.abs(v) / s)]))   # the largest scaled component real
    u = v.real / np.max(np.abs(v.real) / s)
    return np.asarray(x_eq, dtype=float) + epsilon * u, 2 * np.pi / omega
