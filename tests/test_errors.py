"""Bad input through the controller, tasks and loaders: each case raises a GaussQPError naming the
culprit, never NaN torques (more classes in test_bad_input.py)."""

import numpy as np
import pytest

import gaussqp
from gaussqp import closed_form


@pytest.fixture
def hand_controller(panda):
    task = gaussqp.FramePositionTask("panda_hand", gaussqp.figure_eight([0.3, 0, 0.5], 4.0))
    return gaussqp.Controller(panda, [task], metric="M^-1", joint_law=gaussqp.paper_joint_law())


def test_unknown_robot():
    with pytest.raises(gaussqp.UnknownRobotError, match="no_such_bot"):
        gaussqp.load_robot("no_such_bot")
    with pytest.raises(gaussqp.UnknownRobotError, match="does not exist"):
        gaussqp.load_robot("/nowhere/robot.urdf")


def test_unknown_frame(panda):
    task = gaussqp.FramePositionTask("panda_hnad", [0.3, 0, 0.5])
    with pytest.raises(gaussqp.UnknownFrameError, match="panda_hnad"):
        gaussqp.Controller(panda, [task])


def test_wrong_shapes(panda, hand_controller):
    with pytest.raises(gaussqp.ShapeError, match="q must be a vector of size 7"):
        hand_controller.compute(np.zeros(6), np.zeros(7), 0.0)
    with pytest.raises(gaussqp.ShapeError, match="target has dimension 2"):
        gaussqp.FramePositionTask("panda_hand", [0.3, 0.0])
    with pytest.raises(gaussqp.ShapeError, match="A must be"):
        closed_form(np.eye(3), np.zeros(3), np.ones((2, 4)), np.zeros(2))
    with pytest.raises(gaussqp.ShapeError, match="b must be"):
        closed_form(np.eye(3), np.zeros(3), np.ones((2, 3)), np.zeros(3))
    with pytest.raises(gaussqp.ShapeError, match="kp"):
        gaussqp.FramePositionTask("panda_hand", [0.3, 0, 0.5], kp=np.ones((2, 2)))


@pytest.mark.parametrize("N,match", [
    (np.diag([1.0, -1.0, 1.0]), "not positive definite"),
    (np.array([[1.0, 0.5, 0], [0.0, 1.0, 0], [0, 0, 1.0]]), "not symmetric"),
])
def test_metric_not_spd(N, match):
    with pytest.raises(gaussqp.MetricError, match=match):
        closed_form(np.eye(3), np.zeros(3), np.ones((1, 3)), np.zeros(1), N=N)


def test_metric_of_wrong_size():
    with pytest.raises(gaussqp.ShapeError, match="N must be a 3×3"):
        closed_form(np.eye(3), np.zeros(3), np.ones((1, 3)), np.zeros(1), N=np.eye(2))


def test_unknown_metric_and_joint_torque_metric_on_muscles(panda):
    with pytest.raises(gaussqp.MetricError, match=r"unknown metric 'M\^-3'"):
        gaussqp.Controller(panda, [gaussqp.JointTrajectoryTask(panda.q_rest)], metric="M^-3")
    muscles = gaussqp.Robot(gaussqp.load_robot("double_pendulum").model, "muscle pendulum",
                            D=np.array([[-0.05, 0.05, 0, 0], [0, 0, -0.05, 0.05]]))
    with pytest.raises(gaussqp.MetricError, match="D ≠ I"):
        gaussqp.Controller(muscles, [gaussqp.JointTrajectoryTask(np.zeros(2))], metric="M^-1")


def test_non_spd_inertia():
    with pytest.raises(gaussqp.ModelError, match="M is not positive definite"):
        closed_form(-np.eye(3), np.zeros(3), np.ones((1, 3)), np.zeros(1))


@pytest.mark.parametrize("which", ["q", "v"])
def test_nan_state(hand_controller, panda, which):
    q, v = panda.q_rest.copy(), np.zeros(7)
    (q if which == "q" else v)[2] = np.nan
    with pytest.raises(gaussqp.NonFiniteError, match=f"^{which} contains NaN"):
        hand_controller.compute(q, v, 0.0)


def test_nan_in_inputs_of_closed_form():
    with pytest.raises(gaussqp.NonFiniteError, match="F contains"):
        closed_form(np.eye(2), [np.inf, 0], np.ones((1, 2)), [0.0])


def test_nan_target_names_the_task(panda):
    class Broken(gaussqp.Trajectory):
        dim = 3

        def __call__(self, t):
            return gaussqp.trajectories.Sample(np.array([0.3, np.nan, 0.5]), np.zeros(3), np.zeros(3))

    ctrl = gaussqp.Controller(panda, [gaussqp.FramePositionTask("panda_hand", Broken(), name="reach")])
    with pytest.raises(gaussqp.NonFiniteError, match="task 'reach'.*target position"):
        ctrl.compute(panda.q_rest, np.zeros(7), 0.5)


