"""The wheel–rail force kernel compiled (numba): the generalised forces of every wheelset of a vehicle
and the lateral and vertical force of each wheel, in one call for all wheelsets — what the implicit
time integration asks for several times per step.

It is WheelRailElement._kernel (wheelrail/element.py, the reference: formulas, signs, branches) on the
element's own contact splines, in the same order of operations; tests/test_kernel.py compares the two
for every textbook switch, creep law and branch (unloaded wheel, clamped y, saturated creep).
``wheelset_jacobians`` is likewise WheelRailElement's analytic Jacobian (_kernel's tape, _partials,
_chain) compiled, tested against it the same way. The Python kernel stays the one for everything else:
its tape for ``evaluate``, and the quasi-linear, cycle-averaged and harmonic contact functions of the
linearizations.

The speed V (m/s) is an argument of its own; arrays, one row per wheelset k: ``params[k]`` (PARAMS,
SI), ``flags[k]`` (FLAGS, 0/1), ``tables[k]``
= (first breakpoint, first piece, pieces) of its contact spline in the concatenated ``x``
(breakpoints) and ``c`` ((pieces, columns, 4): the coefficients of d³, d², d, 1 on each piece).
``q``, ``q_t``: the six node coordinates of every wheelset in turn. ``forces`` (6·wheelsets) receives
the generalised forces of every wheelset in turn, ``loads`` (wheelsets, LOADS) the wheel loads and
lateral shifts.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["PARAMS", "FLAGS", "LOADS", "wheelset_forces", "wheelset_jacobians"]

#: per-wheelset parameters: track curvature κ (1/m), r0 (m), cos and sin of the
#: heading, the heading (rad), the rails' offset (lateral m, vertical m, roll rad), the table's y
#: range (m), the lateral-creepage arm of φ̇ (m), I_wy of the gyroscopic moments (kg·m²), μ, the
#: constant creep coefficients f11, f22 (N) of the linear law, the gauge's deviation (m, + wider)
PARAMS = ("kappa", "r0", "cos_heading", "sin_heading", "heading", "rail_y", "rail_z", "rail_roll",
          "y_lo", "y_hi", "roll_creep_arm", "gyro_inertia", "mu", "f11", "f22", "gauge")
#: per-wheelset switches: Kalker coefficients (else linear), SHE saturation, creep along the track's
#: y axis (textbook contact_plane_creep), the mean normal load in the lateral forces (load_transfer)
FLAGS = ("kalker", "saturation", "plane_creep", "mean_load")
#: a row of ``loads``: the lateral and vertical force on the left and right wheel in the wheelset's
#: track frame (N), its lateral shift y relative to the rails (m, before clamping to the table), its
#: lateral velocity (m/s), ΣY (N: the sum of the two lateral forces) and each wheel's Y/Q (the lateral
#: force pushing it outwards over its vertical load; 0 unloaded)
LOADS = ("lateral_left", "lateral_right", "vertical_left", "vertical_right", "y", "y_t", "sum_y", "y_over_q_left",
         "y_over_q_right")
_COLUMNS = 20        # the contact columns (element.Column): 9 per wheel, left and right in turn; roll_r, z_r


@njit(cache=True)
def _she(F, N, mu):
    """wheelrail.creep.she_factor."""
    if N <= 0.0:
        return 0.0
    beta = F / (mu * N)
    bc = min(beta, 3.0)
    return (1.0 + bc * (bc / 27.0 - 1.0 / 3.0)) * (3.0 / max(beta, 3.0))


@njit(cache=True)
def _piece(x, table, y):
    """(index into c of the piece of y, y minus its first breakpoint): right-continuous, the end pieces
    extended (element.ScalarSpline)."""
    first, piece0, pieces = table[0], table[1], table[2]
    i = np.searchsorted(x[first:first + pieces + 1], y, side="right") - 1
    if i < 0:
        i = 0
    elif i > pieces - 1:
        i = pieces - 1
    return piece0 + i, y - x[first + i]


@njit(cache=True)
def _columns(x, c, table, y, g):
    """The contact columns at y (m) into g, on the piece of y (_piece)."""
    i, d = _piece(x, table, y)
    d3, d2 = d * d * d, d * d
    row = c[i]
    for j in range(_COLUMNS):
        g[j] = row[j, 0] * d3 + row[j, 1] * d2 + row[j, 2] * d + row[j, 3]


@njit(cache=True)
def _gauged(x, c, table, y, half, g, pair):
    """WheelRailElement._gauged's columns (not the slopes) into g; pair (2, columns) a work buffer."""
    _columns(x, c, table, y - half, pair[0])
    _columns(x, c, table, y + half, pair[1])
    for j in range(_COLUMNS - 2):
        g[j] = pair[j % 2, j]
    zeta_l = pair[0, 19] + pair[0, 4] * pair[0, 18]
    zeta_r = pair[1, 19] + pair[1, 5] * pair[1, 18]
    roll = (zeta_l - zeta_r) / (pair[0, 4] - pair[1, 5])
    g[18], g[19] = roll, zeta_l - pair[0, 4] * roll


