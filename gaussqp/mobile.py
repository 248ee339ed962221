"""Mobile manipulators: the Panda (example-robot-data, fingers locked) on a wheeled base.

The base is ``robots/parts/diff_drive_base.urdf`` (a part: ``load_robot`` does not load it alone),
a chassis moving in the floor's plane through world-axis joints ``base_x``, ``base_y``,
``base_yaw`` (``q = (x, y, θ, φ_L, φ_R, panda…)``, Pinocchio's order), two wheels of radius
:data:`WHEEL_RADIUS` on an axle through the yaw axis, each :data:`HALF_TRACK` from it; the Panda
stands on its frame ``mount``.

* ``"panda_diff_drive"``: the nonholonomic robot. Actuated: the two wheels (20 N·m each) and the
  Panda's seven joints; the base joints are passive, moved only through the wheels' rolling
  (:class:`~gaussqp.constraints.DifferentialDrive` in :attr:`Robot.nonholonomic`), so ``D`` is
  ``nv × (nv − 3)`` and the floor's lateral and traction forces are the constraint's reactions.
* ``"panda_omni"``: the same robot on a holonomic base (the comparison: the constraint dropped) —
  the wheels locked (an omnidirectional base has no rolling constraint), the base joints actuated
  directly (400 N along x and y, 100 N·m about z: the traction two wheels' 20 N·m give at 0.1 m).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from .robot import SHIPPED_ROBOT_DIRS, Robot, actuation

WHEEL_RADIUS = 0.1  #: [m] (the URDF's wheel cylinders)
HALF_TRACK = 0.25  #: [m] each wheel's distance from the yaw axis (the URDF's wheel joints)
BASE_JOINTS = ("base_x", "base_y", "base_yaw")
WHEEL_JOINTS = ("wheel_right", "wheel_left")
#: the mobile manipulators :func:`gaussqp.load_robot` knows, by name → their base
MOBILE_ROBOTS = {"panda_diff_drive": "differential", "panda_omni": "holonomic"}


def mobile_panda(name: str) -> Robot:
    """The robot ``name`` of :data:`MOBILE_ROBOTS` (module docstring), at rest with the base at the
    origin facing world x and the Panda in its reference posture."""
    from .constraints.rolling import DifferentialDrive
    from .robot import load_robot

    path = next(p for d in SHIPPED_ROBOT_DIRS if (p := d / "parts" / "diff_drive_base.urdf").is_file())
    base = pin.buildModelFromUrdf(str(path))
    base_visual = pin.buildGeomFromUrdf(base, str(path), pin.GeometryType.VISUAL)
    arm = load_robot("panda")
    model, visual = pin.appendModel(base, arm.model, base_visual, arm.visual_model, base.getFrameId("mount"),
                                    pin.SE3.Identity())
    q_rest = np.concatenate([np.zeros(base.nq), arm.q_rest])
    arm_joints = [arm.model.names[j] for j in range(1, arm.model.njoints)]
    if MOBILE_ROBOTS[name] == "holonomic":
        locked = [model.getJointId(j) for j in WHEEL_JOINTS]
        keep = [i for i in range(model.nq) if i not in {model.idx_qs[j] for j in locked}]
        model, visual = pin.buildReducedModel(model, visual, locked, q_rest)
        q_rest = q_rest[keep]
        driven = list(BASE_JOINTS) + arm_joints
    else:
        driven = list(WHEEL_JOINTS) + arm_joints
    D, names, u_max = actuation(model, driven, name)
    robot = Robot(model, name, q_rest=q_rest, D=D, u_max=u_max, end_effector=arm.end_effector, visual_model=visual,
                  actuator_names=names)
    if MOBILE_ROBOTS[name] == "differential":
        drive = DifferentialDrive(WHEEL_RADIUS, HALF_TRACK, BASE_JOINTS, WHEEL_JOINTS)
        drive.bind(robot)
        robot.nonholonomic.append(drive)
    return robot
