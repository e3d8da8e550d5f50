"""Exudyn force element applying the aerodynamic loads to the car-body node.

An ``ObjectGenericODE2`` (not a Load: ComputeLinearizedSystem leaves a load user function's
Jacobian out) on a ``NodeRigidBodyRxyz`` whose reference orientation is the track frame at the car
body. The user function reads ``mbs.variables['V']`` (vehicle speed, m/s) and
``mbs.variables['U_y']`` (lateral air velocity in the track frame, m/s).

Its Jacobian is analytic (the jacobianUserFunction, in place of Exudyn's 7 calls of the force per
pass): the generalised moment W(θ)·m = G(θ)ᵀ·m of the global moment m depends on θ1, θ2; with
follow_attitude the loads about the CG, F = R·b_F and m = R·(b_M + r × b_F) (R = R(θ) body → global,
b the body-axis loads, r the arm), also through R and the relative yaw β of the wind in body axes.
"""

from __future__ import annotations

import math

import numpy as np
from exudyn.itemInterface import ObjectGenericODE2
from exudyn.rigidBodyUtilities import RotXYZ2RotationMatrix

from .coefficients import AeroTable
from .loads import _FORCE_SIGN, _MOMENT_SIGN, aero_loads_rotated, body_axis_loads, shift_moment_point
from .wind import relative_wind

__all__ = ["add_aero_element"]


class _AeroForce:
    """Generalised aerodynamic force on the six coordinates (x, y, z, rx, ry, rz) of one node."""

    def __init__(self, table: AeroTable, reference: np.ndarray, ref_offset: np.ndarray,
                 follow_attitude: bool):
        self.table = table
        self.theta0 = reference[3:6].tolist()
        self.A0 = RotXYZ2RotationMatrix(reference[3:6])  # track frame at the car body → global
        self.ref_offset = ref_offset
        self.follow_attitude = follow_attitude
        self._steady_key = None  # (V, U_y) of the cached steady loads
        self._steady = None
        self._unit_beta = None   # β of the cached steady loads per ½ρA|V+U|² (a calm ramp keeps β = 0)
        self._unit = None
        # the steady loads (attitude = the track frame) are linear in the table's coefficients c(β):
        # ½ρA·|V+U|²·P·c, P = the global turn · the shift to the CG (M + r × F) · the body-axis signs
        r = np.asarray(ref_offset, dtype=float)
        skew = np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])
        shift = np.block([[np.eye(3), np.zeros((3, 3))], [skew, np.eye(3)]])
        turn = np.block([[self.A0, np.zeros((3, 3))], [np.zeros((3, 3)), self.A0]])
        signs = np.diag(np.concatenate([_FORCE_SIGN, table.length * _MOMENT_SIGN]))
        self._steady_map = turn @ shift @ signs

    def __call__(self, mbs, t, itemIndex, q, q_t):
        variables = mbs.variables
        try:
            V, U_y = variables["V"], variables["U_y"]
        except KeyError as err:
            raise ValueError(f"mbs.variables[{err.args[0]!r}] must be set (m/s) before solving "
                             "with an aerodynamic element") from None
        theta = [self.theta0[k] + q[3 + k] for k in range(3)]
        if self.follow_attitude:
            attitude = self.A0.T @ RotXYZ2RotationMatrix(theta)  # body → track frame
            loads = self._global_cg_loads(V, U_y, attitude).tolist()
        else:
            loads = self._steady_loads(V, U_y)
        # force; G(θ)ᵀ·moment with exudyn's RotXYZ2G, in float arithmetic (called at every solver step)
        c0, s0, c1, s1 = math.cos(theta[0]), math.sin(theta[0]), math.cos(theta[1]), math.sin(theta[1])
        m0, m1, m2 = loads[3:]
        return [*loads[:3], m0, c0 * m1 + s0 * m2, s1 * m0 - c1 * s0 * m1 + c0 * c1 * m2]

    def _steady_loads(self, V, U_y) -> list[float]:
        """The loads about the CG in the global frame, the attitude that of the track (follow_attitude
        False), for (V, U_y) (m/s)."""
        if self._steady_key != (V, U_y):    # a speed ramp changes V at every step
            beta, speed2 = relative_wind(V, U_y)
            if beta != self._unit_beta:       # the table's interpolation, only when β moves
                self._unit, self._unit_beta = (self._steady_map @ self.table.at(beta)).tolist(), beta
            scale = 0.5 * self.table.rho * speed2 * self.table.area
            self._steady = [scale * u for u in self._unit]
            self._steady_key = (V, U_y)
        return self._steady

    def jacobian(self, mbs, t, itemIndex, q, q_t, factor_q, factor_v):
        """Exudyn's jacobianUserFunction: factor_q·∂LHS/∂q (6 × 6), LHS = −the generalised force
        (which does not depend on q̇)."""
        J = np.zeros((6, 6))
        if factor_q == 0.0:
            return J
        variables = mbs.variables
        V, U_y = variables["V"], variables["U_y"]
        theta = [self.theta0[k] + q[3 + k] for k in range(3)]
        c0, s0, c1, s1 = math.cos(theta[0]), math.sin(theta[0]), math.cos(theta[1]), math.sin(theta[1])
        if self.follow_attitude:
            R = RotXYZ2RotationMatrix(theta)
            loads = self._global_cg_loads(V, U_y, self.A0.T @ R)
            d_loads = self._attitude_slopes(V, U_y, theta, R)
            J[:3, 3:] = d_loads[:3]
            J[3:, 3:] = np.array([[1.0, 0.0, 0.0], [0.0, c0, s0], [s1, -c1 * s0, c0 * c1]]) @ d_loads[3:]
        else:
            loads = self._steady_loads(V, U_y)
        _, _, _, m0, m1, m2 = loads
        J[4, 3] += -s0 * m1 + c0 * m2                   # ∂W/∂θ·m
        J[5, 3] += -c1 * c0 * m1 - s0 * c1 * m2
        J[5, 4] += c1 * m0 + s1 * s0 * m1 - c0 * s1 * m2
        return -factor_q * J

    def _attitude_slopes(self, V, U_y, theta, R) -> np.ndarray:
        """∂(F, m)/∂θ (6 × 3) of the loads about the CG in the global frame with follow_attitude (module
        doc); R = R(θ)."""
        angles = [(math.cos(a), math.sin(a)) for a in theta]
        turns = [_turn(axis, c, s) for axis, (c, s) in enumerate(angles)]
        slopes = [_turn_slope(axis, c, s) for axis, (c, s) in enumerate(angles)]
        _, speed2 = relative_wind(V, U_y)
        w = self.A0 @ np.array([-V, U_y, 0.0])     # the air's velocity, global
        w_body = R.T @ w
        beta = math.atan2(w_body[1], -w_body[0])
        body, d_body = (body_axis_loads(self.table, beta, speed2, nu) for nu in (0, 1))
        r = self.ref_offset
        moment = body[3:] + np.cross(r, body[:3])     # about the CG, body axes
        out = np.empty((6, 3))
        for k in range(3):
            factors = [slopes[i] if i == k else turns[i] for i in range(3)]
            dR = factors[0] @ factors[1] @ factors[2]
            dw = dR.T @ w
            d_beta = (-w_body[0] * dw[1] + w_body[1] * dw[0]) / (w_body[0] ** 2 + w_body[1] ** 2)
            dF, dM = d_body[:3] * d_beta, d_body[3:] * d_beta
            out[:3, k] = dR @ body[:3] + R @ dF
            out[3:, k] = dR @ moment + R @ (dM + np.cross(r, dF))
        return out

    def _global_cg_loads(self, V, U_y, attitude):
        """Loads about the CG in the global frame; attitude = body axes in the track frame."""
        loads = aero_loads_rotated(self.table, V, U_y, attitude)
        loads = shift_moment_point(loads, attitude @ self.ref_offset)  # about the CG, track frame
        return np.concatenate([self.A0 @ loads[:3], self.A0 @ loads[3:]])


