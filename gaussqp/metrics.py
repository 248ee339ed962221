"""Metrics ``N`` of the motor-command cost ``(u − u1)ᵀ N (u − u1)`` (paper eq. 4 and 13).

A metric never hands out ``N`` itself: it gives a factor ``L`` with ``L Lᵀ = N⁻¹``, which is
all Theorem 1 needs (``u = u1 + L (A M⁻¹ D L)⁺ r``; any such factor gives the same ``u`` as the
paper's symmetric root ``N^{-1/2}``). Choices:

==============  ===================================  =====================================
name            N                                    factor L (L Lᵀ = N⁻¹)
==============  ===================================  =====================================
``"M^-2"``      M⁻²  (resolved acceleration, eq. 29)  M
``"M^-1"``      M⁻¹  (Khatib, eq. 30)                  lower Cholesky factor of M
``"I"``         I    (eq. 31)                          I
torque limits   diag(1/τ_max)                         diag(√τ_max)
an SPD array    N                                     R⁻ᵀ with N = R Rᵀ (triangular solve)
a callable      N(state), an SPD array per tick       as for an array
==============  ===================================  =====================================

When ``D ≠ I`` (muscles; a floating base, where ``D`` selects the 32 actuated joints of Talos
out of 38 velocity coordinates) the command ``u`` lives on the actuators, not on the joints, and
``M⁻²``, ``M⁻¹`` — weights on generalised forces, the operational-space metrics of eqs. (29) and
(30) — are not defined on it: they are refused with a message naming the alternatives. Defined
on actuators: ``"I"`` (the least sum of squared commands: physically the Joule heating of equal
motors), ``"torque-limited"`` (``diag(1/τ_max)``: each actuator's command as a fraction of its
capacity, so that weak wrist motors are spared first — the paper's practical choice), and any
SPD array or callable of size ``nu``.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable

import numpy as np

from .errors import MetricError
from .linalg import as_matrix, as_real, lower_inverse_transpose_apply, spd_lower_factor
from .robot import RobotState


class Metric(ABC):
    """Base class: ``factor(state)`` returns ``L`` (``m × m``) with ``L Lᵀ = N⁻¹``, or ``None`` for ``N = I``."""

    name = "custom"
    needs_square_actuation = False

    @abstractmethod
    def factor(self, state: RobotState) -> np.ndarray | None:
        """``L`` with ``L Lᵀ = N⁻¹`` at ``state`` (``nu × nu``, any factor: the answer of Theorem 3
        depends on ``N`` only), or ``None`` for ``N = I``. The effort ``(u − u1)ᵀ N (u − u1)`` is in
        the actuators' units squared times ``N``'s. Raises :class:`~gaussqp.MetricError` when ``N``
        is not symmetric positive definite or not ``nu × nu``."""

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.name!r})"


class InverseInertiaSquared(Metric):
    """``N = M⁻²``: the answer decouples kinematics from dynamics (eq. 29). ``L = M``."""

    name = "M^-2"
    needs_square_actuation = True

    def factor(self, state: RobotState) -> np.ndarray:
        """``L = M`` (``N⁻¹ = M²``)."""
        return state.M


class InverseInertia(Metric):
    """``N = M⁻¹``: dynamically consistent, gauge invariant (eq. 30). ``L = chol(M)``."""

    name = "M^-1"
    needs_square_actuation = True

    def factor(self, state: RobotState) -> np.ndarray:
        """``L = chol(M)`` (``N⁻¹ = M``), the factor already computed for ``M⁻¹``."""
        return state.M_solver.lower()


class Identity(Metric):
    """``N = I``: the plain squared motor command (eq. 31)."""

    name = "I"

    def factor(self, state: RobotState) -> None:
        """``None``: ``N = I``."""
        return None


class Diagonal(Metric):
    """``N = diag(w)`` for positive weights; ``torque_limited`` builds ``w = 1/τ_max``."""

    def __init__(self, weights: np.ndarray, name: str = "diag") -> None:
        w = as_real(weights, f"metric {name!r}: diagonal weights").reshape(-1)
        if not w.size or not np.all(np.isfinite(w)) or np.any(w <= 0):
            raise MetricError(f"metric {name!r}: diagonal weights must be finite and > 0, got {w}")
        self.name = name
        self._L = np.diag(1.0 / np.sqrt(w))

    def factor(self, state: RobotState) -> np.ndarray:
        """``L = diag(1 / √w)``."""
        return self._L


def torque_limited(u_max: np.ndarray) -> Diagonal:
    """The paper's practical metric ``N = diag(τ_max,1⁻¹, …, τ_max,m⁻¹)`` (after eq. 31)."""
    u_max = as_real(u_max, "torque-limited metric: u_max")
    if np.any(u_max <= 0):
        raise MetricError(f"torque-limited metric needs actuator limits > 0, got {u_max}")
    if not np.all(np.isfinite(u_max)):
        raise MetricError("torque-limited metric needs finite actuator limits; this robot has inf ones")
    return Diagonal(1.0 / u_max, name="torque-limited")


