"""The implicit trapezoidal rule x_{k+1} = x_k + h/2·(F(x_k) + F(x_{k+1})) at a fixed step, and the
exact derivatives of its discrete map.

Each step is solved by simplified Newton with the matrix I − h/2·J at the step's start, to
``tolerance`` × the system's scale in the residual, from the linearly implicit predictor
x_k + h·(I − h/2·J)⁻¹·F(x_k) (Newton's first iterate from x_k; against explicit Euler's it saves ~10 %
of the right-hand sides and, in runs without sensitivities, a third of the Jacobians, which are
renewed where the iteration converges slowly). A ``guide``, a run of the same steps from a nearby
start (a shooting corrector's previous iterate), predicts better: its increment, scaled to the step,
plus its linearized deviation, x_k + (h/h_g)·(g_{k+1} − g_k) + h·(I − h/2·J)⁻¹·J·(x_k − g_k), wrong
only to second order in x − g. With ``sensitivities`` the derivatives of the
end state are propagated with the step (the discrete variational equations, exact for the discrete
map up to the Jacobian's own accuracy):

    (I − h/2·J_{k+1})·Φ_{k+1} = (I + h/2·J_k)·Φ_k                        Φ = ∂x/∂x_0 (the monodromy at the end)
    (I − h/2·J_{k+1})·s_{k+1} = (I + h/2·J_k)·s_k + (F_k + F_{k+1})/(2N)   s = ∂x/∂T, the duration T = N·h
    (I − h/2·J_{k+1})·p_{k+1} = (I + h/2·J_k)·p_k + h/2·(F_V,k + F_V,k+1)  p = ∂x/∂V

with F_V = ∂F/∂V by a forward difference from the step's F (relative step SPEED_STEP: its error,
≈ SPEED_STEP relative, reaches only the continuation's tangent and corrector matrix, not an orbit).
The matrix of the step's end is the next step's Newton matrix, so its LU factors serve both.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
import scipy.linalg
from scipy.linalg import lapack
from threadpoolctl import threadpool_limits

from stability.numerics.orbits.system import System

__all__ = ["Flow", "FlowError", "trapezoidal", "single_threaded", "TOLERANCE", "MAX_ITERATIONS", "SPEED_STEP"]

TOLERANCE = 1e-11       # a step's Newton residual, relative to the system's scale
MAX_ITERATIONS = 12     # simplified-Newton iterations per step before the Jacobian is renewed (then fails)
SPEED_STEP = 1e-7       # relative step of ∂F/∂V (forward difference)


def single_threaded(function):
    """Run ``function`` with the BLAS/LAPACK thread pools limited to one thread: the matrices here
    are small (n ≈ 10–70), and threads that wait for a busy core made a trapezoidal run with
    sensitivities 2.5× slower (68 states) to 20× slower (14 states) on a loaded 2-core machine."""
    @functools.wraps(function)
    def wrapper(*args, **kwargs):
        with threadpool_limits(1):
            return function(*args, **kwargs)
    return wrapper


class FlowError(RuntimeError):
    """A step did not converge, or the system refused a state (its message says which)."""


@dataclass
class Flow:
    """A trapezoidal run over ``duration`` (s): samples (N + 1, n) at times k·h; with sensitivities the
    monodromy (n, n), ∂x_N/∂T and ∂x_N/∂V (n,); F at the start."""

    trajectory: np.ndarray
    monodromy: np.ndarray | None
    d_period: np.ndarray | None
    d_speed: np.ndarray | None
    rhs_start: np.ndarray
    duration: float

    @property
    def end(self) -> np.ndarray:
        return self.trajectory[-1]


@single_threaded
def trapezoidal(system: System, x0, duration: float, speed: float, steps: int, *, sensitivities: bool = False,
                tolerance: float = TOLERANCE, guide: Flow | None = None) -> Flow:
    """Integrate ẋ = F(x, speed) from x0 over ``duration`` in ``steps`` equal steps; ``guide`` a run of
    as many steps from a nearby start, to predict each step from (module doc)."""
    if not (isinstance(steps, (int, np.integer)) and steps > 0):
        raise ValueError(f"steps = {steps!r}: must be an integer > 0")
    if not (np.isfinite(duration) and duration > 0):
        raise ValueError(f"duration = {duration!r}: must be a finite number > 0")
    n, h = system.dimension, duration / steps
    x = np.array(x0, dtype=float)
    if x.shape != (n,) or not np.all(np.isfinite(x)):
        raise ValueError(f"x0: must be {n} finite numbers")
    if guide is not None and guide.trajectory.shape != (steps + 1, n):
        raise ValueError(f"guide: a run of {guide.trajectory.shape[0] - 1} steps, this one has {steps}")
    atol = tolerance * system.scale
    eye = np.eye(n)

    def rhs(y):
        f = system.rhs(y, speed)
        if not np.all(np.isfinite(f)):
            raise FlowError(f"the right-hand side is not finite at t = {k * h:.6g}")
        return f

    def jac(y):
        return system.jacobian(y, speed)

    def rhs_speed(y, f):
        dv = SPEED_STEP * max(abs(speed), 1.0)
        return (system.rhs(y, speed + dv) - f) / dv

    k = 0
    F0 = rhs(x)
    f_start = F0
    J0 = jac(x)
    lu = scipy.linalg.lu_factor(eye - h / 2 * J0)
    fresh = True              # lu belongs to the Jacobian at the current step's start
    out = np.empty((steps + 1, n))
    out[0] = x
    if sensitivities:
        Phi, s, p = eye.copy(), np.zeros(n), np.zeros(n)
        FV0 = rhs_speed(x, F0)
    if guide is not None:
        g, ratio = guide.trajectory, h / (guide.duration / steps)
    for k in range(steps):
        if guide is None:
            x1 = x + h * _lu_solve(lu, F0)
        else:
            x1 = x + ratio * (g[k + 1] - g[k]) + h * _lu_solve(lu, J0 @ (x - g[k]))
        for it in range(2 * MAX_ITERATIONS + 1):
            F1 = rhs(x1)
            G = x1 - x - h / 2 * (F0 + F1)
            if np.all(np.abs(G) <= atol):
                break
            if it == MAX_ITERATIONS:
                if fresh:
                    raise FlowError(f"the trapezoidal step at t = {k * h:.6g} did not converge in {MAX_ITERATIONS} "
                                    f"Newton iterations (step {h:.3g}): a smaller step is needed")
                J0 = jac(x)
                lu, fresh = scipy.linalg.lu_factor(eye - h / 2 * J0), True
            x1 = x1 - _lu_solve(lu, G)
        else:
            raise FlowError(f"the trapezoidal step at t = {k * h:.6g} did not converge (step {h:.3g})")
        if sensitivities:
            J1 = jac(x1)
            lu1 = scipy.linalg.lu_factor(eye - h / 2 * J1)
            B = eye + h / 2 * J0
            FV1 = rhs_speed(x1, F1)
            rhs_columns = np.column_stack([B @ Phi, B @ s + (F0 + F1) / (2 * steps), B @ p + h / 2 * (FV0 + FV1)])
            solved = _lu_solve(lu1, rhs_columns)
            Phi, s, p = solved[:, :n], solved[:, n], solved[:, n + 1]
            J0, lu, FV0, fresh = J1, lu1, FV1, True
        elif it > 3:          # plain integration: renew the Newton matrix when it converges slowly
            J0 = jac(x1)
            lu, fresh = scipy.linalg.lu_factor(eye - h / 2 * J0), True
        else:
            fresh = False
        x, F0 = x1, F1
        out[k + 1] = x
    return Flow(out, Phi if sensitivities else None, s if sensitivities else None, p if sensitivities else None,
                f_start, float(duration))


def _lu_solve(lu, b: np.ndarray) -> np.ndarray:
    """scipy.linalg.lu_solve(lu, b) without its checks and wrapping (LAPACK's getrs: ~3 µs of its
    ~16 µs for one vector at n = 68; a Newton step solves several)."""
    x, info = lapack.dgetrs(*lu, b)
    if info != 0:
        raise ValueError(f"LAPACK getrs: argument {-info} is invalid")
    return x
