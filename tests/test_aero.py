"""Tests of the aero package: coefficient tables, relative wind, loads, Exudyn force element."""

import dataclasses

import exudyn as exu
import numpy as np
import pytest
from exudyn.itemInterface import (CoordinateSpringDamper, LoadForceVector, LoadTorqueVector,
                                  MarkerNodeCoordinate, MarkerNodeRigid, NodePointGround,
                                  NodeRigidBodyRxyz, ObjectRigidBody)
from exudyn.rigidBodyUtilities import RotXYZ2RotationMatrix

from aero import (AeroTable, Wind, add_aero_element, aero_loads, aero_loads_rotated, default_table,
                  lateral_air_velocity, load_table, relative_wind, save_table, shift_moment_point)

V300 = 300 / 3.6
U_PAPER = 10.7


@pytest.fixture(scope="module")
def table():
    return default_table()


def rot_z(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])


def rot_x(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0, 0], [0, c, -s], [0, s, c]])


def by_hand(table, beta, speed2):
    """Paper eq. 4 with the documented coefficient signs, body axes."""
    cd, cs, cl, cmx, cmy, cmz = table.at(beta)
    q = 0.5 * table.rho * speed2
    A, L = table.area, table.length
    return np.array([-q * A * cd, q * A * cs, q * A * cl, -q * A * L * cmx, -q * A * L * cmy, q * A * L * cmz])


# ---------------------------------------------------------------- relative wind and Wind

def test_beta_paper_330kmh():
    # Paper §2.2: V = 330 km/h, U = 10.7 m/s gives 6.67 deg. atan gives 6.658 deg; the paper's
    # end-of-curve value (6.58 deg) is likewise ~0.01 deg above atan (6.572 deg), so it rounds up.
    beta, speed2 = relative_wind(330 / 3.6, U_PAPER)
    assert np.degrees(beta) == pytest.approx(6.67, abs=0.02)
    assert speed2 == pytest.approx((330 / 3.6) ** 2 + U_PAPER**2, rel=1e-15)


def test_relative_wind_signs_and_limits():
    assert relative_wind(50.0, -5.0)[0] == pytest.approx(-np.arctan(0.1))
    assert relative_wind(0.0, 3.0) == pytest.approx((np.pi / 2, 9.0))
    beta, speed2 = relative_wind(np.array([10.0, 20.0]), np.array([10.0, 0.0]))
    np.testing.assert_allclose(beta, [np.pi / 4, 0.0])
    np.testing.assert_allclose(speed2, [200.0, 400.0])
    for V, U in ((-1.0, 0.0), (np.nan, 0.0), (10.0, np.inf)):
        with pytest.raises(ValueError, match="V =|U_y ="):
            relative_wind(V, U)


def test_wind_directions():
    left_curve, right_curve = 1 / 6000, -1 / 6000
    outer = Wind.from_signed(U_PAPER)
    inner = Wind.from_signed(-U_PAPER)
    assert (outer.speed, outer.towards) == (U_PAPER, "outer")
    assert (inner.speed, inner.towards) == (U_PAPER, "inner")
    # outer rail of a left curve is the right one (-y)
    assert lateral_air_velocity(outer, left_curve) == -U_PAPER
    assert lateral_air_velocity(inner, left_curve) == U_PAPER
    assert lateral_air_velocity(outer, right_curve) == U_PAPER
    assert lateral_air_velocity(inner, right_curve) == -U_PAPER
    for curvature in (left_curve, 0.0, right_curve):
        assert lateral_air_velocity(Wind(3.0, "left"), curvature) == 3.0
        assert lateral_air_velocity(Wind(3.0, "right"), curvature) == -3.0
    assert lateral_air_velocity(Wind.from_signed(0.0), 0.0) == 0.0


def test_wind_errors():
    with pytest.raises(ValueError, match="towards.*straight track"):
        lateral_air_velocity(Wind(5.0, "outer"), 0.0)
    with pytest.raises(ValueError, match="Wind.speed.*>= 0"):
        Wind(-1.0, "left")
    with pytest.raises(ValueError, match="Wind.speed"):
        Wind(float("nan"), "left")
    with pytest.raises(ValueError, match="Wind.towards.*'outer', 'inner', 'left', 'right'"):
        Wind(1.0, "windward")
    with pytest.raises(ValueError, match="signed wind speed"):
        Wind.from_signed(float("inf"))
    with pytest.raises(ValueError, match="curvature"):
        lateral_air_velocity(Wind(1.0, "left"), float("nan"))


