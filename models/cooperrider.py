"""The Cooperrider bogie: a small nonlinear hunting benchmark for the periodic-orbit machinery
(stability.numerics.orbits), as a plain numpy model (no Exudyn, no vehicle spec).

A bogie frame with two wheelsets on straight track, the car body fixed in space; conical wheels,
Vermeulen–Johnson creep saturation and a flange modelled as a stiff spring with a dead band. The
hunting (Hopf) bifurcation of the equilibrium x = 0 is subcritical: the branch of small unstable
cycles born there goes to lower speeds, turns at a fold as soon as the flange is reached, and comes
back as stable flange-contact cycles, so that the bogie hunts below its linear critical speed.

Sources
-------
* N. K. Cooperrider, "The hunting behavior of conventional railway trucks", ASME J. Eng. Industry
  94 (1972) 752–762 — the model.
* J. Kaas-Petersen, "Chaos in a railway bogie", Acta Mechanica 61 (1986) 89–107 — the form used
  in bifurcation studies (with H. True), the published Hopf speed 68.66 m/s.
* R. Seydel's collection of bifurcation examples, example "Railway Bogie" (exd10): an attracting
  periodic orbit at v = 70 m/s, decay to the stationary solution at v = 60 m/s.
* The spring topology and most values of the open DTU code DYTSI (its Cooperrider input files);
  B. Hassard's notes on the model (G = 8.08e10 Pa, Kaas-Petersen's 8.08e8 being a misprint).

Status: a reconstructed specification
-------------------------------------
Kaas-Petersen's printed equations and table were not at hand. The equations below follow from a
potential energy and a Rayleigh function over the springs and dampers listed, with the values of
the table below. The model is fully specified and self-consistent, but it is *not* numerically the
published one: its linear critical (Hopf) speed is 53.710 m/s, 14.95 m/s (21.8 %) below the
published 68.66 m/s. At least one convention differs (a frame yaw restraint, the creep
normalisation, or springs per side vs per axle are the likely candidates). Treat it as a benchmark
with a subcritical, flange-limited branch, not as a reproduction of the published numbers.

State and equations
-------------------
q = (q1 … q7): front wheelset lateral y1 (m), yaw ψ1 (rad); rear wheelset lateral y2, yaw ψ2;
frame lateral (m), yaw, roll (rad); x = (q, q̇), 14 first-order equations; the parameter is the
speed V (m/s).

Creepages of a wheelset's right wheel (the left wheel's longitudinal creepage has the opposite
sign), y, ψ the wheelset's lateral displacement and yaw:

    ξx = a·ψ̇/V + λ·y/r0,        ξy = ẏ/V − ψ

Vermeulen–Johnson saturation, per wheel:

    ξR = √((ξx/ψc)² + (ξy/φc)²),  u = G·π·a_e·b_e·ξR/(μN)
    F_R = μN·(u − u²/3 + u³/27) for u < 3,  μN for u ≥ 3
    Fx = F_R·(ξx/ψc)/ξR,  Fy = F_R·(ξy/φc)/ξR

Linearised: Fx = f11·ξx, Fy = f22·ξy with f11 = Gπa_e b_e/ψc = 1.2105e7 N, f22 = Gπa_e b_e/φc =
1.0893e7 N. F_R has a |ξ|ξ term at ξ = 0 (not smooth there; its Jacobian at ξ = 0 is the linear one).

Flange force per wheelset: F_T(y) = k0·(y − δ·sgn y) for |y| > δ, else 0 (a kink at |y| = δ).

Spring deflections: e1 = q1 − q5 − b·q6 − h1·q7, e3 = q3 − q5 + b·q6 − h1·q7, es = q5 − h2·q7.

    m_w  q1'' = −2 k1 e1 − 2 Fy1 − F_T(q1)
    I_w  q2'' = −2 k2 d1² (q2 − q6) − 2 a Fx1
    m_w  q3'' = −2 k1 e3 − 2 Fy2 − F_T(q3)
    I_w  q4'' = −2 k2 d1² (q4 − q6) − 2 a Fx2
    m_f  q5'' =  2 k1 (e1 + e3) − 2 k4 es − 2 D2 es'
    I_fz q6'' =  2 k1 b (e1 − e3) + 2 k2 d1² (q2 + q4 − 2 q6)
    I_fx q7'' =  2 k1 h1 (e1 + e3) + 2 h2 (k4 es + D2 es') − (4 k3 d1² + 2 k5 d2²) q7 − 2 D1 d2² q7'

Fy1, Fx1 are the creep forces of a front-wheelset wheel (lateral, longitudinal), Fy2, Fx2 the rear's.

Parameters (SI; the fields of :class:`Parameters`)
--------------------------------------------------
=========  ==============================================  ===========  =========
field      meaning                                          value        unit
=========  ==============================================  ===========  =========
m_w        wheelset mass                                    1022         kg
I_w        wheelset yaw inertia                             678          kg·m²
m_f        frame mass                                       2918.9       kg
I_fz       frame yaw inertia                                6780         kg·m²
I_fx       frame roll inertia (assumed = I_fz)              6780         kg·m²
a          half gauge (contact points)                      0.7163       m
b          half wheelbase                                   1.074        m
d1         lateral arm of the primary springs               0.620        m
d2         lateral arm of the secondary springs             0.680        m
h1         height of the primary springs over frame CG      0.0762       m
h2         height of the secondary springs over frame CG    0.6584       m
r0         nominal rolling radius                           0.4572       m
lam        conicity λ                                       0.05         –
delta      flange clearance δ                               0.0091       m
k0         flange stiffness                                 1.823e7      N/m
k1         primary lateral stiffness, per side              1.823e6      N/m
k2         primary longitudinal stiffness, per side         3.646e6      N/m
k3         primary vertical stiffness, per side             3.646e6      N/m
k4         secondary lateral stiffness, per side            1.823e5      N/m
k5         secondary vertical stiffness, per side           3.333e5      N/m
D1         secondary vertical damping, per side             2.0e4        N·s/m
D2         secondary lateral damping, per side              2.92e4       N·s/m
mu         friction coefficient μ                           0.15         –
N          wheel load (assumed)                             6.66e4       N
GPab       G·π·a_e·b_e (G = 8.08e10 Pa, a_e = 6.578 mm,     6.563e6      N
           b_e = 3.934 mm)
psi_c      creep normalisation ψc (longitudinal)            0.54219      –
phi_c      creep normalisation φc (lateral)                 0.60252      –
=========  ==============================================  ===========  =========

Results (``python models/cooperrider.py``; 200 trapezoidal steps per period)
---------------------------------------------------------------------------
* Hopf speed 53.710 m/s at 3.145 Hz (the linearization at x = 0, brentq on the largest real part).
* Subcritical: the small unstable cycles go to lower speeds and turn at a fold at 52.0105 m/s
  (3.008 Hz, max |q1| = 9.19 mm, 0.09 mm into the flange): the fold is where the cycles first reach
  the flange. Above it the stable flange-contact cycles: at 60 m/s max |q1| = 10.34 mm at 3.454 Hz,
  largest nontrivial Floquet multiplier |μ| = 0.432 (a complex pair).
* Steps per period 100 / 200 / 400 / 800 / 1600: fold 52.00982 / 52.01055 / 52.01072 / 52.01072 /
  52.01071 m/s (second order down to a floor of ≈ 1e-5 m/s), 9.195 / 9.193 / 9.187 / 9.182 / 9.184
  mm (±7 µm, no trend); at 60 m/s 3.453047 / 3.453942 / 3.454109 / 3.454175 / 3.454187 Hz against
  the flow's 3.4541910 Hz: error × N² 11.4 / 9.9 / 13.1 / 10.3 / 9.6 Hz, second order with a
  coefficient that the flange's kinks move (Numerics below), so the differences do not fall a clean
  4× (5.4, 2.5, 5.3). The small cycles below the flange are smooth: there they fall 4.000×.
* Brute force (scipy LSODA, rtol 1e-9, tests/test_cooperrider.py): at 60 m/s from 1 mm the motion
  settles on a cycle of 10.3406 mm, 3.454191 Hz (the 200-step orbit 9e-5 and 7.2e-5 relative
  below); from the fold's orbit the cycle survives at 1.003 × the fold speed (9.4704 mm against the
  orbit's 9.4698) and decays to rest at 0.997 × (at 0.155 s⁻¹ in the end, the linearization's rate
  0.157 s⁻¹); the monodromy of the flow by finite differences has |μ| = 0.4315.

Numerics: the flange's kink makes the fixed-step trapezoidal map only piecewise smooth. The stable
cycles cross |y| = δ eight times a period, and a step with a kink inside errs by O(h²) instead of
O(h³), by an amount that depends on where in the step the kink falls: the period stays second order,
but its coefficient changes with the grid's phase (at 60 m/s and 200 steps a start half a step along
moves the frequency by −8.8e-5 Hz, a third of its error; on the smooth small cycles by 1e-12). The
trivial multiplier is off 1 by O(h), also with a phase-dependent coefficient (at 200 steps 0.0044 at
60 m/s and 0.0001–0.034 along the flange branch, instead of the shooting tolerance of a smooth
field), and within ≈ 0.06 mm of the fold's amplitude the fold's own multiplier (≈ 1) jumps by
±0.05 as samples cross |y| = δ: there the stable flag is noise. The fold is therefore located again
on a fine branch (:func:`refine_fold`, fixed arclength step 0.01).
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
import time
from dataclasses import dataclass, field


import numpy as np
import scipy.optimize

from stability.numerics.orbits import (Branch, ContinuationOptions, FunctionSystem, Orbit, branch_from_hopf,
                                       continue_branch, periodic_orbit)

__all__ = ["Parameters", "DEFAULT", "NAMES", "SCALE", "STEPS", "STABLE_SPEED", "matrices", "creep_forces",
           "flange_force", "rhs", "fast_functions", "jacobian", "linear_jacobian", "max_real_part", "HopfPoint",
           "hopf_point", "amplitude", "system", "continuation_options", "HOPF_EPSILON", "hopf_branch", "fold_index",
           "FoldPoint", "FOLD_DS", "refine_fold", "orbit_at", "summary", "main"]

NAMES = ["y1", "psi1", "y2", "psi2", "y_frame", "psi_frame", "phi_frame",
         "y1_dot", "psi1_dot", "y2_dot", "psi2_dot", "y_frame_dot", "psi_frame_dot", "phi_frame_dot"]
SCALE = np.array([1e-2] * 7 + [1e-1] * 7)      # m or rad; m/s or rad/s (hunting at ≈ 3 Hz, ≈ 10 mm)
STEPS = 200                                    # trapezoidal steps per period (see the module doc)
STABLE_SPEED = 60.0                            # m/s: where the stable branch is reported


def _p(value, unit, meaning):
    return field(default=value, metadata={"unit": unit, "meaning": meaning})


@dataclass(frozen=True)
class Parameters:
    """The model's parameters (SI, the module doc's table)."""

    m_w: float = _p(1022.0, "kg", "wheelset mass")
    I_w: float = _p(678.0, "kg·m²", "wheelset yaw inertia")
    m_f: float = _p(2918.9, "kg", "frame mass")
    I_fz: float = _p(6780.0, "kg·m²", "frame yaw inertia")
    I_fx: float = _p(6780.0, "kg·m²", "frame roll inertia (assumed)")
    a: float = _p(0.7163, "m", "half gauge")
    b: float = _p(1.074, "m", "half wheelbase")
    d1: float = _p(0.620, "m", "lateral arm of the primary springs")
    d2: float = _p(0.680, "m", "lateral arm of the secondary springs")
    h1: float = _p(0.0762, "m", "height of the primary springs over the frame CG")
    h2: float = _p(0.6584, "m", "height of the secondary springs over the frame CG")
    r0: float = _p(0.4572, "m", "nominal rolling radius")
    lam: float = _p(0.05, "-", "conicity")
    delta: float = _p(0.0091, "m", "flange clearance")
    k0: float = _p(1.823e7, "N/m", "flange stiffness")
    k1: float = _p(1.823e6, "N/m", "primary lateral stiffness, per side")
    k2: float = _p(3.646e6, "N/m", "primary longitudinal stiffness, per side")
    k3: float = _p(3.646e6, "N/m", "primary vertical stiffness, per side")
    k4: float = _p(1.823e5, "N/m", "secondary lateral stiffness, per side")
    k5: float = _p(3.333e5, "N/m", "secondary vertical stiffness, per side")
    D1: float = _p(2.0e4, "N·s/m", "secondary vertical damping, per side")
    D2: float = _p(2.92e4, "N·s/m", "secondary lateral damping, per side")
    mu: float = _p(0.15, "-", "friction coefficient")
    N: float = _p(6.66e4, "N", "wheel load (assumed)")
    GPab: float = _p(6.563e6, "N", "G·π·a_e·b_e")
    psi_c: float = _p(0.54219, "-", "creep normalisation, longitudinal")
    phi_c: float = _p(0.60252, "-", "creep normalisation, lateral")

    @property
    def f11(self) -> float:
        """Linear longitudinal creep coefficient (N)."""
        return self.GPab / self.psi_c

    @property
    def f22(self) -> float:
        """Linear lateral creep coefficient (N)."""
        return self.GPab / self.phi_c


DEFAULT = Parameters()


def matrices(p: Parameters = DEFAULT) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(M, K, D) of the suspension: M q'' + D q' + K q = creep and flange forces."""
    M = np.diag([p.m_w, p.I_w, p.m_w, p.I_w, p.m_f, p.I_fz, p.I_fx])
    e1 = np.array([1, 0, 0, 0, -1, -p.b, -p.h1])        # the deflections as rows over q
    e3 = np.array([0, 0, 1, 0, -1, p.b, -p.h1])
    es = np.array([0, 0, 0, 0, 1, 0, -p.h2])
    yaw1 = np.array([0, 1, 0, 0, 0, -1, 0.0])
    yaw2 = np.array([0, 0, 0, 1, 0, -1, 0.0])
    roll = np.array([0, 0, 0, 0, 0, 0, 1.0])
    K = (2 * p.k1 * (np.outer(e1, e1) + np.outer(e3, e3)) + 2 * p.k4 * np.outer(es, es)
         + 2 * p.k2 * p.d1**2 * (np.outer(yaw1, yaw1) + np.outer(yaw2, yaw2))
         + (4 * p.k3 * p.d1**2 + 2 * p.k5 * p.d2**2) * np.outer(roll, roll))
    D = 2 * p.D2 * np.outer(es, es) + 2 * p.D1 * p.d2**2 * np.outer(roll, roll)
    return M, K, D


