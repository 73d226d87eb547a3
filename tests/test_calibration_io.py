"""Measurements files: round trip, and a clear error (exit 2) for every malformed input."""

import math

import numpy as np
import pytest

import elastokin as ek
from elastokin.cli import main

HEADER = "s1,s2,s3,s4,s5,s6,x,y,z,rx,ry,rz"
GOOD_ROW = "1,0.5,-0.5,0.25,0,-1,0.1,0.2,,0.01,,"


def _write(tmp_path, text, name="m.csv"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_round_trip_keeps_unmeasured_cells(tmp_path, rng):
    s = rng.uniform(-3, 3, (5, 6))
    q = rng.uniform(-1, 1, (5, 6))
    q[0, 2] = q[1, 3:] = q[2, :] = np.nan  # row 3 measures nothing: not allowed, fill it
    q[2, 0] = 0.5
    data = ek.Measurements(s, q)
    data.to_csv(tmp_path / "m.csv")
    again = ek.read_measurements(tmp_path / "m.csv")
    # %.12g: relative 5e-13 of values ≤ 3 mm
    np.testing.assert_allclose(again.actuators, s, rtol=0, atol=1e-11)
    np.testing.assert_array_equal(again.measured, data.measured)
    np.testing.assert_allclose(again.poses[data.measured], q[data.measured], rtol=0, atol=1e-11)
    assert again.count == data.count == 30 - 1 - 3 - 5


def test_subset_of_columns_in_any_order(tmp_path):
    path = _write(tmp_path, "# interferometer along x\nx,s6,s5,s4,s3,s2,s1\n0.5,6,5,4,3,2,1\n")
    data = ek.read_measurements(path)
    assert data.components == ("x",)
    np.testing.assert_array_equal(data.actuators, [[1, 2, 3, 4, 5, 6]])
    assert data.poses[0, 0] == 0.5 and np.isnan(data.poses[0, 1:]).all()
    assert data.subset("xyz").components == ("x",)


@pytest.mark.parametrize(
    "text, message",
    [
        ("s1,s2,s3,s4,s5,x\n1,2,3,4,5,6\n", "missing column(s) s6"),
        ("s1,s2,s3,s4,s5,s6,x,q\n1,2,3,4,5,6,7,8\n", "unknown column(s) q"),
        ("s1,s2,s3,s4,s5,s6,x,x\n1,2,3,4,5,6,7,8\n", "repeated column(s) x"),
        ("s1,s2,s3,s4,s5,s6\n1,2,3,4,5,6\n", "no pose column"),
        (f"{HEADER}\n{GOOD_ROW}\n1,2,3\n", "line 3: 3 cells for 12 columns"),
        (f"{HEADER}\n{GOOD_ROW}\n1,2,,4,5,6,0.1,,,,,\n", "line 3: actuator s3 is empty or NaN"),
        (f"{HEADER}\n1,2,nan,4,5,6,0.1,,,,,\n", "actuator s3 is empty or NaN"),
        (f"{HEADER}\n1,2,3,4,5,6,abc,,,,,\n", "column x holds 'abc', not a number"),
        (f"{HEADER}\n1,2,3,4,5,6,,,,,,\n", "data row 1 measures no pose component"),
        (f"{HEADER}\n", "has a header but no rows"),
        ("", "is empty"),
    ],
)
def test_malformed_files_are_errors(tmp_path, text, message):
    with pytest.raises(ek.ConfigError, match=message.replace("(", r"\(").replace(")", r"\)")):
        ek.read_measurements(_write(tmp_path, text))


def test_api_checks_shapes_and_values():
    with pytest.raises(ek.ConfigError, match="shape"):
        ek.Measurements(np.zeros((3, 5)), np.zeros((3, 5)))
    with pytest.raises(ek.ConfigError, match="NaN or infinite actuator"):
        ek.Measurements([[math.nan] + [0] * 5], [[0.0] * 6])


def test_cli_exit_2_for_malformed_and_beyond_stroke(tmp_path, capsys):
    bad = _write(tmp_path, f"{HEADER}\n1,2,3\n")
    out = tmp_path / "cal.toml"
    assert main(["calibrate", "--measurements", str(bad), "--output", str(out)]) == 2
    assert "3 cells for 12 columns" in capsys.readouterr().err
    far = _write(tmp_path, f"{HEADER}\n{GOOD_ROW}\n0,0,12.5,0,0,0,0.1,,,,,\n", "far.csv")
    assert main(["calibrate", "--measurements", str(far), "--output", str(out)]) == 2
    err = capsys.readouterr().err
    assert "row 2: s3 = 12.5 mm is beyond the stroke [-12, 12] mm" in err and "Traceback" not in err
    assert not out.exists()


def test_cli_exit_2_when_data_cannot_identify_the_parameters(tmp_path, capsys):
    rows = "\n".join(f"{k * 0.1},0,0,0,0,0,{k * 0.01},,,,," for k in range(1, 11))
    path = _write(tmp_path, f"{HEADER}\n{rows}\n")
    out = tmp_path / "cal.toml"
    assert main(["calibrate", "--measurements", str(path), "--output", str(out)]) == 2
    err = capsys.readouterr().err
    # 54 geometry parameters, 6 structurally unidentifiable: 48 needed, 10 given
    assert "10 measured components cannot identify the 48 independent geometry parameters" in err
    assert "at least 38 more components" in err
    assert not out.exists()
