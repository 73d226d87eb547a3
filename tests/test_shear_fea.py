"""NonlinearModel(shear=True) against OpenSees Timoshenko beams (``ek.fea`` option ``shear=True``).

Free-sliders inverse kinematics (the FEA backends' inverse problem).  OpenSees's corotational
force-based elements converge as h² in the nonlinearity; the test refines the default mesh once
(32 → 64 elements per flexure), extrapolates (Richardson, h²) and requires the model within the
discretisation error left, estimated as the extrapolation's change ``|p* − p(64)|`` (×2 for
safety) plus 1 nm.  Measured at x = 6 mm (s2, mm): 0.28826747 / 0.28824828 / 0.28824371 at 32 /
64 / 128 elements (ratio 4.2), without shear 0.2882425 at 32; the model (shear=True)
0.28824234.  Max |Δs| of the model from the extrapolation of 32/64 (64/128): 0.00045 (0.00015) µm
at x = 6 mm, 0.0011 (0.00045) µm at (0, 0, 0, 3, 3, 3); the shear-free model 0.025 and 0.043 µm.
"""

import numpy as np
import pytest

import elastokin as ek
from elastokin import fea

from . import references
from .test_fea_solvers import x6_inverse
from .xdist_shared import shared_value

pytestmark = pytest.mark.fea


X6 = np.array([6.0, 0.0, 0.0, 0.0, 0.0, 0.0])


def _need_opensees():
    references.need("openseespy")


@pytest.fixture(scope="module")
def timoshenko_x6(platform, tmp_path_factory):
    """OpenSees Timoshenko beams at x = 6 mm on the default mesh, actuators (6,) mm: the coarse
    mesh of the extrapolation and the API's answer the CLI must print (one solve for both, also
    when xdist gives the two tests to different workers)."""
    _need_opensees()
    return shared_value(
        tmp_path_factory, "x6-timoshenko", lambda: fea.inverse(platform, X6, solver="opensees", shear=True).actuators
    )


def test_opensees_timoshenko_is_shear_deformable_and_matches(platform, timoshenko_x6):
    _need_opensees()
    pose = X6
    coarse = timoshenko_x6
    fine = fea.inverse(platform, pose, solver="opensees", mesh=fea.MeshSpec().refined(), shear=True).actuators
    extrapolated = (4 * fine - coarse) / 3
    error_left = 2 * np.abs(extrapolated - fine).max() + 1e-6  # mm
    model = ek.NonlinearModel(platform, ik_mode="free-sliders", shear=True).inverse(pose)
    assert np.abs(model - extrapolated).max() < error_left
    # and it is the shear that is matched: the shear-free model is further off than that
    plain = ek.NonlinearModel(platform, ik_mode="free-sliders").inverse(pose)
    assert np.abs(plain - extrapolated).max() > 2 * np.abs(model - extrapolated).max()


def test_fea_cli_shear_is_the_api_option(platform, timoshenko_x6, tmp_path_factory, capsys):
    """``elastokin fea ik --solver opensees --shear`` runs the Timoshenko beams of the API option
    (the same actuators to the last printed digit); with CalculiX it is refused (exit 2)."""
    import json

    from elastokin.cli import main

    _need_opensees()
    argv = ["fea", "ik", "--pose", "6", "0", "0", "0", "0", "0", "--solver", "opensees", "--json"]
    assert main(argv + ["--shear"]) == 0
    out = json.loads(capsys.readouterr().out)
    api = timoshenko_x6  # fea.inverse(platform, X6, solver="opensees", shear=True).actuators
    assert out["shear"] is True and np.allclose(out["actuators"], api, rtol=0, atol=1e-12)
    # fea.inverse(platform, X6, solver="opensees").actuators, shared with tests/test_fea_solvers.py
    plain = x6_inverse(tmp_path_factory, "opensees").actuators
    assert np.abs(np.array(out["actuators"]) - plain).max() > 1e-5  # mm: shear moves sliders 2, 5 by 0.025 µm
    assert main(argv[:-3] + ["--shear"]) == 2
    assert "--shear applies to --solver opensees only" in capsys.readouterr().err
