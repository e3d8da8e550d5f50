"""Builder: a VehicleSpec on a Track → an assembled Exudyn ``MainSystem``.

Bodies are ``NodeRigidBodyRxyz`` + ``ObjectRigidBody``; DOFs a layout does not keep are fixed by
``CoordinateConstraint`` to a ground coordinate. Each suspension element adds its own items through
an :class:`Assembly` (``Element.add_to``, vehicle.spec): springs are ``CartesianSpringDamper`` between
hard points, a damper with series stiffness gets a massless ``NodePoint`` between its spring and
damper, an anti-roll bar is a ``CoordinateSpringDamper`` between roll coordinates.
Every wheelset carries one wheel–rail force element (an ``ObjectGenericODE2``), the car body the
aerodynamic one. Gravity and centrifugal force are mass-proportional loads that depend on the speed
only, so they are Loads; everything state-dependent is a GenericODE2 object (Exudyn's
ComputeLinearizedSystem leaves load user functions out of the Jacobian).

The textbook switches (ContactSpec.textbook, vehicle.spec.TEXTBOOK_TERMS) the builder applies:
'roll_inertia' gives the wheelsets zero roll inertia (their roll follows the contact quasi-statically),
'gravity_roll' adds to every body but the wheelsets a roll spring to the ground that cancels its
gravity roll stiffness (see ``gravity_roll_stiffness``); the wheel–rail elements take the others.
"""
from __future__ import annotations

from dataclasses import dataclass, field, fields

import exudyn as exu
import numpy as np
from exudyn.itemInterface import (
    CoordinateConstraint,
    LoadForceVector,
    LoadMassProportional,
    MarkerBodyMass,
    MarkerBodyPosition,
    MarkerNodeCoordinate,
    NodePointGround,
    NodeRigidBodyRxyz,
    ObjectGround,
    ObjectRigidBody,
)

from aero.coefficients import default_table, load_table
from aero.element import add_aero_element
from wheelrail.element import CreepOptions, WheelRailElement
from wheelrail.wheelset_set import WheelRailSet, add_wheel_rail_set

from .contact_tables import contact_tables_for
from .preload import static_wheel_load, vertical_preloads
from .spec import GROUND, AntiRollBar, ContactSpec, Element, Track, VehicleSpec
from .track import body_acceleration_terms, place, rotation_z

__all__ = ["COORDINATE_NAMES", "PAPER_DOFS", "Coordinate", "BuiltVehicle", "Assembly",
           "gravity_roll_stiffness", "creep_options", "build"]

COORDINATE_NAMES = ("x", "y", "z", "roll", "pitch", "yaw")  # of a NodeRigidBodyRxyz
# Coordinates each body kind keeps free, per DOF set (x is always fixed: constant speed).
FREE = {
    "full": {"carbody": ("y", "z", "roll", "pitch", "yaw"), "frame": ("y", "z", "roll", "pitch", "yaw"),
             "wheelset": ("y", "z", "roll", "yaw"), "other": ("y", "z", "roll", "pitch", "yaw")},
    "paper17": {"carbody": ("y", "roll", "yaw"), "frame": ("y", "roll", "yaw"),
                "wheelset": ("y", "z", "roll", "yaw"), "other": ("y", "z", "roll", "pitch", "yaw")},
}
# The paper's 17 DOFs by (body kind, coordinate) → name pattern.
PAPER_DOFS = {("wheelset", "y"): "y_w{}", ("wheelset", "yaw"): "psi_w{}", ("frame", "y"): "y_t{}",
              ("frame", "roll"): "phi_t{}", ("frame", "yaw"): "psi_t{}", ("carbody", "y"): "y_c",
              ("carbody", "roll"): "phi_c", ("carbody", "yaw"): "psi_c"}
PAPER_ORDER = ("y_w", "psi_w", "y_t", "phi_t", "psi_t", "y_c", "phi_c", "psi_c")


# CreepOptions field → the ContactSpec field that fills it, where the names differ
CREEP_FIELDS = {"kind": "creep"}


@dataclass(frozen=True)
class Coordinate:
    """A free ODE2 coordinate: ``label`` ('frame1.roll', 'yaw_damper1L.x'), its node and index in it."""

    label: str
    node: int
    index: int
    massless: bool = False


