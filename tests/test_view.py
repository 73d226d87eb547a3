"""The 3-D viewer's scene data, page assembly and CLI (no browser; see test_view_browser.py)."""

import json
import re

import numpy as np
import pytest

import elastokin as ek
from elastokin.cli import main
from elastokin.transforms import rotation_matrix
from elastokin.view import read_workspace_csv
from elastokin.view.html import script_json, write_atomic
from elastokin.view.scene import COLORMAP, magnify_bending, pose_scene, trajectory_scene

X6 = [6.0, 0, 0, 0, 0, 0]


@pytest.fixture(scope="module")
def model(platform):
    return ek.NonlinearModel(platform)


@pytest.fixture(scope="module")
def x6(platform, model):
    return pose_scene(platform, X6, model=model, magnify=10.0)


def scene_of(html):
    """The scene JSON back out of a page (what the browser's JSON.parse reads)."""
    m = re.search(r'<script type="application/json" id="scene-data">(.*?)</script>', html, re.S)
    return json.loads(m.group(1))


# -- magnification ------------------------------------------------------------------------------
def test_magnify_keeps_ends_and_scales_the_deviation_from_the_chord(rng):
    s = np.linspace(0, 1, 15)
    chord = np.stack([np.zeros_like(s), np.zeros_like(s), 50 * s], axis=-1)
    bow = np.stack([np.sin(np.pi * s), np.zeros_like(s), np.zeros_like(s)], axis=-1) * 0.3
    curve = chord + bow
    np.testing.assert_allclose(magnify_bending(curve, 1.0), curve, atol=1e-12)
    big = magnify_bending(curve, 10.0)
    np.testing.assert_allclose(big[[0, -1]], curve[[0, -1]], atol=1e-12)
    # The bow is perpendicular to the chord and shallow (slope <= 0.02), so arc-length
    # fractions stay within ~1e-4 of s: the deviation is 10x the bow to 0.01 mm.
    np.testing.assert_allclose(big - chord, 10 * bow, atol=0.01)
    # A straight polyline, however unevenly spaced, stays as it is.
    straight = chord[[0, 1, 5, 14]] * np.array([1, 1, 1])
    np.testing.assert_allclose(magnify_bending(straight, 25.0), straight, atol=1e-12)


# -- the scene at x = 6 mm ---------------------------------------------------------------------
def test_x6_legs_start_at_the_sliders_and_end_at_the_upper_joints(platform, x6):
    st = x6["states"]
    legs = np.array(st["legs"][0])  # (6, 3 segments, points, 3), magnified x10
    s = np.array(st["actuators"][0])
    T = np.array(st["T_base_platform"][0])
    R, t = T[:9].reshape(3, 3), T[9:]
    np.testing.assert_allclose(R, rotation_matrix(X6[3:]), atol=1e-12)
    joints = t + platform.platform_joints @ R.T
    # Independent routes: the rigid platform transform vs the centreline integration (solve_ivp);
    # 2e-4 mm = the JSON's 1e-4 mm rounding plus the integrator's closure.
    np.testing.assert_allclose(legs[:, -1, -1], joints, atol=2e-4)
    np.testing.assert_allclose(legs[:, 0, 0], platform.base_joints + s[:, None] * platform.directions, atol=2e-4)
    np.testing.assert_allclose(st["sliders"][0], platform.base_joints + s[:, None] * platform.directions, atol=1e-4)
    # Segments join: end of one = start of the next.
    np.testing.assert_allclose(legs[:, :-1, -1], legs[:, 1:, 0], atol=1e-4)


def test_x6_magnified_legs_are_the_models_centrelines_bent_ten_times(platform, model, x6):
    s = np.array(x6["states"]["actuators"][0])
    true = model.centerlines(X6, s, points=x6["points_per_segment"])
    drawn = np.array(x6["states"]["legs"][0]).reshape(true.shape)
    np.testing.assert_allclose(drawn, magnify_bending(true, 10.0), atol=1e-4)  # JSON rounding 5e-5 mm
    # Legs 2 and 5 bend most at x = 6 mm (their sliders run along y, across the motion).
    dev = np.abs(magnify_bending(true, 10.0) - true).max(axis=(1, 2))
    assert set(np.argsort(dev)[-2:]) == {1, 4}


