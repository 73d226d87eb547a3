"""``elastokin reproduce`` without ``--quick`` on a prepared FEA cache, and the cache's key.

The prepared cache holds every CalculiX batch a full run needs, under the keys a full run
computes; its entries are the nonlinear model's answers, and say so (their ``solver_version``
names the fixture) — the point is the full run's path through the cache and the report's
provenance, in seconds instead of CalculiX's minutes.  With ``ccx`` removed from PATH, any
attempt to run the solver fails (exit 1), so a clean exit proves every column came from the
cache; ``--no-cache`` must then try (and fail) to run it.
"""

import dataclasses
import json
import math

import numpy as np
import pytest

import elastokin as ek
from elastokin import reproduce as rp
from elastokin.cli import main
from elastokin.fea import MeshSpec
from elastokin.fea.cache import CACHE_FORMAT, FEACache

from .xdist_shared import shared_folder

FIXTURE = "test fixture: NonlinearModel values, not CalculiX"


def _prepare(platform, out):
    models = {
        "linear": ek.LinearModel(platform),
        "nonlinear_equilibrium": ek.NonlinearModel(platform),
        "nonlinear_free_sliders": ek.NonlinearModel(platform, ik_mode="free-sliders"),
    }
    fea = rp._FEA(platform, out / "fea_cache.json", run_solver=False, use_cache=True, progress=lambda _: None)
    for req in rp.fea_requests(models).values():
        if req.analysis == "inverse":
            res = models["nonlinear_free_sliders"].solve_inverse(req.values, check_limits=False)
        else:
            res = models["nonlinear_equilibrium"].solve_forward(req.values, check_limits=False)
        arrays = {"actuators": res.actuators, "poses": res.poses, "rail_force": res.extras["rail_force"]}
        if req.analysis == "forward":
            arrays["max_von_mises"] = res.extras["flexure_stress"]
        fea.cache.put(fea._key(req), arrays, solver_version=FIXTURE, seconds_per_pose=0.0)
    fea.cache.save()
    return json.loads((out / "fea_cache.json").read_text())


def _cached_run(platform, out):
    cache = _prepare(platform, out)
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("PATH", str(out))  # no ccx: a run that needed the solver would exit 1
        code = main(["reproduce", "--out", str(out), "--no-calibration", "--no-views"])
    (out / "exit-code.json").write_text(json.dumps({"code": code, "cache": cache}))


@pytest.fixture(scope="module")
def cached_run(tmp_path_factory, platform):
    # one run for the session, also when xdist gives this module's tests to both workers
    out = shared_folder(tmp_path_factory, "reproduce-cached", lambda folder: _cached_run(platform, folder))
    run = json.loads((out / "exit-code.json").read_text())
    return run["code"], out, run["cache"]


def test_full_run_reads_every_column_from_the_cache(cached_run):
    code, out, cache = cached_run
    assert code == 0
    results = json.loads((out / "results.json").read_text())
    stamps = sorted({e["computed_at"] for e in cache["entries"].values()})
    assert results["fea"] and all(col["source"] == "read from the cache" for col in results["fea"].values())
    assert all(col["computed_at"] and set(col["computed_at"]) <= set(stamps) for col in results["fea"].values())
    assert all(col["solver_version"] == [FIXTURE] for col in results["fea"].values())
    text = (out / "report.html").read_text()
    assert text.count("read from the cache") >= len(results["fea"]) and stamps[0] in text and FIXTURE in text
    assert "<td>not run</td>" not in text and "did not run" not in text


def test_cached_columns_are_the_cached_numbers(cached_run, platform):
    _, out, _ = cached_run
    results = json.loads((out / "results.json").read_text())
    free = ek.NonlinearModel(platform, ik_mode="free-sliders").inverse(ek.paper.TABLE2_POSES, check_limits=False)
    for k, row in enumerate(results["table2"]):
        np.testing.assert_allclose(row["calculix_nlgeom"], free[k], atol=1e-12)
    c = results["circle"]
    assert set(c["calculix_nlgeom"]) == {"linear", "nonlinear"}
    # the fixture is the nonlinear model itself: its own inputs come back to the solver tolerance
    assert max(c["calculix_nlgeom"]["nonlinear"]["max_error_um"].values()) < 1e-3
    st = results["stresses"]["calculix_nlgeom"]
    assert st["max_abs_diff_MPa"] < 1e-6 and st["rail_force_max_abs_diff_N"] < 1e-9
    assert "calculix_nlgeom" in results["forward_check"][0]["reached"]


