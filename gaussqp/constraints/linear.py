"""Arbitrary user inequalities ``G x ≤ h`` on ``x = (q̈, u)``."""

from __future__ import annotations

import numpy as np

from ..errors import DefinitionError, NonFiniteError, ShapeError
from ..linalg import as_matrix, as_real
from ..robot import Robot, RobotState
from .base import Constraint, Rows


class LinearInequality(Constraint):
    """``G [q̈; u] ≤ h`` with ``G`` of shape ``k × (nv + nu)`` (optionally ``lo ≤ G x`` too)."""

    def __init__(self, G, h, lo=None, name: str = "user inequality") -> None:
        self.name = name
        self.G = as_matrix(G, (None, None), f"{name}: G")
        self.h = as_real(h, f"{name}: h").reshape(-1)
        self.lo = np.full(self.h.size, -np.inf) if lo is None else as_real(lo, f"{name}: lo").reshape(-1)
        if self.h.size != self.G.shape[0] or self.lo.size != self.G.shape[0]:
            raise ShapeError(f"{name}: G has {self.G.shape[0]} rows, h {self.h.size}, lo {self.lo.size}")
        if np.any(np.isnan(self.h)) or np.any(np.isnan(self.lo)):
            raise NonFiniteError(f"{name}: h and lo must not hold NaN (use ±inf for no bound)")
        if np.any(self.lo > self.h):
            i = int(np.argmax(self.lo > self.h))
            raise DefinitionError(f"{name}: row {i} has lo = {self.lo[i]:g} > h = {self.h[i]:g}: no x satisfies it")

    def bind(self, robot: Robot) -> None:
        """Check the rows' width against ``nv`` / ``nu``."""
        if self.G.shape[1] != robot.nv + robot.nu:
            raise ShapeError(f"{self.name}: G must have nv + nu = {robot.nv + robot.nu} columns, got {self.G.shape[1]}")
        self._rows = Rows(self.G[:, :robot.nv], self.G[:, robot.nv:], self.lo, self.h,
                          [f"{self.name} row {i}" for i in range(self.h.size)])

    def rows(self, state: RobotState) -> Rows:
        """The user's constant rows ``lo ≤ G_q q̈ + G_u u ≤ hi``."""
        return self._rows
