"""Meshcat views: pages are written with the animation, and a real browser draws the robot."""

import importlib.util
import shutil
import subprocess

import numpy as np
import pytest

from gaussqp import ScenarioError
from gaussqp.apps import demos, viz
from gaussqp.apps.cli import main


def chromium() -> str | None:
    for name in ("chromium", "chromium-browser", "google-chrome"):
        if shutil.which(name):
            return shutil.which(name)
    return None


@pytest.fixture(scope="module")
def five_bar_page(tmp_path_factory):
    path = tmp_path_factory.mktemp("views") / "five_bar.html"
    assert main(["view", "five_bar", "--html", str(path), "--duration", "1"]) == 0
    return path


def test_page_is_standalone_and_animated(five_bar_page):
    text = five_bar_page.read_text()
    assert text.startswith("<!DOCTYPE html>") or "<html" in text[:200]
    assert "set_animation" in text or "animation" in text
    assert "http://" not in text.replace("http://www.w3.org", "")  # nothing fetched from a server


def test_muscle_view_colours_follow_activation():
    scene, result = demos.build("muscle-arm", duration=0.5)  # a hyphen reads as an underscore
    try:
        assert [o[1] for o in scene._overlays if o[0] == "muscles"][0] == scene.robot.actuator_names
        assert result.u.min() >= -1e-9  # the drawn forces are pulling forces
        levels = [viz.activation_level(f, 100.0) for f in (0.0, 10.0, 30.0, 50.0, 70.0, 99.0, 500.0)]
        assert levels == sorted(levels) and levels[0] == 0 and levels[-1] == len(viz.ACTIVATION_COLOURS) - 1
    finally:
        scene.close()


def test_unknown_view():
    with pytest.raises(SystemExit):
        main(["view", "kitchen"])


def orange_pixels(png) -> int:
    import matplotlib.image as mpimg

    img = mpimg.imread(png)[..., :3]
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    return int(np.count_nonzero((r > 0.75) & (g > 0.35) & (g < 0.75) & (b < 0.35)))


def test_browser_draws_the_robot(five_bar_page, tmp_path):
    """Headless Chromium renders the page; the five-bar's orange links must be on the screenshot
    (a blank or error page has none). .ci/run installs Chromium from Debian."""
    browser = chromium()
    if browser is None:
        pytest.skip("no Chromium on this machine (.ci/run installs Debian's chromium; apt-get install chromium)")
    shot = tmp_path / "five_bar.png"
    cmd = [browser, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
           "--disable-background-networking", "--disable-component-update", "--disable-sync",
           f"--user-data-dir={tmp_path / 'profile'}", f"--screenshot={shot}", "--window-size=1024,768",
           five_bar_page.as_uri()]
    subprocess.run(cmd, check=True, timeout=120, capture_output=True)
    assert orange_pixels(shot) > 1000
    blank = tmp_path / "blank.html"
    blank.write_text("<html><body style='background:#3050a0'></body></html>")
    shot_blank = tmp_path / "blank.png"
    subprocess.run(cmd[:-3] + [f"--screenshot={shot_blank}", "--window-size=1024,768", blank.as_uri()],
                   check=True, timeout=120, capture_output=True)
    assert orange_pixels(shot_blank) == 0


def _tracks(scene) -> dict:
    """Every keyed track of the scene's animation: {(node path, property): (frames, values)}."""
    return {(path.lower(), prop): (track.frames, np.asarray(track.values, dtype=float))
            for path, clip in scene.animation.clips.items() for prop, track in clip.tracks.items()
            if prop != "visible"}


