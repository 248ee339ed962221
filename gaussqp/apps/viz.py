"""Meshcat views of simulations: live in meshcat's own server, or as a standalone HTML page with
the motion animated (``meshcat.Visualizer.static_html`` keeps the animation).

A :class:`MeshcatScene` draws one robot (its URDF visuals through Pinocchio's
``MeshcatVisualizer``) and overlays; :meth:`MeshcatScene.animate` turns a
:class:`~gaussqp.sim.SimulationResult` into a meshcat animation. Overlays: the target path
(a line), muscles (cylinders between their attachment points whose colour shows activation —
recorded as one coloured copy per activation level, switched by visibility, since a page's
animation can only key transforms and visibility reliably), a force arrow, a marker (a sphere at
logged points), a dot (a sphere fixed at one point) and a trail (a logged track drawn as the
animation reaches it, in pieces shown one after another, for the same reason).
"""

from __future__ import annotations

import contextlib
import io

import numpy as np
import pinocchio as pin

from ..errors import DefinitionError, NonFiniteError, ScenarioError
from ..robot import Robot
from ..sim import SimulationResult

FPS = 25
MIN_LENGTH = 1e-6  # [m] the drawn length of a zero-length segment
TRAIL_PIECE = 200  # [ticks] a trail's piece (0.2 s at 1 kHz): the most it lags the run it follows
ACTIVATION_COLOURS = [0x3060ff, 0x40c0ff, 0xf0f040, 0xff9020, 0xff2020]  # low → high


def activation_level(force: float, f_max: float) -> int:
    """Index into :data:`ACTIVATION_COLOURS` for a muscle force (0 = relaxed, last = ≥ f_max)."""
    act = float(np.clip(force / f_max, 0.0, 1.0)) if f_max > 0 else 0.0
    return min(int(act * len(ACTIVATION_COLOURS)), len(ACTIVATION_COLOURS) - 1)


