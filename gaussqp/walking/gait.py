"""Gaits for point feet (a quadruped's trot): a contact schedule, swing feet, a CoM moving forward
at a given speed, and what a run of it achieved.

A :class:`Gait` is a cycle of *phases*: in each, one group of feet swings for ``swing`` seconds
while the others stand, then every foot stands for ``support`` seconds; the cycle repeats
``cycles`` times between an ``initial`` and a ``final`` stand. A trot (:meth:`Gait.trot`) swings
the diagonal pairs in turn.

:class:`GaitWalk` puts a gait on a robot standing on :class:`~gaussqp.PointContact` feet:

* ``com`` — a :class:`~gaussqp.CoMTask` on :class:`GaitCoM`: during the initial stand the CoM
  moves (minimum jerk) over the centroid of the feet — where the two diagonals cross, so each
  diagonal pair's support line passes under it — then travels along the start heading with a
  speed ramped up over one cycle (``v = V σ(τ)``, ``σ(τ) = 3τ² − 2τ³``: continuous acceleration),
  held at ``speed`` and ramped down over the last cycle to rest;
* ``<foot> foot`` — a :class:`~gaussqp.FramePositionTask` per contact frame on its
  :class:`~gaussqp.walking.FootTrajectory`, each swing a :class:`~gaussqp.walking.SwingTrajectory`
  (minimum jerk forward, a C² lift to ``lift_height``, landing at rest). A foot lands where its
  point under the moving CoM will be in the middle of its next stance (the reference's travel
  then added to where it stood at the start) — the last swing of each foot at the final place;
* the contact schedule — a foot's contact removed with its force ramped to zero over ``ramp``
  seconds ending at lift-off, made again at touch-down with its force ramped up over ``ramp``.

The support phase is where the forces move from one pair to the other: ``ramp`` must fit in it.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from ..contacts import PointContact
from ..errors import DefinitionError
from ..linalg import as_scalar
from ..robot import Robot
from ..tasks import CoMTask, FramePositionTask
from ..trajectories import FixedRotation, MinimumJerk, Orientation, Sample, Trajectory
from .footsteps import Footstep
from .swing import FootTrajectory, SwingTrajectory, yaw_rotation
from .walk import LANDED_TOL

#: Names of a quadruped's feet in the order of :meth:`Gait.trot`'s pairs (front left, front right,
#: rear left, rear right).
QUADRUPED_FEET = ("FL", "FR", "RL", "RR")


class Gait:
    """A contact schedule: ``phases`` (a sequence of groups of foot names; each group swings
    together, the groups in turn), ``swing`` [s] per phase, then ``support`` [s] with every foot
    down; the cycle repeated ``cycles`` times after an ``initial`` stand [s] and before a
    ``final`` one [s]. ``name`` labels it in reports.

    Raises :class:`~gaussqp.DefinitionError` naming what is wrong: no phases or an empty one, a
    foot named twice (in one phase, or in two phases at once), a foot name that is not a string,
    a duration that is not ``> 0``, ``cycles`` not a whole number ``>= 1``.
    """

    def __init__(self, phases: Sequence[Sequence[str]], swing: float, support: float, cycles: int = 4,
                 initial: float = 0.5, final: float = 0.5, name: str = "gait") -> None:
        if isinstance(phases, (str, bytes)) or not isinstance(phases, Sequence) or not phases:
            raise DefinitionError(f"gait: phases must be a non-empty list of groups of feet, e.g. "
                                  f"[['FL', 'RR'], ['FR', 'RL']], got {phases!r:.80}")
        groups: list[tuple[str, ...]] = []
        seen: dict[str, int] = {}
        for k, group in enumerate(phases):
            if isinstance(group, (str, bytes)) or not isinstance(group, Sequence) or not group:
                raise DefinitionError(f"gait: phase {k} must be a non-empty list of foot names, got {group!r:.80}")
            for foot in group:
                if not isinstance(foot, str) or not foot:
                    raise DefinitionError(f"gait: phase {k}: a foot is a non-empty name, got {foot!r:.80}")
                if foot in seen:
                    where = "twice in that phase" if seen[foot] == k else f"in phases {seen[foot]} and {k} at once"
                    raise DefinitionError(f"gait: foot {foot!r} is {where}; each foot swings in one phase of a cycle")
                seen[foot] = k
            groups.append(tuple(group))
        self.phases = groups
        self.swing, self.support, self.initial, self.final = (
            as_scalar(value, f"gait {what} [s]", lo=0.0, lo_open=True) for value, what in
            ((swing, "swing"), (support, "support"), (initial, "initial"), (final, "final")))
        if isinstance(cycles, bool) or not isinstance(cycles, (int, np.integer)) or cycles < 1:
            raise DefinitionError(f"gait: cycles must be a whole number >= 1, got {cycles!r:.80}")
        self.cycles = int(cycles)
        self.name = name
        self.feet = tuple(seen)
        #: ``(t, "lift_off" | "touch_down", foot)`` in time order
        self.events: list[tuple[float, str, str]] = []
        t = self.initial
        for _ in range(self.cycles):
            for group in groups:
                self.events += [(t, "lift_off", foot) for foot in group]
                t += self.swing
                self.events += [(t, "touch_down", foot) for foot in group]
                t += self.support
        self.gait_end = t - self.support  #: the last touch-down [s]
        self.duration = self.gait_end + self.final  #: the whole schedule [s]

    @classmethod
    def trot(cls, swing: float = 0.25, support: float = 0.05, cycles: int = 4, initial: float = 0.5,
             final: float = 0.5, feet: Sequence[str] = QUADRUPED_FEET) -> Gait:
        """The trot: the diagonal pairs ``(feet[0], feet[3])`` and ``(feet[1], feet[2])`` — front
        left with rear right, then front right with rear left — swing in turn."""
        if isinstance(feet, (str, bytes)) or len(feet) != 4:
            raise DefinitionError(f"gait: a trot needs four feet (front left, front right, rear left, rear right), "
                                  f"got {feet!r:.80}")
        return cls([(feet[0], feet[3]), (feet[1], feet[2])], swing, support, cycles, initial, final, "trot")

    @property
    def period(self) -> float:
        """One cycle [s]: every phase's swing and support."""
        return len(self.phases) * (self.swing + self.support)

    def swings(self, foot: str) -> list[tuple[float, float]]:
        """``(lift-off, touch-down)`` times [s] of each swing of ``foot``."""
        lifts = [t for t, kind, f in self.events if f == foot and kind == "lift_off"]
        return [(t, t + self.swing) for t in lifts]

    def support_at(self, t: float) -> tuple[str, ...]:
        """The feet on the ground at ``t`` [s] (a foot is in the air from its lift-off, included, to
        its touch-down, excluded)."""
        return tuple(foot for foot in self.feet if not any(t0 <= t < t1 for t0, t1 in self.swings(foot)))

    def check_feet(self, known: Sequence[str], what: str = "contacts", every: bool = True) -> None:
        """Every foot of the gait among ``known`` (and, with ``every``, every one of ``known``
        swinging), else a :class:`~gaussqp.DefinitionError` naming the unknown or idle feet."""
        unknown = [foot for foot in self.feet if foot not in known]
        if unknown:
            raise DefinitionError(f"{self.name}: unknown foot name(s) {unknown}: the {what} are {list(known)}")
        idle = [foot for foot in known if foot not in self.feet]
        if idle and every:
            raise DefinitionError(f"{self.name}: foot/feet {idle} never swing (the phases are {self.phases}); "
                                  "a gait moves every foot")