def test_singular_jacobian_least_squares_or_raise(panda):
    """Two contradictory position tasks on one frame: least squares with residuals, or an error when exact."""
    a = gaussqp.FramePositionTask("panda_hand", [0.3, 0.0, 0.5], name="here")
    b = gaussqp.FramePositionTask("panda_hand", [0.3, 0.2, 0.5], name="there")
    ctrl = gaussqp.Controller(panda, [a, b], metric="M^-1")
    cmd = ctrl.compute(panda.q_rest, np.zeros(7), 0.0)
    assert np.all(np.isfinite(cmd.u))
    assert cmd.rank == 3
    assert cmd.residuals["here"] > 1.0 and cmd.residuals["there"] > 1.0
    exact = gaussqp.Controller(panda, [a, b], metric="M^-1", exact=True)
    with pytest.raises(gaussqp.InfeasibleTaskError, match="cannot all be met"):
        exact.compute(panda.q_rest, np.zeros(7), 0.0)


def test_kinematic_singularity_gives_finite_torques():
    """The UR5 stretched out (a singular wrist): finite torques and an honest residual."""
    ur5 = gaussqp.load_robot("ur5")
    task = gaussqp.FramePoseTask("tool0", [0.5, 0.2, 0.3], np.eye(3))
    ctrl = gaussqp.Controller(ur5, [task], metric="I")
    cmd = ctrl.compute(np.zeros(6), np.zeros(6), 0.0)  # all joints zero: arm stretched, singular
    assert np.all(np.isfinite(cmd.u))
    assert cmd.rank < 6
    assert cmd.residuals["tool0"] > 0.0


def test_bad_scenarios(panda):
    with pytest.raises(gaussqp.DefinitionError, match="at least one task"):
        gaussqp.Controller(panda, [])
    t = gaussqp.FramePositionTask("panda_hand", [0.3, 0, 0.5])
    with pytest.raises(gaussqp.DefinitionError, match="unique"):
        gaussqp.Controller(panda, [t, t])
    with pytest.raises(gaussqp.DefinitionError, match="mass must be a fraction"):
        panda.perturbed(seed=0, mass=1.5)
    ctrl = gaussqp.Controller(panda, [t])
    with pytest.raises(gaussqp.DefinitionError, match="integrator"):
        gaussqp.simulate(ctrl, 0.1, integrator="leapfrog")


def test_all_errors_derive_from_base():
    for cls in (gaussqp.UnknownRobotError, gaussqp.UnknownFrameError, gaussqp.ShapeError, gaussqp.NonFiniteError,
                gaussqp.MetricError, gaussqp.InfeasibleTaskError, gaussqp.InfeasibleProblemError,
                gaussqp.ScenarioError, gaussqp.ModelError, gaussqp.PlantError, gaussqp.SolverError):
        assert issubclass(cls, gaussqp.GaussQPError)
    # the categories: what happened, not only that something did
    assert issubclass(gaussqp.MetricError, gaussqp.DefinitionError)
    assert issubclass(gaussqp.ScenarioError, gaussqp.DefinitionError)
    assert not issubclass(gaussqp.ModelError, gaussqp.DefinitionError)
    assert not issubclass(gaussqp.PlantError, (gaussqp.DefinitionError, gaussqp.SolverError))


def test_api_misuse_is_a_definition_error_not_a_scenario_error(panda):
    """Misusing the Python API (no scenario file, no command line) raises a DefinitionError kind
    — never ScenarioError, which is kept for scenario files and the command line."""
    t = gaussqp.FramePositionTask("panda_hand", [0.3, 0, 0.5])
    misuse = [lambda: gaussqp.Controller(panda, []), lambda: gaussqp.Controller(panda, [t, t]),
              lambda: panda.perturbed(seed=0, mass=1.5),
              lambda: gaussqp.simulate(gaussqp.Controller(panda, [t]), 0.1, integrator="leapfrog"),
              lambda: gaussqp.Controller(panda, [t], solver="no-such-solver"),
              lambda: gaussqp.Controller(panda, [t], on_infeasible="ignore"),
              lambda: gaussqp.Controller(panda, [t], solver="closed-form", constraints=[gaussqp.TorqueBounds()]),
              lambda: gaussqp.SurfaceContact("panda_hand", [0, 0, 0])]
    for call in misuse:
        with pytest.raises(gaussqp.DefinitionError) as info:
            call()
        assert not isinstance(info.value, gaussqp.ScenarioError), info.value


def test_renamed_names_still_work_for_one_release_with_a_warning():
    """``gaussqp.constraints.SurfaceContact`` (now in ``gaussqp.contacts``) and a contact's or
    closure's ``size`` (now ``n_forces``, so ``SoleContact(size=(l, w))`` reads back its
    dimensions as ``length``/``width`` and its force components as ``n_forces``)."""
    import gaussqp.constraints as constraints

    with pytest.warns(DeprecationWarning, match="gaussqp.contacts.SurfaceContact"):
        assert constraints.SurfaceContact is gaussqp.SurfaceContact
    sole = gaussqp.SoleContact("left_sole_link", size=(0.22, 0.14))
    assert (sole.length, sole.width, sole.n_forces) == (0.22, 0.14, 6)
    for item, n in ((sole, 6), (gaussqp.PointContact("foot"), 3), (gaussqp.LoopClosure("a", "b"), 3),
                    (gaussqp.SurfaceContact("tip", [0, 0, 1.0]), 1)):
        with pytest.warns(DeprecationWarning, match="n_forces"):
            assert item.size == n
    with pytest.raises(AttributeError, match="no attribute 'Nothing'"):
        constraints.Nothing  # noqa: B018 - the module's __getattr__ on an unknown name