@njit(cache=True)
def _pose(V, q, q_t, p, x, c, table, g, pair):
    """One wheelset's pose relative to its rails and its contact columns into g (WheelRailElement._kernel's
    first part): (y before clamping to the table, y_t, y clamped, whether y lies in the table, half the
    gauge's deviation, cos/sin of the node's rotations θ0 and θ1, roll, yaw, roll rate, yaw rate, and the
    rotation's intermediates (cos/sin of heading + θ2, R00, R10, roll_x, roll_y) for the Jacobian)."""
    ch, sh, heading = p[2], p[3], p[4]
    y_shift = -sh * q[0] + ch * q[1] - p[5]
    y_t = -sh * q_t[0] + ch * q_t[1]
    half = 0.5 * p[15]
    lo, hi = p[8], p[9]
    if half != 0.0:       # each wheel on its own rail (WheelRailElement._gauged)
        lo, hi = lo + abs(half), hi - abs(half)
    inside = lo <= y_shift <= hi
    y = min(max(y_shift, lo), hi)
    ca, sa, cb, sb = math.cos(q[3]), math.sin(q[3]), math.cos(q[4]), math.sin(q[4])
    cc, sc = math.cos(heading + q[5]), math.sin(heading + q[5])
    R00, R10 = cb * cc, ca * sc + sa * sb * cc
    roll_y, roll_x = sa * cc + ca * sb * sc, ca * cb
    roll = math.atan2(roll_y, roll_x)
    yaw = math.atan2(-sh * R00 + ch * R10, ch * R00 + sh * R10)
    w0, w1, w2 = q_t[3] + sb * q_t[5], ca * q_t[4] - sa * cb * q_t[5], sa * q_t[4] + ca * cb * q_t[5]
    if half != 0.0:
        _gauged(x, c, table, y, half, g, pair)
    else:
        _columns(x, c, table, y, g)
    return (y_shift, y_t, y, inside, half, ca, sa, cb, sb, roll, yaw, ch * w0 + sh * w1, w2,
            (cc, sc, R00, R10, roll_x, roll_y))


@njit(cache=True)
def _mean_normal_load(g, dz, droll):
    """The mean of the two wheels' normal loads (N; load_transfer off)."""
    average = 0.0
    for w in range(2):
        penetration = -(dz + g[4 + w] * droll) * math.cos(g[2 + w])
        average += g[8 + w] * penetration**1.5 if penetration > 0.0 else 0.0
    return 0.5 * average


