"""Theorem 1 with an actuation matrix: a two-joint arm driven by four muscles (the paper's eq. 20).

Shows that the generic closed form with N = I is the paper's law (22), that another metric
redistributes the effort between the antagonists, and that the task is met either way.
Run: python examples/closed_form_muscles.py
"""

import numpy as np
import pinocchio as pin

import gaussqp


def main() -> None:
    arm = gaussqp.load_robot("double_pendulum")
    arm_m = 0.05  # moment arm [m]
    D = np.array([[-arm_m, arm_m, 0.0, 0.0], [0.0, 0.0, -arm_m, arm_m]])  # eq. (20)
    q, v = np.array([0.4, -0.3]), np.array([0.1, 0.0])
    data = arm.model.createData()
    M = pin.crba(arm.model, data, q)
    h = pin.nonLinearEffects(arm.model, data, q, v)
    qdd_star = np.array([1.0, -0.5])  # desired joint acceleration (A = I)
    for name, N in (("I", None), ("diag(1, 4, 1, 4)", np.diag([1.0, 4.0, 1.0, 4.0]))):
        u = gaussqp.closed_form(M, -h, np.eye(2), qdd_star, N=N, D=D)
        achieved = np.linalg.solve(M, D @ u - h)
        print(f"N = {name:<17} muscle forces {np.round(u, 2)}  q̈ = {np.round(achieved, 6)}")
    print("eq. (22):           muscle forces", np.round(np.linalg.pinv(D) @ (M @ qdd_star + h), 2))
    print("(negative forces = pushing muscles: bounds 0 <= u come with the QP formulation)")


if __name__ == "__main__":
    main()
