"""A nonholonomic constraint: a differential-drive base whose two wheels roll without slipping.

The base moves in the floor's plane through three world-axis joints, ``q = (x, y, θ, …)``
(prismatic along world x, prismatic along world y, revolute about world z), and carries two
wheels of radius ``r`` on a common axle through its yaw axis, ``w`` either side of it, turning
about the chassis's y axis (``φ_R``, ``φ_L``; positive forward). Rolling without slipping is three
Pfaffian rows ``a(q) q̇ = 0`` (Campion, Bastin & d'Andréa-Novel 1996, type (2,0) robot;
Yamamoto & Yun 1994 for the mobile manipulator) — not integrable to a constraint on ``q``:

* no lateral slip: ``−sin θ ẋ + cos θ ẏ = 0``;
* the right wheel rolls: ``cos θ ẋ + sin θ ẏ + w θ̇ − r φ̇_R = 0``;
* the left wheel rolls: ``cos θ ẋ + sin θ ẏ − w θ̇ − r φ̇_L = 0``.

At acceleration level, the form of the paper's eq. (4) and of a loop closure
(:class:`~gaussqp.constraints.LoopClosure`), ``a(q) q̈ = −ȧ(q, q̇) q̇ = γ`` with ``ȧ = θ̇ ∂a/∂θ``:

* ``γ_lat = θ̇ (cos θ ẋ + sin θ ẏ)`` — the forward speed times the turn rate;
* ``γ_R = γ_L = θ̇ (sin θ ẋ − cos θ ẏ)`` — minus the lateral speed times the turn rate (zero on
  the constraint, kept so that the rows hold off it too).

The mechanism adds the reaction ``aᵀ λ`` (d'Alembert–Lagrange): ``λ_lat`` the floor's lateral
force on the tyres, ``λ_R``, ``λ_L`` the traction of each wheel (forward on the base, ``−r λ`` on
the wheel's joint). The controller eliminates ``λ`` as it does a closure's (:func:`gaussqp.qp.build`);
the plant (:mod:`gaussqp.sim`) honours the same rows by Gauss's principle.
"""

from __future__ import annotations

import difflib

import numpy as np
import pinocchio as pin

from ..errors import DefinitionError, NonFiniteError, ShapeError
from ..linalg import as_scalar
from ..robot import Robot, RobotState
from .closure import ClosureEquation

#: Pinocchio's joint types the base must have, in this order from the world (a planar base in
#: world coordinates), and the wheels' (revolute about the chassis's y axis).
BASE_JOINT_TYPES = ("JointModelPX", "JointModelPY", "JointModelRZ")
WHEEL_JOINT_TYPE = "JointModelRY"
#: How far [m] a wheel's centre may be from where the rows put it (the URDF's numbers, to rounding).
GEOMETRY_TOL = 1e-6