def _segment_transform(a: np.ndarray, b: np.ndarray, radius_scale: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """The rigid transform ``T`` and the scale ``s`` (x, y, z) that map meshcat's unit cylinder
    (axis +Y, height 1) onto segment a–b: ``T · diag(s, 1)``. A segment shorter than
    :data:`MIN_LENGTH` (a zero force: a lifted foot) keeps that length along +Z, so the transform
    stays finite and invertible and the cylinder vanishes."""
    d = np.asarray(b, dtype=float) - np.asarray(a, dtype=float)
    length = float(np.linalg.norm(d))
    if length < MIN_LENGTH:
        y, length = np.array([0.0, 0.0, 1.0]), MIN_LENGTH
    else:
        y = d / length
    x = np.cross(y, [0.0, 0.0, 1.0])
    if np.linalg.norm(x) < 1e-6:
        x = np.cross(y, [1.0, 0.0, 0.0])
    x /= np.linalg.norm(x)
    T = np.eye(4)
    T[:3, :3] = np.column_stack([x, y, np.cross(x, y)])
    T[:3, 3] = 0.5 * (np.asarray(a, dtype=float) + np.asarray(b, dtype=float))
    return T, np.array([radius_scale, length, radius_scale])


class MeshcatScene:
    """One robot in a meshcat visualizer (a new server, or the ``vis`` given)."""

    def __init__(self, robot: Robot, vis=None) -> None:
        import meshcat
        from pinocchio.visualize import MeshcatVisualizer

        if robot.visual_model is None or robot.visual_model.ngeoms == 0:
            raise ScenarioError(f"robot {robot.name!r} has no visual geometry to draw")
        self.robot = robot
        if vis is None:
            # meshcat prints its server's URL on start; the caller says it only where it is live
            with contextlib.redirect_stdout(io.StringIO()):
                vis = meshcat.Visualizer()
        self.vis = vis
        self._pin = MeshcatVisualizer(robot.model, robot.visual_model, robot.visual_model)
        self._pin.initViewer(viewer=self.vis)
        self._pin.loadViewerModel(rootNodeName="robot")
        self._overlays: list = []
        self.animation = None  # the meshcat animation :meth:`animate` recorded

    # -- overlays ------------------------------------------------------------------------------
    def path(self, points: np.ndarray, name: str = "target", colour: int = 0x101010) -> None:
        """A static polyline (e.g. the desired hand path) through world points (n × 3), checked finite."""
        import meshcat.geometry as g

        if not np.all(np.isfinite(points)):
            raise NonFiniteError(f"path {name!r}: its points are not finite")
        pts = np.asarray(points, dtype=float).T.astype(np.float32)
        self.vis[f"overlays/{name}"].set_object(g.Line(g.PointsGeometry(pts), g.LineBasicMaterial(color=colour)))

    def muscles(self, forces: np.ndarray, f_max: float) -> None:
        """Draw the robot's muscles (``robot.muscle_paths``) with their logged forces (ticks × muscles)."""
        if not self.robot.muscle_paths:
            raise ScenarioError(f"robot {self.robot.name!r} has no muscle attachment points to draw")
        import meshcat.geometry as g

        names = list(self.robot.muscle_paths)
        for name in names:
            for level, colour in enumerate(ACTIVATION_COLOURS):
                self.vis[f"overlays/muscles/{name}/{level}"].set_object(
                    g.Cylinder(1.0, 0.006), g.MeshLambertMaterial(color=colour))
        self._overlays.append(("muscles", names, np.asarray(forces), float(f_max)))

    def arrow(self, frame: str, vectors: np.ndarray, scale: float = 0.01, name: str = "force") -> None:
        """An arrow at ``frame`` along logged vectors (ticks × 3), ``scale`` metres per unit."""
        import meshcat.geometry as g

        self.vis[f"overlays/{name}"].set_object(g.Cylinder(1.0, 0.008), g.MeshLambertMaterial(color=0xd01010))
        self._overlays.append(("arrow", self.robot.frame_id(frame), np.asarray(vectors), scale, name))

    def marker(self, points: np.ndarray, name: str = "marker", colour: int = 0x10a010, radius: float = 0.02) -> None:
        """A sphere at logged world points (ticks × 3), e.g. the CoM's ground projection."""
        import meshcat.geometry as g

        self.vis[f"overlays/{name}"].set_object(g.Sphere(radius), g.MeshLambertMaterial(color=colour))
        self._overlays.append(("marker", np.asarray(points, dtype=float), name))

    def dot(self, point, name: str = "dot", colour: int = 0x10a010, radius: float = 0.01) -> None:
        """A sphere fixed at one world point (3), e.g. a planned foothold, checked finite."""
        import meshcat.geometry as g
        import meshcat.transformations as tf

        point = np.asarray(point, dtype=float)
        if point.shape != (3,) or not np.all(np.isfinite(point)):
            raise NonFiniteError(f"dot {name!r}: its point {point} is not 3 finite numbers")
        self.vis[f"overlays/{name}"].set_object(g.Sphere(radius), g.MeshLambertMaterial(color=colour))
        self.vis[f"overlays/{name}"].set_transform(tf.translation_matrix(point))

    def trail(self, points: np.ndarray, name: str = "trail", colour: int = 0x10a010, piece: int = TRAIL_PIECE) -> None:
        """A polyline along logged world points (ticks × 3) that grows as the animation plays: cut
        into pieces of ``piece`` ticks, each a :meth:`path` (at most 21 points) shown from the frame
        whose interval holds the piece's last tick (a page keys visibility, not a line's points)."""
        pts = np.asarray(points, dtype=float)
        last = len(pts) - 1
        ends = [*range(piece, last, piece), last] if last > 0 else []
        stride = max(1, piece // 20)
        for i, end in enumerate(ends):
            start = ends[i - 1] if i else 0
            self.path(pts[[*range(start, end, stride), end]], name=f"{name}/{i}", colour=colour)
        self._overlays.append(("trail", ends, name))

    # -- poses and animation -------------------------------------------------------------------
    def _place_overlays(self, frame, data: pin.Data, k: int, live: bool = False, step: int = 1) -> None:
        """Place the overlays for tick ``k`` in an animation ``frame`` (or, ``live``, in the scene);
        the frame stands for ticks ``k … k + step − 1``.

        An animation keys position, rotation and scale apart (meshcat's ``set_transform`` in an
        animation keeps only position and rotation), so an arrow's length and a muscle's follow
        the log; every keyed value is checked finite first. A trail's piece is keyed at the first
        frame and at the frame it appears in (a boolean track holds its value between keys)."""

        def visible(node, flag: bool) -> None:
            node.set_property("visible", flag) if live else node.set_property("visible", "boolean", flag)

        def place(node, name: str, T: np.ndarray, scale: np.ndarray | None = None) -> None:
            if not (np.all(np.isfinite(T)) and (scale is None or np.all(np.isfinite(scale)))):
                raise NonFiniteError(f"overlay {name!r} at tick {k}: its placement is not finite "
                                     f"(position {T[:3, 3]}, scale {scale})")
            if live:
                node.set_transform(T if scale is None else T @ np.diag([*scale, 1.0]))
                return
            node.set_transform(T)
            if scale is not None:
                node.set_property("scale", "vector3", [float(c) for c in scale])

        for overlay in self._overlays:
            if overlay[0] == "muscles":
                _, names, forces, f_max = overlay
                for i, name in enumerate(names):
                    fo, po, fi, pi = self.robot.muscle_paths[name]
                    a = data.oMf[self.robot.frame_id(fo)].act(np.asarray(po, float))
                    b = data.oMf[self.robot.frame_id(fi)].act(np.asarray(pi, float))
                    level = activation_level(forces[k, i], f_max)
                    T, scale = _segment_transform(a, b, 1.0 + 0.5 * level)
                    for lv in range(len(ACTIVATION_COLOURS)):
                        node = frame[f"overlays/muscles/{name}/{lv}"]
                        place(node, f"muscle {name}", T, scale)
                        visible(node, lv == level)
            elif overlay[0] == "trail":
                _, ends, name = overlay
                for i, end in enumerate(ends):
                    if live or k == 0 or k <= end < k + step:
                        visible(frame[f"overlays/{name}/{i}"], end < k + step)
            elif overlay[0] == "marker":
                _, points, name = overlay
                T = np.eye(4)
                T[:3, 3] = points[k]
                place(frame[f"overlays/{name}"], name, T)
            else:
                _, fid, vectors, scale, name = overlay
                p = data.oMf[fid].translation
                place(frame[f"overlays/{name}"], name, *_segment_transform(p, p + scale * vectors[k]))

    def animate(self, result: SimulationResult, fps: int = FPS) -> int:
        """Record ``result`` (the robot's part of its configuration) as the page's animation; frames."""
        import meshcat.animation as ma

        robot = self.robot
        if robot.visual_model is None:
            raise DefinitionError(f"robot {robot.name!r} has no visual model (its meshes are not on this machine)")
        anim = ma.Animation(default_framerate=fps)
        data, gdata = robot.model.createData(), robot.visual_model.createData()
        dt = float(result.t[1] - result.t[0]) if result.t.size > 1 else 1.0
        step = max(1, int(round(1.0 / (fps * dt))))
        nodes = [(self._pin.getViewerNodeName(obj, pin.GeometryType.VISUAL), gid)
                 for gid, obj in enumerate(robot.visual_model.geometryObjects)]
        for n, k in enumerate(range(0, result.t.size, step)):
            q = result.q[k, :robot.nq]
            pin.framesForwardKinematics(robot.model, data, q)
            pin.updateGeometryPlacements(robot.model, data, robot.visual_model, gdata)
            with anim.at_frame(self.vis, n) as frame:
                for node, gid in nodes:  # rigid placements: each mesh keeps the scale display() gave it
                    frame[node].set_transform(gdata.oMg[gid].homogeneous)
                self._place_overlays(frame, data, k, step=step)
        self.display(result.q[0])  # the page's still pose (before the animation plays) is the start
        pin.framesForwardKinematics(robot.model, data, result.q[0, :robot.nq])
        self._place_overlays(self.vis, data, 0, live=True)
        self.vis.set_animation(anim, play=True, repetitions=0)
        self.animation = anim
        return n + 1

    def camera(self, position) -> None:
        """Put the camera at world ``position`` (it looks at the origin). meshcat 0.3.2's camera
        helpers fail; the camera node sits in a y-up frame, hence the axis swap."""
        x, y, z = (float(c) for c in position)
        self.vis["/Cameras/default/rotated/<object>"].set_property("position", [x, z, -y])

    def display(self, q: np.ndarray) -> None:
        """Show one configuration (live)."""
        self._pin.display(q[:self.robot.nq])

    def html(self) -> str:
        """The standalone page (scene, meshes and animation embedded)."""
        return self.vis.static_html()

    def url(self) -> str:
        """The live viewer's address."""
        return self.vis.url()

    def close(self) -> None:
        """Stop the meshcat server this scene started (meshcat 0.3.2's own close() fails)."""
        proc = getattr(getattr(self.vis, "window", None), "server_proc", None)
        if proc is not None and proc.poll() is None:
            proc.kill()
            proc.wait()