def factor_of(N: np.ndarray, name: str = "N") -> np.ndarray:
    """``L = R⁻ᵀ`` with ``N = R Rᵀ`` (Cholesky), so that ``L Lᵀ = N⁻¹``; checks that N is SPD."""
    R = spd_lower_factor(N, name)
    return lower_inverse_transpose_apply(R, np.eye(N.shape[0]))


class Matrix(Metric):
    """A constant user SPD matrix ``N`` (checked once, factored once)."""

    def __init__(self, N: np.ndarray, name: str = "custom") -> None:
        N = as_matrix(N, (None, None), f"metric {name!r}")
        self.name = name
        self.size = N.shape[0]
        self._L = factor_of(N, f"metric {name!r}")

    def factor(self, state: RobotState) -> np.ndarray:
        """``L = R⁻ᵀ`` for the given ``N = R Rᵀ`` (computed once, at construction)."""
        if self.size != state.robot.nu:
            raise MetricError(f"metric {self.name!r} is {self.size}×{self.size}, robot has {state.robot.nu} actuators")
        return self._L


class StateDependent(Metric):
    """``N = fn(state)``, an SPD ``m × m`` array evaluated (and checked) every tick."""

    def __init__(self, fn: Callable[[RobotState], np.ndarray], name: str | None = None) -> None:
        self.fn = fn
        self.name = name or str(getattr(fn, "__name__", "callable"))

    def factor(self, state: RobotState) -> np.ndarray:
        """``L`` of the callable's ``N(state)``, checked SPD and ``nu × nu`` every tick."""
        m = state.robot.nu
        return factor_of(as_matrix(self.fn(state), (m, m), f"metric {self.name!r}"), f"metric {self.name!r}")


MetricLike = str | Metric | np.ndarray | Callable[[RobotState], np.ndarray]
_NAMED: dict[str, Callable[[], Metric]] = {"M^-2": InverseInertiaSquared, "M^-1": InverseInertia, "I": Identity}


def as_metric(metric: MetricLike, robot=None) -> Metric:
    """Turn a name (``"M^-2"``, ``"M^-1"``, ``"I"``, ``"torque-limited"``), array or callable into a :class:`Metric`."""
    if isinstance(metric, Metric):
        chosen = metric
    elif isinstance(metric, str):
        if metric == "torque-limited":
            if robot is None:
                raise MetricError("the 'torque-limited' metric needs a robot for its limits")
            chosen = torque_limited(robot.u_max)
        elif metric in _NAMED:
            chosen = _NAMED[metric]()
        else:
            raise MetricError(f"unknown metric {metric!r}; choose one of {sorted(_NAMED) + ['torque-limited']}, "
                              "an SPD array, or a callable of the state")
    elif callable(metric):
        chosen = StateDependent(metric)
    else:
        chosen = Matrix(metric)
        if robot is not None and chosen.size != robot.nu:
            raise MetricError(f"metric is {chosen.size}×{chosen.size}, robot {robot.name!r} has {robot.nu} actuators: "
                              f"N must be {robot.nu}×{robot.nu}")
    if robot is not None and chosen.needs_square_actuation and not robot.fully_actuated:
        raise MetricError(f"metric {chosen.name!r} is defined on joint torques; robot {robot.name!r} has "
                          f"a {robot.D.shape[0]}×{robot.D.shape[1]} actuation matrix D ≠ I — use 'I', "
                          "'torque-limited' or an SPD array of size "
                          f"{robot.nu}")
    return chosen