# ---------------------------------------------------------------- coefficient table

def test_default_table_metadata(table):
    assert "REPRESENTATIVE" in table.source
    assert (table.area, table.length, table.rho) == (10.0, 3.0, 1.225)
    assert "top-of-rail" in table.ref_point
    assert table.beta[0] == 0.0 and table.beta_max == pytest.approx(np.pi / 2)


def test_table_interpolates_knots_and_parity(table):
    np.testing.assert_allclose(table.at(table.beta), table.coefficients, rtol=0, atol=1e-12)
    beta = np.radians(np.linspace(0.3, 89.7, 40))
    odd = np.array([False, True, False, True, False, True])  # C_S, C_Mx, C_Mz
    pos, neg = table.at(beta), table.at(-beta)
    np.testing.assert_allclose(neg[:, odd], -pos[:, odd], rtol=1e-14)
    np.testing.assert_allclose(neg[:, ~odd], pos[:, ~odd], rtol=1e-14)


def test_table_smooth_across_zero(table):
    h = 1e-6
    slope_right = (table.at(2 * h) - table.at(h)) / h
    slope_left = (table.at(-h) - table.at(-2 * h)) / h
    np.testing.assert_allclose(slope_right, slope_left, atol=1e-4)
    even = [0, 2, 4]
    np.testing.assert_allclose(slope_right[even], 0.0, atol=1e-4)
    assert slope_right[1] > 1.0  # side force grows with yaw


def test_table_range_errors(table):
    with pytest.raises(ValueError, match="outside the table"):
        table.at(np.pi / 2 + 0.01)
    with pytest.raises(ValueError, match="finite"):
        table.at(np.nan)


def test_table_validation(table):
    fields = {f.name: getattr(table, f.name) for f in dataclasses.fields(table) if f.init}
    with pytest.raises(ValueError, match="C_S.*odd.*beta = 0"):
        AeroTable(**{**fields, "C_S": table.C_S + 0.01})
    with pytest.raises(ValueError, match="strictly increasing"):
        AeroTable(**{**fields, "beta": table.beta[[0, 2, 1, *range(3, table.beta.size)]]})
    with pytest.raises(ValueError, match="area.*> 0"):
        AeroTable(**{**fields, "area": -1.0})
    with pytest.raises(ValueError, match="C_L\\[3\\].*finite"):
        AeroTable(**{**fields, "C_L": np.where(np.arange(table.beta.size) == 3, np.nan, table.C_L)})
    with pytest.raises(ValueError, match="C_D: 2 values"):
        AeroTable(**{**fields, "C_D": [0.2, 0.3]})
    with pytest.raises(ValueError, match="pi/2"):
        AeroTable(**{**fields, "beta": table.beta * 1.1})


def test_csv_round_trip(table, tmp_path):
    path = tmp_path / "t.csv"
    save_table(table, path)
    back = load_table(path)
    np.testing.assert_allclose(back.beta, table.beta, rtol=1e-15)
    np.testing.assert_array_equal(back.coefficients, table.coefficients)
    for name in ("area", "length", "rho", "ref_point", "source"):
        assert getattr(back, name) == getattr(table, name)
    # a user table with other metadata and a different column order
    custom = AeroTable(beta=np.radians([0.0, 30.0, 60.0]), C_D=[0.3, 0.5, 0.4], C_S=[0, 2.5, 4.0],
                       C_L=[0.1, 1.0, 2.0], C_Mx=[0, 1.5, 2.5], C_My=[0.1, 0.2, 0.3],
                       C_Mz=[0, 3.0, 2.0], area=11.5, length=2.5, rho=1.2,
                       ref_point="centre of mass", source="test")
    save_table(custom, path)
    lines = path.read_text().splitlines()
    header_at = next(i for i, line in enumerate(lines) if line.startswith("beta_deg"))
    cols = lines[header_at].split(",")
    order = [0, 6, 5, 4, 3, 2, 1]
    shuffled = [",".join(cols[j] for j in order)]
    shuffled += [",".join(line.split(",")[j] for j in order) for line in lines[header_at + 1:]]
    path.write_text("\n".join(lines[:header_at] + shuffled) + "\n")
    back = load_table(path)
    np.testing.assert_array_equal(back.C_Mz, custom.C_Mz)
    assert (back.area, back.length, back.rho, back.ref_point) == (11.5, 2.5, 1.2, "centre of mass")