def creep_forces(xi_x: float, xi_y: float, p: Parameters = DEFAULT) -> tuple[float, float]:
    """(Fx, Fy) of one wheel, Vermeulen–Johnson, written as in the module doc."""
    nx, ny = xi_x / p.psi_c, xi_y / p.phi_c
    xi_r = math.hypot(nx, ny)
    if xi_r == 0.0:
        return 0.0, 0.0
    u = p.GPab * xi_r / (p.mu * p.N)
    F_R = p.mu * p.N * (u - u**2 / 3 + u**3 / 27) if u < 3 else p.mu * p.N
    return F_R * nx / xi_r, F_R * ny / xi_r


def flange_force(y: float, p: Parameters = DEFAULT) -> float:
    return p.k0 * (y - p.delta * np.sign(y)) if abs(y) > p.delta else 0.0


def rhs(x, V: float, p: Parameters = DEFAULT) -> np.ndarray:
    """ẋ of the equations of the module doc, written out (the reference; system() uses the same
    equations in a faster form, :func:`fast_functions`)."""
    q, qd = np.asarray(x[:7], dtype=float), np.asarray(x[7:], dtype=float)
    e1 = q[0] - q[4] - p.b * q[5] - p.h1 * q[6]
    e3 = q[2] - q[4] + p.b * q[5] - p.h1 * q[6]
    es = q[4] - p.h2 * q[6]
    es_d = qd[4] - p.h2 * qd[6]
    Fx1, Fy1 = creep_forces(p.a * qd[1] / V + p.lam * q[0] / p.r0, qd[0] / V - q[1], p)
    Fx2, Fy2 = creep_forces(p.a * qd[3] / V + p.lam * q[2] / p.r0, qd[2] / V - q[3], p)
    acc = np.array([
        (-2 * p.k1 * e1 - 2 * Fy1 - flange_force(q[0], p)) / p.m_w,
        (-2 * p.k2 * p.d1**2 * (q[1] - q[5]) - 2 * p.a * Fx1) / p.I_w,
        (-2 * p.k1 * e3 - 2 * Fy2 - flange_force(q[2], p)) / p.m_w,
        (-2 * p.k2 * p.d1**2 * (q[3] - q[5]) - 2 * p.a * Fx2) / p.I_w,
        (2 * p.k1 * (e1 + e3) - 2 * p.k4 * es - 2 * p.D2 * es_d) / p.m_f,
        (2 * p.k1 * p.b * (e1 - e3) + 2 * p.k2 * p.d1**2 * (q[1] + q[3] - 2 * q[5])) / p.I_fz,
        (2 * p.k1 * p.h1 * (e1 + e3) + 2 * p.h2 * (p.k4 * es + p.D2 * es_d)
         - (4 * p.k3 * p.d1**2 + 2 * p.k5 * p.d2**2) * q[6] - 2 * p.D1 * p.d2**2 * qd[6]) / p.I_fx,
    ])
    return np.concatenate([qd, acc])