class Travel:
    """Distance [m] along a straight line over time: at rest until ``t0``, the speed ramped from 0
    to ``speed`` [m/s] over ``ramp`` [s] (``v = V σ(τ)``, ``σ = 3τ² − 2τ³``), held, ramped back
    to 0 over the ``ramp`` ending at ``t1``, then at rest — ``V (t1 − t0 − ramp)`` in all."""

    def __init__(self, speed: float, t0: float, t1: float, ramp: float) -> None:
        self.speed = as_scalar(speed, "gait speed [m/s]")
        self.t0, self.t1 = t0, t1
        self.ramp = as_scalar(ramp, "gait speed ramp [s]", lo=0.0, lo_open=True)
        if 2.0 * self.ramp > t1 - t0 + 1e-12:
            raise DefinitionError(f"gait: speed ramps of {self.ramp:g} s do not fit in the {t1 - t0:g} s of stepping")
        self.distance = self.speed * (t1 - t0 - self.ramp)

    def __call__(self, t: float) -> tuple[float, float, float]:
        """``(s, ṡ, s̈)`` at ``t`` [s]."""
        V, T = self.speed, self.ramp
        if t <= self.t0:
            return 0.0, 0.0, 0.0
        if t >= self.t1:
            return self.distance, 0.0, 0.0
        if t < self.t0 + T:  # ramp up: ∫σ = τ³ − τ⁴/2
            u = (t - self.t0) / T
            return V * T * (u**3 - 0.5 * u**4), V * (3 * u**2 - 2 * u**3), V * 6 * u * (1 - u) / T
        if t > self.t1 - T:  # ramp down, the mirror image
            u = (self.t1 - t) / T
            return self.distance - V * T * (u**3 - 0.5 * u**4), V * (3 * u**2 - 2 * u**3), -V * 6 * u * (1 - u) / T
        return V * (t - self.t0 - 0.5 * T), V, 0.0


