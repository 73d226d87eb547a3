"""Gaussian mode coupling against closed forms and a numerical overlap integral."""

import math
import warnings

import numpy as np
import pytest
from scipy import integrate, optimize

from elastokin.align import GaussianCoupling, to_db
from elastokin.errors import ConfigError

W_S, W_T = 5.2, 1.5  # SMF-28 and an edge coupler: mode-field radii, µm
LAM = 1.55  # µm


def mismatch(w1, w2):
    """Mode-mismatch efficiency of two aligned waists (2-D), Marcuse eq. (33)."""
    return (2 * w1 * w2 / (w1**2 + w2**2)) ** 2


@pytest.mark.parametrize("d", [0.0, 0.3, 1.0, 2.5])
def test_pure_offset_closed_form(d):
    c = GaussianCoupling(2 * W_S, 2 * W_T, LAM)
    expected = mismatch(W_S, W_T) * math.exp(-2 * d**2 / (W_S**2 + W_T**2))
    assert c.efficiency((d, 0.0)) == pytest.approx(expected, rel=1e-12)
    assert c.efficiency((0.0, d)) == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize("theta", [0.0, 0.01, 0.05])
def test_pure_tilt_closed_form(theta):
    c = GaussianCoupling(2 * W_S, 2 * W_T, LAM, refractive_index=1.45)
    k = 2 * math.pi * 1.45 / LAM
    expected = mismatch(W_S, W_T) * math.exp(-((k * theta) ** 2) * W_S**2 * W_T**2 / (2 * (W_S**2 + W_T**2)))
    assert c.efficiency(tilt=(0.0, theta)) == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize("gap", [0.0, 5.0, 30.0, 300.0])
def test_pure_gap_closed_form(gap):
    """Kogelnik / Joyce–DeLoach: η = 4 / ((w1/w2 + w2/w1)² + (λ z / (π n w1 w2))²)."""
    c = GaussianCoupling(2 * W_S, 2 * W_T, LAM, gap=gap)
    expected = 4 / ((W_S / W_T + W_T / W_S) ** 2 + (LAM * gap / (math.pi * W_S * W_T)) ** 2)
    assert c.efficiency() == pytest.approx(expected, rel=1e-12)


def overlap_numerically(w_s, w_t, lam, gap, offset, tilt, n=1.0, points=1601):
    """The overlap integral on a grid, fields from the Gaussian-beam formulas w(z), R(z)."""
    k = 2 * math.pi * n / lam
    z_r = math.pi * n * w_s**2 / lam
    w_z = w_s * math.sqrt(1 + (gap / z_r) ** 2)
    inv_r = gap / (gap**2 + z_r**2)  # 1/R(z), 0 at the waist
    half_width = 6.0 * max(w_z, w_t) + max(map(abs, offset))  # fields < e^-36 at the edge
    x = np.linspace(-half_width, half_width, points)
    X, Y = np.meshgrid(x, x, indexing="ij")
    e_s = np.exp(-(X**2 + Y**2) / w_z**2 - 1j * k * (X**2 + Y**2) * inv_r / 2)
    e_t = np.exp(-((X - offset[0]) ** 2 + (Y - offset[1]) ** 2) / w_t**2 - 1j * k * (tilt[0] * X + tilt[1] * Y))
    dA = (x[1] - x[0]) ** 2
    num = abs(np.sum(e_s * np.conj(e_t)) * dA) ** 2
    return num / (np.sum(abs(e_s) ** 2) * dA * np.sum(abs(e_t) ** 2) * dA)


@pytest.mark.parametrize(
    "gap, offset, tilt",
    [(20.0, (1.2, -0.7), (0.02, -0.03)), (150.0, (4.0, 2.0), (0.03, 0.01)), (0.0, (0.5, 0.5), (-0.04, 0.02))],
)
def test_combined_misalignment_matches_numerical_overlap(gap, offset, tilt):
    """Closed form vs a 1601² grid over ±6 mode radii (truncation < e^-36; the trapezoid rule
    converges spectrally for these smooth fields, so 1e-8 relative is far above its error)."""
    c = GaussianCoupling(2 * W_S, 2 * W_T, LAM, gap=gap)
    numeric = overlap_numerically(W_S, W_T, LAM, gap, offset, tilt)
    assert c.efficiency(offset, tilt) == pytest.approx(numeric, rel=1e-8)


