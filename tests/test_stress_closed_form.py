"""The three von Mises routines against the closed forms of a solid circular section.

Every routine that turns section forces into a flexure stress — the FEA post-processing
(``fea.results.von_mises``), the nonlinear kernel (``models._rod._von_mises``) and the linear
model (``LinearModel._flexure_stress``) — against the textbook formulas for a solid circle of
diameter d:

* pure bending      σ = 32 M / (π d³)
* pure axial        σ = 4 N / (π d²)
* pure torsion      τ = 16 T / (π d³),  σ_vM = √3 τ
* combined          σ_vM = √((4N/πd² + 32M/πd³)² + 3 (16T/πd³)²)   (outer fibre where they add)

The loads are chosen so that each term alone is a few hundred MPa (the flexures' range);
``rel=1e-12``: the formulas are the same arithmetic, only round-off separates them.
"""

import math

import numpy as np
import pytest

import elastokin as ek
from elastokin.fea import results
from elastokin.models import _rod

D = 1.0  # mm, the built-in flexure diameter
N_AX, M_B, T_T = 150.0, 12.0, 9.0  # N, N·mm, N·mm


def bending(M, d=D):
    return 32.0 * M / (math.pi * d**3)


def axial(N, d=D):
    return 4.0 * N / (math.pi * d**2)


def torsion(T, d=D):
    return 16.0 * T / (math.pi * d**3)


def combined(N, M, T, d=D):
    return math.hypot(axial(N, d) + bending(M, d), math.sqrt(3.0) * torsion(T, d))


CASES = [  # (N, M, T) -> expected von Mises, MPa
    ((0.0, M_B, 0.0), bending(M_B)),
    ((N_AX, 0.0, 0.0), axial(N_AX)),
    ((-N_AX, 0.0, 0.0), axial(N_AX)),  # compression: the same magnitude
    ((0.0, 0.0, T_T), math.sqrt(3.0) * torsion(T_T)),
    ((N_AX, M_B, T_T), combined(N_AX, M_B, T_T)),
]


@pytest.mark.parametrize("loads, expected", CASES)
def test_fea_post_processing(loads, expected):
    N, M, T = loads
    shear = 7.0  # N: transverse shear is zero at the outer fibre of maximum bending, left out
    assert results.von_mises(np.array([N, shear, T, M]), D) == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize("d", [0.6, 1.0, 2.5])
def test_fea_post_processing_scales_with_diameter(d):
    got = results.von_mises(np.array([N_AX, 0.0, T_T, M_B]), d)
    assert got == pytest.approx(combined(N_AX, M_B, T_T, d), rel=1e-12)


def _kernel_stress(n, m0, arm, axis):
    """The kernel's von Mises at a section ``arm`` (mm) from the clamp, section normal ``axis``."""
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    helper = np.array([1.0, 0, 0]) if abs(axis[0]) < 0.9 else np.array([0, 1.0, 0])
    d1 = np.cross(helper, axis)
    d1 /= np.linalg.norm(d1)
    R = np.column_stack([d1, np.cross(axis, d1), axis])
    Y = np.zeros((_rod.N_STATE, 1))
    r0 = np.zeros((3, 1))
    Y[0:3, 0] = arm
    Y[3:12, 0] = R.ravel()
    lam = np.r_[n, m0].reshape(6, 1)
    r = 0.5 * D
    return _rod._von_mises(Y, 0, lam, r0, math.pi * r * r, math.pi * r**3 / 4.0)


@pytest.mark.parametrize("loads, expected", CASES)
def test_nonlinear_kernel(loads, expected):
    N, M, T = loads
    axis = np.array([0.3, -0.2, 1.0])
    axis /= np.linalg.norm(axis)
    across = np.cross(axis, [1.0, 0, 0])
    across /= np.linalg.norm(across)
    got = _kernel_stress(N * axis, M * across + T * axis, np.zeros(3), axis)
    assert got == pytest.approx(expected, rel=1e-12)


def test_nonlinear_kernel_cantilever_moment_arm():
    # a tip force F across the section, L = 13 mm from it: M = F L at the clamp
    F, L = 0.4, 13.0
    got = _kernel_stress(np.array([F, 0, 0]), np.zeros(3), np.array([0, 0, L]), [0, 0, 1.0])
    assert got == pytest.approx(bending(F * L), rel=1e-12)


@pytest.fixture(scope="module")
def linear(platform):
    return ek.LinearModel(platform)


def _leg_frame(platform, leg):
    axis = platform.leg_axes[leg]
    across = np.cross(axis, [0, 0, 1.0])
    return axis, across / np.linalg.norm(across)


@pytest.mark.parametrize("loads, expected", CASES)
def test_linear_model_pure_loads(linear, platform, loads, expected):
    """A wrench at the upper joint P_i: axial force and moments, no transverse force, are the
    same at every section of the leg, so both flexures show the closed form."""
    N, M, T = loads
    leg = 2
    axis, across = _leg_frame(platform, leg)
    F = np.zeros((1, 6, 6))
    F[0, leg, :3] = N * axis
    F[0, leg, 3:] = M * across + T * axis
    stress = linear._flexure_stress(F)[0]
    d = platform.legs[leg].lower_flexure.section.diameter
    assert d == D
    np.testing.assert_allclose(stress[leg], expected, rtol=1e-12)
    np.testing.assert_allclose(np.delete(stress, leg, axis=0), 0.0, atol=1e-12)


def test_linear_model_transverse_force_peaks_at_the_lower_flexures_base(linear, platform):
    """A force across the leg at P_i: the moment grows with the distance from P_i, so the
    lower flexure's bottom end (the whole leg length away) carries the peak, σ = 32 F L / πd³."""
    leg = 4
    axis, across = _leg_frame(platform, leg)
    F = np.zeros((1, 6, 6))
    F[0, leg, :3] = 0.05 * across
    stress = linear._flexure_stress(F)[0, leg]
    L = platform.leg_lengths[leg]
    # rel 1e-8: the built-in joint layout (fitted, docs/geometry-fit.md) closes the 100 mm legs to
    # 6e-8 mm, so the lever arm is the leg length to that precision
    assert stress[0] == pytest.approx(bending(0.05 * L), rel=1e-8)
    assert stress[1] == pytest.approx(bending(0.05 * platform.legs[leg].upper_flexure.length), rel=1e-8)
