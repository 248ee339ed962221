"""You own the loop: build a controller, then step the robot yourself — no ``simulate()``.

The Panda's hand tracks a figure-eight (the paper's task, eqs. 23–28) under the metric you pick.
Each 1 ms: read the state, ask the controller for ``u`` (Theorem 3), apply it to the plant
(here Pinocchio's forward dynamics and a semi-implicit Euler step; on a robot, your driver), log
what you want. Inspect a tick's problem without solving it with ``Controller.problem``.

Run: python examples/own_loop.py [--metric M^-1] [--seconds 2]
"""

import argparse

import numpy as np
import pinocchio as pin

import gaussqp
from gaussqp.joint_laws import GravityCompensation, RestPosture
from gaussqp.tasks import FramePositionTask


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--metric", default="M^-1", choices=["M^-2", "M^-1", "I"])
    parser.add_argument("--seconds", type=float, default=2.0)
    args = parser.parse_args()

    robot = gaussqp.load_robot("panda", armature=0.1)  # the controller's model
    plant = robot.copy()  # the "real" robot: here the same model, in its own data
    robot.update(robot.q_rest, np.zeros(robot.nv))
    start = robot.frame_placement(robot.frame_id("panda_hand")).translation.copy()
    hand = FramePositionTask("panda_hand", gaussqp.figure_eight(start, period=4.0), kp=100.0, kd=20.0)
    ctrl = gaussqp.Controller(robot, [hand], metric=args.metric, joint_law=RestPosture(10.0) + GravityCompensation())

    dt = 1e-3
    q, v = robot.q_rest.copy(), ctrl.matching_velocity(robot.q_rest)  # start on the path, moving with it
    data = plant.model.createData()
    errors, peak_u = [], 0.0
    for k in range(int(round(args.seconds / dt))):
        t = k * dt
        cmd = ctrl.compute(q, v, t)  # Theorem 3: u = u1 + L (A M⁻¹ L)⁺ (b − A M⁻¹ (F + u1))
        errors.append(np.linalg.norm(cmd.equations[0].error))  # the task's own x_d − x at this tick
        peak_u = max(peak_u, float(np.abs(cmd.u).max()))
        qdd = pin.aba(plant.model, data, q, v, cmd.u)  # your plant (or your robot's driver)
        v = v + dt * qdd
        q = pin.integrate(plant.model, q, dt * v)

    problem = ctrl.problem(q, v, args.seconds)  # the last tick's problem, for your own solver
    rms = float(np.sqrt(np.mean(np.square(errors))))
    print(f"N = {args.metric}: {len(errors)} ticks, hand RMS error {1e3 * rms:.3f} mm, max |u| {peak_u:.1f} N·m; "
          f"a tick's problem has {problem.P.shape[0]} variables and {0 if problem.E is None else problem.E.shape[0]} "
          "equality rows")
    # a perfect model tracks to the zero-order hold's residue: well under a millimetre
    assert rms < 1e-3, f"the hand should track to < 1 mm with a perfect model, got {1e3 * rms:.3f} mm"


if __name__ == "__main__":
    main()
