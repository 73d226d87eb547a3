"""OpenSees with rails in general directions (penalty supports), against CalculiX and the rod model.

Measured (OpenSeesPy 3.7.1, CalculiX 2.20, default mesh, rails tilted by ≈ 50 and 30 mrad):
linear IK OpenSees − CalculiX ≤ 0.0004 µm; large-deflection forward OpenSees − NonlinearModel
≤ 0.006 µm and 0.24 µrad.
"""

import dataclasses

import numpy as np
import pytest

import elastokin as ek
from elastokin.fea.opensees import rail_axis
from elastokin.transforms import frame_along

pytestmark = pytest.mark.fea
S = np.array([1.0, 0.5, -0.7, 0.3, 0.8, -0.4])


@pytest.fixture(scope="module")
def tilted():
    platform = ek.load_platform("hou-6pss")
    legs = []
    for leg in platform.legs:
        e = np.asarray(leg.direction)
        F = frame_along(e)
        e = e + 0.05 * F[:, 0] + 0.03 * F[:, 1]
        legs.append(dataclasses.replace(leg, direction=tuple(e / np.linalg.norm(e))))
    return platform.replace(legs=tuple(legs), name="tilted-rails")


def test_rail_axis():
    assert rail_axis([0.0, -1.0, 0.0]) == 1
    assert rail_axis([0.6, 0.8, 0.0]) is None


def test_linear_ik_matches_calculix_on_tilted_rails(tilted):
    pose = [0.5, -0.3, 0.2, 0.1, -0.2, 0.15]
    a = ek.fea.inverse(tilted, pose, solver="opensees", nlgeom=False)
    b = ek.fea.inverse(tilted, pose, solver="calculix", nlgeom=False)
    # 0.002 µm: the solvers' agreement on axis-aligned rails (docs/fea.md ≤ 0.0013 µm)
    np.testing.assert_allclose(a.actuators, b.actuators, rtol=0, atol=2e-6)
    # free sliders: the penalty supports take nothing along the rail (1e-6 N ≪ ≈ 5 N across it)
    assert np.abs(a.rail_force).max() < 1e-6


def test_large_deflection_forward_matches_rod_model_on_tilted_rails(tilted):
    fk = ek.fea.forward(tilted, S, solver="opensees", stresses=False)
    q = ek.NonlinearModel(tilted).forward(S)
    # 0.05 µm and 1 µrad: well inside the default mesh's 0.22 µm agreement (docs/fea.md)
    assert np.abs(fk.poses[:3] - q[:3]).max() < 0.05e-3
    assert np.radians(np.abs(fk.poses[3:] - q[3:]).max()) < 1e-6
    np.testing.assert_allclose(fk.actuators, S, rtol=0, atol=1e-6)  # the actuator reached its travel
