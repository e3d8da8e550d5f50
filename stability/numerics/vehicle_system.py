"""A built vehicle as a first-order system ẋ = F(x, V) for the periodic-orbit machinery
(stability.numerics.orbits): the same Exudyn system, force elements and contact table as the
equilibrium and the time integration.

State x = (q_m, q̇_m, q_d): the free coordinates with mass (m, rad), their velocities, and the
massless damper nodes' coordinates (their velocities are not states). F is evaluated by Exudyn's
own residual, M(q) q̈ = f(q, q̇) (``MainSolverImplicitSecondOrder.ComputeODE2RHS`` on the current
configuration; the constrained coordinates stay at the values the system holds). The massless rows
f_d = 0 are linear in q̇_d (linear dampers): q̇_d = D_dd⁻¹ f_d(q, q̇_m, 0), with the damping matrix
D = −∂f/∂q̇ constant in those rows, and f_m then takes its −D_md q̇_d. The Jacobian comes from Exudyn's
``ComputeJacobianODE2RHS`` (K = −∂f/∂q, D = −∂f/∂q̇; the elements' own analytic Jacobians) through
stability.numerics.linear.ordered_state_matrix, the same reduction as the eigenvalues; the variation of M(q)
with the small rotation angles times q̈ is left out (below 1e-4 of the stiffness terms in hunting).

A state whose wheelset leaves the contact table raises FlowError (the orbit machinery ends the branch
there with the reason).
"""
from __future__ import annotations

import exudyn as exu
import numpy as np
from scipy.linalg import lapack

from vehicle.builder import BuiltVehicle

from stability.numerics.equilibrium import in_flange
from stability.numerics.linear import ordered_state_matrix
from stability.numerics.orbits import FlowError

__all__ = ["VehicleSystem", "DISPLACEMENT_SCALE", "FREQUENCY_SCALE_HZ"]

DISPLACEMENT_SCALE = 1e-3      # m or rad: the scale of a coordinate (tolerances are relative to it)
FREQUENCY_SCALE_HZ = 4.0       # velocities are scaled by DISPLACEMENT_SCALE·2π·this