def fast_functions(p: Parameters = DEFAULT):
    """(f(x, V), J(x, V)): ẋ as :func:`rhs` and its analytic Jacobian, for the orbit machinery.

    Per wheel F = Gπa_e b_e·h(u)·ν with ν = (ξx/ψc, ξy/φc), u = Gπa_e b_e|ν|/(μN), h(u) = 1 − u/3 +
    u²/27 (u < 3) or 1/u (u ≥ 3) — F_R/u; h is C¹ at u = 3. ∂F/∂ν = Gπa_e b_e·(h·I + h'(u)·c·ν νᵀ/|ν|),
    c = Gπa_e b_e/(μN), whose second term vanishes at ν = 0 (where the |ξ|ξ term is not twice
    differentiable). The flange's stiffness k0 enters the Jacobian for |y| > δ."""
    M, K, D = matrices(p)
    minv = 1 / np.diag(M)
    KD = -np.hstack([K, D]) * minv[:, None]
    f_c, c = p.GPab, p.GPab / (p.mu * p.N)
    gx, gy, ax = p.lam / (p.r0 * p.psi_c), 1 / p.phi_c, p.a / p.psi_c
    k0, delta, a = p.k0, p.delta, p.a
    J_springs = np.zeros((14, 14))
    J_springs[:7, 7:] = np.eye(7)
    J_springs[7:] = KD

    def f(x, V):
        out = np.empty(14)
        out[:7] = x[7:]
        acc = KD @ x
        xl = x.tolist()
        for i, j in ((0, 1), (2, 3)):
            y, psi, yd, psid = xl[i], xl[j], xl[i + 7], xl[j + 7]
            nx = gx * y + ax * psid / V
            ny = gy * (yd / V - psi)
            u = c * math.sqrt(nx * nx + ny * ny)
            h = f_c * (1 - u / 3 + u * u / 27 if u < 3.0 else 1 / u)
            flange = k0 * (y - math.copysign(delta, y)) if abs(y) > delta else 0.0
            acc[i] -= (2 * h * ny + flange) * minv[i]
            acc[j] -= 2 * a * h * nx * minv[j]
        out[7:] = acc
        return out

    def J(x, V):
        out = J_springs.copy()
        xl = x.tolist()
        for i, j in ((0, 1), (2, 3)):
            y, psi, yd, psid = xl[i], xl[j], xl[i + 7], xl[j + 7]
            nx = gx * y + ax * psid / V
            ny = gy * (yd / V - psi)
            rho = math.sqrt(nx * nx + ny * ny)
            u = c * rho
            if u < 3.0:
                h, dh = 1 - u / 3 + u * u / 27, -1 / 3 + 2 * u / 27
            else:
                h, dh = 1 / u, -1 / (u * u)
            g = dh * c / rho if rho > 0 else 0.0
            xx, xy, yy = f_c * (h + g * nx * nx), f_c * g * nx * ny, f_c * (h + g * ny * ny)
            ri, rj = 7 + i, 7 + j
            for col, d in ((i, gx), (j + 7, ax / V)):            # ∂νx/∂(y, ψ̇)
                out[ri, col] -= 2 * xy * d * minv[i]
                out[rj, col] -= 2 * a * xx * d * minv[j]
            for col, d in ((i + 7, gy / V), (j, -gy)):           # ∂νy/∂(ẏ, ψ)
                out[ri, col] -= 2 * yy * d * minv[i]
                out[rj, col] -= 2 * a * xy * d * minv[j]
            if abs(y) > delta:
                out[ri, i] -= k0 * minv[i]
        return out

    return f, J