@dataclass
class BuiltVehicle:
    """An assembled Exudyn system of a vehicle on a track, with the maps needed to read it."""

    spec: VehicleSpec
    track: Track
    SC: exu.SystemContainer
    mbs: exu.MainSystem
    nodes: dict[str, int]
    objects: dict[str, int]
    headings: dict[str, float]
    coordinates: list[Coordinate]
    wheel_rail: dict[str, WheelRailElement]
    wheel_rail_set: WheelRailSet | None    # the elements as one Exudyn object, in wheel_rail's order
    aero_object: int | None
    aero_table: object | None
    aero_offset: np.ndarray | None
    mass_loads: dict[str, int]
    springs: dict[str, int]
    paper_dofs: dict[str, str] = field(default_factory=dict)  # paper DOF name → coordinate label
    solved_at: tuple[float, float] | None = None  # operating point (V, U_y) of the stored equilibrium
    _ode2_indices: np.ndarray | None = field(default=None, init=False, repr=False)
    _load_vectors: dict = field(default_factory=dict, init=False, repr=False)   # the mass loads' vectors set
    _load_terms: dict = field(default_factory=dict, init=False, repr=False)     # body_acceleration_terms per body
    _speed_loads: list = field(default_factory=list, init=False, repr=False)    # (name, load, terms) with a V² part

    def set_operating_point(self, speed: float, lateral_air_velocity: float = 0.0) -> None:
        """Speed V (m/s, > 0) and lateral air velocity U_y (m/s, track frame) for the next solve."""
        if not speed > 0:
            raise ValueError(f"speed = {speed!r} m/s: must be > 0")
        self.mbs.variables["V"] = float(speed)
        self.mbs.variables["U_y"] = float(lateral_air_velocity)
        if not self._load_terms:
            self._load_terms.update({name: body_acceleration_terms(self.track, self.headings[name])
                                     for name in self.mass_loads})
            for name, load in self.mass_loads.items():   # without a centrifugal part (straight track): set once
                gravity, centrifugal = self._load_terms[name]
                if not any(centrifugal):
                    self._set_load(name, load, list(gravity))
            self._speed_loads.extend((name, load, *self._load_terms[name]) for name, load in self.mass_loads.items()
                                     if any(self._load_terms[name][1]))
        v2 = speed**2
        for name, load, (g0, g1, g2), (c0, c1, c2) in self._speed_loads:   # a ramp calls this at every step
            self._set_load(name, load, [g0 + v2 * c0, g1 + v2 * c1, g2 + v2 * c2])   # body_acceleration, in floats

    def _set_load(self, name: str, load: int, vector: list[float]) -> None:
        if self._load_vectors.get(name) != vector:
            self.mbs.SetLoadParameter(load, "loadVector", vector)
            self._load_vectors[name] = vector

    @property
    def speed(self) -> float:
        return self.mbs.variables["V"]

    def ode2_indices(self) -> np.ndarray:
        """Global ODE2 indices of the free coordinates, in ``coordinates`` order (read-only; the
        assembled system does not change them, so they are looked up once)."""
        if self._ode2_indices is None:
            self._ode2_indices = np.array([self.mbs.GetNodeODE2Index(c.node) + c.index for c in self.coordinates])
            self._ode2_indices.setflags(write=False)
        return self._ode2_indices

    def labels(self) -> list[str]:
        return [c.label for c in self.coordinates]

    def state(self, configuration=exu.ConfigurationType.Initial) -> np.ndarray:
        """Values of the free coordinates (m, rad) in the given configuration (default: initial)."""
        q = self.mbs.systemData.GetODE2Coordinates(configuration)
        return np.asarray(q)[self.ode2_indices()]

    def node_coordinates(self, name: str, configuration=exu.ConfigurationType.Initial):
        """(q, q_t) displacement coordinates of a body's node."""
        n = self.nodes[name]
        return (np.asarray(self.mbs.GetNodeOutput(n, exu.OutputVariableType.Coordinates, configuration)),
                np.asarray(self.mbs.GetNodeOutput(n, exu.OutputVariableType.Coordinates_t, configuration)))