@njit(cache=True)
def _wheel(w, g, p, kalker, saturation, plane_creep, mean_load, average, dz, droll, omega, ell):
    """Wheel w's (0 left, 1 right) contact forces in the wheelset's track frame (WheelRailElement._kernel's
    loop): sigma, the contact arms, its normal load and creep coefficients, creepages, the unsaturated
    and saturated creep forces and its lateral and vertical force; omega the spin's yaw rate term
    (1/m), ell the lateral creepage."""
    r0 = p[1]
    sigma = 1.0 - 2.0 * w
    r, delta, arm_y, arm_z, c_h = g[w], g[2 + w], g[4 + w], g[6 + w], g[8 + w]
    cos_d, sin_d = math.cos(delta), math.sin(delta)
    pen = -(dz + arm_y * droll) * cos_d
    N = c_h * pen**1.5 if pen > 0.0 else 0.0
    load = 0.0
    if kalker:
        load = N ** (1.0 / 3.0)
        f11, f22, f23, f33 = g[10 + w] * load * load, g[12 + w] * load * load, g[14 + w] * N, g[16 + w] * N * load
    else:
        f11, f22, f23, f33 = p[13], p[14], 0.0, 0.0
    xi_x = (r0 - r) / r0 - sigma * abs(arm_y) * omega
    if plane_creep:
        cos_t, sin_t = 1.0, 0.0
    else:
        cos_t, sin_t = cos_d, sin_d
    xi_y = ell * cos_t
    xi_sp = omega * cos_d - sigma * sin_d / r0
    fx, fy, mz = -f11 * xi_x, -f22 * xi_y - f23 * xi_sp, f23 * xi_y - f33 * xi_sp
    eps = _she(math.hypot(fx, fy), N, p[12]) if saturation else 1.0
    Fx, Fy, Mz = eps * fx, eps * fy, eps * mz
    lateral = Fy * cos_t - sigma * (average if mean_load else N) * sin_d
    vertical = sigma * Fy * sin_t + N * cos_d
    return (sigma, arm_y, arm_z, c_h, cos_d, sin_d, pen, N, load, f11, f22, f23, f33, xi_x, cos_t, sin_t, xi_y, xi_sp,
            fx, fy, mz, eps, Fx, Fy, Mz, lateral, vertical)


@njit(cache=True)
def _wheelset(V, q, q_t, p, flags, x, c, table, g, pair, out, loads):
    """One wheelset: its generalised forces into out (6), its LOADS into loads; True when its y lies
    in the table."""
    kappa, r0, ch, sh = p[0], p[1], p[2], p[3]
    rail_z, rail_roll = p[6], p[7]
    kalker, saturation, plane_creep, mean_load = flags[0] != 0, flags[1] != 0, flags[2] != 0, flags[3] != 0
    y_shift, y_t, y, inside, half, ca, sa, cb, sb, roll, yaw, roll_rate, yaw_rate, _ = _pose(V, q, q_t, p, x, c,
                                                                                           table, g, pair)
    loads[4], loads[5] = y_shift, y_t
    yaw_curv = kappa + yaw_rate / V
    lateral_creep = (y_t + p[10] * roll_rate) / V - yaw
    dz, droll = q[2] - rail_z - g[19], roll - rail_roll - g[18]
    average = _mean_normal_load(g, dz, droll) if mean_load else 0.0
    F0 = F1 = F2 = M0 = M1 = M2 = 0.0
    for w in range(2):
        (sigma, arm_y, arm_z, _, cos_d, sin_d, _, _, _, _, _, _, _, _, _, _, _, _, _, _, _, _, Fx, _, Mz, lateral,
         vertical) = _wheel(w, g, p, kalker, saturation, plane_creep, mean_load, average, dz, droll, yaw_curv,
                            lateral_creep)
        F0, F1, F2 = F0 + Fx, F1 + lateral, F2 + vertical
        M0 += arm_y * vertical - arm_z * lateral
        M1 += arm_z * Fx - sigma * Mz * sin_d
        M2 += -arm_y * Fx + Mz * cos_d
        loads[w], loads[2 + w] = lateral, vertical
    if rail_roll != 0.0:   # from the rolled rail pair's frame into the track's
        cr, sr = math.cos(rail_roll), math.sin(rail_roll)
        F1, F2, M1, M2 = cr * F1 - sr * F2, sr * F1 + cr * F2, cr * M1 - sr * M2, sr * M1 + cr * M2
        for w in range(2):
            loads[w], loads[2 + w] = cr * loads[w] - sr * loads[2 + w], sr * loads[w] + cr * loads[2 + w]
    gyro = p[11] * V / r0
    M0 += gyro * (yaw_rate + V * kappa)
    M2 -= gyro * roll_rate
    loads[6] = loads[0] + loads[1]
    loads[7] = -loads[0] / loads[2] if loads[2] > 0.0 else 0.0
    loads[8] = loads[1] / loads[3] if loads[3] > 0.0 else 0.0
    m0, m1 = ch * M0 - sh * M1, sh * M0 + ch * M1
    out[0], out[1], out[2] = ch * F0 - sh * F1, sh * F0 + ch * F1, F2
    out[3], out[4], out[5] = m0, ca * m1 + sa * M2, sb * m0 - sa * cb * m1 + ca * cb * M2
    return inside


