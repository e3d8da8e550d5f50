"""All wheelsets' wheel–rail elements of a vehicle as one Exudyn ``ObjectGenericODE2`` over their
nodes: one Python callback per right-hand side for the whole vehicle, evaluated by the compiled
kernel (wheelrail.kernel) once a time integration or the periodic orbits ask for it
(``WheelRailSet.fast``) and while every element uses its own contact splines, by each element's
Python kernel otherwise (a linear analysis, tens of solves, and inside a linearization's quasi-linear
contact functions; the two agree to 1e-9 of the largest force, tests/test_kernel.py). The Jacobian is
block-diagonal: each element's analytic one (WheelRailElement.exudyn_jacobian), compiled likewise.
"""
from __future__ import annotations

import numpy as np
from exudyn.itemInterface import ObjectGenericODE2

from .element import WheelRailElement
from .kernel import LOADS, PARAMS, wheelset_forces, wheelset_jacobians

__all__ = ["WheelRailSet", "add_wheel_rail_set"]

_RAIL, _GAUGE = PARAMS.index("rail_y"), PARAMS.index("gauge")
_Y = LOADS.index("y")


class WheelRailSet:
    """The elements (WheelRailElement, one per wheelset, in node order) evaluated together; q, q_t:
    the six coordinates of each wheelset's node in turn (6·n)."""

    def __init__(self, elements: list[WheelRailElement]):
        self.elements = list(elements)
        inputs = [e.kernel_inputs() for e in self.elements]
        self._params = np.array([p for p, _, _ in inputs], dtype=float)
        self._flags = np.array([f for _, f, _ in inputs], dtype=np.int64)
        splines = list({id(spline): spline for _, _, spline in inputs}.values())   # each table once
        where, first, piece0 = {}, 0, 0      # a spline's first breakpoint, first piece and pieces in _x, _c
        for spline in splines:
            pieces = spline.coefficients.shape[0]
            where[id(spline)] = (first, piece0, pieces)
            first, piece0 = first + pieces + 1, piece0 + pieces
        self._x = np.concatenate([np.asarray(s.x, dtype=float) for s in splines])
        self._c = np.ascontiguousarray(np.concatenate([s.coefficients for s in splines]))
        self._tables = np.array([where[id(spline)] for _, _, spline in inputs], dtype=np.int64)
        self._forces, self._loads = np.zeros(6 * len(self.elements)), np.zeros((len(self.elements), len(LOADS)))
        self._variables = self.elements[0].variables
        self._rails = None       # the rails' offsets that _params holds
        self.evaluations = 0     # compiled kernel evaluations so far (what ``latest`` reports is the last one's)
        self.fast = False        # the compiled kernel for the right-hand sides and Jacobians (module doc): it
                                 # pays for many evaluations; its first call in a process costs ≈ 0.5 s (numba)

    def _current_params(self) -> np.ndarray:
        """The kernel's PARAMS rows with the rails' offsets and gauges as they stand."""
        rails = [(*e.rail, e.gauge) for e in self.elements]
        if rails != self._rails:
            self._params[:, _RAIL:_RAIL + 3] = [r[:3] for r in rails]
            self._params[:, _GAUGE] = [r[3] for r in rails]
            self._rails = rails
        return self._params

    @property
    def compiled(self) -> bool:
        """True when the compiled kernel applies: asked for (``fast``), and every element on its own
        contact splines (no element anywhere has its contact functions replaced for a linearization)."""
        return self.fast and WheelRailElement.replaced == 0

    def _evaluate(self, q, q_t) -> None:
        """The compiled kernel into _forces and _loads, with the speed and the rails' offsets as they
        stand; an element's ``out_of_range`` set as its Python kernel sets it."""
        self.evaluations += 1
        if wheelset_forces(self._variables["V"], np.asarray(q, dtype=float), np.asarray(q_t, dtype=float),
                           self._current_params(), self._flags, self._x, self._c, self._tables, self._forces,
                           self._loads):
            for e, y in zip(self.elements, self._loads[:, _Y]):
                margin = 0.5 * abs(e.gauge)
                if not e.y_range[0] + margin <= y <= e.y_range[1] - margin:
                    e.out_of_range = float(y)

    def generalized_forces(self, q, q_t) -> np.ndarray:
        """(6·n,) every wheelset's WheelRailElement.generalized_forces."""
        if self.compiled:
            self._evaluate(q, q_t)
            return self._forces.copy()
        return np.concatenate([e.generalized_forces(q[6 * k:6 * k + 6], q_t[6 * k:6 * k + 6])
                               for k, e in enumerate(self.elements)])

    def exudyn_forces(self, q, q_t) -> list[float]:
        """What Exudyn's ObjectGenericODE2.forceUserFunction returns: ``generalized_forces`` as a list
        (Exudyn converts a list ≈ 1 µs faster than an array, and the compiled kernel's forces need no
        copy: ≈ 2 µs of a right-hand side's ≈ 44)."""
        if self.compiled:
            self._evaluate(q, q_t)
            return self._forces.tolist()
        return self.generalized_forces(q, q_t).tolist()

    def records(self, q, q_t) -> np.ndarray:
        """(n, len(kernel.LOADS)): each wheelset's row of wheelrail.kernel.LOADS (its wheels' lateral and
        vertical forces in its track frame, as WheelRailElement.wheel_loads; its lateral shift relative
        to the rails, as .lateral_shift, and velocity; ΣY; Y/Q), from the compiled kernel — what a time
        integration records at every step (on the elements' own contact splines, ``compiled``)."""
        self._evaluate(q, q_t)
        return self._loads.copy()

    def latest(self) -> list[list[float]]:
        """The rows of ``records`` at the state and speed of the last compiled evaluation (right-hand side
        or ``records``), as lists: an implicit step ends with the right-hand side at its solution, so a
        time integration reads the records of the state it has reached here without evaluating again."""
        return self._loads.tolist()

    def exudyn_jacobian(self, q, q_t, factor_q: float, factor_v: float) -> np.ndarray:
        """(6·n, 6·n) block-diagonal: each element's WheelRailElement.exudyn_jacobian — compiled
        (kernel.wheelset_jacobians) when ``compiled``, which leaves the forces, ``latest`` and
        ``out_of_range`` to the right-hand sides."""
        n = len(self.elements)
        J = np.zeros((6 * n, 6 * n))
        if self.compiled:
            wheelset_jacobians(self._variables["V"], np.asarray(q, dtype=float), np.asarray(q_t, dtype=float),
                               self._current_params(), self._flags, self._x, self._c, self._tables, -factor_q,
                               -factor_v, J)
            return J
        for k, e in enumerate(self.elements):
            J[6 * k:6 * k + 6, 6 * k:6 * k + 6] = e.exudyn_jacobian(q[6 * k:6 * k + 6], q_t[6 * k:6 * k + 6],
                                                                    factor_q, factor_v)
        return J


def add_wheel_rail_set(mbs, nodes: list[int], elements: list[WheelRailElement]) -> tuple[int, WheelRailSet]:
    """Add the elements (one per node, each a NodeRigidBodyRxyz of a wheelset) as one ObjectGenericODE2
    with the analytic Jacobian (for the static solver, the linearization and the implicit time
    integration); returns (object number, the WheelRailSet)."""
    if len(nodes) != len(elements) or not nodes:
        raise ValueError(f"add_wheel_rail_set: {len(nodes)} nodes for {len(elements)} elements")
    wheelsets = WheelRailSet(elements)

    def force(mbs_, t, item, q, q_t):
        return wheelsets.exudyn_forces(q, q_t)

    def jacobian(mbs_, t, item, q, q_t, factor_q, factor_v):
        return wheelsets.exudyn_jacobian(q, q_t, factor_q, factor_v)

    item = mbs.AddObject(ObjectGenericODE2(nodeNumbers=list(nodes), massMatrix=np.zeros((6 * len(nodes),) * 2),
                                           forceUserFunction=force, jacobianUserFunction=jacobian))
    return item, wheelsets
