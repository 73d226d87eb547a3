"""Resource guards (issue 18 item 1): every size a user controls is refused over its ceiling
before anything is allocated, with exit code 2 and one sentence naming the limit and the override.

References: the pre-sampling counts are checked against the counts the code really produces
(trajectory samples, mesh elements), the geometric bound against its closed form.
"""

import json
import socket
import subprocess
import sys
import time

import numpy as np
import pytest

import elastokin as ek
from elastokin.cli import main
from elastokin.cli._common import read_csv
from elastokin.errors import ConfigError
from elastokin.fea.mesh import MeshSpec, build_mesh, element_count
from elastokin.motion import MotionLimits, circle, raster, spiral, time_parametrize
from elastokin.resources import (
    MAX_INPUT_BYTES_PER_ROW,
    MAX_ROTATION,
    ResourceLimitError,
    check_plausible,
    pose_bound,
    require_within,
)


def _run(argv, capsys):
    code = main(argv)
    err = capsys.readouterr().err
    return code, err


def _one_sentence(err):
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, err
    assert "Traceback" not in err
    return lines[0]


# -- the three commands of the issue ----------------------------------------------------------
ISSUE_COMMANDS = [
    (["trajectory", "circle", "--radius", "6", "--rate", "1e9"], "--max-samples"),
    (["trajectory", "circle", "--radius", "1e9"], "beyond any pose"),
    (["workspace", "slice", "--grid", "x", "-15", "15", "100000", "--grid", "y", "-15", "15", "100000"], "--max-cells"),
]


@pytest.mark.parametrize("argv, names", ISSUE_COMMANDS)
def test_issue_commands_refuse_with_exit_2_and_write_nothing(argv, names, tmp_path, capsys):
    out = tmp_path / "t.csv"
    extra = ["-o", str(out)]
    code, err = _run(argv + extra, capsys)
    line = _one_sentence(err)
    assert code == 2 and names in line
    assert not out.exists() and list(tmp_path.iterdir()) == []


def test_issue_commands_as_processes(tmp_path):
    """The real ``elastokin`` process: exit 2, one line on stderr, no traceback, no file.

    Wall time is reported by ``bench/run.py`` (row ``guards: refusal``), not asserted here."""
    for argv, names in ISSUE_COMMANDS:
        proc = subprocess.run(
            [sys.executable, "-m", "elastokin", *argv, "-o", str(tmp_path / "t.csv")],
            capture_output=True,
            text=True,
            timeout=120,
        )
        assert proc.returncode == 2, proc.stderr
        assert names in _one_sentence(proc.stderr)
    assert list(tmp_path.iterdir()) == []


#: One command per CLI guard (the issue's three first); ``{tmp}`` is a scratch folder holding
#: ``p.csv``, a 20-row pose file.
EVERY_GUARD = [argv for argv, _ in ISSUE_COMMANDS] + [
    ["trajectory", "raster", "--width", "1", "--height", "1e6", "--spacing", "1e-6"],
    ["trajectory", "waypoints", "--file", "{tmp}/p.csv", "--max-rows", "10"],
    ["ik", "--poses", "{tmp}/p.csv", "--model", "nonlinear", "--max-rows", "10"],
    ["check", "--poses", "{tmp}/p.csv", "--max-rows", "10"],
    ["sweep", "tolerance", "--samples", "1000000000", "--output", "{tmp}/s.parquet"],
    ["sweep", "tolerance", "--samples", "10", "--workers", "1000", "--output", "{tmp}/s.parquet"],
    ["sweep", "design", "--grid", "rod_length", "90", "110", "1000", "--grid", "leg_elevation", "30", "60", "1000"]
    + ["--output", "{tmp}/s.parquet"],
    ["calibrate", "plan", "--count", "1000000000", "--output", "{tmp}/plan.csv"],
]


#: Imports of ≈ 0.4–0.5 s each that a refusal must not pay for (of the 1 s the issue allows it).
HEAVY_MODULES = ("numba", "scipy.optimize", "scipy.spatial")


