"""The paper's evaluation, re-run in simulation: figure-eight tracking with laws (29), (30), (31).

Setting (the paper's "Evaluations" section, transposed to a simulated Franka Panda):

* the hand (``panda_hand``) tracks a figure-eight in the vertical y–z plane through its rest
  position, at 8 s (slow) and 4 s (fast) per cycle, two cycles each;
* the three end-effector laws share every gain: task ``K_P = 100``, ``K_D = 20``; null-space PD
  to the SRDF rest posture ``u0 = M (K_P0 (q_rest − q) − K_D0 q̇)`` with ``K_P0 = 10``,
  ``K_D0 = 2√10``; plus ``C + G`` compensation, so ``u1 = u0 + C + G``;
* the plant models rotor armature ``ARMATURE`` on every joint (reflected rotor inertia of a
  geared drive, about rotor 1e-5 kg·m² × gear ratio 100²); without it ``N = I`` turns the light
  last link into a reaction wheel (:func:`reaction_wheel_case`);
* two model conditions: ``perfect`` (controller model = plant) and ``perturbed`` (controller
  model = ``plant.perturbed(seed=PERTURB_SEED, **PERTURBATION)``);
* 1 kHz control (zero-order hold), the plant integrated by classical RK4 at 1 ms
  (:data:`INTEGRATOR`: explicit Euler's own error dominated the perfect-model rows); the arm
  starts on the path with the path's velocity (``q̇0 = J⁺ ẋ_d(0)``), so the RMS — over every
  control tick of the run, from t = 0 — measures tracking, not a start-up transient.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..controller import Controller
from ..errors import GaussQPError
from ..joint_laws import paper_joint_law
from ..robot import Robot, load_robot
from ..sim import SimulationResult, simulate
from ..tasks import FramePositionTask
from ..trajectories import FigureEight, figure_eight

#: The paper's Table 1: RMS task error [m] (slow 8 s, fast 4 s) measured on the Sarcos arm.
PAPER_TABLE1 = {"M^-2": (0.0122, 0.0130), "M^-1": (0.0126, 0.0136), "I": (0.0130, 0.0140)}
METRICS = ("M^-2", "M^-1", "I")
CYCLES_S = (8.0, 4.0)
ARMATURE = 0.1  # kg·m² on every joint of the plant (and of the controller's model)
PERTURB_SEED = 0
PERTURBATION = {"mass": 0.2, "com": 0.01, "inertia": 0.2}
TASK_KP, TASK_KD = 100.0, 20.0
REST_KP = 10.0
HAND = "panda_hand"
#: The plant's integrator in the evaluation (the table must measure the controller, not the plant).
INTEGRATOR = "rk4"
#: How long the reaction-wheel case runs [s]: long enough for the bare wrist to run away.
REACTION_WHEEL_S = 6.0


@dataclass
class Run:
    """One row of the reproduction."""

    metric: str
    cycle_s: float
    model: str
    result: SimulationResult

    def row(self) -> dict:
        """This run as a flat dict (metric, cycle, model condition, RMS [m], the paper's value)."""
        return {"case": "table1", "metric": self.metric, "cycle_s": self.cycle_s, "model": self.model,
                "rms_m": self.result.rms_task_error, "realtime_factor": self.result.realtime_factor,
                "max_abs_u": float(np.abs(self.result.u).max()),
                "paper_rms_m": PAPER_TABLE1[self.metric][CYCLES_S.index(self.cycle_s)]
                if self.metric in PAPER_TABLE1 and self.cycle_s in CYCLES_S else None}


def hand_path(robot: Robot, period: float) -> FigureEight:
    """The figure-eight through the hand's rest position (y–z plane, 0.1 m half width, 0.15 m half height)."""
    robot.update(robot.q_rest, np.zeros(robot.nv))
    return figure_eight(robot.frame_placement(robot.frame_id(HAND)).translation.copy(), period)


def figure_eight_controller(model: Robot, metric: str, path: FigureEight) -> Controller:
    """The evaluation's controller for one metric: hand on ``path``, ``u1 = u0 + C + G``."""
    task = FramePositionTask(HAND, path, kp=TASK_KP, kd=TASK_KD, name="hand")
    return Controller(model, [task], metric=metric, joint_law=paper_joint_law(REST_KP))


def start_on_path(robot: Robot, path: FigureEight) -> tuple[np.ndarray, np.ndarray]:
    """Rest posture with the minimum-norm joint velocity that matches the path's initial velocity."""
    q0 = robot.q_rest.copy()
    return q0, figure_eight_controller(robot, "I", path).matching_velocity(q0)


def run_figure_eight(plant: Robot, model: Robot, metric: str, period: float, cycles: float = 2.0,
                     progress: bool = False, **sim_options) -> SimulationResult:
    """Simulate one metric on one speed; ``model`` is the controller's (maybe perturbed) robot."""
    path = hand_path(plant, period)
    q0, v0 = start_on_path(plant, path)
    ctrl = figure_eight_controller(model, metric, path)
    sim_options.setdefault("integrator", INTEGRATOR)
    return simulate(ctrl, cycles * period, plant=plant, q0=q0, v0=v0, progress=progress, **sim_options)


def reproduce(quick: bool = False, progress: bool = False) -> list[Run]:
    """All rows: 3 metrics × 2 speeds × {perfect, perturbed}. ``quick`` runs half a cycle each."""
    plant = load_robot("panda", armature=ARMATURE)
    models = {"perfect": plant, "perturbed": plant.perturbed(seed=PERTURB_SEED, **PERTURBATION)}
    cycles = 0.5 if quick else 2.0
    runs = []
    for model_name, model in models.items():
        for period in CYCLES_S:
            for metric in METRICS:
                res = run_figure_eight(plant, model, metric, period, cycles, progress=progress)
                runs.append(Run(metric, period, model_name, res))
    return runs


def reaction_wheel_case(duration: float = REACTION_WHEEL_S) -> list[dict]:
    """``N = I`` on a perfect model, fast cycle, with and without armature: the wrist's spin.

    One row per plant (same keys as the Table 1 rows, ``case = "reaction_wheel"``, plus
    ``duration_s``) with the largest ``|q̇7|`` (rad/s), the final ``|q7 − q7_rest|`` (rad) and the
    hand's RMS error — or, should the closed loop blow up, the error and the time it happened
    (``rms_m`` is then ``None``, ``diverged_at_s`` the simulated time).
    """
    rows = []
    for armature in (ARMATURE, 0.0):
        robot = load_robot("panda", armature=armature)
        row = {"case": "reaction_wheel", "metric": "I", "cycle_s": 4.0, "model": "perfect",
               "armature_kg_m2": armature, "duration_s": duration}
        try:
            res = run_figure_eight(robot, robot, "I", 4.0, cycles=duration / 4.0)
            row.update(rms_m=res.rms_task_error, max_abs_v7=float(np.abs(res.v[:, 6]).max()),
                       final_q7_offset=float(abs(res.q[-1, 6] - robot.q_rest[6])))
        except GaussQPError as exc:  # the unstable case diverges: that is the finding
            row.update(rms_m=None, diverged=str(exc), diverged_at_s=getattr(exc, "t", None))
        rows.append(row)
    return rows


def table(runs: list[Run]) -> str:
    """Table 1's layout (RMS hand error in millimetres, 8 s and 4 s per cycle, per metric) for each
    model condition, beside the paper's numbers, with what the runs were."""
    first = runs[0].result.meta
    cycles = {r.cycle_s: r.result.t[-1] + first["control_dt"] for r in runs}
    lines = [f"RMS of the hand's position error over every control tick of each run "
             f"({', '.join(f'{s:g} s per cycle: {d:g} s simulated' for s, d in cycles.items())}); "
             f"plant integrated with {first['integrator']} at {first['dt'] * 1e3:g} ms, control at "
             f"{1.0 / first['control_dt']:g} Hz."]
    if any(d < 2 * s - 1e-9 for s, d in cycles.items()):
        lines.append("QUICK RUN (--quick): half a cycle per row — not the paper's two cycles.")
    lines.append("")
    for model_name in dict.fromkeys(r.model for r in runs):
        lines.append(f"Model: {model_name}" + (" (controller's model: ±20 % mass and inertia, ±1 cm CoM per link, "
                                                f"seed {PERTURB_SEED})" if model_name == "perturbed" else ""))
        lines.append(f"{'Metric':<8} {'8 s cycle [mm]':>15} {'4 s cycle [mm]':>15}   "
                     f"{'paper 8 s [mm]':>15} {'paper 4 s [mm]':>15}")
        for metric in METRICS:
            cells = {r.cycle_s: r.result.rms_task_error for r in runs if r.model == model_name and r.metric == metric}
            paper = PAPER_TABLE1[metric]
            lines.append(f"N = {metric:<4} {1e3 * cells.get(8.0, float('nan')):>15.4g} "
                         f"{1e3 * cells.get(4.0, float('nan')):>15.4g}   {1e3 * paper[0]:>15.1f} {1e3 * paper[1]:>15.1f}")
        lines.append("")
    lines.append("Why ours are smaller than the paper's: a simulated Panda (rigid, no friction, no sensor noise, no "
                 "actuator dynamics) against a real Sarcos Master Arm; the perturbed rows have only the stated "
                 "model error. Compare the ordering of the metrics, not the magnitudes.")
    return "\n".join(lines)


EXAMPLE1_TARGET_X = 0.5


def example1(duration: float = 10.0) -> list[dict]:
    """The paper's Example 1: two parallel prismatic links, task ``x = q1 + q2`` (``A = [1, 1]``).

    Bare Theorem 1 (``u1 = 0``) against Theorem 3 with a joint-space PD ``u1 = M(K_P0(q_rest − q)
    − K_D0 q̇)`` to ``q_rest = (0.25, 0.25)`` (on the task, internal coordinate 0), for ``N = I`` and
    ``N = M⁻¹``, from three starts: the paper's (on the task, at
    rest), with an internal velocity along ``(1, −1)``, and tracking a moving target. Reports the
    internal coordinate ``s = (q1 − q2)/2`` (its final value and largest excursion) and the task RMS.
    """
    from ..joint_laws import RestPosture
    from ..trajectories import Constant, Sinusoid

    robot = load_robot("prismatic2")
    targets = {"hold x_d": Constant([EXAMPLE1_TARGET_X]),
               "sinusoid x_d": Sinusoid([EXAMPLE1_TARGET_X], 0.2, period=2.0)}
    q_rest = np.array([0.25, 0.25])
    starts = {"on task, ṡ = 0": (q_rest, np.zeros(2)),
              "on task, ṡ = 0.1 m/s": (np.array([0.25, 0.25]), np.array([0.1, -0.1]))}
    rows = []
    for target_name, target in targets.items():
        for start_name, (q0, v0) in starts.items():
            if target_name == "sinusoid x_d":  # start on the moving target with its velocity
                v0 = v0 + 0.5 * target(0.0).vel[0]
            for metric in ("I", "M^-1"):
                for law_name, law in (("Theorem 1 (u1 = 0)", None), ("Theorem 3, PD u1", RestPosture(10.0, q_rest=q_rest))):
                    task = FramePositionTask("end_effector", target, kp=TASK_KP, kd=TASK_KD, name="x", axes="x")
                    ctrl = Controller(robot, [task], metric=metric, joint_law=law)
                    res = simulate(ctrl, duration, q0=q0, v0=v0)
                    s = 0.5 * (res.q[:, 0] - res.q[:, 1])
                    rows.append({"target": target_name, "start": start_name, "metric": metric, "law": law_name,
                                 "internal_final_m": float(s[-1]), "internal_max_abs_m": float(np.abs(s).max()),
                                 "internal_velocity_final": float(0.5 * (res.v[-1, 0] - res.v[-1, 1])),
                                 "task_rms_m": res.rms_task_error})
    return rows