GOOD_HEADER = "# area_m2: 10\n# length_m: 3\n# rho_kg_m3: 1.225\n"
GOOD_COLUMNS = "beta_deg,C_D,C_S,C_L,C_Mx,C_My,C_Mz\n"


@pytest.mark.parametrize("text, message", [
    (GOOD_HEADER + "beta_deg,C_D,C_S,C_L,C_Mx,C_My\n0,1,0,1,0,1\n10,1,1,1,1,1\n", "missing column.*C_Mz"),
    (GOOD_HEADER + "beta_deg,C_D,C_S,C_L,C_Mx,C_My,C_Mz,C_X\n0,1,0,1,0,1,0,0\n", "unknown.*C_X"),
    (GOOD_HEADER + GOOD_COLUMNS + "0,1,0,1,0,1,0\n10,1,1,1,1,1,1\n10,1,1,1,1,1,1\n",
     ":7: beta_deg must be strictly increasing"),
    (GOOD_HEADER + GOOD_COLUMNS + "0,1,0,1,0,1,0\n10,1,nan,1,1,1,1\n", ":6: C_S = 'nan'.*finite"),
    (GOOD_HEADER + GOOD_COLUMNS + "0,1,0,1,0,1,0\n10,1,x,1,1,1,1\n", "C_S = 'x' is not a number"),
    (GOOD_HEADER + GOOD_COLUMNS + "0,1,0,1,0,1,0\n10,1,1,1,1,1\n", "6 fields, the header has 7"),
    (GOOD_HEADER + GOOD_COLUMNS + "0,1,0,1,0,1,0\n95,1,1,1,1,1,1\n", "beta_deg must lie in \\[0, 90\\]"),
    (GOOD_HEADER + GOOD_COLUMNS + "5,1,0,1,0,1,0\n10,1,1,1,1,1,1\n", "must start at 0"),
    ("# area_m2: 10\n# rho_kg_m3: 1.225\n" + GOOD_COLUMNS + "0,1,0,1,0,1,0\n10,1,1,1,1,1,1\n",
     "missing metadata.*length_m"),
    (GOOD_HEADER.replace("10", "ten") + GOOD_COLUMNS + "0,1,0,1,0,1,0\n", "area_m2 = 'ten'"),
    (GOOD_HEADER + "# area_m2: 11\n" + GOOD_COLUMNS + "0,1,0,1,0,1,0\n", "area_m2' given twice"),
    (GOOD_HEADER, "no header line"),
])
def test_loader_errors(tmp_path, text, message):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(ValueError, match=message):
        load_table(path)


# ---------------------------------------------------------------- loads

def test_eq4_by_hand_at_a_tabulated_angle(table):
    i = int(np.argmin(np.abs(table.beta - np.radians(10.0))))
    beta = table.beta[i]
    V = 70.0
    U_y = V * np.tan(beta)
    q = 0.5 * 1.225 * (V**2 + U_y**2)
    expected = np.array([-q * 10 * table.C_D[i], q * 10 * table.C_S[i], q * 10 * table.C_L[i],
                         -q * 30 * table.C_Mx[i], -q * 30 * table.C_My[i], q * 30 * table.C_Mz[i]])
    np.testing.assert_allclose(aero_loads(table, V, U_y), expected, rtol=1e-12)


def test_load_signs_wind_towards_minus_y(table):
    Fx, Fy, Fz, Mx, My, Mz = aero_loads(table, V300, -U_PAPER)
    assert Fx < 0 and Fy < 0 and Fz > 0 and Mx > 0
    assert Mz < 0  # nose turned towards the lee side (-y)
    assert My < 0  # nose-up pitch
    np.testing.assert_array_equal(aero_loads(table, V300, 0.0)[[1, 3, 5]], 0.0)