class VehicleSystem:
    """``built`` (a BuiltVehicle) at lateral air velocity U_y (m/s) as a System (module doc).
    The constrained coordinates are those of the system's initial configuration."""

    def __init__(self, built: BuiltVehicle, U_y: float = 0.0):
        self.built, self.U_y = built, float(U_y)
        if built.wheel_rail_set is not None:   # the orbits' many right-hand sides and Jacobians: the compiled kernel
            built.wheel_rail_set.fast = True
        mbs = built.mbs
        self.free = built.ode2_indices()
        massless = np.array([c.massless for c in built.coordinates])
        self.m, self.d = np.flatnonzero(~massless), np.flatnonzero(massless)
        nm, nd = self.m.size, self.d.size
        self.dimension = 2 * nm + nd
        labels = built.labels()
        self.names = ([labels[i] for i in self.m] + [labels[i] + "_t" for i in self.m] + [labels[i] for i in self.d])
        self.scale = np.concatenate([np.full(nm, DISPLACEMENT_SCALE),
                                     np.full(nm, DISPLACEMENT_SCALE * 2 * np.pi * FREQUENCY_SCALE_HZ),
                                     np.full(nd, DISPLACEMENT_SCALE)])
        sd = mbs.systemData
        self._q = np.array(sd.GetODE2Coordinates(exu.ConfigurationType.Initial))
        self._v = np.zeros_like(self._q)
        ss = exu.SimulationSettings()
        ss.timeIntegration.generalizedAlpha.computeInitialAccelerations = False
        self.solver = exu.MainSolverImplicitSecondOrder()
        self.solver.InitializeSolver(mbs, ss)
        self.wheelsets = list(built.wheel_rail)
        self._elements = [built.wheel_rail[n] for n in self.wheelsets]
        self._node_index = [mbs.GetNodeODE2Index(built.nodes[n]) for n in self.wheelsets]
        self.onset = self._elements[0].table.flange_onset
        # lateral shift y = −sin(h)·q_x + cos(h)·q_y of each wheelset node, from the state or the fixed q
        column = {int(g): k for k, g in enumerate(self.free[self.m])}     # ODE2 index → state column
        self._lateral = np.zeros((self.dimension, len(self._elements)))    # y = x·L + y_fixed
        self._lateral_fixed = np.zeros(len(self._elements))
        for j, (e, i) in enumerate(zip(self._elements, self._node_index)):
            for c, k, g in ((-np.sin(e.heading), column.get(i), i), (np.cos(e.heading), column.get(i + 1), i + 1)):
                if k is None:
                    self._lateral_fixed[j] += c * self._q[g]
                else:
                    self._lateral[k, j] += c
        self._y_lo = np.array([e.y_range[0] for e in self._elements])
        self._y_hi = np.array([e.y_range[1] for e in self._elements])
        self._q_m, self._q_d = self.free[self.m], self.free[self.d]    # the ODE2 indices of x's coordinates
        self._mm = np.ix_(self._q_m, self._q_m)
        order = np.concatenate([self._q_m, self._q_d])
        self._ordered = np.ix_(order, order)
        self.set_speed(mbs.variables.get("V", 1.0))
        # the massless rows' damping, constant (linear dampers): D_dd and D_md
        self._set(self.state_of(self._q[self.free], self._v[self.free]), None)
        D, nm = self._jacobians()[1], self.m.size
        self._velocity_d = np.linalg.inv(D[nm:, nm:])
        self._D_md = D[:nm, nm:]
        self._last = None     # (x, V, q̇_d, M_mm) of the last right-hand side

    # --- the configuration ------------------------------------------------------------------------
    def set_speed(self, V: float) -> None:
        """The operating point (V, U_y) on the system, unless it holds it already (other code, the
        equilibrium continuation or a time integration, sets it too)."""
        variables = self.built.mbs.variables
        if variables.get("V") != V or variables.get("U_y") != self.U_y:
            self.built.set_operating_point(V, self.U_y)

    def state_of(self, q_free: np.ndarray, v_free: np.ndarray) -> np.ndarray:
        """x from the free coordinates and velocities (the massless nodes' velocities dropped)."""
        return np.concatenate([q_free[self.m], v_free[self.m], q_free[self.d]])

    def equilibrium_state(self) -> np.ndarray:
        """x of the equilibrium that the built system holds in its initial configuration."""
        q = np.array(self.built.mbs.systemData.GetODE2Coordinates(exu.ConfigurationType.Initial))
        return self.state_of(q[self.free], np.zeros(self.free.size))

    def ode2_state(self, x: np.ndarray, V: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q, q̇, q̈) of all ODE2 coordinates at state x and speed V (m/s): a start for Exudyn's
        time integration (the massless nodes' q̈ is 0; it is not used)."""
        x = np.asarray(x, dtype=float)
        f = self.rhs(x, V)
        nm = self.m.size
        q, v, a = self._q.copy(), self._v.copy(), np.zeros_like(self._q)
        q[self.free[self.m]], q[self.free[self.d]] = x[:nm], x[2 * nm:]
        v[self.free[self.m]], v[self.free[self.d]] = x[nm:2 * nm], f[2 * nm:]
        a[self.free[self.m]] = f[nm:2 * nm]
        return q, v, a

    def _set(self, x: np.ndarray, v_d: np.ndarray | None) -> None:
        nm = self.m.size
        q, v = self._q, self._v
        q[self._q_m] = x[:nm]
        q[self._q_d] = x[2 * nm:]
        v[self._q_m] = x[nm:2 * nm]
        v[self._q_d] = 0.0 if v_d is None else v_d
        sd, current = self.built.mbs.systemData, exu.ConfigurationType.Current
        sd.SetODE2Coordinates(q, current)
        sd.SetODE2Coordinates_t(v, current)

    def _residual(self) -> np.ndarray:
        self.solver.ComputeODE2RHS(self.built.mbs)
        return np.asarray(self.solver.GetSystemResidual())[:self._q.size][self.free]

    def _check_table(self, x: np.ndarray) -> None:
        y = self.lateral(x)
        if np.all((self._y_lo <= y) & (y <= self._y_hi)):
            return
        j = int(np.argmax((y < self._y_lo) | (y > self._y_hi)))
        raise FlowError(f"{self.wheelsets[j]}'s lateral shift {y[j] * 1e3:.2f} mm left the contact table "
                        f"({self._y_lo[j] * 1e3:.1f} … {self._y_hi[j] * 1e3:.1f} mm)")

    # --- the System interface ---------------------------------------------------------------------
    def _forces(self, x: np.ndarray, V: float):
        """(f_m with the massless nodes' damping, q̇_d) at x."""
        self.set_speed(V)
        self._check_table(x)
        self._set(x, None)
        f = self._residual()
        v_d = self._velocity_d @ f[self.d]
        return f[self.m] - self._D_md @ v_d, v_d

    def mass_matrix(self) -> np.ndarray:
        """M_mm at the current configuration."""
        self.solver.ComputeMassMatrix(self.built.mbs)
        M = np.asarray(self.solver.GetSystemMassMatrix())
        return M[self._mm]

    def rhs(self, x: np.ndarray, V: float) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        f_m, v_d = self._forces(x, V)
        M = self.mass_matrix()
        self._last = (x.copy(), V, v_d, M)
        nm = self.m.size
        return np.concatenate([x[nm:2 * nm], _solve_spd(M, f_m), v_d])

    def _jacobians(self) -> tuple[np.ndarray, np.ndarray]:
        """(K, D) = (−∂f/∂q, −∂f/∂q̇) over the free coordinates at the configuration set, in the order
        (m, d)."""
        out = []
        for a, b in ((-1.0, 0.0), (0.0, -1.0)):
            self.solver.ComputeJacobianODE2RHS(self.built.mbs, a, b, 0.0)
            out.append(np.asarray(self.solver.GetSystemJacobian())[self._ordered])
        return out[0], out[1]

    def jacobian(self, x: np.ndarray, V: float) -> np.ndarray:
        """∂F/∂x at x and V; the massless nodes' velocities and M_mm those of the last right-hand side
        when it was at the same x and V (the orbit code asks for the Jacobian where it has just
        evaluated F)."""
        x = np.asarray(x, dtype=float)
        last = self._last
        if last is not None and last[1] == V and np.array_equal(last[0], x):
            self.set_speed(V)
            _, _, v_d, M_mm = last
        else:
            _, v_d = self._forces(x, V)
            M_mm = self.mass_matrix()
        self._set(x, v_d)
        K, D = self._jacobians()
        return ordered_state_matrix(M_mm, D, K)

    # --- what a branch reports --------------------------------------------------------------------
    def lateral(self, x: np.ndarray) -> np.ndarray:
        """Each wheelset's lateral shift in its track frame (m) at a state (wheelsets,) or along a
        trajectory (samples × wheelsets)."""
        return np.asarray(x) @ self._lateral + self._lateral_fixed

    def amplitude(self, trajectory: np.ndarray) -> float:
        """The largest wheelset amplitude (half peak-to-peak of the lateral shift), m."""
        return float(np.max(np.ptp(self.lateral(trajectory), axis=0)) / 2)

    def flags(self, trajectory: np.ndarray) -> dict:
        """{'flange contact': whether a wheelset reaches the flange on the orbit}."""
        return {"flange contact": any(d["flange"] for d in self.describe(trajectory).values())}

    def describe(self, trajectory: np.ndarray) -> dict:
        """Per wheelset its amplitude and mean lateral shift (mm) and whether it reaches the flange."""
        y = self.lateral(trajectory)
        return {name: {"amplitude_mm": float(np.ptp(y[:, j]) / 2e-3), "mean_mm": float(y[:, j].mean() * 1e3),
                       "flange": bool(in_flange(y[:, j].min(), self.onset) or in_flange(y[:, j].max(), self.onset))}
                for j, name in enumerate(self.wheelsets)}


def _solve_spd(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """A⁻¹·b for a symmetric positive definite A (Cholesky, LAPACK's posv: a third of numpy's solve's
    ~13 µs at n = 31)."""
    _, x, info = lapack.dposv(A, b)
    if info != 0:
        raise np.linalg.LinAlgError(f"the mass matrix is not positive definite (LAPACK posv info {info})")
    return x
