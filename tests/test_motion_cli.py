"""``elastokin trajectory|check|workspace``: files, headers, exit codes, messages."""

import json

import numpy as np
import pytest

import elastokin as ek
from elastokin.cli import main


def run(argv, capsys):
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


def test_trajectory_circle_csv(tmp_path, capsys, platform):
    out = tmp_path / "track.csv"
    code, stdout, err = run(
        [
            "trajectory",
            "circle",
            "--radius",
            "6",
            "--plane",
            "xy",
            "--rate",
            "1000",
            "--model",
            "linear",
            "-o",
            str(out),
        ],
        capsys,
    )
    assert code == 0 and err == ""
    assert out.read_text().splitlines()[0] == "t,x,y,z,rx,ry,rz,s1,s2,s3,s4,s5,s6"
    tab = ek.read_trajectory_csv(out)
    np.testing.assert_array_equal(tab.times, np.arange(len(tab.times)) / 1000)
    assert np.abs(np.hypot(tab.poses[:, 0], tab.poses[:, 1]) - 6.0).max() < 1e-9
    np.testing.assert_allclose(tab.actuators, ek.LinearModel(platform).inverse(tab.poses), atol=1e-12)
    assert "samples" in stdout


@pytest.mark.parametrize(
    "argv",
    [
        ["line", "--to", "2", "1", "0", "0.5", "0", "0"],
        ["spiral", "--pitch", "0.5", "--turns", "2", "--speed", "path"],
        ["raster", "--width", "2", "--height", "1", "--spacing", "0.5", "--plane", "xz"],
        [
            "waypoints",
            "--pose",
            "0",
            "0",
            "0",
            "0",
            "0",
            "0",
            "--pose",
            "1",
            "0",
            "0",
            "0",
            "0",
            "0",
            "--pose",
            "1",
            "1",
            "0",
            "0",
            "0",
            "0",
        ],
        ["circle", "--radius", "1", "--plane", "rxry", "--pivot", "0", "0", "20", "--zero-at-home"],
    ],
)
def test_trajectory_shapes(tmp_path, capsys, argv):
    out, png = tmp_path / "t.csv", tmp_path / "t.png"
    code, _, err = run(["trajectory", *argv, "--model", "rigid", "-o", str(out), "--plot", str(png)], capsys)
    assert code == 0, err
    assert len(ek.read_trajectory_csv(out).times) > 10 and png.stat().st_size > 1000


def test_trajectory_refused_exit_3_and_nothing_written(tmp_path, capsys):
    out = tmp_path / "bad.csv"
    code, _, err = run(
        ["trajectory", "line", "--to", "14", "0", "0", "0", "0", "0", "--model", "linear", "-o", str(out)], capsys
    )
    assert code == 3 and "first violating sample #" in err and "stroke" in err
    assert not out.exists()


def test_check_exit_codes(capsys):
    code, out, err = run(["check", "--pose", "6", "0", "0", "0", "0", "0", "--model", "linear"], capsys)
    assert code == 0 and err == "" and "stroke margin [mm]" in out and "stress margin [MPa]" in out
    code, out, err = run(
        ["check", "--pose", "6", "0", "0", "0", "0", "0", "--pose", "13", "0", "0", "0", "0", "0", "--model", "linear"],
        capsys,
    )
    assert code == 3 and "sample #1: stroke: slider" in err and "margin" in err and "VIOLATED" in out
    code, _, err = run(
        ["check", "--pose", "0", "0", "0", "0", "0", "0", "--model", "linear", "--safety-factor", "0"], capsys
    )
    assert code == 2 and "safety_factor" in err


def test_check_json_and_timed_csv(tmp_path, capsys):
    src = tmp_path / "p.csv"
    src.write_text("t,x,y,z,rx,ry,rz\n0,0,0,0,0,0,0\n0.001,0.01,0,0,0,0,0\n")
    code, out, err = run(
        ["check", "--poses", str(src), "--actuator-velocity", "5", "--model", "linear", "--json"], capsys
    )
    data = json.loads(out)
    assert code == 3 and not data["passed"] and data["violations"][0]["constraint"] == "actuator_velocity"
    code, _, err = run(["check", "--poses", str(src), "--actuator-velocity", "50", "--model", "linear"], capsys)
    assert code == 0, err


def test_workspace_commands(tmp_path, capsys):
    png, csv = tmp_path / "ws.png", tmp_path / "ws.csv"
    code, out, _ = run(
        [
            "workspace",
            "slice",
            "--grid",
            "x",
            "-15",
            "15",
            "31",
            "--grid",
            "y",
            "-15",
            "15",
            "31",
            "--model",
            "linear",
            "--plot",
            str(png),
            "-o",
            str(csv),
        ],
        capsys,
    )
    assert code == 0 and "reachable" in out and png.exists()
    assert csv.read_text().splitlines()[0] == "x,y,z,rx,ry,rz,stroke_margin,stress_margin,reachable,limiting"
    code, out, _ = run(["workspace", "travel", "--axis", "x", "--axis=-y", "--model", "linear", "--json"], capsys)
    data = json.loads(out)
    # the built-in flexures' yield strength (1000 MPa, safety factor 1.5) binds before the stroke
    assert code == 0 and [r["limiting"] for r in data["results"]] == ["stress", "stress"]
    code, _, err = run(["workspace", "slice", "--grid", "q", "0", "1", "3", "--grid", "y", "0", "1", "3"], capsys)
    assert code == 2 and "not one of" in err
