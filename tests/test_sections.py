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


# -------------------------------------------------------------------------------------------
# Every section kind: closed forms, tabulated constants, and a FEM of the cross-section
# -------------------------------------------------------------------------------------------
from elastokin.sections import RectangleSection, TubeSection  # noqa: E402

#: Timoshenko & Goodier, Theory of Elasticity (3rd ed.), §109, table: a/b → (β, α) with
#: J = β a b³ and τ_max = T / (α a b²); three printed digits: β to half a unit of the last digit
#: (±0.0005), α to one unit (±0.001: at 5:1 the series gives α = 0.29150, printed 0.291).
TORSION_TABLE = {
    1.0: (0.141, 0.208),
    1.5: (0.196, 0.231),
    2.0: (0.229, 0.246),
    3.0: (0.263, 0.267),
    4.0: (0.281, 0.282),
    5.0: (0.291, 0.291),
    10.0: (0.312, 0.312),
}


def test_rectangle_closed_forms():
    w, t = 3.0, 0.2  # mm: a leaf
    sec = RectangleSection(w, t, (1.0, 0.0, 0.0))
    assert sec.area == pytest.approx(w * t, rel=1e-15)
    assert sec.i1 == pytest.approx(w * t**3 / 12, rel=1e-15)  # soft axis: the width direction
    assert sec.i2 == pytest.approx(t * w**3 / 12, rel=1e-15)
    assert sec.w1 == pytest.approx(w * t**2 / 6, rel=1e-15) and sec.w2 == pytest.approx(t * w**2 / 6, rel=1e-15)
    assert (sec.c1, sec.c2) == (t / 2, w / 2)
    assert not sec.isotropic
    nu = 0.3
    assert sec.shear_coefficients(nu) == pytest.approx((13 / 15.3, 13 / 15.3), rel=1e-15)  # 10(1+ν)/(12+11ν)


@pytest.mark.parametrize("ratio", sorted(TORSION_TABLE))
def test_rectangle_torsion_series_against_the_table(ratio):
    beta, alpha = TORSION_TABLE[ratio]
    for w, t in ((ratio, 1.0), (1.0, ratio)):  # either side may be the long one
        sec = RectangleSection(w, t, (1.0, 0.0, 0.0))
        a, b = max(w, t), min(w, t)
        assert sec.torsion_constant / (a * b**3) == pytest.approx(beta, abs=5e-4)
        assert sec.alpha == pytest.approx(alpha, abs=1e-3)
        assert sec.torsion_modulus == pytest.approx(sec.alpha * a * b * b, rel=1e-14)


def test_rectangle_torsion_series_limits():
    """w t³/3 is the thin-strip limit, 46 % high at 2:1 (the issue's number) and exact as w/t → ∞
    up to the end correction 1 − 0.630 t/w."""
    sec = RectangleSection(2.0, 1.0, (1.0, 0.0, 0.0))
    assert 2.0 / 3.0 / sec.torsion_constant == pytest.approx(1.457, abs=1e-3)
    thin = RectangleSection(1000.0, 1.0, (1.0, 0.0, 0.0))
    assert thin.torsion_constant / (1000.0 / 3.0) == pytest.approx(1 - 0.630 / 1000.0, abs=2e-6)
    assert thin.alpha == pytest.approx(1.0 / 3.0, rel=1e-3)


def test_tube_closed_forms_and_the_solid_limit():
    D, d = 10.0, 8.0
    tube = TubeSection(D, d)
    assert tube.area == pytest.approx(np.pi * (D**2 - d**2) / 4, rel=1e-15)
    assert tube.i1 == tube.i2 == pytest.approx(np.pi * (D**4 - d**4) / 64, rel=1e-15)
    assert tube.torsion_constant == pytest.approx(np.pi * (D**4 - d**4) / 32, rel=1e-15)
    assert tube.w1 == pytest.approx(np.pi * (D**4 - d**4) / (32 * D), rel=1e-15)
    assert tube.torsion_stress(100.0) == pytest.approx(100.0 * D / 2 / tube.torsion_constant, rel=1e-15)
    # bore → 0: the solid circle's constants and Cowper's solid-circle κ
    from elastokin.sections import shear_coefficient

    small = TubeSection(D, 1e-4)  # the bore's share of the area is (d/D)² = 1e-10
    solid = CircularSection(D)
    for name in ("area", "i1", "torsion_constant", "w1", "torsion_modulus"):
        assert getattr(small, name) == pytest.approx(getattr(solid, name), rel=2e-10)
    assert small.shear_coefficients(0.3)[0] == pytest.approx(shear_coefficient(0.3), rel=1e-9)
    # thin-walled limit: κ → 1/2 (Cowper: 2(1+ν)/(4+3ν) at m → 1)
    assert TubeSection(D, D * (1 - 1e-6)).shear_coefficients(0.3)[0] == pytest.approx(2.6 / 4.9, rel=1e-5)
    assert tube.transverse_shear_factor == pytest.approx(4 / 3 * (25 + 20 + 16) / (25 + 16), rel=1e-15)