def gaussian_beam(w0, lam, n, z):
    """Radius w(z) (µm) and wavefront curvature 1/R(z) (1/µm) of a Gaussian beam of waist ``w0``
    (µm) at z = 0, after ``z`` µm in a medium of index ``n`` (Siegman, *Lasers*, ch. 17)."""
    z_r = math.pi * n * w0**2 / lam
    return w0 * math.sqrt(1 + (z / z_r) ** 2), z / (z**2 + z_r**2)


def axis_overlap_quad(w_s, w_t, lam, n, gap, d, theta):
    """One transverse axis' normalised overlap |∫ E_s E_t* dx|² / (∫|E_s|² dx ∫|E_t|² dx) by adaptive
    quadrature (``scipy.integrate.quad``): the source waist propagated over ``gap`` (w(z), R(z)),
    the target mode at its facet centred at ``d`` µm, its axis tilted by ``theta`` rad towards +x (a
    phase ramp exp(−i k θ x)).  Independent of coupling.py: no closed form of the integral."""
    k = 2 * math.pi * n / lam
    w_z, inv_r = gaussian_beam(w_s, lam, n, gap)
    half = 10.0 * max(w_z, w_t) + abs(d)  # both fields < e^-100 beyond

    def e_s(x):
        return np.exp(-(x**2) / w_z**2 - 0.5j * k * inv_r * x**2)

    def e_t(x):
        return np.exp(-((x - d) ** 2) / w_t**2 - 1j * k * theta * x)

    # epsabs: the imaginary part vanishes by symmetry at zero gap (no relative accuracy of a zero)
    opts = dict(epsabs=1e-14, epsrel=1e-13, limit=200, points=[0.0, d] if d else [0.0])
    num = integrate.quad(lambda x: e_s(x) * np.conj(e_t(x)), -half, half, complex_func=True, **opts)[0]
    n_s = integrate.quad(lambda x: abs(e_s(x)) ** 2, -half, half, **opts)[0]
    n_t = integrate.quad(lambda x: abs(e_t(x)) ** 2, -half, half, **opts)[0]
    return abs(num) ** 2 / (n_s * n_t)


def plane_overlap_cubature(w_s, w_t, lam, n, gap, d, theta, rtol=1e-12):
    """The same overlap over the transverse plane (``scipy.integrate.cubature``, adaptive 2-D) for the
    circular fields, offset ``d`` (2,) µm, tilts ``theta`` (2,) rad: no separation into axes assumed."""
    k = 2 * math.pi * n / lam
    w_z, inv_r = gaussian_beam(w_s, lam, n, gap)
    half = 8.0 * max(w_z, w_t) + float(np.abs(d).max())  # fields < e^-64 at the edge

    def integrands(xy):
        x, y = xy[..., 0], xy[..., 1]
        r2 = x * x + y * y
        e_s = np.exp(-r2 / w_z**2 - 0.5j * k * inv_r * r2)
        e_t = np.exp(-((x - d[0]) ** 2 + (y - d[1]) ** 2) / w_t**2 - 1j * k * (theta[0] * x + theta[1] * y))
        o = e_s * np.conj(e_t)
        return np.stack([o.real, o.imag, abs(e_s) ** 2, abs(e_t) ** 2], axis=-1)

    r = integrate.cubature(integrands, [-half, -half], [half, half], rtol=rtol, atol=1e-14)
    assert r.status == "converged"
    re, im, n_s, n_t = r.estimate
    return (re * re + im * im) / (n_s * n_t)


#: (source MFD µm, target MFD µm, index, gap µm, tilt (x–z, y–z) deg): the bench's SMF-28 on a 3 µm
#: coupler over its placement range (gap 25 ± 20 µm, tilts within ±0.5°), in index gel, matched
#: modes far apart, and touching facets (where the optimum is on the axis for any tilt).
BEST_OFFSET_CASES = [
    (10.4, 3.0, 1.0, 25.0, (0.5, -0.3)),
    (10.4, 3.0, 1.0, 5.0, (-0.5, 0.2)),
    (10.4, 3.0, 1.0, 45.0, (0.3, 0.5)),
    (10.4, 3.0, 1.45, 25.0, (0.5, 0.5)),
    (10.4, 10.4, 1.0, 300.0, (1.0, 0.0)),
    (10.4, 3.0, 1.0, 0.0, (0.5, 0.5)),
]