def test_no_refusal_imports_the_model_kernels(tmp_path):
    """A refusal is decided before any model is built: the process never imports numba (the
    models' kernels), SciPy's optimiser or its rotations (the whole process's wall time is a
    ``make bench`` row, "resource guards").  Nor does ``import elastokin``."""
    _pose_file(tmp_path / "p.csv", 20)
    script = (
        "import sys, json\n"
        f"heavy = {HEAVY_MODULES!r}\n"
        "import elastokin\n"
        "after_import = [m for m in heavy if m in sys.modules]\n"
        "from elastokin.cli import main\n"
        "codes = [main(argv) for argv in json.loads(sys.argv[1])]\n"
        "print(json.dumps([after_import, [m for m in heavy if m in sys.modules], codes]))\n"
    )
    argvs = [[a.replace("{tmp}", str(tmp_path)) for a in argv] for argv in EVERY_GUARD]
    proc = subprocess.run(
        [sys.executable, "-c", script, json.dumps(argvs)], capture_output=True, text=True, timeout=120
    )
    assert proc.returncode == 0, proc.stderr
    after_import, after_refusals, codes = json.loads(proc.stdout)
    assert codes == [2] * len(EVERY_GUARD), proc.stderr
    assert len(proc.stderr.strip().splitlines()) == len(EVERY_GUARD)  # one sentence each
    assert after_import == [] and after_refusals == []
    assert sorted(p.name for p in tmp_path.iterdir()) == ["p.csv"]


def test_guards_before_the_model_still_check_the_platform_first():
    """plan and workspace build their model after their guards, but a platform of the wrong type
    is still a ConfigError naming the fix (not an AttributeError from a guard)."""
    with pytest.raises(ConfigError, match="expected a Platform"):
        ek.plan(circle(radius=1.0), "hou-6pss")
    with pytest.raises(ConfigError, match="expected a Platform"):
        ek.workspace("hou-6pss", axes=("x", "y"), ranges=((-1, 1), (-1, 1)), shape=(3, 3))


def test_models_load_on_first_use():
    """``MODELS`` lists the built-in models by name without importing them; a lookup imports one."""
    script = (
        "import sys\n"
        "from elastokin.models import MODELS\n"
        "assert sorted(MODELS) == ['linear', 'nonlinear', 'rigid'] and 'linear' in MODELS and 'spline' not in MODELS\n"
        "assert 'elastokin.models.linear' not in sys.modules and 'numba' not in sys.modules\n"
        "import elastokin as ek\n"
        "assert ek.MODELS['linear'] is ek.LinearModel is ek.models.LinearModel\n"
        "assert 'elastokin.models.linear' in sys.modules and 'elastokin.models.nonlinear' not in sys.modules\n"
        "assert ek.MODELS['nonlinear'].name == 'nonlinear' and dict(ek.MODELS)['rigid'] is ek.RigidModel\n"
    )
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr


def test_refusal_names_ceiling_estimate_and_override(capsys):
    code, err = _run(["trajectory", "circle", "--radius", "6", "--rate", "1e9", "--model", "linear"], capsys)
    line = _one_sentence(err)
    assert code == 2
    for part in ("trajectory samples", "ceiling of 1,000,000", "of memory", "--max-samples N", "max_samples=N"):
        assert part in line


# -- trajectories -----------------------------------------------------------------------------
def test_sample_estimate_is_the_sample_count():
    """The count checked before sampling is the count produced: N passes, N - 1 is refused."""
    path = circle(2.0, sweep=90.0)
    limits = MotionLimits(velocity=(20.0,) * 6, acceleration=(200.0,) * 6)
    n = len(time_parametrize(path, limits, rate=500.0, max_samples=0).times)
    assert n > 100
    assert len(time_parametrize(path, limits, rate=500.0, max_samples=n).times) == n
    with pytest.raises(ResourceLimitError) as info:
        time_parametrize(path, limits, rate=500.0, max_samples=n - 1)
    assert info.value.requested == n and info.value.limit == n - 1
    assert isinstance(info.value, ConfigError) and info.value.exit_code == 2