def jacobian(x, V: float, p: Parameters = DEFAULT) -> np.ndarray:
    """The analytic ∂ẋ/∂x of the nonlinear model."""
    return fast_functions(p)[1](np.asarray(x, dtype=float), V)


def linear_jacobian(V: float, p: Parameters = DEFAULT) -> np.ndarray:
    """The state matrix of the linearized model at x = 0: the suspension and the linear creep forces
    Fx = f11·ξx, Fy = f22·ξy (built from the creepages directly, not from the nonlinear code)."""
    M, K, D = matrices(p)
    K, D = K.copy(), D.copy()
    for i, j in ((0, 1), (2, 3)):        # −2 f22 (ẏ/V − ψ) on y; −2 a f11 (a ψ̇/V + λ y/r0) on ψ
        D[i, i] += 2 * p.f22 / V
        K[i, j] -= 2 * p.f22
        D[j, j] += 2 * p.a**2 * p.f11 / V
        K[j, i] += 2 * p.a * p.f11 * p.lam / p.r0
    Minv = np.linalg.inv(M)
    return np.block([[np.zeros((7, 7)), np.eye(7)], [-Minv @ K, -Minv @ D]])


def max_real_part(V: float, p: Parameters = DEFAULT) -> float:
    return float(np.linalg.eigvals(linear_jacobian(V, p)).real.max())