def test_symmetry_in_wind_direction(table):
    for yaw in (0.0, 0.01):
        plus = aero_loads(table, V300, U_PAPER, yaw=yaw)
        minus = aero_loads(table, V300, -U_PAPER, yaw=-yaw)
        np.testing.assert_allclose(minus * [1, -1, 1, -1, 1, -1], plus, rtol=1e-13)


def test_follow_attitude_yaw_shifts_beta(table):
    # nose turned by psi (towards +y): the relative wind (-V, U_y) meets the body at beta + psi
    psi = 0.012
    beta, speed2 = relative_wind(V300, -U_PAPER)
    body = by_hand(table, beta + psi, speed2)
    expected = np.concatenate([rot_z(psi) @ body[:3], rot_z(psi) @ body[3:]])
    np.testing.assert_allclose(aero_loads(table, V300, -U_PAPER, yaw=psi), expected, rtol=1e-12)
    assert not np.allclose(expected, aero_loads(table, V300, -U_PAPER), rtol=1e-3)


def test_follow_attitude_roll_turns_loads(table):
    phi = 0.03
    beta = np.arctan2(-U_PAPER * np.cos(phi), V300)
    body = by_hand(table, beta, V300**2 + U_PAPER**2)
    expected = np.concatenate([rot_x(phi) @ body[:3], rot_x(phi) @ body[3:]])
    np.testing.assert_allclose(aero_loads(table, V300, -U_PAPER, roll=phi), expected, rtol=1e-12)


def test_attitude_order_matches_exudyn(table):
    roll, yaw = 0.04, -0.03
    via_exudyn = aero_loads_rotated(table, V300, U_PAPER, RotXYZ2RotationMatrix([roll, 0.0, yaw]))
    np.testing.assert_allclose(aero_loads(table, V300, U_PAPER, yaw=yaw, roll=roll), via_exudyn,
                               rtol=1e-12)


def test_shift_moment_point():
    lateral = np.array([0.0, 100.0, 0.0, 0.0, 0.0, 0.0])
    # a lateral force at rail level, 2 m below the CG: roll moment +200 N·m about the CG
    np.testing.assert_allclose(shift_moment_point(lateral, [0, 0, -2.0]), [0, 100, 0, 200, 0, 0])
    loads = np.array([1.0, -2.0, 3.0, 4.0, -5.0, 6.0])
    r1, r2 = np.array([0.3, -1.0, 2.0]), np.array([-4.0, 0.5, 1.0])
    twice = shift_moment_point(shift_moment_point(loads, r1), r2)
    np.testing.assert_allclose(twice, shift_moment_point(loads, r1 + r2), rtol=1e-14)
    np.testing.assert_allclose(shift_moment_point(shift_moment_point(loads, r1), -r1), loads, rtol=1e-14)
    stacked = shift_moment_point(np.stack([loads, lateral]), r1)
    np.testing.assert_allclose(stacked[1], shift_moment_point(lateral, r1))
    with pytest.raises(ValueError, match="offset have 3"):
        shift_moment_point(loads, [1.0, 2.0])


# ---------------------------------------------------------------- Exudyn element

REF_OFFSET = np.array([0.5, 0.0, -1.8])  # reference point minus CG, body frame (m)


def build(table, stiffness, reference_yaw=0.0, follow_attitude=None, V=V300, U_y=-U_PAPER):
    """A rigid body on one spring per coordinate; follow_attitude None = no aero element."""
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    node = mbs.AddNode(NodeRigidBodyRxyz(referenceCoordinates=[0.1, -0.2, 1.9, 0.0, 0.0, reference_yaw]))
    mbs.AddObject(ObjectRigidBody(mass=28000.0, inertia=[84560.0, 1.7e6, 1.1e6, 0, 0, 0], nodeNumber=node))
    ground = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=mbs.AddNode(NodePointGround()), coordinate=0))
    for i, k in enumerate(stiffness):
        marker = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=node, coordinate=i))
        mbs.AddObject(CoordinateSpringDamper(markerNumbers=[ground, marker], stiffness=k))
    if follow_attitude is not None:
        add_aero_element(mbs, node, table, REF_OFFSET, follow_attitude=follow_attitude)
    mbs.variables["V"] = V
    mbs.variables["U_y"] = U_y
    mbs.Assemble()
    ss = exu.SimulationSettings()
    ss.solution.file.write = False
    ss.staticSolver.useLoadFactor = False
    ss.staticSolver.verboseMode = 0
    ss.staticSolver.newton.relativeTolerance = 1e-12
    return SC, mbs, node, ss