def test_x6_stresses_are_the_models_and_the_allowable_is_the_checks(platform, model, x6):
    res = model.solve_inverse(np.array([X6]))
    np.testing.assert_allclose(x6["states"]["actuators"][0], res.actuators[0], atol=1e-9)
    np.testing.assert_allclose(x6["states"]["flexure_stress"][0], res.extras["flexure_stress"][0], atol=1e-3)
    # Two most loaded legs: 2 and 5 (mirror pair, equal stress), far above the others.
    top = np.argsort(np.max(res.extras["flexure_stress"][0], axis=1))[-2:]
    assert set(top) == {1, 4}
    S = x6["stress"]
    assert S["unit"] == "MPa" and S["colormap"] == [list(c) for c in COLORMAP]
    # Built-in beryllium bronze: yield 1000 MPa / default safety factor 1.5 (ek.check).
    assert S["allowable"] == pytest.approx(1000.0 / 1.5)
    assert S["max"] >= S["allowable"] >= np.max(x6["states"]["flexure_stress"])
    assert x6["magnify"] == 10.0 and x6["mode"] == "pose"


def test_frames_are_drawn_and_poses_converted(platform, model):
    frames = ek.Frames(tool=ek.Transform.from_pose([0, 0, 10, 0, 0, 0]), pivot=(0, 0, 5))
    sc = pose_scene(platform, [0, 0, 15, 0, 0, 0], model=model, frames=frames)
    f = sc["platform"]["frames"]
    assert not f["default"] and f["pivot"] == [0, 0, 5] and f["tool"][9:] == [0, 0, 10]
    # User pose z = 15 of the command frame 15 mm above P at home is the platform at home.
    np.testing.assert_allclose(sc["states"]["platform_pose"][0], np.zeros(6), atol=1e-9)
    np.testing.assert_allclose(sc["states"]["flexure_stress"][0], 0.0, atol=1e-3)


# -- the page ----------------------------------------------------------------------------------
def test_script_json_cannot_end_the_script_element():
    nasty = {"title": "</script><script>alert(1)</script> <!-- & \u2028"}
    text = script_json(nasty)
    assert "<" not in text and ">" not in text and "&" not in text and "\u2028" not in text
    assert json.loads(text) == nasty


def test_page_is_self_contained_and_carries_the_scene(platform, model, tmp_path):
    title = "x = 6 mm </script><!-- test"
    html = ek.view(platform, pose=X6, model=model, title=title, output=tmp_path / "v.html")
    assert (tmp_path / "v.html").read_text(encoding="utf-8") == html
    assert list(tmp_path.iterdir()) == [tmp_path / "v.html"]  # no temporary file left
    sc = scene_of(html)
    assert sc["title"] == title and sc["format"] == "elastokin-view/1"
    # Only the template's own script elements close: data cannot break out.
    assert html.count("</script>") == 5
    assert not re.search(r"""(src|href)\s*=\s*["']?(https?:|//)""", html)
    assert re.search(r"three\.js authors", html, re.I)  # three's MIT header is kept


def test_ek_view_is_the_callable_viewer_package():
    import elastokin.view.scene as scene_module

    assert callable(ek.view) and ek.view.view.__name__ == "view"
    assert ek.view.write_report_views and scene_module.FORMAT == "elastokin-view/1"