def numerical_best_offset(mfd_s, mfd_t, n, gap, tilt_rad):
    """Per axis, the offset that maximises :func:`axis_overlap_quad` (bounded Brent search over
    ±20 µm, far wider than any optimum here; it starts from nothing coupling.py computes)."""
    out = []
    for theta in tilt_rad:
        r = optimize.minimize_scalar(
            lambda d: -axis_overlap_quad(mfd_s / 2, mfd_t / 2, LAM, n, gap, d, theta),
            bounds=(-20.0, 20.0),
            method="bounded",
            options=dict(xatol=1e-10),
        )
        assert r.success
        out.append(r.x)
    return np.array(out)


@pytest.mark.parametrize("mfd_s, mfd_t, n, gap, tilt_deg", BEST_OFFSET_CASES)
def test_best_offset_maximises_the_numerical_overlap(mfd_s, mfd_t, n, gap, tilt_deg):
    """``best_offset`` (closed form) against the offset that maximises the overlap integral computed
    by quadrature of the fields (:func:`axis_overlap_quad`), per axis: the fields are products of an
    x and a y factor, so the plane's overlap is the product of the axes' (Fubini; checked over the
    plane in the next test) and each axis' optimum is its own.

    Tolerance 0.02 nm: near its peak ln η falls as c·δ² (c = 0.043–0.068 µm⁻² for the bench's mode
    pair, 0.0044 µm⁻² for the matched modes at 300 µm), so quadrature at ~1e-13 relative locates the
    peak to √(1e-13/c) ≤ 5e-3 nm (measured agreement ≤ 1.3e-4 nm); 0.02 nm is 1000× below the
    recipe's 20 nm target and 65× below the smallest non-zero optimum tested (1.3 nm).  The optimum
    is 16.8 nm at 25 µm and 0.5° (θ · gap · w_t² / (w_s² + w_t²)), not the tilt × gap (218 nm) a
    ray picture suggests."""
    c = GaussianCoupling(mfd_s, mfd_t, LAM, refractive_index=n)
    tilt = np.radians(tilt_deg)
    numeric = numerical_best_offset(mfd_s, mfd_t, n, gap, tilt)
    closed = c.best_offset(tilt, gap)
    np.testing.assert_allclose(1e3 * closed, 1e3 * numeric, rtol=0, atol=0.02)  # nm
    # and the closed-form efficiency there is the numerical maximum (the reference of every dB target)
    eta_max = np.prod([axis_overlap_quad(mfd_s / 2, mfd_t / 2, LAM, n, gap, d, t) for d, t in zip(numeric, tilt)])
    assert float(c.efficiency(closed, tilt, gap)) == pytest.approx(eta_max, rel=1e-10)
    # a batch, and the mirror image: the optimum of −θ is −d*
    batch = c.best_offset(np.stack([tilt, -tilt]), np.array([gap, gap]))
    np.testing.assert_allclose(batch, [closed, -closed], rtol=1e-12, atol=1e-15)


def test_best_offset_is_the_maximum_over_the_transverse_plane():
    """The per-axis reference without separating the axes: the overlap over the plane
    (:func:`plane_overlap_cubature`) at the numerical optimum equals the product of the axes' (rel
    1e-9: cubature at rtol 1e-12) and falls when the offset moves 2 nm along x, y or a diagonal (a 2 nm
    step costs c·δ² ≈ 3e-7 of η, 300× cubature's error), so the closed form's optimum is the plane's."""
    mfd_s, mfd_t, n, gap, tilt_deg = BEST_OFFSET_CASES[0]
    w_s, w_t = mfd_s / 2, mfd_t / 2
    tilt = np.radians(tilt_deg)
    numeric = numerical_best_offset(mfd_s, mfd_t, n, gap, tilt)
    closed = GaussianCoupling(mfd_s, mfd_t, LAM, refractive_index=n).best_offset(tilt, gap)
    peak = plane_overlap_cubature(w_s, w_t, LAM, n, gap, closed, tilt)
    product = np.prod([axis_overlap_quad(w_s, w_t, LAM, n, gap, d, t) for d, t in zip(numeric, tilt)])
    assert peak == pytest.approx(product, rel=1e-9)
    for step in ([2e-3, 0], [-2e-3, 0], [0, 2e-3], [0, -2e-3], [1.4e-3, 1.4e-3]):  # µm
        assert plane_overlap_cubature(w_s, w_t, LAM, n, gap, closed + np.array(step), tilt) < peak * (1 - 1e-7)