@dataclass
class Assembly:
    """The Exudyn system while a vehicle is built, as an element sees it in ``Element.add_to``.

    mbs: the system; nodes, objects: body name → node / object (fixed bodies have an object only);
    positions (m) and headings (rad) of the bodies on the curve; coordinates: the free coordinates so
    far; springs: element item name → object (read back as deflections); preloads: vertical spring
    name → static force (N, vehicle.preload).
    """

    spec: VehicleSpec
    mbs: exu.MainSystem
    curvature: float
    ground: int
    ground_coordinate: int
    preloads: dict[str, float]
    nodes: dict[str, int] = field(default_factory=dict)
    objects: dict[str, int] = field(default_factory=dict)
    positions: dict[str, np.ndarray] = field(default_factory=dict)
    headings: dict[str, float] = field(default_factory=dict)
    coordinates: list[Coordinate] = field(default_factory=list)
    springs: dict[str, int] = field(default_factory=dict)

    def fix(self, node: int, index: int) -> None:
        """Fix coordinate ``index`` of ``node`` to the ground."""
        marker = self.mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=node, coordinate=index))
        self.mbs.AddObject(CoordinateConstraint(markerNumbers=[self.ground_coordinate, marker]))

    def free(self, label: str, node: int, index: int, massless: bool = False) -> None:
        """Record coordinate ``index`` of ``node`` as the free coordinate ``label``."""
        self.coordinates.append(Coordinate(label, node, index, massless))

    def hard_point(self, body_name: str, point) -> tuple[int, np.ndarray]:
        """Marker at a hard point (vehicle frame, m) of a body and the point's reference position."""
        if body_name == GROUND:
            position, _ = place(point, self.curvature)
            return self.mbs.AddMarker(MarkerBodyPosition(bodyNumber=self.ground, localPosition=position.tolist())), position
        body = self.spec.body(body_name)
        local = np.asarray(point) - np.asarray(body.position)
        position = self.positions[body_name] + rotation_z(self.headings[body_name]) @ local
        return self.mbs.AddMarker(MarkerBodyPosition(bodyNumber=self.objects[body_name], localPosition=local.tolist())), position

    def hard_points(self, element: Element) -> tuple[tuple[int, np.ndarray], tuple[int, np.ndarray]]:
        """hard_point of the element's point_a on body_a and of its point_b on body_b."""
        return self.hard_point(element.body_a, element.point_a), self.hard_point(element.body_b, element.point_b)

    def coordinate_marker(self, body_name: str, coordinate: str) -> int:
        """Marker of a body's node coordinate ('y', 'roll', …); the ground's fixed coordinate (value 0)
        for GROUND and fixed bodies."""
        if body_name not in self.nodes:     # GROUND or a fixed body (VehicleSpec checked the names)
            return self.ground_coordinate
        return self.mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=self.nodes[body_name],
                                                       coordinate=COORDINATE_NAMES.index(coordinate)))


def gravity_roll_stiffness(spec: VehicleSpec, preloads: dict[str, float]) -> dict[str, float]:
    """Gravity roll stiffness (N·m/rad) of every moving body but the wheelsets: Σ F·(z − z_G) over the
    static vertical spring forces F (N, + up) that carry the weight (vehicle.preload) at their hard
    points' heights z above the body's centre of mass z_G (m) — the geometric stiffness of the
    preloaded springs, −m·g·h for a body of weight m·g on springs h below its centre of mass."""
    stiffness = {b.name: 0.0 for b in spec.moving_bodies if b.kind != "wheelset"}
    for e in spec.elements:
        force = preloads.get(e.name)
        if force is None:
            continue
        for body, point, sign in ((e.body_a, e.point_a, -1.0), (e.body_b, e.point_b, 1.0)):
            if body in stiffness:
                stiffness[body] += sign * force * (point[2] - spec.body(body).position[2])
    return stiffness


def creep_options(contact: ContactSpec) -> CreepOptions:
    """The element's creep law, filled by field name from the ContactSpec (CREEP_FIELDS where the names differ)."""
    return CreepOptions(**{f.name: getattr(contact, CREEP_FIELDS.get(f.name, f.name)) for f in fields(CreepOptions)})


