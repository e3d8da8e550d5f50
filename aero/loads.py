"""Steady aerodynamic loads on the car body (paper eq. 4), optionally following its attitude.

F_i = ½ρA·C_i(β)·|V+U|², M_i = ½ρAL·C_Mi(β)·|V+U|² with the sign convention of
``aero.coefficients``. Loads are returned as (Fx, Fy, Fz, Mx, My, Mz) (N, N·m) in the track frame
(x forward, y left, z up), moments about the table's reference point.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from .coefficients import AeroTable
from .wind import relative_wind

__all__ = ["body_axis_loads", "aero_loads_rotated", "aero_loads", "shift_moment_point"]

# body-axis load = coefficient · this sign (forces ·q·A, moments ·q·A·L); see aero.coefficients
_FORCE_SIGN = np.array([-1.0, 1.0, 1.0])
_MOMENT_SIGN = np.array([-1.0, -1.0, 1.0])


def body_axis_loads(table: AeroTable, beta: float, speed2: float, nu: int = 0) -> np.ndarray:
    """Loads (Fx, Fy, Fz, Mx, My, Mz) in the body axes for relative yaw β (rad) and |V+U|² (m²/s²);
    nu = 1: their slopes d/dβ (per rad)."""
    c = table.at(beta, nu)
    q_area = 0.5 * table.rho * speed2 * table.area
    return np.concatenate([q_area * _FORCE_SIGN * c[:3], q_area * table.length * _MOMENT_SIGN * c[3:]])


def aero_loads_rotated(table: AeroTable, V: float, U_y: float, rotation) -> np.ndarray:
    """Loads in the track frame on a car body whose axes are ``rotation`` (3×3, body → track).

    The relative air velocity (−V, U_y, 0) is resolved in body axes; its yaw angle there,
    β = atan2(w_y, −w_x), enters the table, |V+U|² is unchanged by the rotation, and the vertical
    body-axis component (from roll or pitch) is not modelled (the table has no angle of attack).
    The body-axis loads are turned back to the track frame.
    """
    _, speed2 = relative_wind(V, U_y)
    R = np.asarray(rotation, dtype=float)
    if R.shape != (3, 3):
        raise ValueError(f"rotation: must be a 3x3 matrix, got shape {R.shape}")
    w_body = R.T @ np.array([-V, U_y, 0.0])
    body = body_axis_loads(table, float(np.arctan2(w_body[1], -w_body[0])), speed2)
    return np.concatenate([R @ body[:3], R @ body[3:]])


def aero_loads(table: AeroTable, V: float, U_y: float, yaw: float = 0.0, roll: float = 0.0) -> np.ndarray:
    """Aerodynamic loads (Fx, Fy, Fz, Mx, My, Mz) (N, N·m) in the track frame about the table's
    reference point.

    V: vehicle speed (m/s, ≥ 0); U_y: lateral air velocity (m/s, + towards +y); yaw ψ, roll φ: car
    body attitude relative to the track (rad), composed as Exudyn's Tait–Bryan angles
    (A = Rx(φ)·Rz(ψ)). With ψ = φ = 0 this is the steady load of eq. 4 at β = atan2(U_y, V).
    """
    for name, value in (("yaw", yaw), ("roll", roll)):
        if not np.isfinite(value):
            raise ValueError(f"{name} = {value!r}: must be finite (rad)")
    rotation = Rotation.from_euler("XYZ", [roll, 0.0, yaw]).as_matrix()
    return aero_loads_rotated(table, V, U_y, rotation)


def shift_moment_point(loads, offset) -> np.ndarray:
    """The same loads with moments about another point: M' = M + r × F.

    loads: (Fx, Fy, Fz, Mx, My, Mz) (N, N·m), or an array of them along the last axis; offset:
    r = old reference point − new point (m), in the frame of the loads.
    """
    loads = np.asarray(loads, dtype=float)
    r = np.asarray(offset, dtype=float)
    if loads.shape[-1:] != (6,) or r.shape != (3,):
        raise ValueError(f"shift_moment_point: loads must end in 6 components and offset have 3, "
                         f"got shapes {loads.shape} and {r.shape}")
    force = loads[..., :3]
    r_cross_f = r[[1, 2, 0]] * force[..., [2, 0, 1]] - r[[2, 0, 1]] * force[..., [1, 2, 0]]
    return np.concatenate([force, loads[..., 3:] + r_cross_f], axis=-1)
