"""The interface of a parametrised first-order system ẋ = F(x, V) for the orbit machinery, and a
wrapper of plain functions.

A system has ``dimension`` n, ``rhs(x, V)`` (ẋ, shape (n,)), ``jacobian(x, V)`` (∂F/∂x, (n, n)),
``scale`` (n typical magnitudes of the state's components: tolerances are relative to them),
``names`` (n labels) and ``amplitude(trajectory)`` (the scalar that a bifurcation diagram plots for
an orbit given as samples (k, n)). V is the continuation parameter (for a vehicle, the speed in m/s).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Protocol

import numpy as np

__all__ = ["System", "FunctionSystem", "finite_difference_jacobian", "FD_STEP"]

FD_STEP = 1e-7     # relative step of finite-difference Jacobians (central)


class System(Protocol):
    dimension: int
    scale: np.ndarray
    names: list[str]

    def rhs(self, x: np.ndarray, V: float) -> np.ndarray: ...

    def jacobian(self, x: np.ndarray, V: float) -> np.ndarray: ...

    def amplitude(self, trajectory: np.ndarray) -> float: ...


@dataclass
class FunctionSystem:
    """A System from plain functions ``rhs(x, V)`` and optionally ``jacobian(x, V)`` (central finite
    differences of rhs with steps FD_STEP·max(|x_i|, scale_i) when it is None). ``amplitude``
    defaults to the half peak-to-peak of component 0; ``scale`` to ones."""

    rhs: Callable[[np.ndarray, float], np.ndarray]
    dimension: int
    jacobian_function: Callable[[np.ndarray, float], np.ndarray] | None = None
    names: list[str] = field(default_factory=list)
    scale: np.ndarray | None = None
    amplitude_function: Callable[[np.ndarray], float] | None = None

    def __post_init__(self):
        if not (isinstance(self.dimension, int) and self.dimension > 0):
            raise ValueError(f"dimension = {self.dimension!r}: must be an integer > 0")
        self.scale = np.ones(self.dimension) if self.scale is None else np.asarray(self.scale, dtype=float)
        if self.scale.shape != (self.dimension,) or not np.all(self.scale > 0):
            raise ValueError(f"scale: must be {self.dimension} numbers > 0")
        self.names = list(self.names) or [f"x{i}" for i in range(self.dimension)]

    def jacobian(self, x: np.ndarray, V: float) -> np.ndarray:
        if self.jacobian_function is not None:
            return np.asarray(self.jacobian_function(x, V), dtype=float)
        return finite_difference_jacobian(lambda y: self.rhs(y, V), x, self.scale)

    def amplitude(self, trajectory: np.ndarray) -> float:
        if self.amplitude_function is not None:
            return float(self.amplitude_function(trajectory))
        return float(np.ptp(trajectory[:, 0]) / 2)


def finite_difference_jacobian(f: Callable[[np.ndarray], np.ndarray], x: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """∂f/∂x by central differences, column j with the step FD_STEP·max(|x_j|, scale_j)."""
    x = np.asarray(x, dtype=float)
    columns = []
    for j in range(x.size):
        h = FD_STEP * max(abs(x[j]), scale[j])
        e = np.zeros_like(x)
        e[j] = h
        columns.append((np.asarray(f(x + e)) - np.asarray(f(x - e))) / (2 * h))
    return np.column_stack(columns)