@pytest.mark.slow
@pytest.mark.parametrize("mfd_s, mfd_t, n, gap, tilt_deg", BEST_OFFSET_CASES[:5])
def test_best_offset_against_a_2d_maximisation_over_the_plane(mfd_s, mfd_t, n, gap, tilt_deg):
    """Nelder–Mead over (dx, dy) from (0, 0) on the plane's overlap (:func:`plane_overlap_cubature`,
    ≈ 100 cubatures, 5–12 s a case).  Tolerance 0.05 nm: cubature's rtol 1e-12 resolves the peak to
    √(1e-12/c) ≤ 0.015 nm (c ≥ 0.0044 µm⁻², see above; measured agreement ≤ 2e-4 nm)."""
    tilt = np.radians(tilt_deg)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        r = optimize.minimize(
            lambda d: -plane_overlap_cubature(mfd_s / 2, mfd_t / 2, LAM, n, gap, d, tilt),
            [0.0, 0.0],
            method="Nelder-Mead",
            options=dict(xatol=1e-7, fatol=1e-15, initial_simplex=[[0, 0], [0.5, 0], [0, 0.5]]),
        )
    assert r.success
    closed = GaussianCoupling(mfd_s, mfd_t, LAM, refractive_index=n).best_offset(tilt, gap)
    np.testing.assert_allclose(1e3 * closed, 1e3 * r.x, rtol=0, atol=0.05)  # nm


def test_best_tilt_points_at_the_source_far_from_it():
    """With the target offset by d at a gap ≫ z_R the best tilt is d / R(z), towards +x."""
    c = GaussianCoupling(10.4, 10.4, LAM, gap=2000.0)
    theta = np.linspace(-0.01, 0.01, 40001)
    eta = c.efficiency(np.broadcast_to([5.0, 0.0], (theta.size, 2)), np.stack([theta, 0 * theta], -1))
    z_r = math.pi * 5.2**2 / LAM
    radius = 2000.0 + z_r**2 / 2000.0
    assert theta[eta.argmax()] == pytest.approx(5.0 / radius, rel=2e-3)


def test_one_db_width_of_a_3um_mode():
    """The issue's figure: 1 dB is about ±0.7 µm of lateral error for matched 3 µm modes."""
    c = GaussianCoupling(3.0, 3.0, LAM)
    d = c.one_db_offset()
    assert d == pytest.approx(1.5 * math.sqrt(0.1 * math.log(10)), rel=1e-12)  # 0.7198 µm
    assert to_db(c.efficiency((d, 0.0))) - to_db(c.peak_efficiency) == pytest.approx(1.0, abs=1e-12)


def test_efficiency_at_pose_uses_the_package_pose_convention():
    c = GaussianCoupling(gap=10.0)
    assert c.efficiency_at([0.001, 0, 0, 0, 0, 0]) == pytest.approx(float(c.efficiency((1.0, 0.0))), rel=1e-12)
    assert c.efficiency_at([0, 0, 0.005, 0, 0, 0]) == pytest.approx(float(c.efficiency(gap=15.0)), rel=1e-12)
    # +ry turns the target's axis towards +x; rz about the optical axis changes nothing (circular modes)
    ry = math.radians(1.0)
    assert c.efficiency_at([0, 0, 0, 0, 1.0, 0]) == pytest.approx(float(c.efficiency(tilt=(ry, 0.0))), rel=1e-9)
    assert c.efficiency_at([0, 0, 0, 0, 0, 30.0]) == pytest.approx(c.peak_efficiency, rel=1e-12)
    batch = c.efficiency_at(np.zeros((4, 3, 6)))
    assert batch.shape == (4, 3)


@pytest.mark.parametrize(
    "kwargs",
    [dict(mode_field_diameter_source=0), dict(wavelength=-1.0), dict(gap=-1.0), dict(refractive_index=math.nan)],
)
def test_bad_parameters_are_refused(kwargs):
    with pytest.raises(ConfigError):
        GaussianCoupling(**kwargs)


def test_negative_gap_in_a_call_is_refused():
    with pytest.raises(ConfigError, match="gap"):
        GaussianCoupling().efficiency(gap=-1.0)
