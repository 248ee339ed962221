"""Swing-up by energy and balance upright for two joints and one motor (the acrobot, the pendubot).

With ``D = e_a`` (one actuated joint of two, :meth:`gaussqp.Robot.with_actuated`) Theorem 3 meets
one task row exactly. :class:`SwingUpTask` asks for the acceleration of one joint ``j``,
``A = e_jᵀ``: on the actuated joint this is Spong's collocated partial feedback linearisation, on
the passive joint the non-collocated one, which needs the inertial coupling ``m_pa ≠ 0``
(``docs/derivations.md``, "Underactuated: partial feedback linearisation"). Its ``b`` is

* away from upright, energy pumping (Spong, "The swing up control problem for the Acrobot",
  IEEE Control Systems 1995; Tedrake, *Underactuated Robotics*, ch. 3):
  ``v = −k_P (q_j − q_j*) − k_D q̇_j + k_E sat(ẽ q̇_o)`` with ``ẽ = E(q, q̇) − E(q*, 0)`` the total
  energy's excess over the upright rest, ``o`` the other joint and ``sat`` a clip at
  ``energy_sat`` (none by default);
* inside the catch region, a linear-quadratic regulator on the task's own linearisation about
  upright, ``v = −K x`` with ``x = (q ⊖ q*, q̇)`` (angles wrapped to (−π, π]): with the task met,
  ``q̈_j = v`` and the passive joint's row of ``M q̈ + h = D u`` gives the other acceleration, so
  ``ẋ ≈ A x + B v`` about ``(q*, 0)`` and ``K = R⁻¹ Bᵀ S`` from the Riccati equation
  (``scipy.linalg.solve_continuous_are``).

The catch region is the level set ``xᵀ S x ≤ ρ`` of the regulator's cost-to-go on which the
linearised balance torque ``u ≈ −K_τ x`` stays within ``catch_torque``,
``ρ = τ_c² / (K_τ S⁻¹ K_τᵀ)``, with the task joint within ``catch_angle`` of upright (a folded
elbow can lie inside the ellipsoid, where the linearisation is far off). The switch reads the
state only: the task keeps no memory between ticks.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from ..errors import DefinitionError
from ..linalg import as_real, as_scalar, as_vector
from ..robot import Robot, RobotState
from .base import Task, TaskEquation, named

#: Tip within this angle of upright [deg], for the last :data:`HOLD_S` of a run: it reached upright.
UPRIGHT_TOL_DEG = 5.0
HOLD_S = 1.0  #: [s]


def _wrap(angle: np.ndarray) -> np.ndarray:
    """Angles in (−π, π]."""
    return np.pi - np.mod(np.pi - angle, 2.0 * np.pi)


class SwingUpTask(Task):
    """Swing a two-joint, one-motor robot up by energy pumping and balance it upright (a regulator
    on the task's linearisation), both through one row ``q̈_j = b`` (module docstring).

    Parameters
    ----------
    joint: the joint whose acceleration the task sets (the actuated one: collocated).
    upright: the configuration to reach (default: the robot's neutral ``q = 0``; upright for
        example-robot-data's ``double_pendulum``).
    kp, kd: the pumping law's PD on ``joint`` [1/s², 1/s].
    k_energy: its energy gain ``k_E`` [1/(J·s)]; ``energy_sat``: the clip of ``ẽ q̇_o``
        [J·rad/s] (``None``: none).
    lqr_q: the regulator's state weights (one number or four: two angles, two rates);
        ``lqr_r``: its weight on ``v`` [1/(rad/s²)²].
    catch_torque: the linearised balance torque [N·m] that sizes the catch region.
    catch_angle: the task joint's largest distance from upright in the catch region [rad].
    tip: the frame whose angle about the first joint :meth:`upright_report` reads (default:
        the robot's end effector).
    """

    unit = "rad"  #: of its logged position (both joints' angles from upright) and error

    def __init__(self, joint: str, upright=None, kp: float = 100.0, kd: float = 10.0, k_energy: float = 50.0,
                 energy_sat: float | None = None, lqr_q=(10.0, 10.0, 1.0, 1.0), lqr_r: float = 1e-2,
                 catch_torque: float = 1.5, catch_angle: float = 1.0, tip: str | None = None,
                 name: str | None = None) -> None:
        name = named(name, "swing-up")
        if not isinstance(joint, str) or not joint:
            raise DefinitionError(f"task {name!r}: joint must be a joint name, got {joint!r:.80}")
        super().__init__(name, 1, as_scalar(kp, f"task {name!r}: kp", lo=0.0),
                         as_scalar(kd, f"task {name!r}: kd", lo=0.0))
        self.joint = joint
        self._upright = None if upright is None else as_vector(upright, None, f"task {name!r}: upright")
        self.k_energy = as_scalar(k_energy, f"task {name!r}: k_energy", lo=0.0)
        self.energy_sat = math.inf if energy_sat is None else as_scalar(energy_sat, f"task {name!r}: energy_sat",
                                                                         lo=0.0, lo_open=True)
        weights = as_real(lqr_q, f"task {name!r}: lqr_q").reshape(-1)
        if weights.size not in (1, 4) or not np.all(np.isfinite(weights)) or np.any(weights <= 0):
            raise DefinitionError(f"task {name!r}: lqr_q must be one or four positive weights, got {lqr_q!r:.80}")
        self.lqr_q = np.broadcast_to(weights, (4,)).copy()
        self.lqr_r = as_scalar(lqr_r, f"task {name!r}: lqr_r", lo=0.0, lo_open=True)
        self.catch_torque = as_scalar(catch_torque, f"task {name!r}: catch_torque [N·m]", lo=0.0, lo_open=True)
        self.catch_angle = as_scalar(catch_angle, f"task {name!r}: catch_angle [rad]", lo=0.0, lo_open=True)
        if tip is not None and not isinstance(tip, str):
            raise DefinitionError(f"task {name!r}: tip must be a frame name, got {tip!r:.80}")
        self._tip = tip

    def bind(self, robot: Robot) -> None:
        """Check the robot (two one-velocity joints, one actuator driving one of them), find the
        joints, and design the regulator and its catch region at upright."""
        from scipy.linalg import solve_continuous_are

        where = f"task {self.name!r} on robot {robot.name!r}"
        model = robot.model
        if model.nq != 2 or model.nv != 2 or robot.floating:
            raise DefinitionError(f"{where}: a swing-up needs two joints of one angle each (nq = nv = 2), "
                                  f"got nq = {model.nq}, nv = {model.nv}")
        driven = np.flatnonzero(np.abs(robot.D).sum(axis=1)) if robot.nu == 1 else np.zeros(0, dtype=int)
        if robot.nu != 1 or len(driven) != 1 or not np.isclose(abs(robot.D[driven[0], 0]), 1.0):
            raise DefinitionError(f"{where}: a swing-up needs one motor on one joint (D a column of the identity), got "
                                  f"D = {robot.D.tolist()}; declare it with load_robot(name, actuated=[joint])")
        names = [model.names[i] for i in (1, 2)]
        if self.joint not in names:
            raise DefinitionError(f"{where}: no joint {self.joint!r}; the joints are {names}")
        self._j = names.index(self.joint)
        self._o = 1 - self._j
        self._a = int(driven[0])
        self._p = 1 - self._a
        self._sign = float(robot.D[self._a, 0])
        self.q_upright = np.zeros(2) if self._upright is None else robot.configuration(self._upright,
                                                                                       f"task {self.name!r}: upright")
        self._model, self._data = model, model.createData()
        self.energy_upright = float(pin.computePotentialEnergy(model, self._data, self.q_upright))
        self._A = np.eye(2)[[self._j]]
        self._tip_id = robot.frame_id(self._tip or robot.end_effector or model.frames[-1].name)
        # the dynamics with the task met, linearised about upright at rest (q̈ = 0 there: M's
        # derivatives drop out): C q̈ = (v, −G_p δq) with C = [e_jᵀ; M_p], G = ∂g/∂q
        M = pin.crba(model, self._data, self.q_upright)
        M = np.triu(M) + np.triu(M, 1).T
        G = pin.computeGeneralizedGravityDerivatives(model, self._data, self.q_upright)
        C = np.vstack([np.eye(2)[self._j], M[self._p]])
        if abs(np.linalg.det(C)) <= 1e-12 * np.abs(M).max():
            raise DefinitionError(f"{where}: at upright the passive joint's row does not couple to joint "
                                  f"{self.joint!r} (m = {M[self._p, self._a]:.3g}): no regulator through this task")
        by_v, by_q = np.linalg.solve(C, [1.0, 0.0]), -np.linalg.solve(C, np.vstack([np.zeros(2), G[self._p]]))
        A = np.block([[np.zeros((2, 2)), np.eye(2)], [by_q, np.zeros((2, 2))]])
        B = np.concatenate([np.zeros(2), by_v])[:, None]
        S = solve_continuous_are(A, B, np.diag(self.lqr_q), np.array([[self.lqr_r]]))
        self.K = (B.T @ S / self.lqr_r).reshape(4)
        self.S = S
        # the motor's torque u = ±(M_a q̈ + h_a), linearised with v = −K x: u ≈ −K_τ x
        torque_q = G[self._a] + M[self._a] @ by_q
        self.K_torque = self._sign * (float(M[self._a] @ by_v) * self.K - np.concatenate([torque_q, np.zeros(2)]))
        self.catch_level = self.catch_torque ** 2 / float(self.K_torque @ np.linalg.solve(S, self.K_torque))
        self.closed_loop_poles = np.linalg.eigvals(A - B @ self.K[None, :])

    def offset(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """``x = (q ⊖ q*, q̇)``, the angles wrapped to (−π, π]."""
        return np.concatenate([_wrap(np.asarray(q, dtype=float) - self.q_upright), v])

    def catching(self, q: np.ndarray, v: np.ndarray) -> bool:
        """Whether ``(q, q̇)`` is in the catch region (the regulator answers there)."""
        return self._inside(self.offset(q, v))

    def _inside(self, x: np.ndarray) -> bool:
        return bool(x @ self.S @ x <= self.catch_level and abs(x[self._j]) <= self.catch_angle)

    def energy(self, q: np.ndarray, v: np.ndarray, M: np.ndarray | None = None) -> float:
        """Total energy ``½ q̇ᵀ M q̇ + V(q)`` [J] (``V`` Pinocchio's potential energy)."""
        if M is None:
            M = pin.crba(self._model, self._data, q)
            M = np.triu(M) + np.triu(M, 1).T
        return 0.5 * float(v @ M @ v) + float(pin.computePotentialEnergy(self._model, self._data, q))

    def evaluate(self, state: RobotState, t: float) -> TaskEquation:
        """``A = e_jᵀ``; ``b = −K x`` in the catch region, else the energy-pumping law."""
        q, v = state.q, state.v
        x = self.offset(q, v)
        if self._inside(x):
            b = -float(self.K @ x)
        else:
            excess = self.energy(q, v, state.M) - self.energy_upright
            pump = min(max(excess * v[self._o], -self.energy_sat), self.energy_sat)
            j = self._j
            b = -float(self.Kp[0, 0]) * (q[j] - self.q_upright[j]) - float(self.Kd[0, 0]) * v[j] + self.k_energy * pump
        return TaskEquation(self._A, np.array([b]), x[:2], np.zeros(2), -x[:2], np.zeros(1))

    def tip_angles(self, q: np.ndarray) -> np.ndarray:
        """The tip's angle from upright [deg] at each configuration (rows of ``q``): between the
        first joint→tip vector and its upright direction, both in the plane the first joint
        turns in."""
        model, data = self._model, self._data
        angles: list[float] = []
        for qk in (self.q_upright, *np.atleast_2d(q)):
            pin.computeJointJacobians(model, data, qk)
            pin.updateFramePlacements(model, data)
            axis = pin.getJointJacobian(model, data, 1, pin.WORLD)[3:, 0]
            arm = data.oMf[self._tip_id].translation - data.oMi[1].translation
            arm = arm - (arm @ axis) / (axis @ axis) * axis
            if not angles:
                up = arm
                angles.append(0.0)
                continue
            angles.append(math.degrees(math.atan2(float(np.linalg.norm(np.cross(arm, up))), float(arm @ up))))
        return np.array(angles[1:])

    def upright_report(self, result) -> dict:
        """What a run (:class:`~gaussqp.sim.SimulationResult` of a controller with this task) did:
        ``reached_upright`` — the tip within :data:`UPRIGHT_TOL_DEG` of upright for the last
        :data:`HOLD_S` (false for a shorter run) — and, under ``swing_up``: the time from which it
        stays there to the end (``time_to_upright_s``, ``None`` if it is not there at the end),
        the first tick in the catch region and how many times the region was entered, the tip's
        largest angle over the last second, its final angle, the largest ``|u|``."""
        t, q, v = result.t, result.q, result.v
        angles = self.tip_angles(q)
        near = angles <= UPRIGHT_TOL_DEG
        last = t >= t[-1] - HOLD_S + 1e-9
        held = bool(t[-1] - t[0] >= HOLD_S - 1e-9 and near[last].all())
        away = np.flatnonzero(~near)
        since = None if not near[-1] else float(t[0] if not away.size else t[away[-1] + 1])
        inside = np.array([self.catching(qk, vk) for qk, vk in zip(q, v)])
        entries = int(inside[0]) + int(np.count_nonzero(inside[1:] & ~inside[:-1]))
        return {"reached_upright": held, "swing_up": {
            "time_to_upright_s": since, "first_catch_s": float(t[np.argmax(inside)]) if inside.any() else None,
            "catch_entries": entries, "max_tip_angle_last_s_deg": float(angles[last].max()),
            "final_tip_angle_deg": float(angles[-1]), "max_abs_u": float(np.abs(result.u).max()),
            "upright_tol_deg": UPRIGHT_TOL_DEG, "hold_s": HOLD_S}}
