"""A :class:`~gaussqp.walking.WalkPattern` put on a humanoid: its CoM and feet as tasks, its
contact schedule as events, its heading for the torso, and what a run of it achieved.

The stack a walk brings (the rest — torso, angular momentum, posture — is the user's):

* ``com`` — :class:`~gaussqp.CoMTask` on the pattern's CoM (the DCM plan's ``x(t)``, height held);
* ``left foot``, ``right foot`` — :class:`~gaussqp.FramePoseTask` on each sole frame, following
  :meth:`WalkPattern.foot` (position and yaw). While a foot stands, its contact holds it
  (``J q̈ = −J̇ q̇``, eliminated from the problem), so its task's rows vanish there and it acts
  only in the air;
* the contact schedule — a sole's contact is removed with its force ramped to zero over ``ramp``
  seconds *ending* at lift-off (the pattern's ZMP has left that foot by then), and made again at
  touch-down with its force ramped up over ``ramp`` (:meth:`Controller.add_contact`): its cone
  axes are then the sole's as it landed (:meth:`gaussqp.SoleContact.place`).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from ..contacts import SoleContact
from ..errors import DefinitionError
from ..linalg import as_scalar
from ..robot import Robot
from ..tasks import CoMTask, FramePoseTask
from ..trajectories import Orientation
from .footsteps import FEET, Footstep, wrap_angle
from .pattern import WalkPattern
from .swing import yaw_rotation

#: A touch-down counts as made where it was planned when the sole frame lands within this
#: distance [m] of its footstep (and the robot has not fallen).
LANDED_TOL = 0.05


def start_footsteps(robot: Robot, soles: dict[str, SoleContact], q) -> tuple[Footstep, Footstep]:
    """The two feet where ``robot`` stands at configuration ``q``: each sole frame's world ``(x, y)``
    and the yaw of its forward (x) axis — the plan's start (``soles``: ``"left"`` / ``"right"`` →
    its sole contact)."""
    missing = [foot for foot in FEET if foot not in soles]
    if missing:
        raise DefinitionError(f"a walk needs a sole contact for each foot; missing {missing} (give them as "
                              "{'left': SoleContact(...), 'right': SoleContact(...)})")
    robot.update(robot.configuration(q), np.zeros(robot.nv))
    steps = []
    for foot in FEET:
        M = robot.frame_placement(robot.frame_id(soles[foot].frame))
        steps.append(Footstep(foot, float(M.translation[0]), float(M.translation[1]),
                              math.atan2(M.rotation[1, 0], M.rotation[0, 0])))
    return steps[0], steps[1]


class Heading(Orientation):
    """Upright, facing the mean heading of the two feet: ``R_z(ψ)`` with ``ψ`` the feet's mean yaw
    (the right one's taken the shorter way from the left one), its rate and acceleration the
    mean of theirs — for a torso or base orientation task while the walk turns."""

    def __init__(self, pattern: WalkPattern) -> None:
        self._feet = [pattern.foot(foot) for foot in FEET]

    def rotation(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(R_z(ψ), (0, 0, ψ̇), (0, 0, ψ̈))`` at ``t`` [s]."""
        (Rl, wl, al), (Rr, wr, ar) = (foot.rotation(t) for foot in self._feet)
        yaw_l = math.atan2(Rl[1, 0], Rl[0, 0])
        yaw = yaw_l + 0.5 * wrap_angle(math.atan2(Rr[1, 0], Rr[0, 0]) - yaw_l)
        return yaw_rotation(yaw), 0.5 * (wl + wr), 0.5 * (al + ar)


class Walk:
    """The tasks and contact events that walk ``pattern`` with the sole contacts ``soles``
    (``"left"`` / ``"right"`` → :class:`~gaussqp.SoleContact`, the controller's own).

    ``com_gains``, ``foot_gains``: ``(kp, kd)`` of the CoM and foot tasks; ``com_priority``,
    ``foot_priority``: their levels (``None``: hard tasks, for a weighted stack); ``ramp`` [s]:
    each contact's force ramp at lift-off and touch-down.
    """

    def __init__(self, pattern: WalkPattern, soles: dict[str, SoleContact], *, com_gains=(100.0, 20.0),
                 foot_gains=(400.0, 40.0), com_priority: int | None = 0, foot_priority: int | None = 1,
                 ramp: float = 0.05) -> None:
        if not isinstance(pattern, WalkPattern):
            raise DefinitionError(f"Walk needs a WalkPattern, got {type(pattern).__name__}")
        bad = {foot: type(c).__name__ for foot, c in soles.items() if not isinstance(c, SoleContact)}
        if bad or set(soles) != set(FEET):
            raise DefinitionError(f"Walk needs exactly the sole contacts {list(FEET)} (SoleContact each), got "
                                  f"{ {foot: type(c).__name__ for foot, c in soles.items()} }")
        self.pattern, self.soles = pattern, dict(soles)
        self.ramp = as_scalar(ramp, "walk contact ramp [s]", lo=0.0)
        single = min(b - a for (a, kind_a, _), (b, _, _) in zip(pattern.events, pattern.events[1:])
                     if kind_a == "lift_off")
        if self.ramp >= single:
            raise DefinitionError(f"walk contact ramp {self.ramp:g} s must be shorter than a step ({single:g} s)")
        self.com = CoMTask(pattern.com_trajectory(), kp=com_gains[0], kd=com_gains[1], name="com",
                           priority=com_priority)
        self.feet = {foot: FramePoseTask(soles[foot].frame, pattern.foot(foot), pattern.foot(foot), kp=foot_gains[0],
                                         kd=foot_gains[1], name=f"{foot} foot", priority=foot_priority)
                     for foot in FEET}
        self.heading = Heading(pattern)

    @property
    def tasks(self) -> list:
        """The walk's tasks: the CoM, then the two feet."""
        return [self.com, *self.feet.values()]

    def events(self) -> list[tuple[float, Callable]]:
        """``(t, action)`` pairs for :func:`gaussqp.simulate`: each lift-off's contact removal
        (starting ``ramp`` before it) and each touch-down's contact made again."""
        out: list[tuple[float, Callable]] = []
        for t, kind, foot in self.pattern.events:
            name, contact = self.soles[foot].name, self.soles[foot]
            if kind == "lift_off":
                start = max(t - self.ramp, 0.0)
                out.append((start, lambda ctrl, now, name=name, d=t - start: ctrl.remove_contact(name, now, d)))
            else:
                out.append((t, lambda ctrl, now, contact=contact: ctrl.add_contact(contact, now, self.ramp)))
        return out

    def report(self, result, plant: Robot) -> dict:
        """What the run achieved against the plan (``result``: the :class:`~gaussqp.SimulationResult`;
        ``plant``: the robot it ran on): ``steps_planned``; ``steps_completed`` (touch-downs whose
        sole frame landed within :data:`LANDED_TOL` of the planned footstep, before any fall);
        ``distance_m`` (length of the ground track of the two sole frames' midpoint — the CoM's
        sway left out) and ``mean_speed_mps`` over the walk;
        ``com_rms_m`` (CoM against the pattern, over the run), ``zmp_rms_m`` (the floor's centre of
        pressure — the normal-force-weighted mean of the plant's contact points — against the
        pattern's ZMP), ``max_torque_jump`` (largest one-tick change of any actuator command more
        than ``ramp + 0.05`` s from a touch-down or lift-off, in the actuators' unit) and
        ``tick_median_s`` (the controller's compute time per tick)."""
        import pinocchio as pin

        from ..environment import contacts_of

        t, q = result.t, result.q
        data = plant.model.createData()
        fids = {foot: plant.frame_id(self.soles[foot].frame) for foot in FEET}
        points = contacts_of(plant)
        point_fids = [plant.frame_id(c.frame) for c in points]
        normals = (np.zeros((t.size, 0)) if result.constraint_forces is None or not points else
                   result.constraint_forces.reshape(t.size, len(points), 3)[:, :, 2])
        com, mid, zmp = np.empty((t.size, 3)), np.empty((t.size, 2)), np.full((t.size, 2), np.nan)
        for k in range(t.size):
            com[k] = pin.centerOfMass(plant.model, data, q[k])
            pin.updateFramePlacements(plant.model, data)
            mid[k] = 0.5 * sum(data.oMf[fid].translation[:2] for fid in fids.values())
            total = normals[k].sum() if normals.size else 0.0
            if total > 1.0:
                where = np.array([data.oMf[f].act(c.offset)[:2] for f, c in zip(point_fids, points)])
                zmp[k] = normals[k] @ where / total
        target = np.array([self.pattern.com(float(tk)).pos for tk in t])
        planned_zmp = np.array([self.pattern.zmp(float(tk)) for tk in t])
        zmp_gap = np.linalg.norm(zmp - planned_zmp, axis=1)
        zmp_gap = zmp_gap[np.isfinite(zmp_gap)]
        distance = float(np.sum(np.linalg.norm(np.diff(mid[::10], axis=0), axis=1)))
        walked = min(self.pattern.duration, float(t[-1]))
        completed = 0
        steps = iter(step for _, step, _ in self.pattern.plan.transitions())
        for time, kind, foot in self.pattern.events:
            if kind != "touch_down":
                continue
            planned = next(steps)
            k = int(np.searchsorted(t, time + self.ramp))
            if k >= t.size:
                break
            pin.framesForwardKinematics(plant.model, data, q[k])
            where = data.oMf[fids[foot]].translation
            if np.hypot(where[0] - planned.x, where[1] - planned.y) > LANDED_TOL or abs(where[2]) > LANDED_TOL:
                break
            completed += 1
        quiet = np.ones(t.size - 1, dtype=bool)
        for time, _, _ in self.pattern.events:
            quiet &= np.abs(t[1:] - time) > self.ramp + 0.05
        jumps = np.abs(np.diff(result.u, axis=0)).max(axis=1)
        return {"steps_planned": len(self.pattern.plan.steps), "steps_completed": completed,
                "distance_m": distance, "mean_speed_mps": distance / walked if walked > 0 else 0.0,
                "com_rms_m": float(np.sqrt(np.mean(np.sum((com - target) ** 2, axis=1)))),
                "zmp_rms_m": float(np.sqrt(np.mean(zmp_gap ** 2))) if zmp_gap.size else float("nan"),
                "max_torque_jump": float(jumps[quiet].max()) if quiet.any() else 0.0,
                "tick_median_s": float(np.median(result.ticks["tick_time_s"])) if "tick_time_s" in result.ticks
                else float("nan")}