def test_override_lets_a_large_request_through(capsys, tmp_path):
    argv = ["trajectory", "line", "--to", "1", "0", "0", "0", "0", "0", "--model", "rigid", "--rate", "20000"]
    code, err = _run(argv + ["--max-samples", "1000"], capsys)
    assert code == 2 and "--max-samples" in _one_sentence(err)
    out = tmp_path / "line.csv"
    assert main(argv + ["--max-samples", "0", "-o", str(out)]) == 0
    assert len(out.read_text().splitlines()) - 1 > 1000


def test_arc_of_many_turns_does_not_build_a_huge_grid():
    """An arc's derivative bounds repeat every turn: 1e9 degrees of sweep costs one turn's grid."""
    path = circle(1.0, sweep=1e9)
    with pytest.raises(ResourceLimitError, match="trajectory samples"):
        time_parametrize(path, MotionLimits(), rate=1000.0)


def test_segments_are_counted_before_they_are_timed():
    from elastokin.motion import waypoints

    pts = np.zeros((2001, 6))
    pts[:, 0] = np.arange(2001) * 1e-3
    path = waypoints(pts)  # 2000 lines: at least 2001 samples
    with pytest.raises(ResourceLimitError, match="at least one a segment, 2000 segments"):
        time_parametrize(path, MotionLimits(), max_samples=2000)


def test_spiral_turns_and_raster_lines_are_bounded():
    with pytest.raises(ResourceLimitError, match="path evaluation points"):
        time_parametrize(spiral(1e-6, 1e6), MotionLimits())
    n = len(time_parametrize(spiral(0.1, 3.0), MotionLimits(velocity=(50.0,) * 6), max_samples=0).times)
    assert n < 3 * 2048  # a spiral whose grid (6145 points) exceeds its samples is not refused
    assert len(time_parametrize(spiral(0.1, 3.0), MotionLimits(velocity=(50.0,) * 6), max_samples=n).times) == n
    with pytest.raises(ResourceLimitError, match="raster segments"):
        raster(1.0, 10.0, 1e-9)


def test_pose_bound_closed_form(platform):
    """|Δp| ≤ 1.1 (2 L + max|stroke| + 2 r), the smallest over legs; rotations MAX_ROTATION."""
    L = platform.leg_lengths
    r = np.linalg.norm(platform.platform_joints, axis=1)
    stroke = np.abs(platform.strokes).max(axis=1)
    expected = 1.1 * np.min(2 * L + stroke + 2 * r)
    bound = pose_bound(platform)
    assert bound[:3] == pytest.approx([expected] * 3, rel=1e-12)
    assert np.all(bound[3:] == MAX_ROTATION)
    # every reachable pose lies inside: the workspace edge along x is far below the bound
    travel = ek.max_travel(platform, np.zeros(6), np.eye(6)[:3], model="linear", max_distance=60.0)
    assert np.all(travel.distance < bound[:3])


def test_plausibility_is_checked_before_sampling(platform):
    b = pose_bound(platform)[0]
    check_plausible(platform, [-0.99 * b] + [0] * 5, [0.99 * b] + [0] * 5, "the box")
    with pytest.raises(ResourceLimitError, match="beyond any pose"):
        check_plausible(platform, [0] * 6, [1.01 * b] + [0] * 5, "the box")
    # a work frame 500 mm away shifts user coordinates by as much: allowed with the slack
    check_plausible(platform, [0] * 6, [b + 400] + [0] * 5, "the box", slack=500.0)
    t0 = time.perf_counter()
    with pytest.raises(ResourceLimitError, match="the circle reaches x = 1e\\+09 mm"):
        ek.plan(circle(1e9), platform, model="rigid")
    assert time.perf_counter() - t0 < 60  # generous: the point is that nothing was sampled (9 TiB)


def test_ceiling_type_errors():
    with pytest.raises(ConfigError, match="non-negative integer"):
        require_within("things", 5, -1, keyword="k", flag=None)
    with pytest.raises(ConfigError, match="non-negative integer"):
        require_within("things", 5, 2.5, keyword="k", flag=None)
    require_within("things", 1e300, None, keyword="k", flag=None)
    require_within("things", 1e300, 0, keyword="k", flag=None)


