"""Joint-space laws ``u1`` of Theorem 3: the command the answer stays closest to (eq. 13).

A law returns a generalised force ``τ1`` (size ``nv``); the controller maps it to the actuators
with ``u1 = D⁺ τ1`` (identity for a fully actuated arm). Laws add up with ``+``.
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np
import pinocchio as pin

from . import kernels
from .errors import DefinitionError
from .linalg import as_scalar
from .robot import Robot, RobotState


class JointLaw(ABC):
    """Base class: ``torque(state) -> τ1``; ``law_a + law_b`` sums two laws."""

    def bind(self, robot: Robot) -> None:
        """Check sizes against ``robot`` once, before the first tick."""

    @abstractmethod
    def torque(self, state: RobotState) -> np.ndarray:
        """``τ1`` at ``state``: a generalised force of size ``nv`` (N·m / N per joint; the controller
        maps it to the actuators, ``u1 = D⁺ τ1`` or the contact-consistent map). Must not modify
        ``state``; a non-finite ``τ1`` is refused by the controller, naming the law."""

    def __add__(self, other: JointLaw) -> SumLaw:
        return SumLaw(self, other)

    def __radd__(self, other) -> JointLaw:
        if isinstance(other, int) and not isinstance(other, bool) and other == 0:
            return self  # sum(laws) starts from 0
        return SumLaw(other, self)


class SumLaw(JointLaw):
    """``τ1 = Σ τ_i`` of its parts."""

    def __init__(self, *laws: JointLaw) -> None:
        for law in laws:
            if not isinstance(law, JointLaw):
                raise DefinitionError(f"a joint law sums JointLaws (RestPosture() + GravityCompensation()), got "
                                      f"{law!r:.80} ({type(law).__name__})")
        self.laws: list[JointLaw] = [part for law in laws for part in (law.laws if isinstance(law, SumLaw) else [law])]

    def bind(self, robot: Robot) -> None:
        """Bind every part."""
        for law in self.laws:
            law.bind(robot)

    def torque(self, state: RobotState) -> np.ndarray:
        """``Σ τ_i`` of the parts."""
        tau = self.laws[0].torque(state)
        for law in self.laws[1:]:
            tau = tau + law.torque(state)
        return tau

    def __repr__(self) -> str:
        return " + ".join(map(repr, self.laws))


class GravityCompensation(JointLaw):
    """``τ1 = C(q, q̇) + G(q) = −F`` — with it the task part reduces to eq. (14).

    With a measured contact force it also compensates ``Jᵀ F_C`` (the corrected eqs. 35–38)."""

    def torque(self, state: RobotState) -> np.ndarray:
        """``C + G`` (plus ``Jᵀ F_C`` with a measured contact force)."""
        return state.h if state.tau_ext is None else state.h + state.tau_ext

    def __repr__(self) -> str:
        return "GravityCompensation()"


class RestPosture(JointLaw):
    """The evaluation's null-space PD: ``u0 = M (K_P0 (q_rest − q) − K_D0 q̇)``.

    ``q_rest`` defaults to the robot's reference posture (SRDF); ``q_rest − q`` is
    ``pinocchio.difference(q, q_rest)``. ``kd`` defaults to ``2 √kp``.
    """

    def __init__(self, kp: float = 10.0, kd: float | None = None, q_rest: np.ndarray | None = None) -> None:
        self.kp = as_scalar(kp, "RestPosture: kp [1/s²]", lo=0.0)
        self.kd = 2.0 * np.sqrt(self.kp) if kd is None else as_scalar(kd, "RestPosture: kd [1/s]", lo=0.0)
        self._q_rest = q_rest

    def bind(self, robot: Robot) -> None:
        """Resolve ``q_rest`` (the robot's reference posture by default)."""
        self.q_rest = robot.q_rest if self._q_rest is None else robot.configuration(self._q_rest, "RestPosture: q_rest")
        self._model = robot.model

    def torque(self, state: RobotState) -> np.ndarray:
        """``M (k_P (q_rest ⊖ q) − k_D q̇)`` (one compiled call, :func:`gaussqp.kernels.inertia_pd`)."""
        return kernels.inertia_pd(state.M, pin.difference(self._model, state.q, self.q_rest), state.v, self.kp, self.kd)

    def __repr__(self) -> str:
        return f"RestPosture(kp={self.kp}, kd={self.kd})"


def paper_joint_law(kp: float = 10.0, kd: float | None = None) -> SumLaw:
    """The evaluation's ``u1 = u0 + C + G`` (rest-posture PD plus gravity/Coriolis compensation)."""
    return RestPosture(kp, kd) + GravityCompensation()
