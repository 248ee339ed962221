"""Robots: loaders, per-tick quantities against direct Pinocchio calls, model error."""

from pathlib import Path
from xml.etree import ElementTree

import numpy as np
import pinocchio as pin
import pytest
from conftest import random_state

import gaussqp
import gaussqp.sim


@pytest.mark.parametrize("name,nv,nu,frame", [
    ("panda", 7, 7, "panda_hand"), ("ur5", 6, 6, "tool0"),
    ("kinova", 6, 6, "j2s6s200_end_effector"), ("talos", 38, 32, "gripper_left_base_link"),
    ("g1", 35, 29, "left_rubber_hand"), ("prismatic2", 2, 2, "end_effector"),
])
def test_load_robot(name, nv, nu, frame):
    robot = gaussqp.load_robot(name)
    assert (robot.nv, robot.nu) == (nv, nu)
    assert robot.end_effector == frame
    robot.frame_id(frame)
    assert robot.q_rest.shape == (robot.nq,)


def test_panda_fingers_locked_and_reference_posture():
    robot = gaussqp.load_robot("panda")
    assert robot.nq == 7 and "panda_finger_joint1" not in list(robot.model.names)
    np.testing.assert_allclose(robot.q_rest, [0, -0.785398, 0, -2.35619, 0, 1.5707, 0.785398])
    np.testing.assert_allclose(robot.u_max, [87, 87, 87, 87, 12, 12, 12])


def test_load_by_urdf_path():
    path = gaussqp.robot.shipped_robot_path("prismatic2")
    robot = gaussqp.load_robot(str(path))
    assert robot.nv == 2


def test_example1_mass_matrix_is_the_papers():
    """M = diag(m1, 0) + m2·1 with m1 = 2, m2 = 1; F = 0 (horizontal)."""
    robot = gaussqp.load_robot("prismatic2")
    state = robot.update(np.array([0.3, -0.1]), np.array([0.2, 0.5]))
    np.testing.assert_allclose(state.M, [[3.0, 1.0], [1.0, 1.0]])
    np.testing.assert_allclose(state.h, 0.0, atol=1e-12)


def test_update_matches_pinocchio(panda, rng):
    q, v = random_state(panda, rng)
    state = panda.update(q, v)
    data = panda.model.createData()
    M = pin.crba(panda.model, data, q)
    np.testing.assert_allclose(state.M, np.triu(M) + np.triu(M, 1).T, atol=1e-12)
    assert np.array_equal(state.M, state.M.T)
    np.testing.assert_allclose(state.h, pin.nonLinearEffects(panda.model, data, q, v), atol=1e-12)
    fid = panda.frame_id("panda_hand")
    pin.computeJointJacobiansTimeVariation(panda.model, data, q, v)
    pin.updateFramePlacements(panda.model, data)
    J = pin.getFrameJacobian(panda.model, data, fid, pin.LOCAL_WORLD_ALIGNED)
    Jdot = pin.getFrameJacobianTimeVariation(panda.model, data, fid, pin.LOCAL_WORLD_ALIGNED)
    np.testing.assert_allclose(panda.frame_jacobian(fid), J, atol=1e-12)
    np.testing.assert_allclose(panda.frame_drift(fid)[:3], (Jdot @ v)[:3], atol=1e-10)


def test_drift_matches_finite_differences(panda, rng):
    """J̇q̇ of the hand point equals d²x/dt² along q(t) = q + v t (q̈ = 0)."""
    q, v = random_state(panda, rng)
    fid = panda.frame_id("panda_hand")
    panda.update(q, v)
    drift = panda.frame_drift(fid)[:3].copy()
    data = panda.model.createData()

    def x(s):
        pin.framesForwardKinematics(panda.model, data, q + s * v)
        return data.oMf[fid].translation.copy()

    h = 1e-4
    np.testing.assert_allclose((x(h) - 2 * x(0) + x(-h)) / h**2, drift, rtol=1e-4, atol=1e-5)


def test_armature_adds_to_mass_matrix_diagonal(rng):
    bare, geared = gaussqp.load_robot("panda"), gaussqp.load_robot("panda", armature=0.1)
    q = bare.q_rest
    diff = geared.update(q, np.zeros(7)).M - bare.update(q, np.zeros(7)).M
    np.testing.assert_allclose(diff, 0.1 * np.eye(7), atol=1e-12)