@njit(cache=True)
def wheelset_forces(V, q, q_t, params, flags, x, c, tables, forces, loads):
    """Every wheelset's generalised forces and loads into ``forces`` and ``loads`` (module doc); returns
    the number of wheelsets whose y left the table (and was clamped to it)."""
    g, pair = np.empty(_COLUMNS), np.empty((2, _COLUMNS))
    outside = 0
    for k in range(params.shape[0]):
        if not _wheelset(V, q[6 * k:6 * k + 6], q_t[6 * k:6 * k + 6], params[k], flags[k], x, c, tables[k], g, pair,
                         forces[6 * k:6 * k + 6], loads[k]):
            outside += 1
    return outside


@njit(cache=True)
def _slopes(x, c, table, y, dg):
    """The slopes d/dy of the contact columns at y (m) into dg (element.ScalarSpline.slope)."""
    i, d = _piece(x, table, y)
    d2 = 3.0 * d * d
    d1 = 2.0 * d
    row = c[i]
    for j in range(_COLUMNS):
        dg[j] = row[j, 0] * d2 + row[j, 1] * d1 + row[j, 2]


@njit(cache=True)
def _gauged_slopes(x, c, table, y, half, dg, pair, pair_slopes):
    """WheelRailElement._gauged's slopes (slope=True) into dg; pair, pair_slopes (2, columns) work buffers."""
    _columns(x, c, table, y - half, pair[0])
    _columns(x, c, table, y + half, pair[1])
    _slopes(x, c, table, y - half, pair_slopes[0])
    _slopes(x, c, table, y + half, pair_slopes[1])
    for j in range(_COLUMNS - 2):
        dg[j] = pair_slopes[j % 2, j]
    arm_l, arm_r = pair[0, 4], pair[1, 5]
    zeta_l = pair[0, 19] + arm_l * pair[0, 18]
    zeta_r = pair[1, 19] + arm_r * pair[1, 18]
    span = arm_l - arm_r
    roll = (zeta_l - zeta_r) / span
    darm_l, darm_r = pair_slopes[0, 4], pair_slopes[1, 5]
    dzeta_l = pair_slopes[0, 19] + darm_l * pair[0, 18] + arm_l * pair_slopes[0, 18]
    dzeta_r = pair_slopes[1, 19] + darm_r * pair[1, 18] + arm_r * pair_slopes[1, 18]
    droll = ((dzeta_l - dzeta_r) - roll * (darm_l - darm_r)) / span
    dg[18], dg[19] = droll, dzeta_l - darm_l * roll - arm_l * droll


@njit(cache=True)
def _product(a, b, out):
    """out = a·b of small dense matrices."""
    for i in range(a.shape[0]):
        for k in range(b.shape[1]):
            total = 0.0
            for j in range(a.shape[1]):
                total += a[i, j] * b[j, k]
            out[i, k] = total