def static(table, stiffness, **kw):
    SC, mbs, node, ss = build(table, stiffness, **kw)
    mbs.SolveStatic(ss, updateInitialValues=True)
    return np.array(mbs.systemData.GetODE2Coordinates())


STIFF = np.array([1e9, 1e9, 1e9, 1e11, 1e11, 1e11])


@pytest.mark.parametrize("reference_yaw", [0.0, 0.2])
def test_static_solution_equals_compliance_times_cg_loads(table, reference_yaw):
    loads_cg = shift_moment_point(aero_loads(table, V300, -U_PAPER), REF_OFFSET)
    R = rot_z(reference_yaw)  # track frame at the car body -> global
    expected = np.concatenate([R @ loads_cg[:3], R @ loads_cg[3:]]) / STIFF
    q = static(table, STIFF, reference_yaw=reference_yaw, follow_attitude=False)
    np.testing.assert_allclose(q, expected, rtol=1e-5, atol=1e-12)
    q_follow = static(table, STIFF, reference_yaw=reference_yaw, follow_attitude=True)
    np.testing.assert_allclose(q_follow, expected, rtol=1e-4, atol=1e-12)


@pytest.mark.parametrize("follow_attitude", [False, True])
def test_element_reads_speed_and_wind_at_every_solve(table, follow_attitude):
    SC, mbs, node, ss = build(table, STIFF, follow_attitude=follow_attitude)
    for V, U_y in ((V300, -U_PAPER), (200 / 3.6, 5.4), (200 / 3.6, 0.0), (250 / 3.6, 0.0)):   # β = 0 twice
        mbs.variables["V"], mbs.variables["U_y"] = V, U_y
        mbs.SolveStatic(ss, updateInitialValues=True)
        expected = shift_moment_point(aero_loads(table, V, U_y), REF_OFFSET) / STIFF
        np.testing.assert_allclose(mbs.systemData.GetODE2Coordinates(), expected, rtol=1e-4, atol=1e-12)


def test_element_input_errors(table):
    SC, mbs, node, ss = build(table, STIFF)
    with pytest.raises(ValueError, match="ref_offset"):
        add_aero_element(mbs, node, table, [0.0, 1.0])
    point = mbs.AddNode(NodePointGround())
    with pytest.raises(ValueError, match="NodeRigidBodyRxyz"):
        add_aero_element(mbs, point, table, REF_OFFSET)


def test_steady_element_equals_exudyn_dead_loads(table):
    # soft rotational springs: rotations of ~0.05 rad make G(theta) differ visibly from I
    soft = np.array([1e6, 1e6, 1e6, 2e6, 5e5, 3e6])
    q = static(table, soft, follow_attitude=False)
    assert np.max(np.abs(q[3:])) > 0.02
    loads_cg = shift_moment_point(aero_loads(table, V300, -U_PAPER), REF_OFFSET)
    SC, mbs, node, ss = build(table, soft)
    marker = mbs.AddMarker(MarkerNodeRigid(nodeNumber=node))
    mbs.AddLoad(LoadForceVector(markerNumber=marker, loadVector=loads_cg[:3]))
    mbs.AddLoad(LoadTorqueVector(markerNumber=marker, loadVector=loads_cg[3:]))
    mbs.Assemble()
    mbs.SolveStatic(ss, updateInitialValues=True)
    np.testing.assert_allclose(q, mbs.systemData.GetODE2Coordinates(), rtol=1e-9, atol=1e-14)


