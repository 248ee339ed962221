"""The paper's overactuated arm (eq. 20): two joints, four muscles that can only pull.

The closed form (Theorem 1 with D, N = I — eq. 22) asks some muscles to push; the QP with
0 ≤ u ≤ f_max does not, and both meet the hand task while the bounds allow. Then the hand
tracks a circle in closed loop with the QP, muscles pulling only.
Run: python examples/muscle_arm.py
"""

import numpy as np

import gaussqp
from gaussqp.constraints import TorqueBounds

START = np.array([0.3, 1.2])  # joint angles [rad]


def main() -> None:
    arm = gaussqp.load_robot("muscle_arm")
    print(f"{arm}: D =\n{arm.D}\nmuscles {arm.actuator_names}, 0 ≤ u ≤ {arm.u_max[0]:g} N")
    arm.update(START, np.zeros(2))
    hand_xz = arm.frame_placement(arm.frame_id("hand")).translation[[0, 2]]
    # a 5 cm circle in the x–z plane through the hand's start, one turn per 2 s
    circle = gaussqp.Sinusoid(hand_xz - [0.0, 0.05], 0.05, period=2.0, phase=[0.0, np.pi / 2])

    def controller(**kw):
        task = gaussqp.FramePositionTask("hand", circle, kp=100, axes="xz", name="hand")
        return gaussqp.Controller(arm, [task], metric="I", joint_law=gaussqp.GravityCompensation(), **kw)

    q, v = START, np.zeros(2)
    v0 = controller().matching_velocity(START)  # start moving with the circle
    for label, ctrl in (("closed form (eq. 22)", controller(solver="closed-form")),
                        ("QP, 0 ≤ u", controller(constraints=[TorqueBounds()]))):
        cmd = ctrl.compute(q, v, 0.25)
        print(f"{label:<21} u = {np.round(cmd.u, 1)} N   joint torques D u = {np.round(arm.D @ cmd.u, 3)}"
              f"   task residual {cmd.residuals['hand']:.1e}   ({cmd.path})")

    result = gaussqp.simulate(controller(constraints=[TorqueBounds()]), 4.0, q0=q, v0=v0)
    print(f"closed loop, 2 circles: hand RMS {result.rms_task_error * 1e3:.3f} mm, "
          f"muscle forces in [{result.u.min():.2g}, {result.u.max():.4g}] N")


if __name__ == "__main__":
    main()
