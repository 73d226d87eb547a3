"""The command line: JSON keys, CSV batches, tables with units, exit codes and messages."""

import json
import subprocess
import sys

import numpy as np
import pytest

import elastokin as ek
from elastokin.cli import main


def run(argv, capsys):
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


def test_ik_json(capsys, platform):
    code, out, err = run(["ik", "--pose", "6", "0", "0", "0", "0", "0", "--json"], capsys)
    assert code == 0 and err == ""
    data = json.loads(out)
    assert data["model"] == "linear" and data["platform"] == "hou-6pss"
    assert data["pose"] == [6, 0, 0, 0, 0, 0]
    np.testing.assert_allclose(data["actuators"], ek.LinearModel(platform).inverse([6, 0, 0, 0, 0, 0]), rtol=1e-15)


def test_fk_json_inverts_ik(capsys, platform):
    s = ek.RigidModel(platform).inverse([1, 2, 3, 1, 2, 3])
    code, out, _ = run(["fk", "--actuators", *(repr(float(v)) for v in s), "--model", "rigid", "--json"], capsys)
    assert code == 0
    np.testing.assert_allclose(json.loads(out)["pose"], [1, 2, 3, 1, 2, 3], atol=1e-9)


def test_human_output_names_units(capsys):
    code, out, _ = run(["ik", "--pose", "0", "0", "1", "0", "0", "0", "--model", "rigid"], capsys)
    assert code == 0
    assert "x [mm]" in out and "rx [deg]" in out and "s1 [mm]" in out


def test_actuator_compliance_flag(capsys, platform):
    code, out, _ = run(["ik", "--pose", "6", "0", "0", "0", "0", "0", "--actuator-compliance", "inf", "--json"], capsys)
    assert code == 0
    assert json.loads(out)["actuators"][0] == pytest.approx(6.0, abs=1e-12)
    code, _, err = run(
        ["ik", "--pose", "6", "0", "0", "0", "0", "0", "--model", "rigid", "--actuator-compliance", "1"], capsys
    )
    assert code == 2 and "does not apply to --model rigid" in err


def test_csv_batch_round_trip(tmp_path, capsys, platform):
    poses = np.array([[1, 0, 0, 0, 0, 0], [0, 2, 0, 0.5, 0, 0], [0, 0, -3, 0, 0, 1.5]], float)
    src = tmp_path / "poses.csv"
    src.write_text("x,y,z,rx,ry,rz\n" + "\n".join(",".join(map(str, p)) for p in poses) + "\n")
    out = tmp_path / "out.csv"
    code, _, _ = run(["ik", "--poses", str(src), "--model", "rigid", "--output", str(out)], capsys)
    assert code == 0
    header = out.read_text().splitlines()[0]
    assert header == "x,y,z,rx,ry,rz,s1,s2,s3,s4,s5,s6,status"
    table = np.genfromtxt(out, delimiter=",", skip_header=1, usecols=range(12))
    np.testing.assert_allclose(table[:, :6], poses)
    np.testing.assert_allclose(table[:, 6:], ek.RigidModel(platform).inverse(poses), atol=1e-9)
    # and back through fk
    acts = tmp_path / "acts.csv"
    acts.write_text("s1,s2,s3,s4,s5,s6\n" + "\n".join(",".join(f"{v:.15g}" for v in r) for r in table[:, 6:]) + "\n")
    code, out_json, _ = run(["fk", "--inputs", str(acts), "--model", "rigid", "--json"], capsys)
    assert code == 0
    got = np.array([r["pose"] for r in json.loads(out_json)["results"]])
    np.testing.assert_allclose(got, poses, atol=1e-8)


def test_malformed_csv_exit_two(tmp_path, capsys):
    src = tmp_path / "bad.csv"
    src.write_text("x,y,z\n1,2,3\n")
    code, _, err = run(["ik", "--poses", str(src)], capsys)
    assert code == 2 and "lacks column(s) rx, ry, rz" in err


def test_stroke_limit_exit_three(capsys):
    code, _, err = run(["ik", "--pose", "13", "0", "0", "0", "0", "0"], capsys)
    assert code == 3
    assert "slider 1" in err and "stroke limit 12 mm" in err and err.count("\n") == 1


def test_unreachable_exit_three(capsys):
    code, _, err = run(["ik", "--pose", "0", "0", "40", "0", "0", "0", "--model", "rigid", "--no-check-limits"], capsys)
    assert code == 3 and "too short" in err


def test_not_converged_exit_one(capsys):
    code, _, err = run(
        ["fk", "--actuators", "40", "-40", "40", "-40", "40", "-40", "--model", "rigid", "--no-check-limits"], capsys
    )
    assert code == 1 and err.startswith("elastokin: error:")


def test_bad_arguments_exit_two(capsys):
    with pytest.raises(SystemExit) as info:
        main(["ik", "--pose", "1", "2"])
    assert info.value.code == 2


def test_stiffness_json(capsys, platform):
    code, out, _ = run(["stiffness", "--json"], capsys)
    assert code == 0
    data = json.loads(out)
    np.testing.assert_allclose(data["stiffness"], ek.LinearModel(platform).stiffness().platform)
    assert len(data["leg_axial_N_per_mm"]) == 6


def test_table2_command(capsys):
    code, out, _ = run(["table2"], capsys)
    assert code == 0 and "Table II" in out and "µm" in out


def test_help_states_conventions():
    out = subprocess.run([sys.executable, "-m", "elastokin.cli", "--help"], capture_output=True, text=True).stdout
    assert "Rz·Ry·Rx" in out and "degrees" in out and "mm" in out
    out = subprocess.run([sys.executable, "-m", "elastokin.cli", "ik", "--help"], capture_output=True, text=True).stdout
    assert "deg" in out and "mm" in out


def test_console_script_is_installed():
    import shutil

    exe = shutil.which("elastokin") or str(__import__("pathlib").Path(sys.executable).with_name("elastokin"))
    proc = subprocess.run([exe, "ik", "--pose", "0", "0", "0", "0", "0", "0", "--json"], capture_output=True, text=True)
    assert proc.returncode == 0 and json.loads(proc.stdout)["actuators"] == [0.0] * 6