def test_write_atomic_replaces_and_refuses_a_missing_folder(tmp_path):
    p = tmp_path / "a.html"
    write_atomic(p, "one")
    write_atomic(p, "two")
    assert p.read_text() == "two" and len(list(tmp_path.iterdir())) == 1
    with pytest.raises(ek.ConfigError, match="does not exist"):
        write_atomic(tmp_path / "missing" / "a.html", "x")


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({}, "exactly one of pose, trajectory or workspace"),
        ({"pose": X6, "workspace": "ws.csv"}, "exactly one"),
        ({"pose": X6, "magnify": 0}, "magnify must be a positive"),
        ({"pose": [1, 2, 3]}, "pose must be 6 finite numbers"),
        ({"pose": X6, "model": "linear"}, "no deformed leg centrelines"),
    ],
)
def test_view_refuses_bad_requests(platform, kwargs, match):
    with pytest.raises(ek.ConfigError, match=match):
        ek.view(platform, **kwargs)


# -- trajectory and workspace files as the CLI writes them ------------------------------------
def test_trajectory_csv_from_the_cli_is_read_as_written(platform, model, tmp_path, capsys):
    track = tmp_path / "line.csv"
    assert main(["trajectory", "line", "--to", "2", "0", "0", "0", "0", "0", "--rate", "20", "-o", str(track)]) == 0
    table = ek.read_trajectory_csv(track)
    sc = scene_of(ek.view(platform, trajectory=track, model=model, max_frames=4))
    st = sc["states"]
    assert sc["mode"] == "trajectory" and sc["samples"] == len(table.times)
    assert len(st["t"]) == 4 and st["sample"][0] == 0 and st["sample"][-1] == len(table.times) - 1
    np.testing.assert_allclose(st["t"], table.times[st["sample"]], atol=1e-9)
    np.testing.assert_allclose(st["pose"], table.poses[st["sample"]], atol=1e-9)
    # The file was written with the same model: its setpoints are the view's (1 nm).
    np.testing.assert_allclose(st["actuators_file"], st["actuators"], atol=1e-6)
    assert not any("differ" in n for n in sc["notes"])
    np.testing.assert_allclose(sc["path"][-1], table.poses[-1, :3] + platform.home_position, atol=1e-4)


def test_trajectory_scene_notes_setpoints_from_another_model(platform, model):
    t = np.array([0.0, 0.1])
    q = np.array([[0, 0, 0, 0, 0, 0], [6.0, 0, 0, 0, 0, 0]])
    s_linear = ek.LinearModel(platform).inverse(q)
    sc = trajectory_scene(platform, t, q, s_linear, model=model)
    assert any("differ from the nonlinear model's" in n for n in sc["notes"])


@pytest.fixture(scope="module")
def ws_csv(tmp_path_factory):
    path = tmp_path_factory.mktemp("ws") / "ws.csv"
    assert (
        main(["workspace", "slice", "--grid", "x", "-14", "14", "8", "--grid", "y", "-14", "14", "8", "-o", str(path)])
        == 0
    )
    return path


def test_workspace_csv_from_the_cli_is_read_as_written(platform, model, ws_csv):
    poses, reach, lim = read_workspace_csv(ws_csv)
    assert poses.shape == (64, 6) and len(lim) == 64
    assert set(lim) <= {"", "stroke", "stress", "solvable"} and reach.any() and not reach.all()
    assert all((r and v == "") or (not r and v) for r, v in zip(reach, lim))
    sc = scene_of(ek.view(platform, workspace=ws_csv, model=model))
    W = sc["workspace"]
    assert W["axes"] == ["x", "y"] and len(W["points"]) == 64
    np.testing.assert_allclose(W["points"], poses[:, :3] + platform.home_position, atol=1e-4)
    assert W["counts"]["reachable"] == int(reach.sum())
    assert [W["categories"][k] for k in W["limiting"]] == [v or "reachable" for v in lim]
    # The camera frames the slice: aimed at its centre, every point inside the field of view.
    points = np.array(W["points"])
    np.testing.assert_allclose(sc["camera"]["target"], (points.min(axis=0) + points.max(axis=0)) / 2)
    assert in_view(sc["camera"], points).all()