@dataclass(frozen=True)
class HopfPoint:
    """The linear critical speed (m/s), the critical eigenvalue's ω (rad/s) and eigenvector."""

    speed: float
    omega: float
    vector: np.ndarray = field(repr=False)

    @property
    def frequency_hz(self) -> float:
        return self.omega / (2 * np.pi)


def hopf_point(p: Parameters = DEFAULT, speeds=np.arange(5.0, 300.0, 1.0)) -> HopfPoint:
    """The lowest speed where the linearized model's largest real part crosses zero: the first sign
    change on the grid ``speeds``, refined by brentq to 1e-10 m/s."""
    values = [max_real_part(v, p) for v in speeds]
    for lo, hi, a, b in zip(speeds, speeds[1:], values, values[1:]):
        if a < 0 <= b:
            V = scipy.optimize.brentq(max_real_part, lo, hi, args=(p,), xtol=1e-10, rtol=1e-15)
            break
    else:
        raise ValueError(f"the linearized model is stable or unstable throughout {speeds[0]:g}–{speeds[-1]:g} m/s")
    lam, vectors = np.linalg.eig(linear_jacobian(V, p))
    k = int(np.argmax(lam.real + 1e-9 * np.sign(lam.imag)))       # the one with ω > 0
    return HopfPoint(float(V), float(abs(lam[k].imag)), vectors[:, k])