def test_cli_ceiling_flag_rejects_garbage(capsys):
    with pytest.raises(SystemExit) as info:
        main(["trajectory", "circle", "--radius", "1", "--max-samples", "-3"])
    assert info.value.code == 2
    assert "non-negative integer" in capsys.readouterr().err


# -- workspace and sweeps -----------------------------------------------------------------------
def test_workspace_cells_exact_boundary(platform):
    ws = ek.workspace(platform, shape=(10, 10), model="rigid", max_cells=100)
    assert ws.poses.shape == (10, 10, 6)
    with pytest.raises(ResourceLimitError, match="10 × 10"):
        ek.workspace(platform, shape=(10, 10), model="rigid", max_cells=99)


def test_sweep_design_grid_refused_before_it_is_made(tmp_path, capsys):
    argv = ["sweep", "design", "--grid", "rod_length", "90", "110", "1000000", "--grid", "flexure_length"]
    argv += ["2", "4", "1000000", "--output", str(tmp_path / "d.parquet"), "--cluster", "none"]
    code, err = _run(argv, capsys)
    assert code == 2 and "designs" in _one_sentence(err) and "--max-cells" in err
    assert list(tmp_path.iterdir()) == []


def test_sweep_tolerance_evaluations_refused(tmp_path, capsys):
    argv = ["sweep", "tolerance", "--samples", "1000000000", "--cluster", "none", "--output", str(tmp_path / "t.pq")]
    code, err = _run(argv, capsys)
    assert code == 2 and "sweep evaluations" in _one_sentence(err) and "1.3e+10" in err
    assert list(tmp_path.iterdir()) == []


def test_design_api_guard(platform):
    from elastokin.sweep import design

    grid = {"rod_length": np.linspace(90, 110, 300), "flexure_length": np.linspace(2, 4, 300)}
    with pytest.raises(ResourceLimitError, match="300 rod_length × 300 flexure_length"):
        design(platform, grid, np.zeros((1, 6)), cluster=None, max_cells=1000)


# -- input files ----------------------------------------------------------------------------------
def _pose_file(path, n):
    path.write_text("x,y,z,rx,ry,rz\n" + "".join(f"{0.01 * k},0,0,0,0,0\n" for k in range(n)))
    return path


def test_input_rows_exact_boundary(tmp_path):
    f = _pose_file(tmp_path / "p.csv", 11)
    assert read_csv(f, ek.conventions.POSE_AXES, max_rows=11).shape == (11, 6)
    with pytest.raises(ResourceLimitError, match="data rows"):
        read_csv(f, ek.conventions.POSE_AXES, max_rows=10)


def test_input_file_refused_by_size_before_reading(tmp_path):
    f = tmp_path / "big.csv"
    f.write_text("x,y,z,rx,ry,rz\n#" + "a" * (3 * MAX_INPUT_BYTES_PER_ROW) + "\n0,0,0,0,0,0\n")
    with pytest.raises(ResourceLimitError, match="bytes of input"):
        read_csv(f, ek.conventions.POSE_AXES, max_rows=2)


def test_every_reader_has_the_row_guard(tmp_path, capsys):
    from elastokin.motion import read_trajectory_csv
    from elastokin.view import read_workspace_csv

    m = tmp_path / "m.csv"
    m.write_text("s1,s2,s3,s4,s5,s6,x\n" + "0,0,0,0,0,0,0\n" * 5)
    with pytest.raises(ResourceLimitError):
        ek.read_measurements(m, max_rows=4)
    assert len(ek.read_measurements(m, max_rows=5).actuators) == 5
    t = tmp_path / "t.csv"
    t.write_text("t,x,y,z,rx,ry,rz,s1,s2,s3,s4,s5,s6\n" + "0,0,0,0,0,0,0,0,0,0,0,0,0\n" * 5)
    with pytest.raises(ResourceLimitError):
        read_trajectory_csv(t, max_rows=4)
    w = tmp_path / "w.csv"
    w.write_text("x,y,z,rx,ry,rz,reachable,limiting\n" + "0,0,0,0,0,0,1,\n" * 5)
    with pytest.raises(ResourceLimitError):
        read_workspace_csv(w, max_rows=4)
    # and the CLI: ik from a file over --max-rows
    f = _pose_file(tmp_path / "p.csv", 20)
    code, err = _run(["ik", "--poses", str(f), "--model", "rigid", "--max-rows", "19"], capsys)
    assert code == 2 and "--max-rows" in _one_sentence(err)
    assert main(["ik", "--poses", str(f), "--model", "rigid", "--max-rows", "20"]) == 0