def in_view(camera, points, aspect=1.6) -> np.ndarray:
    """Whether points (mm) lie inside the camera's pyramid of vision (vertical field of view, aspect)."""
    eye, target = np.array(camera["position"]), np.array(camera["target"])
    back = (eye - target) / np.linalg.norm(eye - target)
    right = np.cross(camera["up"], back)
    right /= np.linalg.norm(right)
    v = (np.asarray(points) - eye) @ np.stack([right, np.cross(back, right), back]).T
    t = np.tan(np.radians(camera["fov_deg"]) / 2)
    return (-v[:, 2] > 0) & (np.abs(v[:, 1]) < t * -v[:, 2]) & (np.abs(v[:, 0]) < aspect * t * -v[:, 2])


def test_x6_camera_is_data_and_sees_the_whole_platform(platform, x6):
    cam = x6["camera"]
    assert cam["fov_deg"] == 35.0 and cam["up"] == [0.0, 0.0, 1.0]
    rails = np.concatenate([platform.base_joints + platform.strokes[:, k, None] * platform.directions for k in (0, 1)])
    T = np.array(x6["states"]["T_base_platform"][0])
    joints = T[9:] + platform.platform_joints @ T[:9].reshape(3, 3).T
    assert in_view(cam, np.concatenate([rails, joints, np.array(x6["states"]["legs"][0]).reshape(-1, 3)])).all()
    # The page's landscape window (1.6) and a square one both hold it; a field of view 3x narrower does not.
    assert in_view(cam, rails, aspect=1.0).all() and not in_view({**cam, "fov_deg": 35.0 / 3}, rails).all()


# -- CLI ---------------------------------------------------------------------------------------
def test_cli_view_pose_writes_the_page(tmp_path, capsys):
    out = tmp_path / "x6.html"
    assert main(["view", "--pose", "6", "0", "0", "0", "0", "0", "--magnify", "5", "--output", str(out)]) == 0
    assert "wrote" in capsys.readouterr().out
    assert scene_of(out.read_text(encoding="utf-8"))["magnify"] == 5.0


@pytest.mark.parametrize(
    "argv, code, match",
    [
        (["--pose", "6", "0", "0", "0", "0", "0", "--magnify", "-1"], 2, "magnify must be a positive"),
        (["--trajectory", "missing.csv"], 2, "does not exist"),
        (["--pose", "0", "0", "60", "0", "0", "0"], 3, "cannot be assembled"),
    ],
)
def test_cli_view_errors_are_one_sentence_with_exit_codes(tmp_path, capsys, argv, code, match):
    assert main(["view", *argv, "-o", str(tmp_path / "v.html")]) == code
    err = capsys.readouterr().err
    assert match in err and "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "v.html").exists()


def test_cli_view_refuses_a_rotation_slice(tmp_path, capsys):
    ws = tmp_path / "rot.csv"
    assert (
        main(["workspace", "slice", "--grid", "rx", "-1", "1", "3", "--grid", "ry", "-1", "1", "3", "-o", str(ws)]) == 0
    )
    assert main(["view", "--workspace", str(ws), "-o", str(tmp_path / "v.html")]) == 2
    assert "translations" in capsys.readouterr().err


@pytest.mark.slow
def test_report_views_x6_and_circle(platform, model, tmp_path):
    from elastokin.view import write_report_views

    paths = write_report_views(tmp_path / "views", platform, model=model)
    assert set(paths) == {"pose_x6", "circle"}
    x6 = scene_of(paths["pose_x6"].read_text(encoding="utf-8"))
    assert x6["mode"] == "pose" and x6["states"]["pose"][0] == X6
    circle = scene_of(paths["circle"].read_text(encoding="utf-8"))
    P = np.array(circle["path"]) - platform.home_position
    # On the 6 mm circle; 1e-4 mm: the JSON rounds each coordinate to 1e-4 mm (radius error <= 7e-5).
    np.testing.assert_allclose(np.hypot(P[:, 0], P[:, 1]).max(), 6.0, atol=1e-4)
    assert circle["mode"] == "trajectory" and len(circle["states"]["t"]) == 60