@pytest.mark.parametrize("name", ["talos_sway", "talos_step", "talos-reach", "talos-push"])
def test_humanoid_view_every_frame_finite_with_forces_and_the_com(tmp_path, name):
    """Each Talos scene over its whole run: every keyed transform of every frame is finite (a lifted
    foot's zero force once gave NaN and meshcat's LinAlgError); each sole's arrow is keyed with its
    length, which follows the force (1 mm per newton) down to nothing when the foot is off; the page
    holds the soles' outlines and the CoM's ground projection and is written standalone."""
    scene, result = demos.build(name)
    try:
        names = {o[-1] for o in scene._overlays}
        assert {"force left_sole_link", "force right_sole_link", "com on the ground"} <= names
        tracks = _tracks(scene)
        assert tracks and all(np.all(np.isfinite(v)) for _, v in tracks.values())
        frames = len(next(iter(tracks.values()))[0])
        assert frames == len(range(0, result.t.size, max(1, round(1.0 / (viz.FPS * (result.t[1] - result.t[0]))))))
        page = tmp_path / "talos.html"
        page.write_text(scene.html())
    finally:
        scene.close()
    assert page.stat().st_size > 1_000_000 and "http://" not in page.read_text().replace("http://www.w3.org", "")
    arrows = {o[-1]: o[2] for o in scene._overlays if o[0] == "arrow"}
    for sole, force in arrows.items():
        length = tracks[(f"/meshcat/overlays/{sole}", "scale")][1][:, 1]
        step = max(1, round(1.0 / (viz.FPS * (result.t[1] - result.t[0]))))
        expected = np.maximum(0.001 * np.linalg.norm(force[::step], axis=1), viz.MIN_LENGTH)
        np.testing.assert_allclose(length, expected, rtol=1e-9, atol=1e-12)
    total = sum(f[:, 2] for f in arrows.values())
    # the arrows carry the weight, 886 N; measured lows: sway 885, push 882, step 838 (push-off and
    # landing), reach 592 (the arm swung at an unreachable target, the body thrown back)
    assert np.all(total > (500.0 if "reach" in name else 800.0))
    if name == "talos_step":  # the right foot is lifted for a while: its arrow vanishes, the left one carries all
        right = tracks[("/meshcat/overlays/force right_sole_link", "scale")][1][:, 1]
        assert right.min() == viz.MIN_LENGTH and np.mean(right == viz.MIN_LENGTH) > 0.1


def test_zero_length_segment_is_finite_and_invertible():
    T, scale = viz._segment_transform(np.ones(3), np.ones(3))
    assert np.all(np.isfinite(T)) and np.allclose(T[:3, :3].T @ T[:3, :3], np.eye(3)) and scale[1] == viz.MIN_LENGTH
    T, scale = viz._segment_transform(np.zeros(3), np.array([0.0, 0.0, -2.0]))  # along −Z: the other branch
    assert np.allclose(T[:3, 1], [0, 0, -1]) and scale[1] == 2.0 and np.allclose(T[:3, 3], [0, 0, -1])


def _view_commands(tmp_path, name: str, duration: float) -> list:
    """``gaussqp view NAME --duration S --html PAGE``'s page, self-contained, decoded to its commands."""
    page = tmp_path / f"{name}.html"
    assert main(["view", name, "--duration", str(duration), "--html", str(page)]) == 0
    text = page.read_text()
    assert "http://" not in text.replace("http://www.w3.org", "")
    return _page_commands(text)


def _page_commands(html: str) -> list[dict]:
    """The page's drawing commands, decoded: meshcat embeds each as base64 msgpack (umsgpack, its
    own dependency; numpy arrays as extension types, ``.data`` their bytes)."""
    import base64
    import re

    import umsgpack

    return [umsgpack.unpackb(base64.b64decode(blob))
            for blob in re.findall(r"data:application/octet-binary;base64,([A-Za-z0-9+/=]+)", html)]


def _page_tracks(commands: list[dict]) -> dict:
    """The page's animation keys by (overlay path, property), every keyed number checked finite."""
    anim = next(c for c in commands if c["type"] == "set_animation")["animations"]
    tracks = {(a["path"].removeprefix("/meshcat/overlays/"), t["name"]): t["keys"] for a in anim
              for t in a["clip"]["tracks"]}
    numbers = [np.ravel(k["value"]) for (_, prop), keys in tracks.items() if prop != ".visible" for k in keys]
    assert numbers and np.all(np.isfinite(np.concatenate(numbers).astype(float)))
    return tracks


