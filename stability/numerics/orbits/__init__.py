"""Periodic orbits of a parametrised ODE ẋ = F(x, V), generic (no vehicle in here): ``system`` (the
interface and a wrapper of plain functions), ``flow`` (the implicit trapezoidal rule with the exact
derivatives of its discrete map: the monodromy and the sensitivities to the period and to V),
``shooting`` (periodic orbits by Newton on x(T) − x(0) with a phase condition, Floquet multipliers,
a start from a Hopf point) and ``continuation`` (pseudo-arclength continuation of orbits in V, with
folds, period doubling, Neimark–Sacker points and the branch's ends located)."""

from stability.numerics.orbits.system import FunctionSystem, System
from stability.numerics.orbits.flow import Flow, FlowError, trapezoidal
from stability.numerics.orbits.shooting import (Orbit, Section, ShootingError, flow_section, hopf_start,
                                                periodic_orbit, velocity_section)
from stability.numerics.orbits.continuation import (Branch, ContinuationOptions, SpecialPoint, branch_from_hopf,
                                                    continue_branch)

__all__ = ["System", "FunctionSystem", "Flow", "FlowError", "trapezoidal", "Orbit", "Section", "ShootingError",
           "flow_section", "velocity_section", "periodic_orbit", "hopf_start", "Branch", "SpecialPoint",
           "continue_branch", "branch_from_hopf", "ContinuationOptions"]