@njit(cache=True)
def _wheelset_jacobian(V, q, q_t, p, flags, x, c, table, fq, fv, g, dg, pair, pair_slopes, parts, work, out):
    """fq·∂f/∂q + fv·∂f/∂q̇ (6 × 6) of one wheelset's generalised forces into out: WheelRailElement._kernel
    (its tape), _partials and _chain compiled (T·Aᵀ·Z + the explicit G(θ)ᵀ terms, see _chain); parts
    (2, 5, 6) and work (4, 6, 6: A, Z, T, Aᵀ·Z) buffers."""
    A, Z, T, AZ = work[0], work[1], work[2], work[3]
    kappa, r0, ch, sh = p[0], p[1], p[2], p[3]
    rail_z, rail_roll = p[6], p[7]
    kalker, saturation, plane_creep, mean_load = flags[0] != 0, flags[1] != 0, flags[2] != 0, flags[3] != 0
    mu = p[12]
    # --- the kernel (WheelRailElement._kernel) and the slopes of the contact columns
    (_, y_t, y, inside, half, ca, sa, cb, sb, roll, yaw, roll_rate, yaw_rate,
     (cc, sc, R00, R10, roll_x, roll_y)) = _pose(V, q, q_t, p, x, c, table, g, pair)
    if not inside:
        dg[:] = 0.0
    elif half != 0.0:
        _gauged_slopes(x, c, table, y, half, dg, pair, pair_slopes)
    else:
        _slopes(x, c, table, y, dg)
    omega = kappa + yaw_rate / V
    ell = (y_t + p[10] * roll_rate) / V - yaw
    dz, droll = q[2] - rail_z - g[19], roll - rail_roll - g[18]
    droll_r, dz_r = dg[18], dg[19]
    average = _mean_normal_load(g, dz, droll) if mean_load else 0.0
    F0 = F1 = F2 = M0 = M1 = M2 = 0.0
    mean_slope_y = mean_slope_z = mean_slope_r = mean_row_lat = mean_row_m0 = 0.0
    for w in range(2):
        (sigma, arm_y, arm_z, c_h, cos_d, sin_d, pen, N, load, f11, f22, f23, f33, xi_x, cos_t, sin_t, xi_y, xi_sp,
         fx, fy, mz, eps, Fx, Fy, Mz, lateral, vertical) = _wheel(w, g, p, kalker, saturation, plane_creep, mean_load,
                                                                  average, dz, droll, omega, ell)
        F0, F1, F2 = F0 + Fx, F1 + lateral, F2 + vertical
        M0 += arm_y * vertical - arm_z * lateral
        M1 += arm_z * Fx - sigma * Mz * sin_d
        M2 += -arm_y * Fx + Mz * cos_d
        # --- the wheel's partials (WheelRailElement._partials): _y in y at constant p, _p in p, _l in ℓ, _w in ω
        dr, ddelta, darm_y, darm_z, dc_h = dg[w], dg[2 + w], dg[4 + w], dg[6 + w], dg[8 + w]
        dk11, dk22, dk23, dk33 = dg[10 + w], dg[12 + w], dg[14 + w], dg[16 + w]
        dcos, dsin = -sin_d * ddelta, cos_d * ddelta
        if plane_creep:
            dcos_t, dsin_t = 0.0, 0.0
        else:
            dcos_t, dsin_t = dcos, dsin
        p_y = (dz_r + arm_y * droll_r - darm_y * droll) * cos_d - (dz + arm_y * droll) * dcos
        N_y = N_p = f11_y = f11_p = f22_y = f22_p = f23_y = f23_p = f33_y = f33_p = 0.0
        if N > 0.0:
            rel = dc_h / c_h
            N_y, N_p = N * rel, 1.5 * N / pen
            if kalker:
                L2 = load * load
                f11_y, f11_p = dk11 * L2 + f11 * rel * (2.0 / 3.0), f11 / pen
                f22_y, f22_p = dk22 * L2 + f22 * rel * (2.0 / 3.0), f22 / pen
                f23_y, f23_p = dk23 * N + f23 * rel, 1.5 * f23 / pen
                f33_y, f33_p = dk33 * N * load + f33 * rel * (4.0 / 3.0), 2.0 * f33 / pen
        xix_y = -dr / r0 - sigma * (darm_y if arm_y >= 0.0 else -darm_y) * omega
        xix_w = -sigma * abs(arm_y)
        xiy_y = ell * dcos_t
        xisp_y = omega * dcos - sigma * dsin / r0
        fx_y, fx_p, fx_w = -(f11_y * xi_x + f11 * xix_y), -f11_p * xi_x, -f11 * xix_w
        fy_y = -(f22_y * xi_y + f22 * xiy_y + f23_y * xi_sp + f23 * xisp_y)
        fy_p, fy_l, fy_w = -(f22_p * xi_y + f23_p * xi_sp), -f22 * cos_t, -f23 * cos_d
        mz_y = f23_y * xi_y + f23 * xiy_y - f33_y * xi_sp - f33 * xisp_y
        mz_p, mz_l, mz_w = f23_p * xi_y - f33_p * xi_sp, f23 * cos_t, -f33 * cos_d
        e_y = e_p = e_l = e_w = 0.0
        if saturation and N > 0.0:
            F = math.hypot(fx, fy)
            if F > 0.0:
                beta = F / (mu * N)
                slope = -1.0 / 3.0 + beta * (2.0 / 27.0) if beta <= 3.0 else -1.0 / (beta * beta)
                a, b = slope / (mu * N * F), -slope * beta / N
                e_y = a * (fx * fx_y + fy * fy_y) + b * N_y
                e_p = a * (fx * fx_p + fy * fy_p) + b * N_p
                e_l = a * fy * fy_l
                e_w = a * (fx * fx_w + fy * fy_w)
        Fx_y, Fx_p, Fx_l, Fx_w = eps * fx_y + fx * e_y, eps * fx_p + fx * e_p, fx * e_l, eps * fx_w + fx * e_w
        Fy_y, Fy_p = eps * fy_y + fy * e_y, eps * fy_p + fy * e_p
        Fy_l, Fy_w = eps * fy_l + fy * e_l, eps * fy_w + fy * e_w
        Mz_y, Mz_p = eps * mz_y + mz * e_y, eps * mz_p + mz * e_p
        Mz_l, Mz_w = eps * mz_l + mz * e_l, eps * mz_w + mz * e_w
        if not mean_load:
            lat_y = Fy_y * cos_t + Fy * dcos_t - sigma * (N_y * sin_d + N * dsin)
            lat_p = Fy_p * cos_t - sigma * N_p * sin_d
        else:
            lat_y = Fy_y * cos_t + Fy * dcos_t - sigma * average * dsin
            lat_p = Fy_p * cos_t
            mean_slope_y += 0.5 * (N_y + N_p * p_y)
            mean_slope_z -= 0.5 * N_p * cos_d
            mean_slope_r -= 0.5 * N_p * arm_y * cos_d
            mean_row_lat -= sigma * sin_d
            mean_row_m0 += arm_z * sigma * sin_d
        lat_l, lat_w = Fy_l * cos_t, Fy_w * cos_t
        ver_y = sigma * (Fy_y * sin_t + Fy * dsin_t) + N_y * cos_d + N * dcos
        ver_p, ver_l, ver_w = sigma * Fy_p * sin_t + N_p * cos_d, sigma * Fy_l * sin_t, sigma * Fy_w * sin_t
        ss, sc_ = sigma * sin_d, cos_d
        M0_y = arm_y * ver_y - arm_z * lat_y + darm_y * vertical - darm_z * lateral
        M1_y = arm_z * Fx_y - ss * Mz_y + darm_z * Fx - sigma * Mz * dsin
        M2_y = -arm_y * Fx_y + sc_ * Mz_y - darm_y * Fx + Mz * dcos
        M0_p, M1_p, M2_p = arm_y * ver_p - arm_z * lat_p, arm_z * Fx_p - ss * Mz_p, -arm_y * Fx_p + sc_ * Mz_p
        p_z, p_r = -cos_d, -arm_y * cos_d
        P = parts[w]    # ∂FM/∂Z by Z (y, dz, droll, ℓ, ω), each (F0, F1, F2, M0, M1, M2)
        P[0, 0], P[0, 1], P[0, 2] = Fx_y + Fx_p * p_y, lat_y + lat_p * p_y, ver_y + ver_p * p_y
        P[0, 3], P[0, 4], P[0, 5] = M0_y + M0_p * p_y, M1_y + M1_p * p_y, M2_y + M2_p * p_y
        P[1, 0], P[1, 1], P[1, 2] = Fx_p * p_z, lat_p * p_z, ver_p * p_z
        P[1, 3], P[1, 4], P[1, 5] = M0_p * p_z, M1_p * p_z, M2_p * p_z
        P[2, 0], P[2, 1], P[2, 2] = Fx_p * p_r, lat_p * p_r, ver_p * p_r
        P[2, 3], P[2, 4], P[2, 5] = M0_p * p_r, M1_p * p_r, M2_p * p_r
        P[3, 0], P[3, 1], P[3, 2] = Fx_l, lat_l, ver_l
        P[3, 3], P[3, 4], P[3, 5] = arm_y * ver_l - arm_z * lat_l, arm_z * Fx_l - ss * Mz_l, -arm_y * Fx_l + sc_ * Mz_l
        P[4, 0], P[4, 1], P[4, 2] = Fx_w, lat_w, ver_w
        P[4, 3], P[4, 4], P[4, 5] = arm_y * ver_w - arm_z * lat_w, arm_z * Fx_w - ss * Mz_w, -arm_y * Fx_w + sc_ * Mz_w
    cr, sr = math.cos(rail_roll), math.sin(rail_roll)
    if rail_roll != 0.0:
        F1, F2, M1, M2 = cr * F1 - sr * F2, sr * F1 + cr * F2, cr * M1 - sr * M2, sr * M1 + cr * M2
    gyro = p[11] * V / r0
    M0 += gyro * (yaw_rate + V * kappa)
    M2 -= gyro * roll_rate
    m0, m1 = ch * M0 - sh * M1, sh * M0 + ch * M1
    # --- A = ∂FM/∂Z (rows Z, the φ̇ row the gyroscopic M2), the rails' roll turned in
    if mean_load:
        parts[0, 0, 1] += mean_row_lat * mean_slope_y
        parts[0, 0, 3] += mean_row_m0 * mean_slope_y
        parts[0, 1, 1] += mean_row_lat * mean_slope_z
        parts[0, 1, 3] += mean_row_m0 * mean_slope_z
        parts[0, 2, 1] += mean_row_lat * mean_slope_r
        parts[0, 2, 3] += mean_row_m0 * mean_slope_r
    parts[0, 4, 3] += gyro * V
    for z in range(5):
        for j in range(6):
            A[z, j] = parts[0, z, j] + parts[1, z, j]
        if rail_roll != 0.0:
            A1, A2, A4, A5 = A[z, 1], A[z, 2], A[z, 4], A[z, 5]
            A[z, 1], A[z, 2] = cr * A1 - sr * A2, sr * A1 + cr * A2
            A[z, 4], A[z, 5] = cr * A4 - sr * A5, sr * A4 + cr * A5
    A[5, :] = 0.0
    A[5, 5] = -gyro
    # --- T = ∂f/∂FM: the force and moment turned to global, G(θ)ᵀ on the moment
    T[:, :] = 0.0
    T[0, 0], T[0, 1], T[1, 0], T[1, 1], T[2, 2] = ch, -sh, sh, ch, 1.0
    T[3, 3], T[3, 4] = ch, -sh
    T[4, 3], T[4, 4], T[4, 5] = ca * sh, ca * ch, sa
    T[5, 3], T[5, 4], T[5, 5] = sb * ch - sa * cb * sh, -sb * sh - sa * cb * ch, ca * cb
    # --- Z = fq·∂Z/∂q + fv·∂Z/∂q̇ (WheelRailElement._chain)
    qt4, qt5 = q_t[4], q_t[5]
    rr_3, rr_4, rr_5 = ch, sh * ca, ch * sb - sh * sa * cb
    arm = p[10] / V
    Z[:, :] = 0.0
    if inside:
        Z[0, 0], Z[0, 1] = -fq * sh, fq * ch
    Z[1, 2] = fq
    Z[3, 0], Z[3, 1] = -fv * sh / V, fv * ch / V
    yaw_a = yaw_b = yaw_c = rr_a = rr_b = yr_a = yr_b = 0.0
    if fq != 0.0:
        s = fq / (roll_x * roll_x + roll_y * roll_y)
        Z[2, 3] = s * (roll_x * (ca * cc - sa * sb * sc) + roll_y * sa * cb)
        Z[2, 4] = s * (roll_x * ca * cb * sc + roll_y * ca * sb)
        Z[2, 5] = s * roll_x * (ca * sb * cc - sa * sc)
        s = fq / (R00 * R00 + R10 * R10)
        yaw_a = s * R00 * (ca * sb * cc - sa * sc)
        yaw_b = s * (R00 * sa * cb * cc + R10 * sb * cc)
        yaw_c = s * (R00 * (ca * cc - sa * sb * sc) + R10 * cb * sc)
        rr_a, rr_b = -fq * sh * (sa * qt4 + ca * cb * qt5), fq * (ch * cb + sh * sa * sb) * qt5
        yr_a, yr_b = fq * (ca * qt4 - sa * cb * qt5) / V, -fq * ca * sb * qt5 / V
    Z[3, 3] = arm * (rr_a + fv * rr_3) - yaw_a
    Z[3, 4] = arm * (rr_b + fv * rr_4) - yaw_b
    Z[3, 5] = arm * fv * rr_5 - yaw_c
    Z[4, 3], Z[4, 4], Z[4, 5] = yr_a, yr_b + fv * sa / V, fv * ca * cb / V
    Z[5, 3], Z[5, 4], Z[5, 5] = rr_a + fv * rr_3, rr_b + fv * rr_4, fv * rr_5
    _product(A.T, Z, AZ)
    _product(T, AZ, out)
    if fq != 0.0:   # the explicit dependence of G(θ)ᵀ·M on θ1, θ2
        out[4, 3] += fq * (-sa * m1 + ca * M2)
        out[5, 3] += fq * (-ca * cb * m1 - sa * cb * M2)
        out[5, 4] += fq * (cb * m0 + sa * sb * m1 - ca * sb * M2)


@njit(cache=True)
def wheelset_jacobians(V, q, q_t, params, flags, x, c, tables, factor_q, factor_v, out):
    """factor_q·∂f/∂q + factor_v·∂f/∂q̇ of every wheelset's generalised forces (the arguments as for
    wheelset_forces) into the diagonal 6 × 6 blocks of ``out`` (6·wheelsets square; the rest is left)."""
    g, dg = np.empty(_COLUMNS), np.empty(_COLUMNS)
    pair, pair_slopes = np.empty((2, _COLUMNS)), np.empty((2, _COLUMNS))
    parts, work = np.empty((2, 5, 6)), np.empty((4, 6, 6))
    for k in range(params.shape[0]):
        a, b = 6 * k, 6 * k + 6
        _wheelset_jacobian(V, q[a:b], q_t[a:b], params[k], flags[k], x, c, tables[k], factor_q, factor_v, g, dg, pair,
                           pair_slopes, parts, work, out[a:b, a:b])