def test_walk_view_draws_the_plan_and_the_measured_tracks(tmp_path, capsys):
    """`gaussqp view talos-walk --duration 2.5` (past the first lift-off, at 1 s) writes its page;
    read back from the page: one sole outline per planned footstep at its corners (left and right
    in their colours), the planned ZMP and CoM paths on the plan, the measured CoP and CoM markers
    keyed every frame (every keyed value finite, the CoP near the planned ZMP) and their trails
    growing piece by piece."""
    from gaussqp.apps.scenario import load_scenario

    with pytest.raises(SystemExit) as done:
        main(["view", "--help"])
    assert done.value.code == 0 and "talos_walk" in capsys.readouterr().out
    commands = _view_commands(tmp_path, "talos-walk", 2.5)
    lines = {c["path"].removeprefix("/meshcat/overlays/"): c["object"] for c in commands
             if c["type"] == "set_object" and c["object"]["object"]["type"] == "Line"}

    def points(name: str) -> np.ndarray:
        raw = lines[name]["geometries"][0]["data"]["attributes"]["position"]["array"].data
        return np.frombuffer(raw, dtype=np.float32).reshape(-1, 3).astype(float)

    walk = load_scenario("talos_walk").walk
    pattern, steps = walk.pattern, walk.pattern.plan.steps
    assert sorted(n for n in lines if n.startswith("footsteps/")) == sorted(
        f"footsteps/{i} {s.foot}" for i, s in enumerate(steps)) and len(steps) == 16
    for i, step in enumerate(steps):
        outline = points(f"footsteps/{i} {step.foot}")
        corners = step.corners(walk.soles[step.foot].length, walk.soles[step.foot].width)
        np.testing.assert_allclose(outline[:, :2], corners[[0, 1, 2, 3, 0]], atol=1e-6)
        np.testing.assert_allclose(outline[:, 2], demos.FLOOR_LIFT, atol=1e-9)
        assert lines[f"footsteps/{i} {step.foot}"]["materials"][0]["color"] == demos.FOOTSTEP_COLOURS[step.foot]
    for name, planned in (("planned zmp", pattern.zmp), ("planned com", lambda t: pattern.com(t).pos[:2])):
        drawn = points(name)
        times = np.linspace(0.0, pattern.duration, len(drawn))
        assert times[1] <= 0.02 + 1e-9  # the whole plan (19.8 s), finely sampled
        np.testing.assert_allclose(drawn[:, :2], [planned(t) for t in times], atol=1e-5)
    np.testing.assert_allclose(points("planned zmp")[-1, :2], 0.5 * (pattern.plan.final("left").position
                                                                      + pattern.plan.final("right").position), atol=1e-5)

    tracks = _page_tracks(commands)
    frames = len(range(0, 2500, round(1.0 / (viz.FPS * 1e-3))))
    cop = np.array([k["value"] for k in tracks[("cop", ".position")]])
    com = np.array([k["value"] for k in tracks[("com on the ground", ".position")]])
    assert len(cop) == len(com) == frames
    zmp = np.array([pattern.zmp(n / viz.FPS) for n in range(frames)])
    gap = np.linalg.norm(cop[:, :2] - zmp, axis=1)
    assert gap.max() < 0.05 and np.sqrt(np.mean(gap ** 2)) < 0.02  # the floor followed the plan's ZMP
    assert np.ptp(cop[:, 1]) > 0.05  # and it moved over to the left foot before the right one lifted
    for trail, marker in (("cop track", cop), ("com track", com)):
        pieces = sorted(int(n.split("/")[1]) for n in lines if n.startswith(f"{trail}/"))
        assert pieces == list(range(len(pieces))) and len(pieces) == 13  # 0.2 s each over 2.5 s
        np.testing.assert_allclose(points(f"{trail}/0")[0, :2], marker[0, :2], atol=1e-6)
        shown = [tracks[(f"{trail}/{i}", ".visible")] for i in pieces]
        assert all(keys[0] == {"time": 0, "value": False} and keys[-1]["value"] is True for keys in shown)
        assert [keys[-1]["time"] for keys in shown] == sorted({keys[-1]["time"] for keys in shown})
        assert shown[-1][-1]["time"] == frames - 1  # the last piece appears with the last frame


def test_acrobot_view_draws_the_tip_path():
    """`gaussqp view acrobot` (1 s of tasks/acrobot_swing_up.toml): the page draws the path the
    tip took — read back from the page, the tip's positions along the run, starting hanging
    0.28 m below the shoulder — and every keyed transform is finite."""
    scene, result = demos.build("acrobot", duration=1.0)
    try:
        tracks = _tracks(scene)
        page = scene.html()
    finally:
        scene.close()
    assert tracks and all(np.all(np.isfinite(v)) for _, v in tracks.values())
    line = next(c for c in _page_commands(page) if c["type"] == "set_object" and c["path"] == "/meshcat/overlays/tip path")
    raw = line["object"]["geometries"][0]["data"]["attributes"]["position"]["array"].data
    drawn = np.frombuffer(raw, dtype=np.float32).reshape(-1, 3)
    np.testing.assert_allclose(drawn, demos.frame_track(scene.robot, result.q, "tip"), atol=1e-6)
    assert len(drawn) == len(result.t) == 1000 and drawn[0, 2] == pytest.approx(0.035 - 0.32 * np.cos(0.1), abs=2e-3)


