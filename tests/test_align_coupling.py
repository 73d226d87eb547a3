"""Gaussian mode coupling against closed forms and a numerical overlap integral."""

import math

import numpy as np
import pytest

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