def amplitude(trajectory: np.ndarray) -> float:
    """The largest |q1| (front wheelset lateral, m) over an orbit's samples."""
    return float(np.max(np.abs(trajectory[:, 0])))


def system(p: Parameters = DEFAULT) -> FunctionSystem:
    f, J = fast_functions(p)
    return FunctionSystem(f, 14, J, names=list(NAMES), scale=SCALE.copy(), amplitude_function=amplitude)


def continuation_options(hopf_speed: float, top_speed: float = STABLE_SPEED, steps: int = STEPS,
                         max_points: int = 150) -> ContinuationOptions:
    """From the Hopf point down to the fold and up the stable branch past ``top_speed``."""
    return ContinuationOptions(ds=0.1, ds_min=1e-4, ds_max=0.5, speed_range=(0.75 * hopf_speed, top_speed + 1.0),
                               max_points=max_points, steps=steps)


# the start's ε: branch_from_hopf puts the largest deviation component at ε (the critical vector's
# largest component is a velocity): ≈ 0.05 mm of y1; a version that takes ε in units of the
# system's scale (0.1 m/s there) starts at ≈ 5 µm. Either is well inside the small-cycle regime and
# far enough from the Hopf point that the first orbit's multiplier is clearly > 1.
HOPF_EPSILON = 1e-3


def hopf_branch(p: Parameters = DEFAULT, *, steps: int = STEPS, top_speed: float = STABLE_SPEED,
                hopf: HopfPoint | None = None, options: ContinuationOptions | None = None,
                progress=None) -> Branch:
    """The branch born at the Hopf point: down to the fold, up the stable flange-contact branch."""
    hopf = hopf or hopf_point(p)
    options = options or continuation_options(hopf.speed, top_speed, steps)
    return branch_from_hopf(system(p), np.zeros(14), hopf.speed, hopf.vector, hopf.omega, HOPF_EPSILON,
                            options=options, progress=progress)


def fold_index(branch: Branch) -> int:
    """The index of the first orbit after the (first) fold."""
    folds = branch.special("fold")
    if not folds:
        raise ValueError("the branch has no fold")
    return folds[0].index + 1


@dataclass
class FoldPoint:
    """The fold located on a fine branch: speed (m/s), amplitude (max |q1|, m), frequency (Hz);
    ``orbit`` the stable-side (larger) orbit nearest to it, ``branch`` the fine branch."""

    speed: float
    amplitude: float
    frequency_hz: float
    converged: bool
    orbit: Orbit = field(repr=False)
    branch: Branch = field(repr=False)