def test_calibration_plan_count_refused_before_drawing(tmp_path, capsys):
    argv = ["calibrate", "plan", "--count", "1000000000", "--output", str(tmp_path / "p.csv")]
    code, err = _run(argv, capsys)
    assert code == 2 and "calibration plan poses" in _one_sentence(err) and "--max-poses N" in err
    assert list(tmp_path.iterdir()) == []
    with pytest.raises(ResourceLimitError, match="max_poses=N"):
        ek.calibration_poses(ek.load_platform("hou-6pss"), 11, max_poses=10)


# -- FEA mesh -------------------------------------------------------------------------------------
def test_mesh_element_count_and_guard(platform):
    for spec in (MeshSpec(), MeshSpec(flexure_elements=6, rod_elements=3)):
        assert element_count(platform, spec) == build_mesh(platform, spec).n_elements
    huge = MeshSpec(flexure_elements=10**8)
    with pytest.raises(ResourceLimitError, match="mesh elements.*max_elements=N"):
        build_mesh(platform, huge)
    with pytest.raises(ResourceLimitError, match="mesh elements"):
        ek.fea.inverse(platform, np.zeros(6), mesh=huge)


# -- GCS server line length -----------------------------------------------------------------------
def test_gcs_overlong_line_is_refused_and_the_connection_survives(platform):
    from elastokin.device import Controller, SimulatedPlatform
    from elastokin.device.gcs_commands import GCSDevice
    from elastokin.device.server import GCSServer

    sim = SimulatedPlatform(platform, actuator_velocity=20.0, actuator_acceleration=400.0)
    ctl = Controller(platform, sim, model="rigid", frames=ek.Frames().zeroed())
    with GCSServer(GCSDevice(ctl), host="127.0.0.1", port=0, max_line=64) as server:
        with socket.create_connection(server.address, timeout=10) as sock:
            fh = sock.makefile("rwb")
            fh.write(b"X" * 200 + b"\nERR?\n")
            fh.flush()
            assert fh.readline() == b"3\n"  # command too long
            fh.write(b"ERR?\n*IDN?\n")
            fh.flush()
            assert fh.readline() == b"0\n"
            assert b"elastokin" in fh.readline()


def test_sweep_workers_ceiling_exact_boundary_and_override():
    """``MAX_WORKERS`` passes, one more is refused with the estimate; 0 / None lift the ceiling;
    checked before any cluster starts (a refusal through the CLI is exit 2, no process started)."""
    from elastokin.resources import MAX_WORKERS, WORKER_COST
    from elastokin.sweep.execution import check_workers

    check_workers(MAX_WORKERS)
    check_workers(None)
    with pytest.raises(ResourceLimitError) as info:
        check_workers(MAX_WORKERS + 1)
    assert info.value.requested == MAX_WORKERS + 1 and info.value.limit == MAX_WORKERS
    assert "--max-workers" in str(info.value)
    check_workers(10**6, max_workers=0)
    check_workers(10**6, max_workers=None)
    for bad in (0, -3, 2.5, "two"):
        with pytest.raises(ConfigError, match="workers must be a positive integer"):
            check_workers(bad)
    assert WORKER_COST[0] * MAX_WORKERS < 20e9  # the default ceiling stays under 20 GB of worker memory


@pytest.mark.parametrize(
    "command", [["tolerance", "--samples", "4"], ["design", "--grid", "rod_length", "90", "110", "2"]]
)
def test_sweep_cli_refuses_too_many_workers(command, capsys, tmp_path):
    code, err = _run(
        ["sweep", *command, "--model", "linear", "--workers", "100000", "--output", str(tmp_path / "s.parquet")], capsys
    )
    line = _one_sentence(err)
    assert code == 2 and "100,000 local Dask workers" in line and "--max-workers N" in line
    assert list(tmp_path.iterdir()) == []