def build(spec: VehicleSpec, track: Track, speed: float = 1.0) -> BuiltVehicle:
    """Assemble ``spec`` on ``track`` in a new Exudyn system; the operating point is set to ``speed``."""
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    kappa = track.curvature
    ground = mbs.AddObject(ObjectGround())
    ground_coordinate = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=mbs.AddNode(NodePointGround()), coordinate=0))
    asm = Assembly(spec, mbs, kappa, ground, ground_coordinate, vertical_preloads(spec))
    nodes, objects, headings = asm.nodes, asm.objects, asm.headings
    mass_loads = {}
    textbook = spec.contact.textbook
    for body in spec.bodies:
        position, heading = place(body.position, kappa)
        headings[body.name], asm.positions[body.name] = heading, position
        if body.name in spec.fixed_bodies:
            objects[body.name] = mbs.AddObject(ObjectGround(referencePosition=position.tolist(),
                                                            referenceRotation=rotation_z(heading).tolist()))
            continue
        node = mbs.AddNode(NodeRigidBodyRxyz(referenceCoordinates=[*position, 0.0, 0.0, heading]))
        nodes[body.name] = node
        inertia = list(body.inertia)
        if body.kind == "wheelset" and "roll_inertia" in textbook:
            inertia[0] = 0.0
        objects[body.name] = mbs.AddObject(ObjectRigidBody(mass=body.mass, inertia=[*inertia, 0, 0, 0], nodeNumber=node))
        free = FREE[spec.dof_set][body.kind]
        for index, name in enumerate(COORDINATE_NAMES):
            if name in free:
                asm.free(f"{body.name}.{name}", node, index)
            else:
                asm.fix(node, index)
        marker = mbs.AddMarker(MarkerBodyMass(bodyNumber=objects[body.name]))
        mass_loads[body.name] = mbs.AddLoad(LoadMassProportional(markerNumber=marker, loadVector=[0.0, 0.0, 0.0]))
        if body.dead_load:
            centre = mbs.AddMarker(MarkerBodyPosition(bodyNumber=objects[body.name]))
            mbs.AddLoad(LoadForceVector(markerNumber=centre, loadVector=[0.0, 0.0, -body.dead_load]))

    for element in spec.elements:
        element.add_to(asm)
    if "gravity_roll" in textbook:
        for name, k in gravity_roll_stiffness(spec, asm.preloads).items():
            AntiRollBar(f"textbook_gravity_roll_{name}", GROUND, name, -k).add_to(asm)
    coordinates, springs = asm.coordinates, asm.springs

    table, rigid = contact_tables_for(spec.contact, static_wheel_load(spec))
    gains_of = rigid if spec.contact.describing_geometry == "rigid" else table   # of the describing functions
    creep = creep_options(spec.contact)
    wheel_rail = {}
    for body in spec.moving_bodies:
        if body.kind == "wheelset":
            element = WheelRailElement(table, creep, curvature=kappa, heading=headings[body.name],
                                       spin_inertia=spec.wheelset.spin_inertia, variables=mbs.variables, rigid=rigid,
                                       textbook=textbook, gains_of=gains_of)
            wheel_rail[body.name] = element
    wheel_rail_set = add_wheel_rail_set(mbs, [nodes[n] for n in wheel_rail], list(wheel_rail.values()))[1] \
        if wheel_rail else None

    aero_object = aero_table = ref_offset = None
    if spec.aero.enabled:
        carbody = next(b for b in spec.moving_bodies if b.kind == "carbody")
        aero_table = default_table() if spec.aero.table is None else load_table(spec.aero.table)
        ref_offset = np.asarray(spec.aero.ref_point) - np.asarray(carbody.position)
        aero_object = add_aero_element(mbs, nodes[carbody.name], aero_table, ref_offset.tolist(),
                                       follow_attitude=spec.aero.follow_attitude)

    paper = {}
    for c in coordinates:
        body_name, coordinate = c.label.split(".")
        if body_name in nodes:
            body = spec.body(body_name)
            pattern = PAPER_DOFS.get((body.kind, coordinate))
            if pattern:
                paper[pattern.format(body.index)] = c.label
    order = {prefix: i for i, prefix in enumerate(PAPER_ORDER)}
    paper = dict(sorted(paper.items(), key=lambda kv: (order[kv[0].rstrip("0123456789")], kv[0])))

    mbs.variables["V"], mbs.variables["U_y"] = 1.0, 0.0
    mbs.Assemble()
    built = BuiltVehicle(spec, track, SC, mbs, nodes, objects, headings, coordinates, wheel_rail, wheel_rail_set,
                         aero_object, aero_table, ref_offset, mass_loads, springs, paper)
    built.set_operating_point(speed)
    return built
