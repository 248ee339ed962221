"""Meshcat views: pages are written with the animation, and a real browser draws the robot."""

import shutil
import subprocess

import numpy as np
import pytest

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