def test_rectangle_cantilever_compliance_both_axes():
    """Eq. (2) in the principal frame: a force along the width (axis 1) bends about the thickness
    axis, so its deflection is F L³/(3E I2); across the thickness F L³/(3E I1)."""
    w, t, l = 4.0, 0.25, 13.0
    sec = RectangleSection(w, t, (1.0, 0.0, 0.0))
    C = cantilever_compliance(l, sec, E, G)
    assert C[0, 0] == pytest.approx(l**3 / (3 * E * t * w**3 / 12), rel=1e-14)
    assert C[1, 1] == pytest.approx(l**3 / (3 * E * w * t**3 / 12), rel=1e-14)
    assert C[0, 4] == pytest.approx(l**2 / (2 * E * t * w**3 / 12), rel=1e-14)
    assert C[1, 3] == pytest.approx(-(l**2) / (2 * E * w * t**3 / 12), rel=1e-14)
    assert C[5, 5] == pytest.approx(l / (G * sec.torsion_constant), rel=1e-14)
    plate = cantilever_compliance(l, sec, E, G, (1 / (1 - 0.3**2), 1.0))
    assert plate[1, 1] / C[1, 1] == pytest.approx(1 - 0.3**2, rel=1e-14)  # 9.9 % stiffer: E/(1−ν²)
    assert plate[0, 0] == C[0, 0]


def _fem(geometry, mesh_area):
    """sectionproperties' FEM of a cross-section (default material: ν = 0): J and the shear areas."""
    from sectionproperties.analysis import Section

    geometry.create_mesh(mesh_sizes=[mesh_area])
    sec = Section(geometry)
    sec.calculate_geometric_properties()
    sec.calculate_warping_properties()
    return sec.get_area(), sec.get_j(), sec.get_as()


@pytest.mark.parametrize(
    "kind, dims",
    [("rectangle", (2.0, 1.0)), ("rectangle", (8.0, 1.0)), ("circle", (1.0,)), ("tube", (10.0, 8.0))],
)
def test_section_constants_against_a_fem_of_the_cross_section(kind, dims):
    """J and the shear coefficients against an independent FEM of the section (sectionproperties,
    6-node triangles, the warping and shear functions), to ≤ 0.5 % (the issue's tolerance; the
    FEM's own mesh error here is ≤ 0.05 %; measured on finer meshes: all within 1.3e-4 %).  At ν = 0 (sectionproperties' default material):
    there Cowper's κ (ours: 5/6 rectangle, 6/7 circle) is the energy-consistent value the FEM
    computes; for ν > 0 the two definitions differ by design (circle at ν = 0.3: Cowper 0.886,
    the FEM's 0.925 — docs/platform-config.md)."""
    pytest.importorskip("sectionproperties")
    from sectionproperties.pre.library import circular_hollow_section, circular_section, rectangular_section

    if kind == "rectangle":
        w, t = dims
        ours = RectangleSection(w, t, (1.0, 0.0, 0.0))
        area, J, (asx, asy) = _fem(rectangular_section(d=t, b=w), w * t / 1000)
        fem_k1, fem_k2 = asx / area, asy / area  # x: along the width (axis 1)
    elif kind == "circle":
        (d,) = dims
        ours = CircularSection(d)
        area, J, (asx, asy) = _fem(circular_section(d=d, n=128), d * d / 2000)
        fem_k1, fem_k2 = asx / area, asy / area
    else:
        D, d = dims
        ours = TubeSection(D, d)
        area, J, (asx, asy) = _fem(circular_hollow_section(d=D, t=(D - d) / 2, n=128), (D - d) ** 2 / 100)
        fem_k1, fem_k2 = asx / area, asy / area
    # the polygon's area and J are those of the inscribed 128-gon: compare J per area² (J ∝ A²)
    ratio = area / ours.area
    assert J / ratio**2 == pytest.approx(ours.torsion_constant, rel=5e-3)
    k1, k2 = ours.shear_coefficients(0.0)
    assert fem_k1 == pytest.approx(k1, rel=5e-3) and fem_k2 == pytest.approx(k2, rel=5e-3)