def test_go2_trot_view_draws_each_foot_force_and_the_footholds(tmp_path):
    """`gaussqp view go2-trot --duration 1.0` (past the first lift-off, FL and RR at 0.5 s) writes
    its page; read back from the page: one force arrow per point foot (one contact point each),
    keyed every frame with every keyed value finite, their lengths (1 mm per newton) carrying the
    weight and the swinging pair's shrinking to nothing; the CoM marker keyed every frame; a small
    sphere at each planned foothold of the gait (the whole plan), and the feet's support polygon."""
    from gaussqp.apps.scenario import load_scenario
    from gaussqp.environment import contacts_of

    commands = _view_commands(tmp_path, "go2-trot", 1.0)
    objects = {c["path"].removeprefix("/meshcat/overlays/"): c["object"] for c in commands
               if c["type"] == "set_object" and c["path"].startswith("/meshcat/overlays/")}
    scenario = load_scenario("go2_trot")
    feet = [c.frame for c in contacts_of(scenario.plant)]
    assert len(feet) == 4 and len(set(feet)) == 4  # point feet: one contact point per foot
    arrows = sorted(n for n in objects if n.startswith("force "))
    assert arrows == sorted(f"force {f}" for f in feet)

    tracks = _page_tracks(commands)
    frames = len(range(0, 1000, round(1.0 / (viz.FPS * 1e-3))))
    lengths = {f: np.array([k["value"][1] for k in tracks[(f"force {f}", ".scale")]]) for f in feet}
    assert all(len(v) == frames for v in lengths.values())
    assert len(tracks[("com on the ground", ".position")]) == frames
    weight = 9.81 * sum(inertia.mass for inertia in scenario.plant.model.inertias)
    assert np.all(sum(lengths.values()) / 0.001 > 0.8 * weight)  # the four arrows carry the weight
    t = np.arange(frames) / viz.FPS
    swinging = (t > 0.55) & (t < 0.7)  # FL and RR in the air (lift-off 0.5 s, touch-down 0.75 s)
    for foot in ("FL_contact", "RR_contact"):
        assert np.all(lengths[foot][swinging] == viz.MIN_LENGTH) and lengths[foot][0] > 0.02

    footholds = scenario.walk.footholds
    assert sorted(n for n in objects if n.startswith("footholds/")) == sorted(
        f"footholds/{foot} {k}" for foot, points in footholds.items() for k in range(len(points)))
    placed = {c["path"].removeprefix("/meshcat/overlays/"): np.array(c["matrix"], dtype=float).reshape(4, 4).T
              for c in commands if c["type"] == "set_transform" and "/overlays/footholds/" in c["path"]}
    for foot, points in footholds.items():
        assert len(points) == 6  # one touch-down per cycle
        for k, point in enumerate(points):
            assert objects[f"footholds/{foot} {k}"]["geometries"][0]["type"] == "SphereGeometry"
            np.testing.assert_allclose(placed[f"footholds/{foot} {k}"][:3, 3], point, atol=1e-9)
    assert "support" in objects and objects["support"]["object"]["type"] == "Line"


@pytest.mark.skipif(importlib.util.find_spec("mujoco") is None, reason='MuJoCo is not installed (pip install "gaussqp[mujoco]")')
def test_views_of_mujoco_runs(tmp_path, capsys):
    """`gaussqp view figure-eight --plant mujoco` writes the arm's page from a MuJoCo run (0.3 s);
    go2_trot on MuJoCo (0.3 s) is the same scene drawn from MuJoCo's log: one arrow per point foot
    keyed with MuJoCo's contact forces (1 mm per newton), carrying the weight, every key finite;
    the wall (a Surface) is refused before it runs."""
    page = tmp_path / "figure_eight.html"
    assert main(["view", "figure-eight", "--plant", "mujoco", "--duration", "0.3", "--html", str(page)]) == 0
    assert "0.3 s simulated in MuJoCo" in capsys.readouterr().out
    commands = _page_commands(page.read_text())
    _page_tracks(commands)  # keyed, every number finite
    assert "/meshcat/overlays/target" in {c["path"] for c in commands if c["type"] == "set_object"}

    scene, result = demos.build("go2-trot", duration=0.3, plant="mujoco")
    try:
        assert result.meta["mujoco"]["cone"] == "elliptic" and "in MuJoCo" in scene.robot.name
        arrows = {o[-1]: o[2] for o in scene._overlays if o[0] == "arrow"}
        forces = result.constraint_forces.reshape(len(result.t), -1, 3)
        assert sorted(arrows) == ["force FL_contact", "force FR_contact", "force RL_contact", "force RR_contact"]
        for i, contact in enumerate(scene.robot.frictional_contacts):  # a point foot: one contact each
            np.testing.assert_array_equal(arrows[f"force {contact.frame}"], forces[:, i])
        weight = 9.81 * sum(inertia.mass for inertia in scene.robot.model.inertias)
        assert sum(f[:, 2] for f in arrows.values()).mean() == pytest.approx(weight, rel=0.05)
        tracks = _tracks(scene)
        assert tracks and all(np.all(np.isfinite(v)) for _, v in tracks.values())
    finally:
        scene.close()
    with pytest.raises(ScenarioError, match="view 'wall' cannot run on MuJoCo .*Surface 'wall'"):
        demos.build("wall", duration=0.3, plant="mujoco")