def add_aero_element(mbs, node: int, table: AeroTable, ref_offset, follow_attitude: bool = False) -> int:
    """Add the aerodynamic loads on the car body node; returns the Exudyn object number.

    node: the car body's ``NodeRigidBodyRxyz``; ref_offset: coefficient reference point minus the
    car-body centre of mass, in the body frame (m). follow_attitude=False: loads and moment arm are
    frozen in the track frame (the paper's steady loads; a dead load). True: the relative wind is
    resolved in the body's current axes (yaw changes β) and loads and arm turn with the body.
    """
    node_type = mbs.GetNode(node)["nodeType"]
    if node_type != "RigidBodyRxyz":
        raise ValueError(f"add_aero_element: node {node} is a {node_type!r} node; must be a "
                         "NodeRigidBodyRxyz")
    offset = np.array(ref_offset, dtype=float)
    if offset.shape != (3,) or not np.all(np.isfinite(offset)):
        raise ValueError(f"ref_offset = {ref_offset!r}: must be 3 finite numbers (m)")
    reference = np.asarray(mbs.GetNodeParameter(node, "referenceCoordinates"), dtype=float)
    force = _AeroForce(table, reference, offset, bool(follow_attitude))
    return mbs.AddObject(ObjectGenericODE2(nodeNumbers=[node], massMatrix=np.zeros((6, 6)),
                                           forceUserFunction=force, jacobianUserFunction=force.jacobian))


def _turn(axis: int, c: float, s: float) -> np.ndarray:
    """The elementary rotation about ``axis`` (0, 1, 2: x, y, z) by the angle with cosine c, sine s."""
    R = np.eye(3)
    i, j = (axis + 1) % 3, (axis + 2) % 3
    R[i, i], R[i, j], R[j, i], R[j, j] = c, -s, s, c
    return R


def _turn_slope(axis: int, c: float, s: float) -> np.ndarray:
    """d/dangle of _turn."""
    D = np.zeros((3, 3))
    i, j = (axis + 1) % 3, (axis + 2) % 3
    D[i, i], D[i, j], D[j, i], D[j, j] = -s, -c, c, -s
    return D