def test_perturbed_is_reproducible_and_changes_inertia_only(panda):
    a = panda.perturbed(seed=3, mass=0.2, com=0.01, inertia=0.2)
    b = panda.perturbed(seed=3, mass=0.2, com=0.01, inertia=0.2)
    c = panda.perturbed(seed=4, mass=0.2, com=0.01, inertia=0.2)
    masses = lambda r: np.array([i.mass for i in r.model.inertias[1:]])  # noqa: E731
    np.testing.assert_array_equal(masses(a), masses(b))
    assert not np.allclose(masses(a), masses(c))
    ratio = masses(a) / masses(panda)
    assert np.all(np.abs(ratio - 1) <= 0.2) and np.any(np.abs(ratio - 1) > 0.01)
    np.testing.assert_array_equal(a.model.armature, panda.model.armature)
    assert gaussqp.sim.same_kinematics(a, panda)
    q = panda.q_rest
    assert not np.allclose(a.update(q, np.zeros(7)).M, panda.update(q, np.zeros(7)).M)


# -- Unitree g1, the second standing humanoid -------------------------------------------------------
def _erd_urdf(loader: str) -> Path:
    """The URDF example-robot-data's ``loader`` reads (found without loading the robot)."""
    from example_robot_data import robots_loader

    cls = getattr(robots_loader, loader)
    rel = Path(cls.path) / cls.urdf_subpath / cls.urdf_filename
    return Path(robots_loader.getModelPath(str(rel))) / rel


def _collision_spheres(urdf: Path, link: str) -> list[tuple[np.ndarray, float]]:
    """``(centre in the link frame, radius)`` of every sphere in ``link``'s collision geometry."""
    node = ElementTree.parse(urdf).getroot().find(f"link[@name='{link}']")
    spheres = []
    for col in node.findall("collision"):
        sphere = col.find("geometry/sphere")
        if sphere is not None:
            origin = col.find("origin")
            assert origin is None or origin.get("rpy", "0 0 0").split() == ["0", "0", "0"]
            xyz = np.zeros(3) if origin is None else np.array(origin.get("xyz").split(), dtype=float)
            spheres.append((xyz, float(sphere.get("radius"))))
    return spheres


@pytest.fixture(scope="module")
def g1():
    return gaussqp.load_robot("g1")


def test_g1_is_a_floating_base_humanoid_standing_flat_on_its_soles(g1):
    """nq 36 / nv 35, 29 actuators; at the reference posture both soles' frames are on z = 0 with
    their normal vertical, all eight corners of the 0.17 × 0.05 rectangles on the floor."""
    assert (g1.nq, g1.nv, g1.nu) == (36, 35, 29) and g1.floating
    soles, size = gaussqp.robot.FEET["g1"]
    assert soles == ("left_sole", "right_sole") and size == (0.17, 0.05)
    pin.framesForwardKinematics(g1.model, g1.data, g1.q_rest)
    for sole in soles:
        M = g1.data.oMf[g1.frame_id(sole)]
        assert abs(M.translation[2]) < 1e-12  # measured 1.4e-17
        np.testing.assert_allclose(M.rotation[:, 2], [0, 0, 1], atol=1e-12)  # level: measured 2.8e-17
        for sx in (-1, 1):
            for sy in (-1, 1):
                assert abs(M.act(np.array([sx * size[0] / 2, sy * size[1] / 2, 0.0]))[2]) < 1e-12
    # the knees are bent (Unitree's standing angles), the soles parallel to the pelvis
    q = {name: g1.q_rest[g1.model.idx_qs[j]] for j, name in enumerate(g1.model.names) if j > 1}
    assert (q["left_knee_joint"], q["right_knee_joint"]) == (0.3, 0.3)
    np.testing.assert_array_equal(g1.q_rest[3:7], [0, 0, 0, 1])


def test_g1_com_is_above_its_support_polygon(g1):
    """The CoM's ground projection is inside the convex hull of both soles' corners, 8 cm from its
    nearest edge (measured 0.0837 m; the CoM is 1.3 mm behind the soles' centres), 0.69 m high."""
    from scipy.spatial import ConvexHull

    soles, (length, width) = gaussqp.robot.FEET["g1"]
    g1.update(g1.q_rest)
    corners = [g1.frame_placement(g1.frame_id(s)).act(np.array([sx * length / 2, sy * width / 2, 0.0]))[:2]
               for s in soles for sx in (-1, 1) for sy in (-1, 1)]
    hull = ConvexHull(np.array(corners))
    c = g1.com()
    margin = -(hull.equations[:, :2] @ c[:2] + hull.equations[:, 2]).max()  # distance to the nearest edge
    assert 0.08 < margin < 0.09, margin
    assert c[2] == pytest.approx(0.6875, abs=1e-3)  # measured 0.68752 m
    assert pin.computeTotalMass(g1.model) == pytest.approx(33.341142, abs=1e-6)