def test_no_cache_forces_a_rerun(cached_run, monkeypatch, capsys, tmp_path):
    import shutil

    out = tmp_path / "rerun"  # a copy: the cached run's own results stay for the tests below
    shutil.copytree(cached_run[1], out)
    monkeypatch.setenv("PATH", str(out))
    code = main(["reproduce", "--out", str(out), "--no-cache", "--quick", "--no-calibration", "--no-views"])
    assert code == 0  # --quick: the solver never runs; --no-cache: nothing read either
    results = json.loads((out / "results.json").read_text())
    assert {col["source"] for col in results["fea"].values()} == {"not run"}
    capsys.readouterr()
    assert main(["reproduce", "--out", str(out), "--no-cache", "--no-calibration", "--no-views"]) == 1
    assert "ccx" in capsys.readouterr().err  # it tried to run CalculiX


def test_key_covers_every_input(platform):
    base = dict(
        analysis="forward",
        values=np.ones((2, 6)),
        nlgeom=True,
        platform=platform,
        mesh=MeshSpec(),
        solver="calculix",
        settings={"workers": 2},
    )
    key = FEACache.key(**base)
    assert FEACache.key(**base) == key
    variants = [
        {"analysis": "inverse"},
        {"values": np.ones((2, 6)) + 1e-15},  # to the last bit
        {"values": np.ones((3, 6))},
        {"nlgeom": False},
        {"mesh": MeshSpec().refined()},
        {"mesh": dataclasses.replace(MeshSpec(), flexure_grading=8.0)},
        {"solver": "opensees"},
        {"settings": {"workers": 1}},
        {"platform": dataclasses.replace(platform, name="renamed")},  # any change of its TOML
    ]
    for change in variants:
        assert FEACache.key(**{**base, **change}) != key, change


def test_key_covers_version_and_fea_source(platform, monkeypatch):
    import elastokin.fea.cache as cache_module

    base = dict(
        analysis="forward",
        values=np.ones((1, 6)),
        nlgeom=True,
        platform=platform,
        mesh=MeshSpec(),
        solver="calculix",
        settings={},
    )
    key = FEACache.key(**base)
    monkeypatch.setattr("elastokin._version.__version__", "0.0.0-other")
    assert FEACache.key(**base) != key
    monkeypatch.undo()
    monkeypatch.setattr(cache_module, "source_hash", lambda: "0" * 16)
    assert FEACache.key(**base) != key


def test_cache_file_round_trip_and_foreign_format(tmp_path):
    path = tmp_path / "fea_cache.json"
    cache = FEACache(path)
    run = cache.put("k", {"poses": np.arange(6.0)}, solver_version="2.20", seconds_per_pose=1.5)
    cache.save()
    again = FEACache(path).get("k")
    assert run.source == "computed" and again.source == "cache" and again.computed_at == run.computed_at
    np.testing.assert_array_equal(again.results["poses"], np.arange(6.0))
    assert math.isclose(again.seconds_per_pose, 1.5) and again.solver_version == "2.20"
    path.write_text(json.dumps({"format": CACHE_FORMAT - 1, "entries": {"k": {}}}))
    assert len(FEACache(path)) == 0  # another layout: ignored, never misread
    path.write_text("{not json")
    assert len(FEACache(path)) == 0


def test_closing_summary_quotes_the_independent_figures(cached_run):
    from elastokin.cli.reproduce import summary_lines

    _, out, _ = cached_run
    results = json.loads((out / "results.json").read_text())
    lines = summary_lines(results)
    assert all(line.endswith("]") or line.startswith("FEA columns") for line in lines)
    circle = [line for line in lines if line.startswith("circle r = 6 mm, nonlinear inputs, CalculiX NLGEOM")]
    m = results["circle"]["calculix_nlgeom"]["nonlinear"]["max_error_um"]
    assert circle == [
        f"circle r = 6 mm, nonlinear inputs, CalculiX NLGEOM at 12 points: max track error "
        f"x {m['x']:.3g} µm, y {m['y']:.3g} µm [independent]"
    ]
    own = [line for line in lines if "own FK" in line]
    assert len(own) == 1 and own[0].endswith("(solver tolerance) [self-consistency]")
    assert lines.index(circle[0]) < lines.index(own[0])
    assert lines[-1].startswith(f"FEA columns: {len(results['fea'])} read from the cache")