@pytest.mark.parametrize("follow_attitude", [False, True])
def test_element_jacobian_equals_central_differences(table, follow_attitude):
    """The element's analytic Jacobian (its jacobianUserFunction, as Exudyn's ComputeJacobianODE2RHS
    returns it) = central differences of Exudyn's right-hand side at an attitude off the track frame
    (no springs: the rigid body adds nothing at rest), to 1e-8 of its largest entry (the differences'
    rounding is ~1e-10 of it; the slope of β in the loads is ~1e-2 of it); ∂/∂q̇ = 0."""
    SC, mbs, node, ss = build(table, np.zeros(6), reference_yaw=0.2, follow_attitude=follow_attitude)
    ss.timeIntegration.generalizedAlpha.computeInitialAccelerations = False
    solver = exu.MainSolverImplicitSecondOrder()
    solver.InitializeSolver(mbs, ss)
    q = np.array(mbs.systemData.GetODE2Coordinates()) + [1e-3, -2e-3, 3e-3, 0.03, -0.02, 0.05]

    def rhs(x):
        mbs.systemData.SetODE2Coordinates(x, exu.ConfigurationType.Current)
        solver.ComputeODE2RHS(mbs)
        return np.array(solver.GetSystemResidual())[:6]

    def jacobian(factor_q, factor_v):
        rhs(q)
        solver.ComputeJacobianODE2RHS(mbs, factor_q, factor_v, 0.0)
        return np.array(solver.GetSystemJacobian())[:6, :6]

    h = 1e-6
    numeric = np.column_stack([(rhs(q + h * e) - rhs(q - h * e)) / (2 * h) for e in np.eye(6)])
    J = jacobian(1.0, 0.0)
    assert np.abs(J - numeric).max() <= 1e-8 * np.abs(numeric).max()
    assert np.abs(jacobian(0.0, 1.0)).max() < 1e-8 * np.abs(numeric).max()
    if follow_attitude:
        assert np.abs(J[:3, 3:]).min() > 1e2        # the loads follow every angle


def aero_stiffness(table, follow_attitude):
    """Stiffness contribution of the aero element: K(with) - K(without), 6x6."""
    K = []
    for follow in (follow_attitude, None):
        SC, mbs, node, ss = build(table, STIFF, follow_attitude=follow)
        K.append(mbs.ComputeLinearizedSystem(ss)[1])
    return K[0] - K[1]


def test_linearized_attitude_stiffness(table):
    """K = -dQ/dq of the element against hand derivatives (Exudyn's K has springs positive)."""
    beta, speed2 = relative_wind(V300, -U_PAPER)
    qA = 0.5 * table.rho * speed2 * table.area
    qAL = qA * table.length
    h = 1e-6
    dC = (table.at(beta + h) - table.at(beta - h)) / (2 * h)
    C = table.at(beta)
    Fx, Fy, Fz, Mx, My, Mz = shift_moment_point(aero_loads(table, V300, -U_PAPER), REF_OFFSET)
    off = aero_stiffness(table, follow_attitude=False)
    on = aero_stiffness(table, follow_attitude=True)
    # steady: the force is state independent; only G(theta)^T M varies, through rx and ry
    np.testing.assert_array_equal(off[:3], 0.0)
    np.testing.assert_array_equal(off[:, :3], 0.0)
    np.testing.assert_array_equal(off[:, 5], 0.0)
    np.testing.assert_allclose([off[4, 3], off[5, 3], off[5, 4]], [-Mz, My, -Mx], rtol=1e-5)
    # yaw psi: beta_body = beta + psi and the loads turn by psi; the arm (0.5, 0, -1.8) turns too
    dFx = -qA * (dC[0] + C[1])
    dFy = qA * (dC[1] - C[0])
    dMz = qAL * dC[5] + REF_OFFSET[0] * (dFy - Fx)
    np.testing.assert_allclose([on[0, 5], on[1, 5], on[5, 5]], [-dFx, -dFy, -dMz], rtol=1e-4)
    # roll phi turns the force about x: dFy/dphi = -Fz_body, dFz/dphi = Fy_body
    np.testing.assert_allclose([on[1, 3], on[2, 3]], [qA * C[2], -qA * C[1]], rtol=1e-4)
    assert abs(on[1, 5]) > 1e5  # a real lateral-yaw coupling (N/rad), absent when steady