FOLD_DS = 0.01          # the fine branch's arclength step: ≈ 0.03 mm of max |q1| per orbit at the fold
MAX_FOLD_ROUNDS = 6     # fine branches of ``points`` orbits each, at most


def refine_fold(branch: Branch, p: Parameters = DEFAULT, *, ds: float = FOLD_DS,
                points: int | None = None) -> FoldPoint:
    """The fold again, from the branch's orbit next to it at a fixed small step ds (the coarse
    branch may step across the fold, whose region is only ≈ 0.2 mm of amplitude wide, and the
    flange's kink can keep the secant from converging there: then the fold is interpolated over the
    coarse bracket). Both sides of the fold have their speed decreasing towards it: direction −1.
    The lowest-speed fold of the fine branch is the fold (noise of the kink aside there is one).
    points: the fine branch's length, by default 8 past the coarse fold's estimate (an orbit moves
    max |q1| by ≈ 2.4·ds × its scale)."""
    coarse = branch.special("fold")
    if not coarse:
        raise ValueError("the branch has no fold")
    i = coarse[0].index
    start = min(branch.orbits[i:i + 2], key=lambda o: abs(amplitude(o.trajectory) - coarse[0].amplitude))
    if points is None:
        points = 8 + int(np.ceil(abs(amplitude(start.trajectory) - coarse[0].amplitude) / (2.4 * ds * SCALE[0])))
    lo, hi = branch.speeds.min(), branch.speeds.max()
    options = ContinuationOptions(ds=ds, ds_min=ds / 100, ds_max=ds, speed_range=(lo - 1.0, hi), max_points=points,
                                  steps=start.steps)
    fine = Branch()
    for _ in range(MAX_FOLD_ROUNDS):          # on until the fold is passed (an interpolated coarse fold may be far)
        part = continue_branch(system(p), start, direction=-1, options=options)
        offset = len(fine.orbits) - (1 if fine.orbits else 0)
        fine.orbits += part.orbits[1:] if fine.orbits else part.orbits
        fine.amplitudes += part.amplitudes[1:] if fine.amplitudes else part.amplitudes
        fine.points += [dataclasses.replace(q, index=q.index + offset) for q in part.points if q.kind != "end"]
        fine.end_reason, fine.end_kind = part.end_reason, part.end_kind
        if fine.special("fold") or len(part.orbits) < points:       # passed it, or the branch ended
            break
        start = part.orbits[-1]
    folds = fine.special("fold")
    if not folds:
        raise ValueError(f"no fold within {len(fine.orbits)} orbits at ds = {ds} from V = {start.speed:.6g}: "
                         f"{fine.end_reason}")
    f = min(folds, key=lambda q: q.speed)
    larger = [(a, o) for o, a in zip(fine.orbits, fine.amplitudes) if a > f.amplitude]
    orbit = min(larger, key=lambda t: t[0])[1] if larger else fine.orbits[0]
    return FoldPoint(f.speed, f.amplitude, f.frequency_hz, f.converged, orbit, fine)


def orbit_at(branch: Branch, speed: float, *, stable: bool = True, p: Parameters = DEFAULT,
             steps: int | None = None) -> Orbit:
    """The periodic orbit at ``speed`` on the stable part (after the fold) or the unstable part
    (before it), by Newton from the branch's orbit nearest in speed on that part."""
    k = fold_index(branch)
    part = branch.orbits[k:] if stable else branch.orbits[:k]
    start = min(part, key=lambda o: abs(o.speed - speed))
    return periodic_orbit(system(p), start.x0, start.period, speed, steps=steps or start.steps)