def test_g1_sole_frames_are_at_the_bottom_of_the_foot_collision_geometry(g1):
    """Read from the URDF itself: each ankle-roll link's collision geometry is four spheres; their
    lowest points lie in the sole frame's plane, the sole frame is attached to the ankle-roll joint
    with its orientation, the rectangle's heel corners are the heel spheres' lowest points, its toe
    edge is at the toe spheres, and every corner is inside the hull of those contact points — so a
    centre of pressure the controller allows is one the foot can make. At the reference posture
    all eight spheres touch the floor (z = 0)."""
    urdf = _erd_urdf("G1Loader")
    _, (length, width) = gaussqp.robot.FEET["g1"]
    for side in ("left", "right"):
        spheres = _collision_spheres(urdf, f"{side}_ankle_roll_link")
        assert len(spheres) == 4
        bottoms = np.array([c - [0, 0, r] for c, r in spheres])
        frame = g1.model.frames[g1.frame_id(f"{side}_sole")]
        assert frame.type == pin.FrameType.OP_FRAME
        assert g1.model.names[frame.parentJoint] == f"{side}_ankle_roll_joint"
        np.testing.assert_array_equal(frame.placement.rotation, np.eye(3))
        offset = frame.placement.translation
        np.testing.assert_allclose(bottoms[:, 2], offset[2], atol=1e-15)  # on the soles' plane
        local = bottoms[:, :2] - offset[:2]
        heel, toe = local[local[:, 0] < 0], local[local[:, 0] > 0]
        np.testing.assert_allclose(sorted(heel[:, 1]), [-width / 2, width / 2], atol=1e-15)
        np.testing.assert_allclose(heel[:, 0], -length / 2, atol=1e-15)
        np.testing.assert_allclose(toe[:, 0], length / 2, atol=1e-15)
        assert np.all(np.abs(toe[:, 1]) >= width / 2)  # the toe is wider (±0.03): the rectangle is inside
        pin.forwardKinematics(g1.model, g1.data, g1.q_rest)
        oMi = g1.data.oMi[frame.parentJoint]
        for c, r in spheres:
            assert abs(oMi.act(c)[2] - r) < 1e-12  # the sphere's lowest point on the floor


def test_g1_effort_limits_are_the_urdf_ones_and_positive(g1):
    """u_max is the URDF's ``effort`` of each actuated joint: positive and finite for all 29 (the
    torque-limited metric divides by them): 88 / 139 N·m hips and knees, 35 ankles, 25 / 5 arms."""
    root = ElementTree.parse(_erd_urdf("G1Loader")).getroot()
    effort = {j.get("name"): float(j.find("limit").get("effort")) for j in root.findall("joint")
              if j.get("type") == "revolute"}
    assert len(effort) == g1.nu == 29
    np.testing.assert_array_equal(g1.u_max, [effort[name] for name in g1.actuator_names])
    assert np.all(np.isfinite(g1.u_max)) and g1.u_max.min() == 5.0 and g1.u_max.max() == 139.0
    np.testing.assert_array_equal(g1.u_min, -g1.u_max)


def _stl_vertices(path: Path) -> np.ndarray:
    """The vertices of a binary STL file (n × 3)."""
    raw = path.read_bytes()
    n = int.from_bytes(raw[80:84], "little")
    facets = np.frombuffer(raw[84:84 + 50 * n], dtype=np.dtype([("n", "<3f4"), ("v", "<9f4"), ("a", "<u2")]))
    return facets["v"].reshape(-1, 3).astype(float)


def test_talos_sole_frame_is_on_the_bottom_of_its_collision_mesh():
    """Talos's ``*_sole_link`` is 0.107 m below the ankle-roll joint; the lowest vertex of the foot's
    collision mesh (``ankle_X_collision.stl``) is 0.4 mm lower, and the 0.20 × 0.13 rectangle
    centred on the frame lies within the mesh's outline (x ∈ [−0.116, 0.105], y ∈ ±0.067)."""
    talos = gaussqp.load_robot("talos")
    urdf = _erd_urdf("TalosLoader")
    link = ElementTree.parse(urdf).getroot().find("link[@name='leg_left_6_link']")
    mesh = link.find("collision/geometry/mesh").get("filename").split("robots/", 1)[1]
    vertices = _stl_vertices(urdf.parents[2] / mesh)
    frame = talos.model.frames[talos.frame_id("left_sole_link")]
    assert talos.model.names[frame.parentJoint] == "leg_left_6_joint"
    offset = frame.placement.translation
    np.testing.assert_array_equal(offset[:2], 0.0)
    gap = offset[2] - vertices[:, 2].min()
    assert 0.0 < gap < 5e-4, gap  # measured 3.98e-4 m
    _, (length, width) = gaussqp.robot.FEET["talos"]
    lo, hi = vertices[:, :2].min(0), vertices[:, :2].max(0)
    assert lo[0] < -length / 2 and length / 2 < hi[0] and lo[1] < -width / 2 and width / 2 < hi[1]