class GaitCoM(Trajectory):
    """The CoM reference of a :class:`GaitWalk` (``dim = 3``, world, m): from ``start`` (3) to
    ``over`` (3: above the feet's centroid, at the walk's height) by minimum jerk over
    ``[0, shift]`` [s], plus ``travel(t)`` along the unit ``direction`` (horizontal, 3)."""

    dim = 3

    def __init__(self, start: np.ndarray, over: np.ndarray, shift: float, travel: Travel, direction: np.ndarray) -> None:
        self._shift = MinimumJerk(start, over, shift)
        self.travel, self.direction = travel, direction

    def __call__(self, t: float) -> Sample:
        """Position, velocity and acceleration at ``t`` [s]."""
        base = self._shift(t)
        s, ds, dds = self.travel(t)
        d = self.direction
        return Sample(base.pos + s * d, base.vel + ds * d, base.acc + dds * d)


class RollPitchYaw(Orientation):
    """An orientation from a :class:`~gaussqp.Trajectory` of ``(roll, pitch, yaw)`` [rad] (``dim =
    3``): ``R = R_z(ψ) R_y(θ) R_x(φ)`` (world axes), ``ω = ψ̇ e_z + θ̇ a_y + φ̇ a_x`` with the
    rotated axes ``a_y = R_z e_y``, ``a_x = R_z R_y e_x``, and ``ω̇`` its derivative
    (``ȧ_y = ψ̇ e_z × a_y``, ``ȧ_x = (ψ̇ e_z + θ̇ a_y) × a_x``) — e.g. a base swept in roll,
    pitch and yaw."""

    def __init__(self, angles: Trajectory) -> None:
        if not isinstance(angles, Trajectory) or getattr(angles, "dim", None) != 3:
            raise DefinitionError(f"roll-pitch-yaw: needs a Trajectory of 3 angles (roll, pitch, yaw) [rad], got "
                                  f"{type(angles).__name__}")
        self.angles = angles

    def rotation(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(R, ω, ω̇)`` at ``t`` [s]."""
        (roll, pitch, yaw), rate, acc = self.angles(t)
        Rz = yaw_rotation(yaw)
        c, s = math.cos(pitch), math.sin(pitch)
        Ry = np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])
        c, s = math.cos(roll), math.sin(roll)
        Rx = np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])
        ez, ay, ax = np.array([0.0, 0.0, 1.0]), Rz[:, 1], Rz @ Ry[:, 0]
        omega = rate[2] * ez + rate[1] * ay + rate[0] * ax
        day = rate[2] * np.cross(ez, ay)
        dax = np.cross(rate[2] * ez + rate[1] * ay, ax)
        domega = acc[2] * ez + acc[1] * ay + acc[0] * ax + rate[1] * day + rate[0] * dax
        return Rz @ Ry @ Rx, omega, domega


class GaitWalk:
    """The tasks and contact events that walk ``gait`` (a :class:`Gait`) on ``robot`` from
    configuration ``q0``, with the point contacts ``feet`` (the gait's foot name → the
    controller's :class:`~gaussqp.PointContact`), the CoM travelling at ``speed`` [m/s] along the
    base's heading at ``q0`` (negative: backwards).

    ``lift_height`` [m]: the swing apex; ``com_height`` [m]: the CoM's height above the feet
    (default: its height at ``q0``); ``com_gains``, ``foot_gains``: ``(kp, kd)``;
    ``com_priority``, ``foot_priority``: their levels (``None``: hard tasks); ``ramp`` [s]: each
    contact's force ramp, at most the gait's support phase. Raises
    :class:`~gaussqp.DefinitionError` naming the foot or number at fault.

    The levels by default: the swing feet first (0), the CoM below (1) — with the base's
    orientation at its level, weighed against it. Unlike a humanoid walk's DCM pattern, this CoM
    reference is not a motion two point feet can always carry: their forces have no moment about
    the line through them, so while a diagonal pair stands, the CoM's acceleration and its
    offset from that line fix the body's angular acceleration about it. A CoM held exactly above
    the swing feet's level pays for it by pitching and rolling the base (measured on go2 at
    0.2 m/s: 0.3 rad while the speed ramps); one level with the orientation trades a few
    millimetres of CoM for a level base.
    """

    def __init__(self, gait: Gait, feet: dict[str, PointContact], robot: Robot, q0, speed: float, *,
                 lift_height: float = 0.05, com_height: float | None = None, com_gains=(100.0, 20.0),
                 foot_gains=(400.0, 40.0), com_priority: int | None = 1, foot_priority: int | None = 0,
                 ramp: float = 0.02) -> None:
        if not isinstance(gait, Gait):
            raise DefinitionError(f"GaitWalk needs a Gait, got {type(gait).__name__}")
        if not isinstance(feet, dict) or not isinstance(robot, Robot):
            raise DefinitionError(f"GaitWalk needs the feet as a dict foot name → PointContact and a gaussqp.Robot, "
                                  f"got {type(feet).__name__} and {type(robot).__name__}")
        bad = {foot: type(c).__name__ for foot, c in feet.items() if not isinstance(c, PointContact)}
        if bad:
            raise DefinitionError(f"{gait.name}: a foot is a PointContact; got {bad}")
        gait.check_feet(list(feet))
        self.pattern, self.feet = gait, dict(feet)  # (``pattern``: what a scenario's run lasts, as a Walk's)
        self.ramp = as_scalar(ramp, f"{gait.name} contact ramp [s]", lo=0.0)
        if self.ramp > gait.support:
            raise DefinitionError(f"{gait.name}: the contact ramp {self.ramp:g} s must fit in the support phase "
                                  f"({gait.support:g} s), where the forces move from one group of feet to the next")
        lift = as_scalar(lift_height, f"{gait.name} lift_height [m]", lo=0.0)
        robot.update(robot.configuration(q0, "q0"), np.zeros(robot.nv))
        where = {foot: robot.frame_placement(robot.frame_id(c.frame)).translation.copy() for foot, c in feet.items()}
        R = robot.data.oMi[1].rotation if robot.floating else np.eye(3)  # the base's (free-flyer's) axes
        yaw = math.atan2(R[1, 0], R[0, 0])
        self.heading: Orientation = FixedRotation(yaw_rotation(yaw))  # upright, facing the start heading
        self.direction = np.array([math.cos(yaw), math.sin(yaw), 0.0])
        ground = float(np.mean([p[2] for p in where.values()]))
        centroid = np.mean(list(where.values()), axis=0)
        com = robot.com()
        height = com[2] - ground if com_height is None else as_scalar(com_height, f"{gait.name} com_height [m]",
                                                                      lo=0.0, lo_open=True)
        self.speed = as_scalar(speed, f"{gait.name} speed [m/s]")
        self.travel = Travel(self.speed, gait.initial, gait.gait_end, min(gait.period, 0.5 * (gait.gait_end - gait.initial)))
        self.com_trajectory = GaitCoM(com, np.array([centroid[0], centroid[1], ground + height]), gait.initial,
                                      self.travel, self.direction)
        self.footholds: dict[str, list[np.ndarray]] = {}
        trajectories = {}
        for foot, start in where.items():
            side = "left" if (R.T @ (start - centroid))[1] >= 0.0 else "right"  # a Footstep's label
            first = standing = Footstep(side, float(start[0]), float(start[1]), yaw)
            swings, landings = [], []
            windows = gait.swings(foot)
            for k, (t0, t1) in enumerate(windows):
                # where its point under the CoM will be mid-way through the next stance (the end: at rest)
                mid = 0.5 * (t1 + windows[k + 1][0]) if k + 1 < len(windows) else gait.duration
                land = start + self.travel(mid)[0] * self.direction
                step = Footstep(side, float(land[0]), float(land[1]), yaw)
                swings.append(SwingTrajectory(standing, step, t0, t1 - t0, lift, float(start[2])))
                landings.append(land)
                standing = step
            self.footholds[foot] = landings
            trajectories[foot] = FootTrajectory(first, swings, float(start[2]))
        self.foot_trajectories = trajectories
        self.com = CoMTask(self.com_trajectory, kp=com_gains[0], kd=com_gains[1], name="com", priority=com_priority)
        self.foot_tasks = {foot: FramePositionTask(feet[foot].frame, trajectories[foot], kp=foot_gains[0],
                                                   kd=foot_gains[1], name=f"{foot} foot", priority=foot_priority)
                           for foot in feet}

    @property
    def tasks(self) -> list:
        """The walk's tasks: the CoM, then each foot."""
        return [self.com, *self.foot_tasks.values()]

    def events(self) -> list[tuple[float, Callable]]:
        """``(t, action)`` pairs for :func:`gaussqp.simulate`: a contact removal whose force ramp
        ends at each lift-off, and the contact made again (ramped up) at each touch-down."""
        ramp = self.ramp

        def lift(name: str, t: float) -> tuple[float, Callable]:
            start = max(t - ramp, 0.0)
            return start, lambda ctrl, now: ctrl.remove_contact(name, now, t - start)

        def land(contact: PointContact, t: float) -> tuple[float, Callable]:
            return t, lambda ctrl, now: ctrl.add_contact(contact, now, ramp)

        return [lift(self.feet[foot].name, t) if kind == "lift_off" else land(self.feet[foot], t)
                for t, kind, foot in self.pattern.events]

    def report(self, result, plant: Robot) -> dict:
        """What the run achieved (``result``: the :class:`~gaussqp.SimulationResult`; ``plant``:
        the robot on its :class:`~gaussqp.Floor`), with the keys of :meth:`Walk.report
        <gaussqp.walking.Walk.report>`: ``steps_planned`` (touch-downs), ``steps_completed``
        (touch-downs, in time order until the first miss, whose contact point landed within
        :data:`~gaussqp.walking.walk.LANDED_TOL` of its foothold), ``distance_m`` (ground track
        of the feet's centroid) and ``mean_speed_mps`` over the schedule, ``com_rms_m`` (CoM
        against :class:`GaitCoM`), ``zmp_rms_m`` (the floor's centre of pressure against the
        reference's ZMP ``x − z ẍ / g``), ``max_torque_jump`` (largest one-tick change of an
        actuator command more than ``ramp + 0.05`` s from a contact change), ``tick_median_s``;
        and ``gait``, ``speed_planned_mps``, ``cruise_speed_mps`` (the CoM's mean speed along the
        heading while the reference holds its speed), per foot ``max_slip_m`` (the largest slip
        within one stance, :func:`gaussqp.sim.contact_report`) and ``min_normal_force_n`` (the
        smallest normal force in full stance: down, and more than ``ramp`` from its own lift-off
        and touch-down), and ``fell`` (:func:`gaussqp.sim.contact_report`)."""
        import pinocchio as pin

        from ..environment import contacts_of
        from ..sim import contact_report

        t, q = result.t, result.q
        data = plant.model.createData()
        fids = {foot: plant.frame_id(c.frame) for foot, c in self.feet.items()}
        points = contacts_of(plant)
        point_fids = [plant.frame_id(c.frame) for c in points]
        normals = result.constraint_forces.reshape(t.size, len(points), 3)[:, :, 2]
        com, centroid, cop = np.empty((t.size, 3)), np.empty((t.size, 2)), np.full((t.size, 2), np.nan)
        for k in range(t.size):
            com[k] = pin.centerOfMass(plant.model, data, q[k])
            pin.updateFramePlacements(plant.model, data)
            centroid[k] = np.mean([data.oMf[fid].translation[:2] for fid in fids.values()], axis=0)
            load = normals[k].sum()
            if load > 1.0:
                cop[k] = normals[k] @ np.array([data.oMf[f].act(c.offset)[:2] for f, c in zip(point_fids, points)]) / load
        reference = [self.com_trajectory(float(tk)) for tk in t]
        target = np.array([s.pos for s in reference])
        zmp = np.array([s.pos[:2] - s.pos[2] * s.acc[:2] / 9.81 for s in reference])
        gap = np.linalg.norm(cop - zmp, axis=1)
        gap = gap[np.isfinite(gap)]
        distance = float(np.sum(np.linalg.norm(np.diff(centroid[::10], axis=0), axis=1)))
        walked = min(self.pattern.duration, float(t[-1]))
        landed, planned = 0, 0
        missed = False
        counts = dict.fromkeys(self.feet, 0)
        for time, kind, foot in self.pattern.events:
            if kind != "touch_down":
                continue
            planned += 1
            goal = self.footholds[foot][counts[foot]]
            counts[foot] += 1
            k = int(np.searchsorted(t, time + self.ramp))
            if missed or k >= t.size:
                missed = True
                continue
            pin.framesForwardKinematics(plant.model, data, q[k])
            at = data.oMf[fids[foot]].translation
            if np.hypot(*(at[:2] - goal[:2])) > LANDED_TOL or abs(at[2] - goal[2]) > LANDED_TOL:
                missed = True
                continue
            landed += 1
        changes = np.array([time for time, _, _ in self.pattern.events])
        quiet = np.min(np.abs(t[1:, None] - changes[None, :]), axis=1) > self.ramp + 0.05
        jumps = np.abs(np.diff(result.u, axis=0)).max(axis=1)
        cruise = (t >= self.travel.t0 + self.travel.ramp) & (t <= self.travel.t1 - self.travel.ramp)
        cruise_speed = float("nan")
        if cruise.sum() > 1:
            ends = np.flatnonzero(cruise)[[0, -1]]
            cruise_speed = float((com[ends[1]] - com[ends[0]]) @ self.direction / (t[ends[1]] - t[ends[0]]))
        contacts = contact_report(result, plant)
        by_frame = {c.frame: foot for foot, c in self.feet.items()}
        slips = {by_frame.get(group, group): r["max_slip_m"] for group, r in contacts["soles"].items()}
        least = {}
        for foot, contact in self.feet.items():  # in full stance: down, and no force ramp of its own under way
            mine = [i for i, c in enumerate(points) if c.frame == contact.frame]
            times = np.array([time for time, _, f in self.pattern.events if f == foot])
            full = np.array([foot in self.pattern.support_at(float(tk)) for tk in t])
            if times.size:
                full &= np.min(np.abs(t[:, None] - times[None, :]), axis=1) > self.ramp
            least[foot] = float(normals[full][:, mine].sum(axis=1).min()) if full.any() and mine else float("nan")
        return {"steps_planned": planned, "steps_completed": landed, "distance_m": distance,
                "mean_speed_mps": distance / walked if walked > 0 else 0.0,
                "com_rms_m": float(np.sqrt(np.mean(np.sum((com - target) ** 2, axis=1)))),
                "zmp_rms_m": float(np.sqrt(np.mean(gap**2))) if gap.size else float("nan"),
                "max_torque_jump": float(jumps[quiet].max()) if quiet.any() else 0.0,
                "tick_median_s": float(np.median(result.ticks["tick_time_s"])) if "tick_time_s" in result.ticks
                else float("nan"),
                "gait": self.pattern.name, "speed_planned_mps": self.speed, "cruise_speed_mps": cruise_speed,
                "max_slip_m": slips, "min_normal_force_n": least, "fell": contacts["fell"]}