def summary(p: Parameters = DEFAULT, *, steps: int = STEPS, stable_speed: float = STABLE_SPEED) -> dict:
    """The benchmark's numbers (speeds m/s, amplitudes mm of max |q1|, frequencies Hz)."""
    t0 = time.perf_counter()
    hopf = hopf_point(p)
    t1 = time.perf_counter()
    branch = hopf_branch(p, steps=steps, top_speed=stable_speed, hopf=hopf)
    t2 = time.perf_counter()
    coarse = branch.special("fold")
    fold = refine_fold(branch, p) if coarse else None
    t3 = time.perf_counter()
    out = {"model": "Cooperrider bogie (reconstructed specification)", "steps_per_period": steps,
           "hopf_speed_ms": hopf.speed, "hopf_frequency_hz": hopf.frequency_hz,
           "published_hopf_speed_ms": 68.66, "hopf_minus_published_ms": hopf.speed - 68.66,
           "subcritical": bool(fold is not None and fold.speed < hopf.speed),
           "fold_speed_ms": fold.speed if fold else None,
           "fold_amplitude_mm": 1e3 * fold.amplitude if fold else None,
           "fold_frequency_hz": fold.frequency_hz if fold else None,
           "fold_located": bool(fold.converged) if fold else None,
           "coarse_fold_speed_ms": coarse[0].speed if coarse else None,
           "branch_orbits": len(branch.orbits), "branch_end": branch.end_reason,
           "lowest_stable_speed_ms": branch.lowest_stable_speed()}
    if fold is not None and stable_speed > fold.speed:
        orbit = orbit_at(branch, stable_speed, p=p, steps=steps)
        out.update({"stable_speed_ms": stable_speed,
                    "stable_amplitude_mm": 1e3 * amplitude(orbit.trajectory),
                    "stable_frequency_hz": orbit.frequency_hz,
                    "stable_max_multiplier": orbit.max_multiplier,
                    "stable_multipliers_abs": [float(abs(m)) for m in orbit.multipliers[:4]],
                    "stable_trivial_error": orbit.trivial_error})
    t4 = time.perf_counter()
    out["seconds"] = {"hopf": t1 - t0, "branch": t2 - t1, "fold": t3 - t2, "stable_orbit": t4 - t3, "total": t4 - t0}
    return out


def _table(s: dict) -> str:
    rows = [("Hopf speed (linearization)", f"{s['hopf_speed_ms']:.4f} m/s  ({s['hopf_frequency_hz']:.4f} Hz)"),
            ("published (Kaas-Petersen)", f"68.66 m/s  (this model: {s['hopf_minus_published_ms']:+.2f} m/s)"),
            ("fold (stable cycles from)", f"{s['fold_speed_ms']:.4f} m/s, max|q1| {s['fold_amplitude_mm']:.3f} mm, "
                                          f"{s['fold_frequency_hz']:.4f} Hz"
             if s["fold_speed_ms"] is not None else "none found")]
    if "stable_speed_ms" in s:
        rows.append((f"stable cycle at {s['stable_speed_ms']:g} m/s",
                     f"max|q1| {s['stable_amplitude_mm']:.3f} mm, {s['stable_frequency_hz']:.4f} Hz, "
                     f"max |μ| {s['stable_max_multiplier']:.4f}"))
    rows.append(("branch", f"{s['branch_orbits']} orbits, {s['steps_per_period']} steps/period; {s['branch_end']}"))
    rows.append(("time", f"{s['seconds']['total']:.1f} s"))
    width = max(len(r[0]) for r in rows)
    return "\n".join(f"{a:<{width}}  {b}" for a, b in rows)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description="The Cooperrider bogie: Hopf point, fold, stable hunting branch.")
    parser.add_argument("--json", action="store_true", help="print a JSON object")
    parser.add_argument("--steps", type=int, default=STEPS, help="trapezoidal steps per period")
    parser.add_argument("--speed", type=float, default=STABLE_SPEED, help="speed (m/s) on the stable branch")
    parser.add_argument("--convergence", action="store_true", help="also at half and double the steps")
    args = parser.parse_args(argv)
    s = summary(steps=args.steps, stable_speed=args.speed)
    if args.convergence:
        s["convergence"] = [{k: v for k, v in summary(steps=n, stable_speed=args.speed).items()
                             if k in ("steps_per_period", "fold_speed_ms", "fold_amplitude_mm", "fold_frequency_hz",
                                      "stable_amplitude_mm", "stable_frequency_hz", "stable_max_multiplier")}
                            for n in (args.steps // 2, 2 * args.steps)]
    if args.json:
        print(json.dumps(s, indent=2))
    else:
        print(_table(s))
        for c in s.get("convergence", []):
            print(f"  {c['steps_per_period']:4d} steps/period: fold {c['fold_speed_ms']:.5f} m/s "
                  f"{c['fold_amplitude_mm']:.4f} mm; at {args.speed:g} m/s {c['stable_amplitude_mm']:.4f} mm "
                  f"{c['stable_frequency_hz']:.5f} Hz")
    return 0


if __name__ == "__main__":
    sys.exit(main())
