"""Reduction of the linear system to the paper's 40 states (its eq. 17).

The paper's state is (Ẏ1, Y1, Y2): the 17 DOFs with their velocities and the 6 damper-node
displacements. From the full linear system M q̈ + D q̇ + K q = 0 the remaining coordinates (wheelset
bounce and roll carried by the contact; car-body and frame bounce and pitch) are condensed
statically — their inertia and damping forces neglected, q_s = −K_ss⁻¹·K_sx·x — and the massless
damper nodes, whose rows are first-order (D_dd q̇_d + … = 0), are solved for q̇_d exactly.

Static condensation: the condensed rows, with their own inertia and damping neglected, give
q_s = −K_ss⁻¹(K_sx x + D_sx ẋ) — the velocity term carries e.g. the load transfer of the creep
forces —, and substituted into the other rows
M' = M_xx + M_xs T − D_xs K_ss⁻¹ D_sx,  D' = D_xx + D_xs T − K_xs K_ss⁻¹ D_sx,  K' = K_xx + K_xs T,
T = −K_ss⁻¹ K_sx (terms in the third time derivative dropped).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from stability.numerics.linear import LinearSystem, state_matrix

__all__ = ["StateSpace", "paper_state_space"]


@dataclass(frozen=True)
class StateSpace:
    """ẋ = A x with named states ('d/dt y_w1', …, 'y_w1', …, damper coordinates)."""

    A: np.ndarray
    states: tuple[str, ...]

    def eigenvalues(self) -> np.ndarray:
        return np.linalg.eigvals(self.A)


def paper_state_space(lin: LinearSystem, paper_dofs: dict[str, str]) -> StateSpace:
    """The 40-state (for the 17-DOF vehicle) state matrix of the paper from the full linear system."""
    index = {label: i for i, label in enumerate(lin.labels)}
    m = [index[label] for label in paper_dofs.values()]
    d = list(np.flatnonzero(lin.massless))
    s = [i for i in range(len(lin.labels)) if i not in set(m) | set(d)]
    x = m + d
    Kss = lin.K[np.ix_(s, s)]
    T = -np.linalg.solve(Kss, lin.K[np.ix_(s, x)])     # q_s = T x + S ẋ
    S = -np.linalg.solve(Kss, lin.D[np.ix_(s, x)])

    def block(X, rows, cols):
        return X[np.ix_(rows, cols)]

    M = block(lin.M, x, x) + block(lin.M, x, s) @ T + block(lin.D, x, s) @ S
    D = block(lin.D, x, x) + block(lin.D, x, s) @ T + block(lin.K, x, s) @ S
    K = block(lin.K, x, x) + block(lin.K, x, s) @ T
    nm, nd = len(m), len(d)
    first = state_matrix(M, D, K, np.arange(nm, nm + nd))   # in (q_m, q̇_m, q_d); the paper's: (q̇_m, q_m, q_d)
    order = np.r_[nm:2 * nm, 0:nm, 2 * nm:2 * nm + nd]
    A = first[np.ix_(order, order)]
    names = tuple(paper_dofs)
    states = tuple(f"d/dt {n}" for n in names) + names + tuple(lin.labels[i] for i in d)
    return StateSpace(A, states)
