"""Eq. (2), the cantilever compliance, against beam theory and a series composition."""

import numpy as np
import pytest

from elastokin.sections import CircularSection, cantilever_compliance
from elastokin.transforms import adjoint

E, G = 130000.0, 50000.0  # MPa
L, D = 13.0, 1.0  # mm


def test_tip_deflection_matches_textbook_values():
    C = cantilever_compliance(L, CircularSection(D), E, G)
    I = np.pi * D**4 / 64  # mm^4
    # δ = F L³ / 3EI, θ = M L / EI, axial F L / EA, torsion T L / GJ: written out independently
    assert C[0, 0] == pytest.approx(L**3 / (3 * E * I), rel=1e-14)
    assert C[0, 0] == pytest.approx(0.1147613, rel=1e-6)  # mm/N, hand calculation
    assert C[3, 3] == pytest.approx(L / (E * I), rel=1e-14)
    assert C[2, 2] == pytest.approx(L / (E * np.pi * D**2 / 4), rel=1e-14)
    assert C[5, 5] == pytest.approx(L / (G * np.pi * D**4 / 32), rel=1e-14)


def test_signs_follow_the_right_hand_rule():
    C = cantilever_compliance(L, CircularSection(D), E, G)
    # a force along +x bends the tip about +y; a force along +y bends it about -x
    assert C[4, 0] > 0 and C[3, 1] < 0
    np.testing.assert_array_equal(C, C.T)
    assert np.all(np.linalg.eigvalsh(C) > 0)


def test_two_halves_in_series_make_the_whole_beam():
    """Independent check of eq. (2) and the adjoint: C(L) = Σ Ad C(L/2) Adᵀ over both halves."""
    sec = CircularSection(D)
    half = cantilever_compliance(L / 2, sec, E, G)
    lower = adjoint(np.eye(3), [0.0, 0.0, -L / 2])  # lower half's tip is L/2 below the tip
    series = lower @ half @ lower.T + half
    np.testing.assert_allclose(series, cantilever_compliance(L, sec, E, G), rtol=1e-13, atol=0)


def test_shear_share_of_the_flexure_compliance_stated_in_the_docstring():
    """cantilever_compliance's docstring: shear would add 0.33 % (cantilever) and 1.3 % (clamped-guided)
    for 13 mm × ⌀1 mm: L/(κGA) over eq. (2)'s L³/3EI, against 3·2(1+ν)/(16κ)·(d/L)² written out."""
    from elastokin.sections import shear_coefficient

    nu = E / (2 * G) - 1.0  # 0.3
    kappa = shear_coefficient(nu)
    shear = L / (kappa * G * np.pi * D**2 / 4)  # mm/N
    cantilever = shear / cantilever_compliance(L, CircularSection(D), E, G)[0, 0]
    assert cantilever == pytest.approx(3 * 2 * (1 + nu) / (16 * kappa) * (D / L) ** 2, rel=1e-13)
    assert round(100 * cantilever, 2) == 0.33 and round(100 * 4 * cantilever, 1) == 1.3  # the docstring's digits