class DifferentialDrive:
    """The three rolling-without-slipping rows of a two-wheeled base (module docstring).

    Parameters
    ----------
    radius, half_track:
        the wheels' radius ``r`` and the distance ``w`` of each wheel from the yaw axis [m].
    base:
        the base's joints ``(x, y, yaw)``: prismatic along world x, prismatic along world y (its
        parent x's child), revolute about world z (y's child).
    wheels:
        the right and left wheel joints (revolute about the chassis's y axis, children of yaw).
    """

    n_forces = 3  #: rows (and force components: lateral, right traction, left traction)

    def __init__(self, radius: float, half_track: float, base=("base_x", "base_y", "base_yaw"),
                 wheels=("wheel_right", "wheel_left"), name: str = "differential drive") -> None:
        self.radius = as_scalar(radius, f"{name}: wheel radius [m]", lo=0.0, lo_open=True)
        self.half_track = as_scalar(half_track, f"{name}: half-track [m]", lo=0.0, lo_open=True)
        for what, joints in (("base", base), ("wheels", wheels)):
            if isinstance(joints, str) or not hasattr(joints, "__len__") or not all(isinstance(j, str) for j in joints):
                raise DefinitionError(f"{name}: {what} must be a list of joint names, got {joints!r:.80}")
        if len(base) != 3 or len(wheels) != 2:
            raise DefinitionError(f"{name}: base names 3 joints (x, y, yaw) and wheels 2 (right, left), "
                                  f"got {len(base)} and {len(wheels)}")
        joints = list(base) + list(wheels)
        twice = sorted({j for j in joints if joints.count(j) > 1})
        if twice:
            raise DefinitionError(f"{name}: joint(s) {twice} named more than once in base and wheels")
        if not isinstance(name, str) or not name:
            raise DefinitionError(f"a differential drive's name must be a non-empty string, got {name!r:.80}")
        self.base, self.wheels, self.name = tuple(base), tuple(wheels), name

    def bind(self, robot: Robot) -> None:
        """Find the joints in ``robot`` and check the mechanism is the one the rows describe: a
        fixed-base model whose first three joints are the planar base, the wheels on its chassis
        where the rows put them: on the chassis's y axis through the yaw axis, the right one at
        ``y = −w``, the left at ``+w``, their centres ``r`` above the floor the base moves on
        (``z = 0``; within :data:`GEOMETRY_TOL`)."""
        if not isinstance(robot, Robot):
            raise DefinitionError(f"{self.name}: bind() needs a gaussqp.Robot, got {type(robot).__name__}")
        model = robot.model
        known = [model.names[j] for j in range(1, model.njoints)]
        ids = []
        for joint in self.base + self.wheels:
            if joint not in known:
                hint = difflib.get_close_matches(joint, known, n=2, cutoff=0.5)
                raise DefinitionError(f"{self.name} on robot {robot.name!r}: no joint {joint!r}"
                                      + (f"; did you mean {' or '.join(map(repr, hint))}?" if hint else
                                         f" — a nonholonomic base needs planar base joints {BASE_JOINT_TYPES} "
                                         f"and two wheels; its joints are {known[:12]}"))
            ids.append(model.getJointId(joint))
        kinds = [model.joints[j].shortname() for j in ids]
        parents = [model.parents[j] for j in ids]
        if tuple(kinds[:3]) != BASE_JOINT_TYPES or parents[:3] != [0, ids[0], ids[1]]:
            raise DefinitionError(f"{self.name} on robot {robot.name!r}: the base joints {list(self.base)} must be "
                                  f"{BASE_JOINT_TYPES} in series from the world (a planar base in world "
                                  f"coordinates), got {kinds[:3]} with parents {parents[:3]}")
        if kinds[3:] != [WHEEL_JOINT_TYPE] * 2 or parents[3:] != [ids[2]] * 2:
            raise DefinitionError(f"{self.name} on robot {robot.name!r}: the wheels {list(self.wheels)} must be "
                                  f"revolute about the chassis's y axis ({WHEEL_JOINT_TYPE}) on the yaw joint "
                                  f"{self.base[2]!r}, got {kinds[3:]}")
        data = model.createData()
        pin.forwardKinematics(model, data, pin.neutral(model))
        chassis = data.oMi[ids[2]]
        for wheel, side in zip(self.wheels, (-1.0, 1.0)):
            centre = chassis.actInv(data.oMi[model.getJointId(wheel)].translation)
            want = np.array([0.0, side * self.half_track, self.radius])
            if np.abs(centre - want).max() > GEOMETRY_TOL:
                raise DefinitionError(f"{self.name} on robot {robot.name!r}: wheel {wheel!r} is at {centre.round(4).tolist()} "
                                      f"m from the yaw axis at the floor; the rows need {want.tolist()} (the right wheel "
                                      f"at y = −half_track, the left at +half_track, the centre a radius up)")
        self._iv = np.array([model.idx_vs[j] for j in ids])  # x, y, θ, φ_R, φ_L in v
        self._iq = np.array([model.idx_qs[j] for j in ids])
        self._nq, self._nv = model.nq, model.nv

    def _bound(self, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``q``, ``v`` as arrays of the bound robot's sizes (rows: 1-D; a log: 2-D)."""
        if not hasattr(self, "_iv"):
            raise DefinitionError(f"{self.name}: used before bind(robot) (a controller or load_robot binds it)")
        q, v = np.asarray(q, dtype=float), np.asarray(v, dtype=float)
        if q.shape[-1:] != (self._nq,) or v.shape[-1:] != (self._nv,) or q.shape[:-1] != v.shape[:-1]:
            raise ShapeError(f"{self.name}: q and v must have {self._nq} and {self._nv} entries (per row), got shapes "
                             f"{q.shape} and {v.shape}")
        if not (np.isfinite(q).all() and np.isfinite(v).all()):
            raise NonFiniteError(f"{self.name}: q or v contains NaN or inf")
        return q, v

    def rows(self, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(a(q), γ)``: the three rows and their right-hand side ``−ȧ q̇`` (module docstring)."""
        q, v = self._bound(q, v)
        x, y, th = self._iv[:3]
        theta = q[self._iq[2]]
        c, s = np.cos(theta), np.sin(theta)
        xd, yd, thd = v[x], v[y], v[th]
        a = np.zeros((3, self._nv))
        a[0, x], a[0, y] = -s, c
        a[1:, x], a[1:, y] = c, s
        a[1, th], a[2, th] = self.half_track, -self.half_track
        a[1, self._iv[3]] = a[2, self._iv[4]] = -self.radius
        forward = c * xd + s * yd
        lateral = -s * xd + c * yd
        return a, np.array([thd * forward, -thd * lateral, -thd * lateral])

    def equation(self, state: RobotState) -> ClosureEquation:
        """``a(q) q̈ = γ`` at the state (three rows; reactions ``aᵀ λ``)."""
        a, gamma = self.rows(state.q, state.v)
        return ClosureEquation(a, gamma, self.name)

    def lateral_velocity(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """``−sin θ ẋ + cos θ ẏ`` [m/s]: the base's velocity across its wheels' plane (per row of
        ``q``, ``v`` when they are 2-D: a run's log)."""
        q, v = self._bound(q, v)
        q, v = np.atleast_2d(q), np.atleast_2d(v)
        theta = q[:, self._iq[2]]
        return -np.sin(theta) * v[:, self._iv[0]] + np.cos(theta) * v[:, self._iv[1]]

    def wrench(self, lam: np.ndarray) -> np.ndarray:
        """The floor's force on the base through the wheels, in the chassis's axes (x forward, y
        left), about the yaw axis: force ``(λ_R + λ_L, λ_lat, 0)``, torque ``(0, 0, w (λ_R − λ_L))``."""
        lam = np.asarray(lam, dtype=float).reshape(-1)
        if lam.shape != (3,):
            raise ShapeError(f"{self.name}: a wrench is made of its 3 reactions (lateral, right, left), got {lam.size}")
        lat, right, left = lam
        return np.array([right + left, lat, 0.0, 0.0, 0.0, self.half_track * (right - left)])

    def report(self, q: np.ndarray, v: np.ndarray) -> dict:
        """What a run's log says of the drive: ``max_lateral_velocity_mps`` (the largest
        ``|−sin θ ẋ + cos θ ẏ|``), the distance the base drove and its net turn."""
        lateral = self.lateral_velocity(q, v)
        if lateral.size == 0:
            raise DefinitionError(f"{self.name}: a report needs a run's states (q and v have no rows)")
        x, y, th = (np.atleast_2d(q)[:, i] for i in self._iq[:3])
        return {"max_lateral_velocity_mps": float(np.abs(lateral).max()),
                "base": {"distance_m": float(np.hypot(np.diff(x), np.diff(y)).sum()),
                         "displacement_m": [float(x[-1] - x[0]), float(y[-1] - y[0])],
                         "turn_rad": float(th[-1] - th[0])}}
